"""A branching plant that grows continuously in time, and noisy scans of it.

The plant (units: millimetres, up = +z) is a stem with side branches, each
branch ending in a leaf, and a leaf at the stem's apex. Every part is born at
some time and matures along a saturating curve, so stem and branches lengthen
and thicken continuously; branches and leaves born between two scan times
appear between those scans. With ``decay`` one leaf is lost between the last
two scans.

Tubes (stem, branches) are quadratic Bézier centre lines swept by a tapering
circle; leaves are curled elliptic blades. Surface samples are drawn with
probability proportional to area; a scan additionally weights them by a
per-scan "scanner side" (density differs per scan), draws its own point
count, and adds Gaussian noise.

Truth available to evaluations:

* :meth:`PlantModel.surface_samples` gives exact noise-free samples with
  part labels at any time t;
* :class:`SyntheticScan` keeps each scan's noise-free positions and true part
  labels beside the observed (noisy, possibly relabelled) ones;
* :attr:`PlantModel.parts` gives every part's parent (the true hierarchy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LABEL_MODES = ("consistent", "inconsistent", "none")


@dataclass(frozen=True)
class PlantPreset:
    """Size of a synthetic sequence.

    Attributes
    ----------
    initial_branches : int
        Branches that exist before the first scan.
    new_branches : int
        Branches born between the first and the last scan.
    first_points, last_points : int
        Point count of the first and the last scan; interior scans
        interpolate in time, with ±8 % seeded jitter.
    max_points : int
        Upper bound on every scan's point count.
    noise : float
        Standard deviation of the scanner noise, mm.
    """

    initial_branches: int
    new_branches: int
    first_points: int
    last_points: int
    max_points: int
    noise: float


PLANT_PRESETS: dict[str, PlantPreset] = {
    "ci": PlantPreset(2, 3, 1800, 4500, 5000, 0.3),
    # The thesis' "synthetic tree 2": 77,448 → 326,032 points, many new branches.
    "large": PlantPreset(6, 18, 77448, 326032, 400000, 0.3),
    # The scale benchmark: every scan 1,000,000 points.
    "million": PlantPreset(6, 18, 1_000_000, 1_000_000, 1_000_000, 0.3),
}


@dataclass(frozen=True)
class PlantPart:
    """One organ of the plant.

    Attributes
    ----------
    label : int
        Part index, the consistent label (0 is the stem).
    kind : {"stem", "branch", "leaf"}
    parent : int
        Label of the part it grows from; -1 for the stem.
    birth, death : float
        Time it appears and disappears (``inf`` if never lost).
    attach : float
        Fraction along the parent's centre line where it starts (1 = tip).
    azimuth, elevation : float
        Initial direction, radians (elevation above the horizontal plane).
    max_length, max_radius : float
        Mature size, mm (for leaves: blade length, and blade width / 2).
    maturation : float
        Time constant of growth.
    """

    label: int
    kind: str
    parent: int
    birth: float
    death: float
    attach: float
    azimuth: float
    elevation: float
    max_length: float
    max_radius: float
    maturation: float


class PlantModel:
    """A deterministic growing plant.

    Parameters
    ----------
    times : sequence of float, length ≥ 2, strictly increasing
        The scan times the sequence is built around (births and losses are
        placed between them).
    preset : str
        A key of :data:`PLANT_PRESETS`.
    seed : int
        Seed of the plant's shape.
    decay : bool
        Lose one leaf between the last two scan times.
    """

    def __init__(self, times, preset: str = "ci", seed: int = 0, decay: bool = False):
        times = np.asarray(times, dtype=np.float64)
        if times.ndim != 1 or len(times) < 2:
            raise ValueError(f"times: expected at least 2 scan times, received shape {times.shape}")
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise ValueError(f"times: expected strictly increasing finite times, received {times}")
        if preset not in PLANT_PRESETS:
            raise ValueError(
                f"preset: expected one of {sorted(PLANT_PRESETS)}, received {preset!r}"
            )
        self.times = times
        self.preset = PLANT_PRESETS[preset]
        self.seed = int(seed)
        self.decay = bool(decay)
        self.parts = self._build_parts(np.random.default_rng([self.seed, 7001]))

    # ----------------------------------------------------------------- structure
    def _build_parts(self, rng: np.random.Generator) -> tuple[PlantPart, ...]:
        start, stop = self.times[0], self.times[-1]
        span = stop - start
        preset = self.preset
        parts: list[PlantPart] = []

        def add(**values) -> int:
            parts.append(PlantPart(label=len(parts), **values))
            return len(parts) - 1

        stem = add(
            kind="stem",
            parent=-1,
            birth=start - 0.8 * span,
            death=np.inf,
            attach=0.0,
            azimuth=0.0,
            elevation=0.5 * np.pi,
            max_length=140.0,
            max_radius=2.2,
            maturation=1.2 * span,
        )
        add(
            kind="leaf",
            parent=stem,
            birth=start - 0.7 * span,
            death=np.inf,
            attach=1.0,
            azimuth=rng.uniform(0, 2 * np.pi),
            elevation=0.3,
            max_length=32.0,
            max_radius=9.0,
            maturation=0.8 * span,
        )
        total = preset.initial_branches + preset.new_branches
        births = np.concatenate(
            [
                start - span * np.linspace(0.6, 0.15, preset.initial_branches),
                self._births_between_scans(preset.new_branches),
            ]
        )
        golden = np.pi * (3.0 - np.sqrt(5.0))
        leaves = []
        for index in range(total):
            branch = add(
                kind="branch",
                parent=stem,
                birth=births[index],
                death=np.inf,
                attach=0.18 + 0.62 * index / max(total - 1, 1),
                azimuth=index * golden + rng.normal(0, 0.15),
                elevation=rng.uniform(0.45, 0.8),
                max_length=rng.uniform(40.0, 60.0) * (1.0 - 0.35 * index / total),
                max_radius=rng.uniform(0.9, 1.2),
                maturation=0.7 * span,
            )
            leaves.append(
                add(
                    kind="leaf",
                    parent=branch,
                    birth=births[index] + 0.02 * span,
                    death=np.inf,
                    attach=1.0,
                    azimuth=0.0,
                    elevation=-0.25,
                    max_length=rng.uniform(22.0, 30.0),
                    max_radius=rng.uniform(6.0, 8.0),
                    maturation=0.6 * span,
                )
            )
        if self.decay:
            lost = leaves[0]
            death = 0.5 * (self.times[-2] + self.times[-1])
            parts[lost] = PlantPart(**{**parts[lost].__dict__, "death": death})
        return tuple(parts)

    def _births_between_scans(self, count: int) -> np.ndarray:
        """Birth times spread over the sequence, never within 10 % of an interval of a scan."""
        intervals = len(self.times) - 1
        births = []
        for index in range(count):
            interval = index % intervals
            position = 0.2 + 0.6 * ((index // intervals) + 0.5) / -(-count // intervals)
            low, high = self.times[interval], self.times[interval + 1]
            births.append(low + position * (high - low))
        return np.sort(np.array(births))

    def alive(self, t: float) -> list[PlantPart]:
        """Parts present at time ``t`` (born, not yet lost, parent present)."""
        present: dict[int, PlantPart] = {}
        for part in self.parts:
            if part.birth < t < part.death and (part.parent < 0 or part.parent in present):
                present[part.label] = part
        return list(present.values())

    def hierarchy(self, t: float) -> dict[int, int]:
        """Parent label of every part present at ``t`` (-1 for the root)."""
        return {part.label: part.parent for part in self.alive(t)}

    # ------------------------------------------------------------------ geometry
    def _maturity(self, part: PlantPart, t: float) -> float:
        age = max(t - part.birth, 0.0)
        return 1.0 - 0.94 * np.exp(-age / part.maturation)

    def _frames(self, t: float) -> dict[int, dict[str, np.ndarray | float]]:
        """Centre-line control data of each present part at time ``t``."""
        frames: dict[int, dict[str, np.ndarray | float]] = {}
        for part in self.alive(t):
            maturity = self._maturity(part, t)
            direction = np.array(
                [
                    np.cos(part.elevation) * np.cos(part.azimuth),
                    np.cos(part.elevation) * np.sin(part.azimuth),
                    np.sin(part.elevation),
                ]
            )
            if part.parent < 0:
                origin = np.zeros(3)
                bend = np.array([0.06, 0.03, 0.0])
            else:
                parent = frames[part.parent]
                origin = _bezier(parent, part.attach)
                bend = np.array([0.0, 0.0, 0.25 if part.kind == "branch" else -0.1])
                if part.kind == "leaf":
                    tangent = _bezier_tangent(parent, part.attach)
                    direction = tangent / np.linalg.norm(tangent)
                    direction = direction + np.array([0.0, 0.0, part.elevation])
                    if part.parent == 0:  # apex leaf: spread sideways
                        direction = np.array([np.cos(part.azimuth), np.sin(part.azimuth), 0.3])
                    direction /= np.linalg.norm(direction)
            frames[part.label] = {
                "origin": origin,
                "direction": direction,
                "bend": bend,
                "length": part.max_length * maturity,
                "radius": part.max_radius * maturity,
                "kind": part.kind,
            }
        return frames

    def surface_samples(
        self,
        t: float,
        count: int,
        rng: np.random.Generator | int = 0,
        side_weight: tuple[float, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact, noise-free surface samples at time ``t``.

        Parameters
        ----------
        t : float
            Any time (not only scan times).
        count : int
            Number of samples.
        rng : Generator or int
            Random source or seed.
        side_weight : (strength, azimuth), optional
            Scanner-side density modulation: a sample at azimuth φ around the
            stem is kept with relative weight 1 + strength·cos(φ − azimuth).

        Returns
        -------
        points : (count, 3) float64, mm
        labels : (count,) int64, consistent part labels
        """
        if count < 1:
            raise ValueError(f"count: expected a positive number of samples, received {count}")
        rng = np.random.default_rng(rng)
        frames = self._frames(t)
        labels = np.array(sorted(frames), dtype=np.int64)
        areas = np.array([_area(frames[label]) for label in labels])
        points_out, labels_out = [], []
        remaining = count
        while remaining > 0:
            batch = max(2 * remaining, 64)
            counts = rng.multinomial(batch, areas / areas.sum())
            candidates = [
                _sample_part(frames[label], n, rng) for label, n in zip(labels, counts, strict=True)
            ]
            points = np.concatenate(candidates)
            part_labels = np.repeat(labels, counts)
            order = rng.permutation(len(points))
            points, part_labels = points[order], part_labels[order]
            if side_weight is not None:
                strength, azimuth = side_weight
                phi = np.arctan2(points[:, 1], points[:, 0])
                keep = rng.random(len(points)) * (1 + strength) < 1 + strength * np.cos(
                    phi - azimuth
                )
                points, part_labels = points[keep], part_labels[keep]
            points_out.append(points[:remaining])
            labels_out.append(part_labels[:remaining])
            remaining -= len(points_out[-1])
        return np.concatenate(points_out), np.concatenate(labels_out)

    def scan_point_count(self, index: int) -> int:
        """Point count of scan ``index``: interpolated in time, jittered for interior scans."""
        preset = self.preset
        fraction = (self.times[index] - self.times[0]) / (self.times[-1] - self.times[0])
        count = preset.first_points + fraction * (preset.last_points - preset.first_points)
        if 0 < index < len(self.times) - 1:
            count *= 1.0 + 0.08 * np.random.default_rng([self.seed, index, 11]).uniform(-1, 1)
        return int(min(round(count), preset.max_points))


