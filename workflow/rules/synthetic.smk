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
        preset=setting(SYNTHETIC["plants"], "synthetic_sequence", "preset"),
        seed=setting(SYNTHETIC["plants"], "synthetic_sequence", "seed"),
        labels=setting(SYNTHETIC["plants"], "synthetic_sequence", "labels"),
        decay=setting(SYNTHETIC["plants"], "synthetic_sequence", "decay"),
        displace=setting(SYNTHETIC["plants"], "synthetic_sequence", "displace"),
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
        model=setting(SYNTHETIC["paints"], "synthetic_paint", "model"),
        preset=setting(SYNTHETIC["paints"], "synthetic_paint", "preset"),
        seed=setting(SYNTHETIC["paints"], "synthetic_paint", "seed"),
    script:
        "../../scripts/synthetic_paint.py"
