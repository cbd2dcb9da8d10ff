"""Paper II-D-1, Cases 3b and 4: split a skin region at its narrowest neck by Delaunay triangulation.

The region's outline is triangulated; the path of connected triangle centroids runs along the
region, and the chord across it where the outline turns inwards most (a neck: wrist, elbow,
chin) is the separation point. Used by separation.py (Cases 3b/4 and the short-sleeve trim).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, dijkstra
from scipy.spatial import Delaunay

from woz_console.perception.mask_views import as_u8
from woz_console.perception.segmentation_config import SeparationConfig

@dataclass(frozen=True)
class SplitFailure:
    reason: str

    def __bool__(self) -> bool:
        return False


class RectCache:
    """Bounding boxes of the masks seen during one separate_regions call (id -> (mask, rect)): its
    full-frame masks are measured by several steps each, and a full-frame cv2.boundingRect is
    ~60-170 us. Made per call and passed along (rects=); its masks are not changed after they
    are made. The mask is kept with its box, so its id is not reused meanwhile."""

    def __init__(self) -> None:
        self._boxes: dict[int, tuple[np.ndarray, tuple[int, int, int, int]]] = {}

    def rect(self, mask: np.ndarray) -> tuple[int, int, int, int]:
        hit = self._boxes.get(id(mask))
        if hit is not None and hit[0] is mask:
            return hit[1]
        r = cv2.boundingRect(as_u8(mask))
        self._boxes[id(mask)] = (mask, r)
        return r

    def remember(self, mask: np.ndarray, rect: tuple[int, int, int, int]) -> None:
        self._boxes[id(mask)] = (mask, rect)


def _rect(mask: np.ndarray, rects: RectCache | None = None) -> tuple[int, int, int, int]:
    """cv2.boundingRect of a mask (x, y, w, h), remembered in rects when given."""
    return cv2.boundingRect(as_u8(mask)) if rects is None else rects.rect(mask)


def _crop(mask: np.ndarray, pad: int = 2, rects: RectCache | None = None) -> tuple[np.ndarray, int, int]:
    x, y, w, h = _rect(mask, rects)
    crop = np.zeros((h + 2 * pad, w + 2 * pad), np.uint8)
    crop[pad:pad + h, pad:pad + w] = mask[y:y + h, x:x + w]
    return crop, x - pad, y - pad


def split_delaunay(mask: np.ndarray, *, config: SeparationConfig, even: bool = False,
                   rects: RectCache | None = None) -> tuple[np.ndarray, np.ndarray] | SplitFailure:
    """Case 3(b): split two touching parts at the narrowest neck (after McColl, Zhang & Nejat 2011 [11]).

    The region's outline is sampled every contour_step_px and triangulated (Delaunay); triangles
    inside the region, joined across their shared edges, form a graph whose longest path of
    connected triangle centroids runs from one part's far end to the other's. Each shared edge
    on that path is a chord across the region; the separation point is the chord whose ends
    are the most concave points of the outline (the notches where two parts meet: a neck),
    among chords that leave both sides at least min_side_fraction of
    the area. The region is cut along that chord.

    even: two parts of the same size (a person's two lower arms touching): among the necks
    (chords scoring at least min_neck_concavity) the one dividing the area most evenly, so the
    choice between necks of about the same concavity does not follow pixel noise.
    """
    outline = _outline(mask, config, rects)
    if not outline:
        return outline
    return _split_outline(mask, outline, config, even=even, rects=rects)


@dataclass(frozen=True, eq=False)
class _Outline:
    """A region's outline for split_delaunay: the padded crop at (ox, oy), its outline points
    (every contour_step_px) and each point's concavity (radians turned inwards)."""

    crop: np.ndarray
    ox: int
    oy: int
    pts: np.ndarray
    concavity: np.ndarray

    def max_neck_concavity(self) -> float:
        """An upper bound of any chord's neck score: the two largest concavities together."""
        return two_largest_sum(self.concavity)


def two_largest_sum(values: np.ndarray) -> float:
    """The two largest values together (0 for fewer than two): a bound of a chord's neck score
    among those outline points."""
    if len(values) < 2:
        return 0.0
    two = np.partition(values, len(values) - 2)[-2:]
    return float(two[0] + two[1])


def _outline(mask: np.ndarray, config: SeparationConfig, rects: RectCache | None = None) -> _Outline | SplitFailure:
    crop, ox, oy = _crop(mask, rects=rects)
    contours, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return SplitFailure("empty region")
    contour = max(contours, key=len)[:, 0, :].astype(np.float64)
    step = max(1, config.contour_step_px)
    pts = contour[::step]
    if len(pts) < 8:
        return SplitFailure("region too small to triangulate")
    # Concavity of each outline point: how sharply the outline turns inwards there (radians,
    # 0 where straight or convex). Two parts meet at such notches, so the separation chord
    # joins concave points.
    k = max(2, config.notch_span_px // step)
    before, after = _roll_rows(pts, k), _roll_rows(pts, -k)
    va, vb = pts - before, after - pts
    turn = np.arctan2(va[:, 0] * vb[:, 1] - va[:, 1] * vb[:, 0], (va * vb).sum(axis=1))
    orient = np.sign(cv2.contourArea(pts.astype(np.float32), oriented=True)) or 1.0
    # contourArea(oriented) > 0 for clockwise in image coordinates (y down); a convex turn
    # then has a positive cross product, so concave = the opposite sign.
    depth = np.clip(-turn * orient, 0.0, None)
    return _Outline(crop, ox, oy, pts, depth)


def _roll_rows(a: np.ndarray, shift: int) -> np.ndarray:
    """np.roll(a, shift, axis=0) by one concatenation (np.roll's generic path costs ~4x as much)."""
    n = len(a)
    s = shift % n if n else 0
    return np.concatenate((a[n - s:], a[:n - s]))


def _split_outline(mask: np.ndarray, outline: _Outline, config: SeparationConfig, even: bool = False,
                   rects: RectCache | None = None, *,
                   min_side_fraction: float | None = None,
                   chord_ends: np.ndarray | None = None,
                   min_neck_concavity: float | None = None) -> tuple[np.ndarray, np.ndarray] | SplitFailure:
    """split_delaunay from the triangulation on; min_side_fraction and min_neck_concavity: the
    config's unless given.

    chord_ends: (len(outline.pts),) bool, the outline points a separation chord may join (both
    its ends among them); None = any. A neck looked for at a known place (the elbow) is then
    the best neck there, not the region's best neck, which can lie elsewhere on one frame and
    there on the next when several necks are about as concave.
    """
    side = config.min_side_fraction if min_side_fraction is None else min_side_fraction
    crop, ox, oy, pts, depth = outline.crop, outline.ox, outline.oy, outline.pts, outline.concavity
    try:
        tri = Delaunay(pts)
    except Exception as exc:  # qhull: degenerate (collinear) outline
        return SplitFailure(f"triangulation failed ({type(exc).__name__})")
    simp = tri.simplices
    p = pts[simp]
    # (the mean over each triangle's 3 corners as numpy's reduction forms it: added in order,
    # then divided by 3)
    cen = (p[:, 0] + p[:, 1] + p[:, 2]) / 3.0
    # (clipped to the crop by maximum/minimum: np.clip with list bounds costs ~0.3 ms in dtype checks)
    ci = np.round(cen).astype(int)
    np.maximum(ci, 0, out=ci)
    np.minimum(ci, np.array([crop.shape[1] - 1, crop.shape[0] - 1]), out=ci)
    areas = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                         - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    # Inside = centroid strictly inside (the outline's slivers have centroids on the boundary).
    core = cv2.erode(crop, cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3)))
    inside = (core[ci[:, 1], ci[:, 0]] > 0) & (areas > 0.5)
    if inside.sum() < 4:
        return SplitFailure("too few triangles inside the region")
    # Edges between inside triangles: neighbors[i, j] is the triangle opposite vertex j of i;
    # the shared chord is i's other two vertices.
    nb = tri.neighbors
    ii, jj = np.nonzero((nb > np.arange(len(simp))[:, None]) & inside[:, None])
    nn = nb[ii, jj]
    keep = inside[nn]
    ii, jj, nn = ii[keep], jj[keep], nn[keep]
    e0 = simp[ii, (jj + 1) % 3]
    e1 = simp[ii, (jj + 2) % 3]
    # A chord spanning a notch of the outline lies outside the region: not a link.
    fr = np.array([0.2, 0.4, 0.6, 0.8])
    q = pts[e0][:, None, :] + fr[None, :, None] * (pts[e1] - pts[e0])[:, None, :]
    qi = np.round(q).astype(int)
    ok = crop[qi[..., 1], qi[..., 0]].all(axis=1) > 0
    ii, nn, e0, e1 = ii[ok], nn[ok], e0[ok], e1[ok]  # links ii < nn, chord (e0, e1) seen from ii
    m = len(simp)
    # (one weight per link for both directions: cen[nn] - cen[ii] is the exact negation, so
    # the norms are the same float64 values)
    w = np.linalg.norm(cen[ii] - cen[nn], axis=1) + 1e-6
    walked = _forest_walks(ii, nn, w, m, inside) or _graph_walks(ii, nn, w, m, inside)
    a, path, order, parent = walked
    if len(path) < 4:
        return SplitFailure("no path through the region")
    # Area on a's side of each path chord: triangles reached from a without crossing it, by
    # subtree sums in BFS order from a (the inside triangles' links form a tree there).
    sub = _subtree_sums(order, parent, areas.tolist(), m)
    parent = np.array(parent)
    total = sub[a]
    pu, pv = np.array(path[:-1]), np.array(path[1:])
    far_side = np.where(parent[pv] == pu, sub[pv], total - sub[pu])
    frac = far_side / total
    eligible = (side <= frac) & (frac <= 1 - side)
    # Each path step's chord: the link (smaller, larger triangle) looked up among ii * m + nn.
    link_key = ii * m + nn
    link_order = np.argsort(link_key)
    at = link_order[np.searchsorted(link_key[link_order], np.minimum(pu, pv) * m + np.maximum(pu, pv))]
    c0, c1 = e0[at], e1[at]
    if chord_ends is not None:
        eligible &= chord_ends[c0] & chord_ends[c1]
    dxy = pts[c0] - pts[c1]
    width = np.sqrt(dxy[:, 0] * dxy[:, 0] + dxy[:, 1] * dxy[:, 1])  # integer outline points: exact
    # Both ends' concavity; a shorter chord wins ties (a neck is narrow). The first best
    # eligible chord with a positive score.
    score = np.where(eligible, depth[c0] + depth[c1] - 1e-3 * width, -np.inf)
    best = int(np.argmax(score))
    best_score = float(score[best])
    min_neck = config.min_neck_concavity if min_neck_concavity is None else min_neck_concavity
    if not best_score > 0.0 or best_score < min_neck:
        return SplitFailure("no neck between two parts")
    if even:
        necks = score >= min_neck
        best = int(np.argmin(np.where(necks, np.abs(frac - 0.5), np.inf)))
    e = (int(c0[best]), int(c1[best]))
    p0, p1 = pts[e[0]], pts[e[1]]
    d = (p1 - p0) / max(1e-6, np.linalg.norm(p1 - p0))
    q0, q1 = p0 - 2 * d, p1 + 2 * d
    cut = crop.copy()
    cv2.line(cut, tuple(int(round(v)) for v in q0), tuple(int(round(v)) for v in q1), 0,
             thickness=max(1, config.cut_thickness_px))
    # (the areas by bincount: connectedComponentsWithStats' bounding boxes cost ~4x the labelling)
    n_lab, lab = cv2.connectedComponents(cut, connectivity=4)
    if n_lab < 3:
        return SplitFailure("cut did not separate the region")
    areas_px = np.bincount(lab.ravel(), minlength=n_lab).astype(np.int32)  # (stats' dtype)
    big = np.argsort(areas_px[1:])[::-1][:2] + 1
    # Give the cut line and any crumbs to the nearer of the two parts.
    dist_a = cv2.distanceTransform((lab != big[0]).astype(np.uint8), cv2.DIST_L2, 3)
    dist_b = cv2.distanceTransform((lab != big[1]).astype(np.uint8), cv2.DIST_L2, 3)
    part_a = (crop > 0) & (dist_a <= dist_b)
    part_b = (crop > 0) & ~part_a
    return _paste(part_a, ox, oy, mask.shape, rects), _paste(part_b, ox, oy, mask.shape, rects)


