"""``otmorph``: every workflow stage, runnable without Snakemake.

Each subcommand calls the same stage function as the workflow's script for
that rule. Errors in the input end with a one-line message naming the file
or parameter and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from otmorph import __version__
from otmorph.errors import OtmorphError
from otmorph.io.scans import LABEL_MODES
from otmorph.stages.logs import run_logged
from otmorph.synthetic.paints import PAINT_MODELS, PAINT_PRESETS
from otmorph.synthetic.plants import LABEL_MODES as SYNTHETIC_LABEL_MODES
from otmorph.synthetic.plants import PLANT_PRESETS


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
        "output": arguments.output,
    }


def _paint_ingest(arguments):
    from otmorph.stages.ingest import ingest_paint

    return ingest_paint, {
        "path": arguments.path,
        "output_arrays": arguments.output_arrays,
        "output_summary": arguments.output_summary,
    }


def _check_config(arguments):
    from otmorph.config import load_config, missing_inputs

    def check_config(path):
        config = load_config(path)
        missing = missing_inputs(config)
        if missing:
            key, missing_path = missing[0]
            raise OtmorphError(f"config key '{key}': path '{missing_path}' does not exist")
        print(
            f"{path}: valid ({len(config['plants'])} sequences, {len(config['paints'])} "
            f"paints, {len(config['mixes'])} mixes)"
        )

    return check_config, {"path": arguments.config}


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
    command.add_argument("--preset", choices=sorted(PLANT_PRESETS), default="ci")
    command.add_argument("--seed", type=int, default=0)
    command.add_argument("--labels", choices=SYNTHETIC_LABEL_MODES, default="consistent")
    command.add_argument("--decay", action="store_true", help="lose a leaf before the last scan")
    command.add_argument("--output", required=True, help="PLY file to write")
    command.add_argument("--truth", required=True, help=".npz of noise-free points and labels")
    command.set_defaults(stage=_synthetic_scan)

    command = commands.add_parser("synthetic-paint", help="write a synthetic paint directory")
    command.add_argument("--model", choices=sorted(PAINT_MODELS), required=True)
    command.add_argument("--preset", choices=sorted(PAINT_PRESETS), default="ci")
    command.add_argument("--seed", type=int, default=0)
    command.add_argument("--output", required=True, help="paint directory to write")
    command.set_defaults(stage=_synthetic_paint)

    command = commands.add_parser(
        "ingest-scan", help="validate one scan (PLY, PCD, XYZ/TXT, NPY/NPZ, mesh, part folder)"
    )
    command.add_argument("path")
    command.add_argument("--labels", choices=LABEL_MODES, default="none")
    command.add_argument("--mesh-samples", type=int, default=20000)
    command.add_argument("--seed", type=int, default=0)
    command.add_argument("--output-arrays", required=True, help=".npz to write")
    command.add_argument("--output-summary", required=True, help=".json to write")
    command.set_defaults(stage=_ingest_scan)

    command = commands.add_parser(
        "ingest-sequence", help="combine ingested scan summaries into sequence.json"
    )
    command.add_argument("summaries", nargs="+", help="scan summaries in time order")
    command.add_argument("--times", type=float, nargs="+", required=True)
    command.add_argument("--up-axis", choices=("x", "y", "z"), default="z")
    command.add_argument("--labels", choices=LABEL_MODES, default="none")
    command.add_argument("--output", required=True)
    command.set_defaults(stage=_ingest_sequence)

    command = commands.add_parser("paint-ingest", help="validate one paint directory")
    command.add_argument("path")
    command.add_argument("--output-arrays", required=True, help=".npz to write")
    command.add_argument("--output-summary", required=True, help=".json to write")
    command.set_defaults(stage=_paint_ingest)

    command = commands.add_parser(
        "check-config", help="validate a workflow config against the schema, and its paths"
    )
    command.add_argument("config")
    command.set_defaults(stage=_check_config)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    arguments = build_parser().parse_args(argv)
    function, keywords = arguments.stage(arguments)
    try:
        run_logged(arguments.log, function, **keywords)
    except OtmorphError as error:
        print(f"otmorph {arguments.command}: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
