"""The default workflow run on the embedded synthetic dataset: goldens, outputs, reruns."""

import json

import numpy as np
import pytest

from otmorph.io.artifacts import read_json, read_npz
from otmorph.io.ply import read_ply_vertices
from otmorph.plants.segment import SKELETONS
from tests.conftest import GOLDEN_REPORTS, ROOT, run_snakemake
from tests.goldens import artifact_checksums, mismatch_report, read_goldens
from tests.workflow.conftest import INTERRUPTIONS

pytestmark = pytest.mark.workflow


def test_the_default_run_was_killed_in_both_stages_and_rerun(default_run):
    assert default_run.joinpath(".killed").read_text().split(",") == list(INTERRUPTIONS)


def test_every_artifact_matches_its_golden_checksum(default_run):
    goldens = read_goldens()
    checksums = artifact_checksums(default_run)
    assert sorted(checksums) == sorted(goldens), "artifact set changed; run `make goldens`"
    report = mismatch_report(goldens, checksums)
    if report:
        GOLDEN_REPORTS.append(report)  # repeated at the end of the session's output
    assert not report, f"regenerate on purpose with `make goldens`; {report}"


def test_goldens_cover_every_stage(default_run):
    stages = {
        name.split("/")[3] if name.startswith("results/") else "synthetic"
        for name in read_goldens()
    }
    assert stages == {
        "ingest",
        "synthetic",
        "align",
        "segment",
        "match",
        "transport",
        "frames",
        "evaluation.json",
        "evaluation.png",
        "stats",
        "material.json",
        "material.npz",
        "textures",
        "ramp.png",
        "realised",
        "animation.usdc",
        "animation.usdc.json",
        "viewer.html",
    }


def test_ingested_scans_are_the_generated_ones(default_run):
    for sequence in ("sapling", "shedding", "seedling"):
        summary = json.loads(
            (default_run / f"results/plants/{sequence}/ingest/sequence.json").read_text()
        )
        assert [scan["time"] for scan in summary["scans"]] == sorted(
            scan["time"] for scan in summary["scans"]
        )
        for scan in summary["scans"]:
            index = scan["index"]
            vertices = read_ply_vertices(default_run / scan["source"])
            arrays = read_npz(
                default_run / f"results/plants/{sequence}/ingest/scan_{index:03d}.npz"
            )
            np.testing.assert_array_equal(
                arrays["points"], np.column_stack([vertices[a] for a in "xyz"])
            )
            assert ("labels" in arrays) == (summary["labels"] == "column")
    sapling = json.loads((default_run / "results/plants/sapling/ingest/sequence.json").read_text())
    part_counts = [len(scan["label_values"]) for scan in sapling["scans"]]
    assert part_counts == sorted(part_counts) and part_counts[-1] > part_counts[0]  # budding


def test_paints_are_ingested(default_run):
    for paint in ("brown", "blue", "flipflop"):
        summary = json.loads(
            (default_run / f"results/paints/{paint}/ingest/paint.json").read_text()
        )
        assert summary["slices"] == 6 and summary["slice_width"] == 96
        arrays = read_npz(default_run / f"results/paints/{paint}/ingest/flakes.npz")
        assert arrays["flakes"].shape == (6, 96, 96, 3)


def test_paint_statistics_bundle(default_run):
    from otmorph.io.images import read_image

    for paint in ("brown", "blue", "flipflop"):
        folder = default_run / f"results/paints/{paint}/stats"
        stats = json.loads((folder / "stats.json").read_text())
        rows = 6 * len(stats["levels"])
        assert [level["width"] for level in stats["levels"]] == [96, 48, 24, 12, 6, 3, 1]
        cdf = read_image(folder / "textures/cdf.exr")
        assert cdf.shape == (rows, 50, 1) and (cdf[:, -1, 0] == 1.0).all()
        assert read_image(folder / "textures/box_corners.exr").shape == (rows, 100, 3)
        assert read_image(folder / "textures/inverse_cdf.exr").shape == (rows, 500, 1)
        assert read_image(folder / "textures/random.exr").shape == (480, 480, 1)
        assert len(stats["clusters_per_row"]) == rows and max(stats["clusters_per_row"]) <= 50
        assert len(stats["fidelity"]) == 6
        for entry in stats["fidelity"]:
            # within a few times the noise floor of two halves of the same slice (measured
            # 0.8–5.1×; the ci slices are small, 96 × 96)
            assert entry["distance"] < 8 * entry["noise_floor"] + 1.0


