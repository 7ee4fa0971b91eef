"""The bad-input catalogue, run through `snakemake` as a user meets it.

Every scan and paint case lives in one project beside valid sequences, paints
and a mix, run once with ``--keep-going``. A refused case must name its file,
what was expected and what was found, in the output and in its rule's log,
and leave none of that rule's outputs; an accepted edge case must complete
with the property it is about. The valid inputs' artifacts must equal, byte
for byte, those of a run that never saw the bad ones. Config cases are
refused before anything runs.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml

from otmorph.io.artifacts import read_json, read_npz
from otmorph.io.images import write_exr, write_png
from otmorph.io.paints import write_paint_directory
from otmorph.io.ply import ply_bytes
from otmorph.paints.color import linear_rgb_to_lab
from otmorph.synthetic.paints import synthetic_paint
from tests.conftest import run_snakemake
from tests.goldens import SNAKEMAKE_MARKERS, artifact_checksums
from tests.io.foreign_files import write_las, write_ply_mesh

pytestmark = pytest.mark.workflow

POINTS = 100
VALID_SEQUENCES = ("good",)
VALID_PAINTS = ("good", "good2")
VALID_MIXES = ("good_mix",)


def _cloud(rng, count=POINTS) -> np.ndarray:
    return rng.normal(size=(count, 3))


def _ply(points: np.ndarray) -> bytes:
    points = points.astype(np.float32)
    return ply_bytes({"x": points[:, 0], "y": points[:, 1], "z": points[:, 2]})


@dataclass(frozen=True)
class ScanCase:
    """A sequence of two scans; ``second`` writes scan 1 (and may rewrite scan 0)."""

    second: Callable[[Path, np.random.Generator, np.ndarray], str]
    message: str | None  # None: accepted, then ``check`` holds
    stage: str = "ingest_scan"  # which rule refuses it
    check: Callable[[Path], None] | None = None
    labels: str = "none"
    align: str | dict = "none"  # most cases are about reading files, not aligning random clouds
    columns: list[str] | None = None


def _text(name: str, content: str) -> Callable:
    def write(sequence: Path, rng, first) -> str:
        (sequence / name).write_text(content)
        return name

    return write


def _bytes(name: str, content: Callable[[np.random.Generator], bytes]) -> Callable:
    def write(sequence: Path, rng, first) -> str:
        (sequence / name).write_bytes(content(rng))
        return name

    return write


def _points(name: str, content: Callable[[np.random.Generator, np.ndarray], np.ndarray]):
    def write(sequence: Path, rng, first) -> str:
        np.savetxt(sequence / name, content(rng, first))
        return name

    return write


def _labelled(sequence: Path, rng, first) -> str:
    # both scans carry a label column with one value: one segment each, matched to each other
    np.savetxt(sequence / "0.xyz", np.column_stack([first, np.zeros(POINTS)]))
    np.savetxt(sequence / "1.xyz", np.column_stack([_cloud(rng), np.zeros(POINTS)]))
    return "1.xyz"


def _intensity_and_labels(sequence: Path, rng, first) -> str:
    # a LiDAR-style export: x y z intensity label, the columns named in the config
    for name, cloud in (("0.xyz", first), ("1.xyz", _cloud(rng))):
        labels = (cloud[:, 2] > 0).astype(int)
        intensity = rng.uniform(0, 4000, len(cloud))
        np.savetxt(sequence / name, np.column_stack([cloud, intensity, labels]))
    return "1.xyz"


def _check_intensity_and_labels(sequence: Path) -> None:
    scan = read_npz(sequence / "ingest/scan_001.npz")
    assert scan["points"].shape == (POINTS, 3)
    assert set(np.unique(scan["labels"]).tolist()) == {0, 1}  # column 5, not the intensity
    assert (sequence / "animation.usdc").is_file()


def _faceless_ply(rng) -> bytes:
    points = _cloud(rng).astype(np.float32)
    header, body = _ply(points).split(b"end_header\n", 1)
    return header + b"element face 0\nproperty list uchar int vertex_indices\nend_header\n" + body


def _check_identical(sequence: Path) -> None:
    # the same scan twice: every match costs nothing and every frame is the scan
    transport = read_json(sequence / "transport/000_001.json")
    assert sum(match["cost"] for match in transport["matches"]) < 1e-20
    frames = read_npz(sequence / "frames/frames.npz")
    scan = read_npz(sequence / "ingest/scan_000.npz")["points"]
    expected = scan[np.lexsort(scan.T)]
    positions = [frames[name] for name in sorted(frames) if name.startswith("positions_")]
    assert len(positions) >= 3
    for frame in positions:
        np.testing.assert_allclose(frame[np.lexsort(frame.T)], expected, atol=1e-6)


def _check_far_apart(sequence: Path) -> None:
    # 10 km away: the alignment brings scan 1 back onto scan 0 (within the clouds' size)
    aligned = read_npz(sequence / "align/aligned.npz")
    first, second = (aligned[name] for name in sorted(aligned) if name.startswith("points"))
    assert np.linalg.norm(first.mean(axis=0) - second.mean(axis=0)) < 2.0
    assert (sequence / "animation.usdc").is_file()


def _check_one_label(sequence: Path) -> None:
    for index in ("000", "001"):
        assert read_json(sequence / f"segment/scan_{index}.json")["segments"] == 1
    match = read_json(sequence / "match/000_001.json")
    assert [entry["kind"] for entry in match["matches"]] == ["matched"]
    assert (sequence / "animation.usdc").is_file()


def _check_faceless_ply(sequence: Path) -> None:
    # a PLY with an empty face element is a point cloud: its vertices are the scan
    assert read_json(sequence / "ingest/scan_001.json")["points"] == POINTS
    assert (sequence / "animation.usdc").is_file()


def _stem_then_ball(sequence: Path, rng, first) -> str:
    # not one plant: a thin upright stem, then a ball; no rigid motion lays one on the other
    heights = rng.uniform(0.0, 2.0, (POINTS, 1))
    stem = np.column_stack([rng.normal(0, 0.02, (POINTS, 2)), heights])
    np.savetxt(sequence / "0.xyz", stem)
    ball = rng.normal(size=(POINTS, 3))
    np.savetxt(sequence / "1.xyz", ball / np.linalg.norm(ball, axis=1, keepdims=True) + [0, 0, 1])
    return "1.xyz"


def _check_alignment_warned(sequence: Path) -> None:
    # align.on_failure: warn goes on, and says so in the artifact and the USD
    from pxr import Usd

    (_, second) = read_json(sequence / "align/align.json")["scans"]
    assert not second["accepted"] and second["route"] in ("up-axis turns", "global search")
    assert second["warning"].startswith("ICP rejected on every route")
    stage = Usd.Stage.Open(str(sequence / "animation.usdc"))
    warned = stage.GetRootLayer().customLayerData["otmorph"]["alignmentWarnings"]
    assert warned == {"001": second["warning"]}


def _mesh_faces(name: str, faces: list[list[int]], declared: int | None = None) -> Callable:
    def write(sequence: Path, rng, first) -> str:
        corners = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
        vertices = {axis: corners[:, i] for i, axis in enumerate("xyz")}
        write_ply_mesh(sequence / name, vertices, faces)
        if declared is not None:
            data = (sequence / name).read_bytes()
            count = f"element face {len(faces)}\n".encode()
            (sequence / name).write_bytes(
                data.replace(count, f"element face {declared}\n".encode())
            )
        return name

    return write


def _empty_las(sequence: Path, rng, first) -> str:
    write_las(sequence / "1.las", np.zeros((0, 3)))
    return "1.las"


def _laz(sequence: Path, rng, first) -> str:
    write_las(sequence / "1.laz", _cloud(rng) + 1000.0)
    return "1.laz"


# The catalogue runs as on a machine whose LAZ backend is missing: a module on PYTHONPATH
# that fails to import as lazrs does when it is not installed.
_NO_LAZ_BACKEND = "raise ModuleNotFoundError(\"No module named 'lazrs'\", name='lazrs')\n"


SCAN_CASES: dict[str, ScanCase] = {
    "empty_file": ScanCase(_text("1.xyz", ""), "scan file is empty (0 bytes)"),
    "one_point": ScanCase(
        _text("1.xyz", "1 2 3\n"),
        "expected at least 3 distinct points (the fewest an alignment and a segment's shape "
        "are defined by), found 1 points, 1 of them distinct",
    ),
    "duplicates_only": ScanCase(
        _text("1.xyz", "1 2 3\n" * 50),
        "expected at least 3 distinct points (the fewest an alignment and a segment's shape "
        "are defined by), found all 50 points coincide at [1.0, 2.0, 3.0]",
    ),
    "non_finite": ScanCase(
        _text("1.xyz", "0 0 0\n1 nan 2\n3 4 inf\n5 5 5\n"),
        "2 of 4 points have non-finite coordinates (NaN or infinity), first at point 1",
    ),
    "wrong_columns": ScanCase(
        _text("1.xyz", "0 0 0 1 2\n"),
        "expected 3 (x y z), 4 (x y z label), 6 (x y z r g b) "
        "or 7 (x y z r g b label) columns, found 5",
    ),
    "truncated_ply": ScanCase(
        _bytes("1.ply", lambda rng: _ply(_cloud(rng, 50))[:-100]), "truncated PLY"
    ),
    "header_lies": ScanCase(
        _bytes(
            "1.ply",
            lambda rng: _ply(_cloud(rng)).replace(b"element vertex 100", b"element vertex 80"),
        ),
        "PLY header declares 80 vertices but the file holds 240 more bytes of data than that",
    ),
    "unknown_ply_type": ScanCase(
        _bytes(
            "1.ply",
            lambda rng: (
                b"ply\nformat binary_little_endian 1.0\nelement vertex 5\n"
                b"property flaot x\nend_header\n"
            ),
        ),
        "unsupported property",
    ),
    "mesh_without_faces": ScanCase(
        _text("1.obj", "".join(f"v {i} {i % 3} {i % 5}\n" for i in range(20))),
        "mesh has no faces; cannot sample its surface",
    ),
    "other_units": ScanCase(
        _points("1.xyz", lambda rng, first: first * 1000.0),
        "a size ratio of 1e+03 to scan 0 (scans/other_units/0.xyz), bounding-box diagonals "
        "7785 and 7.785; expected at most max_size_ratio = 10. Are both scans in the same units?",
        stage="ingest_sequence",
    ),
    "identical_scans": ScanCase(
        _points("1.xyz", lambda rng, first: first), None, check=_check_identical
    ),
    "far_apart": ScanCase(
        _points("1.xyz", lambda rng, first: _cloud(rng) + 1e4),
        None,
        check=_check_far_apart,
        align={"on_failure": "warn"},  # two random clouds: aligned or not, brought together
    ),
    "not_one_plant": ScanCase(
        _stem_then_ball,
        "cannot be aligned onto scan 0 (scans/not_one_plant/0.xyz): ICP rejected on every "
        "route (up-axis turns, global search)",
        stage="align",
        align="icp",
    ),
    "not_one_plant_warned": ScanCase(
        _stem_then_ball, None, check=_check_alignment_warned, align={"on_failure": "warn"}
    ),
    "one_label": ScanCase(_labelled, None, check=_check_one_label, labels="column"),
    "named_columns": ScanCase(
        _intensity_and_labels,
        None,
        check=_check_intensity_and_labels,
        labels="column",
        columns=["x", "y", "z", "intensity", "label"],
    ),
    "columns_miscounted": ScanCase(
        _intensity_and_labels,
        "'columns: ['x', 'y', 'z', 'label']' names 4 columns, the file has 5",
        stage="ingest_scan",
        labels="column",
        columns=["x", "y", "z", "label"],
    ),
    "ply_without_faces": ScanCase(_bytes("1.ply", _faceless_ply), None, check=_check_faceless_ply),
    "ply_more_faces_than_held": ScanCase(
        _mesh_faces("1.ply", [[0, 1, 2], [1, 3, 2]], declared=3),
        "truncated PLY: header declares 3 faces, but the file ends within face 2",
    ),
    "ply_index_out_of_range": ScanCase(
        _mesh_faces("1.ply", [[0, 1, 2, 3], [1, 7, 2]]),
        "face 1 refers to vertex 7; expected indices 0 to 3 (the file declares 4 vertices)",
    ),
    "las_without_points": ScanCase(_empty_las, "LAS file holds no points (its header counts 0)"),
    "laz_without_backend": ScanCase(
        _laz,
        "LAZ-compressed points, but no LAZ backend is installed; expected lazrs (in otmorph's "
        "requirements.lock: rerun 'make setup', or 'pip install lazrs') or laszip",
    ),
}


@dataclass(frozen=True)
class PaintCase:
    edit: Callable[[Path, object], str]  # returns the file the message names
    message: str | None
    check: Callable[[Path], None] | None = None


def _remove_slice(paint: Path, measurement) -> str:
    (paint / "flakes/0003.exr").unlink()
    return "flakes"


def _extra_slice(paint: Path, measurement) -> str:
    write_exr(paint / "flakes/0006.exr", measurement.flakes[0])
    return "flakes"


def _resize_slice(paint: Path, measurement) -> str:
    write_exr(paint / "flakes/0002.exr", np.zeros((40, 96, 3)))
    return "flakes/0002.exr"


def _nan_pixels(paint: Path, measurement) -> str:
    pixels = measurement.flakes[2].copy()
    pixels[3, 4, 1] = np.nan
    pixels[10, 10] = np.inf
    write_exr(paint / "flakes/0002.exr", pixels)
    return "flakes/0002.exr"


def _negative_pixel(paint: Path, measurement) -> str:
    pixels = measurement.flakes[2].copy()
    pixels[3, 4, 1] = -0.01
    write_exr(paint / "flakes/0002.exr", pixels)
    return "flakes/0002.exr"


def _png_slice(paint: Path, measurement) -> str:
    (paint / "flakes/0003.exr").unlink()
    write_png(paint / "flakes/0003.png", measurement.flakes[3])
    return "flakes/0003.png"


def _png_named_exr(paint: Path, measurement) -> str:
    write_png(paint / "picture.png", measurement.flakes[3])
    (paint / "picture.png").replace(paint / "flakes/0003.exr")
    return "flakes/0003.exr"


def _black_slice(paint: Path, measurement) -> str:
    write_exr(paint / "flakes/0002.exr", np.zeros((96, 96, 3)))
    return ""


SINGLE_COLOUR = (0.2, 0.1, 0.05)


def _single_colour_slice(paint: Path, measurement) -> str:
    write_exr(paint / "flakes/0002.exr", np.broadcast_to(SINGLE_COLOUR, (96, 96, 3)))
    return ""


def _slice_clusters(paint: Path, slice_index: int) -> dict[str, np.ndarray]:
    table = read_npz(paint / "stats/clusters.npz")
    rows = slice(*table["row_offsets"][slice_index : slice_index + 2])  # level 0
    return {name: table[name][rows] for name in ("probabilities", "low", "high")}


def _check_black(paint: Path) -> None:
    # one cluster, a point at L* = a* = b* = 0, holding every pixel; the mix with it runs
    clusters = _slice_clusters(paint, 2)
    assert clusters["probabilities"].tolist() == [1.0]
    np.testing.assert_allclose(clusters["low"], 0.0, atol=1e-9)
    np.testing.assert_allclose(clusters["high"], 0.0, atol=1e-9)


def _check_single_colour(paint: Path) -> None:
    clusters = _slice_clusters(paint, 2)
    assert clusters["probabilities"].tolist() == [1.0]
    lab = linear_rgb_to_lab(np.float32(SINGLE_COLOUR).astype(np.float64)[None])
    np.testing.assert_allclose(clusters["low"], lab, atol=1e-3)
    np.testing.assert_allclose(clusters["high"], lab, atol=1e-3)


PAINT_CASES: dict[str, PaintCase] = {
    "missing_slice": PaintCase(
        _remove_slice, "the slice grid needs 6 slices 0000.exr..0005.exr; missing 0003.exr"
    ),
    "extra_slice": PaintCase(
        _extra_slice, "unexpected slices beyond the grid 0006.exr; the grid has 6 slices"
    ),
    "slice_sizes": PaintCase(
        _resize_slice, "slice is 96×40, but 0000.exr is 96×96; all slices must match"
    ),
    "nan_pixels": PaintCase(
        _nan_pixels,
        "4 pixel values are NaN or infinite, the first at pixel (x 4, y 3); "
        "expected finite linear RGB",
    ),
    "negative_pixel": PaintCase(
        _negative_pixel,
        "1 pixel values are negative (minimum -0.01, the first at pixel (x 4, y 3)); "
        "expected ≥ 0 linear RGB",
    ),
    "png_slice": PaintCase(
        _png_slice, "flake slices must be float OpenEXR files named 0003.exr; found 0003.png"
    ),
    "png_named_exr": PaintCase(
        _png_named_exr,
        "expected floating-point pixels (OpenEXR half or float, linear RGB), "
        "found png with uint8 pixels",
    ),
    "black_slice": PaintCase(_black_slice, None, check=_check_black),
    "single_colour_slice": PaintCase(_single_colour_slice, None, check=_check_single_colour),
}

# paints with another angle grid (same slice count) are refused by the mix, not alone
OTHER_GRID_PAINT = "other_grid"
MIX_CASES = {
    "grids": (
        ["good", OTHER_GRID_PAINT],
        "paints 'good' (paints/good/paint.yaml) and 'other_grid' (other_grid/paint.yaml): "
        "expected the same slice grid to mix them, found num_thetaF 4 and 3",
    ),
    "dark": (["good", "black_slice"], None),
}


def _valid_project(folder: Path) -> dict:
    """The valid inputs every run holds: one sequence, two paints and their mix."""
    rng = np.random.default_rng(20261214)
    (folder / "good").mkdir()
    for day in range(2):
        np.savetxt(folder / "good" / f"{day}.xyz", _cloud(rng))
    write_paint_directory(folder / "paints/good", synthetic_paint("weak_blue", "ci", seed=4))
    write_paint_directory(folder / "paints/good2", synthetic_paint("sparkling_brown", "ci", seed=5))
    return {
        "plants": {
            "good": {
                # two random clouds: ICP may or may not take them, either way the run goes on
                "align": {"on_failure": "warn"},
                "scans": [
                    {"path": "good/0.xyz", "time": 0.0},
                    {"path": "good/1.xyz", "time": 1.0},
                ],
            }
        },
        "paints": {name: {"path": f"paints/{name}"} for name in VALID_PAINTS},
        "mixes": {"good_mix": {"paints": list(VALID_PAINTS), "weights": [[0.5, 0.5]]}},
    }


def _add_cases(folder: Path, config: dict) -> dict[str, str]:
    """Write every scan and paint case beside the valid project; the file each names."""
    rng = np.random.default_rng(7)
    files = {}
    for name, case in SCAN_CASES.items():
        sequence = folder / "scans" / name
        sequence.mkdir(parents=True)
        first = _cloud(rng)
        np.savetxt(sequence / "0.xyz", first)
        second = case.second(sequence, rng, first)
        files[name] = f"scans/{name}/{second}"
        config["plants"][name] = {
            "labels": case.labels,
            "align": case.align,
            "columns": case.columns,
            "scans": [
                {"path": f"scans/{name}/0.xyz", "time": 0.0},
                {"path": files[name], "time": 1.0},
            ],
        }
    measurement = synthetic_paint("weak_blue", "ci", seed=4)
    for name, case in PAINT_CASES.items():
        write_paint_directory(folder / name, measurement)
        named = case.edit(folder / name, measurement)
        files[name] = f"{name}/{named}" if named else name
        config["paints"][name] = {"path": name}
    write_paint_directory(folder / OTHER_GRID_PAINT, measurement)
    parameters = folder / OTHER_GRID_PAINT / "paint.yaml"
    document = yaml.safe_load(parameters.read_text())
    document["slice_grid"]["num_thetaF"] = 3  # rows of 3, 2, 1 slices: still 6 slices
    parameters.write_text(yaml.safe_dump(document))
    config["paints"][OTHER_GRID_PAINT] = {"path": OTHER_GRID_PAINT}
    for name, (paints, _) in MIX_CASES.items():
        config["mixes"][name] = {"paints": paints, "weights": [[0.5, 0.5]]}
    return files


def _valid_checksums(folder: Path) -> dict[str, str]:
    prefixes = tuple(
        [f"results/plants/{name}/" for name in VALID_SEQUENCES]
        + [f"results/paints/{name}/" for name in VALID_PAINTS]
        + [f"results/mixes/{name}/" for name in VALID_MIXES]
    )
    return {
        path: digest
        for path, digest in artifact_checksums(folder).items()
        if path.startswith(prefixes)
    }


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The valid project alone."""
    folder = tmp_path_factory.mktemp("reference")
    (folder / "c.yaml").write_text(yaml.safe_dump(_valid_project(folder)))
    result = run_snakemake(folder, "--configfile", "c.yaml")
    assert result.returncode == 0, result.stderr[-3000:]
    return _valid_checksums(folder)


