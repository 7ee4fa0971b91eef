"""The environment files agree with the lock; every rule names an environment."""

import re

import pytest
import yaml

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
        assert text.count("conda:") == text.count("        ENVIRONMENT\n"), rules.name


@pytest.mark.parametrize("name", ["Dockerfile", "otmorph.def"])
def test_container_definitions_install_the_lock_and_the_system_libraries(name):
    """What can be checked without a container engine: the recipe's parts and pins."""
    text = (ROOT / "containers" / name).read_text()
    if name == "Dockerfile":
        instructions = [line for line in text.splitlines() if line and not line.startswith("#")]
        assert instructions[0] == "FROM debian:12-slim"
    else:
        assert "Bootstrap: docker" in text and "From: debian:12-slim" in text
        for section in ("%files", "%environment", "%post", "%test"):
            assert section in text, section
    assert "--no-deps -r /src/otmorph/requirements.lock" in text
    for package in ("libusb-1.0-0", "libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libosmesa6"):
        assert package in text, package
    # the same pip and setuptools as the Makefile
    makefile = (ROOT / "Makefile").read_text()
    for pin in re.findall(r"(pip==[0-9.]+|setuptools==[0-9.]+)", makefile):
        assert pin in text, pin


def test_the_slurm_profile_names_the_executor_and_a_status_command_that_works_without_accounting():
    profile = yaml.safe_load((ROOT / "workflow/profiles/slurm/config.yaml").read_text())
    assert profile["executor"] == "slurm"
    assert profile["slurm-status-command"] == "squeue"
    # 3 × the first-check delay below slurm's default MinJobAge (300 s)
    assert 3 * profile["slurm-init-seconds-before-status-checks"] < 300
    assert {"mem_mb", "runtime"} <= set(profile["default-resources"])


OFFSCREEN_SCRIPT = """
import numpy as np
if not hasattr(np, "infty"):  # numpy 2 removed it; pyrender still uses it
    np.infty = np.inf
import pyrender
import trimesh
scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 1.0])
scene.add(pyrender.Mesh.from_trimesh(trimesh.creation.icosphere(radius=1.0)))
pose = np.eye(4)
pose[2, 3] = 3.0
scene.add(pyrender.PerspectiveCamera(yfov=1.0, aspectRatio=1.0), pose=pose)
scene.add(pyrender.DirectionalLight(intensity=3.0), pose=pose)
color, depth = pyrender.OffscreenRenderer(64, 64).render(scene)
print((depth > 0).mean())
"""


def test_offscreen_egl_rendering_works():
    """The set-up's EGL libraries let pyrender draw without a display."""
    import os
    import subprocess
    import sys

    environment = {**os.environ, "PYOPENGL_PLATFORM": "egl"}
    result = subprocess.run(
        [sys.executable, "-c", OFFSCREEN_SCRIPT],
        capture_output=True,
        text=True,
        env=environment,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    covered = float(result.stdout.split()[-1])
    # a unit sphere 3 units away under a 1 rad field of view: its disc fills ~35 % of the frame
    assert 0.25 < covered < 0.45