def _graph_walks(ii: np.ndarray, nn: np.ndarray, w: np.ndarray, m: int,
                 inside: np.ndarray) -> tuple[int, list[int], list[int], list[int]]:
    """The longest path of the inside triangles' link graph (links ii - nn of length w, both
    ways): from the triangle farthest from the first inside one (a) to the one farthest from a,
    by Dijkstra; and the BFS order and parents from a. Returns (a, path a..b, order, parent;
    -9999 = none)."""
    graph = _symmetric_csr(np.concatenate([ii, nn]), np.concatenate([nn, ii]), np.concatenate([w, w]), m)
    start = int(np.nonzero(inside)[0][0])
    d0 = dijkstra(graph, indices=start)
    if 2 * int(np.isfinite(d0).sum()) <= int(inside.sum()):
        # The first inside triangle is cut off from most of the others (all its links span a
        # notch): start in the largest connected set of inside triangles instead.
        _, comp = connected_components(graph, directed=False)
        sizes = np.bincount(comp[inside])
        start = int(np.nonzero(inside & (comp == int(np.argmax(sizes))))[0][0])
        d0 = dijkstra(graph, indices=start)
    d0[~np.isfinite(d0)] = -1
    a = int(np.argmax(d0))
    da, pred = dijkstra(graph, indices=a, return_predecessors=True)
    da[~np.isfinite(da)] = -1
    b = int(np.argmax(da))
    path = [b]
    pred_l = pred.tolist()  # (Python ints: the walk indexes it once per step)
    while path[-1] != a and pred_l[path[-1]] >= 0:
        path.append(pred_l[path[-1]])
    path.reverse()
    # (directed: the graph holds both directions of every link, so the order and parents are
    # those of the undirected traversal, without scipy building the graph's transpose first)
    order, parent = breadth_first_order(graph, a, directed=True, return_predecessors=True)
    return a, path, order.tolist(), parent.tolist()


