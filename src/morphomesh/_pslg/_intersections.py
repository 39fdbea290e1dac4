"""Pairs of segments that cross: the graph must stay a set of simple curves (the Jordan
property, §2.6)."""

from __future__ import annotations

import numpy as np

from .._geometry import cross
from .._kernels import kernels


def segment_intersections(
    points: np.ndarray, segments: np.ndarray, dirty: np.ndarray | None = None
) -> np.ndarray:
    """Pairs of segments that cross, touch or overlap (sharing an endpoint does not count).

    Exact for coordinates that are multiples of 1/2 (all orientation tests are then exact in
    double precision); a uniform grid keeps it O(S) for segments of bounded length.

    Parameters
    ----------
    points : (V, 2) ndarray of float64
    segments : (S, 2) ndarray of int
    dirty : (S,) ndarray of bool, optional
        Test only the pairs with at least one dirty segment (the others are known not to
        cross: a graph checked before, less its changed segments).

    Returns
    -------
    pairs : (P, 2) ndarray of int64
        Indices of intersecting segments, first < second, in increasing order.
    """
    segments = np.ascontiguousarray(segments, dtype=np.int64)
    S = len(segments)
    if S < 2 or (dirty is not None and not np.any(dirty)):
        return np.zeros((0, 2), np.int64)
    P = points[segments[:, 0]]
    Q = points[segments[:, 1]]
    length = np.hypot(*(Q - P).T)
    cs = max(1.0, float(np.percentile(length, 90)))
    K = kernels(S)
    if K is not None:
        dirty = np.ones(S, bool) if dirty is None else np.ascontiguousarray(dirty, bool)
        points = np.ascontiguousarray(points, np.float64)
        cap = 64
        while True:
            out = np.empty((cap, 2), np.int64)
            n = K["crossings"](points, segments, cs, dirty, out)
            if n >= 0:
                break
            cap *= 8
        out = out[:n]
        return out[np.argsort(out[:, 0] * S + out[:, 1], kind="stable")]
    lo = np.minimum(P, Q)
    hi = np.maximum(P, Q)
    c0 = np.floor(lo / cs).astype(np.int64)
    c1 = np.floor(hi / cs).astype(np.int64)
    span = c1 - c0 + 1
    ncell = span[:, 0] * span[:, 1]
    seg_rep = np.repeat(np.arange(S), ncell)
    k = np.arange(len(seg_rep)) - np.repeat(np.cumsum(ncell) - ncell, ncell)
    cr = c0[seg_rep, 0] + k // span[seg_rep, 1]
    cc = c0[seg_rep, 1] + k % span[seg_rep, 1]
    key = (cr - cr.min()) * (cc.max() - cc.min() + 1) + (cc - cc.min())
    order = np.argsort(key, kind="stable")
    key, seg_rep = key[order], seg_rep[order]
    gstart = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    gsize = np.diff(np.r_[gstart, len(key)])
    gpos = np.arange(len(key)) - np.repeat(gstart, gsize)
    n_later = np.repeat(gsize, gsize) - gpos - 1
    first = np.repeat(np.arange(len(key)), n_later)
    off = np.arange(len(first)) - np.repeat(np.cumsum(n_later) - n_later, n_later)
    second = first + 1 + off
    sa, sb = seg_rep[first], seg_rep[second]
    sa, sb = np.minimum(sa, sb), np.maximum(sa, sb)
    keep = sa != sb
    if dirty is not None:
        keep &= dirty[sa] | dirty[sb]
    pair_key = np.unique(sa[keep] * S + sb[keep])
    sa, sb = pair_key // S, pair_key % S
    # bounding boxes must overlap
    ov = np.all((lo[sa] <= hi[sb]) & (lo[sb] <= hi[sa]), axis=1)
    sa, sb = sa[ov], sb[ov]
    ea, eb = segments[sa], segments[sb]
    shared = ea[:, :, None] == eb[:, None, :]
    n_shared = shared.sum((1, 2))
    p1, q1, p2, q2 = P[sa], Q[sa], P[sb], Q[sb]

    def orient(a, b, c):
        return cross(b - a, c - a)

    o1, o2 = orient(p1, q1, p2), orient(p1, q1, q2)
    o3, o4 = orient(p2, q2, p1), orient(p2, q2, q1)
    general = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    collinear = (o1 == 0) & (o2 == 0)
    hit = np.where(n_shared == 0, general, False)
    # segments sharing one endpoint intersect only if they fold onto each other
    one = n_shared == 1
    if one.any():
        flat = shared[one].reshape(-1, 4)
        pos = np.argmax(flat, axis=1)
        ia, ib = pos // 2, pos % 2
        A = ea[one]
        B = eb[one]
        sv = points[A[np.arange(len(A)), ia]]
        oa = points[A[np.arange(len(A)), 1 - ia]]
        ob = points[B[np.arange(len(B)), 1 - ib]]
        fold = (cross(oa - sv, ob - sv) == 0) & (((oa - sv) * (ob - sv)).sum(1) > 0)
        hit[np.flatnonzero(one)] = fold
    hit |= (n_shared == 0) & collinear & general
    hit |= n_shared >= 2  # duplicate segment
    return np.stack([sa[hit], sb[hit]], 1)
