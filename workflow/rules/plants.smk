# Plant branch: scans of a growing plant, per sequence.


rule ingest_scan:
    input:
        scan=scan_input,
    output:
        arrays="results/plants/{sequence}/ingest/scan_{index}.npz",
        summary="results/plants/{sequence}/ingest/scan_{index}.json",
    log:
        "results/logs/plants/{sequence}/ingest/scan_{index}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        labels=sequence_setting("labels"),
        mesh_samples=sequence_setting("mesh_samples"),
        seed=config["seed"],
    script:
        "../../scripts/ingest_scan.py"


rule ingest_sequence:
    input:
        summaries=scan_summaries,
    output:
        "results/plants/{sequence}/ingest/sequence.json",
    log:
        "results/logs/plants/{sequence}/ingest/sequence.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        times=scan_times,
        up_axis=sequence_setting("up_axis"),
        labels=sequence_setting("labels"),
    script:
        "../../scripts/ingest_sequence.py"
