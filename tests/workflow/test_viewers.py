"""The default run's viewer pages, driven in headless Chromium from disk.

Each page is opened by its ``file://`` address with nothing else reachable;
the tests move its sliders as a user does and compare what the canvas shows
with the CPU reference (paints) or the frames' positions projected the same
way (plants). Pixels are read from the canvas itself (``toDataURL``), one per
canvas pixel.
"""

from __future__ import annotations

import json
from contextlib import contextmanager

import numpy as np
import pytest

from otmorph.cli import main
from otmorph.io.artifacts import read_npz
from otmorph.paints.analytic import mix_analytic
from otmorph.paints.mixing import mode_weights
from otmorph.paints.reconstruct import reconstruct_at_angles
from otmorph.paints.slice_grid import SliceGrid
from otmorph.render.browser import canvas_pixels, page_url
from otmorph.render.car_paint_renderer import CarPaintRenderer, display
from otmorph.stages.mixes import material_paints, material_realiser
from otmorph.stages.paint_render import UV_SCALE, paint_for_rendering

pytestmark = pytest.mark.workflow

PLANT_BACKGROUND = np.array([0.13, 0.13, 0.14]) * 255  # web/plant_viewer.js
THETA_F, THETA_I = 0.35, 0.2


@contextmanager
def opened(browser, path):
    """A page of ``browser`` at ``path``, checked on leaving: no error, no address off disk."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    requests, errors = [], []
    page.on("request", lambda request: requests.append(request.url))
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("console", lambda message: message.type == "error" and errors.append(message.text))
    page.goto(page_url(path))
    page.wait_for_function("window.otmorphViewer !== undefined")
    try:
        yield page
    finally:
        page.close()
    assert errors == []
    assert requests and all(url.startswith(("file:", "data:")) for url in requests), requests


def _mix(default_run, mix):
    folder = default_run / "results" / "mixes" / mix
    arrays = read_npz(folder / "material.npz")
    summary = json.loads((folder / "material.json").read_text(encoding="utf-8"))
    return folder, arrays, summary


def _displayed(linear: np.ndarray) -> np.ndarray:
    """The CPU reference as the page shows it: tone-mapped, sRGB, 8 bits, top row first."""
    coverage = np.ones((*linear.shape[:2], 1))
    return np.round(display(np.concatenate([linear, coverage], axis=-1)) * 255)


MODES = ("full", "lightness", "hue", "no_hue")
WEIGHTS = {
    "brown_blue": ([1.0, 0.0], [0.7, 0.3], [-0.3, 1.3], [1.25, -0.25]),
    "three_paints": ([0.4, 0.3, 0.3], [-0.3, 0.9, 0.4], [1.2, -0.5, 0.3]),
}


@pytest.mark.parametrize("mix", sorted(WEIGHTS))
def test_the_page_realises_weights_as_paint_realise(default_run, browser, mix):
    folder, arrays, summary = _mix(default_run, mix)
    realiser = material_realiser(arrays)
    paints = material_paints(arrays)
    with opened(browser, folder / "viewer.html") as page:
        for weights in WEIGHTS[mix]:
            for mode in MODES:
                arguments = json.dumps([weights, mode])
                corners = page.evaluate(f"window.otmorphViewer.realiseCorners(...{arguments})")
                expected = realiser.box_corners(np.array(weights), mode).ravel()
                # float32 sums in the same order: the same bits
                assert np.array_equal(np.array(corners, dtype=np.float32), expected)
                result = page.evaluate(f"window.otmorphViewer.parameters(...{arguments})")
                _, parameter_weights = mode_weights(np.array(weights), mode)
                analytic, clamped = mix_analytic(paints, parameter_weights, summary["paints"])
                assert result["diffuse"] == pytest.approx(analytic.diffuse, abs=1e-12)
                assert result["clearcoat_ior"] == pytest.approx(analytic.clearcoat_ior, abs=1e-12)
                np.testing.assert_allclose(result["lobes"], analytic.lobes, atol=1e-12)
                np.testing.assert_allclose(
                    np.reshape(result["colorTable"], analytic.color_table.shape),
                    analytic.color_table,
                    rtol=1e-6,
                    atol=1e-6,
                )
                assert result["clamped"] == clamped


# (mix, slider values, the weights they must give)
PANEL_CASES = [
    ("brown_blue", {"#weight-1": 0.3}, [0.7, 0.3]),
    ("brown_blue", {"#weight-1": 0.8}, [0.2, 0.8]),
    ("brown_blue", {"#weight-1": 1.3}, [-0.3, 1.3]),
    ("three_paints", {"#weight-1": 0.5, "#weight-2": 0.6}, [-0.1, 0.5, 0.6]),
]


def test_the_panel_at_three_weights_matches_the_cpu_reference(default_run, browser):
    """The flakes at fixed angles, one texel per pixel, against reconstruct_at_angles.

    Tolerance: at most 1 of 255 levels in 99.9 % of pixels and 3 in all (float32
    sums on two machines); the mean difference under 0.05 levels.
    """
    shown = {}
    for mix, sliders, weights in PANEL_CASES:
        folder, arrays, summary = _mix(default_run, mix)
        realiser = material_realiser(arrays)
        grid = SliceGrid.from_dict(summary["slice_grid"])
        with opened(browser, folder / "viewer.html") as page:
            page.select_option("#geometry", "flakes")
            page.fill("#theta-f", str(THETA_F))
            page.fill("#theta-i", str(THETA_I))
            for selector, value in sliders.items():
                page.fill(selector, str(value))
            page.evaluate("window.otmorphViewer.drawNow()")
            assert page.evaluate("window.otmorphViewer.state.weights") == pytest.approx(weights)
            pixels = canvas_pixels(page).astype(np.float64)
        reference = reconstruct_at_angles(
            realiser.realise(np.array(weights)), grid, THETA_F, THETA_I, lookup="inverse_cdf"
        )
        expected = _displayed(reference)
        assert pixels.shape == expected.shape
        difference = np.abs(pixels - expected).max(axis=-1)
        assert difference.mean() < 0.05, (mix, weights, difference.mean())
        assert np.mean(difference <= 1) >= 0.999, (mix, weights)
        assert difference.max() <= 3, (mix, weights)
        shown[(mix, tuple(weights))] = (pixels, expected)
    # the comparison tells weights apart: t = 1.3 is far from the reference at t = 0.3
    extrapolated, _ = shown[("brown_blue", (-0.3, 1.3))]
    _, inside = shown[("brown_blue", (0.7, 0.3))]
    assert np.abs(extrapolated - inside).max(axis=-1).mean() > 1.0


def test_the_paint_sphere_matches_the_offscreen_render(default_run, browser):
    """The page's sphere (SwiftShader) against CarPaintRenderer's (Mesa): the same shader.

    Tolerance: mean difference under 0.5 of 255 levels; more than 8 levels in
    under 1 % of pixels (the silhouette's and the sparkles' rasterisation).
    """
    folder = default_run / "results" / "paints" / "brown"
    names = ("cdf", "inverse_cdf", "box_corners", "random")
    rendering = paint_for_rendering(
        folder / "stats" / "stats.json",
        {name: folder / "stats" / "textures" / f"{name}.exr" for name in names},
        folder / "ingest" / "paint.json",
        folder / "ingest" / "flakes.npz",
    )
    with opened(browser, folder / "viewer.html") as page:
        page.evaluate("window.otmorphViewer.drawNow()")
        pixels = canvas_pixels(page).astype(np.float64)
    renderer = CarPaintRenderer(pixels.shape[1], pixels.shape[0])
    try:
        renderer.load(rendering)
        expected = np.round(display(renderer.sphere(UV_SCALE)) * 255)
    finally:
        renderer.close()
    difference = np.abs(pixels - expected).max(axis=-1)
    assert difference.mean() < 0.5
    assert np.mean(difference > 8) < 0.01
    # a sphere, not a blank canvas: the background is under half of the pixels
    assert np.mean(np.abs(pixels - 128).max(axis=-1) <= 1) < 0.5


def _projected_masks(positions, opacity, center, matrix, shape, size):
    """Pixels the points of opacity ≥ ½ land on, and all pixels any point's square may cover."""
    height, width = shape
    clip = np.c_[positions - center, np.ones(len(positions))] @ matrix.T
    x = (clip[:, 0] / clip[:, 3] + 1.0) / 2.0 * width
    y = (1.0 - clip[:, 1] / clip[:, 3]) / 2.0 * height
    covered = np.zeros(shape, dtype=bool)
    reach = size / 2.0 + 1.0  # a square of size pixels, one pixel of slack
    for dx in np.arange(-reach, reach + 0.5, 0.5):
        for dy in np.arange(-reach, reach + 0.5, 0.5):
            column, row = np.floor(x + dx).astype(int), np.floor(y + dy).astype(int)
            inside = (column >= 0) & (column < width) & (row >= 0) & (row < height)
            covered[row[inside], column[inside]] = True
    sure = opacity >= 0.5
    column, row = np.floor(x[sure]).astype(int), np.floor(y[sure]).astype(int)
    inside = (column >= 0) & (column < width) & (row >= 0) & (row < height)
    return (row[inside], column[inside]), covered


