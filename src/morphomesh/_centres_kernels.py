"""Compiled twin (numba) of `_centres.near_centre_distance`; registered in `_kernels`."""

from __future__ import annotations

import math

import numpy as np


def _touches(ranks, r, c, o):
    """Pixel (r, c) shares an edge with a pixel of rank `o`."""
    H, W = ranks.shape
    return (
        (r > 0 and ranks[r - 1, c] == o)
        or (r < H - 1 and ranks[r + 1, c] == o)
        or (c > 0 and ranks[r, c - 1] == o)
        or (c < W - 1 and ranks[r, c + 1] == o)
    )


_touches_jit = _touches  # replaced by its compiled version in `build`


def near_pair_centres(pts, ranks, own, other, out):
    """`_centres.near_centre_distance`: distance to the nearest pixel centre of label `own` that
    shares an edge with one of `other` (per point), capped at 1."""
    H, W = ranks.shape
    for i in range(pts.shape[0]):
        f0 = int(math.floor(pts[i, 0]))
        f1 = int(math.floor(pts[i, 1]))
        best = 1.0
        for dd in range(4):
            r = f0 + dd // 2
            c = f1 + dd % 2
            if r < 0 or r >= H or c < 0 or c >= W or ranks[r, c] != own[i]:
                continue
            o = other[i]
            if _touches_jit(ranks, r, c, o):
                er = pts[i, 0] - r
                ec = pts[i, 1] - c
                best = min(best, er * er + ec * ec)  # squares: 1 is its own root
        out[i] = math.sqrt(best)


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helper they call first)."""
    global _touches_jit
    _touches_jit = jit(_touches)
    return {"near_pair_centres": jit(near_pair_centres)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    z = np.zeros(1, np.int64)
    K["near_pair_centres"](np.zeros((1, 2)), ras, z, z + 1, np.zeros(1))
