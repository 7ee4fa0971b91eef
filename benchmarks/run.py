"""otmorph benchmarks: time and peak memory of the stages that exist, as a table.

Usage: ``make benchmark`` (or ``.venv/bin/python benchmarks/run.py [--repeats N] [--only TEXT]``).
Writes ``benchmarks/output/results.md`` and prints it. Each case runs in a
fresh subprocess ``repeats`` times; the table gives the median wall time and
the median peak resident memory. Cases that compare two ways of doing the
same thing run side by side in the same invocation and report their ratio,
since these machines are shared and noisy.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOMATO = ROOT.parent / "shared" / "data" / "tomato4d"
OUTPUT = ROOT / "benchmarks" / "output"

# Each case is Python code run in a fresh subprocess with ``work`` (a
# temporary folder), ``TOMATO`` and ``PAINT_FULL`` defined. Lines before
# "# timed" (imports) are not timed; peak memory covers the whole process.
CASES: dict[str, str] = {
    "synthetic plant ci: 4 scans (≤ 5k points)": """
from otmorph.stages.synthetic import generate_plant_scan
# timed
for index in range(4):
    generate_plant_scan([0, 2, 3, 5], index, "ci", 1, "consistent", False,
                        f"{work}/s{index}.ply", f"{work}/s{index}.npz")
""",
    "synthetic plant large: 77,448 + 326,032 points": """
from otmorph.stages.synthetic import generate_plant_scan
# timed
for index in range(2):
    generate_plant_scan([0, 1], index, "large", 1, "consistent", False,
                        f"{work}/s{index}.ply", f"{work}/s{index}.npz")
""",
    "synthetic paint ci: 6 slices 96×96": """
from otmorph.stages.synthetic import generate_paint
# timed
generate_paint("sparkling_brown", "ci", 1, f"{work}/paint")
""",
    "synthetic paint full: 68 slices 480×480": """
from otmorph.stages.synthetic import generate_paint
# timed
generate_paint("sparkling_brown", "full", 1, f"{work}/paint")
""",
    "paint_ingest full: 68 slices 480×480 (188 MB raw)": """
from otmorph.stages.ingest import ingest_paint
# timed
ingest_paint(PAINT_FULL, f"{work}/p.npz", f"{work}/p.json")
""",
    "paint statistics full: 68 slices 480×480, all mip levels, c_max 50, 2 processes": """
from otmorph.io.paints import read_paint_directory
from otmorph.paints.statistics import paint_statistics
flakes = read_paint_directory(PAINT_FULL).flakes
# timed
statistics = paint_statistics(flakes, workers=2)
size = statistics.nbytes()
FIGURES = {"levels": len(statistics.sizes), "representation MB": f"{size / 1e6:.2f}",
           "raw MB": f"{flakes.nbytes / 1e6:.1f}", "ratio": f"1:{flakes.nbytes / size:.0f}"}
""",
}

# Paint mixing on three synthetic "full" paints (68 slices of 480 × 480, all 9 mip levels),
# ingested and with their statistics, laid out as the workflow's results/paints/<paint>
# under PAINTS_FULL. File I/O is timed (the thesis' 50 s and 103 s included it).
_MIX = """
from otmorph.cli import main
import otmorph.stages.mixes, ot
# timed
assert main(["paint-mix", *[f"{PAINTS_FULL}/{name}" for name in PAINTS],
             "--output-directory", f"{work}/mix"]) == 0
import json
summary = json.load(open(f"{work}/mix/material.json"))
FIGURES = {"rows": len(summary["clusters_per_row"]), "widest row": summary["width"],
           "MB": f"{summary['memory']['interpolatable_bytes'] / 1e6:.2f}",
           "growth over the paints": f"{summary['memory']['growth_over_paints']:.2f}"}
"""
_REALISE = """
import statistics, time
import numpy as np
from otmorph.cli import main
from otmorph.io.artifacts import read_npz
from otmorph.paints.mixing import FlakeRealiser, InterpolatableFlakes
main(["paint-mix", f"{PAINTS_FULL}/brown", f"{PAINTS_FULL}/blue", "--output-directory",
      f"{work}/mix"])
arrays = read_npz(f"{work}/mix/material.npz")
material = InterpolatableFlakes.from_arrays(
    {key[7:]: value for key, value in arrays.items() if key.startswith("flakes_")})
end = int(material.row_offsets[material.num_slices])
level0 = InterpolatableFlakes(material.row_offsets[: material.num_slices + 1],
    material.probabilities[:end], material.corners[:end], material.sources[:end],
    material.sizes[:1], material.num_slices)
realisers = {name: FlakeRealiser(m, arrays["random"], arrays["offsets"], 500)
             for name, m in (("all levels", material), ("level 0", level0))}
# timed
FIGURES = {}
for name, realiser in realisers.items():
    texture = realiser.box_corners((1.0, 0.0))  # the buffer an interactive caller reuses
    for label, (low, high) in (("inside [0, 1]", (0.0, 1.0)), ("extrapolating", (1.05, 1.5))):
        times = []
        for step in range(500):
            t = low + (high - low) * step / 499
            started = time.perf_counter()
            realiser.box_corners((1 - t, t), out=texture)
            times.append(time.perf_counter() - started)
        FIGURES[f"{name}, {label} ms"] = f"{1e3 * statistics.median(times):.3f}"
