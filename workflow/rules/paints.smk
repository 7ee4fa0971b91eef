# Paint branch: measured paints, per paint.


rule paint_ingest:
    input:
        paint=setting(config["paints"], "paint", "path"),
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
        picture=report(
            "results/paints/{paint}/stats/comparison.png",
            caption="../report/paint_comparison.rst",
            category="Paints",
            subcategory="{paint}",
            labels={"figure": "statistics: original | reconstruction"},
        ),
        clusters="results/paints/{paint}/stats/clusters.npz",
    log:
        "results/logs/paints/{paint}/stats.log",
    conda:
        ENVIRONMENT
    threads: 2
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        settings=setting(config["paints"], "paint", "statistics"),
        seed=config["seed"],
    script:
        "../../scripts/paint_stats.py"


rule paint_mix:
    input:
        clusters=mix_paint_paths("results/paints/{paint}/stats/clusters.npz"),
        ingests=mix_paint_paths("results/paints/{paint}/ingest/flakes.npz"),
        paint_summaries=mix_paint_paths("results/paints/{paint}/ingest/paint.json"),
        statistics_summaries=mix_paint_paths("results/paints/{paint}/stats/stats.json"),
        random=source_paint_random_texture,
    output:
        material="results/mixes/{mix}/material.npz",
        summary="results/mixes/{mix}/material.json",
        cdf="results/mixes/{mix}/textures/cdf.exr",
        inverse_cdf="results/mixes/{mix}/textures/inverse_cdf.exr",
        corners="results/mixes/{mix}/textures/corners.exr",
        random="results/mixes/{mix}/textures/random.exr",
        color_tables="results/mixes/{mix}/textures/color_tables.exr",
    log:
        "results/logs/mixes/{mix}/mix.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        names=setting(config["mixes"], "mix", "paints"),
        solver=setting(config["mixes"], "mix", "solver"),
    script:
        "../../scripts/paint_mix.py"


rule paint_ramp:
    input:
        material="results/mixes/{mix}/material.npz",
    output:
        picture=report(
            "results/mixes/{mix}/ramp.png",
            caption="../report/mix_ramp.rst",
            category="Mixes",
            subcategory="{mix}",
            labels={"figure": "ramp of flake slices"},
        ),
    log:
        "results/logs/mixes/{mix}/ramp.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        mode=setting(config["mixes"], "mix", "mode"),
    script:
        "../../scripts/paint_ramp.py"


rule paint_realise:
    input:
        material="results/mixes/{mix}/material.npz",
        summary="results/mixes/{mix}/material.json",
    output:
        cdf="results/mixes/{mix}/realised/{realisation}/textures/cdf.exr",
        inverse_cdf="results/mixes/{mix}/realised/{realisation}/textures/inverse_cdf.exr",
        box_corners="results/mixes/{mix}/realised/{realisation}/textures/box_corners.exr",
        random="results/mixes/{mix}/realised/{realisation}/textures/random.exr",
        color_table="results/mixes/{mix}/realised/{realisation}/textures/color_table.exr",
        summary="results/mixes/{mix}/realised/{realisation}/material.json",
    log:
        "results/logs/mixes/{mix}/realise_{realisation}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        weights=realisation_weights,
        mode=setting(config["mixes"], "mix", "mode"),
    script:
        "../../scripts/paint_realise.py"


rule paint_export:
    input:
        ingest="results/paints/{paint}/ingest/flakes.npz",
        paint_summary="results/paints/{paint}/ingest/paint.json",
        statistics_summary="results/paints/{paint}/stats/stats.json",
        cdf="results/paints/{paint}/stats/textures/cdf.exr",
        inverse_cdf="results/paints/{paint}/stats/textures/inverse_cdf.exr",
        box_corners="results/paints/{paint}/stats/textures/box_corners.exr",
        random="results/paints/{paint}/stats/textures/random.exr",
    output:
        color_table="results/paints/{paint}/stats/textures/color_table.exr",
        usda="results/paints/{paint}/stats/material.usda",
        usdz="results/paints/{paint}/stats/material.usdz",
    log:
        "results/logs/paints/{paint}/export.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../../scripts/paint_export.py"


