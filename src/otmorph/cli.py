"""``otmorph``: every workflow stage, runnable without Snakemake.

Each subcommand calls the same stage function as the workflow's script for
that rule. Errors in the input end with a one-line message naming the file
or parameter and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from otmorph import __version__
from otmorph.parameters import add_option
from otmorph.stages.logs import run_logged


def _synthetic_scan(arguments):
    from otmorph.stages.synthetic import generate_plant_scan

    return generate_plant_scan, {
        "times": arguments.times,
        "index": arguments.index,
        "preset": arguments.preset,
        "seed": arguments.seed,
        "labels": arguments.labels,
        "decay": arguments.decay,
        "output": arguments.output,
        "truth": arguments.truth,
        "displace": arguments.displace,
    }


def _synthetic_paint(arguments):
    from otmorph.stages.synthetic import generate_paint

    return generate_paint, {
        "model": arguments.model,
        "preset": arguments.preset,
        "seed": arguments.seed,
        "output": arguments.output,
    }


def _ingest_scan(arguments):
    from otmorph.stages.ingest import ingest_scan

    return ingest_scan, {
        "path": arguments.path,
        "labels": arguments.labels,
        "mesh_samples": arguments.mesh_samples,
        "columns": arguments.columns,
        "seed": arguments.seed,
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
    }


def _ingest_sequence(arguments):
    from otmorph.stages.ingest import ingest_sequence

    return ingest_sequence, {
        "scan_summaries": arguments.summaries,
        "times": arguments.times,
        "up_axis": arguments.up_axis,
        "labels": arguments.labels,
        "max_size_ratio": arguments.max_size_ratio,
        "output": arguments.output,
    }


def _paint_ingest(arguments):
    from otmorph.stages.ingest import ingest_paint

    return ingest_paint, {
        "path": arguments.path,
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
    }


def _paint_stats(arguments):
    from otmorph.io.flake_textures import FLAKE_TEXTURE_NAMES
    from otmorph.stages.paints import compute_paint_statistics

    folder = Path(arguments.output_directory)
    return compute_paint_statistics, {
        "flakes": arguments.flakes,
        "paint_summary": arguments.summary,
        "settings": {
            "max_clusters": arguments.max_clusters,
            "inverse_cdf_steps": arguments.inverse_cdf_steps,
            "random_size": arguments.random_size,
        },
        "seed": arguments.seed,
        "threads": arguments.threads,
        **{f"output_{name}": folder / "textures" / f"{name}.exr" for name in FLAKE_TEXTURE_NAMES},
        "output_summary": folder / "stats.json",
        "output_picture": folder / "comparison.png",
        "output_clusters": folder / "clusters.npz",
    }


def _paint_mix(arguments):
    from otmorph.stages.mixes import mix_paints

    folders = [Path(folder) for folder in arguments.paints]
    output = Path(arguments.output_directory)
    return mix_paints, {
        "names": [folder.name for folder in folders],
        "clusters": [folder / "stats" / "clusters.npz" for folder in folders],
        "ingests": [folder / "ingest" / "flakes.npz" for folder in folders],
        "paint_summaries": [folder / "ingest" / "paint.json" for folder in folders],
        "statistics_summaries": [folder / "stats" / "stats.json" for folder in folders],
        "random": folders[0] / "stats" / "textures" / "random.exr",
        "settings": {"solver": arguments.solver},
        "output_material": output / "material.npz",
        "output_summary": output / "material.json",
        **{
            f"output_{name}": output / "textures" / f"{name}.exr"
            for name in ("cdf", "inverse_cdf", "corners", "random", "color_tables")
        },
    }


def _paint_ramp(arguments):
    from otmorph.stages.mixes import mix_ramp

    return mix_ramp, {
        "material": arguments.material,
        "mode": arguments.mode,
        "output_picture": arguments.output,
    }


def _paint_realise(arguments):
    from otmorph.io.flake_textures import FLAKE_TEXTURE_NAMES
    from otmorph.stages.mixes import realise_mix

    output = Path(arguments.output_directory)
    return realise_mix, {
        **_mix_folder(Path(arguments.mix)),
        "weights": arguments.weights,
        "mode": arguments.mode,
        **{
            f"output_{name}": output / "textures" / f"{name}.exr"
            for name in (*FLAKE_TEXTURE_NAMES, "color_table")
        },
        "output_summary": output / "material.json",
    }


def _plant_export(arguments):
    from otmorph.config import export_settings
    from otmorph.stages.plant_export import export_plant_animation

    return export_plant_animation, {
        "sequence": arguments.sequence,
        "transports": arguments.transports,
        "segment_arrays": arguments.segments,
        "sequence_summary": arguments.sequence_summary,
        "align_summary": arguments.align_summary,
        "frames_per_time_unit": arguments.frames_per_time_unit,
        "settings": export_settings(
            {
                "units": arguments.units,
                "export": {
                    "meters_per_unit": arguments.meters_per_unit,
                    "point_width_factor": arguments.point_width_factor,
                    "colors": arguments.colors,
                },
            }
        ),
        "scan_arrays": arguments.scans,
        "output_usd": arguments.output,
        "output_summary": f"{arguments.output}.json",
    }


def _plant_render(arguments):
    from otmorph.stages.plant_render import render_plant_previews

    folder = Path(arguments.output_directory)
    return render_plant_previews, {
        "animation": arguments.animation,
        "width": arguments.width,
        "height": arguments.height,
        "output_frames": folder / "frames",
        "output_gif": folder / "animation.gif",
        "output_sheet": folder / "contact_sheet.png",
    }


def _paint_export(arguments):
    from otmorph.stages.material_export import export_mix_material, export_paint_material

    folder = Path(arguments.folder)
    outputs = {"output_usda": folder / "material.usda", "output_usdz": folder / "material.usdz"}
    textures = {name: folder / "textures" / f"{name}.exr" for name in ("cdf", "box_corners")}
    if arguments.ingest is None:  # a realised mix: material.json and the colour table are there
        textures["color_table"] = folder / "textures" / "color_table.exr"
        return export_mix_material, {
            "mix": arguments.name or folder.parent.parent.name,
            "realised_summary": folder / "material.json",
            "textures": textures,
            **outputs,
        }
    ingest = Path(arguments.ingest)
    return export_paint_material, {
        "paint": arguments.name or folder.parent.name,
        "ingest": ingest / "flakes.npz",
        "paint_summary": ingest / "paint.json",
        "statistics_summary": folder / "stats.json",
        "textures": textures,
        "output_color_table": folder / "textures" / "color_table.exr",
        **outputs,
    }


def _paint_render(arguments):
    from otmorph.stages.paint_render import render_mix, render_paint

    output = Path(arguments.output_directory)
    if arguments.mix:
        mix = Path(arguments.mix)
        return render_mix, {
            "mix": mix.name,
            **_mix_folder(mix),
            "mode": arguments.mode,
            "output_picture": output / "spheres.png",
        }
    return render_paint, {
        **_paint_folder(Path(arguments.paint)),
        "output_picture": output / "sphere.png",
        "output_summary": output / "shader_check.json",
    }


def _paint_viewer(arguments):
    from otmorph.stages.viewers import write_mix_viewer, write_paint_viewer

    if arguments.mix:
        mix = Path(arguments.mix)
        return write_mix_viewer, {
            "mix": mix.name,
            **_mix_folder(mix),
            "mode": arguments.mode,
            "weights": [arguments.weights] if arguments.weights else None,
            "output_page": arguments.output,
        }
    return write_paint_viewer, {
        **_paint_folder(Path(arguments.paint)),
        "output_page": arguments.output,
    }


def _mix_folder(mix: Path) -> dict:
    """A mix's material and summary, from a folder laid out like results/mixes/<mix>."""
    return {"material": mix / "material.npz", "mix_summary": mix / "material.json"}