"""
CASES["paint_mix full: 2 paints (brown, blue), 68 slices × 9 levels, file I/O included"] = (
    "PAINTS = ['brown', 'blue']\n" + _MIX
)
CASES["paint_mix full: 3 paints (brown, blue, flipflop), file I/O included"] = (
    "PAINTS = ['brown', 'blue', 'flipflop']\n" + _MIX
)
CASES["paint_mix full: 5 paints (+ brown_2, blue_2, other seeds), file I/O included"] = (
    "PAINTS = ['brown', 'blue', 'flipflop', 'brown_2', 'blue_2']\n" + _MIX
)
CASES[
    "realise a 2-paint full mix: the box-corner texture, median of 500 realisations (one core)"
] = _REALISE

# Offscreen rendering at 640 × 480 (EGL, Mesa llvmpipe on the CPU): plant points through
# pyrender, the car-paint shader on a sphere. Median of 10 frames after one warm-up frame.
_RENDER_POINTS = """
import statistics, time
import numpy as np
from otmorph.render.plant_previews import AnimationFrame, render_frames
rng = np.random.default_rng(0)
frames = [AnimationFrame(float(k), rng.random((COUNT, 3), dtype=np.float32),
                         rng.random((COUNT, 3), dtype=np.float32), k == 0) for k in range(11)]
# timed
times, last = [], time.perf_counter()
for frame, image in render_frames(frames, 640, 480):
    now = time.perf_counter(); times.append(now - last); last = now
FIGURES = {"ms per frame (median of 10 after the first)":
           f"{1e3 * statistics.median(times[1:]):.1f}"}
"""
for _count in (20000, 200000):
    CASES[f"render plant points 640×480, {_count:,} points (pyrender, EGL)"] = (
        f"COUNT = {_count}\n" + _RENDER_POINTS
    )
CASES["render a paint sphere 640×480, car-paint GLSL shader"] = """
import statistics, time
from otmorph.io.paints import read_paint_directory
from otmorph.paints.statistics import paint_statistics
from otmorph.render.car_paint_renderer import CarPaintRenderer, PaintForRendering
paint = read_paint_directory(PAINT_FULL)
textures = paint_statistics(paint.flakes, workers=2)
renderer = CarPaintRenderer(640, 480)
renderer.load(PaintForRendering(textures, paint.color_table, paint.diffuse, paint.lobes,
                                paint.clearcoat_ior, paint.grid))
renderer.sphere()
# timed
times = []
for _ in range(10):
    started = time.perf_counter(); renderer.sphere(); times.append(time.perf_counter() - started)
FIGURES = {"ms per frame (median of 10)": f"{1e3 * statistics.median(times):.1f}"}
"""

# The mix viewer page (results/mixes/<mix>/viewer.html) in headless Chromium, a 2-paint full
# mix: every frame sets new weights (t from -0.25 to 1.25), realises them in the page, uploads
# the box corners and colour table and draws the 512 x 512 sphere, then waits for the GPU.
# Beside it, the same sphere offscreen (CarPaintRenderer, Mesa), realised in Python each frame.
CASES["viewer page: 2-paint full mix, weights changed every frame, 512×512 sphere (Chromium)"] = """
import statistics, time
import numpy as np
from playwright.sync_api import sync_playwright
from otmorph.cli import main
from otmorph.io.artifacts import read_npz
from otmorph.paints.analytic import mix_analytic
from otmorph.paints.slice_grid import SliceGrid
from otmorph.render.browser import launch_chromium, page_url
from otmorph.render.car_paint_renderer import CarPaintRenderer, PaintForRendering
from otmorph.stages.mixes import material_paints, material_realiser
from otmorph.stages.paint_render import UV_SCALE
from otmorph.stages.viewers import write_mix_viewer
main(["paint-mix", f"{PAINTS_FULL}/brown", f"{PAINTS_FULL}/blue", "--output-directory",
      f"{work}/mix"])
write_mix_viewer("full", f"{work}/mix/material.npz", f"{work}/mix/material.json", "full",
                 [[0.5, 0.5]], f"{work}/viewer.html")
playwright = sync_playwright().start()
browser = launch_chromium(playwright)
page = browser.new_page(viewport={"width": 1280, "height": 900})
page.goto(page_url(f"{work}/viewer.html"))
page.wait_for_function("window.otmorphViewer !== undefined")
page.evaluate("window.otmorphViewer.benchmark(3)")
# timed
sphere = page.evaluate("window.otmorphViewer.benchmark(30)")
page.select_option("#geometry", "panel")
panel = page.evaluate("window.otmorphViewer.benchmark(30)")
browser.close()
playwright.stop()
arrays = read_npz(f"{work}/mix/material.npz")
realiser, paints = material_realiser(arrays), material_paints(arrays)
import json
grid = SliceGrid.from_dict(json.load(open(f"{work}/mix/material.json"))["slice_grid"])
renderer = CarPaintRenderer(512, 512)
times = []
for t in np.linspace(-0.25, 1.25, 10):
    started = time.perf_counter()
    weights = np.array([1 - t, t])
    analytic, _ = mix_analytic(paints, weights)
    renderer.load(PaintForRendering(realiser.realise(weights), analytic.color_table,
                                    analytic.diffuse, analytic.lobes, analytic.clearcoat_ior, grid))
    renderer.sphere(UV_SCALE)
    times.append(time.perf_counter() - started)
