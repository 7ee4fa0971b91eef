"""Leave-one-out suite for plant correspondence: segment-wise against the baselines.

Usage::

    .venv/bin/python benchmarks/correspondence.py [--only NAME] [--skip-tomato] [--fresh]
        [--second-fresh]

For every case a scan between two others is held out and reconstructed at its
time from its neighbours, and compared with the truth (the generator's
noise-free surface where it is known, else the held-out scan): mean
nearest-neighbour distance reconstruction → truth / truth → reconstruction,
in units of the case's bounding box (longest side 1). Methods:

* ``otmorph``: the segment-wise method with the workflow's defaults
  (segment, match with the candidate choice, transport), as a user runs it;
* ``global OT``: one exact transport (POT ``ot.emd``) between 6,000-point
  subsamples of the whole clouds, interpolated the same way;
* ``hold``: the nearer input scan, unchanged;
* ``true``: the same segment-wise transport given the true organs and their
  correspondence (synthetic cases);
* ``true segments``: the true organs as segments, names hidden, matched by
  otmorph's candidates as unlabelled segments would be: the gap between it and
  ``otmorph`` is the segmentation's share of the loss, the gap between it and
  ``true`` the matching's.

Beside them, per synthetic case, the segmentation's purity on each scan (share
of points whose segment's most common organ is their own) and its segment and
organ counts.

Writes ``benchmarks/output/correspondence.md`` (the table) and ``.json``; the
``.json`` also holds, per case, ``by match``: where otmorph and one global OT
differ, by match (:func:`otmorph.plants.evaluate.differences_by_match`, as
the workflow's evaluation has it).

``--candidates`` also runs every unlabelled case once per matching candidate
(walk, assignment, flow; each forced alone, everything else as chosen) and
adds a table of their figures: how often the criterion picks the candidate
nearest the truth, and what a perfect choice among the candidates would
reach (the criterion's headroom; about three times the run time).

``--fresh`` runs instead the same generators on seeds the suite was never
developed on (the held-out figures a plant nobody tuned to gets): 12 ci
plants (seeds 11–22, scans at days 0 / 1.5 / 3, the even seeds losing a
leaf after the held-out day) and 3 seeds each of the rosette, drooping and
touching plants; writes ``correspondence_fresh.md`` / ``.json``.
``--second-fresh`` runs a second such set, never used for any choice (ci
seeds 51–62, rosette 24–26, drooping 34–36, touching 44–46; writes
``correspondence_second_fresh.md`` / ``.json``).
Cases are built here, apart from the test fixtures: the organ plants of
:mod:`otmorph.synthetic.organs` (rosette, drooping, touching, parts with one
new part), the ci sequences of the default config (and its shedding plant
held out after its leaf is lost), and tomato4d days 1 and 3
where ``../shared/data/tomato4d`` is present.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from otmorph.config import validate_config
from otmorph.io.scans import load_scan
from otmorph.io.segmentation import segmentation_arrays
from otmorph.plants.correspondence import CANDIDATES, correspond_with_settings
from otmorph.plants.evaluate import (
    contingency_table,
    differences_by_match,
    global_exact_pairs,
    nearest_distances,
)
from otmorph.plants.interpolate import interpolate
from otmorph.plants.segment import segment_with_settings
from otmorph.plants.segment_transport import TransportSettings, transport_matches
from otmorph.plants.skeleton_choice import choose_skeleton
from otmorph.plants.virtual import virtual_segments
from otmorph.stages.transport import crossing_price, match_problems
from otmorph.synthetic.organs import Organ, organ_scan, organ_truth
from otmorph.synthetic.plants import PlantModel, synthetic_scan

ROOT = Path(__file__).resolve().parents[1]
OUTPUT = ROOT / "benchmarks" / "output"
GLOBAL_POINTS = 6000
SEGMENT: dict = {}  # segment settings over the defaults (--segment key=value)
TRANSPORT: dict = {}  # transport settings over the defaults (--transport key=value)


@dataclass
class Case:
    name: str
    points: list  # P, Q
    times: tuple  # t_P, t_held, t_Q
    truth: np.ndarray
    names: list | None = None  # organ names of P and Q points (true correspondence)
    labels: str = "none"  # how otmorph is run: none | parts
    config: dict = field(default_factory=dict)


# ------------------------------------------------------------------ generators
def _rosette(seed: int) -> list[Organ]:
    """A short stem with wide leaves that rise and turn while growing, one budding."""
    rng = np.random.default_rng([seed, 11])
    organs = [Organ("stem", "stem", length=(2.0, 3.0), width=0.35, elevation=(1.57, 1.57))]
    count = 5
    for index in range(count):
        azimuth = 2 * np.pi * index / count + rng.normal(0, 0.1)
        turn = rng.uniform(0.25, 0.45) * rng.choice([-1, 1])
        organs.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="stem",
                attach=0.6 + 0.4 * index / count,
                length=(rng.uniform(5, 7), rng.uniform(8, 10)),
                width=0.42,
                elevation=(rng.uniform(0.05, 0.2), rng.uniform(0.55, 0.8)),
                azimuth=(azimuth, azimuth + turn),
                curvature=0.25,
            )
        )
    organs.append(
        Organ(
            "bud",
            "leaf",
            parent="stem",
            attach=1.0,
            length=(0.0, 4.0),
            width=0.35,
            elevation=(1.1, 1.1),
            azimuth=(0.7, 0.7),
            birth=0.3,
        )
    )
    return organs


def _drooping(seed: int) -> list[Organ]:
    """A base organ with an old leaf that droops below it; younger leaves above."""
    rng = np.random.default_rng([seed, 12])
    organs = [Organ("base", "stem", length=(4.0, 5.0), width=0.5, elevation=(1.57, 1.57))]
    organs.append(
        Organ(
            "old",
            "leaf",
            parent="base",
            attach=0.1,
            length=(7.0, 7.5),
            width=0.3,
            elevation=(0.15, -0.55),
            azimuth=(0.3, 0.4),
            curvature=0.3,
        )
    )
    for index in range(4):
        azimuth = 1.5 + 1.4 * index + rng.normal(0, 0.1)
        organs.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="base",
                attach=0.45 + 0.15 * index,
                length=(rng.uniform(4, 5), rng.uniform(6, 7.5)),
                width=0.3,
                elevation=(rng.uniform(0.3, 0.6),) * 2,
                azimuth=(azimuth, azimuth + rng.normal(0, 0.1)),
            )
        )
    organs.append(
        Organ(
            "young",
            "leaf",
            parent="base",
            attach=1.0,
            length=(0, 3.0),
            width=0.3,
            elevation=(0.9, 0.9),
            azimuth=(4.0, 4.0),
            birth=0.35,
        )
    )
    return organs


def _touching(seed: int) -> list[Organ]:
    """Leaves on a stem, two of which swing together until their tips touch."""
    rng = np.random.default_rng([seed, 13])
    organs = [Organ("stem", "stem", length=(9.0, 11.0), width=0.3, elevation=(1.57, 1.57))]
    for index in range(5):
        azimuth = 2.4 * index + rng.normal(0, 0.1)
        organs.append(
            Organ(
                f"leaf{index}",
                "leaf",
                parent="stem",
                attach=0.3 + 0.15 * index,
                length=(rng.uniform(4, 5), rng.uniform(5.5, 6.5)),
                width=0.3,
                elevation=(0.3, 0.35),
                azimuth=(azimuth, azimuth + rng.normal(0, 0.1)),
            )
        )
    # leaf A swings towards leaf B's tip: apart at t = 0, touching at t = 1
    organs.append(
        Organ(
            "A",
            "leaf",
            parent="stem",
            attach=0.68,
            length=(5.0, 6.0),
            width=0.3,
            elevation=(0.1, 0.1),
            azimuth=(5.3, 5.9),
        )
    )
    organs.append(
        Organ(
            "B",
            "leaf",
            parent="stem",
            attach=0.7,
            length=(5.0, 6.0),
            width=0.3,
            elevation=(0.1, 0.1),
            azimuth=(6.9, 6.05),
        )
    )
    return organs


def _parts(seed: int) -> list[Organ]:
    """Nine named parts on a stem and a tenth that appears (R10 beside R1…R9)."""
    rng = np.random.default_rng([seed, 14])
    organs = [Organ("R0", "stem", length=(10.0, 12.0), width=0.3, elevation=(1.57, 1.57))]
    for index in range(1, 10):
        azimuth = 2.39996 * index + rng.normal(0, 0.1)
        organs.append(
            Organ(
                f"R{index}",
                "leaf",
                parent="R0",
                attach=0.1 + 0.09 * index,
                length=(rng.uniform(3, 5), rng.uniform(5, 7)),
                width=0.3,
                elevation=(rng.uniform(0.2, 0.6),) * 2,
                azimuth=(azimuth, azimuth + rng.normal(0, 0.2)),
            )
        )
    organs.append(
        Organ(
            "R10",
            "leaf",
            parent="R0",
            attach=1.0,
            length=(0, 3.5),
            width=0.3,
            elevation=(0.8, 0.8),
            azimuth=(1.0, 1.0),
            birth=0.3,
        )
    )
    return organs


def organ_case(name, organs, density, noise, seed, labels="none") -> Case:
    p, names_p = organ_scan(organs, 0.0, density, noise, seed)
    q, names_q = organ_scan(organs, 1.0, density, noise, seed + 1)
    truth = organ_truth(organs, 0.5, density)
    return Case(name, [p, q], (0.0, 0.5, 1.0), truth, [names_p, names_q], labels)


def ci_cases() -> list[Case]:
    """The default config's synthetic sequences (the generator of the ci run), interior scans."""
    config = validate_config(_default_config_plants())
    cases = []
    for sequence in config["synthetic"]["plants"]:
        model, times = _ci_model(config, sequence)
        scans = [synthetic_scan(model, i, labels="none") for i in range(len(times))]
        for held in range(1, len(times) - 1):
            truth = scans[held].true_points
            cases.append(
                Case(
                    f"ci {sequence} scan {held}",
                    [scans[held - 1].points, scans[held + 1].points],
                    (times[held - 1], times[held], times[held + 1]),
                    truth,
                    [
                        scans[held - 1].true_labels.astype(str),
                        scans[held + 1].true_labels.astype(str),
                    ],
                )
            )
    return cases


