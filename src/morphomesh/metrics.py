"""The fidelity report: how faithful the mesh is to the pixels, and how good its triangles are.

Used by the tests, the benchmark, the napari widget and the command line. Every figure is
computed from the mesh and the mask alone, so it can be checked on any mesh.

Distances to curves are measured on points sampled every h along them; the distance to a set is
1-Lipschitz, so each reported Hausdorff distance is an upper bound, at most h above the truth.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy import ndimage as ndi
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ._accel import kernels
from ._geometry import cell_lists, cross, sample_segments
from ._validate import as_mask, check_connectivity
from .mesh import Mesh
from .morphology import inner_gradient

__all__ = [
    "FidelityReport",
    "edge_table",
    "fidelity_report",
    "hausdorff",
    "phase_boundary",
    "pixel_phase",
    "topology",
]


@dataclass
class FidelityReport:
    """Figures of merit of a mesh against its mask (see `fidelity_report`)."""

    shape: tuple
    n_points: int
    n_triangles: int
    triangles_per_pixel: float
    min_angle: dict
    radius_ratio: dict
    area: dict
    hausdorff_contour: float
    hausdorff_interpixel: float
    topology: dict
    conformity: dict
    pixel_disagreement: float
    sample_step: float
    checks: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """All the checks pass (Hausdorff, topology, conformity, pixel agreement)."""
        return all(self.checks.values())

    def to_dict(self) -> dict:
        d = asdict(self)
        d["ok"] = self.ok
        return _plain(d)

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)

    def summary(self) -> str:
        """A few lines for a terminal or a widget."""
        t = self.topology
        ph = ", ".join(
            f"phase {p}: {t['image'][p]['components']} comp/{t['image'][p]['holes']} holes "
            f"(mesh {t['mesh'][p]['components']}/{t['mesh'][p]['holes']})"
            for p in sorted(t["image"])
        )
        lines = [
            f"{self.n_triangles} triangles, {self.n_points} points "
            f"({self.triangles_per_pixel:.4f} per pixel of {self.shape[0]}x{self.shape[1]})",
            f"min angle: min {self.min_angle['min']:.1f}, p5 {self.min_angle['p5']:.1f}, "
            f"median {self.min_angle['median']:.1f} deg; under 20 deg: "
            f"{100 * self.min_angle['fraction_below_20']:.2f} %",
            f"Hausdorff: to contour pixel centres {self.hausdorff_contour:.3f} px, "
            f"to inter-pixel boundary {self.hausdorff_interpixel:.3f} px",
            f"topology {'kept' if t['match'] else 'CHANGED'}: {ph}",
            f"conformity {'exact' if self.conformity['ok'] else 'BROKEN'}; pixels in the other "
            f"phase: {100 * self.pixel_disagreement:.3f} %",
            "checks: "
            + (
                "all pass"
                if self.ok
                else "FAILED " + ", ".join(k for k, v in self.checks.items() if not v)
            ),
        ]
        return "\n".join(lines)


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None if np.isnan(x) else ("inf" if x > 0 else "-inf")
    return x


# ---------------------------------------------------------------------------------------------
# edges and adjacency
# ---------------------------------------------------------------------------------------------


def edge_table(triangles: np.ndarray, n_points: int):
    """Unique edges of a triangulation and the triangles on each side.

    Returns
    -------
    edges : (F, 2) ndarray of int64
        Sorted vertex pairs.
    tri : (F, 2) ndarray of int64
        The triangles sharing each edge (-1 where only one does).
    count : (F,) ndarray of int64
        How many triangles use each edge.
    """
    tris = np.asarray(triangles, dtype=np.int64)
    a = tris[:, [0, 1, 2]].ravel()
    b = tris[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * n_points + hi
    owner = np.repeat(np.arange(len(tris)), 3)
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    first = np.r_[True, key[1:] != key[:-1]]
    uid = np.cumsum(first) - 1
    count = np.bincount(uid)
    ukey = key[first]
    edges = np.stack([ukey // n_points, ukey % n_points], 1)
    tri = np.full((len(ukey), 2), -1, np.int64)
    tri[uid[first], 0] = owner[first]
    second = ~first
    tri[uid[second], 1] = owner[second]
    return edges, tri, count


def phase_boundary(mesh: Mesh, *, table=None) -> np.ndarray:
    """(F, 2) edges of L(X): the edges between triangles of different phases."""
    edges, tri, _ = table if table is not None else edge_table(mesh.triangles, mesh.n_points)
    both = tri[:, 1] >= 0
    differ = np.zeros(len(edges), bool)
    differ[both] = mesh.phase[tri[both, 0]] != mesh.phase[tri[both, 1]]
    return edges[differ]


# ---------------------------------------------------------------------------------------------
# Hausdorff distances
# ---------------------------------------------------------------------------------------------


def hausdorff(points_a: np.ndarray, points_b: np.ndarray, *, lipschitz: float = 0.0) -> float:
    """Hausdorff distance between two finite point sets (plus a sampling allowance)."""
    if len(points_a) == 0 and len(points_b) == 0:
        return 0.0
    if len(points_a) == 0 or len(points_b) == 0:
        return float("inf")
    da, _ = cKDTree(points_b).query(points_a, workers=-1)
    db, _ = cKDTree(points_a).query(points_b, workers=-1)
    return float(max(da.max(), db.max()) + lipschitz)


class _SegmentDistance:
    """Distance from points to a set of segments, from above and nearly always exactly.

    A KD-tree holds points every `step` along the segments, each knowing its segment. The exact
    distance to the segment of a point's nearest sample is at least the distance to the set and
    at most that plus step/2 (the true nearest point of the set lies within step/2 of a sample);
    in practice it is the exact distance.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, step: float = 0.5):
        self.a, self.b = a, b
        pts, self.owner = sample_segments(a, b, step)
        self.tree = cKDTree(pts)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        _, idx = self.tree.query(q, workers=-1)
        s = self.owner[idx]
        a, b = self.a[s], self.b[s]
        ab = b - a
        ll = np.einsum("ij,ij->i", ab, ab)
        t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
        diff = q - a - t[:, None] * ab
        return np.hypot(diff[:, 0], diff[:, 1])