renderer.close()
FIGURES = {"page fps, sphere (median frame)": f"{sphere['fps']:.1f}",
           "page fps, flat panel": f"{panel['fps']:.1f}",
           "realisation in the page ms": f"{sphere['median_realise_ms']:.2f}",
           "offscreen Mesa fps, same sphere": f"{1 / statistics.median(times):.1f}",
           "browser's WebGL": sphere["renderer"]}
"""

# Segmentation and matching against points per scan: the last two scans of a synthetic
# "large" sequence (about 301k and 326k points) subsampled to N points each, no labels,
# workflow defaults. Peak RSS includes generating the plant.
_STRUCTURE = """
import numpy as np
from otmorph.plants.match import match_segments
from otmorph.plants.segment import segment_thin_structures
from otmorph.synthetic.plants import PlantModel, synthetic_scan
model = PlantModel([0.0, 0.9, 1.0], preset="large", seed=1)
rng = np.random.default_rng(0)
clouds = [synthetic_scan(model, index, labels="none").points for index in (1, 2)]
clouds = [cloud[np.sort(rng.choice(len(cloud), min(COUNT, len(cloud)), replace=False))]
          for cloud in clouds]
# timed
segmentations = [segment_thin_structures(cloud, voxel_fraction=0.02, min_segment_fraction=0.01,
                                         skeleton=SKELETON) for cloud in clouds]
match_segments(clouds[0], segmentations[0], clouds[1], segmentations[1], merge=True,
               rescue_factor=2.0, open_junctions=SKELETON == "level_sets")
"""
for _skeleton, _label in (("spanning_tree", ""), ("level_sets", ", level-set skeleton")):
    for _count in (5000, 50000, 260000):
        CASES[f"segment 2 scans + match, {_count:,} points each (synthetic large{_label})"] = (
            f"COUNT = {_count}\nSKELETON = {_skeleton!r}\n" + _STRUCTURE
        )

# Registration: a later scan under a random rigid motion (any axis), aligned onto its grown
# predecessor, with the up-axis turns alone and with the global rotation search beside them.
# "ci": scans 1 → 2 of the ci preset (about 3k and 4k points); "large": the last two scans
# of the large preset (about 301k and 326k points). Generating the plant is not timed.
_ALIGN = """
import warnings
import numpy as np
from scipy.spatial.transform import Rotation
from otmorph.plants.align import align_pair
from otmorph.synthetic.plants import PlantModel, synthetic_scan
warnings.simplefilter("ignore")
model = PlantModel(TIMES, preset=PRESET, seed=1)
earlier, later = (synthetic_scan(model, index, labels="none").points for index in PAIR)
rotation = Rotation.random(random_state=np.random.default_rng(5)).as_matrix()
moved = later @ rotation.T + [400.0, -300.0, 200.0]
# timed
result = align_pair(moved, earlier, global_search=GLOBAL)
cosine = (np.trace(result.transform[:3, :3] @ rotation) - 1) / 2
angle = np.degrees(np.arccos(np.clip(cosine, -1, 1)))
FIGURES = {"route": result.route, "accepted": str(result.accepted), "angle error °": f"{angle:.1f}"}
"""
for _preset, _times, _pair in (
    ("ci", [0.0, 2.0, 3.0, 5.0], (1, 2)),
    ("large", [0.0, 0.9, 1.0], (1, 2)),
):
    for _global, _label in ((False, "up-axis turns only"), (True, "with the global search")):
        CASES[f"align a randomly turned {_preset} pair, {_label}"] = (
            f"PRESET = {_preset!r}\nTIMES = {_times}\nPAIR = {_pair}\nGLOBAL = {_global}\n" + _ALIGN
        )

# A flat rosette whose wide leaves rise and turn between its two scans (the correspondence
# suite's, organ times 0 and 1), under a random rigid motion. The true pose overlaps only
# 0.10, the plant upside down 0.63: before the height-profile test it was accepted upside
# down (172.6° off); now the upside-down pose loses and the alignment stops with the figures.
_ALIGN_ROSETTE = """
import sys, warnings
import numpy as np
from scipy.spatial.transform import Rotation
sys.path.insert(0, ROOT)
from benchmarks.correspondence import _rosette
from otmorph.plants.align import align_pair
from otmorph.synthetic.organs import organ_scan
warnings.simplefilter("ignore")
organs = _rosette(5)
earlier = organ_scan(organs, 0.0, 60, 0.02, seed=1)[0]
later = organ_scan(organs, 1.0, 60, 0.02, seed=2)[0]
rotation = Rotation.random(random_state=np.random.default_rng(7)).as_matrix()
moved = later @ rotation.T + [5.0, -3.0, 2.0]
# timed
result = align_pair(moved, earlier)
cosine = (np.trace(result.transform[:3, :3] @ rotation) - 1) / 2
angle = np.degrees(np.arccos(np.clip(cosine, -1, 1)))
FIGURES = {"route": result.route, "accepted": str(result.accepted), "angle error °": f"{angle:.1f}"}
"""
CASES["align a randomly turned rosette whose leaves rise and turn (too little overlap: stops)"] = (
    f"ROOT = {str(ROOT)!r}\n" + _ALIGN_ROSETTE
)

_EXACT = """
import numpy as np
import ot
from otmorph.transport import solve_exact
rng = np.random.default_rng(0)
weights = np.full(SIZE, 1.0 / SIZE)
cost = ot.dist(rng.normal(size=(SIZE, 3)), rng.normal(size=(SIZE, 3)))
# timed
solve_exact(weights, weights, cost, solver=SOLVER)
"""
for _size in (50, 200):
    for _solver in ("network_simplex", "cbc"):
        CASES[f"solve_exact {_size}×{_size}, {_solver}"] = (
            f"SIZE = {_size}\nSOLVER = {_solver!r}\n" + _EXACT
        )

# Point-cloud transport on a noisy helix tube against an independent resampling (the hard
# case: long thin shapes converge slowest). Cases set FIGURES, shown in the table's last column.
# The solvers are timed on the thesis' kNN support (guide="none"): the coarse guide, the
# plant stage's default, is measured on the large pair below, where it matters.
_HELIX = """
import numpy as np
rng = np.random.default_rng(0)
t = np.linspace(0, 20, COUNT)
helix = np.column_stack([np.cos(t), np.sin(t), t / 5])
x = helix + rng.normal(0, 0.05, (COUNT, 3))
y = helix[rng.permutation(COUNT)] + rng.normal(0, 0.05, (COUNT, 3))
"""
_SINKHORN = (
    _HELIX
    + """
