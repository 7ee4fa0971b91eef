"""Colour clusters of one flake slice: a sparse colour octree pruned by density (thesis §2.4.1).

:func:`octree_clusters` builds a sparse octree of depth d over the slice's
colours (in CIELAB, inside the colours' bounding box; d defaults to the
largest with 8^d ≤ pixels) and prunes it by Algorithm 1 of the thesis: while
there are more than c_max leaves, the inner node whose children are all
leaves and whose *average child-density disparity* is smallest becomes a
leaf holding its children's colours. The leaves left are the clusters: pixel
count, probability and the bounding box of their colours.

Two points of Algorithm 1 are read as follows (the pseudo-code cannot mean
them literally):

* The disparity is the mean *absolute* deviation of the eight child
  densities from their mean (line 16 averages the signed deviations, which
  is always 0). An absent child of the sparse octree has density 0; a node
  with a child that is not a leaf is no candidate (∞).
* A density is pixels / volume of the child's colour bounding box. A box of
  one colour has no volume, so every side is taken as at least half the side
  of the child's own octree cell: with a floor far below that (1 % of a
  depth-d cell), single-pixel leaves looked densest of all and were kept
  while the dense dark background of a flake slice merged into one box
  spanning L* 0–79 that held 94 % of the pixels (reconstructed mean 2.3× the
  original's).

Ties in the disparity go to the node that comes first in Morton order, so the
result is deterministic. Written by hand: no library implements this pruning.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from otmorph.arrays import checked_points

MAX_DEPTH = 20  # 3 bits per level in a 64-bit code
MINIMUM_SIDE_FRACTION = 0.5  # of the node's own cell side


@dataclass(frozen=True)
class ColorClusters:
    """The clusters of one slice.

    Attributes
    ----------
    counts : (l,) int64
        Pixels per cluster, l ≤ c_max.
    probabilities : (l,) float64
        counts / pixels; they sum to 1.
    low, high : (l, 3) float64
        Bounding box of each cluster's colours (CIELAB).
    depth : int
        Octree depth used.
    labels : (n,) int64
        The cluster of every input colour.
    """

    counts: np.ndarray
    probabilities: np.ndarray
    low: np.ndarray
    high: np.ndarray
    depth: int
    labels: np.ndarray

    def __len__(self) -> int:
        return len(self.counts)


def default_depth(pixels: int) -> int:
    """The largest d with 8^d ≤ pixels (at least 1): more leaves than pixels gain nothing."""
    if pixels < 1:
        raise ValueError(f"pixels: expected ≥ 1, received {pixels}")
    depth = 1
    while 8 ** (depth + 1) <= pixels and depth < MAX_DEPTH:
        depth += 1
    return depth


def octree_clusters(
    colors: np.ndarray, max_clusters: int = 50, depth: int | None = None
) -> ColorClusters:
    """Cluster colours by a sparse octree and density-based pruning (Algorithm 1).

    Parameters
    ----------
    colors : (n, 3) float64
        One slice's pixel colours (CIELAB), n ≥ 1.
    max_clusters : int
        c_max (thesis default 50).
    depth : int, optional
        Octree depth d, 1 … 20; default :func:`default_depth`.

    Returns
    -------
    ColorClusters
        Clusters in Morton order of their octree cells.
    """
    colors = checked_points(colors, "colors")
    if max_clusters < 1:
        raise ValueError(f"max_clusters: expected ≥ 1, received {max_clusters}")
    depth = default_depth(len(colors)) if depth is None else depth
    if not 1 <= depth <= MAX_DEPTH:
        raise ValueError(f"depth: expected 1 … {MAX_DEPTH}, received {depth}")
    tree = _Octree(colors, depth)
    tree.prune(max_clusters)
    return tree.clusters(len(colors))


class _Octree:
    """Nodes in arrays; node 0 is the root. Leaves hold counts and colour boxes."""

    def __init__(self, colors: np.ndarray, depth: int):
        self.depth = depth
        # column by column: numpy reduces an (n, 3) array over axis 0 twenty times slower
        low = np.array([colors[:, axis].min() for axis in range(3)])
        span = np.array([colors[:, axis].max() for axis in range(3)]) - low
        span = np.where(span > 0, span, 1.0)
        self.minimum_sides = [
            tuple((MINIMUM_SIDE_FRACTION * span / 2**level).tolist()) for level in range(depth + 1)
        ]
        cells = np.minimum(((colors - low) / span * 2**depth).astype(np.intp), 2**depth - 1)
        # Morton codes through a table of each cell index's bits spread three apart, in the
        # narrowest unsigned type: numpy's stable sort is a radix sort for 16-bit keys
        # (1 ms at 230k colours, against 32 ms for quicksort on int64).
        spread = np.zeros(2**depth, dtype=np.uint64)
        for bit in range(depth):
            spread |= ((np.arange(2**depth, dtype=np.uint64) >> bit) & 1) << (3 * bit)
        code_type = np.uint16 if 3 * depth <= 16 else np.uint32 if 3 * depth <= 32 else np.uint64
        spread = spread.astype(code_type)
        codes = spread[cells[:, 0]] | (spread[cells[:, 1]] << 1) | (spread[cells[:, 2]] << 2)
        order = np.argsort(codes, kind="stable")
        codes, sorted_colors = codes[order].astype(np.int64), colors[order]
        starts = np.flatnonzero(np.r_[True, codes[1:] != codes[:-1]])
        # the depth-d leaf of every input colour, for the labels
        self.pixel_leaf = np.empty(len(colors), dtype=np.int64)
        self.pixel_leaf[order] = np.repeat(
            np.arange(len(starts)), np.diff(np.r_[starts, len(codes)])
        )
        leaf_codes = codes[starts]
        counts = np.diff(np.r_[starts, len(codes)])
        lows = np.minimum.reduceat(sorted_colors, starts, axis=0)
        highs = np.maximum.reduceat(sorted_colors, starts, axis=0)
        # Nodes level by level, deepest first; each level's codes are the prefixes.
        # The depth-d leaves are nodes 0 … L − 1, built in bulk (plain lists: the pruning
        # touches them one at a time, where numpy's per-call overhead dominates).
        leaf_count = len(leaf_codes)
        self.count: list[int] = counts.tolist()
        self.low: list = [tuple(row) for row in lows.tolist()]
        self.high: list = [tuple(row) for row in highs.tolist()]
        self.children: list[list[int]] = [[] for _ in range(leaf_count)]
        self.parent: list[int] = [-1] * leaf_count
        self.order_key: list[int] = leaf_codes.tolist()
        self.level: list[int] = [depth] * leaf_count
        level_nodes = list(range(leaf_count))
        level_codes = leaf_codes
        for level in range(depth - 1, -1, -1):
            prefixes = level_codes >> 3
            parent_starts = np.flatnonzero(np.r_[True, prefixes[1:] != prefixes[:-1]])
            bounds = np.r_[parent_starts, len(prefixes)]
            next_nodes = []
            for begin, end in pairwise(bounds):
                kids = level_nodes[begin:end]
                node = self._add(
                    0, None, None, kids, int(prefixes[begin]) << 3 * (depth - level), level
                )
                for kid in kids:
                    self.parent[kid] = node
                next_nodes.append(node)
            level_nodes, level_codes = next_nodes, prefixes[parent_starts]
        self.root = level_nodes[0]
        self.leaves = self.leaves_at_start = len(leaf_codes)

    def _add(self, count, low, high, children, key, level) -> int:
        self.count.append(count)
        self.low.append(low)
        self.high.append(high)
        self.children.append(children)
        self.parent.append(-1)
        self.order_key.append(key)
        self.level.append(level)
        return len(self.count) - 1

    def is_leaf(self, node: int) -> bool:
        return not self.children[node]

    def disparity(self, node: int) -> float:
        """Mean absolute deviation of the 8 child densities; ∞ unless all children are leaves."""
        # Plain Python floats: these are 3-vectors, where numpy's call overhead dominates.
        densities = []
        for child in self.children[node]:
            if self.children[child]:
                return math.inf
            floor = self.minimum_sides[self.level[child]]
            low, high = self.low[child], self.high[child]
            volume = (
                max(high[0] - low[0], floor[0])
                * max(high[1] - low[1], floor[1])
                * max(high[2] - low[2], floor[2])
            )
            densities.append(self.count[child] / volume)
        densities += [0.0] * (8 - len(densities))
        mean = sum(densities) / 8.0
        return sum(abs(value - mean) for value in densities) / 8.0

    def prune(self, max_leaves: int) -> None:
        heap = []
        for node in range(len(self.count)):
            if self.children[node]:
                value = self.disparity(node)
                if value < math.inf:
                    heap.append((value, self.order_key[node], node))
        heapq.heapify(heap)
        while self.leaves > max_leaves and heap:
            _, _, node = heapq.heappop(heap)
            kids = self.children[node]
            self.count[node] = sum(self.count[kid] for kid in kids)
            self.low[node] = tuple(min(self.low[kid][axis] for kid in kids) for axis in range(3))
            self.high[node] = tuple(max(self.high[kid][axis] for kid in kids) for axis in range(3))
            self.children[node] = []
            self.leaves -= len(kids) - 1
            parent = self.parent[node]
            if parent >= 0:
                value = self.disparity(parent)
                if value < math.inf:
                    heapq.heappush(heap, (value, self.order_key[parent], parent))

    def clusters(self, pixels: int) -> ColorClusters:
        leaves = sorted(
            (node for node in self._reachable() if self.is_leaf(node)),
            key=lambda node: self.order_key[node],
        )
        counts = np.array([self.count[node] for node in leaves], dtype=np.int64)
        cluster_of_node = {node: index for index, node in enumerate(leaves)}
        first_leaves = np.empty(self.leaves_at_start, dtype=np.int64)
        for leaf in range(self.leaves_at_start):  # the depth-d leaves are nodes 0 … L − 1
            node = leaf
            while node not in cluster_of_node:
                node = self.parent[node]
            first_leaves[leaf] = cluster_of_node[node]
        return ColorClusters(
            counts,
            counts / pixels,
            np.array([self.low[node] for node in leaves]),
            np.array([self.high[node] for node in leaves]),
            self.depth,
            first_leaves[self.pixel_leaf],
        )

    def _reachable(self):
        stack = [self.root]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(self.children[node])
