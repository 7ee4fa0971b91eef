# The embedded synthetic dataset: generated only for the sequences and paints
# listed under config key 'synthetic'.


rule synthetic_plant_scan:
    output:
        scan=f"{SYNTHETIC_DIRECTORY}/plants/{{synthetic_sequence}}/scan_{{index}}.ply",
        truth=f"{SYNTHETIC_DIRECTORY}/plants/{{synthetic_sequence}}/scan_{{index}}.truth.npz",
    log:
        "results/logs/synthetic/plants/{synthetic_sequence}/scan_{index}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        times=synthetic_plant_times,
        preset=synthetic_plant_setting("preset"),
        seed=synthetic_plant_setting("seed"),
        labels=synthetic_plant_setting("labels"),
        decay=synthetic_plant_setting("decay"),
        displace=synthetic_plant_setting("displace"),
    script:
        "../../scripts/synthetic_plant_scan.py"


rule synthetic_paint:
    output:
        paint=directory(f"{SYNTHETIC_DIRECTORY}/paints/{{synthetic_paint}}"),
    log:
        "results/logs/synthetic/paints/{synthetic_paint}.log",
    conda:
        ENVIRONMENT
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    params:
        model=synthetic_paint_setting("model"),
        preset=synthetic_paint_setting("preset"),
        seed=synthetic_paint_setting("seed"),
    script:
        "../../scripts/synthetic_paint.py"
