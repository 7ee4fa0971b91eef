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
