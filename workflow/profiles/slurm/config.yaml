# Cluster runs through snakemake-executor-plugin-slurm:
#   .venv/bin/snakemake --workflow-profile profiles/slurm \
#       --default-resources slurm_partition=<partition> slurm_account=<account>
# Each rule's threads, mem_mb and runtime (minutes) are set in workflow/rules/*.smk from
# the benchmarks; these are the defaults of rules that set none, and the cluster settings.
executor: slurm
jobs: 50
default-resources:
  mem_mb: 2000
  runtime: 30
  # your cluster's (or give them with --default-resources on the command line):
  # slurm_partition: <partition>
  # slurm_account: <account>
# Without slurmdbd (no accounting) `sacct` answers nothing and Snakemake would wait
# forever: ask squeue, and keep 3 × the first-check delay below slurm's MinJobAge (300 s).
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 20
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
latency-wait: 30