def _forest_walks(ii: np.ndarray, nn: np.ndarray, w: np.ndarray, m: int,
                  inside: np.ndarray) -> tuple[int, list[int], list[int], list[int]] | None:
    """_graph_walks' result when the links reached from the first inside triangle form a tree
    and reach more than half the inside triangles (None otherwise: _graph_walks then).

    On a tree each triangle has one path from the source, so Dijkstra's distance is the sum
    along it, d(child) = d(parent) + w(parent -> child), the same float64 additions in the same
    order as scipy's; its predecessors are the tree's parents, and scipy's breadth_first_order
    visits each node's links in CSR order (columns ascending), as the walk below does. Python
    lists: ~100 links, where scipy's validation and CSR building cost more than the walks.
    """
    adj: list[list[tuple[int, float]]] = [[] for _ in range(m)]
    for i, n, wt in zip(ii.tolist(), nn.tolist(), w.tolist()):
        adj[i].append((n, wt))
        adj[n].append((i, wt))
    for links in adj:
        if len(links) > 1:
            links.sort()  # CSR order: neighbours ascending (at most 3: a triangle's sides)
    start = int(np.argmax(inside))  # (the first inside triangle; inside has >= 4)
    walk = _tree_walk(adj, start, m)
    if walk is None or 2 * len(walk[0]) <= int(np.count_nonzero(inside)):
        return None
    order, _, dist = walk
    a = _first_farthest(order, dist)
    order, parent, dist = _tree_walk(adj, a, m)  # (the same tree: no cycle)
    b = _first_farthest(order, dist)
    path = [b]
    while path[-1] != a:
        path.append(parent[path[-1]])
    path.reverse()
    return a, path, order, parent


