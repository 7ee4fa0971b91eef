"""The environment files agree with the lock; every rule names an environment."""

import re

from tests.conftest import ROOT
from tools.write_conda_env import conda_environment

REQUIRED = (
    "snakemake",
    "numpy",
    "scipy",
    "pot",
    "pulp",
    "open3d",
    "trimesh",
    "usd-core",
    "pyrender",
    "openimageio",
    "pytest",
    "ruff",
    "snakefmt",
)


def test_lock_pins_every_named_dependency_exactly():
    pins = dict(
        line.split("==")
        for line in (ROOT / "requirements.lock").read_text().splitlines()
        if line.strip()
    )
    for name in REQUIRED:
        assert name in {key.lower() for key in pins}, name
    assert pins["snakemake"].startswith("9.")
    assert all(re.fullmatch(r"[0-9][0-9A-Za-z.+-]*", version) for version in pins.values())


def test_conda_environment_is_generated_from_the_lock():
    lock = (ROOT / "requirements.lock").read_text()
    assert (ROOT / "envs/otmorph.yaml").read_text() == conda_environment(lock)


def test_every_rule_names_an_environment():
    for rules in (ROOT / "workflow/rules").glob("*.smk"):
        text = rules.read_text()
        assert text.count("\nrule ") == text.count("conda:"), rules.name
