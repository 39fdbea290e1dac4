"""The fidelity report: how faithful the mesh is to the pixels, and how good its triangles are.

Used by the tests, the benchmark, the napari widget and the command line. Every figure is
computed from the mesh and the mask alone, so it can be checked on any mesh.

Distances to curves are measured on points sampled every h along them; the distance to a set is
1-Lipschitz, so each reported Hausdorff distance is an upper bound, at most h above the truth.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.sparse import coo_matrix

from ._centres import near_centre_distance
from ._geometry import ragged_ranges, sample_segments, segment_distance, triangle_pixels
from ._kernels import kernels
from ._light import cKDTree, connected_components
from ._mesh import Mesh
from ._morphology import label_contour
from ._validate import check_connectivity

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
    interfaces: dict = field(default_factory=dict)
    adjacency: dict = field(default_factory=dict)
    junctions: dict = field(default_factory=dict)
    n_labels: int = 2
    pixels_in_other_label: int = 0
    periodic: dict | None = None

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
        """A few lines for a terminal or a widget: worst values and where they occur."""
        t = self.topology
        torus = t.get("on") == "torus"  # periodic: components and Euler characteristic
        second, word = ("euler", "Euler") if torus else ("holes", "holes")
        if self.n_labels <= 4:
            ph = ", ".join(
                f"label {p}: {t['image'][p]['components']} comp/{t['image'][p][second]} {word} "
                f"(mesh {t['mesh'][p]['components']}/{t['mesh'][p][second]})"
                for p in sorted(t["image"])
            )
        else:
            bad = t.get("labels_differing", [])
            ph = f"{self.n_labels} labels" + (
                f"; differing: {', '.join(map(str, bad[:5]))}" if bad else ", each as the image"
            )
        worst = ""
        if self.interfaces:
            k_i = max(self.interfaces, key=lambda k: self.interfaces[k]["hausdorff_interpixel"])
            k_c = max(self.interfaces, key=lambda k: self.interfaces[k]["hausdorff_contour"])
            if len(self.interfaces) > 1:
                worst = f" (worst at interfaces {k_c} and {k_i} of {len(self.interfaces)})"
        lines = [
            f"{self.n_triangles} triangles, {self.n_points} points "
            f"({self.triangles_per_pixel:.4f} per pixel of {self.shape[0]}x{self.shape[1]})",
            f"min angle: min {self.min_angle['min']:.1f}, p5 {self.min_angle['p5']:.1f}, "
            f"median {self.min_angle['median']:.1f} deg; under 20 deg: "
            f"{100 * self.min_angle['fraction_below_20']:.2f} %" + _below_bound(self.min_angle),
            f"Hausdorff: to contour pixel centres {self.hausdorff_contour:.3f} px, "
            f"to inter-pixel boundary {self.hausdorff_interpixel:.3f} px{worst}",
            f"topology{' on the torus' if torus else ''} "
            f"{'kept' if t['match'] else 'CHANGED'}: {ph}",
        ]
        if self.periodic is not None:
            s = self.periodic
            lines.append(
                f"periodic: sides {'match' if s['match'] else 'DO NOT MATCH'} "
                f"({s['pairs']} side vertex pairs"
                + (
                    f"; {s['unmatched_vertices']} vertices and {s['unmatched_side_edges']} "
                    "side edges without a partner"
                    if not s["match"]
                    else ""
                )
                + ")"
            )
        if self.adjacency and self.n_labels > 2:
            a, j = self.adjacency, self.junctions
            lines.append(
                f"adjacency {'kept' if a['match'] else 'CHANGED'} ({a['image_pairs']} pairs); "
                f"junctions {j['image']} (mesh {j['mesh']}, within {j['max_distance']:.2f} px)"
            )
        lines += [
            f"conformity {'exact' if self.conformity['ok'] else 'BROKEN'}"
            + (
                f" ({self.conformity['degenerate_triangles']} degenerate triangles: smallest "
                f"angle under {DEGENERATE_ANGLE} deg or area under {DEGENERATE_AREA} px²)"
                if self.conformity.get("degenerate_triangles")
                else ""
            )
            + "; pixels in another "
            f"label: {self.pixels_in_other_label} ({100 * self.pixel_disagreement:.3f} %)",
            "checks: "
            + (
                "all pass"
                if self.ok
                else "FAILED " + ", ".join(k for k, v in self.checks.items() if not v)
            ),
        ]
        return "\n".join(lines)


def _below_bound(m: dict) -> str:
    """The summary's words on triangles under the requested bound, and why."""
    n = m.get("below_bound")
    if not n:
        return ""
    at = m.get("below_bound_at_input_angles", 0)
    why = (
        "all at angles of the input between two boundary segments (junctions, sharp corners)"
        if at == n
        else f"{at} at angles of the input between two boundary segments, {n - at} elsewhere "
        "(the quality bound is not guaranteed next to small input angles)"
    )
    return f"; {n} under the requested {m['bound']:g} deg: {why}"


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