rule mix_export:
    input:
        summary="results/mixes/{mix}/realised/{realisation}/material.json",
        cdf="results/mixes/{mix}/realised/{realisation}/textures/cdf.exr",
        inverse_cdf="results/mixes/{mix}/realised/{realisation}/textures/inverse_cdf.exr",
        box_corners="results/mixes/{mix}/realised/{realisation}/textures/box_corners.exr",
        random="results/mixes/{mix}/realised/{realisation}/textures/random.exr",
        color_table="results/mixes/{mix}/realised/{realisation}/textures/color_table.exr",
    output:
        usda="results/mixes/{mix}/realised/{realisation}/material.usda",
        usdz="results/mixes/{mix}/realised/{realisation}/material.usdz",
    log:
        "results/logs/mixes/{mix}/export_{realisation}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../../scripts/mix_export.py"


rule paint_render:
    input:
        statistics_summary="results/paints/{paint}/stats/stats.json",
        paint_summary="results/paints/{paint}/ingest/paint.json",
        ingest="results/paints/{paint}/ingest/flakes.npz",
        cdf="results/paints/{paint}/stats/textures/cdf.exr",
        inverse_cdf="results/paints/{paint}/stats/textures/inverse_cdf.exr",
        box_corners="results/paints/{paint}/stats/textures/box_corners.exr",
        random="results/paints/{paint}/stats/textures/random.exr",
    output:
        picture=report(
            "results/paints/{paint}/render/sphere.png",
            caption="../report/paint_sphere.rst",
            category="Paints",
            subcategory="{paint}",
            labels={"figure": "sphere"},
        ),
        summary="results/paints/{paint}/render/shader_check.json",
    log:
        "results/logs/paints/{paint}/render.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../../scripts/paint_render.py"


rule mix_render:
    input:
        material="results/mixes/{mix}/material.npz",
        summary="results/mixes/{mix}/material.json",
    output:
        picture=report(
            "results/mixes/{mix}/render/spheres.png",
            caption="../report/mix_spheres.rst",
            category="Mixes",
            subcategory="{mix}",
            labels={"figure": "spheres"},
        ),
    log:
        "results/logs/mixes/{mix}/render.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        mode=setting(config["mixes"], "mix", "mode"),
    script:
        "../../scripts/mix_render.py"


rule paint_viewer:
    input:
        statistics_summary="results/paints/{paint}/stats/stats.json",
        paint_summary="results/paints/{paint}/ingest/paint.json",
        ingest="results/paints/{paint}/ingest/flakes.npz",
        cdf="results/paints/{paint}/stats/textures/cdf.exr",
        inverse_cdf="results/paints/{paint}/stats/textures/inverse_cdf.exr",
        box_corners="results/paints/{paint}/stats/textures/box_corners.exr",
        random="results/paints/{paint}/stats/textures/random.exr",
    output:
        page=report(
            "results/paints/{paint}/viewer.html",
            caption="../report/paint_viewer.rst",
            category="Paints",
            subcategory="{paint}",
            labels={"figure": "viewer (open in a browser)"},
        ),
    log:
        "results/logs/paints/{paint}/viewer.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../../scripts/paint_viewer.py"


rule mix_viewer:
    input:
        material="results/mixes/{mix}/material.npz",
        summary="results/mixes/{mix}/material.json",
    output:
        page=report(
            "results/mixes/{mix}/viewer.html",
            caption="../report/mix_viewer.rst",
            category="Mixes",
            subcategory="{mix}",
            labels={"figure": "viewer (open in a browser)"},
        ),
    log:
        "results/logs/mixes/{mix}/viewer.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    params:
        mode=setting(config["mixes"], "mix", "mode"),
        weights=setting(config["mixes"], "mix", "weights"),
    script:
        "../../scripts/mix_viewer.py"