def test_mixes_transport_every_row_and_realise_the_paints(default_run):
    from otmorph.io.images import read_image

    mix = default_run / "results/mixes/brown_blue"
    summary = json.loads((mix / "material.json").read_text())
    rows = 6 * len(summary["levels"])
    (step,) = summary["steps"]
    assert step["rows"] == rows and step["rows_over_vertex_bound"] == 0
    assert step["max_marginal_error"] < 1e-12
    assert max(summary["clusters_per_row"]) <= 99 and summary["width"] <= 99
    corners = read_image(mix / "textures/corners.exr")
    assert corners.shape == (2 * rows, 2 * summary["width"], 3)
    # weights (1, 0): the realised boxes are brown's, with brown's probabilities
    realised = mix / "realised/0"
    assert json.loads((realised / "material.json").read_text())["weights"] == [1.0, 0.0]
    boxes = read_image(realised / "textures/box_corners.exr")
    cdf = read_image(realised / "textures/cdf.exr")[:, :, 0]
    np.testing.assert_array_equal(boxes, corners[:rows])
    brown = read_npz(default_run / "results/paints/brown/stats/clusters.npz")
    for row in range(rows):
        count = summary["clusters_per_row"][row]
        probabilities = np.diff(np.r_[0.0, cdf[row, :count].astype(np.float64)])
        merged = {}
        for index in range(count):
            key = (tuple(boxes[row, 2 * index]), tuple(boxes[row, 2 * index + 1]))
            merged[key] = merged.get(key, 0.0) + probabilities[index]
        own = slice(brown["row_offsets"][row], brown["row_offsets"][row + 1])
        expected = {
            (tuple(low), tuple(high)): p
            for low, high, p in zip(
                brown["low"][own].astype(np.float32),
                brown["high"][own].astype(np.float32),
                brown["probabilities"][own],
                strict=True,
            )
        }
        assert merged.keys() == expected.keys()
        assert max(abs(merged[key] - expected[key]) for key in merged) < 1e-6
    extrapolated = json.loads((mix / "realised/3/material.json").read_text())
    assert extrapolated["weights"] == [1.25, -0.25]
    lobes = extrapolated["parameters"]["lobes"]
    assert all(lobe["specular"] >= 0 and 0 <= lobe["f0"] <= 1 for lobe in lobes)
    three = json.loads((default_run / "results/mixes/three_paints/material.json").read_text())
    assert len(three["steps"]) == 2 and three["paints"] == ["brown", "blue", "flipflop"]
    assert three["memory"]["interpolatable_bytes"] > summary["memory"]["interpolatable_bytes"]
    ramp = read_image(mix / "ramp.png")
    assert ramp.shape[1] == 7 * 96 + 6 * 4


@pytest.mark.parametrize("sequence", ["sapling", "shedding", "seedling"])
def test_usd_animation_validates_and_shows_every_scan_at_its_time_code(default_run, sequence):
    from pxr import Usd, UsdGeom

    from otmorph.io.usd import point_sample_lengths, read_points, validate_usd

    path = default_run / f"results/plants/{sequence}/animation.usdc"
    assert validate_usd(path) == []
    for row in point_sample_lengths(path):
        counts = {row[name] for name in ("widths", "ids", "displayColor", "displayOpacity")}
        assert counts == {row["points"]} and row["extent"] == 2
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z
    assert stage.GetTimeCodesPerSecond() == 24 and stage.GetDefaultPrim().IsValid()
    scans = stage.GetRootLayer().customLayerData["otmorph"]["scans"]
    aligned = read_npz(default_run / f"results/plants/{sequence}/align/aligned.npz")
    assert len(scans) == 4
    for index, scan in scans.items():
        assert scan["path"] == f"resources/synthetic/plants/{sequence}/scan_{index}.ply"
        shown = np.unique(read_points(path, scan["timeCode"]), axis=0)
        expected = np.unique(aligned[f"points_{index}"].astype(np.float32), axis=0)
        np.testing.assert_array_equal(shown, expected)
    assert stage.GetEndTimeCode() == scans["003"]["timeCode"]