def write_catalogue(folder: Path) -> tuple[dict[str, str], Path]:
    """The valid project, every case beside it and ``c.yaml``; the files the cases name, and a
    folder to put on PYTHONPATH for a machine without a LAZ backend."""
    config = _valid_project(folder)
    files = _add_cases(folder, config)
    (folder / "c.yaml").write_text(yaml.safe_dump(config))
    stub = folder / "no_laz_backend"
    stub.mkdir()
    (stub / "lazrs.py").write_text(_NO_LAZ_BACKEND)
    return files, stub


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory):
    """The valid project with every case beside it, run once with --keep-going."""
    folder = tmp_path_factory.mktemp("catalogue")
    files, stub = write_catalogue(folder)
    result = run_snakemake(
        folder,
        "--configfile",
        "c.yaml",
        "--keep-going",
        timeout=900,
        env={
            "PYTHONPATH": os.pathsep.join(filter(None, [str(stub), os.environ.get("PYTHONPATH")]))
        },
    )
    return folder, files, result, result.stdout + result.stderr


def test_the_run_fails_and_leaves_no_temporary_files(catalogue):
    folder, _, result, output = catalogue
    assert result.returncode != 0
    assert "At least one job did not complete successfully" in output
    hidden = [p for p in (folder / "results").rglob(".*") if p.name not in SNAKEMAKE_MARKERS]
    assert not hidden


