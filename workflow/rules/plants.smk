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
        labels=setting(config["plants"], "sequence", "labels"),
        mesh_samples=setting(config["plants"], "sequence", "mesh_samples"),
        columns=setting(config["plants"], "sequence", "columns"),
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
        up_axis=setting(config["plants"], "sequence", "up_axis"),
        labels=setting(config["plants"], "sequence", "labels"),
        max_size_ratio=setting(config["plants"], "sequence", "max_size_ratio"),
    script:
        "../../scripts/ingest_sequence.py"


rule align:
    input:
        arrays=scan_arrays,
        sequence="results/plants/{sequence}/ingest/sequence.json",
    output:
        arrays="results/plants/{sequence}/align/aligned.npz",
        summary="results/plants/{sequence}/align/align.json",
        picture=report(
            "results/plants/{sequence}/align/align.png",
            caption="../report/alignment.rst",
            category="Plants",
        ),
    log:
        "results/logs/plants/{sequence}/align.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        up_axis=setting(config["plants"], "sequence", "up_axis"),
        method=align_setting("method"),
        on_failure=align_setting("on_failure"),
        seed=config["seed"],
    script:
        "../../scripts/align.py"


rule choose_skeleton:
    input:
        aligned="results/plants/{sequence}/align/aligned.npz",
    output:
        summary="results/plants/{sequence}/segment/skeleton.json",
    log:
        "results/logs/plants/{sequence}/segment/skeleton.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=8000,
        runtime=30,
    params:
        labels=setting(config["plants"], "sequence", "labels"),
        up_axis=setting(config["plants"], "sequence", "up_axis"),
        settings=setting(config["plants"], "sequence", "segment"),
    script:
        "../../scripts/choose_skeleton.py"


rule segment:
    input:
        aligned="results/plants/{sequence}/align/aligned.npz",
        skeleton="results/plants/{sequence}/segment/skeleton.json",
    output:
        arrays="results/plants/{sequence}/segment/scan_{index}.npz",
        summary="results/plants/{sequence}/segment/scan_{index}.json",
        picture=report(
            "results/plants/{sequence}/segment/scan_{index}.png",
            caption="../report/segmentation.rst",
            category="Plants",
            subcategory="{sequence}",
            labels={"figure": "segmentation", "scan": "{index}"},
        ),
    log:
        "results/logs/plants/{sequence}/segment/scan_{index}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=8000,
        runtime=30,
    params:
        labels=setting(config["plants"], "sequence", "labels"),
        up_axis=setting(config["plants"], "sequence", "up_axis"),
        settings=setting(config["plants"], "sequence", "segment"),
    script:
        "../../scripts/segment.py"


rule hierarchy_match:
    input:
        source="results/plants/{sequence}/segment/scan_{source}.npz",
        target="results/plants/{sequence}/segment/scan_{target}.npz",
        skeleton="results/plants/{sequence}/segment/skeleton.json",
    output:
        arrays="results/plants/{sequence}/match/{source}_{target}.npz",
        summary="results/plants/{sequence}/match/{source}_{target}.json",
    log:
        "results/logs/plants/{sequence}/match/{source}_{target}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        labels=setting(config["plants"], "sequence", "labels"),
        up_axis=setting(config["plants"], "sequence", "up_axis"),
        skeleton=setting(config["plants"], "sequence", "segment", "skeleton"),
        settings=setting(config["plants"], "sequence", "match"),
    script:
        "../../scripts/hierarchy_match.py"


rule ot_solve:
    input:
        source="results/plants/{sequence}/segment/scan_{source}.npz",
        target="results/plants/{sequence}/segment/scan_{target}.npz",
        match_arrays="results/plants/{sequence}/match/{source}_{target}.npz",
        match_summary="results/plants/{sequence}/match/{source}_{target}.json",
    output:
        arrays="results/plants/{sequence}/transport/{source}_{target}.npz",
        summary="results/plants/{sequence}/transport/{source}_{target}.json",
    log:
        "results/logs/plants/{sequence}/transport/{source}_{target}.log",
    conda:
        ENVIRONMENT
    threads: 2
    resources:
        mem_mb=8000,
        runtime=60,
    params:
        settings=setting(config["plants"], "sequence", "transport"),
        decay=setting(config["plants"], "sequence", "match", "decay"),
    script:
        "../../scripts/ot_solve.py"


