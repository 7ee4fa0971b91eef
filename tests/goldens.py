"""Golden checksums of every stage artifact of the default (synthetic ``ci``) run.

``python -m tests.goldens --update`` (or ``make goldens``) runs the workflow
in a temporary folder and rewrites ``tests/goldens/ci.sha256``; review the
diff before committing it. ``tests/workflow/test_default_run.py`` runs the same
workflow and compares every artifact with them.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from otmorph.io.artifacts import sha256_file

ROOT = Path(__file__).resolve().parents[1]
GOLDEN_FILE = ROOT / "tests" / "goldens" / "ci.sha256"
# Logs hold timings and Snakemake's bookkeeping is its own; everything else is an artifact.
EXCLUDED_TOP_FOLDERS = ("results/logs",)
# Offscreen renders (GL rasterisation may differ between Mesa builds) are checked by
# statistics in the tests instead: every .../render/... folder.
RENDERED_FOLDER = "/render/"
SNAKEMAKE_MARKERS = (".snakemake_timestamp",)


def run_snakemake(
    directory: Path, *arguments: str, cores: int = 2, timeout: int = 600, env: dict | None = None
):
    """Run our Snakefile with ``directory`` as working directory; returns the CompletedProcess.

    ``env`` adds to (or replaces) variables of this process's environment.
    """
    command = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--cores",
        str(cores),
        *arguments,
    ]
    return subprocess.run(
        command,
        cwd=directory,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        env=None if env is None else {**os.environ, **env},
    )


def run_default_workflow(directory: Path, cores: int = 2) -> None:
    """Run the default config's workflow with ``directory`` as working directory."""
    result = run_snakemake(
        directory, "--configfile", str(ROOT / "config.yaml"), "--quiet", cores=cores
    )
    if result.returncode != 0:
        raise RuntimeError(f"workflow failed ({result.returncode}):\n{result.stderr[-4000:]}")


def artifact_checksums(directory: Path) -> dict[str, str]:
    """sha256 of every artifact under ``results/`` and ``resources/``, by relative path."""
    checksums = {}
    for top in ("results", "resources"):
        for path in sorted((directory / top).rglob("*")):
            relative = path.relative_to(directory).as_posix()
            if (
                path.is_file()
                and not relative.startswith(EXCLUDED_TOP_FOLDERS)
                and RENDERED_FOLDER not in relative
                and path.name not in SNAKEMAKE_MARKERS
            ):
                checksums[relative] = sha256_file(path)
    return checksums


def read_goldens() -> dict[str, str]:
    goldens = {}
    for line in GOLDEN_FILE.read_text(encoding="utf-8").splitlines():
        digest, relative = line.split(maxsplit=1)
        goldens[relative] = digest
    return goldens


def write_goldens(checksums: dict[str, str]) -> None:
    lines = [f"{digest}  {relative}" for relative, digest in sorted(checksums.items())]
    GOLDEN_FILE.parent.mkdir(parents=True, exist_ok=True)
    GOLDEN_FILE.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--update", action="store_true", help="rewrite the golden file")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        run_default_workflow(Path(folder))
        checksums = artifact_checksums(Path(folder))
    if arguments.update:
        write_goldens(checksums)
        print(f"wrote {len(checksums)} checksums to {GOLDEN_FILE.relative_to(ROOT)}")
        return
    goldens = read_goldens()
    differing = sorted(
        k for k in set(goldens) | set(checksums) if goldens.get(k) != checksums.get(k)
    )
    print("\n".join(differing) if differing else f"all {len(goldens)} checksums match")
    sys.exit(1 if differing else 0)


if __name__ == "__main__":
    main()