def test_valid_inputs_are_complete_and_byte_identical_to_a_run_without_the_bad_ones(
    catalogue, reference
):
    folder, *_ = catalogue
    beside_bad_ones = _valid_checksums(folder)
    assert len(reference) > 30
    assert beside_bad_ones == reference


def _assert_refused(output: str, message: str, log: Path, outputs: list[Path]) -> None:
    """``message`` in Snakemake's output and in the rule's log; none of ``outputs`` exists."""
    assert message in output, output[-3000:]
    assert message in log.read_text()
    left = [path for path in outputs if path.exists()]
    assert not left


_STAGE_LOGS = {
    "ingest_scan": "ingest/scan_001.log",
    "ingest_sequence": "ingest/sequence.log",
    "align": "align.log",
}


def _scan_outputs(stage: str) -> list[str]:
    outputs = ["align/aligned.npz", "align/align.json", "segment/scan_000.npz"]
    if stage != "align":
        outputs.append("ingest/sequence.json")
    if stage == "ingest_scan":
        outputs += ["ingest/scan_001.npz", "ingest/scan_001.json"]
    return outputs


@pytest.mark.parametrize("case", sorted(SCAN_CASES))
def test_scan_case(catalogue, case):
    folder, files, _, output = catalogue
    scan_case = SCAN_CASES[case]
    sequence = folder / "results/plants" / case
    if scan_case.message is None:
        scan_case.check(sequence)
        return
    log = _STAGE_LOGS[scan_case.stage]
    _assert_refused(
        output,
        f"{files[case]}: {scan_case.message}",
        folder / "results/logs/plants" / case / log,
        [sequence / name for name in _scan_outputs(scan_case.stage)],
    )


