"""Golden checksums of every stage artifact of the default (synthetic ``ci``) run.

``python -m tests.goldens --update`` (or ``make goldens``) runs the workflow
in a temporary folder and rewrites this machine's golden file; review the
diff before committing it. ``tests/workflow/test_default_run.py`` runs the same
workflow and compares every artifact with them.

The same code, versions and seeds write other last bits on other CPUs where
numpy or OpenBLAS pick their kernels by instruction set at run time; otmorph
pins those kernels to x86-64-v3 (:mod:`otmorph.portable_kernels`), so AVX-512
and AVX2-only machines write the same bytes and ``ci.sha256`` serves both.
:func:`machine_fingerprint` hashes the results of those kernels on fixed
inputs, and ``ci.sha256`` names the fingerprint it was recorded under. A machine
that still rounds differently (no AVX2, another architecture, the pinning
turned off) is held to ``ci.<fingerprint>.sha256`` once one is recorded there
with ``make goldens``; until then it is compared with ``ci.sha256`` and the
failure lists its fingerprint and the checksums that differ.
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
GOLDEN_DIRECTORY = ROOT / "tests" / "goldens"
DEFAULT_GOLDEN_FILE = GOLDEN_DIRECTORY / "ci.sha256"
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


def machine_fingerprint() -> str:
    """12 hex digits that differ where numpy's or OpenBLAS's kernels round differently.

    The kernels the artifacts go through, on fixed inputs: numpy's SIMD-dispatched
    transcendental functions in float64 and float32, a pairwise sum, a small
    matrix product (OpenBLAS, below its threading threshold, so thread counts do
    not matter) and a symmetric eigendecomposition (LAPACK).
    """
    import hashlib

    import numpy as np

    values = np.linspace(-40.0, 40.0, 4099)
    positive = np.linspace(1e-3, 1e3, 4099)
    results = []
    for dtype in (np.float64, np.float32):
        x, p = values.astype(dtype), positive.astype(dtype)
        results += [np.sin(x), np.cos(x), np.tanh(x / 10), np.exp(x / 4), np.expm1(x / 40)]
        results += [np.log(p), np.log1p(p), np.sqrt(p), np.power(p, dtype(0.7))]
        results += [np.arctan2(x, x[::-1]), np.sum(x**2, keepdims=True)]
    square = np.sin(np.arange(64 * 64, dtype=np.float64)).reshape(64, 64)
    results += [square @ square, np.linalg.eigh(square + square.T)[0]]
    digest = hashlib.sha256()
    for result in results:
        digest.update(np.ascontiguousarray(result).tobytes())
    return digest.hexdigest()[:12]


def golden_file(fingerprint: str | None = None) -> Path:
    """This machine's golden file: its fingerprint's if recorded, else ``ci.sha256``."""
    fingerprinted = GOLDEN_DIRECTORY / f"ci.{fingerprint or machine_fingerprint()}.sha256"
    return fingerprinted if fingerprinted.exists() else DEFAULT_GOLDEN_FILE


def recorded_fingerprint(path: Path = DEFAULT_GOLDEN_FILE) -> str | None:
    """The machine fingerprint named in a golden file's header; None where it names none."""
    if not path.exists():
        return None
    first = path.read_text(encoding="utf-8").partition("\n")[0]
    words = first.split()
    if first.startswith("# machine fingerprint") and len(words) > 3:
        return words[3].rstrip(":")
    return None


def read_goldens() -> dict[str, str]:
    """Artifact path → sha256 from this machine's golden file (see :func:`golden_file`)."""
    goldens = {}
    for line in golden_file().read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            continue
        digest, relative = line.split(maxsplit=1)
        goldens[relative] = digest
    return goldens


def machine_description() -> str:
    """Fingerprint, numpy version and the SIMD levels numpy uses here, for headers and reports."""
    import numpy as np

    features = np._core._multiarray_umath.__cpu_features__
    found = " ".join(name for name in ("X86_V2", "X86_V3", "X86_V4") if features.get(name))
    return (
        f"machine fingerprint {machine_fingerprint()}: numpy {np.__version__}, SIMD {found or '-'}"
    )


def mismatch_report(goldens: dict[str, str], checksums: dict[str, str]) -> str:
    """What differs from the goldens, with this machine's checksums, ready to record."""
    differing = sorted(
        name for name in set(goldens) | set(checksums) if goldens.get(name) != checksums.get(name)
    )
    if not differing:
        return ""
    lines = [
        f"{len(differing)} artifacts differ from {golden_file().relative_to(ROOT)} "
        f"({len(goldens)} goldens) on this machine ({machine_description()}); its checksums:"
    ]
    lines += [f"{checksums.get(name, '-' * 64)}  {name}" for name in differing]
    return "\n".join(lines)


def write_goldens(checksums: dict[str, str]) -> Path:
    """Write ``checksums`` to this machine's golden file; returns its path.

    ``ci.sha256`` where this machine has its recorded fingerprint (or it names
    none), else ``ci.<fingerprint>.sha256``.
    """
    fingerprint = machine_fingerprint()
    recorded = recorded_fingerprint()
    path = (
        DEFAULT_GOLDEN_FILE
        if recorded in (None, fingerprint)
        else GOLDEN_DIRECTORY / f"ci.{fingerprint}.sha256"
    )
    header = f"# {machine_description()}"
    lines = [header] + [f"{digest}  {relative}" for relative, digest in sorted(checksums.items())]
    GOLDEN_DIRECTORY.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--update", action="store_true", help="rewrite the golden file")
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        run_default_workflow(Path(folder))
        checksums = artifact_checksums(Path(folder))
    if arguments.update:
        path = write_goldens(checksums)
        print(f"wrote {len(checksums)} checksums to {path.relative_to(ROOT)}")
        return
    report = mismatch_report(read_goldens(), checksums)
    print(report or f"all {len(checksums)} checksums match")
    sys.exit(1 if report else 0)


if __name__ == "__main__":
    main()