import warnings
from otmorph.transport import sparse_sinkhorn
warnings.simplefilter("ignore")
# timed
result = sparse_sinkhorn(x, y, tol=1e-3, max_iter=MAX_ITER, guide="none")
FIGURES = {"iterations": result.iterations, "marginal error": f"{result.marginal_error:.1e}",
           "converged": result.converged, "edges": result.diagnostics["support_edges"],
           "cost": f"{result.cost:.6g}"}
"""
)
_SPARSE_EXACT = (
    _HELIX
    + """
from otmorph.transport import sparse_network_simplex
# timed
result = sparse_network_simplex(x, y, guide="none")
FIGURES = {"cost": f"{result.cost:.6g}", "marginal error": f"{result.marginal_error:.1e}",
           "edges": result.diagnostics["support_edges"]}
"""
)
for _count, _max_iter in ((10000, 50000), (30000, 50000), (100000, 8000)):
    CASES[f"sparse_sinkhorn helix {_count:,} × {_count:,}, k = 15, tol 1e-3"] = (
        f"COUNT = {_count}\nMAX_ITER = {_max_iter}\n" + _SINKHORN
    )
    CASES[f"  sparse_network_simplex helix {_count:,}"] = f"COUNT = {_count}\n" + _SPARSE_EXACT

# One iteration's memory traffic at 330k points: two CSR products (data, 32-bit indices,
# gathered vector entries) and the row pointers, against a numpy copy of 512 MiB. The
# per-iteration time is the difference of a 400- and a 100-iteration run on one prebuilt
# (Z-ordered, feasible) support, so set-up does not count.
_PER_ITERATION = (
    "COUNT = 330000\n"
    + _HELIX
    + """
import time
import warnings
from otmorph.transport import knn_support, sparse_sinkhorn
from otmorph.transport._support import morton_order
warnings.simplefilter("ignore")
low, high = np.minimum(x.min(0), y.min(0)), np.maximum(x.max(0), y.max(0))
x, y = x[morton_order(x, low, high)], y[morton_order(y, low, high)]
support = knn_support(x, y, 15)
# timed
began = time.perf_counter()
sparse_sinkhorn(x, y, support=support, max_iter=100, threads=THREADS)
middle = time.perf_counter()
sparse_sinkhorn(x, y, support=support, max_iter=400, threads=THREADS)
per_iteration = (time.perf_counter() - middle - (middle - began)) / 300
edges = len(support.rows)
traffic = 2 * edges * (8 + 4 + 8) + 2 * 4 * COUNT * 8
FIGURES = {"edges": edges, "ms per iteration": f"{1000 * per_iteration:.1f}",
           "MB moved per iteration": f"{traffic / 1e6:.0f}",
           "GB/s effective": f"{traffic / per_iteration / 1e9:.2f}"}
"""
)
for _threads in (1, 2):
    CASES[f"sparse_sinkhorn helix 330,000: time per iteration, {_threads} thread(s)"] = (
        f"THREADS = {_threads}\n" + _PER_ITERATION
    )
CASES["numpy copy of 512 MiB (memory bandwidth reference)"] = """
import numpy as np
source = np.ones(64 * 2**20)
target = np.empty_like(source)
np.copyto(target, source)
# timed
for _ in range(10):
    np.copyto(target, source)