rule frames:
    input:
        transports=successive_transports,
        scans=scan_arrays,
    output:
        arrays="results/plants/{sequence}/frames/frames.npz",
        summary="results/plants/{sequence}/frames/frames.json",
    log:
        "results/logs/plants/{sequence}/frames.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=8000,
        runtime=30,
    params:
        times=scan_times,
        frames_per_time_unit=setting(
            config["plants"], "sequence", "frames_per_time_unit"
        ),
    script:
        "../../scripts/frames.py"


rule plant_export:
    input:
        transports=successive_transports,
        segments=segment_arrays,
        sequence="results/plants/{sequence}/ingest/sequence.json",
        align="results/plants/{sequence}/align/align.json",
        scans=scan_arrays,
    output:
        usd="results/plants/{sequence}/animation.{usd_format}",
        summary="results/plants/{sequence}/animation.{usd_format}.json",
    log:
        "results/logs/plants/{sequence}/export_{usd_format}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=8000,
        runtime=30,
    params:
        frames_per_time_unit=setting(
            config["plants"], "sequence", "frames_per_time_unit"
        ),
        settings=export_settings,
    script:
        "../../scripts/plant_export.py"


rule plant_render:
    input:
        animation=animation_file,
    output:
        frames=directory("results/plants/{sequence}/render/frames"),
        gif=report(
            "results/plants/{sequence}/render/animation.gif",
            caption="../report/animation.rst",
            category="Plants",
            subcategory="{sequence}",
            labels={"figure": "animation"},
        ),
        sheet=report(
            "results/plants/{sequence}/render/contact_sheet.png",
            caption="../report/contact_sheet.rst",
            category="Plants",
            subcategory="{sequence}",
            labels={"figure": "contact sheet"},
        ),
    log:
        "results/logs/plants/{sequence}/render.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    params:
        width=640,
        height=480,
    script:
        "../../scripts/plant_render.py"


rule evaluate:
    input:
        aligned="results/plants/{sequence}/align/aligned.npz",
        align_summary="results/plants/{sequence}/align/align.json",
        transports=skip_transports,
        truths=synthetic_truths,
    output:
        summary=report(
            "results/plants/{sequence}/evaluation.json",
            caption="../report/evaluation_table.rst",
            category="Plants",
            subcategory="{sequence}",
            labels={"figure": "evaluation (table)"},
        ),
        picture=report(
            "results/plants/{sequence}/evaluation.png",
            caption="../report/evaluation_figure.rst",
            category="Plants",
            subcategory="{sequence}",
            labels={"figure": "evaluation"},
        ),
    log:
        "results/logs/plants/{sequence}/evaluate.log",
    conda:
        ENVIRONMENT
    threads: 2
    resources:
        mem_mb=8000,
        runtime=60,
    params:
        times=scan_times,
        settings=setting(config["plants"], "sequence", "transport"),
        up_axis=setting(config["plants"], "sequence", "up_axis"),
    script:
        "../../scripts/evaluate.py"


rule plant_viewer:
    input:
        transports=successive_transports,
        scans=scan_arrays,
    output:
        page=report(
            "results/plants/{sequence}/viewer.html",
            caption="../report/plant_viewer.rst",
            category="Plants",
            subcategory="{sequence}",
            labels={"figure": "viewer (open in a browser)"},
        ),
    log:
        "results/logs/plants/{sequence}/viewer.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=4000,
        runtime=10,
    params:
        times=scan_times,
        scan_names=scan_file_names,
        up_axis=setting(config["plants"], "sequence", "up_axis"),
        max_points=setting(config["plants"], "sequence", "export", "viewer_points"),
        seed=config["seed"],
    script:
        "../../scripts/plant_viewer.py"