def after_a_loss_case() -> Case:
    """The default config's shedding plant held out after its leaf is lost (not a scan time).

    Its leaf falls at 2.5, halfway between scans 2 and 3; the truth is the
    generator's surface at 2.6, rebuilt from scans 1 and 3: a lost part that
    should no longer be there (the shedding scan 2 row holds it still there).
    """
    model, times = _ci_model(validate_config(_default_config_plants()), "shedding")
    scans = [synthetic_scan(model, i, labels="none") for i in (1, 3)]
    held = 2.6
    truth, _ = model.surface_samples(held, len(scans[1].true_points), rng=model.seed)
    return Case(
        f"ci shedding at {held}, after the leaf's loss (scans 1, 3)",
        [scans[0].points, scans[1].points],
        (times[1], held, times[3]),
        truth,
        [scans[0].true_labels.astype(str), scans[1].true_labels.astype(str)],
    )


def _ci_model(config: dict, sequence: str) -> tuple[PlantModel, list[float]]:
    """The generator model of one default-config synthetic sequence, and its scan times."""
    spec = config["synthetic"]["plants"][sequence]
    times = [s["time"] for s in config["plants"][sequence]["scans"]]
    model = PlantModel(times, preset=spec["preset"], seed=spec["seed"], decay=spec["decay"])
    return model, times