FIGURES = {"GB/s (read + write)": f"{10 * 2 * source.nbytes / SECONDS_SO_FAR() / 1e9:.1f}"}
"""

# POT's dense log-domain Sinkhorn on the complete cost matrix, beside ours on the sparse
# support, same ε (0.1 × the median support edge cost). At this ε POT's dense iterations
# are far too slow to converge (its ε-scaling variant did not finish 1,000 points in
# 300 s), so it runs 50 iterations for the per-iteration cost; the costs are compared
# with the exact dense optimum (POT's emd2, not timed).
_DENSE = (
    _HELIX
    + """
import ot
from otmorph.transport import knn_support
support = knn_support(x, y, 15)
epsilon = 0.1 * float(np.median(support.costs[support.costs > 0]))
weights = np.full(COUNT, 1.0 / COUNT)
cost = ot.dist(x, y)
exact = ot.emd2(weights, weights, cost, numItermax=10**8)
# timed
plan, log = ot.sinkhorn(weights, weights, cost, epsilon, method="sinkhorn_log",
                        stopThr=0.0, numItermax=50, log=True, warn=False)
error = np.abs(plan.sum(1) - weights).sum() + np.abs(plan.sum(0) - weights).sum()
FIGURES = {"iterations": 50, "ms per iteration": f"{1000 * SECONDS_SO_FAR() / 50:.1f}",
           "marginal error": f"{error:.1e}",
           "cost / exact dense": f"{np.sum(plan * cost) / exact:.4f}"}
"""
)
CASES["POT dense ot.sinkhorn (log) helix 2,000 × 2,000, same ε, 50 iterations"] = (
    "COUNT = 2000\n" + _DENSE
)
CASES["  sparse_sinkhorn, same points, to tol 1e-3"] = (
    "COUNT = 2000\nMAX_ITER = 50000\n"
    + _SINKHORN.replace(
        "# timed",
        "import ot\nuniform = np.full(COUNT, 1 / COUNT)\n"
        "exact = ot.emd2(uniform, uniform, ot.dist(x, y))\n# timed",
    )
    + """
FIGURES["ms per iteration"] = f"{1000 * SECONDS_SO_FAR() / result.iterations:.2f}"
FIGURES["cost / exact dense"] = f"{result.cost / exact:.4f}"
"""
)

# A whole pair of synthetic scans: segmentation of both scans (no labels), matching, and
# transport within the matched segments (2 threads). PRESET "large" is the thesis' synthetic
# tree 2 (about 77k → 326k points); "million" the scale case, 1,000,000 points each, which
# takes minutes and so runs once.
_PAIR_SCANS = """
import time
import numpy as np
from otmorph.plants.match import match_segments
from otmorph.plants.segment import segment_thin_structures
from otmorph.plants.segment_transport import MatchProblem, TransportSettings, transport_matches
from otmorph.plants.virtual import growth_source
from otmorph.synthetic.plants import PlantModel, synthetic_scan
model = PlantModel([0.0, 1.0], preset=PRESET, seed=1)
clouds = [synthetic_scan(model, index, labels="none").points for index in (0, 1)]
"""
_PAIR_PROBLEMS = """
problems_started = time.perf_counter()
segmentations = [segment_thin_structures(c, voxel_fraction=0.02, min_segment_fraction=0.01)
                 for c in clouds]
segment_s = time.perf_counter() - problems_started
matches = match_segments(clouds[0], segmentations[0], clouds[1], segmentations[1], merge=True,
                         rescue_factor=2.0)
match_s = time.perf_counter() - problems_started
problems = []
for match in matches:
    if match.kind == "matched":
        problems.append(MatchProblem(segmentations[0].group_members(match.source),
                                     segmentations[1].group_members(match.target)))
    elif match.kind == "growth":
        target = segmentations[1].group_members(match.target)
        anchor = segmentations[0].group_members(match.anchor)
        problems.append(MatchProblem(growth_source(clouds[0], anchor, clouds[1][target], 30),
                                     target))
"""
_PAIR_TRANSPORT = """
settings = TransportSettings(max_gap=globals().get("MAX_GAP"),
                             solver=globals().get("SOLVER", "network_simplex"),
                             pricing_epsilon_factor=globals().get(
                                 "PRICING_EPSILON_FACTOR",
                                 TransportSettings().pricing_epsilon_factor))
pairs, records = transport_matches(clouds[0], clouds[1], problems, settings, 2)
upper = sum(r.get("upper_bound", r.get("cost", 0)) for r in records)  # a feasible plan's cost
FIGURES = {"points": [len(c) for c in clouds], "problems": len(problems), "pairs": len(pairs),
           "segment s": f"{segment_s:.1f}", "match s": f"{match_s - segment_s:.1f}",
           "ot s": f"{time.perf_counter() - problems_started - match_s:.1f}",
           "largest problem": max(max(r["sizes"]) for r in records),
           "slowest problem s": f"{max(r['seconds'] for r in records):.1f}",
           "widest gap to the optimum": f"{max(r.get('optimality_gap') or 0 for r in records):.2%}",
           "summed cost": f"{sum(r.get('cost', 0) for r in records):.4f}",
           "summed lower bound": f"{sum(r.get('lower_bound') or 0 for r in records):.4f}",
           "summed upper bound": f"{upper:.4f}",
           "solves": sum(r.get("rounds", 1) for r in records if "cost" in r)}
