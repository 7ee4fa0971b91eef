"""A certified lower bound on the global optimum from a support-restricted solution's duals.

A plan restricted to a sparse support is optimal *on the support*; how far it
is from the optimum over all pairs follows from weak duality: for any
potential g on Q, its c-transform f_i = min_j (C_ij − g_j) makes (f, g)
feasible for the full dual, so Σ a_i f_i + Σ b_j g_j ≤ the global optimum.
With g the network simplex's own potential the bound is tight once the
support holds an optimal plan.

For the squared Euclidean cost the minimum over all of Q is one nearest
neighbour query in a lifted space: |x − y_j|² − g_j = |(x, 0) − (y_j,
√(G − g_j))|² − G with G = max g, so each transform costs one k-d tree
(scipy's cKDTree) and the bound stays linear in memory. Over many points
the tree is one per spatial block (:class:`_BlockedLiftedTree`), each
fitted to its own part of the potential.
"""

from __future__ import annotations

import contextvars
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from otmorph.transport._support import sorted_unique
from otmorph.transport._thread_share import _is_count

# a pair enters a support when its reduced cost is below −this × the plan's cost
PRICING_TOLERANCE = 1e-12


def relative_gap(upper: float, lower: float) -> float:
    """(upper − lower) / upper of a certificate, 0 for a zero-cost plan; ≥ 0 up to rounding."""
    return max(0.0, (upper - lower) / upper) if upper > 0 else 0.0


def squared_euclidean_lower_bound(
    x: np.ndarray,
    y: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    potential_y: np.ndarray,
    detrend: bool = False,
) -> float:
    """A lower bound on min Σ T_ij |x_i − y_j|² from any potential on Q.

    f = g^c (the c-transform of ``potential_y``), then g' = f^c, and the bound is
    Σ a_i f_i + Σ b_j g'_j: the second transform only raises the bound
    (measured on the synthetic ``large`` pair's segments: 3 % tighter), a third
    would change nothing.

    Parameters
    ----------
    x : (n, d) float64
    y : (m, d) float64
    a, b : (n,), (m,) float64
        Masses with equal sums.
    potential_y : (m,) float64
        Any potential g on Q (the tighter, the closer to an optimal dual).
    detrend : bool
        Faster transforms, see :func:`c_transform`.
    """
    potential_y = np.asarray(potential_y, dtype=np.float64)
    if potential_y.shape != (len(y),):
        raise ValueError(f"potential_y: expected shape ({len(y)},), received {potential_y.shape}")
    return certificate(x, y, a, b, potential_y, detrend).lower_bound


@dataclass(frozen=True)
class Certificate:
    """The double c-transform bound of a potential, with the pairs that reach it.

    Attributes
    ----------
    lower_bound : float
        Σ a_i f_i + Σ b_j g'_j, f = g^c, g' = f^c (see
        :func:`squared_euclidean_lower_bound`).
    rows, columns : (n + m,) int64
        Each point's partner at its transform's minimum: (i, argmin_j) for every
        i, then (argmin_i, j) for every j. Pricing over all pairs needs no more.
    potential_x, potential_y : (n,), (m,) float64
        f = g^c and g' = f^c: dual feasible over all pairs (f_i + g'_j ≤ C_ij),
        the bound their weighted sum.
    """

    lower_bound: float
    rows: np.ndarray
    columns: np.ndarray
    potential_x: np.ndarray
    potential_y: np.ndarray


def certificate(
    x, y, a, b, potential_y, detrend: bool = False, grouped_columns: int = 0
) -> Certificate:
    """:func:`squared_euclidean_lower_bound`, keeping the minimisers of its two transforms
    (``grouped_columns``: see :func:`c_transform`)."""
    potential_x, nearest_q = c_transform(
        x, y, potential_y, detrend, with_nearest=True, grouped_columns=grouped_columns
    )
    potential_y, nearest_p = c_transform(
        y, x, potential_x, detrend, with_nearest=True, grouped_columns=grouped_columns
    )
    bound = float(np.sum(a * potential_x) + np.sum(b * potential_y))  # no BLAS: see _sinkhorn
    return Certificate(
        bound,
        np.concatenate([np.arange(len(x)), nearest_p]),
        np.concatenate([nearest_q, np.arange(len(y))]),
        potential_x,
        potential_y,
    )


