"""Georeferenced and millimetre-scale plants through the workflow, back out of the USD intact.

One plant, scanned three times, is run as a user would three ways: near the
origin, at UTM-like coordinates (x ≈ 512,300 m, y ≈ 5,412,300 m, where float32
steps by 0.5 m) and shrunk to 2 mm. The USD's world-space points (its double
translate applied to its float32 points) must equal the input scans' to 1e-6
of the plant's size; the animation and the previews must not depend on where
the plant stands.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy.spatial import cKDTree

from otmorph.io.artifacts import read_json, read_npz
from otmorph.io.images import read_image
from otmorph.io.ply import write_ply
from otmorph.io.usd import read_world_points
from otmorph.synthetic.organs import Organ, organ_scan
from tests.conftest import run_snakemake

pytestmark = pytest.mark.workflow

SIZE = 0.6  # metres: the plant's bounding-box diagonal, about
UTM = np.array([512300.0, 5412300.0, 200.0])
PLACEMENTS = {
    "local": (1.0, np.zeros(3)),
    "utm": (1.0, UTM),
    "millimetre": (2e-3 / SIZE, np.array([0.1, 0.2, 0.0])),
}
TIMES = (0.0, 1.0, 2.0)


DENSITY, NOISE = 25.0, 0.02
FRAMES_PER_TIME_UNIT = 4


def organs() -> list[Organ]:
    """A stem with three wide leaves that lengthen, rise and turn (organ time = scan time / 2)."""
    plant = [Organ("stem", "stem", length=(4.0, 6.0), width=0.3, elevation=(1.57, 1.57))]
    for index, azimuth in enumerate((0.3, 2.4, 4.5)):
        plant.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="stem",
                attach=0.4 + 0.25 * index,
                length=(2.0, 3.0),
                width=0.6,
                elevation=(0.2, 0.5),
                azimuth=(azimuth, azimuth + 0.3),
            )
        )
    return plant


def write_placed_sequences(folder) -> tuple[dict, dict, float]:
    """The plant's three scans, placed each way, as double PLY files and a user's config.

    Returns the config's ``plants`` block, the placed points per (placement, scan)
    and the scale from generator units to metres.
    """
    plant = organs()
    scans = [organ_scan(plant, t / 2, DENSITY, NOISE, seed=i)[0] for i, t in enumerate(TIMES)]
    scale = SIZE / np.linalg.norm(np.ptp(np.concatenate(scans), axis=0))
    plants, inputs = {}, {}
    for name, (shrink, offset) in PLACEMENTS.items():
        (folder / name).mkdir(exist_ok=True)
        entries = []
        for index, points in enumerate(scans):
            placed = points * scale * shrink + offset
            path = f"{name}/scan_{index}.ply"
            write_ply(folder / path, {axis: placed[:, i] for i, axis in enumerate("xyz")})
            entries.append({"path": path, "time": TIMES[index]})
            inputs[name, index] = placed
        plants[name] = {
            "align": "none",
            "frames_per_time_unit": FRAMES_PER_TIME_UNIT,
            "scans": entries,
        }
    return plants, inputs, scale


@pytest.fixture(scope="module")
def placed_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("georeferenced")
    plants, inputs, _ = write_placed_sequences(folder)
    (folder / "my.yaml").write_text(yaml.safe_dump({"plants": plants}))
    targets = [f"results/plants/{name}/animation.usdc" for name in PLACEMENTS]
    for name in ("local", "utm"):
        targets += [
            f"results/plants/{name}/frames/frames.npz",
            f"results/plants/{name}/render/contact_sheet.png",
        ]
    result = run_snakemake(folder, *targets, "--configfile", "my.yaml")
    assert result.returncode == 0, result.stderr[-3000:]
    return folder, inputs


def _distances(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Largest nearest-neighbour distance a → b and b → a."""
    return float(cKDTree(b).query(a)[0].max()), float(cKDTree(a).query(b)[0].max())


@pytest.mark.parametrize("name", list(PLACEMENTS))
def test_world_points_at_each_scan_equal_the_input(placed_run, name):
    folder, inputs = placed_run
    usd = folder / f"results/plants/{name}/animation.usdc"
    summary = read_json(folder / f"results/plants/{name}/animation.usdc.json")
    size = np.linalg.norm(np.ptp(inputs[name, 0], axis=0))
    origin = np.asarray(summary["local_origin"])
    if name == "utm":
        assert np.all(np.abs(origin - UTM) < SIZE)  # the offsets are small
    for scan in summary["scans"]:
        world = read_world_points(usd, scan["time_code"])
        expected = inputs[name, scan["index"]]
        assert max(_distances(world, expected)) <= 1e-6 * size


def test_animation_does_not_depend_on_where_the_plant_stands(placed_run):
    folder, _ = placed_run
    local = read_npz(folder / "results/plants/local/frames/frames.npz")
    utm = read_npz(folder / "results/plants/utm/frames/frames.npz")
    origin = {
        name: np.asarray(read_json(folder / f"results/plants/{name}/align/align.json")["origin"])
        for name in ("local", "utm")
    }
    names = sorted(key for key in local if key.startswith("positions_"))
    assert names == sorted(key for key in utm if key.startswith("positions_"))
    for key in names:
        assert local[key].dtype == np.float64
        here = local[key] + origin["local"]
        there = utm[key] + origin["utm"] - UTM
        assert max(_distances(here, there)) <= 1e-6 * SIZE
    usd = {name: folder / f"results/plants/{name}/animation.usdc" for name in ("local", "utm")}
    summary = read_json(folder / "results/plants/local/animation.usdc.json")
    middle = 0.5 * (summary["start_time_code"] + summary["end_time_code"])
    here = read_world_points(usd["local"], round(middle))
    there = read_world_points(usd["utm"], round(middle)) - UTM
    assert max(_distances(here, there)) <= 1e-6 * SIZE


def test_previews_do_not_depend_on_where_the_plant_stands(placed_run):
    folder, _ = placed_run
    local = read_image(folder / "results/plants/local/render/contact_sheet.png")
    utm = read_image(folder / "results/plants/utm/render/contact_sheet.png")
    assert local.shape == utm.shape
    drawn = np.any(local < 0.99, axis=2) & np.any(local > 0.01, axis=2)
    assert drawn.mean() > 0.005  # the plant shows
    assert np.mean(np.abs(local - utm)) < 1e-3
