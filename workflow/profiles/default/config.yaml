# Local runs: `snakemake` alone uses these settings.
cores: 2
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