def _default_config_plants() -> dict:
    import yaml

    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    return {"plants": config["plants"], "synthetic": config["synthetic"], "seed": 0}


def tomato_cases() -> list[Case]:
    directory = ROOT.parent / "shared" / "data" / "tomato4d"
    if not directory.is_dir():
        return []
    files = {0: "03-05.xyz", 1: "03-06.xyz", 3: "03-08.ply", 5: "03-10.ply"}
    days = {day: load_scan(directory / name).points for day, name in files.items()}
    cases = []
    for held, (before, after) in ((1, (0, 3)), (3, (1, 5))):
        t = tuple(float(d) for d in (before, held, after))
        cases.append(Case(f"tomato4d day {held}", [days[before], days[after]], t, days[held]))
    return cases


def fresh_cases(ci_seeds=range(11, 23), organ_offsets=(1, 2, 3)) -> list[Case]:
    """The suite's generators on seeds it was not developed on (``--fresh``).

    ``second_fresh_cases`` holds a second such set, never used for a choice.
    """
    cases = []
    for seed in ci_seeds:
        times = (0.0, 1.5, 3.0)
        model = PlantModel(list(times), preset="ci", seed=seed, decay=seed % 2 == 0)
        scans = [synthetic_scan(model, i, labels="none") for i in range(len(times))]
        cases.append(
            Case(
                f"ci plant seed {seed}" + (", a leaf lost" if seed % 2 == 0 else ""),
                [scans[0].points, scans[2].points],
                times,
                scans[1].true_points,
                [scans[0].true_labels.astype(str), scans[2].true_labels.astype(str)],
            )
        )
    for offset in organ_offsets:
        for name, generator, base in (
            ("rosette", _rosette, 20),
            ("drooping", _drooping, 30),
            ("touching", _touching, 40),
        ):
            seed = base + offset
            cases.append(organ_case(f"{name} seed {seed}", generator(seed), 60, 0.02, 10 * seed))
    return cases