def edge_table(triangles: np.ndarray, n_points: int, *, directions: bool = False):
    """Unique edges of a triangulation and the triangles on each side.

    With ``directions=True`` a fourth array is returned: how many triangles run along each
    edge from its lower to its higher vertex (1 for an interior edge of a consistently
    oriented mesh).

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
    K = kernels(3 * len(tris))
    if K is not None and len(tris) and 0 <= tris.min() and tris.max() < n_points:
        # the same tables: a counting sort by the lower vertex, one pass over the sorted edges
        tris = np.ascontiguousarray(tris)
        m = 3 * len(tris)
        order = np.empty(m, np.int64)
        K["edge_order"](tris, int(n_points), order)
        edges, tri = np.empty((m, 2), np.int64), np.empty((m, 2), np.int64)
        count, forward = np.empty(m, np.int64), np.empty(m, np.int64)
        F = K["edge_groups"](tris, order, edges, tri, count, forward)
        edges, tri, count, forward = (x[:F].copy() for x in (edges, tri, count, forward))
        return (edges, tri, count, forward) if directions else (edges, tri, count)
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
    if directions:
        forward = np.bincount(uid, weights=(a < b)[order], minlength=len(ukey)).astype(np.int64)
        return edges, tri, count, forward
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
        return segment_distance(q, self.a[s], self.b[s])


#: Largest image (pixels, padded by one) for which `_NearSegments` looks its points' pixels up
#: in a table of slots (4 bytes per pixel) rather than by a sorted search.
MAX_SLOT_TABLE = 1 << 25


class _NearSegments:
    """Exact distance from points to segments closer than 1 px, by a list of segments per pixel.

    Each pixel lists the segments within 1 + √2/2 px of its centre, so a point closer than 1 px
    to a segment finds it in its own pixel's list. Points farther than 1 px from every listed
    segment (a failing mesh) get `_SegmentDistance`'s answer, an upper bound.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, shape):
        self.a, self.b = a, b
        self._slow = self._slot = None
        H, W = int(shape[0]), int(shape[1])
        self.gw = W + 2
        reach = 1.0 + math.sqrt(0.5)
        lo = np.floor(np.minimum(a, b) - reach + 0.5).astype(np.int64)
        hi = np.floor(np.maximum(a, b) + reach + 0.5).astype(np.int64)
        lo = np.maximum(lo, -1)
        hi = np.minimum(hi, [H, W])
        nr, nc = hi[:, 0] - lo[:, 0] + 1, hi[:, 1] - lo[:, 1] + 1
        cnt = nr * nc
        self.H = H
        # (cell, segment) pairs within reach, built in chunks of segments (bounded memory);
        # the cells listed compactly: only those near a segment, found by a sorted search
        keys, segs = [], []
        ends = np.cumsum(cnt)
        s0 = 0
        K = kernels(int(ends[-1]) if len(ends) else 0)
        if K is not None:  # the same pairs in the same order, without the temporaries
            a64, b64 = np.ascontiguousarray(a, np.float64), np.ascontiguousarray(b, np.float64)
            lo = np.ascontiguousarray(lo)
            args = (a64, b64, lo, nr, nc, self.gw, reach)
            n = K["near_lists"](*args, np.zeros(0, np.int64), np.zeros(0, np.int64))
            keys, segs = [np.empty(n, np.int64)], [np.empty(n, np.int64)]
            K["near_lists"](*args, keys[0], segs[0])
            s0 = len(a)
            n_cells = (H + 2) * self.gw
            if n_cells <= MAX_SLOT_TABLE:  # grouped by a counting sort, the slot table with it
                self._slot = np.empty(n_cells, np.int32)
                cells, starts = np.empty(n, np.int64), np.empty(n + 2, np.int64)
                self.seg = np.empty(n, np.int64)
                n_listed = K["group_cells"](
                    keys[0], segs[0], n_cells, self._slot, cells, starts, self.seg
                )
                self.cells = cells[:n_listed].copy()
                self.starts = np.r_[starts[: n_listed + 1], starts[n_listed]]
                return
        while s0 < len(a):
            s1 = max(int(np.searchsorted(ends, (ends[s0 - 1] if s0 else 0) + (1 << 22))), s0 + 1)
            sl = np.arange(s0, s1)
            own, k = ragged_ranges(cnt[sl])
            seg = sl[own]
            r = lo[seg, 0] + k // nc[seg]
            c = lo[seg, 1] + k % nc[seg]
            near = segment_distance(np.stack([r, c], 1).astype(np.float64), a[seg], b[seg])
            keep = near <= reach
            keys.append((r[keep] + 1) * self.gw + (c[keep] + 1))
            segs.append(seg[keep])
            s0 = s1
        key = np.concatenate(keys) if keys else np.zeros(0, np.int64)
        seg = np.concatenate(segs) if segs else np.zeros(0, np.int64)
        order = np.argsort(key, kind="stable")
        key, self.seg = key[order], seg[order]
        first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]]) if len(key) else key[:0]
        self.cells = key[first]  # `np.unique(key, return_index=True)` of the sorted keys
        # starts over the listed cells, plus one empty slot for every cell not listed
        self.starts = np.r_[first, len(key), len(key)].astype(np.int64)

    def _cells(self, q):
        """The slot of each point's pixel among the listed cells (the empty slot if none)."""
        r = np.clip(np.floor(q[:, 0] + 0.5).astype(np.int64), -1, self.H)
        c = np.clip(np.floor(q[:, 1] + 0.5).astype(np.int64), -1, self.gw - 2)
        cell = (r + 1) * self.gw + (c + 1)
        n = len(self.cells)
        n_cells = (self.H + 2) * self.gw
        if len(q) >= 4096 and n_cells <= MAX_SLOT_TABLE:  # many points: a table, made once
            if self._slot is None:
                self._slot = np.full(n_cells, n, np.int32 if n < 2**31 else np.int64)
                self._slot[self.cells] = np.arange(n)
            return self._slot[cell].astype(np.int64)
        slot = np.minimum(np.searchsorted(self.cells, cell), max(n - 1, 0))
        hit = self.cells[slot] == cell if n else np.zeros(len(q), bool)
        return np.where(hit, slot, n)

    def listed(self, q: np.ndarray, out: np.ndarray, keep=None) -> None:
        """Fill `out` with the exact distance to the segments listed at each point's pixel
        (those with ``keep(segment, point)`` only, if given), inf where none is listed."""
        cell = self._cells(q)
        lo, hi = self.starts[cell], self.starts[cell + 1]
        cnt = hi - lo
        has = np.flatnonzero(cnt > 0)
        if len(has):
            c = cnt[has]
            rep = np.repeat(np.arange(len(has)), c)
            pos = np.arange(len(rep)) - np.repeat(np.cumsum(c) - c, c) + lo[has][rep]
            s = self.seg[pos]
            d = segment_distance(q[has][rep], self.a[s], self.b[s])
            if keep is not None:
                d = np.where(keep(s, has[rep]), d, np.inf)
            out[has] = np.minimum.reduceat(d, np.r_[0, np.cumsum(c)[:-1]])

    def __call__(self, q: np.ndarray) -> np.ndarray:
        out = np.full(len(q), np.inf)
        if len(self.a) == 0 or len(q) == 0:
            return out
        K = kernels(len(q))
        if K is not None:
            K["near_segments"](q, self.a, self.b, self.starts, self.seg, self._cells(q), out)
        else:
            self.listed(q, out)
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
                if raster.size == 0:  # a one-row (or one-column) image has no such crack
                    continue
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
    """Exact distance from points to the contour pixel centres of label `own` along `other`
    below 1 px (four lookups, a compiled kernel with numba); farther points get a KD-tree
    answer on `raster`, those centres."""

    def __init__(self, raster, ranks: np.ndarray, own: int, other: int):
        self.raster = raster  # or a function returning it, called if a point is far
        self.ranks, self.own, self.other = ranks, own, other
        self._slow = None

    def __call__(self, q: np.ndarray) -> np.ndarray:
        return self.beyond(q, near_centre_distance(q, self.ranks, self.own, self.other))

    def beyond(self, q: np.ndarray, d: np.ndarray) -> np.ndarray:
        """`d`, the distances capped at 1, with the KD-tree's where they are not below 1."""
        far = d >= 1.0
        if far.any():
            if self._slow is None:
                raster = self.raster() if callable(self.raster) else self.raster
                self._slow = _points_distance(np.argwhere(raster).astype(np.float64))
            d[far] = self._slow(q[far])
        return d


def _two_centres(q: np.ndarray, R: np.ndarray, near_x: _NearCentres, near_c: _NearCentres):
    """``np.maximum(near_x(q), near_c(q))``: the distance to the farther of the two labels'
    contour centres (labels 1 and 0), both found in one pass by the kernel."""
    K = kernels(len(q))
    if K is None:
        return np.maximum(near_x(q), near_c(q))
    dx, dc = np.empty(len(q)), np.empty(len(q))
    K["near_two_centres"](np.ascontiguousarray(q, np.float64), R, 1, 0, dx, dc)
    return np.maximum(near_x.beyond(q, dx), near_c.beyond(q, dc))


def _points_distance(points: np.ndarray):
    tree = cKDTree(points)
    return lambda q: tree.query(q, workers=-1)[0]


def _segment_bounds(a, b, dist, h: float, *, cap: float = np.inf, floor: float = 0.0):
    """Per segment a→b, an upper bound of the largest distance along it to a set.

    `dist(points, segment)` gives (an upper bound of) the distance of points on the given
    segments to the set; it is 1-Lipschitz along a segment, so the largest of samples every s
    plus s/2 bounds it from above. Segments are sampled every 1/2 px, then again ever more
    finely (down to h) only where the bound still exceeds the largest distance found so far
    (capped at `cap`) by more than h/2, and is above `floor`: the overall largest bound is then
    within h/2 of a true distance.
    """
    n = len(a)
    bound = np.full(n, np.inf)
    if n == 0:
        return bound
    step = max(0.5, h)
    cand = np.arange(n)
    lower = -np.inf
    while True:
        pts, rep = sample_segments(a[cand], b[cand], step)
        starts = np.flatnonzero(np.r_[True, rep[1:] != rep[:-1]])
        per = np.maximum.reduceat(dist(pts, cand[rep]), starts)
        lower = max(lower, float(per.max()))
        bound[cand] = np.minimum(bound[cand], per + 0.5 * step)
        if step <= h:
            return bound
        cand = np.flatnonzero(bound > min(lower, cap) + 0.5 * h)
        cand = cand[bound[cand] > floor]
        if len(cand) == 0:
            return bound
        step = max(h, 0.4 * step)


def _sup_along(a: np.ndarray, b: np.ndarray, dist, h: float) -> float:
    """Upper bound of the largest distance, along the segments a→b, to a set (within h/2)."""
    if len(a) == 0:
        return 0.0
    return float(_segment_bounds(a, b, lambda q, _: dist(q), h).max())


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
# interfaces between pairs of labels: distances restricted to one pair
# ---------------------------------------------------------------------------------------------


class _PairPoints:
    """Distance from points to the points of the same pair (a KD-tree in 3D: the pair id, far
    apart, is the third coordinate, so a nearest neighbour is always of the query's pair)."""

    _SEP = 1e7

    def __init__(self, points: np.ndarray, pair: np.ndarray):
        self.tree = cKDTree(np.c_[points, pair * self._SEP]) if len(points) else None

    def __call__(self, q: np.ndarray, pair: np.ndarray) -> np.ndarray:
        if self.tree is None:
            return np.full(len(q), np.inf)
        d, _ = self.tree.query(np.c_[q, pair * self._SEP], workers=-1)
        return np.where(d >= 0.5 * self._SEP, np.inf, d)


class _PairSegments:
    """Exact distance from points to the segments of their own pair, below 1 px by per-pixel
    lists (as `_NearSegments`), farther ones from samples every 1/2 px (an upper bound)."""

    def __init__(self, a, b, pair, shape):
        self.a, self.b, self.pair = a, b, pair
        self.near = _NearSegments(a, b, shape)
        self._slow = None

    def __call__(self, q: np.ndarray, qpair: np.ndarray) -> np.ndarray:
        out = np.full(len(q), np.inf)
        if len(self.a) == 0 or len(q) == 0:
            return out
        nz = self.near
        K = kernels(len(q))
        if K is not None:
            K["near_pair_segments"](
                q, np.ascontiguousarray(qpair, np.int64), self.a, self.b,
                np.ascontiguousarray(self.pair, np.int64), nz.starts, nz.seg, nz._cells(q), out,
            )  # fmt: skip
        else:
            nz.listed(q, out, keep=lambda s, i: self.pair[s] == qpair[i])
        far = out >= 1.0
        if far.any():
            if self._slow is None:
                pts, owner = sample_segments(self.a, self.b, 0.5)
                self._slow = _PairPoints(pts, self.pair[owner])
            # the nearest sample is within 1/4 px of the nearest point: an upper bound
            out[far] = self._slow(q[far], qpair[far]) + 0.25
        return out