@dataclass(frozen=True)
class SyntheticScan:
    """One synthetic scan and its truth.

    Attributes
    ----------
    time : float
    points : (n, 3) float64
        Noisy observed coordinates, mm.
    true_points : (n, 3) float64
        The same samples without noise, on the exact surface.
    true_labels : (n,) int64
        Consistent part labels (truth).
    labels : (n,) int64 or None
        The observed labels: consistent, permuted per scan (inconsistent), or
        None.
    """

    time: float
    points: np.ndarray
    true_points: np.ndarray
    true_labels: np.ndarray
    labels: np.ndarray | None


def synthetic_scan(model: PlantModel, index: int, labels: str = "consistent") -> SyntheticScan:
    """Scan ``index`` of a synthetic sequence, deterministic by the model's seed.

    Parameters
    ----------
    model : PlantModel
    index : int
        Scan index into ``model.times``.
    labels : {"consistent", "inconsistent", "none"}
        Which labels the scan carries: the true part labels, labels permuted
        independently in every scan, or none.
    """
    if labels not in LABEL_MODES:
        raise ValueError(f"labels: expected one of {LABEL_MODES}, received {labels!r}")
    if not 0 <= index < len(model.times):
        raise ValueError(f"index: expected 0..{len(model.times) - 1}, received {index}")
    rng = np.random.default_rng([model.seed, index, 23])
    side = (rng.uniform(0.2, 0.7), rng.uniform(0, 2 * np.pi))
    time = float(model.times[index])
    true_points, true_labels = model.surface_samples(
        time, model.scan_point_count(index), rng, side_weight=side
    )
    points = true_points + rng.normal(0.0, model.preset.noise, true_points.shape)
    observed = None
    if labels == "consistent":
        observed = true_labels.copy()
    elif labels == "inconsistent":
        present = np.unique(true_labels)
        relabel = dict(zip(present, rng.permutation(len(present)), strict=True))
        observed = np.array([relabel[label] for label in true_labels], dtype=np.int64)
    return SyntheticScan(time, points, true_points, true_labels, observed)