def test_every_paint_and_realised_mix_is_a_valid_usd_material(default_run):
    import zipfile

    from otmorph.io.usd import validate_usd

    folders = [default_run / f"results/paints/{paint}/stats" for paint in ("brown", "blue")]
    folders += [
        default_run / f"results/mixes/brown_blue/realised/{index}" for index in range(4)
    ] + [default_run / "results/mixes/three_paints/realised/0"]
    for folder in folders:
        for name in ("material.usda", "material.usdz"):
            assert validate_usd(folder / name) == [], folder / name
        members = zipfile.ZipFile(folder / "material.usdz").namelist()
        assert members[0] == "material.usda" and "textures/box_corners.exr" in members
    text = (default_run / "results/mixes/brown_blue/realised/1/material.usda").read_text()
    assert "brown 0.5, blue 0.5" in text and "@./textures/box_corners.exr@" in text


@pytest.mark.parametrize("sequence", ["sapling", "shedding"])
def test_plant_previews_show_every_frame_with_the_scans_on_grey(default_run, sequence):
    from PIL import Image

    from otmorph.io.images import read_image

    folder = default_run / f"results/plants/{sequence}/render"
    summary = json.loads(
        (default_run / f"results/plants/{sequence}/animation.usdc.json").read_text()
    )
    codes = range(int(summary["start_time_code"]), int(summary["end_time_code"]) + 1)
    frames = sorted((folder / "frames").glob("frame_*.png"))
    assert [path.name for path in frames] == [f"frame_{code:04d}.png" for code in codes]
    scan_codes = {scan["time_code"] for scan in summary["scans"]}
    for code, path in zip(codes, frames, strict=True):
        image = read_image(path)
        assert image.shape == (480, 640, 3)
        corner = image[0, 0]
        expected = 0.78 if code in scan_codes else 1.0
        np.testing.assert_allclose(corner, expected, atol=0.01)
        plant = np.any(np.abs(image - corner) > 0.05, axis=-1).mean()
        assert 0.002 < plant < 0.5, (path.name, plant)
    with Image.open(folder / "animation.gif") as gif:
        assert gif.n_frames == len(frames)
    assert read_image(folder / "contact_sheet.png").shape[1] == 6 * 160 + 7 * 4


def test_paint_spheres_render_and_the_shader_matches_the_reference(default_run):
    from otmorph.io.images import read_image

    for paint in ("brown", "blue", "flipflop"):
        folder = default_run / f"results/paints/{paint}/render"
        assert read_image(folder / "sphere.png").shape == (256, 256, 3)
        check = json.loads((folder / "shader_check.json").read_text())["shader_vs_reference"]
        assert all(entry["max_abs_difference"] < 1e-4 for entry in check)
    row = read_image(default_run / "results/mixes/brown_blue/render/spheres.png")
    assert row.shape == (256, 7 * 256 + 6 * 4, 3)
    # the blue end is bluer than the brown end
    first, last = (
        row[:, :256].reshape(-1, 3).mean(axis=0),
        row[:, -256:].reshape(-1, 3).mean(axis=0),
    )
    assert last[2] - last[0] > first[2] - first[0]