def _exact_segment_distance(q, a, b):
    """Distance from each q to the segment a→b (rows paired), spelled out for the kernels."""
    abr, abc = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    qr, qc = q[:, 0] - a[:, 0], q[:, 1] - a[:, 1]
    ll = abr * abr + abc * abc
    t = np.clip((qr * abr + qc * abc) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    dr, dc = qr - t * abr, qc - t * abc
    return np.sqrt(dr * dr + dc * dc)


class _NearSegments:
    """Exact distance from points to segments closer than 1 px, by a list of segments per pixel.

    Each pixel lists the segments within 1 + √2/2 px of its centre, so a point closer than 1 px
    to a segment finds it in its own pixel's list. Points farther than 1 px from every listed
    segment (a failing mesh) get `_SegmentDistance`'s answer, an upper bound.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, shape):
        self.a, self.b = a, b
        self._slow = None
        H, W = int(shape[0]), int(shape[1])
        self.gw = W + 2
        reach = 1.0 + math.sqrt(0.5)
        lo = np.floor(np.minimum(a, b) - reach + 0.5).astype(np.int64)
        hi = np.floor(np.maximum(a, b) + reach + 0.5).astype(np.int64)
        lo = np.maximum(lo, -1)
        hi = np.minimum(hi, [H, W])
        nr, nc = hi[:, 0] - lo[:, 0] + 1, hi[:, 1] - lo[:, 1] + 1
        cnt = nr * nc
        seg = np.repeat(np.arange(len(a)), cnt)
        k = np.arange(len(seg)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        r = lo[seg, 0] + k // nc[seg]
        c = lo[seg, 1] + k % nc[seg]
        near = _exact_segment_distance(np.stack([r, c], 1).astype(np.float64), a[seg], b[seg])
        keep = near <= reach
        order, self.starts = cell_lists((r[keep] + 1) * self.gw + (c[keep] + 1), (H + 2) * self.gw)
        self.seg = seg[keep][order]

    def _cells(self, q):
        r = np.clip(np.floor(q[:, 0] + 0.5).astype(np.int64), -1, len(self.starts) // self.gw - 2)
        c = np.clip(np.floor(q[:, 1] + 0.5).astype(np.int64), -1, self.gw - 2)
        return (r + 1) * self.gw + (c + 1)

    def __call__(self, q: np.ndarray) -> np.ndarray:
        out = np.full(len(q), np.inf)
        if len(self.a) == 0 or len(q) == 0:
            return out
        K = kernels(len(q))
        if K is not None:
            K["near_segments"](q, self.a, self.b, self.starts, self.seg, self._cells(q), out)
        else:
            cell = self._cells(q)
            lo, hi = self.starts[cell], self.starts[cell + 1]
            cnt = hi - lo
            has = np.flatnonzero(cnt > 0)
            if len(has):
                c = cnt[has]
                rep = np.repeat(np.arange(len(has)), c)
                pos = np.arange(len(rep)) - np.repeat(np.cumsum(c) - c, c) + lo[has][rep]
                s = self.seg[pos]
                d = _exact_segment_distance(q[has][rep], self.a[s], self.b[s])
                out[has] = np.minimum.reduceat(d, np.r_[0, np.cumsum(c)[:-1]])
        far = out >= 1.0
        if far.any():
            if self._slow is None:
                self._slow = _SegmentDistance(self.a, self.b)
            out[far] = self._slow(q[far])
        return out


class _NearCrack:
    """Exact distance from points to the inter-pixel boundary inside the image, below 1 px.

    A unit crack edge closer than 1 px to a point is one of the 12 around it (6 horizontal,
    6 vertical), looked up in two rasters; farther points fall back to `_SegmentDistance`.
    """

    def __init__(self, mask: np.ndarray):
        self.h = np.ascontiguousarray(mask[:-1, :] != mask[1:, :])  # (i, j) | (i + 1, j)
        self.v = np.ascontiguousarray(mask[:, :-1] != mask[:, 1:])  # (i, j) | (i, j + 1)
        self.mask = mask
        self._slow = None

    def __call__(self, q: np.ndarray) -> np.ndarray:
        best = np.full(len(q), np.inf)
        K = kernels(len(q))
        if K is not None:
            K["near_crack"](q, self.h, self.v, best)
        else:
            y, x = q[:, 0], q[:, 1]
            fy, fx = np.floor(y - 0.5).astype(np.int64), np.floor(x - 0.5).astype(np.int64)
            ry, rx = np.floor(y + 0.5).astype(np.int64), np.floor(x + 0.5).astype(np.int64)
            for raster, across, along, f, r, transpose in (
                (self.h, y, x, fy, rx, False),
                (self.v, x, y, fx, ry, True),
            ):
                n0, n1 = raster.shape
                for di in (0, 1):
                    i = f + di  # the crack line across, at i + 1/2
                    for dj in (-1, 0, 1):
                        j = r + dj  # the pixel along
                        i0, i1 = (j, i) if transpose else (i, j)
                        ok = (i0 >= 0) & (i0 < n0) & (i1 >= 0) & (i1 < n1)
                        ok &= raster[np.clip(i0, 0, n0 - 1), np.clip(i1, 0, n1 - 1)]
                        d_across = across - (i + 0.5)
                        d_along = np.maximum(np.abs(along - j) - 0.5, 0.0)
                        d = np.sqrt(d_across * d_across + d_along * d_along)
                        best = np.where(ok, np.minimum(best, d), best)
        far = best >= 1.0
        if far.any():
            if self._slow is None:
                crack = _crack_segments(self.mask)
                self._slow = _SegmentDistance(crack[:, 0], crack[:, 1])
            best[far] = self._slow(q[far]) if len(self._slow.a) else np.inf
        return best


class _NearCentres:
    """Exact distance from points to a raster of pixel centres below 1 px (four lookups);
    farther points get a KD-tree answer."""

    def __init__(self, raster: np.ndarray):
        self.raster = raster
        self._slow = None

    def __call__(self, q: np.ndarray) -> np.ndarray:
        from .pslg import _near_centre_distance

        d = _near_centre_distance(q, self.raster)
        far = d >= 1.0
        if far.any():
            if self._slow is None:
                self._slow = _points_distance(np.argwhere(self.raster).astype(np.float64))
            d[far] = self._slow(q[far])
        return d


def _points_distance(points: np.ndarray):
    tree = cKDTree(points)
    return lambda q: tree.query(q, workers=-1)[0]


def _sup_along(a: np.ndarray, b: np.ndarray, dist, h: float) -> float:
    """Upper bound of the largest distance, along the segments a→b, to a set.

    `dist` gives (an upper bound of) the distance of points to the set; it is 1-Lipschitz along
    a segment, so sampling every s and adding s/2 bounds it from above. Segments are sampled
    every 1/4 px first; only those that may hold the maximum are sampled again every h.
    """
    if len(a) == 0:
        return 0.0
    coarse = max(0.25, h)
    pts, rep = sample_segments(a, b, coarse)
    starts = np.flatnonzero(np.r_[True, rep[1:] != rep[:-1]])
    per = np.maximum.reduceat(dist(pts), starts)
    bound = per + 0.5 * coarse
    cand = np.flatnonzero(bound > per.max() + 0.5 * h)
    if len(cand) and coarse > h:
        pts, rep = sample_segments(a[cand], b[cand], h)
        starts = np.flatnonzero(np.r_[True, rep[1:] != rep[:-1]])
        fine = np.maximum.reduceat(dist(pts), starts)
        bound[cand] = np.minimum(bound[cand], fine + 0.5 * h)
    return float(bound.max())


def _hausdorff_to_curve(points, a, b, h, *, to_curve=None, to_points=None) -> float:
    """Hausdorff distance (upper bound) between a point set and the segments a→b.

    `to_curve` and `to_points` may give faster distance functions to the two sets.
    """
    if len(points) == 0 and len(a) == 0:
        return 0.0
    if len(points) == 0 or len(a) == 0:
        return float("inf")
    to_curve = _SegmentDistance(a, b) if to_curve is None else to_curve
    to_points = _points_distance(points) if to_points is None else to_points
    return float(max(to_curve(points).max(), _sup_along(a, b, to_points, h)))


def _hausdorff_curves(a1, b1, a2, b2, h, *, to_1=None, to_2=None) -> float:
    """Hausdorff distance (upper bound) between two sets of segments.

    `to_1` and `to_2` may give faster distance functions to the two sets.
    """
    if len(a1) == 0 and len(a2) == 0:
        return 0.0
    if len(a1) == 0 or len(a2) == 0:
        return float("inf")
    return float(
        max(
            _sup_along(a1, b1, _SegmentDistance(a2, b2) if to_2 is None else to_2, h),
            _sup_along(a2, b2, _SegmentDistance(a1, b1) if to_1 is None else to_1, h),
        )
    )


def _crack_segments(mask: np.ndarray):
    """Unit segments of the inter-pixel boundary between X and Xᶜ (inside the image)."""
    a, b = mask[:-1, :], mask[1:, :]
    i, j = np.nonzero(a != b)
    hs = np.stack([np.c_[i + 0.5, j - 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    a, b = mask[:, :-1], mask[:, 1:]
    i, j = np.nonzero(a != b)
    vs = np.stack([np.c_[i - 0.5, j + 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    return np.concatenate([hs, vs]).reshape(-1, 2, 2)


# ---------------------------------------------------------------------------------------------
# pixel phases and topology
# ---------------------------------------------------------------------------------------------


def pixel_phase(mesh: Mesh, *, chunk: int = 4_000_000, components=None):
    """Which phases cover each pixel centre, and the mesh component there.

    Triangles are scan-converted row by row: on each pixel row a triangle covers the pixel
    centres between its two edge crossings (edges included, so a centre on a shared edge is
    covered by both triangles).

    Returns
    -------
    covered : dict of phase -> (M, N) ndarray of bool
        The pixel centre lies in (or on the boundary of) a triangle of that phase.
    component : dict of phase -> (M, N) ndarray of int64
        Component (by shared edges) of that phase's triangles at the pixel, -1 if none.
    n_components : dict of phase -> int
    """
    H, W = mesh.shape
    comp, _ = components if components is not None else _triangle_components(mesh)
    phases = [int(p) for p in np.unique(mesh.phase)]
    covered = {p: np.zeros((H, W), bool) for p in phases}
    component = {p: np.full((H, W), -1, np.int64) for p in phases}
    P = mesh.points[mesh.triangles]  # (T, 3, 2)
    rows = P[:, :, 0]
    r0 = np.clip(np.ceil(rows.min(1) - 1e-9), 0, H - 1).astype(np.int64)
    r1 = np.clip(np.floor(rows.max(1) + 1e-9), 0, H - 1).astype(np.int64)
    nr = np.maximum(r1 - r0 + 1, 0)
    cum = np.cumsum(nr)
    T = len(P)
    start = 0
    while start < T:
        base = cum[start - 1] if start else 0
        stop = max(int(np.searchsorted(cum, base + chunk // 8, side="right")), start + 1)
        cnt = nr[start:stop]
        tri = np.repeat(np.arange(start, stop), cnt)
        r = (r0[tri] + np.arange(len(tri)) - np.repeat(np.cumsum(cnt) - cnt, cnt)).astype(float)
        lo = np.full(len(tri), np.inf)
        hi = np.full(len(tri), -np.inf)
        for k in range(3):  # crossings of the row with each edge a -> b
            a, b = P[tri, k], P[tri, (k + 1) % 3]
            da, db = a[:, 0] - r, b[:, 0] - r
            crosses = (da * db <= 0) & (a[:, 0] != b[:, 0])
            t = np.where(crosses, da / np.where(crosses, da - db, 1.0), 0.0)
            c = a[:, 1] + t * (b[:, 1] - a[:, 1])
            lo = np.where(crosses, np.minimum(lo, c), lo)
            hi = np.where(crosses, np.maximum(hi, c), hi)
            flat = (da == 0) & (db == 0)  # an edge lying on the row
            lo = np.where(flat, np.minimum(lo, np.minimum(a[:, 1], b[:, 1])), lo)
            hi = np.where(flat, np.maximum(hi, np.maximum(a[:, 1], b[:, 1])), hi)
        c0 = np.clip(np.ceil(lo - 1e-9), 0, W).astype(np.int64)
        c1 = np.clip(np.floor(hi + 1e-9), -1, W - 1).astype(np.int64)
        n = np.maximum(c1 - c0 + 1, 0)
        rep = np.repeat(np.arange(len(tri)), n)
        pc = c0[rep] + np.arange(len(rep)) - np.repeat(np.cumsum(n) - n, n)
        pr = r[rep].astype(np.int64)
        t_of = tri[rep]
        ph = mesh.phase[t_of]
        for p in phases:
            sel = ph == p
            covered[p][pr[sel], pc[sel]] = True
            component[p][pr[sel], pc[sel]] = comp[t_of[sel]]
        start = stop
    n_components = {p: int(len(np.unique(comp[mesh.phase == p]))) for p in phases}
    return covered, component, n_components


def _orient(a, b, c):
    return cross(b - a, c - a)


def _triangle_components(mesh: Mesh, table=None):
    """Components of same-phase triangles joined by a shared edge."""
    _, tri, _ = table if table is not None else edge_table(mesh.triangles, mesh.n_points)
    both = tri[:, 1] >= 0
    t0, t1 = tri[both, 0], tri[both, 1]
    same = mesh.phase[t0] == mesh.phase[t1]
    T = mesh.n_triangles
    g = coo_matrix((np.ones(same.sum()), (t0[same], t1[same])), shape=(T, T))
    return connected_components(g, directed=False)[::-1]


def topology(mask, *, connectivity: int = 2) -> dict:
    """Components and holes of X and Xᶜ in the image.

    X uses `connectivity`, Xᶜ the dual one. A hole of a phase is a component of the other
    phase that does not touch the image border.
    """
    x = as_mask(mask)
    conn = check_connectivity(connectivity)
    out = {}
    labels = {}
    for p, region, c in ((1, x, conn), (0, ~x, 3 - conn)):
        lab, n = ndi.label(region, structure=ndi.generate_binary_structure(2, c))
        labels[p] = (lab, n)
    for p in (0, 1):
        lab, n = labels[p]
        olab, on = labels[1 - p]
        border = np.unique(np.r_[olab[0], olab[-1], olab[:, 0], olab[:, -1]])
        holes = on - np.count_nonzero(border > 0)
        out[p] = {"components": int(n), "holes": int(holes)}
    return out


def _mesh_topology(mesh: Mesh, comp: np.ndarray, table) -> dict:
    """Components and holes of each phase in the mesh (triangles joined by shared edges)."""
    edges, tri, count = table
    on_border = tri[:, 1] < 0
    border_tris = tri[on_border, 0]
    out = {}
    for p in (0, 1):
        mine = mesh.phase == p
        n = int(len(np.unique(comp[mine]))) if mine.any() else 0
        other = ~mine
        if other.any():
            ocomps = np.unique(comp[other])
            touching = np.unique(comp[border_tris[other[border_tris]]])
            holes = int(len(ocomps) - len(touching))
        else:
            holes = 0
        out[p] = {"components": n, "holes": holes}
    return out


# ---------------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------------


def fidelity_report(
    mesh: Mesh,
    mask,
    *,
    connectivity: int = 2,
    sample_step: float | None = None,
) -> FidelityReport:
    """Measure a mesh against its mask.

    Parameters
    ----------
    mesh : Mesh
    mask : (M, N) array_like of bool
        X, the segmentation the mesh was made from.
    connectivity : {1, 2}
        The rule the mesh follows (X 8-connected by default).
    sample_step : float, optional
        Sampling step h along curves for the Hausdorff distances (default 0.02 px; curves are
        first sampled every 1/4 px and only where the maximum may lie every h). Distances to
        curves are exact point-to-segment distances; the reported Hausdorff distances are upper
        bounds, within h/2 of the truth.

    Returns
    -------
    FidelityReport
        ``hausdorff_contour``: between the mesh's phase boundary L(X) and the centres of the
        contour pixels ∂⁻X (the article's definition; pixels of X sharing an edge with Xᶜ).
        ``hausdorff_interpixel``: between L(X) and the inter-pixel boundary. ``topology``:
        components and holes of each phase in the image and in the mesh, and whether every
        image component maps to exactly one mesh component of the same phase and back.
        ``conformity``: total area, edge manifoldness, orientation. ``pixel_disagreement``:
        fraction of pixel centres not covered by a triangle of their own phase.
    """
    x = as_mask(mask)
    conn = check_connectivity(connectivity)
    H, W = x.shape
    if tuple(mesh.shape) != (H, W):
        raise ValueError(f"mesh shape {tuple(mesh.shape)} differs from mask shape {(H, W)}")
    h = 0.02 if sample_step is None else float(sample_step)
    pts, tris = mesh.points, mesh.triangles

    # --- quality ---------------------------------------------------------------------------
    ang = mesh.angles().min(1) if len(tris) else np.zeros(1)
    min_angle = {
        "min": float(ang.min()),
        "p5": float(np.percentile(ang, 5)),
        "median": float(np.median(ang)),
        "fraction_below_20": float(np.mean(ang < 20.0)),
    }
    P = pts[tris]
    la = np.linalg.norm(P[:, 1] - P[:, 2], axis=1)
    lb = np.linalg.norm(P[:, 2] - P[:, 0], axis=1)
    lc = np.linalg.norm(P[:, 0] - P[:, 1], axis=1)
    area_t = mesh.areas()
    s = 0.5 * (la + lb + lc)
    r_in = np.abs(area_t) / np.maximum(s, 1e-300)
    r_out = la * lb * lc / np.maximum(4 * np.abs(area_t), 1e-300)
    rr = 2 * r_in / np.maximum(r_out, 1e-300)
    radius_ratio = {"min": float(rr.min()), "median": float(np.median(rr))}

    # --- areas and conformity -------------------------------------------------------------
    area = {}
    for p, npx in ((1, int(x.sum())), (0, int((~x).sum()))):
        a = float(area_t[mesh.phase == p].sum())
        area[p] = {"mesh": a, "pixels": npx, "relative_error": (a - npx) / max(npx, 1)}
    table = edge_table(tris, len(pts))
    edges, etri, count = table
    boundary = count == 1
    bp = pts[edges[boundary]]
    on_rect = (
        (np.all(np.isclose(bp[:, :, 0], -0.5), 1))
        | (np.all(np.isclose(bp[:, :, 0], H - 0.5), 1))
        | (np.all(np.isclose(bp[:, :, 1], -0.5), 1))
        | (np.all(np.isclose(bp[:, :, 1], W - 0.5), 1))
    )
    used = np.zeros(len(pts), bool)
    used[tris.ravel()] = True
    conformity = {
        "total_area": float(area_t.sum()),
        "image_area": float(H * W),
        "area_error": float(abs(area_t.sum() - H * W)),
        "inverted_or_degenerate": int(np.count_nonzero(area_t <= 0)),
        "edges_in_more_than_two_triangles": int(np.count_nonzero(count > 2)),
        "boundary_edges_off_the_rectangle": int(np.count_nonzero(~on_rect)),
        "unused_points": int(np.count_nonzero(~used)),
    }
    conformity["ok"] = bool(
        conformity["area_error"] <= 1e-6 * H * W
        and conformity["inverted_or_degenerate"] == 0
        and conformity["edges_in_more_than_two_triangles"] == 0
        and conformity["boundary_edges_off_the_rectangle"] == 0
    )

    # --- Hausdorff distances --------------------------------------------------------------
    lx = phase_boundary(mesh, table=table)
    la, lb = pts[lx[:, 0]], pts[lx[:, 1]]
    contour = inner_gradient(x, footprint="cross")
    centres = np.argwhere(contour).astype(np.float64)
    crack = _crack_segments(x)
    comp, n_comp = _triangle_components(mesh, table)
    to_mesh = _NearSegments(la, lb, (H, W))
    # the two distances and the pixel phases are independent: side by side on both cores
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=3) as pool:
        f_contour = pool.submit(
            _hausdorff_to_curve, centres, la, lb, h, to_curve=to_mesh,
            to_points=_NearCentres(contour),
        )  # fmt: skip
        f_interpixel = pool.submit(
            _hausdorff_curves, crack[:, 0], crack[:, 1], la, lb, h, to_1=_NearCrack(x),
            to_2=to_mesh,
        )  # fmt: skip
        f_phase = pool.submit(pixel_phase, mesh, components=(comp, n_comp))
        hd_contour, hd_interpixel = f_contour.result(), f_interpixel.result()
        covered, component, _ = f_phase.result()

    # --- topology and pixel agreement -----------------------------------------------------
    img_topo = topology(x, connectivity=conn)
    mesh_topo = _mesh_topology(mesh, comp, table)
    match = img_topo == mesh_topo
    disagree = np.zeros((H, W), bool)
    for p, region in ((1, x), (0, ~x)):
        cov = covered.get(p, np.zeros((H, W), bool))
        disagree |= region & ~cov
    # every image component maps to one mesh component of its phase, and back
    for p, region, c in ((1, x, conn), (0, ~x, 3 - conn)):
        lab, n = ndi.label(region, structure=ndi.generate_binary_structure(2, c))
        if n == 0:
            continue
        mc = component.get(p)
        if mc is None:
            match = False
            continue
        sel = (lab > 0) & (mc >= 0)
        key = np.unique(lab[sel].astype(np.int64) * (int(mc.max()) + 1) + mc[sel])
        pairs = np.stack([key // (int(mc.max()) + 1), key % (int(mc.max()) + 1)], 1)
        one_to_one = (
            len(pairs) == n
            and len(np.unique(pairs[:, 0])) == n
            and len(np.unique(pairs[:, 1])) == n
            and mesh_topo[p]["components"] == n
        )
        match = match and one_to_one
    topo = {"image": img_topo, "mesh": mesh_topo, "match": bool(match)}
    pixel_disagreement = float(disagree.mean())

    checks = {
        "hausdorff_contour_below_1px": hd_contour < 1.0,
        "hausdorff_interpixel_at_most_1px": hd_interpixel <= 1.0,
        "topology_kept": bool(match),
        "conforming": conformity["ok"],
        "pixel_disagreement_at_most_0.5%": pixel_disagreement <= 0.005,
    }
    return FidelityReport(
        shape=(H, W),
        n_points=int(len(pts)),
        n_triangles=int(len(tris)),
        triangles_per_pixel=len(tris) / (H * W),
        min_angle=min_angle,
        radius_ratio=radius_ratio,
        area=area,
        hausdorff_contour=hd_contour,
        hausdorff_interpixel=hd_interpixel,
        topology=topo,
        conformity=conformity,
        pixel_disagreement=pixel_disagreement,
        sample_step=float(h),
        checks=checks,
    )
