"""Compiled twin (numba) of `_triangulate._smooth`, one round of guarded smoothing; registered
in `_kernels`."""

from __future__ import annotations

import numpy as np

from ._coarsen_kernels import _max_cos3

_max_cos3_jit = _max_cos3  # replaced by its compiled version in `build`


def _tri_max_cos(P, i0, i1, i2):
    """`triangulate._max_cos` of one triangle."""
    return _max_cos3_jit(P[i0, 0], P[i0, 1], P[i1, 0], P[i1, 1], P[i2, 0], P[i2, 1])


_tri_max_cos_jit = _tri_max_cos  # replaced by its compiled version in `build`


def smooth(pts, tri, a, b, fixed, deg, cos_q, out):
    """One round of `triangulate._smooth` (guarded Laplacian smoothing) into ``out``."""
    n = pts.shape[0]
    s1 = np.zeros((n, 2))
    s2 = np.zeros((n, 2))
    for k in range(2):
        for i in range(a.shape[0]):
            s1[a[i], k] += pts[b[i], k]
        for i in range(a.shape[0]):
            s2[b[i], k] += pts[a[i], k]
    target = np.empty_like(pts)
    for v in range(n):
        for k in range(2):
            target[v, k] = pts[v, k] if fixed[v] else (s1[v, k] + s2[v, k]) / deg[v]
    mc = _tri_max_cos_jit
    T = tri.shape[0]
    before = np.full(n, -1.0)
    after = np.full(n, -1.0)
    c_before = np.empty(T)
    for t in range(T):
        c = mc(pts, tri[t, 0], tri[t, 1], tri[t, 2])
        c_before[t] = c
        for v in (tri[t, 0], tri[t, 1], tri[t, 2]):
            before[v] = max(before[v], c)
        c = mc(target, tri[t, 0], tri[t, 1], tri[t, 2])
        for v in (tri[t, 0], tri[t, 1], tri[t, 2]):
            after[v] = max(after[v], c)
    move = np.zeros(n, np.bool_)
    for v in range(n):
        move[v] = not fixed[v] and after[v] <= max(before[v], cos_q)
        for k in range(2):
            out[v, k] = target[v, k] if move[v] else pts[v, k]
    bad = np.zeros(T, np.bool_)
    while True:
        any_bad = False
        for t in range(T):
            bad[t] = mc(out, tri[t, 0], tri[t, 1], tri[t, 2]) > max(c_before[t], cos_q)
            any_bad = any_bad or bad[t]
        if not any_bad:
            break
        for t in range(T):
            if bad[t]:
                for v in (tri[t, 0], tri[t, 1], tri[t, 2]):
                    if move[v]:
                        move[v] = False
                        out[v, 0] = pts[v, 0]
                        out[v, 1] = pts[v, 1]


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first)."""
    global _max_cos3_jit, _tri_max_cos_jit
    _max_cos3_jit = jit(_max_cos3)
    _tri_max_cos_jit = jit(_tri_max_cos)
    return {"smooth": jit(smooth)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pts = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2]], np.int64)
    K["smooth"](pts, tri, tri.ravel(), tri[:, [1, 2, 0]].ravel(), np.zeros(4, bool),
                np.ones(4, np.int64), np.float64(0.88), np.zeros((4, 2)))  # fmt: skip
