"""Write envs/otmorph.yaml, the conda environment of every rule, from requirements.lock.

Run after changing the lock: ``python tools/write_conda_env.py``. A test
checks that the environment's pins equal the lock.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def conda_environment(lock_text: str) -> str:
    pins = [
        line.strip() for line in lock_text.splitlines() if line.strip() and not line.startswith("#")
    ]
    lines = [
        "# Generated from requirements.lock by tools/write_conda_env.py; do not edit.",
        "# The environment of every rule for `snakemake --sdm conda`.",
        "channels:",
        "  - conda-forge",
        "dependencies:",
        "  - python=3.11",
        "  - pip",
        "  - pip:",
    ]
    lines += [f"      - {pin}" for pin in pins]
    return "\n".join(lines) + "\n"


def main() -> None:
    lock = (ROOT / "requirements.lock").read_text(encoding="utf-8")
    (ROOT / "envs" / "otmorph.yaml").write_text(conda_environment(lock), encoding="utf-8")


if __name__ == "__main__":
    main()
