from pathlib import Path

# Input functions and names shared by the rules. The check below runs when the
# workflow is parsed, before any job starts (the config itself is checked in the Snakefile).
MISSING_INPUTS = otmorph_config.missing_inputs(config)
if MISSING_INPUTS:
    raise WorkflowError(
        "input paths do not exist:\n"
        + "\n".join(f"  config key '{key}': '{path}'" for key, path in MISSING_INPUTS)
    )

SYNTHETIC = config["synthetic"]
SYNTHETIC_DIRECTORY = SYNTHETIC["directory"]
ENVIRONMENT = "../../envs/otmorph.yaml"


def names_pattern(names):
    """A wildcard constraint matching exactly ``names`` (never matching when empty)."""
    return "|".join(re.escape(name) for name in sorted(names)) or "(?!)"


wildcard_constraints:
    sequence=names_pattern(config["plants"]),
    paint=names_pattern(config["paints"]),
    mix=names_pattern(config["mixes"]),
    realisation=r"\d+",
    usd_format="usdc|usda",
    synthetic_sequence=names_pattern(SYNTHETIC["plants"]),
    synthetic_paint=names_pattern(SYNTHETIC["paints"]),
    index=r"\d{3}",
    source=r"\d{3}",
    target=r"\d{3}",


def scan_indices(sequence):
    return [f"{index:03d}" for index in range(len(config["plants"][sequence]["scans"]))]


def scan_entry(wildcards):
    return config["plants"][wildcards.sequence]["scans"][int(wildcards.index)]


def scan_input(wildcards):
    return scan_entry(wildcards)["path"]


def per_scan(pattern):
    """An input function: ``pattern`` ({sequence}, {index}) for every scan of the sequence."""

    def paths(wildcards):
        return expand(
            pattern,
            sequence=wildcards.sequence,
            index=scan_indices(wildcards.sequence),
        )

    return paths


scan_summaries = per_scan("results/plants/{sequence}/ingest/scan_{index}.json")
scan_arrays = per_scan("results/plants/{sequence}/ingest/scan_{index}.npz")
segment_arrays = per_scan("results/plants/{sequence}/segment/scan_{index}.npz")


def animation_file(wildcards):
    """The sequence's USD animation, in its configured format."""
    usd_format = config["plants"][wildcards.sequence]["export"]["format"]
    return f"results/plants/{wildcards.sequence}/animation.{usd_format}"


def source_paint_random_texture(wildcards):
    """The random texture of the mix's first paint (a mix keeps the source's)."""
    paint = config["mixes"][wildcards.mix]["paints"][0]
    return f"results/paints/{paint}/stats/textures/random.exr"


def pair_paths(pattern, sequence, step):
    """``pattern`` for every pair of scans ``step`` apart (1: successive, 2: leave-one-out)."""
    indices = scan_indices(sequence)
    return [
        pattern.format(sequence=sequence, source=source, target=target)
        for source, target in zip(indices, indices[step:])
    ]


TRANSPORT = "results/plants/{sequence}/transport/{source}_{target}.npz"


def successive_transports(wildcards):
    return pair_paths(TRANSPORT, wildcards.sequence, 1)


def skip_transports(wildcards):
    return pair_paths(TRANSPORT, wildcards.sequence, 2)


def synthetic_truths(wildcards):
    """The generator's truth files of a synthetic sequence's scans; none for real data."""
    sequence = wildcards.sequence
    expected = [
        f"{SYNTHETIC_DIRECTORY}/plants/{sequence}/scan_{index}.ply"
        for index in scan_indices(sequence)
    ]
    paths = [scan["path"] for scan in config["plants"][sequence]["scans"]]
    if sequence not in SYNTHETIC["plants"] or paths != expected:
        return []
    return [path[: -len(".ply")] + ".truth.npz" for path in paths]


def setting(entries, wildcard, *keys):
    """An input function: ``entries[<the job's wildcard>][keys[0]][keys[1]]…``.

    ``setting(config["plants"], "sequence", "segment", "skeleton")`` gives each
    job its sequence's skeleton; every rule's params come from the config this way.
    """

    def value(wildcards):
        node = entries[getattr(wildcards, wildcard)]
        for key in keys:
            node = node[key]
        return node

    return value


def scan_times(wildcards):
    return [scan["time"] for scan in config["plants"][wildcards.sequence]["scans"]]


def scan_file_names(wildcards):
    """The scans' file names without their folders (a viewer page names them)."""
    return [
        Path(scan["path"]).name
        for scan in config["plants"][wildcards.sequence]["scans"]
    ]


def align_setting(name):
    """An input function: the sequence's ``align`` entry (either form) as its ``name`` setting."""

    def setting(wildcards):
        return otmorph_config.align_settings(
            config["plants"][wildcards.sequence]["align"]
        )[name]

    return setting


def export_settings(wildcards):
    """The sequence's ``export`` entry, ``meters_per_unit`` resolved from ``units``."""
    return otmorph_config.export_settings(config["plants"][wildcards.sequence])


def synthetic_plant_times(wildcards):
    return [
        scan["time"] for scan in config["plants"][wildcards.synthetic_sequence]["scans"]
    ]


def mix_paint_paths(pattern):
    """An input function: ``pattern`` for each paint of the mix, in mix order."""

    def paths(wildcards):
        return [
            pattern.format(paint=paint)
            for paint in config["mixes"][wildcards.mix]["paints"]
        ]

    return paths


def realisation_weights(wildcards):
    return config["mixes"][wildcards.mix]["weights"][int(wildcards.realisation)]


def final_outputs():
    outputs = []
    for sequence in config["plants"]:
        indices = scan_indices(sequence)
        outputs += expand(
            "results/plants/{sequence}/segment/scan_{index}.png",
            sequence=sequence,
            index=indices,
        )
        outputs += pair_paths(
            "results/plants/{sequence}/transport/{source}_{target}.json", sequence, 1
        )
        outputs.append(f"results/plants/{sequence}/frames/frames.json")
        usd_format = config["plants"][sequence]["export"]["format"]
        outputs.append(f"results/plants/{sequence}/animation.{usd_format}")
        outputs.append(f"results/plants/{sequence}/render/contact_sheet.png")
        outputs.append(f"results/plants/{sequence}/viewer.html")
        if len(indices) >= 3:
            outputs.append(f"results/plants/{sequence}/evaluation.json")
            outputs.append(f"results/plants/{sequence}/evaluation.png")
    outputs += expand("results/paints/{paint}/stats/stats.json", paint=config["paints"])
    outputs += expand(
        "results/paints/{paint}/stats/material.usdz", paint=config["paints"]
    )
    outputs += expand(
        "results/paints/{paint}/render/sphere.png", paint=config["paints"]
    )
    outputs += expand("results/paints/{paint}/viewer.html", paint=config["paints"])
    for mix, entry in config["mixes"].items():
        outputs.append(f"results/mixes/{mix}/material.json")
        outputs.append(f"results/mixes/{mix}/ramp.png")
        outputs.append(f"results/mixes/{mix}/render/spheres.png")
        outputs.append(f"results/mixes/{mix}/viewer.html")
        outputs += [
            f"results/mixes/{mix}/realised/{index}/material.usdz"
            for index in range(len(entry["weights"]))
        ]
    return outputs
