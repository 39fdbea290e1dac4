"""Compiled twin (numba) of `_coarsen._round`, one round of vertex removal; registered in
`_kernels`."""

from __future__ import annotations

import math

import numpy as np


def _max_cos3(ax, ay, bx, by, cx, cy):
    """`_coarsen._max_cos3` (= `triangulate._max_cos`) of one triangle."""
    e0x, e0y = cx - bx, cy - by
    e1x, e1y = ax - cx, ay - cy
    e2x, e2y = bx - ax, by - ay
    l0 = e0x * e0x + e0y * e0y
    l1 = e1x * e1x + e1y * e1y
    l2 = e2x * e2x + e2y * e2y
    c0 = -(e1x * e2x + e1y * e2y) / math.sqrt(max(l1 * l2, 1e-300))
    c1 = -(e2x * e0x + e2y * e0y) / math.sqrt(max(l2 * l0, 1e-300))
    c2 = -(e0x * e1x + e0y * e1y) / math.sqrt(max(l0 * l1, 1e-300))
    c = max(max(c0, c1), c2)
    if not (e2x * (-e1y) - e2y * (-e1x) > 0):
        c = 2.0
    return c


_max_cos3_jit = _max_cos3  # replaced by its compiled version in `build`


def _emit(new, n_new, tris, count):
    """Copy the first `count` triangles of ``tris[0]`` to ``new`` from row `n_new`; returns
    the next free row."""
    for q in range(count):
        for z in range(3):
            new[n_new, z] = tris[0, q, z]
        n_new += 1
    return n_new


_emit_jit = _emit  # replaced by its compiled version in `build`


def _best_triangulations(P, poly, max_edge, max_area, best_out, tris_out):
    """`_coarsen._best_triangulations` of polygons of one size, into the out arrays."""
    m, k = poly.shape
    inf = 3.0
    best = np.empty((k, k))
    choice = np.zeros((k, k), np.int64)
    stack_i = np.empty(k, np.int64)
    stack_j = np.empty(k, np.int64)
    for p in range(m):
        cap2 = max_edge[p] * max_edge[p]
        for i in range(k):
            for j in range(k):
                best[i, j] = inf
        for i in range(k - 1):
            best[i, i + 1] = -inf
        for g in range(2, k):
            for i in range(k - g):
                j = i + g
                vi, vj = poly[p, i], poly[p, j]
                xi, yi, xj, yj = P[vi, 0], P[vi, 1], P[vj, 0], P[vj, 1]
                dx, dy = xi - xj, yi - yj
                diag = (i == 0 and j == k - 1) or dx * dx + dy * dy <= cap2
                bv = inf
                bm = i + 1
                for mm in range(i + 1, j):
                    vm = poly[p, mm]
                    xm, ym = P[vm, 0], P[vm, 1]
                    c = _max_cos3_jit(xi, yi, xm, ym, xj, yj)
                    area = 0.5 * ((xm - xi) * (yj - yi) - (ym - yi) * (xj - xi))
                    if area > max_area or not diag:
                        c = inf
                    val = max(max(best[i, mm], best[mm, j]), c)
                    if val < bv:
                        bv = val
                        bm = mm
                best[i, j] = bv
                choice[i, j] = bm
        best_out[p] = best[0, k - 1]
        stack_i[0] = 0
        stack_j[0] = k - 1
        top = 1
        for t in range(k - 2):
            top -= 1
            i, j = stack_i[top], stack_j[top]
            mm = choice[i, j]
            tris_out[p, t, 0] = poly[p, i]
            tris_out[p, t, 1] = poly[p, mm]
            tris_out[p, t, 2] = poly[p, j]
            if mm - i >= 2:
                stack_i[top], stack_j[top] = i, mm
                top += 1
            if j - mm >= 2:
                stack_i[top], stack_j[top] = mm, j
                top += 1


_best_triangulations_jit = _best_triangulations  # replaced by its compiled version in `build`