def test_the_plant_viewer_shows_the_frames_at_their_times(default_run, browser):
    folder = default_run / "results" / "plants" / "sapling"
    frames = read_npz(folder / "frames" / "frames.npz")
    schedule = json.loads((folder / "frames" / "frames.json").read_text(encoding="utf-8"))
    with opened(browser, folder / "viewer.html") as page:
        ticks = page.locator("#ticks span")
        assert ticks.count() == 4  # the scans, marked on the time line
        center = np.array(page.evaluate("window.otmorphViewer.center"))
        size = page.evaluate("window.otmorphViewer.state.pointSize")
        for frame in (2, 14):  # interval 0 at t = ¼, interval 2 at t = ¼
            entry = schedule["frames"][frame]
            page.fill("#time", str(entry["time"]))
            page.evaluate("window.otmorphViewer.drawNow()")
            assert page.evaluate("window.otmorphViewer.state.time") == entry["time"]
            located = page.evaluate(f"window.otmorphViewer.locate({entry['time']})")
            assert located == {"interval": entry["interval"], "t": pytest.approx(entry["t"])}
            pixels = canvas_pixels(page).astype(np.float64)
            drawn = np.abs(pixels - PLANT_BACKGROUND).max(axis=-1) > 6
            matrix = np.array(page.evaluate("window.otmorphViewer.viewProjection()"))
            matrix = matrix.reshape(4, 4).T
            shares = []
            for shown in (frame, frame + 1):  # its own frame, and the next as a control
                key = f"{shown:04d}"
                (rows, columns), covered = _projected_masks(
                    frames[f"positions_{key}"], frames[f"opacity_{key}"], center, matrix,
                    drawn.shape, size,
                )  # fmt: skip
                shares.append((drawn[rows, columns].mean(), (drawn & covered).sum() / drawn.sum()))
            (points_on_drawn, drawn_near_points), control = shares
            assert drawn.sum() > 1000
            assert points_on_drawn >= 0.99
            assert drawn_near_points >= 0.995
            # the next frame's points, a quarter of a time unit on, miss the drawn pixels
            assert control[0] < 0.95


