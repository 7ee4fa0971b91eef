"""Segment matching between successive scans (thesis §4.3.3).

:func:`match_segments` pairs the segments of scan P with those of scan Q.

* ``by="labels"`` — labels are consistent across scans: segments with equal
  input labels are matched; a label only in Q is growth, only in P decay.
* ``by="shape"`` — labels are inconsistent or absent: the roots are matched,
  then, for every new match, a child of Q's segment is merged into it while
  that lowers the Wasserstein distance d_w between the matched groups by at
  least 1 % — unless that child is closer to one of P's children than the
  merged groups are to each other (then it is a child correspondence, not a
  piece of a split segment; this guard is ours) — and the remaining children
  are matched by optimal transport over their pairwise d_w (for geometric
  segmentations, d_w between the children's subtrees): the pairing
  with the least total distance (an assignment; with equal counts the same
  as OT between uniform masses). Children left over on the larger side grew
  (in Q) or were lost (in P). The new matches are processed in turn.
  For unlabelled scans the cost of a pairing is d_w raised by the share of
  surface lost (organs grow; d_w alone is blind to size), and for level-set
  segmentations the walk first opens junctions, the short pieces of stem
  where several organs leave it, where that pairs the children better.

A grown segment's descendants in Q grow as well, and a lost segment's
descendants in P are lost as well. Every growth match names its *anchor*, the
P segments whose nearest points become the virtual source
(:mod:`otmorph.plants.virtual`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from otmorph.plants.segment import Segmentation
from otmorph.plants.wasserstein import DEFAULT_MAX_POINTS, GroupDistances
from otmorph.voxels import cell_keys

MATCH_KINDS = ("matched", "growth", "decay")
# A merge must lower d_w by at least this share, so that noise does not merge.
MERGE_GAIN = 0.01
# Cell of the grid on which segment areas are counted, as a share of the pair's diagonal.
AREA_CELL_FRACTION = 0.01


@dataclass(frozen=True)
class SegmentMatch:
    """One correspondence between segment groups of P and Q.

    Attributes
    ----------
    kind : {"matched", "growth", "decay"}
    source : tuple of int
        Segments of P (empty for growth: the source is virtual).
    target : tuple of int
        Segments of Q (empty for decay: the target is virtual).
    distance : float or None
        d_w between the groups' points (matched groups with points on both sides).
    anchor : tuple of int
        Growth: the P segments the virtual source is taken from. Decay: the Q
        segments matched to the lost segment's parent (empty if none).
    """

    kind: str
    source: tuple[int, ...]
    target: tuple[int, ...]
    distance: float | None
    anchor: tuple[int, ...] = ()


def match_segments(
    points_p: np.ndarray,
    segmentation_p: Segmentation,
    points_q: np.ndarray,
    segmentation_q: Segmentation,
    by: str = "shape",
    wasserstein_points: int = DEFAULT_MAX_POINTS,
    merge: bool = True,
    rescue_factor: float = 2.0,
    open_junctions: bool = False,
) -> list[SegmentMatch]:
    """Match the segments of two successive scans.

    Parameters
    ----------
    points_p, points_q : (n, 3), (m, 3) float64
        The two scans in one frame (aligned).
    segmentation_p, segmentation_q : Segmentation
    by : {"shape", "labels"}
    wasserstein_points : int
        Support size solved exactly by d_w (see :class:`otmorph.plants.wasserstein.GroupDistances`).
    merge : bool
        Merge split segments (``by="shape"``). Meant for geometric
        segmentations, where a new branch splits its parent segment; labelled
        parts are not split by growth, and merging them only glues distinct
        parts, so the stage turns it off for labelled scans.
    rescue_factor : float
        ``by="shape"``: after the walk, pair left-over decay and growth
        segments whose d_w is at most this many times the median d_w of the
        walk's matches (0 = off). For geometric segmentations, which cut wide
        leaves differently from scan to scan; off for labelled parts, where a
        lost leaf and a new one must not be paired.
    open_junctions : bool
        ``by="shape"`` with ``merge``: open junctions (children that are only
        the short piece of stem between two branch points) where that pairs
        the children better, and let a junction join a merge together with a
        segment below it. For level-set skeletons
        (:func:`otmorph.plants.segment.segment_thin_structures`), which cut
        such pieces at the top of a stem where several organs leave it; a
        spanning tree's segments between branch points are stem internodes,
        which the thesis' walk pairs as they are.

    Returns
    -------
    list of SegmentMatch
        Every segment of P appears in exactly one matched or decay entry, every
        segment of Q in exactly one matched or growth entry.
    """
    for name, points, segmentation in (
        ("points_p", points_p, segmentation_p),
        ("points_q", points_q, segmentation_q),
    ):
        if len(points) != len(segmentation.point_segments):
            raise ValueError(
                f"{name}: expected {len(segmentation.point_segments)} points like its "
                f"segmentation, received {len(points)}"
            )
    if by not in ("shape", "labels"):
        raise ValueError(f"by: expected 'shape' or 'labels', received {by!r}")
    if rescue_factor < 0:
        raise ValueError(f"rescue_factor: expected ≥ 0, received {rescue_factor}")
    matcher = _Matcher(
        points_p, segmentation_p, points_q, segmentation_q, wasserstein_points, merge
    )
    matcher.rescue_factor = rescue_factor
    matcher.open_junctions = open_junctions and merge
    return matcher.by_labels() if by == "labels" else matcher.by_shape()


class _Matcher:
    def __init__(
        self, points_p, segmentation_p, points_q, segmentation_q, wasserstein_points, merge
    ):
        self.merge = merge
        self.points = (
            np.asarray(points_p, dtype=np.float64),
            np.asarray(points_q, dtype=np.float64),
        )
        self.segmentations = (segmentation_p, segmentation_q)
        self.members = tuple(
            [segmentation.members(s) for s in range(segmentation.count)]
            for segmentation in self.segmentations
        )
        self.distances = GroupDistances(self.points, wasserstein_points)
        self.cache: dict[tuple[tuple[int, ...], tuple[int, ...]], float | None] = {}
        # One grid for both scans, cells 1 % of the larger bounding-box diagonal.
        both = np.concatenate(self.points)
        diagonal = float(np.linalg.norm(np.ptp(both, axis=0))) if len(both) else 0.0
        cell = AREA_CELL_FRACTION * diagonal if diagonal > 0 else 1.0
        origin = both.min(axis=0) if len(both) else np.zeros(3)
        self.cells = tuple(cell_keys(points, cell, origin) for points in self.points)
        self.area_cache: dict[tuple[int, tuple[int, ...]], int] = {}

    # ---------------------------------------------------------------- distances
    def distance(self, group_p, group_q) -> float | None:
        key = (tuple(sorted(group_p)), tuple(sorted(group_q)))
        if key not in self.cache:
            indices = [
                np.concatenate([self.members[side][s] for s in key[side]] or [[]]).astype(np.int64)
                for side in (0, 1)
            ]
            if len(indices[0]) == 0 or len(indices[1]) == 0:
                self.cache[key] = None
            else:
                self.cache[key] = self.distances.distance(key, indices).distance
        return self.cache[key]

    def subtree(self, side, segment) -> list[int]:
        segmentation = self.segmentations[side]
        order, stack = [], [segment]
        while stack:
            current = stack.pop()
            order.append(current)
            stack.extend(reversed(segmentation.children(current)))
        return order

    # ------------------------------------------------------------------- labels
    def labels(self, side: int) -> list[str]:
        """Every segment's label name on ``side`` (its value written out where unnamed)."""
        segmentation = self.segmentations[side]
        if segmentation.label_names is not None:
            return list(segmentation.label_names)
        return [str(int(label)) for label in segmentation.source_labels]

    def by_labels(self) -> list[SegmentMatch]:
        """Equal label names are the same part; a virtual root ("") pairs with nothing."""
        labels = [self.labels(0), self.labels(1)]
        index_q = {label: s for s, label in enumerate(labels[1]) if len(self.members[1][s])}
        index_p = {label: s for s, label in enumerate(labels[0]) if len(self.members[0][s])}
        matches = []
        for s, label in enumerate(labels[0]):
            if label in index_p and label in index_q:
                t = index_q[label]
                matches.append(SegmentMatch("matched", (s,), (t,), self.distance((s,), (t,))))
        for t, label in enumerate(labels[1]):
            if label in index_q and label not in index_p:
                anchor = self._labelled_ancestor(1, t) or (self.segmentations[0].root,)
                matches.append(SegmentMatch("growth", (), (t,), None, anchor))
        for s, label in enumerate(labels[0]):
            if label in index_p and label not in index_q:
                matches.append(SegmentMatch("decay", (s,), (), None, self._labelled_ancestor(0, s)))
        return matches

    def _labelled_ancestor(self, side: int, segment: int) -> tuple[int, ...]:
        """The other scan's segment for the nearest ancestor of ``segment`` whose label it has."""
        own = self.segmentations[side]
        names = self.labels(side)
        of_label = {label: s for s, label in enumerate(self.labels(1 - side)) if label}
        current = own.parents[segment]
        while current >= 0:
            label = names[current]
            if label in of_label:
                return (of_label[label],)
            current = own.parents[current]
        return ()

    # -------------------------------------------------------------------- shape
    def by_shape(self) -> list[SegmentMatch]:
        segmentation_p, segmentation_q = self.segmentations
        assigned = (set(), set())
        matches: list[SegmentMatch] = []
        pending = deque([([segmentation_p.root], [segmentation_q.root])])
        assigned[0].add(segmentation_p.root)
        assigned[1].add(segmentation_q.root)
        while pending:
            group_p, group_q = pending.popleft()
            distance = self._merge(group_p, group_q, assigned)
            children_p, children_q = self._children(group_p, group_q, assigned)
            if self.open_junctions and children_p and children_q:
                children_p, children_q = self._open_junctions(
                    children_p, children_q, (group_p, group_q), assigned
                )
                distance = self.distance(group_p, group_q)
            matches.append(
                SegmentMatch("matched", tuple(sorted(group_p)), tuple(sorted(group_q)), distance)
            )
            pending.extend(
                self._pair_children(children_p, children_q, group_p, group_q, assigned, matches)
            )
        return self._rescue(matches) if self.rescue_factor > 0 else matches

    def _children(self, group_p, group_q, assigned) -> tuple[list[int], list[int]]:
        """The unassigned children of both groups."""
        return tuple(
            [c for s in group for c in self._free_children(side, s, assigned)]
            for side, group in ((0, group_p), (1, group_q))
        )

    def _free_children(self, side: int, segment: int, assigned) -> list[int]:
        """The children of ``segment`` on ``side`` that no match holds yet."""
        return [c for c in self.segmentations[side].children(segment) if c not in assigned[side]]

    def _pair_children(self, children_p, children_q, group_p, group_q, assigned, matches):
        """Pair two child lists with the least total d_w; the rest grew or was lost.

        Children left over on the larger side grew (Q) or were lost (P), with
        their subtrees; returns the new matched pairs, to be walked in turn.
        """
        if not children_p and not children_q:
            return []
        costs = self._child_costs(children_p, children_q)
        rows, columns = linear_sum_assignment(costs)
        for column in sorted(set(range(len(children_q))) - set(columns.tolist())):
            for segment in self.subtree(1, children_q[column]):
                assigned[1].add(segment)
                matches.append(SegmentMatch("growth", (), (segment,), None, tuple(sorted(group_p))))
        for row in sorted(set(range(len(children_p))) - set(rows.tolist())):
            for segment in self.subtree(0, children_p[row]):
                assigned[0].add(segment)
                matches.append(SegmentMatch("decay", (segment,), (), None, tuple(sorted(group_q))))
        pairs = []
        for row, column in zip(rows, columns, strict=True):
            p, q = children_p[row], children_q[column]
            assigned[0].add(p)
            assigned[1].add(q)
            pairs.append(([p], [q]))
        return pairs

    def _child_costs(self, children_p, children_q, symmetric=False) -> np.ndarray:
        return np.array(
            [[self._child_cost(p, q, symmetric) for q in children_q] for p in children_p]
        ).reshape(len(children_p), len(children_q))

    def _open_junctions(self, children_p, children_q, groups, assigned):
        """Open children that are only the junction of their own children, where that pairs better.

        Two geometric segmentations need not cut a plant at the same
        junctions: where the leaves of P leave the stem directly, Q's may hang
        from a short piece of stem between two branch points (a junction: a
        child with two or more children). Such a child of either side is
        merged into its parent's group and its children take its place in the
        pairing when that lowers the mean cost of the children's pairing by at
        least ``MERGE_GAIN`` without pairing fewer children: the thesis' merge
        of a segment with a child, judged on the pairing of what lies below
        rather than on the parents. Repeated while a junction opens.

        Returns the two child lists after opening.
        """
        children = [list(children_p), list(children_q)]
        best, pairs = self._pairing_cost(*children)
        while True:
            candidate = None
            for side in (0, 1):
                for junction in children[side]:
                    for opened, below in self._openings(side, junction, assigned):
                        trial = [list(children[0]), list(children[1])]
                        position = trial[side].index(junction)
                        trial[side][position : position + 1] = below
                        mean, count = self._pairing_cost(*trial)
                        if count >= pairs and mean < best * (1.0 - MERGE_GAIN):
                            if candidate is None or mean < candidate[0]:
                                candidate = (mean, count, side, opened, trial)
            if candidate is None:
                return children[0], children[1]
            best, pairs, side, opened, children = candidate
            groups[side].extend(opened)
            assigned[side].update(opened)

    def _openings(self, side, junction, assigned):
        """Ways to open ``junction``: one level, or down through every junction below it.

        Yields ``(opened, below)``: the junctions that join the parent's group
        and the children that take their place.
        """
        first = self._free_children(side, junction, assigned)
        if len(first) < 2:
            return
        yield [junction], first
        opened, leaves, stack = [junction], [], list(reversed(first))
        while stack:
            segment = stack.pop()
            following = self._free_children(side, segment, assigned)
            if len(following) >= 2:
                opened.append(segment)
                stack.extend(reversed(following))
            else:
                leaves.append(segment)
        if len(opened) > 1:
            yield opened, leaves

    def _pairing_cost(self, children_p, children_q) -> tuple[float, int]:
        """Mean cost of the least-total pairing of two child lists, and its number of pairs.

        Judged with the symmetric size factor (see :meth:`_group_cost`): a
        junction's subtree that covers far more surface than its partner holds
        more than one organ, and pairing it as a whole is what opening avoids.
        """
        costs = self._child_costs(children_p, children_q, symmetric=True)
        rows, columns = linear_sum_assignment(costs)
        return float(costs[rows, columns].mean()), len(rows)

    def _child_cost(self, p: int, q: int, symmetric: bool = False) -> float:
        """d_w between two children: of their subtrees for geometric segmentations.

        Two geometric segmentations cut a growing stem at different depths (a
        new branch splits it), so a child is compared with everything above it;
        the synthetic seedling's upper stem then pairs with the upper stem, not
        with a leaf beside it (leave-one-out error of scan 1: 0.043 → 0.010
        scan → reconstruction). Labelled parts are stable and compared alone
        (with subtrees, 2 of 115 inconsistent-label pairs went wrong, else 0).
        """
        if self.merge:
            return self._group_cost(self.subtree(0, p), self.subtree(1, q), symmetric)
        return self.distance((p,), (q,)) or 0.0

    def _group_cost(self, group_p, group_q, symmetric: bool = False) -> float:
        """d_w between two groups of a geometric segmentation, raised where Q's group is smaller.

        d_w compares the groups as distributions, blind to their size: a
        grown leaf far out is "farther" from its younger self than a new
        small leaf at the stem top is. Organs grow; so the cost is d_w times
        area(P) / area(Q) where Q's group covers less surface than P's (area
        as occupied cells of one grid shared by both scans, independent of
        the scans' point densities). ``symmetric`` also raises it where Q's
        group is the larger, by area(Q) / area(P): that judges whether to open
        a junction (:meth:`_pairing_cost`). With both, tomato4d's cotyledons
        and true leaves pair across days 0 → 1, 1 → 3, 3 → 5, 0 → 3 and
        1 → 5, which d_w alone did not (closing note of the plant-structure
        issue).
        """
        distance = self.distance(group_p, group_q) or 0.0
        area_p, area_q = max(self.area(0, group_p), 1), max(self.area(1, group_q), 1)
        ratio = area_p / area_q
        return distance * max(1.0, ratio, 1.0 / ratio if symmetric else 1.0)

    def area(self, side: int, group) -> int:
        """Surface of a segment group: how many cells of the shared grid its points occupy."""
        key = (side, tuple(sorted(group)))
        if key not in self.area_cache:
            indices = [self.members[side][s] for s in key[1]]
            cells = self.cells[side][np.concatenate(indices)] if indices else np.zeros(0)
            self.area_cache[key] = len(np.unique(cells))
        return self.area_cache[key]

    def _rescue(self, matches: list[SegmentMatch]) -> list[SegmentMatch]:
        """Pair left-over decay and growth segments that are close after all.

        Where two segmentations cut a wide leaf differently, the hierarchy
        walk sets pieces aside on both sides. Left-over P and Q segments are
        assigned to each other (minimum total d_w); a pair is kept when its
        d_w is at most ``rescue_factor`` times the median d_w of the matches
        found by the walk.
        """
        matched = [m.distance for m in matches if m.kind == "matched" and m.distance is not None]
        lost = [m for m in matches if m.kind == "decay"]
        grown = [m for m in matches if m.kind == "growth"]
        if not matched or not lost or not grown:
            return matches
        limit = self.rescue_factor * float(np.median(matched))
        costs = np.array([[self.distance(d.source, g.target) for g in grown] for d in lost])
        rows, columns = linear_sum_assignment(costs)
        rescued = {(r, c) for r, c in zip(rows, columns, strict=True) if costs[r, c] <= limit}
        if not rescued:
            return matches
        used_lost = {lost[r].source for r, _ in rescued}
        used_grown = {grown[c].target for _, c in rescued}
        kept = [
            m
            for m in matches
            if not (
                (m.kind == "decay" and m.source in used_lost)
                or (m.kind == "growth" and m.target in used_grown)
            )
        ]
        for row, column in sorted(rescued):
            kept.append(
                SegmentMatch(
                    "matched", lost[row].source, grown[column].target, float(costs[row, column])
                )
            )
        return kept

    def _merge(self, group_p, group_q, assigned) -> float | None:
        """Merge children of Q's group into it while that lowers the cost; the final d_w.

        Only for geometric segmentations (``merge``); the cost is
        :meth:`_group_cost`. With ``open_junctions`` a child that is only a
        junction may also be merged together with one of its descendants (the
        junction alone is too small to lower the cost; with the piece of the
        split segment behind it, it does). A child of Q that is closer to some
        child of P's group than the merged groups are to each other is a
        child correspondence, not a piece of a split segment, and is not merged.
        """
        distance = self.distance(group_p, group_q)
        if distance is None or not self.merge:
            return distance
        children_p, _ = self._children(group_p, (), assigned)
        cost = self._group_cost(group_p, group_q)
        while True:
            best = None
            for path in self._merge_candidates(group_q, assigned):
                candidate = self._group_cost(group_p, [*group_q, *path])
                if candidate >= cost * (1.0 - MERGE_GAIN):
                    continue
                partner = min(
                    (self._group_cost((c,), path) for c in children_p),
                    default=np.inf,
                )
                if partner < candidate:
                    continue
                if best is None or candidate < best[0]:
                    best = (candidate, path)
            if best is None:
                return self.distance(group_p, group_q)
            cost, path = best
            group_q.extend(path)
            assigned[1].update(path)

    def _merge_candidates(self, group_q, assigned):
        """What may join Q's group: each unassigned child, and a junction child with a descendant.

        Yields lists of segments: ``[child]``, and where ``child`` is a
        junction (two or more unassigned children) the path from it down
        through junctions to each segment below.
        """
        for segment in list(group_q):
            for child in self._free_children(1, segment, assigned):
                yield [child]
                if not self.open_junctions:
                    continue
                stack = [[child]]
                while stack:
                    path = stack.pop()
                    following = self._free_children(1, path[-1], assigned)
                    if len(following) < 2:
                        continue
                    for descendant in following:
                        yield [*path, descendant]
                        stack.append([*path, descendant])