"""
# The pool's schedule on the large pair's problems: largest first (what transport_matches
# does) against plain match order, alternating, medians of 3 in one process.
_SCHEDULES = """
from concurrent.futures import ThreadPoolExecutor
import statistics
from otmorph.plants.segment_transport import _solve_one
settings = TransportSettings()
def match_order():
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda n: _solve_one(clouds[0], clouds[1], problems[n], settings, n, 1),
                      range(len(problems))))
def largest_first():
    transport_matches(clouds[0], clouds[1], problems, settings, 2)
# timed
times = {"largest first": [], "match order": []}
for _ in range(3):
    for name, schedule in (("largest first", largest_first), ("match order", match_order)):
        started = time.perf_counter()
        schedule()
        times[name].append(time.perf_counter() - started)
medians = {name: statistics.median(values) for name, values in times.items()}
FIGURES = {f"{name} s": f"{value:.2f}" for name, value in medians.items()}
FIGURES["ratio"] = f"{medians['largest first'] / medians['match order']:.3f}"
"""
# The same problems on the coarse-guided support (the default) and on the raw kNN support
# (the thesis'), alternating, medians of 3 in one process: seconds, summed transport cost
# and the summed certified lower bound on the optimum over all pairs.
_GUIDES = """
import dataclasses
import statistics
# timed
times, costs, bounds = {"coarse": [], "none": []}, {}, {}
for _ in range(3):
    for guide in ("coarse", "none"):
        settings = dataclasses.replace(TransportSettings(), guide=guide)
        started = time.perf_counter()
        _, records = transport_matches(clouds[0], clouds[1], problems, settings, 2)
        times[guide].append(time.perf_counter() - started)
        costs[guide] = sum(r["cost"] for r in records if "cost" in r)
        bounds[guide] = sum(r["lower_bound"] for r in records if "cost" in r)
FIGURES = {f"{guide} s": f"{statistics.median(times[guide]):.2f}" for guide in times}
FIGURES.update({f"{guide} cost": f"{costs[guide]:.2f}" for guide in costs})
FIGURES["optimum ≥"] = f"{max(bounds.values()):.2f}"
FIGURES["cost ratio none / coarse"] = f"{costs['none'] / costs['coarse']:.3f}"
"""
CASES["large pair 77k → 326k: segment + match + ot (network simplex, 2 threads)"] = (
    "PRESET = 'large'\n" + _PAIR_SCANS + "# timed\n" + _PAIR_PROBLEMS + _PAIR_TRANSPORT
)
CASES["  the same, every problem priced to a certified gap ≤ 2 % (max_gap 0.02)"] = (
    "PRESET = 'large'\nMAX_GAP = 0.02\n"
    + _PAIR_SCANS
    + "# timed\n"
    + _PAIR_PROBLEMS
    + _PAIR_TRANSPORT
)
CASES["  the same with solver priced_sinkhorn (certified, max_gap 0.02)"] = (
    "PRESET = 'large'\nSOLVER = 'priced_sinkhorn'\n"
    + _PAIR_SCANS
    + "# timed\n"
    + _PAIR_PROBLEMS
    + _PAIR_TRANSPORT
)
CASES["  the same with solver auto and max_gap null (one solve per network-simplex problem)"] = (
    "PRESET = 'large'\nSOLVER = 'auto'\n"
    + _PAIR_SCANS
    + "# timed\n"
    + _PAIR_PROBLEMS
    + _PAIR_TRANSPORT
)
CASES[
    "  the same with solver auto and max_gap 0.02 (the default: priced_sinkhorn from 32,000 "
    "points, the network simplex's problems priced)"
] = (
    "PRESET = 'large'\nSOLVER = 'auto'\nMAX_GAP = 0.02\n"
    + _PAIR_SCANS
    + "# timed\n"
    + _PAIR_PROBLEMS
    + _PAIR_TRANSPORT
)
CASES["  the same with priced_sinkhorn at pricing_epsilon_factor 0.01"] = (
    "PRESET = 'large'\nSOLVER = 'priced_sinkhorn'\nPRICING_EPSILON_FACTOR = 0.01\n"
    + _PAIR_SCANS
    + "# timed\n"
    + _PAIR_PROBLEMS
    + _PAIR_TRANSPORT
)
CASES["  its transport only, largest problems first vs match order (medians of 3 inside)"] = (
    "PRESET = 'large'\n" + _PAIR_SCANS + _PAIR_PROBLEMS + _SCHEDULES
)
CASES["  its transport only, coarse-guided vs raw kNN support (medians of 3 inside)"] = (
    "PRESET = 'large'\n" + _PAIR_SCANS + _PAIR_PROBLEMS + _GUIDES
)
# Pricing refinement, round by round, on the large pair's three largest matched problems:
# the certified gap after 1, 2 and all solves, and the exact optimum (POT's dense ot.emd2)
# of the smallest of the three beside them.
_PRICING = """
import ot
from otmorph.plants.segment_transport import gaussian_prealignment
from otmorph.transport import sparse_network_simplex
sizes = sorted(((len(p.source_points) * len(p.target_points), n) for n, p in enumerate(problems)
                if p.decay_target is None), reverse=True)[:3]