def test_dragging_turns_the_view_and_shift_dragging_moves_the_light(default_run, browser):
    with opened(browser, default_run / "results" / "paints" / "brown" / "viewer.html") as page:
        state = "window.otmorphViewer.state"
        before = page.evaluate(state)
        page.evaluate("window.otmorphViewer.drawNow()")
        first = canvas_pixels(page)
        box = page.locator("#view").bounding_box()
        middle = (box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        page.mouse.move(*middle)
        page.mouse.down()
        page.mouse.move(middle[0] + 80, middle[1] + 30, steps=4)
        page.mouse.up()
        turned = page.evaluate(state)
        assert turned["view"]["azimuth"] == pytest.approx(before["view"]["azimuth"] - 0.8)
        assert turned["light"] == before["light"]
        page.keyboard.down("Shift")
        page.mouse.down()
        page.mouse.move(middle[0] + 20, middle[1], steps=2)
        page.mouse.up()
        page.keyboard.up("Shift")
        lit = page.evaluate(state)
        assert lit["light"]["azimuth"] != before["light"]["azimuth"]
        assert lit["view"] == turned["view"]
        page.evaluate("window.otmorphViewer.drawNow()")
        assert np.abs(canvas_pixels(page).astype(int) - first).mean() > 1.0


def test_the_cli_writes_the_workflows_pages(default_run, tmp_path):
    results = default_run / "results"
    plant = results / "plants" / "sapling"
    commands = {
        "mix": [
            "paint-viewer", "--mix", str(results / "mixes" / "brown_blue"), "--mode", "full",
            "--weights", "1", "0", "--output", str(tmp_path / "mix.html"),
        ],
        "plant": [
            "plant-viewer", "--sequence", "sapling",
            "--transports", *[str(plant / "transport" / f"00{i}_00{i + 1}.npz") for i in range(3)],
            "--scans", *[str(plant / "ingest" / f"scan_00{i}.npz") for i in range(4)],
            "--times", "0", "2", "3", "5", "--output", str(tmp_path / "plant.html"),
            "--scan-names", *[f"scan_00{i}.ply" for i in range(4)],
        ],
    }  # fmt: skip
    for name, command in commands.items():
        assert main(command) == 0, name
    assert (tmp_path / "mix.html").read_bytes() == (
        results / "mixes" / "brown_blue" / "viewer.html"
    ).read_bytes()
    assert (tmp_path / "plant.html").read_bytes() == (plant / "viewer.html").read_bytes()


def test_play_runs_the_time_forward_and_pause_holds_it(default_run, browser):
    with opened(browser, default_run / "results" / "plants" / "sapling" / "viewer.html") as page:
        state = "window.otmorphViewer.state"
        assert page.evaluate(f"{state}.time") == 0.0
        page.click("#play")
        page.wait_for_function(f"{state}.time > 0.2")
        page.click("#play")
        held = page.evaluate(f"{state}.time")
        assert not page.evaluate(f"{state}.playing")
        page.wait_for_timeout(300)
        assert page.evaluate(f"{state}.time") == held
        assert page.text_content("#play") == "Play"
        # segment colours: one per match, from the palette
        page.select_option("#colors", "segments")
        assert page.evaluate(f"{state}.colorMode") == 1


def test_the_cli_refuses_bad_input_by_name_and_writes_nothing(default_run, tmp_path, capsys):
    results = default_run / "results"
    plant = results / "plants" / "sapling"
    page = tmp_path / "page.html"
    cases = {
        "weights: expected a sum of 1, received [0.5, 0.7]": [
            "paint-viewer", "--mix", str(results / "mixes" / "brown_blue"),
            "--weights", "0.5", "0.7", "--output", str(page),
        ],
        "weights: expected 2 finite numbers": [
            "paint-viewer", "--mix", str(results / "mixes" / "brown_blue"),
            "--weights", "1", "--output", str(page),
        ],
        f"{tmp_path / 'none'}/material.json: file does not exist": [
            "paint-viewer", "--mix", str(tmp_path / "none"), "--output", str(page),
        ],
        "scan_arrays: expected 2 for 2 scan times, received 1": [
            "plant-viewer", "--sequence", "s",
            "--transports", str(plant / "transport" / "000_001.npz"),
            "--scans", str(plant / "ingest" / "scan_000.npz"),
            "--times", "0", "1", "--output", str(page),
        ],
    }  # fmt: skip
    for message, command in cases.items():
        assert main(command) == 2, message
        assert message in capsys.readouterr().err
        assert not page.exists()