def test_the_report_gathers_the_pictures(default_run, tmp_path):
    result = run_snakemake(
        default_run, "--configfile", str(ROOT / "config.yaml"), "--report", str(tmp_path / "r.html")
    )
    assert result.returncode == 0, result.stderr[-2000:]
    html = (tmp_path / "r.html").read_text(encoding="utf-8", errors="replace")
    for text in ("contact sheet", "segmentation", "spheres", "ramp of flake slices", "evaluation"):
        assert text in html, text
    # the viewer pages, embedded as pages of their own: one per sequence, paint and mix
    assert html.count('"labels": {"figure": "viewer (open in a browser)"}') == 8
    assert html.count('"mime_type": "text/html"') >= 8


def test_a_second_run_has_nothing_to_do(default_run):
    result = run_snakemake(
        default_run, "--configfile", str(ROOT / "config.yaml"), "--dry-run", cores=1
    )
    assert result.returncode == 0, result.stderr
    assert "Nothing to be done" in result.stdout + result.stderr


def test_logs_record_progress(default_run):
    log = (default_run / "results/logs/plants/sapling/ingest/scan_000.log").read_text()
    assert "ingested resources/synthetic/plants/sapling/scan_000.ply: 1800 points" in log
    assert "finished in" in log


def _pairs(default_run, sequence):
    return [
        json.loads(
            (default_run / f"results/plants/{sequence}/match/{i:03d}_{i + 1:03d}.json").read_text()
        )
        for i in range(3)
    ]


def test_budding_gives_growth_and_the_lost_leaf_a_decay_segment(default_run):
    for sequence in ("sapling", "shedding"):
        for pair in _pairs(default_run, sequence):
            assert pair["counts"]["growth"] == 2  # a branch and its leaf per interval
    assert [pair["counts"]["decay"] for pair in _pairs(default_run, "shedding")] == [0, 0, 1]
    assert [pair["by"] for pair in _pairs(default_run, "sapling")] == ["labels"] * 3
    assert [pair["by"] for pair in _pairs(default_run, "shedding")] == ["shape"] * 3
    virtual = read_npz(default_run / "results/plants/shedding/match/002_003.npz")
    (target,) = [name for name in virtual if name.startswith("decay_") and name.endswith("_target")]
    floor = read_npz(default_run / "results/plants/shedding/segment/scan_003.npz")["points"][
        :, 2
    ].min()
    lost = read_npz(default_run / "results/plants/shedding/segment/scan_002.npz")["points"][
        virtual[target.replace("_target", "_source")]
    ]
    # decay: fade, the default: the leaf keeps its shape, carried by its branch's motion
    motion = virtual[target] - lost
    np.testing.assert_allclose(motion, np.broadcast_to(motion[0], motion.shape), atol=1e-9)
    assert (virtual[target][:, 2] > floor).all()


def test_the_lost_leaf_fades_out_in_the_usd_over_its_interval(default_run):
    from pxr import Usd, UsdGeom

    virtual = read_npz(default_run / "results/plants/shedding/match/002_003.npz")
    (source,) = [name for name in virtual if name.startswith("decay_") and name.endswith("_source")]
    lost = len(virtual[source])
    stage = Usd.Stage.Open(str(default_run / "results/plants/shedding/animation.usdc"))
    scans = stage.GetRootLayer().customLayerData["otmorph"]["scans"]
    (points,) = [prim for prim in stage.Traverse() if prim.IsA(UsdGeom.Points)]
    opacity = UsdGeom.PrimvarsAPI(points).GetPrimvar("displayOpacity")
    codes = [
        code
        for code in opacity.GetAttr().GetTimeSamples()
        if scans["002"]["timeCode"] <= code < scans["003"]["timeCode"]
    ]
    shown = []
    for code in codes:
        values = np.asarray(opacity.Get(code))
        fading = values[values < 1.0]
        if code == scans["002"]["timeCode"]:
            assert len(fading) == 0  # the scan itself, whole
            continue
        # every point of the lost leaf, and nothing else, at one opacity 1 − t
        assert len(fading) == lost and np.ptp(fading) == 0.0
        shown.append(float(fading[0]))
    assert len(shown) >= 2 and np.all(np.diff(shown) < 0) and 0.0 <= shown[-1] < shown[0] < 1.0