def _tree_walk(adj: list[list[tuple[int, float]]], src: int,
               m: int) -> tuple[list[int], list[int], list[float]] | None:
    """BFS from src over adjacency lists: (order, parent (-9999 = none), distance from src along
    the tree), or None when a link closes a cycle."""
    parent = [-9999] * m
    dist = [0.0] * m
    seen = [False] * m
    seen[src] = True
    order = [src]
    i = 0
    while i < len(order):
        p = order[i]
        i += 1
        dp, pp = dist[p], parent[p]
        for c, wt in adj[p]:
            if seen[c]:
                if c != pp:
                    return None  # reached twice: a cycle
                continue
            seen[c] = True
            parent[c] = p
            dist[c] = dp + wt
            order.append(c)
    return order, parent, dist


def _first_farthest(order: list[int], dist: list[float]) -> int:
    """np.argmax of the distances (unreached nodes below all): the lowest index at the maximum."""
    far = max(dist[n] for n in order)
    return min(n for n in order if dist[n] == far)


def _symmetric_csr(rows: np.ndarray, cols: np.ndarray, w: np.ndarray, m: int) -> csr_matrix:
    """csr_matrix((w, (rows, cols)), shape=(m, m)) for distinct (row, col) pairs, built directly
    in its canonical form (rows, then columns, sorted) without the COO round trip."""
    order = np.lexsort((cols, rows))
    indptr = np.zeros(m + 1, np.int32)
    np.cumsum(np.bincount(rows, minlength=m), out=indptr[1:])
    return csr_matrix((w[order], cols[order].astype(np.int32), indptr), shape=(m, m))


