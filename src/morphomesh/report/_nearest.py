"""Distances from points to the sets the report compares: segments, crack edges, contour pixel
centres, point sets (the tools of the Hausdorff check, `_distances`).

Distances to curves are measured on points sampled every h along them; the distance to a set is
1-Lipschitz, so each bound found along a curve is an upper bound, at most h above the truth.
"""

from __future__ import annotations

import math

import numpy as np

from .._centres import near_centre_distance
from .._geometry import ragged_ranges, sample_segments, segment_distance
from .._kernels import kernels
from .._light import cKDTree

__all__ = [
    "NearCentres",
    "NearCrack",
    "NearSegments",
    "PairPoints",
    "PairSegments",
    "SegmentDistance",
    "crack_segments",
    "hausdorff",
    "hausdorff_curves",
    "hausdorff_to_curve",
    "per_segment_sup",
    "points_distance",
    "sup_along",
    "two_centres",
]


def hausdorff(points_a: np.ndarray, points_b: np.ndarray, *, lipschitz: float = 0.0) -> float:
    """Hausdorff distance between two finite point sets (plus a sampling allowance)."""
    if len(points_a) == 0 and len(points_b) == 0:
        return 0.0
    if len(points_a) == 0 or len(points_b) == 0:
        return float("inf")
    da, _ = cKDTree(points_b).query(points_a, workers=-1)
    db, _ = cKDTree(points_a).query(points_b, workers=-1)
    return float(max(da.max(), db.max()) + lipschitz)


class SegmentDistance:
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


#: Largest image (pixels, padded by one) for which `NearSegments` looks its points' pixels up
#: in a table of slots (4 bytes per pixel) rather than by a sorted search.
MAX_SLOT_TABLE = 1 << 25


class NearSegments:
    """Exact distance from points to segments closer than 1 px, by a list of segments per pixel.

    Each pixel lists the segments within 1 + √2/2 px of its centre, so a point closer than 1 px
    to a segment finds it in its own pixel's list. Points farther than 1 px from every listed
    segment (a failing mesh) get `SegmentDistance`'s answer, an upper bound.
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
                self._slow = SegmentDistance(self.a, self.b)
            out[far] = self._slow(q[far])
        return out


class NearCrack:
    """Exact distance from points to the inter-pixel boundary inside the image, below 1 px.

    A unit crack edge closer than 1 px to a point is one of the 12 around it (6 horizontal,
    6 vertical), looked up in two rasters; farther points fall back to `SegmentDistance`.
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
                crack = crack_segments(self.mask)
                self._slow = SegmentDistance(crack[:, 0], crack[:, 1])
            best[far] = self._slow(q[far]) if len(self._slow.a) else np.inf
        return best


class NearCentres:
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
                self._slow = points_distance(np.argwhere(raster).astype(np.float64))
            d[far] = self._slow(q[far])
        return d


def two_centres(q: np.ndarray, R: np.ndarray, near_x: NearCentres, near_c: NearCentres):
    """``np.maximum(near_x(q), near_c(q))``: the distance to the farther of the two labels'
    contour centres (labels 1 and 0), both found in one pass by the kernel."""
    K = kernels(len(q))
    if K is None:
        return np.maximum(near_x(q), near_c(q))
    dx, dc = np.empty(len(q)), np.empty(len(q))
    K["near_two_centres"](np.ascontiguousarray(q, np.float64), R, 1, 0, dx, dc)
    return np.maximum(near_x.beyond(q, dx), near_c.beyond(q, dc))


def points_distance(points: np.ndarray):
    tree = cKDTree(points)
    return lambda q: tree.query(q, workers=-1)[0]


def segment_bounds(a, b, dist, h: float, *, cap: float = np.inf, floor: float = 0.0):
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


def sup_along(a: np.ndarray, b: np.ndarray, dist, h: float) -> float:
    """Upper bound of the largest distance, along the segments a→b, to a set (within h/2)."""
    if len(a) == 0:
        return 0.0
    return float(segment_bounds(a, b, lambda q, _: dist(q), h).max())


def hausdorff_to_curve(points, a, b, h, *, to_curve=None, to_points=None) -> float:
    """Hausdorff distance (upper bound) between a point set and the segments a→b.

    `to_curve` and `to_points` may give faster distance functions to the two sets.
    """
    if len(points) == 0 and len(a) == 0:
        return 0.0
    if len(points) == 0 or len(a) == 0:
        return float("inf")
    to_curve = SegmentDistance(a, b) if to_curve is None else to_curve
    to_points = points_distance(points) if to_points is None else to_points
    return float(max(to_curve(points).max(), sup_along(a, b, to_points, h)))


def hausdorff_curves(a1, b1, a2, b2, h, *, to_1=None, to_2=None) -> float:
    """Hausdorff distance (upper bound) between two sets of segments.

    `to_1` and `to_2` may give faster distance functions to the two sets.
    """
    if len(a1) == 0 and len(a2) == 0:
        return 0.0
    if len(a1) == 0 or len(a2) == 0:
        return float("inf")
    return float(
        max(
            sup_along(a1, b1, SegmentDistance(a2, b2) if to_2 is None else to_2, h),
            sup_along(a2, b2, SegmentDistance(a1, b1) if to_1 is None else to_1, h),
        )
    )


def crack_segments(mask: np.ndarray):
    """Unit segments of the inter-pixel boundary between X and Xᶜ (inside the image)."""
    a, b = mask[:-1, :], mask[1:, :]
    i, j = np.nonzero(a != b)
    hs = np.stack([np.c_[i + 0.5, j - 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    a, b = mask[:, :-1], mask[:, 1:]
    i, j = np.nonzero(a != b)
    vs = np.stack([np.c_[i - 0.5, j + 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    return np.concatenate([hs, vs]).reshape(-1, 2, 2)


class PairPoints:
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


class PairSegments:
    """Exact distance from points to the segments of their own pair, below 1 px by per-pixel
    lists (as `NearSegments`), farther ones from samples every 1/2 px (an upper bound)."""

    def __init__(self, a, b, pair, shape):
        self.a, self.b, self.pair = a, b, pair
        self.near = NearSegments(a, b, shape)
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
                self._slow = PairPoints(pts, self.pair[owner])
            # the nearest sample is within 1/4 px of the nearest point: an upper bound
            out[far] = self._slow(q[far], qpair[far]) + 0.25
        return out


def per_segment_sup(a, b, dist, h) -> np.ndarray:
    """Per segment a→b, an upper bound of the largest distance along it (`dist(points, seg)`),
    refined where it may exceed 1 px or the largest found (see `segment_bounds`)."""
    if len(a) == 0:
        return np.zeros(0)
    return segment_bounds(a, b, dist, h, cap=1.0, floor=0.5)