def test_the_skeleton_is_chosen_per_sequence_and_its_segments_are_cut_on_it(default_run):
    for sequence in ("sapling", "shedding"):  # labelled: the segments are the labels
        choice = read_json(default_run / f"results/plants/{sequence}/segment/skeleton.json")
        assert choice == {"skeleton": None, "chosen_by": "labels"}
    choice = read_json(default_run / "results/plants/seedling/segment/skeleton.json")
    assert choice["chosen_by"] == "auto"
    tree, level_sets = (choice["agreement"][name]["draws"] for name in SKELETONS)
    better = all(mine > theirs for mine, theirs in zip(level_sets, tree, strict=True))
    assert choice["skeleton"] == ("level_sets" if better else "spanning_tree")
    for value in choice["agreement"].values():
        assert len(value["pairs"]) == 3 and 0 < min(value["pairs"]) <= max(value["pairs"]) <= 1
        assert value["mean"] == pytest.approx(np.mean(value["pairs"]))
        assert value["mean"] == pytest.approx(np.mean(value["draws"]))
    for index in range(4):
        summary = read_json(default_run / f"results/plants/seedling/segment/scan_{index:03d}.json")
        assert summary["details"]["skeleton"] == choice["skeleton"]
        assert summary["segments"] == choice["segments"][choice["skeleton"]][index]


def test_displaced_scans_are_aligned_back(default_run):
    align = json.loads((default_run / "results/plants/sapling/align/align.json").read_text())
    assert all(scan["accepted"] for scan in align["scans"])
    aligned = read_npz(default_run / "results/plants/sapling/align/aligned.npz")
    for index in range(1, 4):
        truth = read_npz(
            default_run / f"resources/synthetic/plants/sapling/scan_{index:03d}.truth.npz"
        )
        assert np.linalg.norm(truth["displacement"][:3, 3]) > 500  # scans sat metres apart
        offset = aligned[f"points_{index:03d}"] + aligned["origin"] - truth["true_points"]
        assert np.linalg.norm(offset, axis=1).mean() < 5.0  # mm; measured 1.5–2.3


def test_segmentation_pictures_exist(default_run):
    from otmorph.io.images import read_image

    for sequence in ("sapling", "shedding", "seedling"):
        picture = read_image(default_run / f"results/plants/{sequence}/align/align.png")
        assert picture.shape == (4 * 300 + 3 * 4, 600, 3) and picture.std() > 0.02
        route = [
            scan["route"]
            for scan in read_json(default_run / f"results/plants/{sequence}/align/align.json")[
                "scans"
            ]
        ]
        assert route[0] == "given frame"
        assert set(route[1:]) <= (
            {"up-axis turns", "global search"} if sequence == "sapling" else {"given frame"}
        )
        picture = read_image(default_run / f"results/plants/{sequence}/segment/scan_003.png")
        assert picture.shape == (400, 800, 3) and picture.std() > 0.02


def _unique_rows(points):
    return np.unique(np.asarray(points, dtype=np.float64), axis=0)