def coarsen_round(pts, tri, free, h, max_edge, cos_q, max_area, max_ring, seg_nb, gone,
                          dead, new, tried):  # fmt: skip
    """One round of `_coarsen._round`: fills `gone` (vertices), `dead` (triangles), the first
    rows of `new` and `tried` (the vertices picked and tested); returns how many new
    triangles."""
    n = pts.shape[0]
    T = tri.shape[0]
    deg = np.zeros(n, np.int64)
    for t in range(T):
        for q in range(3):
            deg[tri[t, q]] += 1
    pri = np.empty(n)
    for v in range(n):
        pri[v] = h[v] if (free[v] and deg[v] <= max_ring) else -1.0
    lose = np.zeros(n, np.bool_)
    for v in range(n):
        lose[v] = pri[v] < 0
    for t in range(T):
        for q in range(3):
            v, a, b = tri[t, q], tri[t, (q + 1) % 3], tri[t, (q + 2) % 3]
            if pri[a] >= pri[v] or pri[b] >= pri[v]:
                lose[v] = True
    # the corners of the picked vertices, grouped by vertex, in triangle order
    start = np.zeros(n + 1, np.int64)
    for t in range(T):
        for q in range(3):
            v = tri[t, q]
            if not lose[v]:
                start[v + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:n].copy()
    ca = np.empty(start[n], np.int64)
    cb = np.empty(start[n], np.int64)
    ct = np.empty(start[n], np.int64)
    for t in range(T):
        for q in range(3):
            v = tri[t, q]
            if not lose[v]:
                ca[fill[v]] = tri[t, (q + 1) % 3]
                cb[fill[v]] = tri[t, (q + 2) % 3]
                ct[fill[v]] = t
                fill[v] += 1
    poly = np.empty((1, max_ring + 1), np.int64)
    half = np.empty((2, max_ring), np.int64)
    cap = np.empty(1)
    best = np.empty(1)
    best2 = np.empty(1)
    tris = np.empty((1, max_ring - 1, 3), np.int64)
    tris2 = np.empty((1, max_ring - 2, 3), np.int64)
    n_new = 0
    for v in range(n):
        s0, k = start[v], start[v + 1] - start[v]
        if lose[v] or k == 0:
            continue
        tried[v] = True
        ref = ca[s0]
        opening = -1
        for c in range(s0, s0 + k):
            ref = min(ref, ca[c])
            follows = False
            for c2 in range(s0, s0 + k):
                if cb[c2] == ca[c]:
                    follows = True
            if not follows:
                opening = c
        # the ring from its smallest neighbour (an open ring from its start), each corner
        # followed by the one whose a is its b
        cur = ca[opening] if opening >= 0 else ref
        for step in range(k):
            poly[0, step] = cur
            for c in range(s0, s0 + k):
                if ca[c] == cur:
                    cur = cb[c]
                    break
        cap[0] = max_edge[v]
        m = k
        if opening >= 0:  # on the border: the open ring, if it ends at both neighbours
            poly[0, k] = cur
            m = k + 1
            e0, e1 = poly[0, 0], poly[0, k]
            if seg_nb[v, 0] < 0 or not (
                (e0 == seg_nb[v, 0] and e1 == seg_nb[v, 1])
                or (e0 == seg_nb[v, 1] and e1 == seg_nb[v, 0])
            ):
                continue
        if opening >= 0 or seg_nb[v, 0] < 0:  # one polygon: the open ring or the whole one
            if m < 3:  # an open star of one triangle: nothing to triangulate again
                continue
            _best_triangulations_jit(pts, poly[:, :m], cap, max_area, best, tris[:, : m - 2])
            if best[0] <= cos_q:
                gone[v] = True
                n_new = _emit_jit(new, n_new, tris, m - 2)
            continue
        # inside a segment: the ring from each neighbour along it to the other, each closed
        # by the merged subsegment
        pa = pb = -1
        for step in range(k):
            if poly[0, step] == seg_nb[v, 0]:
                pa = step
            if poly[0, step] == seg_nb[v, 1]:
                pb = step
        if pa < 0 or pb < 0:
            continue
        la = (pb - pa + k) % k + 1
        lb = (pa - pb + k) % k + 1
        if la < 3 or lb < 3:
            continue
        for step in range(la):
            half[0, step] = poly[0, (pa + step) % k]
        for step in range(lb):
            half[1, step] = poly[0, (pb + step) % k]
        _best_triangulations_jit(pts, half[0:1, :la], cap, max_area, best, tris[:, : la - 2])
        _best_triangulations_jit(pts, half[1:2, :lb], cap, max_area, best2, tris2[:, : lb - 2])
        if max(best[0], best2[0]) <= cos_q:
            gone[v] = True
            n_new = _emit_jit(new, n_new, tris, la - 2)
            n_new = _emit_jit(new, n_new, tris2, lb - 2)
    for t in range(T):
        dead[t] = gone[tri[t, 0]] or gone[tri[t, 1]] or gone[tri[t, 2]]
    return n_new


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first)."""
    global _max_cos3_jit, _emit_jit, _best_triangulations_jit
    _max_cos3_jit = jit(_max_cos3)
    _emit_jit = jit(_emit)
    _best_triangulations_jit = jit(_best_triangulations)
    return {"coarsen_round": jit(coarsen_round)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pts = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2]], np.int64)
    no = np.zeros(4, bool)
    K["coarsen_round"](pts, tri, no, np.ones(4), np.ones(4), 0.88, np.inf, 12,
                       np.full((4, 2), -1, np.int64), no.copy(), no[:2].copy(),
                       np.zeros((2, 3), np.int64), no.copy())  # fmt: skip