def _subtree_sums(order: list[int], parent: list[int], areas: list[float], m: int) -> np.ndarray:
    """Each BFS-tree node's area plus its descendants' (nodes not in order: 0), children before
    parents; on Python floats (the same float64 additions in the same order, ~10x faster than
    indexing numpy scalars one at a time)."""
    sub = [0.0] * m
    for node in order:
        sub[node] = areas[node]
    for node in reversed(order):
        p = parent[node]
        if p >= 0:
            sub[p] += sub[node]
    return np.array(sub)


def _paste(part: np.ndarray, ox: int, oy: int, shape: tuple[int, int], rects: RectCache | None = None) -> np.ndarray:
    """A crop (at offset ox, oy; may overhang the frame by its padding) -> full-frame mask."""
    out = np.zeros(shape, bool)
    h, w = part.shape
    y0, x0 = max(0, oy), max(0, ox)
    y1, x1 = min(shape[0], oy + h), min(shape[1], ox + w)
    inner = part[y0 - oy:y1 - oy, x0 - ox:x1 - ox]
    out[y0:y1, x0:x1] = inner
    if rects is not None:
        # its bounding box from the crop's (the same pixels, offset): no full-frame scan later
        bx, by, bw, bh = cv2.boundingRect(as_u8(np.ascontiguousarray(inner)))
        rects.remember(out, (bx + x0, by + y0, bw, bh) if bw else (0, 0, 0, 0))
    return out