def _paint_folder(paint: Path) -> dict:
    """The inputs of one paint's stages, from a folder laid out like results/paints/<paint>."""
    from otmorph.io.flake_textures import FLAKE_TEXTURE_NAMES

    return {
        "paint": paint.name,
        "statistics_summary": paint / "stats" / "stats.json",
        "textures": {
            name: paint / "stats" / "textures" / f"{name}.exr" for name in FLAKE_TEXTURE_NAMES
        },
        "paint_summary": paint / "ingest" / "paint.json",
        "ingest": paint / "ingest" / "flakes.npz",
    }


def _plant_viewer(arguments):
    from otmorph.stages.viewers import write_plant_viewer

    return write_plant_viewer, {
        "sequence": arguments.sequence,
        "transports": arguments.transports,
        "scan_arrays": arguments.scans,
        "times": arguments.times,
        "scan_names": arguments.scan_names or [Path(path).name for path in arguments.scans],
        "up_axis": arguments.up_axis,
        "max_points": arguments.viewer_points,
        "seed": arguments.seed,
        "output_page": arguments.output,
    }


def _align(arguments):
    from otmorph.stages.plants import align_sequence

    return align_sequence, {
        "scan_arrays": arguments.scans,
        "up_axis": arguments.up_axis,
        "method": arguments.method,
        "seed": arguments.seed,
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
        "on_failure": arguments.on_failure,
        "sequence_summary": arguments.sequence_summary,
        "output_picture": arguments.output_picture,
    }