# timed
FIGURES = {}
for rank, (_, number) in enumerate(sizes):
    problem = problems[number]
    x, y = clouds[0][problem.source_points], clouds[1][problem.target_points]
    x = gaussian_prealignment(x, y)
    results = [sparse_network_simplex(x, y, max_gap=gap, max_rounds=rounds)
               for gap, rounds in ((None, 1), (0.0, 2), (0.0, 16))]
    figures = [f"{len(x)}×{len(y)}"]
    figures += [f"gap {r.diagnostics['optimality_gap']:.2%} cost {r.cost:.6f} "
                f"({r.diagnostics['rounds']} solves)" for r in results]
    if rank == 2:
        optimum = ot.emd2(np.full(len(x), 1 / len(x)), np.full(len(y), 1 / len(y)),
                          ot.dist(x, y), numItermax=10**9)
        figures.append(f"dense exact {optimum:.6f}")
    FIGURES[f"problem {rank + 1}"] = ", ".join(figures)
"""
CASES["  pricing rounds on its three largest problems: gap after 1 / 2 / all solves"] = (
    "PRESET = 'large'\n" + _PAIR_SCANS + _PAIR_PROBLEMS + _PRICING
)
_MILLION = "million-point pair 1M → 1M: segment + match + ot (network simplex, 2 threads; 1 run)"
CASES[_MILLION] = (
    "PRESET = 'million'\n" + _PAIR_SCANS + "# timed\n" + _PAIR_PROBLEMS + _PAIR_TRANSPORT
)
# MAX_GAP as in the config's default: without it the case ran max_gap null (one solve per
# network-simplex problem), which its name did not say until stop 31
_MILLION_AUTO = "  the same at the defaults (solver auto, max_gap 0.02; 1 run)"
CASES[_MILLION_AUTO] = (
    "PRESET = 'million'\nSOLVER = 'auto'\nMAX_GAP = 0.02\n"
    + _PAIR_SCANS
    + "# timed\n"
    + _PAIR_PROBLEMS
    + _PAIR_TRANSPORT
)
SINGLE_RUN_CASES = {
    _MILLION,
    _MILLION_AUTO,
    "  pricing rounds on its three largest problems: gap after 1 / 2 / all solves",
    "  its transport only, coarse-guided vs raw kNN support (medians of 3 inside)",
    "  its transport only, largest problems first vs match order (medians of 3 inside)",
}

_TOMATO_WHOLE = """
import numpy as np
from otmorph.io.scans import load_scan
from otmorph.transport import priced_sinkhorn, sparse_network_simplex
x = load_scan(TOMATO / "03-06.xyz").points.astype(np.float64)
y = load_scan(TOMATO / "03-08.ply").points.astype(np.float64)
"""
_TOMATO_WHOLE_SOLVE = """
if SOLVER == "priced_sinkhorn":
    result = priced_sinkhorn(x, y, threads=2)
    diagnostics = result.diagnostics
    FIGURES = {"upper bound": f"{diagnostics['upper_bound']:.3f}",
               "iterations": result.iterations, "runs": diagnostics["rounds"],
               "ε levels": len(diagnostics["epsilon_levels"])}
else:
    result = sparse_network_simplex(x, y)
    diagnostics = result.diagnostics
    FIGURES = {"cost": f"{result.cost:.3f}"}
FIGURES["lower bound"] = f"{diagnostics['lower_bound']:.3f}"
FIGURES["certified gap"] = f"{diagnostics['optimality_gap']:.2%}"
"""
TOMATO_CASES: dict[str, str] = {
    "ingest_scan tomato 03-10.ply (261k points), otmorph PLY reader": """
from otmorph.io.scans import load_scan
# timed
load_scan(TOMATO / "03-10.ply")
""",
    "  same file, open3d.io.read_point_cloud (reference)": """
import numpy as np
import open3d as o3d
# timed
np.asarray(o3d.io.read_point_cloud(str(TOMATO / "03-10.ply")).points)
""",
    "ingest_scan tomato 03-06.xyz (50k points, text)": """