def _per_segment_sup(a, b, dist, h) -> np.ndarray:
    """Per segment a→b, an upper bound of the largest distance along it (`dist(points, seg)`),
    refined where it may exceed 1 px or the largest found (see `_segment_bounds`)."""
    if len(a) == 0:
        return np.zeros(0)
    return _segment_bounds(a, b, dist, h, cap=1.0, floor=0.5)


def _crack_pairs(R: np.ndarray):
    """Unit crack segments between two labels, their pair id (lo * L + hi of the ranks) and
    the two pixels."""
    L = int(R.max()) + 1
    i, j = np.nonzero(R[:-1, :] != R[1:, :])
    hs = np.stack([np.c_[i + 0.5, j - 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    hp = np.stack([np.c_[i, j], np.c_[i + 1, j]], 1)
    i, j = np.nonzero(R[:, :-1] != R[:, 1:])
    vs = np.stack([np.c_[i - 0.5, j + 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    vp = np.stack([np.c_[i, j], np.c_[i, j + 1]], 1)
    seg = np.concatenate([hs, vs]).reshape(-1, 2, 2).astype(np.float64)
    pix = np.concatenate([hp, vp]).reshape(-1, 2, 2)
    ra = R[pix[:, 0, 0], pix[:, 0, 1]].astype(np.int64)
    rb = R[pix[:, 1, 0], pix[:, 1, 1]].astype(np.int64)
    pair = np.minimum(ra, rb) * L + np.maximum(ra, rb)
    return seg, pair, pix


# ---------------------------------------------------------------------------------------------
# pixel coverage, topology, adjacency and junctions
# ---------------------------------------------------------------------------------------------


def _sweep_pixel_ranks(mesh: Mesh, rank_of_tri, comp, table, R):
    """Label rank and mesh component under every pixel centre, by sweeping each pixel row
    across the interfaces only; None when the mesh is not a partition of its rectangle.

    In a conforming mesh (every interior edge shared by two triangles in opposite directions,
    positive areas, the boundary on the rectangle) the label along a row changes only where the
    row crosses an edge between two labels, and starts with the triangle on the left side. A
    crossing counts half-open (lowest end included), so a row through a vertex meets each of
    its edges at most once; crossings at one point are taken in the order of their columns just
    below the row. Centres lying on an interface (within 1e-9 px) are in both labels.

    Returns (own, component, alternatives): whether each centre lies in its label in `R` (the
    image's ranks), the mesh component there (-1 where not), and the (row, col, rank,
    component) of the other side at centres on an interface.
    """
    H, W = mesh.shape
    pts, tris = mesh.points, mesh.triangles
    edges, etri, count = table
    both = etri[:, 1] >= 0
    r0 = rank_of_tri[etri[:, 0]]
    r1 = np.where(both, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
    inter = both & (r0 != r1)
    bnd = count == 1
    left = bnd & np.isclose(pts[edges[:, 0], 1], -0.5) & np.isclose(pts[edges[:, 1], 1], -0.5)
    sel = np.flatnonzero(inter | left)
    a, b = pts[edges[sel, 0]], pts[edges[sel, 1]]
    t0, t1 = etri[sel, 0], etri[sel, 1]
    # which of the two triangles lies on the +column side of each edge
    third = tris[t0].sum(1) - edges[sel, 0] - edges[sel, 1]
    d = b - a
    s0 = d[:, 0] * (pts[third, 1] - a[:, 1]) - d[:, 1] * (pts[third, 0] - a[:, 0])
    t0_right = (s0 > 0) == (d[:, 0] > 0)
    right = np.where(t0_right | (t1 < 0), t0, t1)
    # rows crossed, half-open: min(y) <= r < max(y)
    ylo, yhi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    rlo = np.maximum(np.ceil(ylo), 0).astype(np.int64)
    rhi = np.minimum(np.ceil(yhi) - 1, H - 1).astype(np.int64)
    n = np.where(d[:, 0] != 0, np.maximum(rhi - rlo + 1, 0), 0)
    e, k = ragged_ranges(n)
    r = rlo[e] + k
    slope = d[e, 1] / d[e, 0]
    x = a[e, 1] + (r - a[e, 0]) * slope
    order = np.lexsort((slope, x, r))
    e, r, x = e[order], r[order], x[order]
    if not np.array_equal(np.bincount(r[left[sel][e]], minlength=H), np.ones(H, np.int64)):
        return None  # a row not entered exactly once from the left side: not a partition
    ranks = rank_of_tri[right[e]]
    comps = comp[right[e]]
    first = np.r_[True, r[1:] != r[:-1]]
    c_first = np.clip(np.floor(x + 1e-9).astype(np.int64) + 1, 0, W)
    dr = np.diff(np.r_[0, ranks])
    dc = np.diff(np.r_[0, comps])
    dr[first], dc[first] = ranks[first], comps[first]
    # the label changes placed at their columns and summed along each row, in bands of rows
    # so that the temporaries stay small (the outputs are int32: ranks and components fit)
    # only whether each centre is in its own label, and the component there, are kept
    own_px = np.empty((H, W), bool)
    compo = np.empty((H, W), np.int32)
    K = kernels(H * W)
    if K is not None:  # one pass over the pixels: the same values, no temporaries
        K["sweep_rows"](
            r, c_first, ranks.astype(np.int64), comps.astype(np.int64),
            np.ascontiguousarray(R), own_px, compo,
        )  # fmt: skip
    band = max(1, (1 << 22) // (W + 1))
    bounds = np.searchsorted(r, np.arange(0, H + band, band))
    for k, r0 in enumerate(range(0, H if K is None else 0, band)):
        r1 = min(r0 + band, H)
        i, j = bounds[k], bounds[k + 1]
        flat = (r[i:j] - r0) * (W + 1) + c_first[i:j]
        n = (r1 - r0) * (W + 1)
        got = []
        for delta in (dr, dc):
            row = np.bincount(flat, weights=delta[i:j], minlength=n).reshape(r1 - r0, W + 1)
            got.append(np.cumsum(row, 1)[:, :W])
        own = got[0] == R[r0:r1]
        own_px[r0:r1] = own
        compo[r0:r1] = np.where(own, got[1], -1)
    # centres on an interface: on a crossing, or on an interface edge lying on the row
    xr = np.rint(x)
    on = (np.abs(x - xr) <= 1e-9) & (xr >= 0) & (xr < W) & ~left[sel][e]
    alt = [np.stack([r[on], xr[on].astype(np.int64), ranks[on], comps[on]], 1)]
    flat_e = inter & (pts[edges[:, 0], 0] == pts[edges[:, 1], 0])
    if flat_e.any():
        fe = np.flatnonzero(flat_e)
        y = pts[edges[fe, 0], 0]
        on_row = (np.abs(y - np.rint(y)) <= 1e-9) & (np.rint(y) >= 0) & (np.rint(y) < H)
        fe, y = fe[on_row], np.rint(y[on_row]).astype(np.int64)
        xa, xb = pts[edges[fe, 0], 1], pts[edges[fe, 1], 1]
        c0 = np.clip(np.ceil(np.minimum(xa, xb) - 1e-9), 0, W).astype(np.int64)
        c1 = np.clip(np.floor(np.maximum(xa, xb) + 1e-9), -1, W - 1).astype(np.int64)
        f, k = ragged_ranges(np.maximum(c1 - c0 + 1, 0))
        for t in (etri[fe, 0], etri[fe, 1]):
            alt.append(np.stack([y[f], c0[f] + k, rank_of_tri[t[f]], comp[t[f]]], 1))
    return own_px, compo, np.concatenate(alt)


def pixel_phase(mesh: Mesh, labels=None, *, chunk: int = 4_000_000, components=None):
    """Which triangles cover each pixel centre.

    Triangles are scan-converted row by row: on each pixel row a triangle covers the pixel
    centres between its two edge crossings (edges included, so a centre on a shared edge is
    covered by both triangles).

    Parameters
    ----------
    mesh : Mesh
    labels : (M, N) array_like of int, optional
        The label image; without it, a binary image is assumed from the mesh's phases 0/1.

    Returns
    -------
    own : (M, N) ndarray of bool
        The pixel centre lies in (or on the boundary of) a triangle of its own label.
    component : (M, N) ndarray of int64
        The component (same-label triangles joined by shared edges) of such a triangle, -1 if
        none.
    n_components : int
    """
    H, W = mesh.shape
    lab = np.asarray(labels, np.int64) if labels is not None else None
    comp, n_comp = components if components is not None else _triangle_components(mesh)
    own = np.zeros((H, W), bool)
    component = np.full((H, W), -1, np.int64)
    for pr, pc, t_of in triangle_pixels(mesh.points[mesh.triangles], H, W, chunk):
        ph = mesh.phase[t_of]
        img = lab[pr, pc] if lab is not None else ph
        sel = ph == img
        own[pr[sel], pc[sel]] = True
        component[pr[sel], pc[sel]] = comp[t_of[sel]]
    return own, component, int(n_comp)


def _triangle_components(mesh: Mesh, table=None):
    """Components of same-phase triangles joined by a shared edge: (component per triangle,
    number of components)."""
    _, tri, _ = table if table is not None else edge_table(mesh.triangles, mesh.n_points)
    both = tri[:, 1] >= 0
    t0, t1 = tri[both, 0], tri[both, 1]
    same = mesh.phase[t0] == mesh.phase[t1]
    T = mesh.n_triangles
    K = kernels(T)
    if K is not None:  # union-find, the same numbering
        comp = np.empty(T, np.int32)
        n = K["components"](T, t0[same], t1[same], comp)
        return comp, int(n)
    g = coo_matrix((np.ones(same.sum()), (t0[same], t1[same])), shape=(T, T))
    return connected_components(g, directed=False)[::-1]


def _image_components(R: np.ndarray, connectivity: int):
    """Components of every label under the saddle rule: (component per pixel, count)."""
    from scipy import ndimage as ndi
    from skimage.measure import label as cc_label

    from ._graph import saddle_joins

    K = kernels(R.size)
    if K is not None and R.size:  # union-find in one pass, the same numbering
        main, anti = saddle_joins(R, connectivity)
        comp = np.empty(R.shape, np.int32)
        binary = bool(R.max() <= 1 and R.min() >= 0)
        n = K["image_components"](np.ascontiguousarray(R), main, anti, binary, comp)
        return comp, int(n)
    if R.max(initial=0) <= 1:  # two labels: each labelled alone, in int32 (half the memory)
        cross = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], bool)
        x = R == 1
        comp, n1 = ndi.label(x, structure=cross, output=np.int32)
        bg, _ = ndi.label(~x, structure=cross, output=np.int32)
        del x
        comp -= 1
        np.add(bg, n1 - 1, out=comp, where=bg > 0)
        del bg
    else:
        comp = cc_label(R, background=-1, connectivity=1)
        comp = comp.astype(np.int32) - np.int32(1)  # components fit in int32
    n = int(comp.max()) + 1 if comp.size else 0
    main, anti = saddle_joins(R, connectivity)
    i, j = np.nonzero(main)
    k, m = np.nonzero(anti)
    u = np.r_[comp[i, j], comp[k, m + 1]]
    v = np.r_[comp[i + 1, j + 1], comp[k + 1, m]]
    if len(u):
        g = coo_matrix((np.ones(len(u)), (u, v)), shape=(n, n))
        n, merged = connected_components(g, directed=False)
        comp = merged.astype(np.int32)[comp]
    return comp, int(n)


def _image_euler(R: np.ndarray, L: int, connectivity: int) -> np.ndarray:
    """(L,) Euler characteristic V - E + F of each label's pixels as closed squares, the corner
    of two diagonal pixels that the rule does not join counted once for each."""
    from ._graph import saddle_joins

    H, W = R.shape
    if int(R.max()) <= 1 and L >= 2:  # two labels: the same counts on boolean arrays
        out = np.zeros(L, np.int64)
        x = R == 1
        for k, m in ((1, x), (0, ~x)):
            F = int(np.count_nonzero(m))
            E = (
                4 * F
                - int(np.count_nonzero(m[:-1] & m[1:]))
                - int(np.count_nonzero(m[:, :-1] & m[:, 1:]))
            )
            P = np.pad(m, 1)
            V = int(np.count_nonzero(P[:-1, :-1] | P[:-1, 1:] | P[1:, :-1] | P[1:, 1:]))
            # a diagonal pair of m that the rule does not join: that corner counts twice
            diag = (m[:-1, :-1] & m[1:, 1:] & ~m[:-1, 1:] & ~m[1:, :-1]) | (
                m[:-1, 1:] & m[1:, :-1] & ~m[:-1, :-1] & ~m[1:, 1:]
            )
            joins = (k == 1) == (connectivity == 2)
            out[k] = V + (0 if joins else int(np.count_nonzero(diag))) - E + F
        return out
    F = np.bincount(R.ravel(), minlength=L)
    shared = np.bincount(R[:-1, :][R[:-1, :] == R[1:, :]], minlength=L) + np.bincount(
        R[:, :-1][R[:, :-1] == R[:, 1:]], minlength=L
    )
    E = 4 * F - shared
    P = np.pad(R, 1, constant_values=-1)
    V = _corner_labels(P[:-1, :-1], P[:-1, 1:], P[1:, :-1], P[1:, 1:], L)
    tl, tr, bl, br = R[:-1, :-1], R[:-1, 1:], R[1:, :-1], R[1:, 1:]
    V += _split_diagonals(tl, tr, bl, br, *saddle_joins(R, connectivity), L)
    return V - E + F


def _corner_labels(a, b, c, d, L: int) -> np.ndarray:
    """(L,) how many pixel corners each label touches, from the four pixels around every
    corner (a b / c d; -1 outside the image): each label present counts once, at its first
    place among a, b, c, d."""
    return (
        np.bincount(a[a >= 0], minlength=L)
        + np.bincount(b[(b >= 0) & (b != a)], minlength=L)
        + np.bincount(c[(c >= 0) & (c != a) & (c != b)], minlength=L)
        + np.bincount(d[(d >= 0) & (d != a) & (d != b) & (d != c)], minlength=L)
    )


def _split_diagonals(tl, tr, bl, br, main, anti, L: int) -> np.ndarray:
    """(L,) per label, the corners where two of its diagonal pixels meet and the saddle rule
    (`main`, `anti`: `saddle_joins`) does not join them: each such corner is two vertices."""
    d_main = (tl == br) & (tl != tr) & (tl != bl)
    d_anti = (tr == bl) & (tr != tl) & (tr != br)
    return np.bincount(tl[d_main & ~main], minlength=L) + np.bincount(
        tr[d_anti & ~anti], minlength=L
    )


def _junction_corners(a, b, c, d) -> np.ndarray:
    """The corners (a b / c d around each) where three or four labels meet, three-label
    saddles excepted (the diagonal label bridges them)."""
    n_distinct = (
        1 + (b != a).astype(np.int8) + ((c != a) & (c != b)) + ((d != a) & (d != b) & (d != c))
    )
    saddle = ((a == d) & (a != b) & (a != c)) | ((b == c) & (b != a) & (b != d))
    return (n_distinct >= 3) & ~saddle


def _one_to_one(img_comp, n_img, component, n_comp) -> bool:
    """Every image component meets exactly one mesh component (at the pixel centres covered by
    its own label) and every mesh component exactly one image component."""
    # the answer depends on the set of (image, mesh) component pairs only: a pixel whose pair
    # is that of the pixel before it (in raster order) adds nothing, so only the pixels where
    # the pair changes are read (a few per row instead of every pixel)
    ic_all, mc_all = np.ravel(img_comp), np.ravel(component)
    sel = mc_all >= 0
    sel[1:] &= (ic_all[1:] != ic_all[:-1]) | (mc_all[1:] != mc_all[:-1])
    ic, mc = ic_all[sel], mc_all[sel]
    m_of_i = np.full(n_img, -1, np.int64)
    m_of_i[ic] = mc
    i_of_m = np.full(n_comp, -1, np.int64)
    i_of_m[mc] = ic
    return bool(
        n_img == n_comp
        and np.all(m_of_i >= 0)
        and np.all(i_of_m >= 0)
        and np.array_equal(m_of_i[ic], mc)
        and np.array_equal(i_of_m[mc], ic)
    )


def _mesh_euler(mesh: Mesh, rank_of_tri: np.ndarray, L: int, table, vl=None) -> np.ndarray:
    """(L,) Euler characteristic of each label's closed triangles (`vl`: `_vertex_labels`, if
    already computed)."""
    edges, etri, _ = table
    F = np.bincount(rank_of_tri, minlength=L)
    both = etri[:, 1] >= 0
    r0 = rank_of_tri[etri[:, 0]]
    r1 = np.where(both, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
    E = np.bincount(r0, minlength=L) + np.bincount(r1[both & (r1 != r0)], minlength=L)
    vl = _vertex_labels(mesh, rank_of_tri, L) if vl is None else vl
    V = np.bincount(vl % L, minlength=L)
    return V - E + F


def _vertex_labels(mesh: Mesh, rank_of_tri: np.ndarray, L: int) -> np.ndarray:
    """The sorted distinct codes vertex * L + rank over the corners of the triangles (which
    labels meet at each vertex): `np.unique` of them, by a table of flags when it is small."""
    codes = mesh.triangles.ravel().astype(np.int64) * L + np.repeat(rank_of_tri, 3)
    n = int(mesh.n_points) * L
    if n > max(8 * len(codes), 1 << 20):
        return np.unique(codes)
    flags = np.zeros(n, bool)
    flags[codes] = True
    return np.flatnonzero(flags)


def topology(labels, *, connectivity: int = 2) -> dict:
    """Components and holes of every label in the image, under the saddle rule.

    A binary mask is the labels 0 (Xᶜ) and 1 (X); X uses `connectivity` and Xᶜ the dual one.
    In a label image, pixels join by shared edges and through the corners the rule of
    `boundary_graph` joins; a hole of a label is a bounded component of the rest of the image.

    Returns
    -------
    dict
        ``{label value: {"components": c, "holes": h}}``.
    """
    from ._graph import label_order

    conn = check_connectivity(connectivity)
    lab = _as_label_image(labels)
    order = label_order(lab)
    R, L = order.ranks, order.n_labels
    comp, n = _image_components(R, conn)
    return _per_label(order.values, _count_by_label(comp, n, R, L), _image_euler(R, L, conn))


def _image_topology(R: np.ndarray, values, connectivity: int):
    """Components of every label under the saddle rule (per pixel, and how many), and
    ``{label: {"components", "holes"}}``."""
    LL = len(values) + 1
    comp, n = _image_components(R, connectivity)
    n_by_label = _count_by_label(comp, n, R, LL)
    return comp, n, _per_label(values, n_by_label, _image_euler(R, LL, connectivity))


def _count_by_label(comp: np.ndarray, n: int, ranks: np.ndarray, minlength: int) -> np.ndarray:
    """Components per label rank, from the component and the rank of every item."""
    first = np.zeros(n, np.int64)
    first[comp.ravel()] = ranks.ravel()
    return np.bincount(first, minlength=minlength)


def _per_label(values, n_comp: np.ndarray, chi: np.ndarray) -> dict:
    """``{label: {"components", "holes"}}``: holes = components − Euler characteristic."""
    return {
        int(values[k]): {"components": int(n_comp[k]), "holes": int(n_comp[k] - chi[k])}
        for k in range(len(values))
    }


def _as_label_image(labels) -> np.ndarray:
    arr = np.asarray(labels)
    if arr.dtype == bool:  # the labels 0/1, kept as bool (label_order reads it as such)
        if arr.ndim != 2:
            raise ValueError(f"expected a 2D image, got shape {arr.shape}")
        return arr
    from ._validate import as_labels

    return as_labels(arr)


def _image_junctions(R: np.ndarray) -> np.ndarray:
    """(J, 2) corners where three or four labels meet (three-label saddles excepted: the
    diagonal label bridges them), and where an interface meets the image border."""
    H, W = R.shape
    if R.size and int(R.max()) - int(R.min()) <= 1:  # two labels: no corner holds three
        inner = np.zeros((0, 2))
    else:
        i, j = np.nonzero(_junction_corners(R[:-1, :-1], R[:-1, 1:], R[1:, :-1], R[1:, 1:]))
        inner = np.c_[i + 0.5, j + 0.5]
    top = np.flatnonzero(R[0, :-1] != R[0, 1:])
    bottom = np.flatnonzero(R[-1, :-1] != R[-1, 1:])
    left = np.flatnonzero(R[:-1, 0] != R[1:, 0])
    right = np.flatnonzero(R[:-1, -1] != R[1:, -1])
    border = np.concatenate(
        [
            np.c_[np.full(len(top), -0.5), top + 0.5],
            np.c_[np.full(len(bottom), H - 0.5), bottom + 0.5],
            np.c_[left + 0.5, np.full(len(left), -0.5)],
            np.c_[right + 0.5, np.full(len(right), W - 0.5)],
        ]
    )
    return np.concatenate([inner, border]).reshape(-1, 2)


def _mesh_junctions(mesh: Mesh, rank_of_tri: np.ndarray, L: int, vl=None) -> np.ndarray:
    """(J, 2) mesh vertices where three or more labels meet, or two on the image border
    (`vl`: `_vertex_labels`, if already computed)."""
    H, W = mesh.shape
    vl = _vertex_labels(mesh, rank_of_tri, L) if vl is None else vl
    n_lab = np.bincount(vl // L, minlength=mesh.n_points)
    p = mesh.points
    on_rect = (
        np.isclose(p[:, 0], -0.5)
        | np.isclose(p[:, 0], H - 0.5)
        | np.isclose(p[:, 1], -0.5)
        | np.isclose(p[:, 1], W - 0.5)
    )
    return p[(n_lab >= 3) | (on_rect & (n_lab >= 2))]


# ---------------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------------


class ImageSide:
    """The fidelity report's figures of the image alone, before any mesh is seen.

    Everything here is computed from the label ranks (``order.ranks``) and the saddle rule,
    never from a mesh or from how one was made: the pixel count of every label, the cracks
    (unit inter-pixel edges between two labels) with their pairs and pixels, the components
    and Euler characteristic of every label, the junctions, and what the interface distances
    measure against (contour pixel centres, crack lookups). `mesh_labels` computes it in a
    background thread while it builds the mesh and hands it to `fidelity_report`, which
    computes it itself otherwise.

    `timings` is filled with the seconds each part took (its keys end in ': image'), and
    `seconds` with the whole.
    """

    def __init__(self, order, connectivity: int = 2, *, periodic: bool = False):
        t_start = time.perf_counter()
        self.order = order
        self.connectivity = conn = check_connectivity(connectivity)
        self.periodic = bool(periodic)
        self.timings: dict = {}
        timed = _Timer(self.timings)
        R, L = order.ranks, order.n_labels
        LL = L + 1
        self.pixels = np.bincount(R.ravel(), minlength=LL)
        self._binary = self._pairs = None
        if not periodic:  # a periodic mesh's image figures are found on the torus
            crack, c_pair, c_pix = timed("cracks: image", _crack_pairs, R)
            self.crack, self.c_pix = crack, c_pix
            self.c_pair = (c_pair // L) * LL + c_pair % L  # same pair code as the mesh's
            # the interface side the report will most likely need (the other one on demand)
            timed("hausdorff: image", self.binary if L == 2 else self.pairs)
            self.components, self.n_components, self.topology = timed(
                "topology: image", _image_topology, R, order.values, conn
            )
            self.junctions = timed("junctions: image", _image_junctions, R)
        self.seconds = time.perf_counter() - t_start

    def matches(self, order, connectivity: int, periodic: bool) -> bool:
        """Computed for these ranks (the same array) and this rule."""
        return (
            self.order.ranks is order.ranks
            and self.connectivity == connectivity
            and self.periodic == bool(periodic)
        )

    def binary(self) -> _BinaryImageSide:
        if self._binary is None:
            self._binary = _BinaryImageSide(self.order.ranks)
        return self._binary

    def pairs(self) -> _PairImageSide:
        if self._pairs is None:
            self._pairs = _PairImageSide(
                self.order.ranks, self.order.n_labels + 1, self.crack, self.c_pair, self.c_pix
            )
        return self._pairs


def fidelity_report(
    mesh: Mesh,
    labels,
    *,
    connectivity: int = 2,
    sample_step: float | None = None,
    timings: dict | None = None,
    min_angle_bound: float | None = None,
    order=None,
    image: ImageSide | None = None,
) -> FidelityReport:
    """Measure a mesh against the label image (or binary mask) it was made from.

    Every figure is computed from the mesh and the image alone, so it can be checked on any
    mesh, however it was made.

    Parameters
    ----------
    mesh : Mesh
    labels : (M, N) array_like of int or bool
        The labels (a boolean mask is the labels 0 = Xᶜ and 1 = X).
    connectivity : {1, 2}
        The saddle rule the mesh follows (see `boundary_graph`).
    sample_step : float, optional
        Sampling step h along curves for the Hausdorff distances (default 0.02 px). Distances
        are exact point-to-segment distances; the reported values are upper bounds within h/2.
    min_angle_bound : float, optional
        The quality bound the mesh was made with: ``min_angle`` then also counts the triangles
        under it and those whose smallest angle lies between two constrained edges (an angle of
        the PSLG itself, at a junction or a sharp corner, which no refinement can remove).
    order : LabelOrder, optional
        ``label_order(labels)``, if already computed (it depends on the image alone).
    image : ImageSide, optional
        ``ImageSide(order, connectivity)``, if already computed (it depends on the image
        alone, and is used only if made from the same ``order.ranks`` array and rule).
    timings : dict, optional
        Filled with the seconds each check took (checks run side by side in threads, so they
        may add up to more than the wall time).

    Returns
    -------
    FidelityReport
        Per interface (pair of labels a|b): ``hausdorff_interpixel`` between the mesh's
        edges between a and b and the inter-pixel boundary between them; ``hausdorff_contour``
        between those edges and the centres of the contour pixels of a along b and of b along a
        (the article's definition, for both labels). The top-level figures are the worst over
        interfaces. ``topology``: components and holes of every label in the image and in the
        mesh, and whether every image component maps to exactly one mesh component of its label
        and back. ``adjacency``: which labels touch which, image vs mesh. ``junctions``: image
        junctions vs mesh vertices where three labels (or two on the border) meet.
        ``conformity``: area, manifold edges, orientation, and no degenerate triangle (smallest
        angle under 0.01° or area under 1e-6 px²: what a solver cannot invert).
        ``pixel_disagreement``: fraction of pixel centres not covered by a triangle of their own
        label.

    References
    ----------
    N'Guyen, Kanit & Imad, Computation 2025, 13(2), 52, §3 (the Hausdorff distance to the
    contour pixel centres) and §4 (topology and quality of the meshes).

    Examples
    --------
    >>> import numpy as np, morphomesh
    >>> mask = np.zeros((30, 30), bool); mask[8:22, 6:20] = True
    >>> mesh = morphomesh.mesh_image(mask, report=False, seed=0).mesh
    >>> rep = morphomesh.fidelity_report(mesh, mask)
    >>> rep.ok, rep.topology["match"], rep.hausdorff_interpixel <= 1.0
    (True, True, True)
    >>> rep.checks["conforming"]
    True
    """
    from ._graph import label_order
    from ._kernels import ContextPool as ThreadPoolExecutor

    conn = check_connectivity(connectivity)
    lab = _as_label_image(labels)
    H, W = lab.shape
    if tuple(mesh.shape) != (H, W):
        raise ValueError(f"mesh shape {tuple(mesh.shape)} differs from image shape {(H, W)}")
    h = 0.02 if sample_step is None else float(sample_step)
    spent = timings if timings is not None else {}
    timed = _Timer(spent)
    if order is None or tuple(order.ranks.shape) != (H, W):
        order = label_order(lab)
    R, L, values = order.ranks, order.n_labels, order.values
    periodic = getattr(mesh, "periodic_pairs", None) is not None
    # side by side in threads, except on large images where the checks' working memory would
    # add up: one after the other, the peak is that of the largest
    side_by_side = H * W <= SIDE_BY_SIDE_PIXELS
    with ThreadPoolExecutor(max_workers=2) if side_by_side else _InOrder() as pool:
        if image is not None and image.matches(order, conn, periodic):
            f_img = None
        else:  # the image's figures, while the mesh's first ones are computed
            f_img = pool.submit(ImageSide, order, conn, periodic=periodic)
        f_q = pool.submit(timed, "quality", _quality, mesh, min_angle_bound)
        rank_of_tri, known = _ranks_of_triangles(mesh, values)
        LL = L + 1
        edges, etri, count, forward = timed(
            "edges", edge_table, mesh.triangles, mesh.n_points, directions=True
        )
        table = edges, etri, count

        # the mesh's edges between two labels (a periodic mesh's are found on the torus, by
        # `torus_checks`)
        if not periodic:
            both = etri[:, 1] >= 0
            ra = rank_of_tri[etri[:, 0]]
            rb = np.where(both, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
            differ = both & (ra != rb)
            m_pair = (np.minimum(ra, rb) * LL + np.maximum(ra, rb))[differ]
            ma, mb = mesh.points[edges[differ, 0]], mesh.points[edges[differ, 1]]
        if f_img is not None:
            image = f_img.result()
        if not periodic:
            crack, c_pair, c_pix = image.crack, image.c_pair, image.c_pix
        binary = not periodic and L == 2 and bool(np.all(known))
        if binary:  # its distances from the mesh start in the pool now
            hd = timed(
                "hausdorff", _BinaryInterface, R, values, ma, mb, crack, h, pool,
                image=image.binary(),
            )  # fmt: skip
        comp, n_comp = timed("mesh components", _triangle_components, mesh, table)
        vl = timed("vertex labels", _vertex_labels, mesh, rank_of_tri, LL)
        for k, v in image.timings.items():
            spent[k] = spent.get(k, 0.0) + v
        min_angle, radius_ratio, area_t, ang = f_q.result()
        conformity = timed("conformity", _conformity, mesh, area_t, ang, table, forward, known)
        area = _areas(image.pixels, values, rank_of_tri, area_t)

        def pixels():
            """Pixel centres in a triangle of their own label: by a sweep across the interfaces
            when the mesh partitions the rectangle, else by scan-converting every triangle."""
            swept = None
            if conformity["ok"]:
                swept = _sweep_pixel_ranks(mesh, rank_of_tri, comp, table, R)
            if swept is None:
                return pixel_phase(mesh, lab, components=(comp, n_comp))[:2]
            own, component, alt = swept
            if len(alt):
                rr, cc, ar, ac = alt.T
                hit = ar == R[rr, cc]
                own[rr[hit], cc[hit]] = True
                component[rr[hit], cc[hit]] = ac[hit]
            return own, component

        def topology_counts():
            """Components and holes per label in the mesh."""
            mesh_n = _count_by_label(comp, n_comp, rank_of_tri, LL)
            return _per_label(values, mesh_n, _mesh_euler(mesh, rank_of_tri, LL, table, vl=vl))

        def pixels_and_components():
            """`pixels`, then whether the image's and the mesh's components map one to one."""
            own, component = timed("pixels", pixels)
            if periodic:  # on the torus, below
                return own, component, None
            one = timed(
                "topology", _one_to_one, image.components, image.n_components, component, n_comp
            )
            return own, component, one

        f_px = pool.submit(pixels_and_components)
        f_topo = None if periodic else pool.submit(timed, "topology", topology_counts)
        if periodic:  # on the torus, below, with the pixels' components
            interfaces = {}
        elif binary:
            interfaces = timed("hausdorff", hd.result)
        else:
            interfaces = timed(
                "hausdorff",
                _interface_distances, R, values, LL, ma, mb, m_pair, crack, c_pair, c_pix, h,
                image=image.pairs(),
            )  # fmt: skip
        own, component, one_to_one = f_px.result()
        if not periodic:
            mesh_topo = f_topo.result()
    periodic_info = None
    if periodic:
        from ._torus import torus_checks

        torus = timed(
            "torus", torus_checks, mesh, R, values, conn, rank_of_tri, comp, component, h,
            binary=L == 2 and bool(np.all(known)), table=table,
        )  # fmt: skip
        interfaces, topo = torus["interfaces"], torus["topology"]
        topo["match"] = bool(topo["match"] and np.all(known))
        match = topo["match"]
        adjacency, junctions = torus["adjacency"], torus["junctions"]
        periodic_info = torus["sides"]
    hd_i = max((v["hausdorff_interpixel"] for v in interfaces.values()), default=0.0)
    hd_c = max((v["hausdorff_contour"] for v in interfaces.values()), default=0.0)

    if not periodic:
        # every image component maps to one mesh component of its label, and back
        img_topo = image.topology
        differs = [v for v in img_topo if img_topo[v] != mesh_topo[v]]
        match = bool(not differs and one_to_one and np.all(known))
        topo = {
            "image": img_topo,
            "mesh": mesh_topo,
            "match": match,
            "labels_differing": differs[:20],
            "one_to_one": one_to_one,
        }
        adjacency = _adjacency(values, LL, c_pair, m_pair)
        junctions = timed(
            "junctions", _junctions, R, mesh, rank_of_tri, LL, ji=image.junctions, vl=vl
        )
    pixel_disagreement = float((~own).mean())
    checks = {
        "hausdorff_contour_below_1px": hd_c < 1.0,
        "hausdorff_interpixel_at_most_1px": hd_i <= 1.0,
        "topology_kept": match,
        "adjacency_kept": adjacency["match"],
        "junctions_within_1px": junctions["match"],
        "conforming": conformity["ok"],
        "pixel_disagreement_at_most_0.5%": pixel_disagreement <= 0.005,
    }
    if periodic:
        checks["periodic_sides_match"] = periodic_info["match"]
    return FidelityReport(
        shape=(H, W),
        n_points=int(mesh.n_points),
        n_triangles=int(mesh.n_triangles),
        triangles_per_pixel=mesh.n_triangles / (H * W),
        min_angle=min_angle,
        radius_ratio=radius_ratio,
        area=area,
        hausdorff_contour=float(hd_c),
        hausdorff_interpixel=float(hd_i),
        topology=topo,
        conformity=conformity,
        pixel_disagreement=pixel_disagreement,
        sample_step=float(h),
        checks=checks,
        interfaces=interfaces,
        adjacency=adjacency,
        junctions=junctions,
        n_labels=int(L),
        pixels_in_other_label=int(np.count_nonzero(~own)),
        periodic=periodic_info,
    )


#: Above this many pixels the report's checks run one after the other (bounded memory).
SIDE_BY_SIDE_PIXELS = 1 << 27


class _InOrder:
    """An executor that runs each task at once, in the calling thread."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, fn, *args, **kwargs):
        from concurrent.futures import Future

        f = Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as e:  # re-raised by result(), as a pool's future would
            f.set_exception(e)
        return f


class _Timer:
    """Calls a function and adds its duration to ``spent[name]`` (thread-safe enough: each
    name is timed by one thread)."""

    def __init__(self, spent: dict):
        self.spent = spent

    def __call__(self, name, fn, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.spent[name] = self.spent.get(name, 0.0) + time.perf_counter() - t0


def _ranks_of_triangles(mesh: Mesh, values: np.ndarray):
    """The rank of each triangle's label (rank L for a label absent from the image) and
    whether the label is in the image."""
    L = len(values)
    sorted_vals = np.sort(values)
    pos = np.clip(np.searchsorted(sorted_vals, mesh.phase), 0, L - 1)
    known = sorted_vals[pos] == mesh.phase
    rank_of_tri = np.where(known, np.argsort(values)[pos], L).astype(np.int64)
    return rank_of_tri, known


#: A triangle with a smaller angle (degrees) or area (px²) is degenerate: no solver inverts it.
DEGENERATE_ANGLE = 0.01
DEGENERATE_AREA = 1e-6


def _quality(mesh: Mesh, bound: float | None = None):
    """Smallest angles, radius ratios and signed areas of the triangles; with the requested
    quality `bound`, how many triangles are under it and how many of those have their smallest
    angle between two constrained edges (an angle of the input, which no refinement removes)."""
    # the smallest angle lies opposite the shortest edge: one atan2 per triangle, at that vertex
    T = mesh.n_triangles
    K = kernels(T)
    if K is not None:  # the same arithmetic, triangle by triangle
        k_min, sc, rr, area_t = (np.empty(T, np.int64), np.empty((T, 2)), np.empty(T), np.empty(T))
        K["quality"](
            np.ascontiguousarray(mesh.points, np.float64),
            np.ascontiguousarray(mesh.triangles, np.int64), k_min, sc, rr, area_t,
        )  # fmt: skip
        ang = np.degrees(np.arctan2(sc[:, 0], sc[:, 1]))
    else:
        P = mesh.points[mesh.triangles]
        e0, e1, e2 = P[:, 2] - P[:, 1], P[:, 0] - P[:, 2], P[:, 1] - P[:, 0]  # opposite 0, 1, 2
        l2 = np.stack([(e * e).sum(1) for e in (e0, e1, e2)], 1)
        k_min = np.argmin(l2, axis=1)
        rows = np.arange(len(P))
        apex = P[rows, k_min]
        u = P[rows, (k_min + 1) % 3] - apex
        w = P[rows, (k_min + 2) % 3] - apex
        cr = np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
        ang = np.degrees(np.arctan2(cr, (u * w).sum(1)))
        la_, lb_, lc_ = np.sqrt(l2).T
        area_t = mesh.areas()
        s_ = 0.5 * (la_ + lb_ + lc_)
        r_in = np.abs(area_t) / np.maximum(s_, 1e-300)
        r_out = la_ * lb_ * lc_ / np.maximum(4 * np.abs(area_t), 1e-300)
        rr = 2 * r_in / np.maximum(r_out, 1e-300)
    a = ang if len(ang) else np.zeros(1)
    min_angle = {
        "min": float(a.min()),
        "p5": float(np.percentile(a, 5)),
        "median": float(np.median(a)),
        "fraction_below_20": float(np.mean(a < 20.0)),
    }
    radius_ratio = {"min": float(rr.min(initial=1.0)), "median": float(np.median(rr))}
    if bound is not None:
        under = np.flatnonzero(ang < float(bound) - 1e-6)
        k = k_min[under]
        t = mesh.triangles[under]
        v, a, b = (
            t[np.arange(len(t)), k],
            t[np.arange(len(t)), (k + 1) % 3],
            t[np.arange(len(t)), (k + 2) % 3],
        )
        n = max(mesh.n_points, 1)
        e = np.asarray(mesh.edges, np.int64).reshape(-1, 2)
        fixed = np.sort(np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1]))

        def constrained(p, q):
            key = np.minimum(p, q) * n + np.maximum(p, q)
            pos = np.clip(np.searchsorted(fixed, key), 0, max(len(fixed) - 1, 0))
            return fixed[pos] == key if len(fixed) else np.zeros(len(key), bool)

        at_input = constrained(v, a) & constrained(v, b)
        min_angle["bound"] = float(bound)
        min_angle["below_bound"] = int(len(under))
        min_angle["below_bound_at_input_angles"] = int(np.count_nonzero(at_input))
    return min_angle, radius_ratio, area_t, ang


def _conformity(mesh: Mesh, area_t, ang, table, forward, known) -> dict:
    """Areas add up to the rectangle, every edge is used once or twice (twice in opposite
    directions), the boundary lies on the rectangle, no triangle is degenerate."""
    H, W = mesh.shape
    pts = mesh.points
    edges, _, count = table
    bp = pts[edges[count == 1]]
    on_rect = (
        (np.all(np.isclose(bp[:, :, 0], -0.5), 1))
        | (np.all(np.isclose(bp[:, :, 0], H - 0.5), 1))
        | (np.all(np.isclose(bp[:, :, 1], -0.5), 1))
        | (np.all(np.isclose(bp[:, :, 1], W - 0.5), 1))
    )
    used = np.zeros(len(pts), bool)
    used[mesh.triangles.ravel()] = True
    c = {
        "total_area": float(area_t.sum()),
        "image_area": float(H * W),
        "area_error": float(abs(area_t.sum() - H * W)),
        "inverted_or_degenerate": int(np.count_nonzero(area_t <= 0)),
        "degenerate_triangles": int(
            np.count_nonzero((ang < DEGENERATE_ANGLE) | (np.abs(area_t) < DEGENERATE_AREA))
        ),
        "edges_in_more_than_two_triangles": int(np.count_nonzero(count > 2)),
        "edges_run_twice_one_way": int(np.count_nonzero((count == 2) & (forward != 1))),
        "boundary_edges_off_the_rectangle": int(np.count_nonzero(~on_rect)),
        "unused_points": int(np.count_nonzero(~used)),
        "labels_not_in_image": int(np.count_nonzero(~known)),
    }
    c["ok"] = bool(
        c["area_error"] <= 1e-6 * H * W
        and c["inverted_or_degenerate"] == 0
        and c["degenerate_triangles"] == 0
        and c["edges_in_more_than_two_triangles"] == 0
        and c["edges_run_twice_one_way"] == 0
        and c["boundary_edges_off_the_rectangle"] == 0
        and c["labels_not_in_image"] == 0
    )
    return c


def _areas(npx, values, rank_of_tri, area_t) -> dict:
    """Mesh area against pixel count (`npx`, per rank), per label."""
    L = len(values)
    amesh = np.bincount(rank_of_tri, weights=area_t, minlength=L + 1)
    return {
        int(values[k]): {
            "mesh": float(amesh[k]),
            "pixels": int(npx[k]),
            "relative_error": float((amesh[k] - npx[k]) / max(npx[k], 1)),
        }
        for k in range(L)
    }


class _BinaryImageSide:
    """What `_binary_interface` measures the mesh against, from the image alone: X, the contour
    pixels of both labels and their centres, the crack lookups."""

    def __init__(self, R: np.ndarray):
        self.x = x = R == 1
        # ∂⁻X and ∂⁻(Xᶜ) (cross element, the border not a contour): the pixels of each label
        # with a 4-neighbour of the other, one pass for both
        self.contour = label_contour(R)
        self.centres = np.argwhere(self.contour).astype(np.float64)
        self.to_crack = _NearCrack(x)
        self._rasters = None

    def rasters(self):
        """∂⁻X and ∂⁻(Xᶜ) (only the far fallbacks of the distances read them)."""
        if self._rasters is None:
            self._rasters = self.contour & self.x, self.contour & ~self.x
        return self._rasters


class _BinaryInterface:
    """The two Hausdorff distances of a binary image's one interface (both labels' contour
    centres at once: one sampling of the mesh's boundary serves both). `query` as for
    `_interface_distances`; `image`: the `_BinaryImageSide` of `R`, if already computed.

    Made, it starts the distances from the mesh's boundary to the image's sets in `pool`;
    `result` then lists the mesh's segments per pixel and measures the image's sets against
    them in the calling thread, and returns the figures."""

    def __init__(self, R, values, ma, mb, crack, h, pool, query=None, image=None):
        H, W = R.shape
        self.empty = len(ma) == 0 and len(crack) == 0
        if self.empty:
            return
        img = _BinaryImageSide(R) if image is None else image
        near_x = _NearCentres(lambda: img.rasters()[0], R, 1, 0)
        near_c = _NearCentres(lambda: img.rasters()[1], R, 0, 1)
        if query is None:
            centres = img.centres
            qa, qb, qcrack = ma, mb, crack
        else:
            qm, qc, (r0, r1, c0, c1) = query
            box = np.zeros((H, W), bool)
            box[r0:r1, c0:c1] = True
            centres = np.argwhere(img.contour & box).astype(np.float64)
            qa, qb, qcrack = ma[qm], mb[qm], crack[qc]
        # mesh -> contour centres of both labels, mesh -> inter-pixel boundary
        self.f_mc = self.f_mk = None
        if len(qa) and len(centres):
            to_centres = lambda q: _two_centres(q, R, near_x, near_c)  # noqa: E731
            self.f_mc = pool.submit(_sup_along, qa, qb, to_centres, h)
        if len(qa) and len(qcrack):
            self.f_mk = pool.submit(_sup_along, qa, qb, img.to_crack, h)
        self.args = R.shape, values, ma, mb, centres, qa, qcrack, h

    def result(self) -> dict:
        if self.empty:
            return {}
        shape, values, ma, mb, centres, qa, qcrack, h = self.args
        to_mesh = _NearSegments(ma, mb, shape)
        n_m = len(qa)

        # the image's sets -> mesh here, while the pool measures mesh -> image
        both = n_m > 0 and len(centres) > 0, n_m > 0 and len(qcrack) > 0
        c_to_m = to_mesh(centres).max() if both[0] else None
        k_to_m = _sup_along(qcrack[:, 0], qcrack[:, 1], to_mesh, h) if both[1] else None

        def both_ways(n_other, other_to_mesh, f_mesh_to_other):
            """As `_hausdorff_to_curve` and `_hausdorff_curves`: 0 when both sets are empty,
            inf when one is."""
            if n_other == 0 and n_m == 0:
                return 0.0
            if n_other == 0 or n_m == 0:
                return float("inf")
            return float(max(other_to_mesh, f_mesh_to_other.result()))

        hd_c = both_ways(len(centres), c_to_m, self.f_mc)
        hd_i = both_ways(len(qcrack), k_to_m, self.f_mk)
        return {
            f"{values[0]}|{values[1]}": {
                "hausdorff_interpixel": hd_i,
                "hausdorff_contour": hd_c,
            }
        }


def _binary_interface(R, values, ma, mb, crack, h, pool, query=None, image=None) -> dict:
    """`_BinaryInterface`'s figures."""
    return _BinaryInterface(R, values, ma, mb, crack, h, pool, query, image).result()


def _adjacency(values, LL, c_pair, m_pair) -> dict:
    """Which labels touch which: image vs mesh."""
    L = LL - 1
    img_adj, mesh_adj = np.unique(c_pair), np.unique(m_pair)

    def named(codes):
        return [[int(values[c // LL]), int(values[c % LL])] for c in codes if c % LL < L]

    return {
        "image_pairs": int(len(img_adj)),
        "mesh_pairs": int(len(mesh_adj)),
        "match": bool(np.array_equal(img_adj, mesh_adj)),
        "missing_in_mesh": named(np.setdiff1d(img_adj, mesh_adj)[:20]),
        "extra_in_mesh": named(np.setdiff1d(mesh_adj, img_adj)[:20]),
    }


def _junctions(R, mesh, rank_of_tri, LL, ji=None, vl=None) -> dict:
    """Image junctions against mesh vertices where three labels (or two on the border) meet
    (`ji`: `_image_junctions(R)`, `vl`: `_vertex_labels`, if already computed)."""
    ji = _image_junctions(R) if ji is None else ji
    jm = _mesh_junctions(mesh, rank_of_tri, LL, vl=vl)
    d_im = cKDTree(jm).query(ji)[0] if len(jm) and len(ji) else np.full(len(ji), np.inf)
    d_mi = cKDTree(ji).query(jm)[0] if len(jm) and len(ji) else np.full(len(jm), np.inf)
    dist = float(max(d_im.max(initial=0.0), d_mi.max(initial=0.0)))
    return {
        "image": int(len(ji)),
        "mesh": int(len(jm)),
        "max_distance": dist,
        "match": bool(len(ji) == len(jm) and dist <= 1.0),
    }


class _PairImageSide:
    """What `_interface_distances` measures the mesh against, from the image alone: the
    distance to each pair's cracks, and the contour centres along each pair (the two pixels of
    every crack edge) with the pair and the rank of each."""

    def __init__(self, R, LL, crack, c_pair, c_pix):
        H, W = R.shape
        self.to_crack = _PairSegments(crack[:, 0], crack[:, 1], c_pair, (H, W))
        cp = np.concatenate([c_pix[:, 0], c_pix[:, 1]])
        cpair = np.concatenate([c_pair, c_pair])
        key = np.unique((cp[:, 0] * W + cp[:, 1]) * (LL * LL) + cpair)
        self.cpair = key % (LL * LL)
        pix = key // (LL * LL)
        self.centres = np.stack([pix // W, pix % W], 1).astype(np.float64)
        self.crank = R[pix // W, pix % W].astype(np.int64)
        self.LL = LL
        self._slow = None

    def slow(self):
        """Distance to the centres of a pair and label (``pair * LL + rank``), any distance."""
        if self._slow is None:
            self._slow = _PairPoints(self.centres, self.cpair * self.LL + self.crank)
        return self._slow


def _interface_distances(
    R, values, LL, ma, mb, m_pair, crack, c_pair, c_pix, h, query=None, image=None
) -> dict:
    """Per pair of labels: the two Hausdorff distances (upper bounds) of the mesh's interface.

    `query`, if given, is ``(mesh_sel, crack_sel, (r0, r1, c0, c1))``: only the mesh segments
    and cracks selected and the contour centres in rows r0:r1, columns c0:c1 are measured; all
    of them are targets (a periodic tile in its wrapped window, `_torus`). `image`: the
    `_PairImageSide` of `R` and the cracks, if already computed."""
    H, W = R.shape
    if query is None:
        qm = np.ones(len(ma), bool)
        qc = np.ones(len(crack), bool)
        box = (0, H, 0, W)
    else:
        qm, qc, box = query
    L = LL - 1
    img = _PairImageSide(R, LL, crack, c_pair, c_pix) if image is None else image
    to_mesh = _PairSegments(ma, mb, m_pair, (H, W))
    crack_a, crack_b = crack[:, 0], crack[:, 1]
    to_crack, centres, cpair = img.to_crack, img.centres, img.cpair
    pairs = np.unique(np.r_[m_pair, c_pair])
    idx = {int(p): k for k, p in enumerate(pairs)}
    n_p = len(pairs)
    worst_i = np.zeros(n_p)
    worst_c = np.zeros(n_p)

    def slot(codes):
        return np.searchsorted(pairs, codes)

    def acc(w, codes, vals):
        if len(vals):
            np.maximum.at(w, slot(codes), vals)

    # crack -> mesh and mesh -> crack
    qca, qcb, qcp = crack_a[qc], crack_b[qc], c_pair[qc]
    acc(worst_i, qcp, _per_segment_sup(qca, qcb, lambda q, s: to_mesh(q, qcp[s]), h))
    qma, qmb, qmp = ma[qm], mb[qm], m_pair[qm]
    acc(worst_i, qmp, _per_segment_sup(qma, qmb, lambda q, s: to_crack(q, qmp[s]), h))
    # centres -> mesh
    inbox = (
        (centres[:, 0] >= box[0]) & (centres[:, 0] < box[1])
        & (centres[:, 1] >= box[2]) & (centres[:, 1] < box[3])
    )  # fmt: skip
    if inbox.any():
        acc(worst_c, cpair[inbox], to_mesh(centres[inbox], cpair[inbox]))
    # mesh -> centres of both labels of the pair
    lo_r, hi_r = qmp // LL, qmp % LL

    def to_centres(q, s, own_r, other_r):
        d = near_centre_distance(q, R, own_r[s], other_r[s])
        far = d >= 1.0
        if far.any() and len(centres):
            code = qmp[s[far]] * LL + own_r[s[far]]
            d[far] = img.slow()(q[far], code)
        return d

    for own_r, other_r in ((lo_r, hi_r), (hi_r, lo_r)):
        acc(worst_c, qmp, _per_segment_sup(
            qma, qmb, lambda q, s, o=own_r, t=other_r: to_centres(q, s, o, t), h))  # fmt: skip
    # a pair present on one side only has no match at all
    only_mesh = np.setdiff1d(qmp, c_pair)
    only_img = np.setdiff1d(qcp, m_pair)
    for p in np.r_[only_mesh, only_img]:
        worst_i[idx[int(p)]] = np.inf
        worst_c[idx[int(p)]] = np.inf
    out = {}
    for k, p in enumerate(pairs):
        a, b = int(p // LL), int(p % LL)
        name = f"{values[a] if a < L else '?'}|{values[b] if b < L else '?'}"
        out[name] = {
            "hausdorff_interpixel": float(worst_i[k]),
            "hausdorff_contour": float(worst_c[k]),
        }
    return out
