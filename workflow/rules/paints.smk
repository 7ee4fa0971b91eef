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


rule paint_stats:
    input:
        flakes="results/paints/{paint}/ingest/flakes.npz",
        summary="results/paints/{paint}/ingest/paint.json",
    output:
        cdf="results/paints/{paint}/stats/textures/cdf.exr",
        inverse_cdf="results/paints/{paint}/stats/textures/inverse_cdf.exr",
        box_corners="results/paints/{paint}/stats/textures/box_corners.exr",
        random="results/paints/{paint}/stats/textures/random.exr",
        summary="results/paints/{paint}/stats/stats.json",
        picture="results/paints/{paint}/stats/comparison.png",
    log:
        "results/logs/paints/{paint}/stats.log",
    conda:
        ENVIRONMENT
    threads: 2
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        settings=paint_setting("statistics"),
        seed=config["seed"],
    script:
        "../../scripts/paint_stats.py"