def second_fresh_cases() -> list[Case]:
    """A second fresh set (``--second-fresh``): ci seeds 51-62, organ plants 24-26, 34-36, 44-46."""
    return fresh_cases(range(51, 63), (4, 5, 6))


def all_cases() -> list[Case]:
    cases = [
        organ_case("rosette (wide leaves rise and turn, one bud)", _rosette(5), 60, 0.02, 50),
        organ_case("drooping old leaf below the base organ", _drooping(6), 60, 0.02, 60),
        organ_case("touching leaves", _touching(7), 60, 0.02, 70),
        organ_case("parts, consistent names, one new part", _parts(8), 60, 0.02, 80, "parts"),
    ]
    return cases + ci_cases() + [after_a_loss_case()]


# --------------------------------------------------------------------- methods
def _settings(labels: str, overrides: dict | None = None) -> dict:
    config = validate_config(
        {
            "plants": {
                "case": {
                    "scans": [{"path": "a.ply", "time": 0}, {"path": "b.ply", "time": 1}],
                    "labels": labels,
                    **(overrides or {}),
                }
            }
        }
    )
    return config["plants"]["case"]


def segmentwise(
    case: Case,
    t: float,
    truth_correspondence: bool = False,
    true_segments: bool = False,
    candidates: tuple[str, ...] | None = None,
    pairs_out: list | None = None,
):
    """Reconstruction at local time t by the segment-wise method.

    ``truth_correspondence``: the true organs, matched by name; ``true_segments``:
    the true organs, matched by otmorph's candidates (names not used);
    ``candidates``: the matching candidates to choose from (default: the config's).
    ``pairs_out``: a list the transport's point pairs are appended to.
    Returns the reconstruction, the correspondence, the two segmentations and the
    skeleton they were cut on (None for labelled parts).
    """
    labels = "parts" if truth_correspondence or true_segments else case.labels
    consistent = labels != "none" and not true_segments
    match_overrides = {"consistent_labels": consistent}
    if candidates is not None:
        match_overrides["candidates"] = list(candidates)
    settings = _settings(
        labels,
        {"match": match_overrides, "segment": dict(SEGMENT), "transport": dict(TRANSPORT)},
    )
    names = case.names
    if labels != "none":
        union = sorted(set(names[0]) | set(names[1]))
        codes = [np.searchsorted(union, n) for n in names]
    else:
        codes = [None, None]
    skeleton = settings["segment"]["skeleton"]
    if labels == "none" and skeleton == "auto":
        # As the workflow's choose_skeleton stage does for a sequence of these two scans.
        choice = choose_skeleton(case.points, settings["up_axis"], settings["segment"])
        skeleton, segmentations = choice.skeleton, choice.segmentations[choice.skeleton]
    else:
        segmentations = [
            segment_with_settings(
                case.points[i], settings["up_axis"], settings["segment"], codes[i]
            )
            for i in (0, 1)
        ]
    match = settings["match"]
    result = correspond_with_settings(
        *(case.points[0], segmentations[0], case.points[1], segmentations[1]),
        labels,
        skeleton,
        match,
    )
    virtual = virtual_segments(
        case.points[0],
        segmentations[0],
        case.points[1],
        segmentations[1],
        result.matches,
        match["growth_points"],
        settings["up_axis"],
        match["decay"],
    )
    summary = {
        "by": "labels" if result.chosen == "labels" else "shape",
        "correspondence": {"creation_cost": result.creation_cost},
        "matches": [
            {"kind": m.kind, "source_segments": list(m.source), "target_segments": list(m.target)}
            for m in result.matches
        ],
    }
    problems = match_problems(
        segmentation_arrays(segmentations[0]),
        segmentation_arrays(segmentations[1]),
        summary,
        virtual,
        match["decay"],
    )
    transport_settings = TransportSettings(**settings["transport"])
    pairs, _ = transport_matches(
        case.points[0],
        case.points[1],
        problems,
        transport_settings,
        threads=2,
        crossing_price=crossing_price(summary, transport_settings),
    )
    if pairs_out is not None:
        pairs_out.append(pairs)
    return interpolate(pairs, t), result, segmentations, skeleton if labels == "none" else None


