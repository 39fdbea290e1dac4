"""Compiled twin (numba) of `_intersections.segment_intersections`; registered in `_kernels`."""

from __future__ import annotations

import math

import numpy as np


def _orient(a0, a1, b0, b1, c0, c1):
    """cross(b - a, c - a), in the numpy code's order of operations."""
    return (b0 - a0) * (c1 - a1) - (b1 - a1) * (c0 - a0)


_orient_jit = _orient  # replaced by its compiled version in `build`


def _hit(points, segments, sa, sb):
    """Segments sa and sb cross, touch or overlap (`segment_intersections`' test of a pair)."""
    ea0 = segments[sa, 0]
    ea1 = segments[sa, 1]
    eb0 = segments[sb, 0]
    eb1 = segments[sb, 1]
    n_shared = (ea0 == eb0) + (ea0 == eb1) + (ea1 == eb0) + (ea1 == eb1)
    if n_shared >= 2:  # duplicate segment
        return True
    if n_shared == 1:  # they fold onto each other
        if ea0 == eb0:
            ia, ib = 0, 0
        elif ea0 == eb1:
            ia, ib = 0, 1
        elif ea1 == eb0:
            ia, ib = 1, 0
        else:
            ia, ib = 1, 1
        sv = segments[sa, ia]
        oa = segments[sa, 1 - ia]
        ob = segments[sb, 1 - ib]
        u0 = points[oa, 0] - points[sv, 0]
        u1 = points[oa, 1] - points[sv, 1]
        w0 = points[ob, 0] - points[sv, 0]
        w1 = points[ob, 1] - points[sv, 1]
        return u0 * w1 - u1 * w0 == 0 and u0 * w0 + u1 * w1 > 0
    p10, p11 = points[ea0, 0], points[ea0, 1]
    q10, q11 = points[ea1, 0], points[ea1, 1]
    p20, p21 = points[eb0, 0], points[eb0, 1]
    q20, q21 = points[eb1, 0], points[eb1, 1]
    o1 = _orient_jit(p10, p11, q10, q11, p20, p21)
    o2 = _orient_jit(p10, p11, q10, q11, q20, q21)
    o3 = _orient_jit(p20, p21, q20, q21, p10, p11)
    o4 = _orient_jit(p20, p21, q20, q21, q10, q11)
    return o1 * o2 <= 0 and o3 * o4 <= 0


_hit_jit = _hit  # replaced by its compiled version in `build`


def crossings(points, segments, cs, dirty, out):
    """Fill ``out`` (P, 2) with the pairs (first < second) of segments that cross, touch or
    overlap, like `segment_intersections` (unsorted), and return how many; -1 if `out` is too
    small. Only pairs with a `dirty` segment are tested.

    A uniform grid of cell `cs`: each pair of segments whose boxes overlap is tested once, in
    the cell of the low corner of their boxes' intersection (a cell both cover)."""
    S = segments.shape[0]
    lo = np.empty((S, 2))
    hi = np.empty((S, 2))
    c0 = np.empty((S, 2), np.int64)
    c1 = np.empty((S, 2), np.int64)
    for s in range(S):
        for k in range(2):
            p = points[segments[s, 0], k]
            q = points[segments[s, 1], k]
            lo[s, k] = min(p, q)
            hi[s, k] = max(p, q)
            c0[s, k] = int(math.floor(lo[s, k] / cs))
            c1[s, k] = int(math.floor(hi[s, k] / cs))
    rmin = c0[:, 0].min()
    cmin = c0[:, 1].min()
    ncol = c1[:, 1].max() - cmin + 1
    ncell = np.empty(S, np.int64)
    total = 0
    for s in range(S):
        ncell[s] = (c1[s, 0] - c0[s, 0] + 1) * (c1[s, 1] - c0[s, 1] + 1)
        total += ncell[s]
    key = np.empty(total, np.int64)
    own = np.empty(total, np.int64)
    e = 0
    for s in range(S):
        for r in range(c0[s, 0], c1[s, 0] + 1):
            for c in range(c0[s, 1], c1[s, 1] + 1):
                key[e] = (r - rmin) * ncol + (c - cmin)
                own[e] = s
                e += 1
    nrow = c1[:, 0].max() - rmin + 1
    if nrow * ncol <= 4 * total + 1024:  # a counting sort by cell
        start = np.zeros(nrow * ncol + 1, np.int64)
        for e in range(total):
            start[key[e] + 1] += 1
        for q in range(nrow * ncol):
            start[q + 1] += start[q]
        order = np.empty(total, np.int64)
        for e in range(total):
            order[start[key[e]]] = e
            start[key[e]] += 1
    else:
        order = np.argsort(key, kind="mergesort")
    n = 0
    g0 = 0
    while g0 < total:
        g1 = g0 + 1
        kg = key[order[g0]]
        while g1 < total and key[order[g1]] == kg:
            g1 += 1
        cr = kg // ncol + rmin
        cc = kg % ncol + cmin
        for x in range(g0, g1):
            a = own[order[x]]
            for y in range(x + 1, g1):
                b = own[order[y]]
                if not (dirty[a] or dirty[b]):
                    continue
                if not (lo[a, 0] <= hi[b, 0] and lo[b, 0] <= hi[a, 0]):
                    continue
                if not (lo[a, 1] <= hi[b, 1] and lo[b, 1] <= hi[a, 1]):
                    continue
                # the cell of the boxes' low corner, where this pair is tested
                if max(c0[a, 0], c0[b, 0]) != cr or max(c0[a, 1], c0[b, 1]) != cc:
                    continue
                sa, sb = min(a, b), max(a, b)
                if _hit_jit(points, segments, sa, sb):
                    if n >= out.shape[0]:
                        return -1
                    out[n, 0] = sa
                    out[n, 1] = sb
                    n += 1
        g0 = g1
    return n


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first)."""
    global _orient_jit, _hit_jit
    _orient_jit = jit(_orient)
    _hit_jit = jit(_hit)
    return {"crossings": jit(crossings)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pts = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])
    segs = np.array([[0, 1], [2, 3]], np.int64)
    K["crossings"](pts, segs, 1.0, np.ones(2, bool), np.zeros((4, 2), np.int64))