# ---------------------------------------------------------------- geometry helpers
def _bezier(frame, s):
    """Point at parameter s ∈ [0, 1] of a centre line c(s) = o + L (s d + s² b)."""
    s = np.asarray(s, dtype=np.float64)[..., None]
    return frame["origin"] + frame["length"] * (s * frame["direction"] + s**2 * frame["bend"])


def _bezier_tangent(frame, s):
    s = np.asarray(s, dtype=np.float64)[..., None]
    return frame["length"] * (frame["direction"] + 2 * s * frame["bend"])


def _area(frame) -> float:
    if frame["kind"] == "leaf":
        return 2.0 * frame["radius"] * frame["length"] * 0.62  # outline fill factor
    s = np.linspace(0.0, 1.0, 65)
    speed = np.linalg.norm(_bezier_tangent(frame, s), axis=-1)
    radius = frame["radius"] * (1.0 - 0.6 * s)
    return float(np.trapezoid(2 * np.pi * radius * speed, s))


def _sample_part(frame, count, rng) -> np.ndarray:
    if count == 0:
        return np.empty((0, 3))
    if frame["kind"] == "leaf":
        return _sample_leaf(frame, count, rng)
    return _sample_tube(frame, count, rng)


def _sample_tube(frame, count, rng) -> np.ndarray:
    nodes = np.linspace(0.0, 1.0, 129)
    density = np.linalg.norm(_bezier_tangent(frame, nodes), axis=-1) * (1.0 - 0.6 * nodes)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]))])
    s = np.interp(rng.random(count) * cdf[-1], cdf, nodes)
    theta = rng.uniform(0.0, 2 * np.pi, count)
    tangent = _bezier_tangent(frame, s)
    tangent /= np.linalg.norm(tangent, axis=-1, keepdims=True)
    normal, binormal = _perpendicular_basis(tangent)
    radius = (frame["radius"] * (1.0 - 0.6 * s))[:, None]
    offset = radius * (np.cos(theta)[:, None] * normal + np.sin(theta)[:, None] * binormal)
    return _bezier(frame, s) + offset