def segment_purity(segmentation, names) -> dict:
    """Share of points whose segment's most common true organ is their own; counts."""
    table = contingency_table(names, segmentation.point_segments)
    return {
        "purity": float(table.max(axis=0).sum() / table.sum()),
        "segments": table.shape[1],
        "organs": table.shape[0],
    }


def global_ot(case: Case, t: float):
    return interpolate(global_exact_pairs(*case.points, GLOBAL_POINTS), t)


def measure(reconstruction, truth, scale):
    return (
        float(nearest_distances(reconstruction, truth).mean() * scale),
        float(nearest_distances(truth, reconstruction).mean() * scale),
    )


def run_case(case: Case, by_candidate: bool = False) -> dict:
    t0, t1, t2 = case.times
    t = (t1 - t0) / (t2 - t0)
    everything = np.concatenate([*case.points, case.truth])
    scale = 1.0 / float(np.max(np.ptp(everything, axis=0)))
    row = {"case": case.name}
    started = time.perf_counter()
    pairs = []
    reconstruction, result, segmentations, skeleton = segmentwise(case, t, pairs_out=pairs)
    row["seconds"] = time.perf_counter() - started
    row["otmorph"] = measure(reconstruction, case.truth, scale)
    row["chosen"] = result.chosen
    row["skeleton"] = skeleton
    row["ratio_to_global"] = result.ratio
    row["candidates"] = {k: v["cost"] for k, v in result.scores.items()}
    baseline = global_ot(case, t)
    row["global OT"] = measure(baseline, case.truth, scale)
    # where otmorph and one global OT differ, by match (as the workflow's evaluation has it)
    row["by match"] = [
        {"kind": result.matches[entry["match"]].kind, **entry}
        for entry in differences_by_match(
            reconstruction, pairs[0].match, baseline, case.truth, scale
        )
    ]
    row["hold"] = measure(case.points[0] if t <= 0.5 else case.points[1], case.truth, scale)
    if case.names is not None:
        row["true"] = measure(segmentwise(case, t, truth_correspondence=True)[0], case.truth, scale)
        if case.labels == "none":
            found, unnamed, _, _ = segmentwise(case, t, true_segments=True)
            row["true segments"] = measure(found, case.truth, scale)
            row["true segments chosen"] = unnamed.chosen
            row["segmentation"] = [
                segment_purity(s, n) for s, n in zip(segmentations, case.names, strict=True)
            ]
    if by_candidate and case.labels == "none":
        row["by candidate"] = {
            name: measure(segmentwise(case, t, candidates=(name,))[0], case.truth, scale)
            for name in CANDIDATES
        }
    return row


def beats_global(pair, row) -> bool:
    """Nearer the truth than the row's one global OT on both distances."""
    return pair[0] < row["global OT"][0] and pair[1] < row["global OT"][1]


def candidate_table(rows) -> str:
    """Each candidate's figures beside the criterion's choice (``--candidates``)."""
    rows = [r for r in rows if "by candidate" in r]
    lines = [
        "| held-out case | chosen | " + " | ".join(CANDIDATES) + " | one global OT |",
        "|---|---|" + "---|" * len(CANDIDATES) + "---|",
    ]

    picked_nearest = nearest_beats = 0
    for row in rows:
        figures = row["by candidate"]
        nearest = min(CANDIDATES, key=lambda name: sum(figures[name]))
        # Two candidates may give the same matching: equal figures count as the nearest.
        chosen = figures.get(row["chosen"])
        picked_nearest += chosen is not None and sum(chosen) <= sum(figures[nearest])
        nearest_beats += beats_global(figures[nearest], row)
        cells = [
            f"{figures[name][0]:.4f} / {figures[name][1]:.4f}"
            + (" (nearest)" if name == nearest else "")
            for name in CANDIDATES
        ]
        lines.append(
            f"| {row['case']} | {row['chosen']} | " + " | ".join(cells) + " | "
            f"{row['global OT'][0]:.4f} / {row['global OT'][1]:.4f} |"
        )
    chosen_beats = sum(beats_global(r["otmorph"], r) for r in rows)
    lines.append("")
    lines.append(
        f"The criterion chose the candidate nearest the truth (by the sum of both distances) "
        f"in {picked_nearest} of {len(rows)} cases. Better than one global OT on both "
        f"distances: the chosen candidate in {chosen_beats}, the nearest candidate in "
        f"{nearest_beats}."
    )
    return "\n".join(lines)


