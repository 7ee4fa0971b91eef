"""Seedlings with wide leaves, for the segmentation and matching tests.

The synthetic plants of ``otmorph.synthetic`` have thin parts; these have
blades several units wide on a 20-unit stem (like tomato4d's cotyledons), so
that the tests can show what wide leaves do to the segmentation and the
matching. Points are spread evenly over the surface (one density for every
part), as a scanner would.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HEIGHT = 20.0
DENSITY = 100.0  # points per square unit
STEM_RADIUS = 0.4


@dataclass(frozen=True)
class Leaf:
    """A petiole, then a flat blade, leaving the stem horizontally.

    ``height`` is where it leaves the stem (a fraction of the stem's
    height), ``direction`` the angle about the stem (rad), ``length`` and
    ``width`` the blade's size (scan units).
    """

    height: float
    direction: float
    length: float
    width: float
    petiole: float = 3.0


def _leaf_points(rng, leaf: Leaf) -> np.ndarray:
    along_axis = np.array([np.cos(leaf.direction), np.sin(leaf.direction), 0.0])
    across_axis = np.array([-along_axis[1], along_axis[0], 0.0])
    base = np.array([0.0, 0.0, leaf.height * HEIGHT])
    blade_count = int(DENSITY * leaf.length * leaf.width * 2 / np.pi)
    stalk_count = blade_count // 5
    stalk = base + rng.uniform(0, leaf.petiole, stalk_count)[:, None] * along_axis
    stalk = stalk + rng.normal(0, 0.15, (stalk_count, 3))
    u = rng.uniform(0, 1, blade_count)
    v = rng.uniform(-1, 1, blade_count)
    along = leaf.petiole + u * leaf.length
    across = v * leaf.width / 2 * np.sin(np.pi * u)
    blade = base + along[:, None] * along_axis + across[:, None] * across_axis
    blade[:, 2] += 0.1 * along  # the blade rises a little
    return np.concatenate([stalk, blade])


def seedling(seed: int, leaves: list[Leaf]) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) points and (n,) true labels: 0 the stem, i + 1 the i-th leaf."""
    rng = np.random.default_rng(seed)
    stem_count = int(DENSITY * HEIGHT * 2 * np.pi * STEM_RADIUS)
    height = rng.uniform(0, HEIGHT, stem_count)
    angle = rng.uniform(0, 2 * np.pi, stem_count)
    stem = np.stack([STEM_RADIUS * np.cos(angle), STEM_RADIUS * np.sin(angle), height], axis=1)
    parts = [stem, *(_leaf_points(rng, leaf) for leaf in leaves)]
    labels = np.concatenate([np.full(len(part), label) for label, part in enumerate(parts)])
    return np.concatenate(parts), labels


def two_wide_leaves(turn: float = 0.0, grown: float = 1.0) -> list[Leaf]:
    """Two opposite blades at the top of the stem, turned by ``turn`` and scaled by ``grown``."""
    return [
        Leaf(1.0, turn, 14 * grown, 7 * grown),
        Leaf(0.98, np.pi + turn, 14 * grown, 7 * grown),
    ]