def _segment(arguments):
    from otmorph.stages.plants import segment_scan

    root = arguments.root
    return segment_scan, {
        "aligned": arguments.aligned,
        "index": arguments.index,
        "labels": arguments.labels,
        "up_axis": arguments.up_axis,
        "settings": {
            **_settings(arguments, SEGMENT_SETTINGS),
            "contact_distance": arguments.contact_distance,
            "root": root,
        },
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
        "output_picture": arguments.output_picture,
        "skeleton_choice": arguments.skeleton_choice,
    }


# The segment parameters of unlabelled scans (options of segment and choose-skeleton).
SEGMENT_SETTINGS = (
    "k", "bifurcation_length", "bifurcation_unit", "voxel_fraction", "min_segment_fraction",
    "skeleton", "level_width", "bifurcation_rule",
)  # fmt: skip


def _settings(arguments, names) -> dict:
    """The config section of ``names`` (SEGMENT_SETTINGS, TRANSPORT_SETTINGS) from the options."""
    return {name: getattr(arguments, name) for name in names}


def _choose_skeleton(arguments):
    from otmorph.stages.plants import choose_sequence_skeleton

    return choose_sequence_skeleton, {
        "aligned": arguments.aligned,
        "labels": arguments.labels,
        "up_axis": arguments.up_axis,
        "settings": _settings(arguments, SEGMENT_SETTINGS),
        "output_summary": arguments.output_summary,
    }


def _ot_solve(arguments):
    from otmorph.stages.transport import solve_pair

    return solve_pair, {
        "segment_p": arguments.source,
        "segment_q": arguments.target,
        "match_arrays": arguments.match_arrays,
        "match_summary": arguments.match_summary,
        "settings": _settings(arguments, TRANSPORT_SETTINGS),
        "decay_mode": arguments.decay,
        "threads": arguments.threads,
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
    }


SKELETON_CHOICE_HELP = (
    "skeleton.json of choose-skeleton (the sequence's resolved skeleton; needed with "
    "--skeleton auto on unlabelled scans)"
)
TRANSPORT_SETTINGS = (
    "solver", "k", "epsilon_factor", "tolerance", "max_iterations", "prealign", "guide",
    "coarse_clusters", "pricing_epsilon_factor", "max_gap", "auto_points", "crossing_price",
)  # fmt: skip


def _add_transport_options(command) -> None:
    for name in TRANSPORT_SETTINGS:
        add_option(command, f"plants.transport.{name}")


def _frames(arguments):
    from otmorph.stages.transport import write_frames

    return write_frames, {
        "transports": arguments.transports,
        "scan_arrays": arguments.scans,
        "times": arguments.times,
        "frames_per_time_unit": arguments.frames_per_time_unit,
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
    }


def _evaluate(arguments):
    from otmorph.stages.evaluate import evaluate_sequence

    return evaluate_sequence, {
        "aligned": arguments.aligned,
        "align_summary": arguments.align_summary,
        "transports": arguments.transports,
        "times": arguments.times,
        "settings": _settings(arguments, TRANSPORT_SETTINGS),
        "up_axis": arguments.up_axis,
        "threads": arguments.threads,
        "truths": arguments.truths,
        "output_summary": arguments.output_summary,
        "output_picture": arguments.output_picture,
    }