def test_point_pairs_start_on_p_and_end_on_q(default_run):
    for sequence in ("sapling", "shedding", "seedling"):
        for index in range(3):
            pairs = read_npz(
                default_run / f"results/plants/{sequence}/transport/{index:03d}_{index + 1:03d}.npz"
            )
            points_p = read_npz(
                default_run / f"results/plants/{sequence}/segment/scan_{index:03d}.npz"
            )["points"]
            points_q = read_npz(
                default_run / f"results/plants/{sequence}/segment/scan_{index + 1:03d}.npz"
            )["points"]
            # t = 0 is P and t = 1 is Q, up to duplicates (and decay targets)
            np.testing.assert_array_equal(_unique_rows(pairs["start"]), _unique_rows(points_p))
            real = pairs["target_point"] >= 0
            np.testing.assert_array_equal(_unique_rows(pairs["end"][real]), _unique_rows(points_q))
            assert len(pairs["start"]) <= 2 * (len(points_p) + len(points_q))
            summary = json.loads(
                (
                    default_run
                    / f"results/plants/{sequence}/transport/{index:03d}_{index + 1:03d}.json"
                ).read_text()
            )
            assert summary["pairs"] == len(pairs["start"])
            assert summary["solver"] == (
                "sinkhorn" if sequence == "shedding" else "network_simplex"
            )
            for record in summary["matches"]:
                if record.get("lower_bound") is not None:  # network simplex: certified
                    assert record["lower_bound"] <= record["cost"] * (1 + 1e-9)
                    assert 0 <= record["optimality_gap"] < 0.05


def test_frames_show_every_scan_at_its_time(default_run):
    for sequence in ("sapling", "shedding", "seedling"):
        summary = json.loads(
            (default_run / f"results/plants/{sequence}/frames/frames.json").read_text()
        )
        frames = read_npz(default_run / f"results/plants/{sequence}/frames/frames.npz")
        times = [
            scan["time"]
            for scan in json.loads(
                (default_run / f"results/plants/{sequence}/ingest/sequence.json").read_text()
            )["scans"]
        ]
        for index, scan_time in enumerate(times):
            (frame,) = [
                f
                for f in summary["frames"]
                if f["time"] == scan_time and (f["t"] == 0.0 or index == len(times) - 1)
            ]
            positions = frames[f"positions_{frame['frame']:04d}"]
            assert len(positions) == frame["points"]
            scan = read_npz(default_run / f"results/plants/{sequence}/segment/scan_{index:03d}.npz")
            expected = _unique_rows(scan["points"])  # frames keep float64
            shown = _unique_rows(positions)
            if index < len(times) - 1:
                np.testing.assert_array_equal(shown, expected)
            else:
                # the last scan, and lost segments on the floor beside it
                last = read_npz(
                    default_run
                    / f"results/plants/{sequence}/transport/{index - 1:03d}_{index:03d}.npz"
                )
                virtual = last["end"][last["target_point"] < 0]
                extra = {tuple(row) for row in shown} - {tuple(row) for row in expected}
                assert {tuple(row) for row in expected} <= {tuple(row) for row in shown}
                assert extra <= {tuple(row) for row in virtual}
                assert (len(extra) > 0) == (sequence == "shedding" or len(virtual) > 0)
        # one fixed point count per interval
        for frame in summary["frames"]:
            assert len(frames[f"labels_{frame['frame']:04d}"]) == frame["points"]
            assert frames[f"colors_{frame['frame']:04d}"].shape == (frame["points"], 3)


def test_evaluation_is_written_for_every_sequence(default_run):
    for sequence in ("sapling", "shedding", "seedling"):
        evaluation = json.loads(
            (default_run / f"results/plants/{sequence}/evaluation.json").read_text()
        )
        assert [r["scan"] for r in evaluation["reconstructions"]] == [1, 2]
        for record in evaluation["reconstructions"]:
            for method in ("segmentwise", "baseline"):
                for statistics in record[method].values():
                    assert 0 <= statistics["mean"] <= statistics["max"] < 1  # unit cube
            # the matches' shares of the difference add up to it, each distance
            for distance in ("reconstruction_to_reference", "reference_to_reconstruction"):
                shares = sum(entry[distance]["difference"] for entry in record["by_match"])
                difference = record["segmentwise"][distance]["mean"]
                difference -= record["baseline"][distance]["mean"]
                assert shares == pytest.approx(difference, abs=1e-9)
            regions = [entry["reference_to_reconstruction"] for entry in record["by_match"]]
            assert sum(region["points"] for region in regions) == record["points"]["scan"]
            # against the generator's noise-free points, the scan itself is closest
            exact = record["exact_surface"]
            scan_error = exact["scan"]["reconstruction_to_reference"]["mean"]
            assert scan_error < exact["segmentwise"]["reconstruction_to_reference"]["mean"]
    # where the segments are the true parts and their labels agree, transport within
    # segments beats one transport over the whole plant (thesis Fig. 4.3), here one certified
    # within 2 % of the global optimum (the default max_gap), on both distances pooled over
    # the reconstructions (each wins on both, scan 1 on the second by 0.3 %; the benchmark
    # suite runs this plant unlabelled, and there its scan 1 still loses on the second)
    sapling = json.loads((default_run / "results/plants/sapling/evaluation.json").read_text())
    assert sapling["baseline_max_gap"] == 0.02
    pooled = sapling["summary"]
    for distance in ("reconstruction_to_reference", "reference_to_reconstruction"):
        assert pooled["segmentwise"][distance] < pooled["baseline"][distance]