from otmorph.io.scans import load_scan
# timed
load_scan(TOMATO / "03-06.xyz")
""",
    # One whole-cloud problem of real scans: days 1 → 3, no segments (the evaluation's
    # baseline transport has this shape), each solver in its own process.
    "tomato4d days 1 → 3 whole clouds (50k → 180k points), priced_sinkhorn, 2 threads": (
        _TOMATO_WHOLE + "SOLVER = 'priced_sinkhorn'\n# timed\n" + _TOMATO_WHOLE_SOLVE
    ),
    "  the same, network simplex (one solve on the guided support)": (
        _TOMATO_WHOLE + "SOLVER = 'network_simplex'\n# timed\n" + _TOMATO_WHOLE_SOLVE
    ),
}

_RUNNER = """
import json, resource, sys, time
from pathlib import Path
work, TOMATO, PAINT_FULL, PAINTS_FULL = sys.argv[1], Path(sys.argv[2]), sys.argv[3], sys.argv[4]
setup, timed = sys.stdin.read().split("# timed\\n")
exec(compile(setup, "setup", "exec"))
_case_started = time.perf_counter()
SECONDS_SO_FAR = lambda: time.perf_counter() - _case_started
exec(compile(timed, "case", "exec"))
elapsed = time.perf_counter() - _case_started
peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
figures = globals().get("FIGURES", {})
print(json.dumps({"seconds": elapsed, "peak_mib": peak_mib, "figures": figures}, default=str))
"""


def run_case(code: str, paint_full: str, paints_full: str) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as work:
        result = subprocess.run(
            [sys.executable, "-c", _RUNNER, work, str(TOMATO), paint_full, paints_full],
            input=code,
            capture_output=True,
            text=True,
            check=True,
        )
    return json.loads(result.stdout.strip().splitlines()[-1])


def _prepare_paints(folder: str) -> None:
    """Five full synthetic paints, ingested and with statistics, as results/paints/<paint>."""
    for name, model, seed in (
        ("brown", "sparkling_brown", 1),
        ("blue", "weak_blue", 1),
        ("flipflop", "flip_flop", 1),
        ("brown_2", "sparkling_brown", 2),
        ("blue_2", "weak_blue", 2),
    ):
        paint = f"{folder}/{name}"
        steps = [
            ["synthetic-paint", "--model", model, "--preset", "full", "--seed", str(seed),
             "--output", f"{folder}/source/{name}"],
            ["paint-ingest", f"{folder}/source/{name}", "--output-arrays",
             f"{paint}/ingest/flakes.npz", "--output-summary", f"{paint}/ingest/paint.json"],
            ["paint-stats", f"{paint}/ingest/flakes.npz", f"{paint}/ingest/paint.json",
             "--threads", "2", "--output-directory", f"{paint}/stats"],
        ]  # fmt: skip
        for step in steps:
            subprocess.run(
                [sys.executable, "-m", "otmorph.cli", *step], capture_output=True, check=True
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--only", help="run only the cases whose name contains this text (table to stdout only)"
    )
    arguments = parser.parse_args()
    cases = dict(CASES)
    if TOMATO.is_dir():
        cases.update(TOMATO_CASES)
    if arguments.only:
        cases = {name: code for name, code in cases.items() if arguments.only in name}
    with tempfile.TemporaryDirectory() as paint_folder:
        # generated in a child process: a child inherits the parent's peak RSS
        paint_full = f"{paint_folder}/full"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "otmorph.cli",
                "synthetic-paint",
                "--model",
                "sparkling_brown",
                "--preset",
                "full",
                "--seed",
                "1",
                "--output",
                paint_full,
            ],
            capture_output=True,
            check=True,
        )
        paints_full = f"{paint_folder}/paints"
        if any("PAINTS_FULL" in code for code in cases.values()):  # minutes: only when used
            _prepare_paints(paints_full)
        rows = []
        for name, code in cases.items():
            repeats = 1 if name in SINGLE_RUN_CASES else arguments.repeats
            runs = [run_case(code, paint_full, paints_full) for _ in range(repeats)]
            seconds = statistics.median(run["seconds"] for run in runs)
            peak = statistics.median(run["peak_mib"] for run in runs)
            figures = "; ".join(f"{k} {v}" for k, v in runs[0].get("figures", {}).items())
            rows.append((name, seconds, peak, figures))
            print(f"{name}: {seconds:.3f} s, {peak:.0f} MiB {figures}", file=sys.stderr)
    by_name = {name: seconds for name, seconds, _, _ in rows}
    lines = [
        f"# otmorph benchmarks (median of {arguments.repeats} runs, one process each)",
        "",
        "| case | median wall time (s) | median peak RSS (MiB) | figures (first run) |",
        "|---|---:|---:|---|",
    ]
    lines += [
        f"| {name} | {seconds:.3f} | {peak:.0f} | {figures} |"
        for name, seconds, peak, figures in rows
    ]
    lines.append("")
    if arguments.only:
        print("\n".join(lines))
        return
    for size in (50, 200):
        simplex = by_name[f"solve_exact {size}×{size}, network_simplex"]
        cbc = by_name[f"solve_exact {size}×{size}, cbc"]
        lines.append(f"Ratio CBC / network simplex at {size}×{size}: {cbc / simplex:.0f}.")
    for count in (10000, 30000, 100000):
        sinkhorn = by_name[f"sparse_sinkhorn helix {count:,} × {count:,}, k = 15, tol 1e-3"]
        exact = by_name[f"  sparse_network_simplex helix {count:,}"]
        lines.append(
            f"Ratio sparse Sinkhorn / sparse network simplex at {count:,}: {sinkhorn / exact:.0f}."
        )
    ours = "ingest_scan tomato 03-10.ply (261k points), otmorph PLY reader"
    reference = "  same file, open3d.io.read_point_cloud (reference)"
    if ours in by_name:
        lines += [
            "",
            f"Ratio otmorph PLY reader / open3d on the same file: "
            f"{by_name[ours] / by_name[reference]:.2f} (imports not timed).",
        ]
    OUTPUT.mkdir(parents=True, exist_ok=True)
    (OUTPUT / "results.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