def _hierarchy_match(arguments):
    from otmorph.stages.plants import match_pair

    return match_pair, {
        "segment_p": arguments.source,
        "segment_q": arguments.target,
        "pair": tuple(arguments.pair),
        "labels": arguments.labels,
        "up_axis": arguments.up_axis,
        "skeleton": arguments.skeleton,
        "skeleton_choice": arguments.skeleton_choice,
        "settings": {
            "consistent_labels": arguments.consistent_labels,
            "growth_points": arguments.growth_points,
            "decay": arguments.decay,
            "wasserstein_points": arguments.wasserstein_points,
            "rescue_factor": arguments.rescue_factor,
            "candidates": arguments.candidates,
        },
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
    }


def _check_config(arguments) -> int:
    """Print every problem of the config and its inputs once; 2 when there is any."""
    from otmorph.stages.check import check_project

    found = check_project(arguments.config)
    config, problems = found.config, found.problems
    for problem in problems:
        print(f"otmorph check-config: error: {problem}", file=sys.stderr)
    for note in found.notes:
        print(f"otmorph check-config: note: {note}")
    if problems:
        count = len(problems)
        print(f"{arguments.config}: {count} problem{'s' * (count > 1)}", file=sys.stderr)
        return 2
    print(
        f"{arguments.config}: valid ({len(config['plants'])} sequences, {len(config['paints'])} "
        f"paints, {len(config['mixes'])} mixes; every input read as the run will read it)"
    )
    return 0