def test_the_cli_frames_and_evaluate_give_the_workflows_bytes(default_run, tmp_path):
    from otmorph.cli import main
    from otmorph.io.artifacts import sha256_file

    plants = default_run / "results/plants/sapling"
    times = [str(scan["time"]) for scan in read_json(plants / "ingest/sequence.json")["scans"]]
    count = len(times)
    scans = [str(plants / f"ingest/scan_{index:03d}.npz") for index in range(count)]
    successive = [str(plants / f"transport/{i:03d}_{i + 1:03d}.npz") for i in range(count - 1)]
    skips = [str(plants / f"transport/{i:03d}_{i + 2:03d}.npz") for i in range(count - 2)]
    truths = [
        str(default_run / f"resources/synthetic/plants/sapling/scan_{i:03d}.truth.npz")
        for i in range(count)
    ]
    frames = ["--transports", *successive, "--scans", *scans, "--times", *times]
    assert main(["frames", *frames, "--output-arrays", str(tmp_path / "f.npz"),
                 "--output-summary", str(tmp_path / "f.json")]) == 0  # fmt: skip
    assert sha256_file(tmp_path / "f.npz") == sha256_file(plants / "frames/frames.npz")
    evaluate = [str(plants / "align/aligned.npz"), "--align-summary",
                str(plants / "align/align.json"), "--transports", *skips, "--times", *times,
                "--threads", "2", "--truths", *truths]  # fmt: skip
    assert main(["evaluate", *evaluate, "--output-summary", str(tmp_path / "e.json"),
                 "--output-picture", str(tmp_path / "e.png")]) == 0  # fmt: skip
    assert sha256_file(tmp_path / "e.json") == sha256_file(plants / "evaluation.json")


def test_the_cli_chooses_the_skeleton_and_segments_on_it_as_the_workflow(
    default_run, tmp_path, capsys
):
    from otmorph.cli import main
    from otmorph.io.artifacts import sha256_file

    plants = default_run / "results/plants/seedling"
    aligned = str(plants / "align/aligned.npz")
    choice = tmp_path / "skeleton.json"
    assert main(["choose-skeleton", aligned, "--labels", "none",
                 "--output-summary", str(choice)]) == 0  # fmt: skip
    assert sha256_file(choice) == sha256_file(plants / "segment/skeleton.json")
    outputs = ["--output-arrays", str(tmp_path / "g.npz"), "--output-summary",
               str(tmp_path / "g.json"), "--output-picture", str(tmp_path / "g.png")]  # fmt: skip
    assert main(["segment", aligned, "--index", "2", "--labels", "none",
                 "--skeleton-choice", str(choice), *outputs]) == 0  # fmt: skip
    assert sha256_file(tmp_path / "g.npz") == sha256_file(plants / "segment/scan_002.npz")
    # auto without the sequence's choice is refused by name, and nothing is written
    (tmp_path / "g.npz").unlink()
    assert main(["segment", aligned, "--index", "2", "--labels", "none", *outputs]) == 2
    assert "segment.skeleton: auto" in capsys.readouterr().err
    assert not (tmp_path / "g.npz").exists()
