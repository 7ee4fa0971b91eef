# Paint branch: measured paints, per paint.


rule paint_ingest:
    input:
        paint=paint_input,
    output:
        arrays="results/paints/{paint}/ingest/flakes.npz",
        summary="results/paints/{paint}/ingest/paint.json",
    log:
        "results/logs/paints/{paint}/ingest.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=4000,
        runtime=10,
    script:
        "../../scripts/paint_ingest.py"