def _params(arguments) -> int:
    """List the parameters (of a section) with their defaults, ranges and meanings."""
    from otmorph.parameters import format_table, parameters

    try:
        selected = parameters(arguments.section)
    except ValueError as error:
        print(f"otmorph params: error: {error}", file=sys.stderr)
        return 2
    print(format_table(selected))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="otmorph",
        description="Interpolate measured graphics data with optimal transport. Each "
        "subcommand runs one workflow stage on explicit files; `snakemake` runs them all.",
    )
    parser.add_argument("--version", action="version", version=f"otmorph {__version__}")
    parser.add_argument("--log", help="also write the stage's log to this file")
    commands = parser.add_subparsers(dest="command", required=True, metavar="<stage>")

    command = commands.add_parser(
        "synthetic-scan", help="write one scan of a synthetic growing plant (PLY + truth)"
    )
    command.add_argument(
        "--times",
        type=float,
        nargs="+",
        required=True,
        help="all scan times of the sequence, increasing",
    )
    command.add_argument("--index", type=int, required=True, help="which scan to write")
    add_option(command, "synthetic.plants.preset")
    add_option(command, "synthetic.plants.seed")
    add_option(command, "synthetic.plants.labels")
    add_option(command, "synthetic.plants.decay")
    add_option(command, "synthetic.plants.displace")
    command.add_argument("--output", required=True, help="PLY file to write")
    command.add_argument("--truth", required=True, help=".npz of noise-free points and labels")
    command.set_defaults(stage=_synthetic_scan)

    command = commands.add_parser("synthetic-paint", help="write a synthetic paint directory")
    add_option(command, "synthetic.paints.model")
    add_option(command, "synthetic.paints.preset")
    add_option(command, "synthetic.paints.seed")
    command.add_argument("--output", required=True, help="paint directory to write")
    command.set_defaults(stage=_synthetic_paint)

    command = commands.add_parser(
        "ingest-scan", help="validate one scan (PLY, PCD, XYZ/TXT, NPY/NPZ, mesh, part folder)"
    )
    command.add_argument("path")
    add_option(command, "plants.labels")
    add_option(command, "plants.mesh_samples")
    add_option(command, "plants.columns")
    add_option(command, "seed")
    command.add_argument("--output-arrays", required=True, help=".npz to write")
    command.add_argument("--output-summary", required=True, help=".json to write")
    command.set_defaults(stage=_ingest_scan)

    command = commands.add_parser(
        "ingest-sequence", help="combine ingested scan summaries into sequence.json"
    )
    command.add_argument("summaries", nargs="+", help="scan summaries in time order")
    command.add_argument("--times", type=float, nargs="+", required=True)
    add_option(command, "plants.up_axis")
    add_option(command, "plants.labels")
    add_option(command, "plants.max_size_ratio")
    command.add_argument("--output", required=True)
    command.set_defaults(stage=_ingest_sequence)

    command = commands.add_parser("paint-ingest", help="validate one paint directory")
    command.add_argument("path")
    command.add_argument("--output-arrays", required=True, help=".npz to write")
    command.add_argument("--output-summary", required=True, help=".json to write")
    command.set_defaults(stage=_paint_ingest)

    command = commands.add_parser(
        "paint-stats", help="statistical flake representation of an ingested paint"
    )
    command.add_argument("flakes", help="flakes.npz from paint-ingest")
    command.add_argument("summary", help="paint.json from paint-ingest")
    add_option(command, "paints.statistics.max_clusters")
    add_option(command, "paints.statistics.inverse_cdf_steps")
    add_option(command, "paints.statistics.random_size")
    add_option(command, "seed")
    command.add_argument("--threads", type=int, default=1, help="worker processes")
    command.add_argument(
        "--output-directory",
        required=True,
        help="gets textures/*.exr, stats.json, clusters.npz, comparison.png",
    )
    command.set_defaults(stage=_paint_stats)

    command = commands.add_parser(
        "paint-mix", help="the interpolatable material of two or more paints (one LP per slice)"
    )
    command.add_argument(
        "paints",
        nargs="+",
        help="per paint a folder laid out like the workflow's results/paints/<paint> "
        "(ingest/ and stats/); its name names the paint; the first is the source",
    )
    add_option(command, "mixes.solver")
    command.add_argument(
        "--output-directory", required=True, help="gets material.npz, material.json, textures/*.exr"
    )
    command.set_defaults(stage=_paint_mix)

    command = commands.add_parser(
        "paint-ramp", help="a picture of a mix ramp (t = -0.25 … 1.25) of the first two paints"
    )
    command.add_argument("material", help="material.npz from paint-mix")
    add_option(command, "mixes.mode")
    command.add_argument("--output", required=True, help=".png to write")
    command.set_defaults(stage=_paint_ramp)

    command = commands.add_parser(
        "paint-realise", help="one realised material of a mix at given weights"
    )
    command.add_argument("mix", help="a paint-mix output folder")
    command.add_argument(
        "--weights", type=float, nargs="+", required=True, help="one per paint, summing to 1"
    )
    add_option(command, "mixes.mode")
    command.add_argument(
        "--output-directory", required=True, help="gets material.json and textures/*.exr"
    )
    command.set_defaults(stage=_paint_realise)

    command = commands.add_parser(
        "align", help="align ingested scans of a sequence into the first one's frame (ICP)"
    )
    command.add_argument("scans", nargs="+", help="ingested scan .npz files in time order")
    add_option(command, "plants.up_axis")
    add_option(command, "plants.align.method")
    add_option(command, "plants.align.on_failure")
    command.add_argument(
        "--sequence-summary", help="ingest sequence.json (its sources name the scans in messages)"
    )
    command.add_argument("--output-picture", help="a .png of the aligned scans side by side")
    add_option(command, "seed")
    command.add_argument("--output-arrays", required=True, help="aligned .npz to write")
    command.add_argument("--output-summary", required=True, help=".json to write")
    command.set_defaults(stage=_align)

    command = commands.add_parser("segment", help="segment one aligned scan, with hierarchy")
    command.add_argument("aligned", help="aligned.npz of the sequence")
    command.add_argument("--index", type=int, required=True)
    add_option(command, "plants.labels")
    add_option(command, "plants.up_axis")
    for name in SEGMENT_SETTINGS:
        add_option(command, f"plants.segment.{name}")
    add_option(command, "plants.segment.contact_distance")
    add_option(command, "plants.segment.root")
    command.add_argument("--output-arrays", required=True)
    command.add_argument("--output-summary", required=True)
    command.add_argument("--output-picture", required=True, help="PNG to write")
    command.add_argument("--skeleton-choice", help=SKELETON_CHOICE_HELP)
    command.set_defaults(stage=_segment)

    command = commands.add_parser(
        "choose-skeleton", help="resolve segment.skeleton (auto) for a whole aligned sequence"
    )
    command.add_argument("aligned", help="aligned.npz of the sequence")
    add_option(command, "plants.labels")
    add_option(command, "plants.up_axis")
    for name in SEGMENT_SETTINGS:
        add_option(command, f"plants.segment.{name}")
    command.add_argument("--output-summary", required=True, help="skeleton.json to write")
    command.set_defaults(stage=_choose_skeleton)

    command = commands.add_parser("hierarchy-match", help="match the segments of two scans")
    command.add_argument("source", help="segment .npz of scan i")
    command.add_argument("target", help="segment .npz of scan j")
    command.add_argument("--pair", type=int, nargs=2, required=True, metavar=("I", "J"))
    add_option(command, "plants.labels")
    add_option(command, "plants.up_axis")
    add_option(command, "plants.match.consistent_labels")
    add_option(command, "plants.match.growth_points")
    add_option(command, "plants.match.decay")
    add_option(command, "plants.match.wasserstein_points")
    add_option(command, "plants.match.rescue_factor")
    add_option(command, "plants.match.candidates")
    add_option(command, "plants.segment.skeleton")
    command.add_argument("--skeleton-choice", help=SKELETON_CHOICE_HELP)
    command.add_argument("--output-arrays", required=True)
    command.add_argument("--output-summary", required=True)
    command.set_defaults(stage=_hierarchy_match)

    command = commands.add_parser(
        "ot-solve", help="transport within every matched segment pair of two scans"
    )
    command.add_argument("source", help="segment .npz of scan i")
    command.add_argument("target", help="segment .npz of scan j")
    command.add_argument("--match-arrays", required=True, help="hierarchy-match .npz")
    command.add_argument("--match-summary", required=True, help="hierarchy-match .json")
    _add_transport_options(command)
    add_option(command, "plants.match.decay")
    command.add_argument("--threads", type=int, default=1)
    command.add_argument("--output-arrays", required=True)
    command.add_argument("--output-summary", required=True)
    command.set_defaults(stage=_ot_solve)

    command = commands.add_parser(
        "frames", help="the animation frames of a sequence (positions, colours, opacity)"
    )
    command.add_argument(
        "--transports", nargs="+", required=True, help="ot-solve .npz per successive pair"
    )
    command.add_argument(
        "--scans", nargs="+", required=True, help="ingest scan .npz per scan (their colours)"
    )
    command.add_argument("--times", type=float, nargs="+", required=True, help="scan times")
    add_option(command, "plants.frames_per_time_unit")
    command.add_argument("--output-arrays", required=True, help="frames .npz to write")
    command.add_argument("--output-summary", required=True, help=".json to write")
    command.set_defaults(stage=_frames)

    command = commands.add_parser(
        "evaluate",
        help="leave-one-out: rebuild each interior scan from its neighbours, against the "
        "one-transport baseline",
    )
    command.add_argument("aligned", help="aligned.npz of the sequence")
    command.add_argument("--align-summary", required=True, help="align.json of the sequence")
    command.add_argument(
        "--transports", nargs="+", required=True, help="ot-solve .npz per pair of scans two apart"
    )
    command.add_argument("--times", type=float, nargs="+", required=True, help="scan times")
    add_option(command, "plants.up_axis")
    _add_transport_options(command)
    command.add_argument("--threads", type=int, default=1)
    command.add_argument(
        "--truths", nargs="+", help="synthetic scans' .truth.npz (noise-free points), per scan"
    )
    command.add_argument("--output-summary", required=True, help="evaluation .json to write")
    command.add_argument("--output-picture", required=True, help="evaluation .png to write")
    command.set_defaults(stage=_evaluate)

    command = commands.add_parser(
        "plant-export", help="the animation of a sequence as one USD points stage"
    )
    command.add_argument("--sequence", required=True, help="the name recorded in the file")
    command.add_argument("--sequence-summary", required=True, help="ingest sequence.json")
    command.add_argument(
        "--align-summary", required=True, help="align.json (the sequence's local origin)"
    )
    command.add_argument("--segments", nargs="+", required=True, help="segment .npz per scan")
    command.add_argument(
        "--transports", nargs="+", required=True, help="ot-solve .npz per successive pair"
    )
    add_option(command, "plants.frames_per_time_unit")
    add_option(command, "plants.units")
    add_option(command, "plants.export.meters_per_unit")
    add_option(command, "plants.export.point_width_factor")
    add_option(command, "plants.export.colors")
    command.add_argument(
        "--scans", nargs="+", help="ingest scan .npz per scan (their colours, for --colors scan)"
    )
    command.add_argument(
        "--output", required=True, help=".usdc or .usda to write (and <output>.json)"
    )
    command.set_defaults(stage=_plant_export)

    command = commands.add_parser(
        "plant-render", help="offscreen previews (frames, GIF, contact sheet) of a plant USD"
    )
    command.add_argument("animation", help="a plant-export .usdc/.usda")
    command.add_argument("--width", type=int, default=640)
    command.add_argument("--height", type=int, default=480)
    command.add_argument(
        "--output-directory", required=True, help="gets frames/, animation.gif, contact_sheet.png"
    )
    command.set_defaults(stage=_plant_render)

    command = commands.add_parser(
        "paint-export", help="a USD car-paint material (and .usdz) beside a texture bundle"
    )
    command.add_argument(
        "folder", help="a paint-stats output folder, or a paint-realise output folder"
    )
    command.add_argument(
        "--ingest", help="the paint's paint-ingest folder (flakes.npz, paint.json); "
        "leave out for a realised mix",
    )  # fmt: skip
    command.add_argument("--name", help="the paint's or mix's name (default: from the folder)")
    command.set_defaults(stage=_paint_export)

    command = commands.add_parser(
        "paint-render", help="spheres drawn with the car-paint shader (a paint, or a mix's row)"
    )
    source = command.add_mutually_exclusive_group(required=True)
    source.add_argument("--paint", help="a folder laid out like results/paints/<paint>")
    source.add_argument("--mix", help="a paint-mix output folder")
    add_option(command, "mixes.mode")
    command.add_argument("--output-directory", required=True)
    command.set_defaults(stage=_paint_render)

    command = commands.add_parser(
        "paint-viewer",
        help="a browser page (WebGL2) of a paint, or of a mix with its weights on sliders",
    )
    source = command.add_mutually_exclusive_group(required=True)
    source.add_argument("--paint", help="a folder laid out like results/paints/<paint>")
    source.add_argument("--mix", help="a paint-mix output folder")
    add_option(command, "mixes.mode")
    command.add_argument(
        "--weights", type=float, nargs="+", help="a mix's weights at start (default: equal)"
    )
    command.add_argument("--output", required=True, help=".html to write")
    command.set_defaults(stage=_paint_viewer)

    command = commands.add_parser(
        "plant-viewer", help="a browser page (WebGL2) of a sequence's animation, a time slider"
    )
    command.add_argument("--sequence", required=True, help="the name shown on the page")
    command.add_argument(
        "--transports", nargs="+", required=True, help="ot-solve .npz per successive pair"
    )
    command.add_argument(
        "--scans", nargs="+", required=True, help="ingest scan .npz per scan (their colours)"
    )
    command.add_argument("--times", type=float, nargs="+", required=True, help="scan times")
    command.add_argument(
        "--scan-names", nargs="+", help="shown at the scans' marks (default: the --scans names)"
    )
    add_option(command, "plants.up_axis")
    add_option(command, "plants.export.viewer_points")
    add_option(command, "seed")
    command.add_argument("--output", required=True, help=".html to write")
    command.set_defaults(stage=_plant_viewer)

    command = commands.add_parser(
        "check-config",
        help="every problem of a workflow config and its inputs, before a run (all at once)",
    )
    command.add_argument("config")
    command.set_defaults(direct=_check_config)

    command = commands.add_parser(
        "params", help="the config parameters with defaults, ranges and meanings"
    )
    command.add_argument(
        "section", nargs="?", help="only these: segment, plants.transport, paints, export …"
    )
    command.set_defaults(direct=_params)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    arguments = build_parser().parse_args(argv)
    if hasattr(arguments, "direct"):  # commands that report for themselves, not stages
        return arguments.direct(arguments)
    function, keywords = arguments.stage(arguments)
    try:
        run_logged(arguments.log, function, errors_to_stderr=False, **keywords)
    except ValueError as error:  # OtmorphError, and the parameter checks at every boundary
        print(f"otmorph {arguments.command}: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
