"""Compiled twin (numba) of the report's triangle quality (`_quality.measure_quality`);
registered in `_kernels`: ``quality``, the smallest angle's sides, radius ratio and area of every
triangle."""

from __future__ import annotations

import math

import numpy as np


def quality(pts, tri, k_min, sin_cos, rr, area):
    """`_quality.measure_quality` per triangle: the vertex opposite the shortest edge (`k_min`), the
    |cross| and dot products of the two edges there (the smallest angle is their atan2, left
    to numpy, whose atan2 is not libm's to the last bit), the radius ratio and the signed
    area."""
    for t in range(tri.shape[0]):
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        # edges opposite vertices 0, 1, 2 and their squared lengths
        e00 = pts[c, 0] - pts[b, 0]
        e01 = pts[c, 1] - pts[b, 1]
        e10 = pts[a, 0] - pts[c, 0]
        e11 = pts[a, 1] - pts[c, 1]
        e20 = pts[b, 0] - pts[a, 0]
        e21 = pts[b, 1] - pts[a, 1]
        l0 = e00 * e00 + e01 * e01
        l1 = e10 * e10 + e11 * e11
        l2 = e20 * e20 + e21 * e21
        k = 0
        if l1 < l0:
            k = 1
        if l2 < (l1 if k == 1 else l0):
            k = 2
        k_min[t] = k
        v = tri[t, k]
        p = tri[t, (k + 1) % 3]
        q = tri[t, (k + 2) % 3]
        u0 = pts[p, 0] - pts[v, 0]
        u1 = pts[p, 1] - pts[v, 1]
        w0 = pts[q, 0] - pts[v, 0]
        w1 = pts[q, 1] - pts[v, 1]
        sin_cos[t, 0] = abs(u0 * w1 - u1 * w0)
        sin_cos[t, 1] = u0 * w0 + u1 * w1
        s0 = pts[b, 0] - pts[a, 0]
        s1 = pts[b, 1] - pts[a, 1]
        d0 = pts[c, 0] - pts[a, 0]
        d1 = pts[c, 1] - pts[a, 1]
        ar = 0.5 * (s0 * d1 - s1 * d0)
        area[t] = ar
        la = math.sqrt(l0)
        lb = math.sqrt(l1)
        lc = math.sqrt(l2)
        half = 0.5 * (la + lb + lc)
        r_in = abs(ar) / max(half, 1e-300)
        r_out = la * lb * lc / max(4 * abs(ar), 1e-300)
        rr[t] = 2 * r_in / max(r_out, 1e-300)


def build(jit) -> dict:
    """This module's kernel, compiled by `jit`."""
    return {"quality": jit(quality)}


def smoke(K: dict) -> None:
    """Call the kernel once on tiny inputs of the types the report passes (compiles it)."""
    pts = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    tri1 = np.array([[0, 1, 2]], np.int64)
    K["quality"](pts, tri1, np.zeros(1, np.int64), np.zeros((1, 2)), np.zeros(1), np.zeros(1))