def violated_edges(
    x: np.ndarray,
    y: np.ndarray,
    potential_x: np.ndarray,
    potential_y: np.ndarray,
    per_point: int = 4,
    tolerance: float = 0.0,
    grouped_columns: int = 0,
) -> np.ndarray:
    """Pairs (i, j) whose reduced cost |x_i − y_j|² − f_i − g_j is below −``tolerance``.

    For every point the ``per_point`` pairs of least reduced cost are tried,
    from either side (one lifted k-NN query each): the pairs a support must
    gain for (f, g) to stop being violated, Schmitzer's shielding in its
    simplest form. With none returned, (f, g) is feasible for the full dual
    and a plan on the support with these potentials is optimal over all pairs.

    ``grouped_columns``: see :func:`c_transform`.

    Returns
    -------
    (e, 2) int64
        Unique (i, j), sorted.
    """
    found = []
    for points, others, own, other, flip in (
        (x, y, potential_x, potential_y, False),
        (y, x, potential_y, potential_x, True),
    ):
        nearest = _lifted_neighbours(points, others, other, per_point, False, grouped_columns)
        mine = np.repeat(np.arange(len(points)), nearest.shape[1])
        theirs = nearest.ravel()
        reduced = np.sum((points[mine] - others[theirs]) ** 2, axis=1) - own[mine] - other[theirs]
        violated = reduced < -tolerance
        pairs = np.column_stack([mine[violated], theirs[violated]])
        found.append(pairs[:, ::-1] if flip else pairs)
    pairs = np.concatenate(found).astype(np.int64)
    keys = sorted_unique(pairs[:, 0] * len(y) + pairs[:, 1])  # not np.unique: see sorted_unique
    return np.column_stack([keys // len(y), keys % len(y)])


def c_transform(
    points: np.ndarray,
    others: np.ndarray,
    potential: np.ndarray,
    detrend: bool = False,
    with_nearest: bool = False,
    grouped_columns: int = 0,
):
    """The c-transform of ``potential`` for the squared Euclidean cost, by one lifted 1-NN query.

    Parameters
    ----------
    points : (n, d) float64
    others : (m, d) float64
    potential : (m,) float64
    detrend : bool
        Take the potential's quadratic trend into the queries first
        (:func:`_without_quadratic_trend`): the same minima, found faster where
        the potential spreads widely, but near-ties may resolve to another
        neighbour in the last bit, so off where recorded bounds must stay
        byte-identical.
    with_nearest : bool
        Also return the minimising index of every point.
    grouped_columns : int
        The last this many columns hold few distinct rows (a group code, such
        as the crossing price's scaled one-hot vectors): ``others`` is split
        into its groups of equal last columns and each is queried apart on the
        leading columns, their |p − o|² added exactly. The same minima; one
        lifted query in all d columns is many times slower there, the
        potential's offsets between groups widening its ball (tomato4d days 0
        → 3, 25k × 180k points in three groups: 8.5 s a certificate).

    Returns
    -------
    (n,) float64
        min_j |p_i − o_j|² − potential_j.
    (n,) int64, only with ``with_nearest``
        The j reaching it.
    """
    nearest = _lifted_neighbours(points, others, potential, 1, detrend, grouped_columns)[:, 0]
    # the exact value at the neighbour found, not the lifted distance's rounding
    values = np.sum((points - others[nearest]) ** 2, axis=1) - potential[nearest]
    return (values, nearest.astype(np.int64)) if with_nearest else values


def _lifted_neighbours(points, others, potential, count, detrend=False, grouped_columns=0):
    """(len(points), count) indices of ``others`` of least |p − o_j|² − potential_j."""
    if grouped_columns:
        return _grouped_neighbours(points, others, potential, count, detrend, grouped_columns)
    count = min(count, len(others))
    return lifted_tree(others, potential, detrend).nearest(points, count)


def lifted_tree(others, potential, detrend):
    """A :class:`_LiftedTree` over ``others``, or one per spatial block where they are many."""
    if len(others) <= BLOCK_POINTS:
        return _LiftedTree(others, potential, detrend)
    return _BlockedLiftedTree(others, potential, detrend)


class _LiftedTree:
    """A k-d tree over ``others`` lifted by √(top − r_j), so that the nearest are the least
    |p − o_j|² − potential_j (r: the potential, or its residual after the quadratic trend).

    Per query, |p − o_j|² − potential_j = scale (D_j² − top) + κ(p), D_j the lifted
    distance: a bound on the values is one on D_j (:meth:`least`).
    """

    def __init__(self, others, potential, detrend):
        self.shift, self.scale, residual = 0.0, 1.0, potential
        if detrend:
            self.shift, self.scale, residual = _without_quadratic_trend(others, potential)
        self.top = float(residual.max())
        self.others, self.potential = others, potential
        # unbalanced, uncompacted: 1.8× faster to build and query here, same neighbours
        self.tree = cKDTree(
            np.column_stack([others, np.sqrt(self.top - residual)]),
            balanced_tree=False,
            compact_nodes=False,
        )

    def nearest(self, points, count):
        """(len(points), count) indices of the least reduced costs."""
        _, nearest = self.tree.query(self._queries(points), k=count, workers=_QUERY_WORKERS.get())
        return np.asarray(nearest).reshape(len(points), count)

    def least(self, points, count, below=None):
        """(len(points), count) least reduced costs and their indices.

        ``below``: (len(points),) values; only those not above are sure to be
        found, the rest may come back as +inf (index len(others)).
        """
        if below is None:
            nearest = self.nearest(points, count)
            return self._values(points, nearest), nearest
        queries = self._queries(points)
        # κ(p) from the first of the others
        reference = np.sum((points - self.others[0]) ** 2, axis=1) - self.potential[0]
        lifted = np.sum((queries[:, :-1] - self.tree.data[0, :-1]) ** 2, axis=1)
        offset = reference - self.scale * (lifted + self.tree.data[0, -1] ** 2 - self.top)
        radius = (below - offset) / self.scale + self.top  # D² below which a value may enter
        # rounding: widened by a share of the terms' size; the values are compared exactly
        radius += _PRUNING_MARGIN * ((np.abs(below) + np.abs(offset)) / self.scale + self.top)
        values = np.full((len(points), count), np.inf)
        nearest = np.full((len(points), count), len(self.others), dtype=np.int64)
        searched = np.flatnonzero(radius > 0)
        searched = searched[np.argsort(radius[searched], kind="stable")]
        for chunk in np.array_split(searched, min(_PRUNING_CHUNKS, max(len(searched), 1))):
            if len(chunk) == 0:
                continue
            bound = float(np.sqrt(radius[chunk[-1]]))
            _, found = self.tree.query(
                queries[chunk], k=count, distance_upper_bound=bound, workers=_QUERY_WORKERS.get()
            )
            found = np.asarray(found).reshape(len(chunk), count)
            hit = found < len(self.others)
            nearest[chunk] = found
            found_values = self._values(points[chunk], np.where(hit, found, 0))
            values[chunk] = np.where(hit, found_values, np.inf)
        return values, nearest

    def moved(self, points):
        """The queries q = (p + t) / s of ``points`` in the others' frame, before the lift."""
        return (points + self.shift) / self.scale

    def _queries(self, points):
        return np.column_stack([self.moved(points), np.zeros(len(points))])

    def _values(self, points, nearest):
        return (
            np.sum((points[:, None, :] - self.others[nearest]) ** 2, axis=2)
            - self.potential[nearest]
        )


# the pruned queries' radii are widened by this share of their terms (rounding), and split
# into this many runs of similar radius (cKDTree takes one bound a query call)
_PRUNING_MARGIN = 1e-9
_PRUNING_CHUNKS = 16
# Threads of each lifted query call: the solve's own share (query_threads; one outside it),
# not every core. A transform makes hundreds of calls (blocks × chunks) and cKDTree starts
# its threads anew in each; with all cores each, two solves side by side ran 4 threads on
# 2 cores (tomato4d's transport on 2 cores, days 3 → 5 48 / 47 → 42 / 44 s, 1 → 5
# 157 / 147 → 136 / 135 s; docs/benchmarks.md, stop 47). The neighbours do not depend on it.
_QUERY_WORKERS = contextvars.ContextVar("lifted_query_workers", default=1)


@contextmanager
def query_threads(count: int):
    """Run the lifted queries of this block (in this thread) on ``count`` threads each."""
    if not _is_count(count):
        raise ValueError(f"count: expected an integer ≥ 1, received {count!r}")
    token = _QUERY_WORKERS.set(count)
    try:
        yield
    finally:
        _QUERY_WORKERS.reset(token)


def _grouped_neighbours(points, others, potential, count, detrend, grouped_columns):
    """:func:`_lifted_neighbours` by groups of ``others`` with equal last ``grouped_columns``.

    Each group is queried on the leading columns, the last columns' |p − o|²
    (one constant per point and group) added exactly. A point's own group
    (the others' last columns equal to its own) is queried first, the other
    groups only for values that can still enter its ``count`` least: across
    groups the crossing price's lift adds μ, and most points' own group
    already holds better (tomato4d days 1 → 3, 50k × 180k points in three
    groups, one certificate of the joint problem: 20.0 → 11.2 s, the same
    bound; near-ties may resolve to another minimiser in the last bit).
    """
    lead = points.shape[1] - grouped_columns
    codes, group = np.unique(others[:, lead:], axis=0, return_inverse=True)
    members = [np.flatnonzero(group.reshape(-1) == index) for index in range(len(codes))]
    count = min(count, len(others))
    matches = np.all(points[:, None, lead:] == codes[None, :, :], axis=2)
    # a point without a group of its own is queried in full against the first
    own = np.where(matches.any(axis=1), np.argmax(matches, axis=1), 0)
    trees = [lifted_tree(others[chosen, :lead], potential[chosen], detrend) for chosen in members]
    # the count least so far per point, with their rank in the order one query of every
    # group would list them (group, then the tree's order): ties resolve as there
    values = np.full((len(points), count), np.inf)
    candidates = np.zeros((len(points), count), dtype=np.int64)
    ranks = np.full((len(points), count), np.iinfo(np.int64).max)
    for own_first in (True, False):
        for index, code in enumerate(codes):
            queried = np.flatnonzero((own == index) == own_first)
            if len(queried) == 0:
                continue
            width = min(count, len(members[index]))
            lift = np.sum((points[queried, lead:] - code) ** 2, axis=1)
            # where the count least are known, only values not above the last can enter
            below = None if own_first else values[queried, -1] - lift
            found_values, found = trees[index].least(points[queried, :lead], width, below)
            found = members[index][np.minimum(found, len(members[index]) - 1)]
            found_ranks = np.broadcast_to(index * count + np.arange(width), found.shape)
            _merge_least(
                values, candidates, ranks, queried, found_values + lift[:, None], found, found_ranks
            )
    return candidates


def _merge_least(values, candidates, ranks, queried, found_values, found, found_ranks):
    """Keep, in place, the queried rows' least among what they held and what was found.

    ``values``, ``candidates``, ``ranks``: (n, count), the least so far, their
    indices and their rank in one fixed order of the others (ties resolve by
    it); the found arrays: (len(queried), w).
    """
    count = values.shape[1]
    merged_values = np.hstack([values[queried], found_values])
    merged = np.hstack([candidates[queried], found])
    merged_ranks = np.hstack([ranks[queried], found_ranks])
    keep = np.lexsort((merged_ranks, merged_values), axis=1)[:, :count]
    values[queried] = np.take_along_axis(merged_values, keep, axis=1)
    candidates[queried] = np.take_along_axis(merged, keep, axis=1)
    ranks[queried] = np.take_along_axis(merged_ranks, keep, axis=1)


# others beyond this many are split into spatial blocks of at most this many points
BLOCK_POINTS = 16384
SAMPLE_PER_BLOCK = 64


class _BlockedLiftedTree:
    """:class:`_LiftedTree`'s queries over many others, by spatial blocks lifted each on its own.

    One lifted tree slows down as the potential spreads against the points'
    spacing: its query ball holds more points. A transport's potential is
    far closer to a quadratic (a scaling and a shift) over a small region
    than over a whole cloud, so each block of at most ``BLOCK_POINTS`` nearby
    others takes its own trend (``detrend``) and its own lift. A point first
    queries the block of its least representative (``SAMPLE_PER_BLOCK`` evenly
    taken from every block, in one lifted tree), under that representative's
    value, then only the blocks whose box can still hold a value below its
    ``count`` least: per block, |p − o|² − potential_o = s (|o − q|² − r_o) +
    |p|² − s |q|² (the trend's scale s, query q and residual r ≤ top, see
    :func:`_without_quadratic_trend`), so s (dist²(q, box) − top) + |p|² −
    s |q|² bounds the block from below. The same least values as one tree
    (ties may resolve to another index). Measured, one certificate (two
    transforms), medians of 3 on 2 cores: the synthetic large pair's 29k ×
    88k stem problem 4.2 → 2.3 s; tomato4d days 1 → 5's joint problem (50k ×
    261k points, three groups) 17.4 → 13.8 s. There the 148k day-5 points
    queried against 21k day-1 points gain nothing: their block bounds prune
    little. Blocks of 8,192 points measured about the same.
    """

    def __init__(self, others, potential, detrend):
        self.others = others
        self.blocks = _spatial_blocks(others, BLOCK_POINTS)
        self.trees = [
            _LiftedTree(others[block], potential[block], detrend) for block in self.blocks
        ]
        self.block_of = np.empty(len(others), dtype=np.int64)
        for index, block in enumerate(self.blocks):
            self.block_of[block] = index
        # a few of every block's others, evenly taken, in one lifted tree
        self.sample = np.concatenate(
            [block[:: max(1, len(block) // SAMPLE_PER_BLOCK)] for block in self.blocks]
        )
        self.sample_tree = _LiftedTree(others[self.sample], potential[self.sample], detrend)
        self.low = np.array([others[block].min(axis=0) for block in self.blocks])
        self.high = np.array([others[block].max(axis=0) for block in self.blocks])

    def nearest(self, points, count):
        """(len(points), count) indices of the least reduced costs."""
        return self.least(points, count)[1]

    def least(self, points, count, below=None):
        """(len(points), count) least reduced costs and indices, as :meth:`_LiftedTree.least`."""
        count = min(count, len(self.others))
        values = np.full((len(points), count), np.inf)
        nearest = np.full((len(points), count), len(self.others), dtype=np.int64)
        ranks = np.full((len(points), count), np.iinfo(np.int64).max)
        # the block of the least representative first, under that value (count 1) or none
        sample_values, nearest_sample = self.sample_tree.least(points, 1)
        home = self.block_of[self.sample[nearest_sample[:, 0]]]
        first = sample_values[:, 0] if count == 1 else np.full(len(points), np.inf)
        if below is not None:
            first = np.minimum(first, below)
        squared = np.sum(points**2, axis=1)
        blocks = range(len(self.blocks))
        lower = np.column_stack([self._lower_bound(points, squared, block) for block in blocks])
        for home_first in (True, False):
            for index, (block, tree) in enumerate(zip(self.blocks, self.trees, strict=True)):
                if home_first:
                    queried = np.flatnonzero(home == index)
                    limit = first[queried]
                else:
                    limit = values[:, -1] if below is None else np.minimum(values[:, -1], below)
                    queried = np.flatnonzero((home != index) & (lower[:, index] <= limit))
                    limit = limit[queried]
                if len(queried) == 0:
                    continue
                width = min(count, len(block))
                found_values, found = tree.least(points[queried], width, limit)
                hit = found < len(block)
                found = np.where(hit, block[np.minimum(found, len(block) - 1)], len(self.others))
                found_ranks = np.where(hit, found, np.iinfo(np.int64).max)
                _merge_least(values, nearest, ranks, queried, found_values, found, found_ranks)
        return values, nearest

    def _lower_bound(self, points, squared, index):
        """(len(points),) a lower bound on the reduced costs of block ``index``'s others
        (``squared``: the points' |p|²)."""
        tree = self.trees[index]
        queries = tree.moved(points)
        low, high = self.low[index], self.high[index]
        outside = np.maximum(low - queries, 0) + np.maximum(queries - high, 0)
        inner = tree.scale * np.sum(queries**2, axis=1)
        lower = tree.scale * (np.sum(outside**2, axis=1) - tree.top) + squared - inner
        # rounding: lowered by a share of its terms' size
        return lower - _PRUNING_MARGIN * (squared + inner + tree.scale * abs(tree.top))


def _spatial_blocks(points, size):
    """Index sets of ``points`` in blocks of at most ``size``, halved at the median of the
    widest axis (a k-d split, stable, so the blocks do not depend on anything else)."""
    pending, blocks = [np.arange(len(points))], []
    while pending:
        members = pending.pop()
        if len(members) <= size:
            blocks.append(members)
            continue
        chosen = points[members]
        axis = int(np.argmax(np.ptp(chosen, axis=0)))
        order = members[np.argsort(chosen[:, axis], kind="stable")]
        half = len(order) // 2
        pending.extend([order[half:], order[:half]])
    return [np.sort(block) for block in blocks]


# the trend's curvature at most: queries are scaled by 1 / (1 − α), a growth of up to 10×
MAX_CURVATURE = 0.9


def _without_quadratic_trend(others, potential):
    """Shift t, scale 1 − α and residual potentials r that order the ``others`` as ``potential``
    does, for the queries q = (p + t) / (1 − α) (0, 1 and the potential itself where the
    trend is not kept).

    Per query, |q − o_j|² − r_j orders the o_j as |p − o_j|² − potential_j does.
    The lifted query slows down as the potential's spread grows against the
    points' spacing (its ball around each query holds more points). A growing
    or moving cloud's potential is mostly α|o|² + 2⟨t, o⟩ (a scaling and a
    shift: for y = s x the optimal g is (1 − 1/s)|y|²), and that part can be
    moved into the queries exactly:

        |p − o|² − α|o|² − 2⟨t, o⟩ − h = (1 − α) (|o − q|² − h / (1 − α)) + const(p),
        q = (p + t) / (1 − α),

    so per query the order over o is unchanged. α and t are the least-squares
    fit, α at most ``MAX_CURVATURE``; kept only when the residual spreads
    less than the potential (measured on a 50k → 180k tomato4d pair, both
    transforms of one certificate: spreads 502 → 359 and 873 → 453 mm², 2.1 →
    1.3 s and 1.3 → 0.7 s). The fit is solved from normal
    equations summed without BLAS, so it does not depend on thread counts.
    """
    centre = others.mean(axis=0)
    scale = float(np.sqrt(np.mean(np.sum((others - centre) ** 2, axis=1))))
    if not scale > 0:
        return 0.0, 1.0, potential
    unit = (others - centre) / scale
    design = np.column_stack([np.sum(unit**2, axis=1), 2 * unit, np.ones(len(unit))])
    curvature = _least_squares(design, potential)[0] / scale**2
    if not curvature <= MAX_CURVATURE:
        curvature = MAX_CURVATURE
    rest = potential - curvature * scale**2 * design[:, 0]
    linear = _least_squares(design[:, 1:], rest)[:-1]  # fitted again with α fixed
    # in the points' own coordinates: α |o − c|² + 2⟨B, o − c⟩ / σ = α|o|² + 2⟨t, o⟩ + const
    shift = linear / scale - curvature * centre
    trend = curvature * np.sum(others**2, axis=1) + 2 * np.sum(others * shift, axis=1)
    residual = (potential - trend) / (1 - curvature)
    if not np.ptp(residual) < np.ptp(potential):
        return 0.0, 1.0, potential
    return shift, 1 - curvature, residual


def _least_squares(design, values):
    """Least-squares coefficients from the normal equations, every product summed by np.sum."""
    columns = design.shape[1]
    gram = np.empty((columns, columns))
    for row in range(columns):
        for column in range(columns):
            gram[row, column] = np.sum(design[:, row] * design[:, column])
    right = np.array([np.sum(design[:, row] * values) for row in range(columns)])
    return np.linalg.lstsq(gram, right, rcond=None)[0]
