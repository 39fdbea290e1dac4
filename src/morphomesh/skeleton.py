"""Stage 3: skeletons of X and Xᶜ and the remarkable contour points (article §2.4).

End points of the skeleton S(X) mark the convexities (peaks) of X; end points of the exoskeleton
S(Xᶜ) mark its concavities and cusps. Each end point is carried to the contour point its branch
points at and becomes a fixed vertex of the PSLG.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage as ndi
from scipy.spatial import cKDTree
from skimage.morphology import skeletonize

from ._validate import as_mask, check_connectivity, check_positive
from .contour import ContourLoops, geodesic_loops

__all__ = [
    "CONCAVITY",
    "CONVEXITY",
    "CUSP",
    "KIND_NAMES",
    "RemarkablePoints",
    "end_points",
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
    from concurrent.futures import ThreadPoolExecutor

    x = as_mask(mask)
    if band is not None:
        width = check_positive(band, "band")

        def restrict(region):
            depth = ndi.distance_transform_cdt(
                np.pad(region, 1, constant_values=True), metric="chessboard"
            )[1:-1, 1:-1]
            return region & (depth <= width)

    else:

        def restrict(region):
            return region

    with ThreadPoolExecutor(max_workers=2) as pool:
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
    x = as_mask(mask)
    if not x.any():
        return x
    return skeletonize(x)


def end_points(skel) -> np.ndarray:
    """End points of a skeleton by hit-or-miss: pixels with at most one skeleton neighbour.

    The union of the hit-or-miss transforms by the eight end-point configurations (centre set,
    one of the eight neighbours set, the others clear) is the set of skeleton pixels with
    exactly one 8-neighbour; an isolated skeleton pixel (a blob thinned to a point) is an
    extremity too.

    Parameters
    ----------
    skel : (M, N) array_like of bool

    Returns
    -------
    ends : (M, N) ndarray of bool
    """
    s = as_mask(skel, name="skel")
    # neighbours counted at the skeleton's own pixels only (a skeleton is sparse)
    r, c = np.nonzero(s)
    p = np.pad(s, 1)
    count = np.zeros(len(r), np.int64)
    for dr, dc in zip(*np.nonzero(_NEIGHBOURS), strict=True):
        count += p[r + dr, c + dc]
    out = np.zeros_like(s)
    end = count <= 1
    out[r[end], c[end]] = True
    return out


@dataclass(frozen=True)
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
        Index, in the contour loops, of the boundary edge that starts at `position`.
    """

    position: np.ndarray
    origin: np.ndarray
    kind: np.ndarray
    edge: np.ndarray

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
    depth = check_positive(max_depth, "max_depth")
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


def _branch_tip(skel: np.ndarray, region: np.ndarray, ends: np.ndarray, depth: float):
    """Follow each skeleton branch past its end point to where it leaves `region`.

    The branch direction is from the centroid of the skeleton pixels within 2 px of the end
    point to the end point; the tip is the first point along that ray outside `region` (at
    most `depth` + 1 px away), or the end point itself if the ray stays inside.
    """
    if len(ends) == 0:
        return np.zeros((0, 2))
    H, W = skel.shape
    offs = np.array([(i, j) for i in range(-2, 3) for j in range(-2, 3)])
    nb = ends[:, None, :] + offs[None, :, :]
    ok = (nb[..., 0] >= 0) & (nb[..., 0] < H) & (nb[..., 1] >= 0) & (nb[..., 1] < W)
    nbc = np.clip(nb, 0, [H - 1, W - 1])
    on = ok & skel[nbc[..., 0], nbc[..., 1]]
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
