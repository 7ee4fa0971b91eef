"""Plants built organ by organ, with exact truth at any time (correspondence benchmarks and tests).

A plant is a list of :class:`Organ`: a stem (a tube standing on its parent
or on the ground) or a leaf (a blade along a curved midrib, as wide as asked,
attached to its parent). Every property that changes with time (length,
elevation, azimuth) moves linearly between its value at t = 0 and at t = 1; an
organ born at ``birth`` grows from nothing to its length at t = 1, one lost at
``death`` is absent after it. So a leaf can rise, turn, droop below its base
organ or come to touch another leaf, and the generator knows at every time
which point belongs to which organ: the true correspondence.

Sampling is uniform over the surface at a fixed density (points per unit
area), as a scanner sees a growing plant: the point count grows with the
plant. Scans add Gaussian noise; :func:`organ_truth` gives noise-free points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ORGAN_KINDS = ("stem", "leaf")


@dataclass(frozen=True)
class Organ:
    """One organ of a synthetic plant.

    Attributes
    ----------
    name : str
        The organ's identity (the part's name in a parts-labelled scan).
    kind : {"stem", "leaf"}
    parent : str or None
        The organ it is attached to (None: stands on the ground at ``base``).
    attach : float
        Where on the parent's axis, as a fraction of its current length.
    length : (float, float)
        Length at t = 0 and t = 1 (scene units).
    width : float
        Stem: radius. Leaf: largest half-width as a fraction of the length.
    elevation : (float, float)
        Angle of the organ's first direction above the horizontal (radians) at t = 0 and 1.
    azimuth : (float, float)
        Direction about the vertical (radians) at t = 0 and 1.
    curvature : float
        A leaf's midrib bends down by this share of its length at the tip.
    birth, death : float
        Alive for birth ≤ t ≤ death; a newborn grows linearly to its t = 1 length.
    base : (3,) tuple
        Ground position of a root organ.
    """

    name: str
    kind: str
    parent: str | None = None
    attach: float = 1.0
    length: tuple[float, float] = (1.0, 1.0)
    width: float = 0.4
    elevation: tuple[float, float] = (0.3, 0.3)
    azimuth: tuple[float, float] = (0.0, 0.0)
    curvature: float = 0.2
    birth: float = -np.inf
    death: float = np.inf
    base: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if self.kind not in ORGAN_KINDS:
            raise ValueError(f"kind: expected one of {ORGAN_KINDS}, received {self.kind!r}")


def _lerp(pair, t: float) -> float:
    return float(pair[0] + (pair[1] - pair[0]) * t)


def _current_length(organ: Organ, t: float) -> float:
    if t < organ.birth or t > organ.death:
        return 0.0
    if organ.birth > -np.inf:
        share = (t - organ.birth) / max(1.0 - organ.birth, 1e-9)
        return float(organ.length[1] * np.clip(share, 0.0, 1.0))
    return _lerp(organ.length, t)


def _direction(organ: Organ, t: float) -> np.ndarray:
    elevation, azimuth = _lerp(organ.elevation, t), _lerp(organ.azimuth, t)
    return np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )


def _axis(organ: Organ, t: float, bases: dict, u: np.ndarray) -> np.ndarray:
    """Points (len(u), 3) on the organ's axis at fractions u of its current length."""
    length = _current_length(organ, t)
    direction = _direction(organ, t)
    down = np.array([0.0, 0.0, -1.0])
    u = np.asarray(u, dtype=np.float64)[:, None]
    bend = organ.curvature if organ.kind == "leaf" else 0.0
    return bases[organ.name] + length * (u * direction + bend * u**2 * down)


def _bases(organs: list[Organ], t: float) -> dict[str, np.ndarray]:
    by_name = {organ.name: organ for organ in organs}
    bases: dict[str, np.ndarray] = {}

    def base_of(organ: Organ) -> np.ndarray:
        if organ.name not in bases:
            if organ.parent is None:
                bases[organ.name] = np.asarray(organ.base, dtype=np.float64)
            else:
                parent = by_name[organ.parent]
                base_of(parent)
                bases[organ.name] = _axis(parent, t, bases, np.array([organ.attach]))[0]
        return bases[organ.name]

    for organ in organs:
        base_of(organ)
    return bases


def _sample_organ(organ: Organ, t: float, bases: dict, density: float, rng) -> np.ndarray:
    length = _current_length(organ, t)
    if length <= 0:
        return np.zeros((0, 3))
    direction = _direction(organ, t)
    side = np.cross(direction, [0.0, 0.0, 1.0])
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-9 else np.array([1.0, 0, 0])
    if organ.kind == "stem":
        area = 2 * np.pi * organ.width * length
        count = max(round(density * area), 8)
        u, angle = rng.uniform(0, 1, count), rng.uniform(0, 2 * np.pi, count)
        normal = np.cross(direction, side)
        axis = _axis(organ, t, bases, u)
        return axis + organ.width * (
            np.cos(angle)[:, None] * side + np.sin(angle)[:, None] * normal
        )
    # A blade: half-width w(u) = width · length · sin(π u)^0.6, sampled by area.
    grid = np.linspace(0, 1, 257)
    profile = np.sin(np.pi * grid) ** 0.6
    area = 2 * organ.width * length**2 * np.trapezoid(profile, grid)
    count = max(round(density * area), 8)
    cumulative = np.concatenate([[0], np.cumsum((profile[1:] + profile[:-1]) / 2)])
    u = np.interp(rng.uniform(0, cumulative[-1], count), cumulative, grid)
    across = rng.uniform(-1, 1, count) * organ.width * length * np.sin(np.pi * u) ** 0.6
    # The blade curls up a little across (a gutter), so that it is not a plane.
    lift = 0.15 * across**2 / max(organ.width * length, 1e-9)
    return (
        _axis(organ, t, bases, u) + across[:, None] * side + lift[:, None] * np.array([0, 0, 1.0])
    )


def organ_scan(
    organs: list[Organ], t: float, density: float, noise: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Sample the plant at time ``t``.

    Parameters
    ----------
    organs : list of Organ
    t : float
    density : float
        Points per unit area.
    noise : float
        Standard deviation of the Gaussian noise added to every coordinate.
    seed : int

    Returns
    -------
    points : (n, 3) float64
    names : (n,) str
        The organ of every point.
    """
    if not density > 0:
        raise ValueError(f"density: expected > 0, received {density}")
    if noise < 0:
        raise ValueError(f"noise: expected ≥ 0, received {noise}")
    rng = np.random.default_rng(seed)
    bases = _bases(organs, t)
    clouds, names = [], []
    for organ in organs:
        cloud = _sample_organ(organ, t, bases, density, rng)
        clouds.append(cloud)
        names.append(np.full(len(cloud), organ.name, dtype=object))
    points = np.concatenate(clouds)
    points = points + rng.normal(0.0, noise, points.shape) if noise > 0 else points
    return points, np.concatenate(names).astype(str)


def organ_truth(organs: list[Organ], t: float, density: float) -> np.ndarray:
    """Noise-free points (n, 3) at time ``t`` (the held-out truth), seeded by ``t``."""
    seed = int(np.round(t * 1e6)) % (2**31)
    return organ_scan(organs, t, density, 0.0, seed)[0]