def _sample_leaf(frame, count, rng) -> np.ndarray:
    """Blade: along-axis a ∈ [0, 1], across b with |b| ≤ sin(π a)^0.7, curled."""
    accepted = []
    total = 0
    while total < count:
        a = rng.random(2 * count)
        b = rng.uniform(-1.0, 1.0, 2 * count)
        keep = np.abs(b) <= np.sin(np.pi * a) ** 0.7
        accepted.append(np.column_stack([a[keep], b[keep]]))
        total += int(keep.sum())
    ab = np.concatenate(accepted)[:count]
    axis = frame["direction"] / np.linalg.norm(frame["direction"])
    side = np.cross(axis, [0.0, 0.0, 1.0])
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else np.array([1.0, 0, 0])
    up = np.cross(side, axis)
    length, half_width = frame["length"], frame["radius"]
    along = ab[:, :1] * length
    across = ab[:, 1:] * half_width
    droop = -0.25 * (ab[:, :1] ** 2) * length
    curl = 0.15 * (ab[:, 1:] ** 2) * half_width
    return frame["origin"] + along * axis + across * side + (droop + curl) * up


def _perpendicular_basis(tangent: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    reference = np.where(np.abs(tangent[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    normal = np.cross(tangent, reference)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    return normal, np.cross(tangent, normal)


def branch_cut_labels(model: PlantModel, scan: SyntheticScan) -> np.ndarray:
    """True part labels with the stem cut where branches leave it, (n,) int64.

    The segmentation of thesis §4.3.2 cuts the stem at every bifurcation, so
    this is the partition it aims at; the stem's pieces get labels from 1000 up.
    """
    frames = model._frames(scan.time)
    cuts = sorted(
        float(_bezier(frames[0], model.parts[label].attach)[2])
        for label in frames
        if model.parts[label].parent == 0
    )
    labels = scan.true_labels.copy()
    stem = labels == 0
    labels[stem] = 1000 + np.searchsorted(cuts, scan.true_points[stem, 2])
    return labels


def axis_labels(model: PlantModel, scan: SyntheticScan) -> np.ndarray:
    """True part labels merged into botanical axes, (n,) int64.

    A part that starts at its parent's tip (attach 1: the apex leaf on the
    stem, a branch's leaf) continues its parent's axis and takes its label,
    so the stem with its apex leaf is one axis and every branch with its leaf
    another: the partition the ``main_axis`` bifurcation rule aims at.
    """
    axis = {}
    for part in sorted(model.parts, key=lambda part: part.label):
        continues = part.parent >= 0 and part.attach >= 1.0
        axis[part.label] = axis[part.parent] if continues else part.label
    return np.array([axis[int(label)] for label in scan.true_labels], dtype=np.int64)
