"""A seedling with two wide leaves, and a later scan with the leaves turned and a new leaf.

The synthetic plants of ``otmorph.synthetic`` have thin parts; this one has
blades 7 units wide on a 20-unit stem (like tomato4d's cotyledons), so that
the tests can show what wide leaves do to the segmentation and the matching.
"""

from __future__ import annotations

import numpy as np

HEIGHT = 20.0
LABELS = {"stem": 0, "first leaf": 1, "second leaf": 2, "new leaf": 3}


def _leaf(rng, count, base, direction, length, width, petiole=3.0):
    """(count, 3): a petiole, then a flat blade, leaving ``base`` at ``direction`` (rad)."""
    along_axis = np.array([np.cos(direction), np.sin(direction), 0.0])
    across_axis = np.array([-along_axis[1], along_axis[0], 0.0])
    stalk_count = count // 6
    stalk = base + rng.uniform(0, petiole, stalk_count)[:, None] * along_axis
    stalk = stalk + rng.normal(0, 0.15, (stalk_count, 3))
    u = rng.uniform(0, 1, count - stalk_count)
    v = rng.uniform(-1, 1, count - stalk_count)
    along = petiole + u * length
    across = v * width / 2 * np.sin(np.pi * u)
    blade = base + along[:, None] * along_axis + across[:, None] * across_axis
    blade[:, 2] += 0.1 * along  # the blade rises a little
    return np.concatenate([stalk, blade])


def wide_leaved_seedling(seed: int, turn: float = 0.0, new_leaf: bool = False, points=20000):
    """(n, 3) points and (n,) true labels (``LABELS``).

    ``turn`` turns both wide leaves about the stem (rad); ``new_leaf`` adds a
    small leaf two thirds up the stem, at right angles to them.
    """
    rng = np.random.default_rng(seed)
    share = points // 5
    height = rng.uniform(0, HEIGHT, share)
    angle = rng.uniform(0, 2 * np.pi, share)
    parts = [np.stack([0.4 * np.cos(angle), 0.4 * np.sin(angle), height], axis=1)]
    parts.append(_leaf(rng, 2 * share, np.array([0, 0, HEIGHT]), turn, 14, 7))
    parts.append(_leaf(rng, 2 * share, np.array([0, 0, 0.98 * HEIGHT]), np.pi + turn, 14, 7))
    if new_leaf:
        parts.append(
            _leaf(rng, share // 2, np.array([0, 0, 0.65 * HEIGHT]), np.pi / 2 + turn, 6, 3)
        )
    labels = np.concatenate([np.full(len(part), label) for label, part in enumerate(parts)])
    return np.concatenate(parts), labels
