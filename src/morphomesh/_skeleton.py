"""Stage 3: skeletons of X and Xᶜ and the remarkable contour points (article §2.4).

End points of the skeleton S(X) mark the convexities (peaks) of X; end points of the exoskeleton
S(Xᶜ) mark its concavities and cusps. Each end point is carried to the contour point its branch
points at and becomes a fixed vertex of the PSLG.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage as ndi

from ._contour import ContourLoops, geodesic_loops
from ._graph import BoundaryGraph, LabelOrder
from ._kernels import kernels
from ._light import cKDTree, skeletonize
from ._morphology import _differs_within, square_erosion
from ._validate import as_mask, check_connectivity, check_positive

__all__ = [
    "CONCAVITY",
    "CONVEXITY",
    "CUSP",
    "KIND_NAMES",
    "RemarkablePoints",
    "end_points",
    "label_remarkable_points",
    "label_skeletons",
    "remarkable_points",
    "skeleton",
    "skeletons",
]

CONVEXITY, CONCAVITY, CUSP = 0, 1, 2
#: Names of the kinds, indexed by kind code (the article's Figure 4: red, green, blue).
KIND_NAMES = ("convexity", "concavity", "cusp")

_NEIGHBOURS = np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]], dtype=np.uint8)


def skeletons(mask, *, band: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """S(X) and S(Xᶜ), computed side by side (scikit-image's thinning releases the GIL).

    Parameters
    ----------
    mask : (M, N) array_like of bool
    band : float, optional
        Only thin the pixels at most this far (chessboard distance, in pixels) from the other
        phase. Thinning peels one layer per pass, so the skeleton's branches near the contour,
        and their end points, come out the same while the deep parts of a thick phase are not
        thinned at all: on a 4096² micrograph this is six times faster. The pipeline uses
        ``band = 2 × max_depth + 4``, farther than any end point that can be remarkable.

    Returns
    -------
    skel_x, skel_complement : (M, N) ndarrays of bool
    """
    from ._kernels import ContextPool

    x = as_mask(mask)
    if band is not None:
        width = check_positive(band, "band")

        def restrict(region):
            return _within_band(region, width)

    else:

        def restrict(region):
            return region

    with ContextPool(max_workers=2) as pool:
        sx, sc = pool.map(lambda region: skeleton(restrict(region)), (x, ~x))
    return sx, sc


def skeleton(mask) -> np.ndarray:
    """Thin homotopic skeleton S(X) (one pixel wide, same components as X).

    The maximal-ball skeleton of Lantuéjoul (article eq. 5) is not connected in its discrete
    form; the thinning skeleton has the same end points where they matter and is what the
    article draws (Figures 6–7).

    Parameters
    ----------
    mask : (M, N) array_like of bool

    Returns
    -------
    skel : (M, N) ndarray of bool
    """
    return _thinned(as_mask(mask))


def _thinned(x: np.ndarray) -> np.ndarray:
    """`skeleton` of a boolean array (the stages' own, checked already)."""
    if not x.any():
        return x
    return skeletonize(x)


def end_points(skel, *, labels=None) -> np.ndarray:
    """End points of a skeleton by hit-or-miss: pixels with at most one skeleton neighbour.

    The union of the hit-or-miss transforms by the eight end-point configurations (centre set,
    one of the eight neighbours set, the others clear) is the set of skeleton pixels with
    exactly one 8-neighbour; an isolated skeleton pixel (a blob thinned to a point) is an
    extremity too.

    Parameters
    ----------
    skel : (M, N) array_like of bool
    labels : (M, N) array_like of int, optional
        With the skeletons of several labels in one image: only neighbours of the same label
        count.

    Returns
    -------
    ends : (M, N) ndarray of bool
    """
    return _end_points(as_mask(skel, name="skel"), labels)


def _end_points(s: np.ndarray, labels=None) -> np.ndarray:
    """`end_points` of a boolean skeleton (the stages' own, checked already)."""
    K = kernels(s.size)
    lab = np.zeros((1, 1), np.int64) if labels is None else np.asarray(labels)
    if K is not None and lab.dtype in (np.int32, np.int64) and s.ndim == 2:  # those compiled
        out = np.zeros(s.shape, bool)
        K["end_points"](
            np.ascontiguousarray(s, bool), np.ascontiguousarray(lab), labels is not None, out
        )
        return out
    # neighbours counted at the skeleton's own pixels only (a skeleton is sparse)
    r, c = np.nonzero(s)
    p = np.pad(s, 1)
    count = np.zeros(len(r), np.int64)
    lab = None if labels is None else np.pad(np.asarray(labels), 1)
    for dr, dc in zip(*np.nonzero(_NEIGHBOURS), strict=True):
        hit = p[r + dr, c + dc]
        if lab is not None:
            hit = hit & (lab[r + dr, c + dc] == lab[r + 1, c + 1])
        count += hit
    out = np.zeros_like(s)
    end = count <= 1
    out[r[end], c[end]] = True
    return out


@dataclass(frozen=True, eq=False)
class RemarkablePoints:
    """Remarkable contour points with their kind.

    Attributes
    ----------
    position : (K, 2) ndarray of float64
        (row, col) of each point on the inter-pixel boundary (a pixel corner).
    origin : (K, 2) ndarray of int64
        The skeleton end point each was carried from.
    kind : (K,) ndarray of int8
        0 convexity (from S(X)), 1 concavity, 2 cusp (both from S(Xᶜ)); see `KIND_NAMES`.
    edge : (K,) ndarray of int64
        Index, in the contour loops (or the boundary graph), of the edge that starts at
        `position`.
    label : (K,) ndarray of int64, optional
        The label whose skeletons gave the point; `kind` is relative to it (a convexity of
        one label is a concavity of its neighbour). 1 (X) for a binary image.
    """

    position: np.ndarray
    origin: np.ndarray
    kind: np.ndarray
    edge: np.ndarray
    label: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.kind)

    @property
    def kind_names(self) -> np.ndarray:
        """(K,) kind of each point as a string."""
        return np.asarray(KIND_NAMES, dtype=object)[self.kind]


def remarkable_points(
    mask,
    *,
    connectivity: int = 2,
    max_depth: float = 4.0,
    cusp_angle: float = 60.0,
    loops: ContourLoops | None = None,
    skeleton_pair: tuple[np.ndarray, np.ndarray] | None = None,
) -> RemarkablePoints:
    """Remarkable points: skeleton end points of X and Xᶜ carried to the contour.

    Parameters
    ----------
    mask : (M, N) array_like of bool
    connectivity : {1, 2}
        Connectivity of X (as in `geodesic_loops`).
    max_depth : float
        End points farther than this from the boundary between the phases (in pixels) are
        dropped: the branch ends inside a broad round part (the centre of a disc, the middle of
        the background) and points at no feature of the contour.
    cusp_angle : float
        An exoskeleton end point whose complement wedge opens by less than this angle (in
        degrees, measured 2 × max_depth px along the contour on each side) is a cusp, otherwise
        a concavity.
    loops : ContourLoops, optional
        The loops of X, if already traced.
    skeleton_pair : tuple of two (M, N) ndarrays of bool, optional
        S(X) and S(Xᶜ), if already computed.

    Returns
    -------
    RemarkablePoints
        Sorted by contour edge; a contour point reached by several end points is kept once,
        with the kind of the first (convexities before concavities and cusps).
    """
    x = as_mask(mask)
    check_connectivity(connectivity)
    depth = _depth(max_depth, x.shape)
    cusp = check_positive(cusp_angle, "cusp_angle")
    if loops is None:
        loops = geodesic_loops(x, connectivity=connectivity)
    if skeleton_pair is None:
        skeleton_pair = skeletons(x, band=2 * depth + 4)
    iface = np.flatnonzero(~loops.border & ~_start_is_saddle(loops))
    empty = RemarkablePoints(
        position=np.zeros((0, 2)),
        origin=np.zeros((0, 2), np.int64),
        kind=np.zeros(0, np.int8),
        edge=np.zeros(0, np.int64),
    )
    if len(iface) == 0:
        return empty
    ends_x = np.argwhere(end_points(skeleton_pair[0]))
    ends_c = np.argwhere(end_points(skeleton_pair[1]))
    origin = np.concatenate([ends_x, ends_c]).astype(np.int64)
    if len(origin) == 0:
        return empty
    is_exo = np.r_[np.zeros(len(ends_x), bool), np.ones(len(ends_c), bool)]
    tip = np.concatenate(
        [
            _branch_tip(skeleton_pair[0], x, ends_x, depth),
            _branch_tip(skeleton_pair[1], ~x, ends_c, depth),
        ]
    )
    tree = cKDTree(loops.start[iface])
    dist, nearest = tree.query(tip, distance_upper_bound=depth + 0.75)
    ok = np.isfinite(dist)
    origin, is_exo, edge = origin[ok], is_exo[ok], iface[nearest[ok]]
    # one point per contour corner, convexities first
    _, first = np.unique(edge, return_index=True)
    origin, is_exo, edge = origin[first], is_exo[first], edge[first]
    kind = np.where(is_exo, CONCAVITY, CONVEXITY).astype(np.int8)
    if is_exo.any():
        angle = _opening_angle(loops, edge[is_exo], window=max(4, int(round(2 * depth))))
        kind[np.flatnonzero(is_exo)[angle < cusp]] = CUSP
    return RemarkablePoints(
        position=loops.start[edge].copy(), origin=origin, kind=kind, edge=edge.astype(np.int64)
    )


def _branch_tip(skel: np.ndarray, region, ends: np.ndarray, depth: float, *, ranks=None):
    """Follow each skeleton branch past its end point to where it leaves `region`.

    The branch direction is from the centroid of the skeleton pixels within 2 px of the end
    point to the end point; the tip is the first point along that ray outside `region` (at
    most `depth` + 1 px away), or the end point itself if the ray stays inside. With `ranks`
    (a label image) the set of each end point is its own label, and only that label's
    skeleton pixels count.
    """
    if len(ends) == 0:
        return np.zeros((0, 2))
    H, W = skel.shape
    offs = np.array([(i, j) for i in range(-2, 3) for j in range(-2, 3)])
    nb = ends[:, None, :] + offs[None, :, :]
    ok = (nb[..., 0] >= 0) & (nb[..., 0] < H) & (nb[..., 1] >= 0) & (nb[..., 1] < W)
    nbc = np.clip(nb, 0, [H - 1, W - 1])
    on = ok & skel[nbc[..., 0], nbc[..., 1]]
    if ranks is not None:
        own = ranks[ends[:, 0], ends[:, 1]]
        on &= ranks[nbc[..., 0], nbc[..., 1]] == own[:, None]
    cnt = on.sum(1)
    centroid = (nb * on[..., None]).sum(1) / np.maximum(cnt, 1)[:, None]
    u = ends - centroid
    norm = np.hypot(u[:, 0], u[:, 1])
    has_dir = norm > 1e-9
    u = np.where(has_dir[:, None], u / np.where(has_dir, norm, 1.0)[:, None], 0.0)
    steps = np.arange(0.5, depth + 1.0 + 1e-9, 0.5)
    pts = ends[:, None, :] + steps[None, :, None] * u[:, None, :]
    pi = np.rint(pts).astype(np.int64)
    inside_img = (pi[..., 0] >= 0) & (pi[..., 0] < H) & (pi[..., 1] >= 0) & (pi[..., 1] < W)
    pic = np.clip(pi, 0, [H - 1, W - 1])
    if ranks is not None:
        out = (ranks[pic[..., 0], pic[..., 1]] != own[:, None]) & inside_img
    else:
        out = ~region[pic[..., 0], pic[..., 1]] & inside_img
    first = np.argmax(out, axis=1)
    found = out.any(1) & has_dir
    tip = ends.astype(np.float64).copy()
    tip[found] = pts[found, first[found]]
    return tip


def _start_is_saddle(loops: ContourLoops) -> np.ndarray:
    """(E,) bool: the edge starts at a saddle corner (the previous edge ends there)."""
    prev = np.arange(len(loops.start)) - 1
    first = loops.offsets[:-1]
    last = loops.offsets[1:] - 1
    prev[first] = last
    return loops.saddle_end[prev] if len(prev) else np.zeros(0, bool)


def _opening_angle(loops: ContourLoops, edge: np.ndarray, window: int) -> np.ndarray:
    """Angle (degrees) of the complement's wedge at the start corner of each edge."""
    loop_len = np.diff(loops.offsets)
    loop_of = np.searchsorted(loops.offsets, edge, side="right") - 1
    base = loops.offsets[loop_of]
    n = loop_len[loop_of]
    pos = edge - base
    w = np.minimum(window, np.maximum(n // 3, 1))
    p = loops.start[edge]
    before = loops.start[base + (pos - w) % n] - p
    after = loops.start[base + (pos + w) % n] - p
    # walking with X on the left, the complement is on the right: its wedge is the angle
    # swept clockwise on screen from `after` to `before`.
    cross = after[:, 0] * before[:, 1] - after[:, 1] * before[:, 0]
    dot = (after * before).sum(1)
    ang = np.degrees(np.arctan2(cross, dot)) % 360.0
    return 360.0 - ang


# ---------------------------------------------------------------------------------------------
# labelled images
# ---------------------------------------------------------------------------------------------


def _within_band(region: np.ndarray, width: float) -> np.ndarray:
    """The part of `region` at most `width` (chessboard) from its outside; beyond the array
    counts as `region` (the image border is no boundary): a chessboard distance transform's
    ``depth <= width``, by a square erosion (slice ANDs, which release the GIL)."""
    if region.all():  # no outside: the transform finds no distance, everything is kept
        return region.copy()
    return region & ~square_erosion(region, math.floor(width), border=True)


def _band_skeleton(region: np.ndarray, width: float) -> np.ndarray:
    """Skeleton of the part of `region` at most `width` (chessboard) from its outside; beyond
    the array counts as `region` (the image border is no boundary)."""
    return _thinned(_within_band(region, width))


def _depth(max_depth, shape) -> float:
    """`max_depth`, checked, and at most the image diagonal (no end point lies deeper)."""
    return clamped_depth(check_positive(max_depth, "max_depth"), shape)


def clamped_depth(depth: float, shape) -> float:
    """A checked `max_depth`, at most the diagonal of an image of `shape`."""
    return min(depth, math.hypot(shape[0], shape[1]) + 1.0)


def label_skeletons(order: LabelOrder, *, max_depth: float = 4.0):
    """Skeleton end points of every label, near its boundary: the remarkable points.

    The end points of S(ℓ) mark the convexities of ℓ. Those of the exoskeleton S(ℓᶜ) mark its
    concavities and cusps; near ℓ's boundary, ℓᶜ is the neighbour across the interface, so a
    concavity of ℓ is a convexity of that neighbour, found by the neighbour's own skeleton.
    Where two neighbours share a concavity of ℓ they meet at a junction inside it, which is a
    fixed vertex of the PSLG anyway. So one skeleton per label suffices (with two labels this is
    exactly S(X) and S(Xᶜ)), and each label is thinned on its own bounding box
    (`scipy.ndimage.find_objects`): the work is proportional to the labels' sizes, not to their
    number times the image (thinning costs in proportion to the array it scans). Only the pixels
    within ``2 × max_depth + 4`` of another label are thinned (see `skeletons`).

    Returns
    -------
    skel, skel_complement : (M, N) ndarrays of bool
        The union over labels of S(ℓ); for two labels S(X) ∪ S(Xᶜ) both (each label's
        exoskeleton near its boundary is its neighbours' skeleton).
    found : list of (rank, ends, tips, is_exo)
        Per label: the end points (K, 2) int64, where their branches leave the set (K, 2),
        and whether each comes from the complement's skeleton.
    """
    return _label_skeletons(order, _depth(max_depth, order.ranks.shape))


def _label_skeletons(order: LabelOrder, depth: float):
    """`label_skeletons` of a checked depth (`clamped_depth`)."""
    R = order.ranks
    H, W = R.shape
    L = order.n_labels
    band = 2 * depth + 4
    if L < 2:
        return np.zeros((H, W), bool), np.zeros((H, W), bool), []
    if L == 2:
        return _two_label_skeletons(R, depth, band)
    return _each_label_skeletons(R, L, depth, band)


def _two_label_skeletons(R: np.ndarray, depth: float, band: float):
    """Two labels: the band skeletons of X and Xᶜ side by side, their end points and branch
    tips."""
    from ._kernels import ContextPool

    x = R == 1

    def phase(region):
        """The phase's band skeleton, its end points and their branch tips."""
        sk = _band_skeleton(region, band)
        e = np.argwhere(_end_points(sk))
        return sk, e, _branch_tip(sk, region, e, depth)

    with ContextPool(max_workers=2) as pool:
        (sx, ex, tx), (sc, ec, tc) = pool.map(phase, (x, ~x))
    skel = np.zeros(R.shape, bool)
    skel_c = np.zeros(R.shape, bool)
    skel |= sx | sc
    skel_c |= sx | sc
    tips = np.concatenate([tx, tc])
    ends = np.concatenate([ex, ec]).astype(np.int64)
    is_exo = np.r_[np.zeros(len(ex), bool), np.ones(len(ec), bool)]
    return skel, skel_c, [(1, ends, tips, is_exo)]


def _each_label_skeletons(R: np.ndarray, L: int, depth: float, band: float):
    """More labels: S(ℓ) lies inside ℓ, so each label is thinned on its bounding box,
    restricted to the band (the chessboard distance to another label, one transform for all
    labels); then the end points and branch tips of all labels at once (a neighbour counts if
    of the same label)."""
    from ._kernels import ContextPool

    skel = np.zeros(R.shape, bool)
    contour8 = _differs_within(R, np.ones((3, 3), bool))
    # chessboard distance < band: within ceil(band) - 1 of the contour (a square dilation)
    near = np.ones(R.shape, bool)
    if contour8.any():
        near = ~square_erosion(~contour8, math.ceil(band) - 1, border=True)
    K = kernels(R.size)
    if K is not None:
        skel = _boxed_thinned(K, R, L, near)
    else:
        slices = ndi.find_objects(R.astype(np.int64) + 1)

        def one(k):
            sl = slices[k]
            if sl is None:
                return None
            own = R[sl] == k
            region = own & near[sl]
            if not region.any():
                return None
            return sl, _thinned(np.pad(region, 1))[1:-1, 1:-1] & own

        with ContextPool(max_workers=2) as pool:
            for out in pool.map(one, range(L)):
                if out is not None:
                    skel[out[0]] |= out[1]
    ends = np.argwhere(_end_points(skel, labels=R))
    rank = R[ends[:, 0], ends[:, 1]].astype(np.int64)
    tips = _branch_tip(skel, None, ends, depth, ranks=R)
    order_k = np.argsort(rank, kind="stable")
    bounds = np.searchsorted(rank[order_k], np.arange(L + 1))
    found = []
    for k in range(L):
        sel = order_k[bounds[k] : bounds[k + 1]]
        if len(sel):
            found.append((k, ends[sel].astype(np.int64), tips[sel], np.zeros(len(sel), bool)))
    return skel, skel, found


def _boxed_thinned(K, R: np.ndarray, L: int, near: np.ndarray) -> np.ndarray:
    """The union of the thinned regions ``(R == k) & near`` of every label k, as the numpy code
    of `_each_label_skeletons` makes them: each region thinned on its own bounding box (a
    kernel finds them all in one pass; the thinning sees only the region's pixels, so a
    smaller box gives the same skeleton), the labels in a few batches shared by two threads."""
    from ._kernels import ContextPool

    box = np.empty((L, 4), np.int64)
    K["region_boxes"](R, near, L, box)
    ks = np.flatnonzero(box[:, 1] >= box[:, 0])

    def batch(labels):
        out = []
        for k in labels.tolist():
            sl = (slice(box[k, 0], box[k, 1] + 1), slice(box[k, 2], box[k, 3] + 1))
            region = (R[sl] == k) & near[sl]
            out.append((sl, _thinned(np.pad(region, 1))[1:-1, 1:-1]))
        return out

    skel = np.zeros(R.shape, bool)
    with ContextPool(max_workers=2) as pool:
        for done in pool.map(batch, np.array_split(ks, min(len(ks), 16))):
            for sl, thin in done:
                skel[sl] |= thin
    return skel


def label_remarkable_points(
    graph: BoundaryGraph,
    *,
    max_depth: float = 4.0,
    cusp_angle: float = 60.0,
    skeletons_found=None,
) -> RemarkablePoints:
    """Remarkable points of every label: skeleton end points of ℓ (convexities of ℓ) and of its
    complement (concavities and cusps of ℓ) carried to the chains of ℓ's boundary.

    Parameters
    ----------
    graph : BoundaryGraph
    max_depth : float
        End points farther than this from ℓ's boundary are dropped.
    cusp_angle : float
        A complement end point whose wedge opens by less than this (degrees) is a cusp.
    skeletons_found : tuple, optional
        The output of `label_skeletons`, if already computed.

    Returns
    -------
    RemarkablePoints
        ``kind`` is relative to ``label``, the label whose skeletons gave the point; sorted by
        edge of the graph, one point per edge (the first found: labels by rank, convexities
        first).
    """
    depth = _depth(max_depth, graph.shape)
    cusp = check_positive(cusp_angle, "cusp_angle")
    return _label_remarkable_points(graph, depth, cusp, skeletons_found)


def _label_remarkable_points(graph: BoundaryGraph, depth: float, cusp: float,
                             skeletons_found=None) -> RemarkablePoints:  # fmt: skip
    """`label_remarkable_points` of a checked depth (`clamped_depth`) and cusp angle."""
    if skeletons_found is None:
        skeletons_found = _label_skeletons(
            LabelOrder(values=graph.values, ranks=graph.ranks), depth
        )
    found = skeletons_found[2]
    E = graph.n_edges
    empty = RemarkablePoints(
        position=np.zeros((0, 2)),
        origin=np.zeros((0, 2), np.int64),
        kind=np.zeros(0, np.int8),
        edge=np.zeros(0, np.int64),
        label=np.zeros(0, np.int64),
    )
    if E == 0 or not found:
        return empty
    cand = ~graph.saddle_start
    # edges of each label's boundary (each edge is on the boundary of its two labels)
    e_idx = np.flatnonzero(cand)
    lab = np.concatenate([graph.left_rank[e_idx], graph.right_rank[e_idx]]).astype(np.int64)
    eds = np.concatenate([e_idx, e_idx])
    order = np.argsort(lab, kind="stable")
    lab, eds = lab[order], eds[order]
    bounds = np.searchsorted(lab, np.arange(len(graph.values) + 1))
    origins, edges, exo, labs = [], [], [], []
    for k, ends, tips, is_exo in found:
        mine = eds[bounds[k] : bounds[k + 1]]
        if len(mine) == 0 or len(ends) == 0:
            continue
        tree = cKDTree(graph.start[mine])
        dist, nearest = tree.query(tips, distance_upper_bound=depth + 0.75)
        ok = np.isfinite(dist)
        origins.append(ends[ok])
        edges.append(mine[nearest[ok]])
        exo.append(is_exo[ok])
        labs.append(np.full(int(ok.sum()), k, np.int64))
    if not origins:
        return empty
    origin, edge = np.concatenate(origins), np.concatenate(edges)
    is_exo, rank = np.concatenate(exo), np.concatenate(labs)
    _, first = np.unique(edge, return_index=True)
    origin, is_exo, edge, rank = origin[first], is_exo[first], edge[first], rank[first]
    kind = np.where(is_exo, CONCAVITY, CONVEXITY).astype(np.int8)
    if is_exo.any():
        ie = np.flatnonzero(is_exo)
        angle = _chain_opening_angle(graph, edge[ie], window=max(4, int(round(2 * depth))))
        on_right = graph.right_rank[edge[ie]] == rank[ie]
        angle = np.where(on_right, 360.0 - angle, angle)
        kind[ie[angle < cusp]] = CUSP
    return RemarkablePoints(
        position=graph.start[edge].copy(),
        origin=origin,
        kind=kind,
        edge=edge.astype(np.int64),
        label=np.asarray(graph.values)[rank],
    )


def _chain_opening_angle(graph: BoundaryGraph, edge: np.ndarray, window: int) -> np.ndarray:
    """Angle (degrees) of the wedge on the right of the chain at the start corner of each edge,
    measured `window` edges along the chain on each side (clamped at an open chain's ends)."""
    off = graph.chain_offsets
    k = np.searchsorted(off, edge, side="right") - 1
    base, n = off[k], off[k + 1] - off[k]
    closed = graph.chain_closed[k]
    pos = edge - base
    w = np.minimum(window, np.maximum(n // 3, 1))
    corners_b = np.where(closed, (pos - w) % n, np.maximum(pos - w, 0))
    corners_a = np.where(closed, (pos + w) % n, np.minimum(pos + w, n))
    p = graph.start[edge]

    def corner(q):  # corner q of the chain: start of edge q, or the end of the last edge
        at_end = q >= n
        e = base + np.minimum(q, n - 1)
        return np.where(at_end[:, None], graph.end[e], graph.start[e])

    before = corner(corners_b) - p
    after = corner(corners_a) - p
    cross = after[:, 0] * before[:, 1] - after[:, 1] * before[:, 0]
    dot = (after * before).sum(1)
    ang = np.degrees(np.arctan2(cross, dot)) % 360.0
    return 360.0 - ang