@pytest.mark.parametrize("case", sorted(PAINT_CASES))
def test_paint_case(catalogue, case):
    folder, files, _, output = catalogue
    paint_case = PAINT_CASES[case]
    results = folder / "results/paints" / case
    if paint_case.message is None:
        paint_case.check(results)
        return
    _assert_refused(
        output,
        f"{files[case]}: {paint_case.message}",
        folder / "results/logs/paints" / case / "ingest.log",
        [results / "ingest/flakes.npz", results / "ingest/paint.json", results / "stats"],
    )


@pytest.mark.parametrize("case", sorted(MIX_CASES))
def test_mix_case(catalogue, case):
    folder, _, _, output = catalogue
    _, message = MIX_CASES[case]
    results = folder / "results/mixes" / case
    if message is None:
        material = read_npz(results / "material.npz")
        assert all(np.isfinite(array).all() for array in material.values())
        assert (results / "realised/0/material.json").is_file()
        return
    _assert_refused(
        output,
        message,
        folder / "results/logs/mixes" / case / "mix.log",
        [results / "material.npz", results / "material.json"],
    )
    assert (folder / f"results/paints/{OTHER_GRID_PAINT}/stats/clusters.npz").is_file()


def _edit(path: str, value):
    """A config edit setting the dotted ``path`` (list indices as numbers) to ``value``."""

    def edit(config: dict) -> None:
        *parents, last = path.split(".")
        node = config
        for part in parents:
            node = node[int(part)] if part.isdigit() else node.setdefault(part, {})
        node[int(last) if last.isdigit() else last] = value

    return edit


