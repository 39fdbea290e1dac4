"""Compiled twin (numba) of the per-candidate fields of `_candidates` (`_check_points`,
`_corner_pixels` and the weights of `_thin_arc`); registered in `_kernels`."""

from __future__ import annotations

import numpy as np


def _rank_at(ranks, r, c):
    """The rank of pixel (r, c), -1 outside the image."""
    H, W = ranks.shape
    if r < 0 or r >= H or c < 0 or c >= W:
        return -1
    return ranks[r, c]


_rank_at_jit = _rank_at  # replaced by its compiled version in `build`


def dense_fields(pos, edge_of, is_mid, left, right, end, saddle_end, direction, steps, ranks,
                 thin, use_thin, thin_factor, chk, corner, weight):  # fmt: skip
    """Fill ``chk`` (n, 3, 2), ``corner`` (n, 2) and ``weight`` (n,) like `_check_points`,
    `_corner_pixels` and `_thin_arc` (its step weights), candidate by candidate."""
    n = pos.shape[0]
    for m in range(n):
        e = edge_of[m]
        weight[m] = 1.0
        if e < 0:  # a closing point: its checks are itself
            for c in range(3):
                chk[m, c, 0] = pos[m, 0]
                chk[m, c, 1] = pos[m, 1]
            continue
        chk[m, 0, 0] = left[e, 0]
        chk[m, 0, 1] = left[e, 1]
        chk[m, 1, 0] = right[e, 0]
        chk[m, 1, 1] = right[e, 1]
        if is_mid[m] and saddle_end[e]:
            chk[m, 2, 0] = end[e, 0]
            chk[m, 2, 1] = end[e, 1]
        else:
            nx = min(m + 1, n - 1)
            chk[m, 2, 0] = pos[nx, 0]
            chk[m, 2, 1] = pos[nx, 1]
        s0 = steps[direction[e], 0]
        s1 = steps[direction[e], 1]
        for c in range(2):
            r = left[e, 0] if c == 0 else right[e, 0]
            q = left[e, 1] if c == 0 else right[e, 1]
            own = _rank_at_jit(ranks, r, q)
            ahead = _rank_at_jit(ranks, r + s0, q + s1)
            behind = _rank_at_jit(ranks, r - s0, q - s1)
            corner[m, c] = ahead != own or behind != own
        if use_thin and (thin[left[e, 0], left[e, 1]] or thin[right[e, 0], right[e, 1]]):
            weight[m] = thin_factor


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helper they call first)."""
    global _rank_at_jit
    _rank_at_jit = jit(_rank_at)
    return {"dense_fields": jit(dense_fields)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.5, -0.5], [0.5, 0.0], [0.5, 0.5]])
    edge = np.array([0, 0, -1], np.int64)
    px = np.array([[1, 0]], np.int64)
    steps = np.array([[0, 1], [1, 0], [0, -1], [-1, 0]], np.int64)
    ranks = np.zeros((2, 2), np.int32)
    ranks[1:] = 1
    mid = np.array([False, True, False])
    K["dense_fields"](pos, edge, mid, px, px - 1, pos[2:], np.zeros(1, bool), np.zeros(1, np.int8),
                      steps, ranks, np.zeros((2, 2), bool), True, 2.0, np.zeros((3, 3, 2)),
                      np.zeros((3, 2), bool), np.zeros(3))  # fmt: skip
