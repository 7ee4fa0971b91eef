"""Hierarchical segmentation of one scan (thesis §4.3.2).

Two routes give the same result type, :class:`Segmentation`:

* :func:`hierarchy_from_labels` — a segmentation is given (a label per
  point). The root is the segment holding the lowest point along the up axis
  (or one the user names), or a *virtual*, empty root with every segment as
  its child (the Komatsuna case). The tree grows by successive
  nearest-neighbour searches: every unvisited segment with a point closer
  than ``distance`` to the segment being visited becomes its child. Segments
  that no chain of such contacts reaches are hung under the visited segment
  nearest to them, so the result is always one tree.
* :func:`segment_thin_structures` — no labels. k-nearest-neighbour graph →
  minimum spanning tree rooted at the lowest point → for every node v the
  longest path length m_v down its subtree → wherever more than one child u
  has m_u > c the edges (v, u) to those children are cut. The connected
  components are the segments; the cut edges give the hierarchy. A kNN graph
  that falls apart into several components is first joined by its shortest
  links between components (the spanning tree of the components), so one
  tree always results; how many links were added is reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import (
    breadth_first_order,
    connected_components,
    dijkstra,
    minimum_spanning_tree,
)
from scipy.spatial import cKDTree

from otmorph.arrays import checked_points
from otmorph.plants.axes import up_index
from otmorph.voxels import voxel_centroids

VIRTUAL = -1
SKELETONS = ("spanning_tree", "level_sets")
BIFURCATION_RULES = ("main_axis", "thesis")


@dataclass(frozen=True)
class Segmentation:
    """Segments of one scan and their hierarchy.

    Attributes
    ----------
    point_segments : (n,) int64
        Segment index of every point, in 0..S-1.
    parents : (S,) int64
        Parent segment of every segment; -1 for the root.
    root : int
        Index of the root segment.
    virtual_root : bool
        True when the root is an empty segment (no point belongs to it).
    source_labels : (S,) int64
        The input label each segment came from (-1 for geometric or virtual segments).
    details : dict
        Method and figures (parameters, bridged components, …) for the artifact.
    label_names : tuple of str or None
        Labelled scans: the name of every segment's input label (a part's file
        stem, or the label value written out; "" for a virtual root). Names,
        not numbers, identify parts across scans.
    """

    point_segments: np.ndarray
    parents: np.ndarray
    root: int
    virtual_root: bool
    source_labels: np.ndarray
    details: dict = field(default_factory=dict)
    label_names: tuple[str, ...] | None = None

    @property
    def count(self) -> int:
        return len(self.parents)

    def children(self, segment: int) -> list[int]:
        return [int(child) for child in np.flatnonzero(self.parents == segment)]

    def members(self, segment: int) -> np.ndarray:
        """Indices of the points of ``segment``."""
        return np.flatnonzero(self.point_segments == segment)

    def group_members(self, segments) -> np.ndarray:
        """(k,) int64: the points of ``segments``, segment by segment in the given order."""
        return np.concatenate(
            [self.members(s) for s in segments] or [np.zeros(0, dtype=np.int64)]
        ).astype(np.int64)

    def sizes(self) -> np.ndarray:
        return np.bincount(self.point_segments, minlength=self.count)

    def depth_first(self) -> list[int]:
        """Segments in depth-first order from the root, children by index."""
        order, stack = [], [self.root]
        while stack:
            segment = stack.pop()
            order.append(segment)
            stack.extend(reversed(self.children(segment)))
        return order


def median_spacing(points: np.ndarray) -> float:
    """Median distance from a point to its nearest neighbour, scan units."""
    if len(points) < 2:
        return 0.0
    distances, _ = cKDTree(points).query(points, k=2)
    return float(np.median(distances[:, 1]))


def hierarchy_from_labels(
    points: np.ndarray,
    labels: np.ndarray,
    up_axis: str = "z",
    distance: float | None = None,
    root: str | int = "lowest",
    names=None,
) -> Segmentation:
    """Build the segment hierarchy of a labelled scan.

    Parameters
    ----------
    points : (n, 3) float64
    labels : (n,) int
        Input labels; each distinct value is one segment (in increasing label order).
    up_axis : {"x", "y", "z"}
    distance : float, optional
        Contact distance between segments, scan units; default three times
        the median nearest-neighbour spacing.
    root : "lowest", "virtual", str or int
        The segment with the lowest point, an empty virtual root, or the
        segment of the given input label (by name: ``"R5"``, or ``5`` for
        label 5 of an unnamed label column).
    names : sequence of str, optional
        Name of every label value (index = label): a parts directory's file
        stems. Without it a label's name is its value written out.
    """
    points = checked_points(points, "points", minimum=2)
    labels = np.asarray(labels)
    if labels.shape != (len(points),):
        raise ValueError(f"labels: expected shape ({len(points)},), received {labels.shape}")
    values, point_segments = np.unique(labels, return_inverse=True)
    point_segments = point_segments.astype(np.int64)
    count = len(values)
    if names is None:
        segment_names = tuple(_label_name(value) for value in values.tolist())
    else:
        names = [str(name) for name in names]
        outside = [int(v) for v in values.tolist() if not 0 <= int(v) < len(names)]
        if outside:
            raise ValueError(
                f"names: expected a name for every label value, received {len(names)} names "
                f"for labels {outside}"
            )
        segment_names = tuple(names[int(value)] for value in values.tolist())
    if distance is None:
        distance = 3.0 * median_spacing(points)
    if distance < 0:
        raise ValueError(f"distance: expected ≥ 0, received {distance}")
    trees = [cKDTree(points[point_segments == segment]) for segment in range(count)]
    details = {"method": "labels", "contact_distance": float(distance), "root": str(root)}
    if root == "virtual":
        parents = np.full(count + 1, count, dtype=np.int64)
        parents[count] = -1
        segments = np.concatenate([point_segments])
        details["unreached_segments"] = 0
        return Segmentation(
            segments,
            parents,
            count,
            True,
            np.append(values.astype(np.int64), VIRTUAL),
            details,
            (*segment_names, ""),
        )
    if root == "lowest":
        root_segment = int(point_segments[np.argmin(points[:, up_index(up_axis)])])
    else:
        matches = [s for s, name in enumerate(segment_names) if name == str(root)]
        if not matches:
            raise ValueError(
                f"root: expected the name of a label of this scan, received {root!r}; "
                f"labels are {list(segment_names)}"
            )
        root_segment = int(matches[0])
    parents = np.full(count, -2, dtype=np.int64)
    parents[root_segment] = -1
    queue = [root_segment]
    unreached = 0
    while True:
        while queue:
            current = queue.pop(0)
            for other in range(count):
                if (
                    parents[other] == -2
                    and trees[current].count_neighbors(trees[other], distance, cumulative=True) > 0
                ):
                    parents[other] = current
                    queue.append(other)
        missing = np.flatnonzero(parents == -2)
        if not len(missing):
            break
        # Hang the nearest unreached segment under the visited segment closest to it.
        visited = np.flatnonzero(parents != -2)
        best = min(
            ((_gap(trees[m], trees[v]), int(m), int(v)) for m in missing for v in visited),
        )
        parents[best[1]] = best[2]
        queue.append(best[1])
        unreached += 1
    details["unreached_segments"] = unreached
    return Segmentation(
        point_segments,
        parents,
        root_segment,
        False,
        values.astype(np.int64),
        details,
        segment_names,
    )


def _label_name(value) -> str:
    """A label value written out: 5 and 5.0 are both "5"."""
    return str(int(value)) if float(value).is_integer() else str(value)


def segment_thin_structures(
    points: np.ndarray,
    up_axis: str = "z",
    k: int = 15,
    bifurcation_length: float = 0.15,
    bifurcation_unit: str = "height",
    voxel_fraction: float = 0.02,
    min_segment_fraction: float = 0.01,
    skeleton: str = "spanning_tree",
    level_width: float = 0.04,
    bifurcation_rule: str = "main_axis",
) -> Segmentation:
    """Segment an unlabelled scan of a thin-structured plant (kNN → skeleton → bifurcations).

    Parameters
    ----------
    points : (n, 3) float64
    up_axis : {"x", "y", "z"}
    k : int
        Neighbours per point in the kNN graph (thesis default 15).
    bifurcation_length : float
        The threshold c: a child subtree whose longest path exceeds it starts a branch.
    bifurcation_unit : {"height", "units"}
        c as a fraction of the plant's extent along the up axis, or in scan units.
    voxel_fraction : float
        When > 0, the graph is built on the centroids of a voxel grid whose
        cell is this fraction of the plant's height, and every point takes its
        cell's segment. The MST of a dense surface cloud is full of long side
        paths across wide leaves; at the scale of the structure it follows
        the plant's skeleton. 0 runs the thesis' method on the raw points.
    min_segment_fraction : float
        Segments holding fewer than this share of the points are merged into
        their parent (smallest first); 0 keeps every segment.
    skeleton : {"spanning_tree", "level_sets"}
        The tree the bifurcation rule runs on. ``"spanning_tree"`` is the
        thesis': the minimum spanning tree of the kNN graph, one node per
        point (or voxel). ``"level_sets"``: the kNN graph's points are cut
        into bands of geodesic distance from the lowest point, ``level_width``
        wide; every connected piece of a band is one node, hung below the
        piece through which the shortest path from the root reaches it (a
        Reeb graph). A wide leaf is one piece per band, so its tree does not
        fan out into the long parallel paths a spanning tree takes across
        the blade; two organs leaving one junction are two pieces.
    level_width : float
        Width of a geodesic band for ``skeleton="level_sets"``, as a fraction
        of the plant's height.
    bifurcation_rule : {"main_axis", "thesis"}
        What a bifurcation of the spanning tree cuts (the level-set tree
        always cuts every long child: its junction pieces are where organs
        leave one another, and two cotyledons at an apex are two organs, not
        a stem's continuation and a side organ). ``"thesis"``: every child with m_u > c
        starts a segment, so the stem ends at its first branching and each of
        its pieces between junctions is a segment of its own. ``"main_axis"``:
        the child reaching farthest (largest m_u plus its edge) continues its
        parent's segment and the other long children start segments: one
        segment per botanical axis (the stem from base to apex, each branch
        with what it carries beyond its own junctions). Which pieces a
        thesis cut makes depends on where branches leave the stem on that
        date, so they are not the same pieces on two dates; the axes are.
    """
    points = checked_points(points, "points", minimum=2)
    if k < 1:
        raise ValueError(f"k: expected ≥ 1, received {k}")
    if bifurcation_unit not in ("height", "units"):
        raise ValueError(
            f"bifurcation_unit: expected 'height' or 'units', received {bifurcation_unit!r}"
        )
    if skeleton not in SKELETONS:
        raise ValueError(f"skeleton: expected one of {SKELETONS}, received {skeleton!r}")
    if bifurcation_rule not in BIFURCATION_RULES:
        raise ValueError(
            f"bifurcation_rule: expected one of {BIFURCATION_RULES}, received {bifurcation_rule!r}"
        )
    if not bifurcation_length > 0:
        raise ValueError(f"bifurcation_length: expected > 0, received {bifurcation_length}")
    if not level_width > 0:
        raise ValueError(f"level_width: expected > 0, received {level_width}")
    if voxel_fraction < 0 or not 0 <= min_segment_fraction < 1:
        raise ValueError(
            f"voxel_fraction, min_segment_fraction: expected ≥ 0 and in [0, 1), received "
            f"{voxel_fraction} and {min_segment_fraction}"
        )
    axis = up_index(up_axis)
    height = float(np.ptp(points[:, axis]))
    threshold = bifurcation_length * height if bifurcation_unit == "height" else bifurcation_length
    cell_of_point = np.arange(len(points))
    all_points = points
    if voxel_fraction > 0 and height > 0:
        points, cell_of_point, _ = voxel_centroids(points, voxel_fraction * height)
    n = len(points)
    if n < 2:
        raise ValueError(f"voxel_fraction: {voxel_fraction} leaves {n} cell; choose a finer grid")
    graph, bridges = _connected_knn_graph(points, min(k, n - 1))
    root_point = int(np.argmin(points[:, axis]))
    if skeleton == "spanning_tree":
        tree = minimum_spanning_tree(graph)
        tree = (tree + tree.T).tocsr()
        order, predecessors = breadth_first_order(
            tree, root_point, directed=False, return_predecessors=True
        )
        parent_node = predecessors.astype(np.int64)
        parent_node[root_point] = -1
        edge_length = np.zeros(n)
        nonroot = order[1:]
        edge_length[nonroot] = np.linalg.norm(
            points[nonroot] - points[parent_node[nonroot]], axis=1
        )
        node_of_point = np.arange(n)
    else:
        order, parent_node, edge_length, node_of_point = _level_set_tree(
            graph, root_point, level_width * height if height > 0 else 1.0
        )
    root_node = int(node_of_point[root_point])
    if skeleton == "level_sets":
        bifurcation_rule = "thesis"
    node_segments, parents = _cut_at_bifurcations(
        order, parent_node, edge_length, threshold, bifurcation_rule == "main_axis"
    )
    root = int(node_segments[root_node])  # the segment of the tree's root has no parent
    point_segments = node_segments[node_of_point][cell_of_point]
    point_segments, parents, root, merged = _merge_small_segments(
        point_segments, parents, root, min_segment_fraction * len(all_points)
    )
    details = {
        "method": "thin_structures",
        "skeleton": skeleton,
        "k": int(k),
        "bifurcation_length": float(bifurcation_length),
        "bifurcation_unit": bifurcation_unit,
        "bifurcation_rule": bifurcation_rule,
        "threshold_units": float(threshold),
        "voxel_fraction": float(voxel_fraction),
        "graph_nodes": int(n),
        "tree_nodes": len(parent_node),
        "min_segment_fraction": float(min_segment_fraction),
        "merged_small_segments": int(merged),
        "bridged_components": int(bridges),
    }
    if skeleton == "level_sets":
        details["level_width"] = float(level_width)
    count = len(parents)
    return Segmentation(point_segments, parents, root, False, np.full(count, VIRTUAL), details)


def _level_set_tree(graph: csr_matrix, root: int, width: float):
    """The tree of connected pieces of geodesic bands (a Reeb graph of the distance from root).

    Returns the pieces in an order where every parent precedes its children,
    every piece's parent (-1 for the root's piece), the geodesic length of the
    edge to it, and every graph node's piece.
    """
    n = graph.shape[0]
    distance, predecessors = dijkstra(graph, directed=False, indices=root, return_predecessors=True)
    band = np.floor(distance / width).astype(np.int64)
    edges = graph.tocoo()
    inside = band[edges.row] == band[edges.col]
    same_band = coo_matrix(
        (np.ones(int(inside.sum())), (edges.row[inside], edges.col[inside])), shape=(n, n)
    )
    count, piece = connected_components(same_band, directed=False)
    # Every piece is entered at its node nearest the root; the shortest path arrives there
    # from a node of a lower band, whose piece is the parent.
    entry_distance = np.full(count, np.inf)
    np.minimum.at(entry_distance, piece, distance)
    by_distance = np.lexsort((np.arange(n), distance))
    _, first = np.unique(piece[by_distance], return_index=True)
    entry = by_distance[first]
    parent = np.full(count, -1, dtype=np.int64)
    has_parent = entry != root
    parent[has_parent] = piece[predecessors[entry[has_parent]]]
    edge_length = np.zeros(count)
    edge_length[has_parent] = entry_distance[has_parent] - entry_distance[parent[has_parent]]
    order = np.lexsort((np.arange(count), entry_distance))
    return order, parent, edge_length, piece.astype(np.int64)


def _cut_at_bifurcations(order, parent_node, edge_length, threshold, main_axis=False):
    """Apply the bifurcation rule of §4.3.2 to a rooted tree of nodes.

    For every node v the longest path m_v down its subtree; wherever more
    than one child u has m_u > c the edges (v, u) to those children are cut
    (with ``main_axis``, all but the one to the child reaching farthest, the
    lowest-numbered node among equals).

    Parameters
    ----------
    order : (n,) int
        The nodes, every parent before its children, the root first.
    parent_node : (n,) int64
        Parent of every node; -1 for the root.
    edge_length : (n,) float64
        Length of the edge from every node to its parent (scan units).
    threshold : float
        c, scan units.
    main_axis : bool
        Keep the farthest-reaching child of every bifurcation in its parent's segment.

    Returns
    -------
    node_segments : (n,) int64
        Segment of every node, numbered in ``order`` of their first node.
    parents : (S,) int64
        Parent segment of every segment; -1 for the root's.
    """
    n = len(parent_node)
    parents_list, lengths, longest_list = parent_node.tolist(), edge_length.tolist(), [0.0] * n
    for node in reversed(order.tolist()):
        parent = parents_list[node]
        if parent >= 0:
            candidate = longest_list[node] + lengths[node]
            if candidate > longest_list[parent]:
                longest_list[parent] = candidate
    longest = np.array(longest_list)
    long_child = (parent_node >= 0) & (longest > threshold)
    long_children_per_node = np.bincount(parent_node[long_child], minlength=n)
    cut = long_child & (long_children_per_node[np.maximum(parent_node, 0)] > 1)
    if main_axis:
        candidates = np.flatnonzero(cut)
        reach = longest[candidates] + edge_length[candidates]
        ranked = candidates[np.lexsort((candidates, -reach, parent_node[candidates]))]
        _, first = np.unique(parent_node[ranked], return_index=True)
        cut[ranked[first]] = False
    keep = (parent_node >= 0) & ~cut
    kept = coo_matrix(
        (np.ones(int(keep.sum())), (np.flatnonzero(keep), parent_node[keep])), shape=(n, n)
    )
    _, components = connected_components(kept, directed=False)
    # Number segments in order of their first node, root segment first: stable and readable.
    first_seen = np.full(components.max() + 1, n)
    np.minimum.at(first_seen, components[order], np.arange(n))
    renumber = np.argsort(np.argsort(first_seen))
    node_segments = renumber[components].astype(np.int64)
    parents = np.full(int(node_segments.max()) + 1, -1, dtype=np.int64)
    for child in np.flatnonzero(cut):
        parents[node_segments[child]] = node_segments[parent_node[child]]
    return node_segments, parents


def _merge_small_segments(point_segments, parents, root, minimum):
    """Merge segments under ``minimum`` points into their parents; renumber in order."""
    parents = parents.copy()
    sizes = np.bincount(point_segments, minlength=len(parents)).astype(np.int64)
    target = np.arange(len(parents))
    alive = np.ones(len(parents), dtype=bool)
    merged = 0
    while True:
        small = np.flatnonzero(alive & (sizes < minimum) & (parents >= 0))
        if not len(small):
            break
        segment = int(small[np.lexsort((small, sizes[small]))[0]])
        parent = int(parents[segment])
        sizes[parent] += sizes[segment]
        sizes[segment] = 0
        alive[segment] = False
        target[target == segment] = parent
        parents[parents == segment] = parent
        merged += 1
    kept = np.flatnonzero(alive)
    renumber = np.full(len(parents), -1)
    renumber[kept] = np.arange(len(kept))
    new_parents = np.where(parents[kept] >= 0, renumber[np.maximum(parents[kept], 0)], -1)
    return (
        renumber[target[point_segments]],
        new_parents.astype(np.int64),
        int(renumber[root]),
        merged,
    )


def _connected_knn_graph(points: np.ndarray, k: int) -> tuple[csr_matrix, int]:
    """Symmetric kNN distance graph; where it falls apart, joined by the shortest links."""
    n = len(points)
    tree = cKDTree(points)
    distances, neighbours = tree.query(points, k=k + 1)
    rows = np.repeat(np.arange(n), k)
    columns = neighbours[:, 1:].ravel()
    weights = np.maximum(distances[:, 1:].ravel(), 1e-12)  # duplicates: keep the edge
    graph = coo_matrix((weights, (rows, columns)), shape=(n, n)).tocsr()
    graph = graph.maximum(graph.T)
    count, components = connected_components(graph, directed=False)
    if count == 1:
        return graph, 0
    # Spanning tree of the components over their closest point pairs.
    members = [np.flatnonzero(components == c) for c in range(count)]
    trees = [cKDTree(points[m]) for m in members]
    links = []
    for a in range(count):
        for b in range(a + 1, count):
            small, large = (a, b) if len(members[a]) <= len(members[b]) else (b, a)
            gaps, nearest = trees[large].query(points[members[small]])
            best = int(np.argmin(gaps))
            links.append(
                (
                    float(gaps[best]),
                    int(members[small][best]),
                    int(members[large][nearest[best]]),
                    a,
                    b,
                )
            )
    component_graph = coo_matrix(
        ([max(g, 1e-12) for g, *_ in links], ([a for *_, a, _ in links], [b for *_, b in links])),
        shape=(count, count),
    )
    chosen = minimum_spanning_tree(component_graph).tocoo()
    chosen_pairs = set(zip(chosen.row.tolist(), chosen.col.tolist(), strict=True))
    extra = [(gap, i, j) for gap, i, j, a, b in links if (a, b) in chosen_pairs]
    bridge = coo_matrix(
        (
            [max(g, 1e-12) for g, _, _ in extra],
            ([i for _, i, _ in extra], [j for _, _, j in extra]),
        ),
        shape=(n, n),
    )
    bridge = bridge.tocsr()
    return graph.maximum(bridge).maximum(bridge.T), len(extra)


def _gap(first: cKDTree, second: cKDTree) -> float:
    distances, _ = second.query(first.data)
    return float(distances.min())


def segment_with_settings(
    points: np.ndarray,
    up_axis: str,
    settings: dict,
    labels: np.ndarray | None = None,
    names=None,
) -> Segmentation:
    """Segment a scan as a sequence's ``segment`` config asks.

    Unlabelled scans (``labels`` None) go through :func:`segment_thin_structures`,
    labelled ones through :func:`hierarchy_from_labels` (with ``names``).

    Parameters
    ----------
    points : (n, 3) float64
    up_axis : {"x", "y", "z"}
    settings : dict
        k, bifurcation_length, bifurcation_unit, voxel_fraction,
        min_segment_fraction, skeleton, level_width, bifurcation_rule (unlabelled);
        contact_distance, root (labelled).
    labels : (n,) int, optional
    names : sequence of str, optional
    """
    if labels is None:
        return segment_thin_structures(
            points,
            up_axis,
            k=settings["k"],
            bifurcation_length=settings["bifurcation_length"],
            bifurcation_unit=settings["bifurcation_unit"],
            voxel_fraction=settings["voxel_fraction"],
            min_segment_fraction=settings["min_segment_fraction"],
            skeleton=settings["skeleton"],
            level_width=settings["level_width"],
            bifurcation_rule=settings["bifurcation_rule"],
        )
    return hierarchy_from_labels(
        points,
        labels,
        up_axis,
        distance=settings["contact_distance"],
        root=settings["root"],
        names=names,
    )