def _three_scans_out_of_order(config: dict) -> None:
    scans = config["plants"]["good"]["scans"]
    scans.append({"path": "good/0.xyz", "time": 0.5})


CONFIG_CASES = {
    "unknown key": (
        _edit("plants.good.colour", "green"),
        "config key 'plants.good.colour': unknown key; known keys: ['scans', 'labels',",
    ),
    "unknown nested key": (
        _edit("plants.good.segment.neighbours", 15),
        "config key 'plants.good.segment.neighbours': unknown key; known keys: ['k',",
    ),
    "misspelt key": (
        _edit("plants.good.segment.bifurcaton_length", 0.2),
        "config key 'plants.good.segment.bifurcaton_length': unknown key; did you mean "
        "'bifurcation_length'?",
    ),
    "wrong type": (
        _edit("plants.good.scans.0.time", "monday"),
        "'monday' is not of type 'number'",
    ),
    "wrong type of k": (
        _edit("plants.good.segment.k", "15"),
        "config key 'plants.good.segment.k': '15' is not of type 'integer'",
    ),
    "negative k": (
        _edit("plants.good.segment.k", -3),
        "config key 'plants.good.segment.k': -3 is less than the minimum of 1",
    ),
    "negative transport k": (
        _edit("plants.good.transport.k", 0),
        "config key 'plants.good.transport.k': 0 is less than the minimum of 1",
    ),
    "negative c_max": (
        _edit("paints.good.statistics.max_clusters", -50),
        "config key 'paints.good.statistics.max_clusters': -50 is less than the minimum of 1",
    ),
    "size ratio below 1": (
        _edit("plants.good.max_size_ratio", 0.5),
        "config key 'plants.good.max_size_ratio': 0.5 is less than the minimum of 1",
    ),
    "duplicated times": (
        _edit("plants.good.scans.1.time", 0.0),
        "config key 'plants.good.scans[1].time': scan times must increase strictly; "
        "found 0.0 after 0.0",
    ),
    "times out of order": (
        _three_scans_out_of_order,
        "config key 'plants.good.scans[2].time': scan times must increase strictly; "
        "found 0.5 after 1.0",
    ),
    "missing scan": (
        _edit("plants.good.scans.1.path", "good/absent.ply"),
        "config key 'plants.good.scans[1].path': 'good/absent.ply'",
    ),
    "missing paint": (
        _edit("paints.good2.path", "paints/absent"),
        "config key 'paints.good2.path': 'paints/absent'",
    ),
    "unknown paint in a mix": (
        _edit("mixes.good_mix.paints", ["good", "paint2"]),
        "config key 'mixes.good_mix.paints[1]': unknown paint 'paint2'",
    ),
    "weights not summing to 1": (
        _edit("mixes.good_mix.weights", [[0.7, 0.7]]),
        "config key 'mixes.good_mix.weights[0]': weights must sum to 1, found [0.7, 0.7] "
        "summing to 1.4",
    ),
    "one weight per paint": (
        _edit("mixes.good_mix.weights", [[1.0]]),
        "config key 'mixes.good_mix.weights[0]': expected 2 weights (one per paint), found 1",
    ),
}


