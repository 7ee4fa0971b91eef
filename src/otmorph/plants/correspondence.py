"""Segment correspondence of one scan pair: candidate matchings, scored by the motion they imply.

The thesis' hierarchical walk (:func:`otmorph.plants.match.match_segments`)
pairs roots first and children below matched parents, so one wrong decision
near the root (a drooping old leaf that became the lowest part, a leaf that
touches another and hangs from it) sends whole subtrees to growth and decay.
This module adds a matching that no hierarchy decision can wreck, and chooses
between candidates by one measurable criterion.

Criterion (least action). Each scan is a measure whose mass is surface: a
segment's mass is the number of cells it occupies on one grid shared by the
pair (independent of point density), in units of the two scans' mean
surface. Both scans are weighed in that one unit, not each by its own total:
with per-scan shares an organ that keeps its size between the dates would
seem to shrink by as much as the rest of the plant grew. A candidate
matching costs

* matched groups (S, T): ½ (a_S + b_T) · W2²(S, T), the transport the
  segment-wise plan will realise;
* growth of T: b_T · (W2²(l nearest points of P, T) + λ), the motion of the
  points that grow out of the virtual source, plus the price λ of creating
  their mass;
* decay of S: a_S · (W2²(S, l nearest points of Q) + λ), the time-mirror of
  growth (so both directions are judged alike, whatever the animation does
  with lost points: fall or fade).

λ, the creation cost, is the mean squared displacement of one global
transport between the two scans (``CREATION_SHARE`` = 1 times it), as in
unbalanced transport, where creating mass costs a fixed price per unit: a
segment may grow or decay only where matching it would move it farther than
the plant moves on average. Without it, a small piece of an organ cut
differently on the two dates "grows" out of its neighbours at almost no
cost (measured on the benchmark suite: 1 of 10 cases better than one global
transport on both distances without λ, 5 of 10 with it).

W2 is taken in absolute positions (the scans share a frame), between uniform
masses on the groups' points (:class:`otmorph.plants.wasserstein.GroupDistances`).

Candidates:

* ``walk``: the thesis' hierarchical walk, as configured;
* ``assignment``: every segment of P against every segment of Q at once, with
  growth and decay as explicit alternatives at their cost (an assignment with
  one dummy per segment), then left-over segments join a matched group where
  that costs less than their growth or decay (a wide leaf cut in two on one
  date and whole on the other);
* ``flow`` (geometric segmentations): every segment is linked to the segment
  of the other scan that one global transport sends most of its mass to (or
  receives most from); the connected groups are matched, and a segment leaves
  its group to grow or decay where that is cheaper;
* ``labels``: equal part names (``consistent_labels``), the user's truth.

Ties go to the earlier candidate (the walk first). For labelled parts, which
are whole organs, no candidate glues two of them (no joins, no flow groups).

The guarantee: every pair's chosen matching is held against one global
transport over the whole clouds (its W2², the same units). A matching that
costs more than ``GLOBAL_FALLBACK_RATIO`` times as much moves points that far
from where the least motion would take them, which only a wrong
correspondence does: the pair then falls back to the global transport (one
match holding every segment), and the artifact and the log say so, with the
figures.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import ot
from scipy.optimize import linear_sum_assignment
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from otmorph.plants.global_flow import coarse_global_plan, segment_flow
from otmorph.plants.match import SegmentMatch, match_segments
from otmorph.plants.segment import Segmentation
from otmorph.plants.wasserstein import DEFAULT_MAX_POINTS, GroupDistances
from otmorph.voxels import cell_keys

CANDIDATES = ("walk", "assignment", "flow")
# A segment-wise matching that costs more than this many times the global transport
# falls back to the global transport.
GLOBAL_FALLBACK_RATIO = 3.0
# Cell of the grid on which segment surfaces are counted, share of the pair's diagonal.
AREA_CELL_FRACTION = 0.01
# Cells of each whole scan for the global transport's cost.
GLOBAL_POINTS = 1500
CREATION_SHARE = 1.0


@dataclass(frozen=True)
class Correspondence:
    """The chosen matching of one scan pair and how it was chosen.

    Attributes
    ----------
    matches : list of SegmentMatch
    chosen : str
        The winning candidate, or ``"global"`` when the pair fell back.
    scores : dict
        Per candidate: its cost (the criterion), split into transport, growth
        and decay, and its match counts.
    global_cost : float
        W2² of one transport over the whole clouds (scan units²).
    ratio : float
        The chosen candidate's cost over ``global_cost``.
    fallback : bool
        True when no segment-wise candidate was within ``GLOBAL_FALLBACK_RATIO``.
    creation_cost : float
        λ, the price of creating or losing a unit of mass (scan units²).
    """

    matches: list[SegmentMatch]
    chosen: str
    scores: dict = field(default_factory=dict)
    global_cost: float = 0.0
    ratio: float = 0.0
    fallback: bool = False
    creation_cost: float = 0.0

    def report(self) -> dict:
        """The figures for the match artifact (JSON-ready)."""
        return {
            "chosen": self.chosen,
            "criterion": "½(a+b)·W2² per matched group + a·(W2² to the other scan's l "
            "nearest points + creation cost) per growth/decay (a, b: surfaces in units of the "
            "two scans' mean surface)",
            "creation_cost": self.creation_cost,
            "candidates": self.scores,
            "global_cost": self.global_cost,
            "ratio_to_global": self.ratio,
            "fallback_ratio": GLOBAL_FALLBACK_RATIO,
            "fell_back_to_global": self.fallback,
        }


def correspond(
    points_p: np.ndarray,
    segmentation_p: Segmentation,
    points_q: np.ndarray,
    segmentation_q: Segmentation,
    by: str = "shape",
    candidates: tuple[str, ...] = CANDIDATES,
    growth_points: int = 30,
    wasserstein_points: int = DEFAULT_MAX_POINTS,
    walk_options: dict | None = None,
) -> Correspondence:
    """Match the segments of scans P and Q: the cheapest candidate, or the global transport.

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
        The two scans in one frame.
    segmentation_p, segmentation_q : Segmentation
    by : {"shape", "labels"}
        ``"labels"``: equal part names are the correspondence (the only
        candidate); ``"shape"``: the ``candidates``.
    candidates : tuple of {"walk", "assignment", "flow"}
        ``flow`` runs for geometric segmentations only (``walk_options["merge"]``).
    growth_points : int
        l, the size of a growth's virtual source (as in the match config).
    wasserstein_points : int
        See :class:`otmorph.plants.wasserstein.GroupDistances`.
    walk_options : dict, optional
        Keyword arguments of :func:`otmorph.plants.match.match_segments` for the walk
        (merge, rescue_factor, open_junctions).

    Returns
    -------
    Correspondence
    """
    if by not in ("shape", "labels"):
        raise ValueError(f"by: expected 'shape' or 'labels', received {by!r}")
    unknown = sorted(set(candidates) - set(CANDIDATES))
    if unknown or not candidates:
        raise ValueError(f"candidates: expected some of {CANDIDATES}, received {candidates!r}")
    if growth_points < 1:
        raise ValueError(f"growth_points: expected ≥ 1, received {growth_points}")
    scorer = MatchingCost(
        points_p, segmentation_p, points_q, segmentation_q, growth_points, wasserstein_points
    )
    found: dict[str, list[SegmentMatch]] = {}
    if by == "labels":
        found["labels"] = match_segments(
            points_p, segmentation_p, points_q, segmentation_q, by="labels", merge=False
        )
    else:
        if "walk" in candidates:
            found["walk"] = match_segments(
                points_p,
                segmentation_p,
                points_q,
                segmentation_q,
                by="shape",
                wasserstein_points=wasserstein_points,
                **(walk_options or {}),
            )
        # Labelled parts are whole organs: gluing two of them is never right.
        merge = (walk_options or {}).get("merge", True)
        if "assignment" in candidates:
            found["assignment"] = scorer.assignment(join=merge)
        if "flow" in candidates and merge:
            found["flow"] = scorer.flow()
    scores = {name: scorer.score(matches) for name, matches in found.items()}
    # Ties go to the earlier candidate (the thesis' walk first), so the choice is stable.
    chosen = min(found, key=lambda name: (scores[name]["cost"], list(found).index(name)))
    global_cost = scorer.global_cost()
    ratio = scores[chosen]["cost"] / global_cost if global_cost > 0 else 1.0
    if ratio > GLOBAL_FALLBACK_RATIO:
        return Correspondence(
            scorer.everything(),
            "global",
            scores,
            global_cost,
            float(ratio),
            True,
            scorer.creation_cost,
        )
    return Correspondence(
        found[chosen], chosen, scores, global_cost, float(ratio), False, scorer.creation_cost
    )


def correspond_with_settings(
    points_p: np.ndarray,
    segmentation_p: Segmentation,
    points_q: np.ndarray,
    segmentation_q: Segmentation,
    labels: str,
    skeleton: str,
    settings: dict,
) -> Correspondence:
    """:func:`correspond` as a sequence's config asks.

    Parameters
    ----------
    labels : {"none", "column", "parts"}
        The sequence's label mode: labelled parts are whole organs (no merges,
        no rescue); with ``consistent_labels`` they match by name.
    skeleton : {"spanning_tree", "level_sets"}
        The unlabelled segmentation's skeleton (level sets: the walk opens junctions).
    settings : dict
        The ``match`` section: consistent_labels, candidates, growth_points,
        wasserstein_points, rescue_factor.
    """
    unlabelled = labels == "none"
    return correspond(
        points_p,
        segmentation_p,
        points_q,
        segmentation_q,
        by="labels" if not unlabelled and settings["consistent_labels"] else "shape",
        candidates=tuple(settings["candidates"]),
        growth_points=settings["growth_points"],
        wasserstein_points=settings["wasserstein_points"],
        walk_options={
            "merge": unlabelled,
            "rescue_factor": settings["rescue_factor"] if unlabelled else 0.0,
            "open_junctions": unlabelled and skeleton == "level_sets",
        },
    )


class MatchingCost:
    """The criterion for matchings of one scan pair, with the W2 it needs cached.

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
    segmentation_p, segmentation_q : Segmentation
    growth_points : int
        l, the size of a virtual growth source (and of its mirror for decay).
    wasserstein_points : int
    """

    def __init__(
        self,
        points_p,
        segmentation_p,
        points_q,
        segmentation_q,
        growth_points=30,
        wasserstein_points=DEFAULT_MAX_POINTS,
    ):
        self.points = (
            np.asarray(points_p, dtype=np.float64),
            np.asarray(points_q, dtype=np.float64),
        )
        for name, points, segmentation in (
            ("points_p", self.points[0], segmentation_p),
            ("points_q", self.points[1], segmentation_q),
        ):
            if points.ndim != 2 or points.shape[1] != 3:
                raise ValueError(f"{name}: expected shape (n, 3), received {points.shape}")
            if len(points) != len(segmentation.point_segments):
                raise ValueError(
                    f"{name}: expected {len(segmentation.point_segments)} points like its "
                    f"segmentation, received {len(points)}"
                )
        self.segmentations = (segmentation_p, segmentation_q)
        self.growth_points = int(growth_points)
        self.members = tuple(
            [segmentation.members(s) for s in range(segmentation.count)]
            for segmentation in self.segmentations
        )
        self._global: float | None = None
        self.distances = GroupDistances(self.points, wasserstein_points)
        self._w2: dict = {}
        both = np.concatenate(self.points)
        diagonal = float(np.linalg.norm(np.ptp(both, axis=0)))
        cell = AREA_CELL_FRACTION * diagonal if diagonal > 0 else 1.0
        origin = both.min(axis=0)
        self.cells = tuple(cell_keys(points, cell, origin) for points in self.points)
        self.mean_area = float(np.mean([len(np.unique(cells)) for cells in self.cells]))
        self._area: dict = {}
        self.trees = tuple(cKDTree(points) for points in self.points)
        self._virtual: dict = {}
        self.creation_cost = CREATION_SHARE * self.global_cost()

    # --------------------------------------------------------------- pieces
    def indices(self, side: int, group) -> np.ndarray:
        parts = [self.members[side][s] for s in sorted(group)]
        return np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, np.int64)

    def mass(self, side: int, group) -> float:
        """Surface of a segment group: its occupied cells over the two scans' mean count."""
        key = (side, tuple(sorted(group)))
        if key not in self._area:
            cells = self.cells[side][self.indices(side, group)]
            self._area[key] = len(np.unique(cells)) / max(self.mean_area, 1.0)
        return self._area[key]

    def w2_squared(self, group_p, group_q) -> float:
        key = (tuple(sorted(group_p)), tuple(sorted(group_q)))
        if key not in self._w2:
            indices = [self.indices(0, key[0]), self.indices(1, key[1])]
            self._w2[key] = self.distances.distance(key, indices).distance ** 2
        return self._w2[key]

    def matched_cost(self, group_p, group_q) -> float:
        mass = 0.5 * (self.mass(0, group_p) + self.mass(1, group_q))
        return mass * self.w2_squared(group_p, group_q)

    def virtual(self, side: int, group) -> tuple[float, tuple[int, ...]]:
        """Growth (side 1) or decay (side 0) of a group: its cost and the other side's anchor.

        The l points of the other scan nearest to the group are its virtual
        partner; the cost is the group's mass times W2² to them.
        """
        key = (side, tuple(sorted(group)))
        if key not in self._virtual:
            own = self.points[side][self.indices(side, group)]
            other = 1 - side
            count = min(self.growth_points, len(self.points[other]))
            distances, nearest = self.trees[other].query(own, k=1)
            # The other scan's points nearest to the group, closest first (ties by index).
            order = np.lexsort((nearest, distances))
            seeds = list(dict.fromkeys(nearest[order].tolist()))[:count]
            if len(seeds) < count:
                _, extra = self.trees[other].query(own[order[0]], k=count)
                seeds = list(dict.fromkeys([*seeds, *np.atleast_1d(extra).tolist()]))[:count]
            seed_points = self.points[other][np.asarray(seeds)]
            cost = ot.dist(own if len(own) <= 2000 else own[:: -(-len(own) // 2000)], seed_points)
            value = ot.emd2(
                np.full(len(cost), 1.0 / len(cost)),
                np.full(len(seed_points), 1.0 / len(seed_points)),
                cost,
                numItermax=10_000_000,
            )
            anchor = tuple(
                sorted({int(self.segmentations[other].point_segments[s]) for s in seeds})
            )
            self._virtual[key] = (
                self.mass(side, group) * (float(value) + self.creation_cost),
                anchor,
            )
        return self._virtual[key]

    # --------------------------------------------------------------- scores
    def score(self, matches: list[SegmentMatch]) -> dict:
        """The criterion of a matching: total cost and its parts."""
        transport = growth = decay = 0.0
        # Summed in one order, so two candidates that found the same matching cost the
        # same to the last bit and the tie goes to the earlier one.
        for match in sorted(matches, key=lambda m: (m.kind, sorted(m.source), sorted(m.target))):
            if match.kind == "matched":
                if self.indices(0, match.source).size and self.indices(1, match.target).size:
                    transport += self.matched_cost(match.source, match.target)
            elif match.kind == "growth" and self.indices(1, match.target).size:
                growth += self.virtual(1, match.target)[0]
            elif match.kind == "decay" and self.indices(0, match.source).size:
                decay += self.virtual(0, match.source)[0]
        return {
            "cost": transport + growth + decay,
            "transport": transport,
            "growth": growth,
            "decay": decay,
            "counts": {
                kind: sum(m.kind == kind for m in matches)
                for kind in ("matched", "growth", "decay")
            },
        }

    def global_cost(self) -> float:
        """W2² of one transport between the whole clouds (coarse: at most GLOBAL_POINTS cells)."""
        if self._global is not None:
            return self._global
        whole = GroupDistances(self.points, GLOBAL_POINTS)
        indices = [np.arange(len(self.points[0])), np.arange(len(self.points[1]))]
        self._global = whole.distance(("all", "all"), indices).distance ** 2
        return self._global

    def everything(self) -> list[SegmentMatch]:
        """One match holding every segment of both scans: the global transport."""
        source = tuple(range(self.segmentations[0].count))
        target = tuple(range(self.segmentations[1].count))
        return [SegmentMatch("matched", source, target, None)]

    # ----------------------------------------------------------- assignment
    def assignment(self, join: bool = True) -> list[SegmentMatch]:
        """All segments against all, growth and decay at their cost; then leftovers join.

        Parameters
        ----------
        join : bool
            Let left-over segments join matched groups (geometric
            segmentations, which cut one organ differently on two dates);
            off for labelled parts, which are whole organs.

        Returns
        -------
        list of SegmentMatch
            Every non-empty segment in exactly one entry; matched groups first
            (by their first P segment), then growth, then decay.
        """
        sources = [s for s in range(self.segmentations[0].count) if len(self.members[0][s])]
        targets = [t for t in range(self.segmentations[1].count) if len(self.members[1][t])]
        decay = np.array([self.virtual(0, (s,))[0] for s in sources])
        growth = np.array([self.virtual(1, (t,))[0] for t in targets])
        means = (
            np.array([self.points[0][self.members[0][s]].mean(axis=0) for s in sources]),
            np.array([self.points[1][self.members[1][t]].mean(axis=0) for t in targets]),
        )
        n, m = len(sources), len(targets)
        forbidden = 1e300
        costs = np.full((n + m, m + n), forbidden)
        for i, s in enumerate(sources):
            for j, t in enumerate(targets):
                # W2² ≥ |mean difference|²: a pair that costs more than its decay and
                # growth together never wins, and is not computed.
                mass = 0.5 * (self.mass(0, (s,)) + self.mass(1, (t,)))
                bound = mass * float(np.sum((means[0][i] - means[1][j]) ** 2))
                if bound < decay[i] + growth[j]:
                    costs[i, j] = self.matched_cost((s,), (t,))
        costs[np.arange(n), m + np.arange(n)] = decay
        costs[n + np.arange(m), np.arange(m)] = growth
        costs[n:, m:] = 0.0
        rows, columns = linear_sum_assignment(costs)
        groups = [
            ([sources[r]], [targets[c]])
            for r, c in zip(rows, columns, strict=True)
            if r < n and c < m
        ]
        paired = {s for s, _ in groups for s in s}, {t for _, g in groups for t in g}
        left_p = [s for s in sources if s not in paired[0]]
        left_q = [t for t in targets if t not in paired[1]]
        if join:
            groups, left_p, left_q = self._join_leftovers(groups, left_p, left_q)
        return self._as_matches(groups, left_p, left_q)

    def _cheaper_to_leave(self, groups):
        """The first ``(side, group, segment)`` whose growth or decay costs less than keeping it.

        Groups in order, P's side first, segments by index; None when no segment is.
        """
        for group_p, group_q in groups:
            for side, group in ((0, group_p), (1, group_q)):
                if len(group) < 2:
                    continue
                before = self.matched_cost(group_p, group_q)
                for segment in sorted(group):
                    rest = [s for s in group if s != segment]
                    after = (
                        self.matched_cost(rest, group_q)
                        if side == 0
                        else self.matched_cost(group_p, rest)
                    )
                    if after + self.virtual(side, (segment,))[0] < before:
                        return side, group, segment
        return None

    def _as_matches(self, groups, left_p, left_q) -> list[SegmentMatch]:
        """Matched groups (by their first P segment), then growth, then decay, each sorted."""
        matches = [
            SegmentMatch(
                "matched",
                tuple(sorted(group_p)),
                tuple(sorted(group_q)),
                float(np.sqrt(self.w2_squared(group_p, group_q))),
            )
            for group_p, group_q in sorted(groups, key=lambda group: min(group[0]))
        ]
        matches += [
            SegmentMatch("growth", (), (t,), None, self.virtual(1, (t,))[1]) for t in sorted(left_q)
        ]
        matches += [
            SegmentMatch("decay", (s,), (), None, self.virtual(0, (s,))[1]) for s in sorted(left_p)
        ]
        return matches

    def _join_leftovers(self, groups, left_p, left_q):
        """Let a left-over segment join a matched group where that costs less than its growth/decay.

        Greedy, largest saving first; repeated while some join saves.
        """
        while True:
            best = None
            for side, leftovers in ((0, left_p), (1, left_q)):
                for segment in leftovers:
                    alone = self.virtual(side, (segment,))[0]
                    for number, (group_p, group_q) in enumerate(groups):
                        before = self.matched_cost(group_p, group_q)
                        joined = (
                            ([*group_p, segment], group_q)
                            if side == 0
                            else (group_p, [*group_q, segment])
                        )
                        saving = before + alone - self.matched_cost(*joined)
                        if saving > 0 and (best is None or saving > best[0]):
                            best = (saving, side, segment, number, joined)
            if best is None:
                return groups, left_p, left_q
            _, side, segment, number, joined = best
            groups[number] = joined
            (left_p if side == 0 else left_q).remove(segment)

    # ------------------------------------------------------------------ flow
    def segment_flow(self) -> np.ndarray:
        """(S_P, S_Q) mass that one coarse global transport sends between segments.

        See :func:`otmorph.plants.global_flow.coarse_global_plan` (at most
        ``GLOBAL_POINTS`` points of each scan).
        """
        plan = coarse_global_plan(*self.points, GLOBAL_POINTS)
        return segment_flow(
            plan,
            self.segmentations[0].point_segments,
            self.segmentations[0].count,
            self.segmentations[1].point_segments,
            self.segmentations[1].count,
        )

    def flow(self) -> list[SegmentMatch]:
        """Groups from the global plan's dominant flows; then growth and decay where cheaper.

        Every segment is linked to the segment of the other scan that receives
        (sends) most of its mass; the connected groups of these links are the
        matched groups. A segment then leaves its group to grow (or decay)
        where its growth (decay) costs less than what keeping it adds.
        """
        flow = self.segment_flow()
        n, m = flow.shape
        # Each segment's link to its dominant partner; the groups are the linked components.
        sources = [i for i in range(n) if flow[i].sum() > 0]
        targets = [j for j in range(m) if flow[:, j].sum() > 0]
        links = coo_matrix(
            (
                np.ones(len(sources) + len(targets)),
                (
                    [*sources, *(n + j for j in targets)],
                    [
                        *(n + int(np.argmax(flow[i])) for i in sources),
                        *(int(np.argmax(flow[:, j])) for j in targets),
                    ],
                ),
            ),
            shape=(n + m, n + m),
        )
        _, component = connected_components(links, directed=False)
        components: dict[int, tuple[list, list]] = {}
        for node in range(n + m):
            if node < n and not len(self.members[0][node]):
                continue
            if node >= n and not len(self.members[1][node - n]):
                continue
            group = components.setdefault(int(component[node]), ([], []))
            (group[0].append(node) if node < n else group[1].append(node - n))
        groups = [g for g in components.values() if g[0] and g[1]]
        left_p = [s for g in components.values() if not g[1] for s in g[0]]
        left_q = [t for g in components.values() if not g[0] for t in g[1]]
        # Leave a group to grow or decay where that is cheaper.
        while (leaving := self._cheaper_to_leave(groups)) is not None:
            side, group, segment = leaving
            group.remove(segment)
            (left_p if side == 0 else left_q).append(segment)
        return self._as_matches(groups, left_p, left_q)