def table(rows) -> str:
    lines = [
        "| held-out case | otmorph | one global OT | hold nearest | true correspondences "
        "| true segments, otmorph's matching | segment purity P / Q (segments / organs) "
        "| chosen (skeleton; cost / global) | better than global on both |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def cell(pair):
        return f"{pair[0]:.4f} / {pair[1]:.4f}" if pair else "—"

    def purity(sides):
        if not sides:
            return "—"
        return " / ".join(
            f"{side['purity']:.2f} ({side['segments']} / {side['organs']})" for side in sides
        )

    def skeleton(row):
        return {None: "", "spanning_tree": ", tree", "level_sets": ", level sets"}[
            row.get("skeleton")
        ]

    for row in rows:
        better = beats_global(row["otmorph"], row)
        lines.append(
            f"| {row['case']} | {cell(row['otmorph'])} | {cell(row['global OT'])} | "
            f"{cell(row['hold'])} | {cell(row.get('true'))} | "
            f"{cell(row.get('true segments'))} | {purity(row.get('segmentation'))} | "
            f"{row['chosen']}{skeleton(row)} ({row['ratio_to_global']:.2f}) | "
            f"{'yes' if better else '**no**'} |"
        )
    ours = np.mean([np.mean(r["otmorph"]) for r in rows if "true" in r])
    ideal = np.mean([np.mean(r["true"]) for r in rows if "true" in r])
    unnamed = [r for r in rows if "true segments" in r]
    wins = sum(beats_global(r["true segments"], r) for r in unnamed)
    better = [beats_global(r["otmorph"], r) for r in rows]
    ideal_better = [beats_global(r["true"], r) for r in rows if "true" in r]
    lines.append("")
    lines.append(
        f"otmorph better than one global OT on both distances in {sum(better)} of "
        f"{len(rows)} cases; the true correspondences in {sum(ideal_better)} of "
        f"{len(ideal_better)}."
    )
    lines.append(
        f"Given the true organs as unnamed segments, otmorph's matching beats one global OT on "
        f"both distances in {wins} of {len(unnamed)} unlabelled synthetic cases."
    )
    lines.append(
        f"Mean of both distances over the cases with truth: otmorph {ours:.4f}, true "
        f"correspondences {ideal:.4f} (ratio {ours / ideal:.2f})."
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="run the cases whose name contains this")
    parser.add_argument("--skip-tomato", action="store_true")
    parser.add_argument("--fresh", action="store_true", help="fresh seeds instead of the suite")
    parser.add_argument("--second-fresh", action="store_true", help="the second set of fresh seeds")
    parser.add_argument("--segment", action="append", default=[], help="key=value (YAML)")
    parser.add_argument("--transport", action="append", default=[], help="key=value (YAML)")
    parser.add_argument(
        "--candidates", action="store_true", help="also each matching candidate alone"
    )
    arguments = parser.parse_args()
    import yaml

    for items, settings in ((arguments.segment, SEGMENT), (arguments.transport, TRANSPORT)):
        for item in items:
            key, value = item.split("=", 1)
            settings[key] = yaml.safe_load(value)
    stem = "correspondence"
    if arguments.second_fresh:
        cases, stem = second_fresh_cases(), "correspondence_second_fresh"
    elif arguments.fresh:
        cases, stem = fresh_cases(), "correspondence_fresh"
    else:
        cases = all_cases() + ([] if arguments.skip_tomato else tomato_cases())
    if arguments.only:
        cases = [c for c in cases if arguments.only in c.name]
    rows = []
    for case in cases:
        rows.append(run_case(case, arguments.candidates))
        print(json.dumps(rows[-1]), flush=True)
    text = table(rows)
    if arguments.candidates:
        text += "\n\n" + candidate_table(rows)
    print(text)
    OUTPUT.mkdir(parents=True, exist_ok=True)
    (OUTPUT / f"{stem}.md").write_text(text + "\n", encoding="utf-8")
    (OUTPUT / f"{stem}.json").write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