def write_config_case(folder: Path, case: str) -> str:
    """The valid project with config case ``case`` applied, as ``c.yaml``; its message."""
    edit, message = CONFIG_CASES[case]
    config = _valid_project(folder)
    edit(config)
    (folder / "c.yaml").write_text(yaml.safe_dump(config))
    return message


@pytest.mark.parametrize("case", sorted(CONFIG_CASES))
def test_bad_config_is_refused_before_anything_runs(tmp_path, case):
    message = write_config_case(tmp_path, case)
    result = run_snakemake(tmp_path, "--configfile", "c.yaml")
    assert result.returncode != 0
    assert message in result.stdout + result.stderr, (result.stdout + result.stderr)[-3000:]
    assert not (tmp_path / "results").exists()


def test_rerun_after_fixing_the_input(tmp_path):
    config = _valid_project(tmp_path)
    good_copy = tmp_path / "good/1.backup"
    shutil.copy(tmp_path / "good/1.xyz", good_copy)
    (tmp_path / "good/1.xyz").write_text("")
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    assert run_snakemake(
        tmp_path, "--configfile", "c.yaml", "--until", "ingest_sequence"
    ).returncode
    shutil.copy(good_copy, tmp_path / "good/1.xyz")
    result = run_snakemake(tmp_path, "--configfile", "c.yaml", "--until", "ingest_sequence")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "results/plants/good/ingest/sequence.json").is_file()
