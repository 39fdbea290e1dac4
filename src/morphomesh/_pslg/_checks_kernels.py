"""Compiled twin (numba) of `_checks._far_from_centres`; registered in `_kernels`."""

from __future__ import annotations

import math

import numpy as np

from .._centres_kernels import _touches

_touches_jit = _touches  # replaced by its compiled version in `build`


def far(a, b, ranks, la, lb, steps, bound, out):
    """Fill ``out`` like `pslg._far_from_centres`, chord by chord."""
    H, W = ranks.shape
    for q in range(a.shape[0]):
        dr = b[q, 0] - a[q, 0]
        dc = b[q, 1] - a[q, 1]
        length = math.sqrt(dr * dr + dc * dc)
        for s in range(steps.shape[0]):
            h = steps[s]
            ns = int(math.ceil(length / h)) + 1
            den = max(ns - 1, 1)
            worst = 0.0
            for k in range(ns):
                t = k / den
                p0 = a[q, 0] + t * dr
                p1 = a[q, 1] + t * dc
                f0 = int(math.floor(p0))
                f1 = int(math.floor(p1))
                for which in range(2):
                    own = la[q] if which == 0 else lb[q]
                    other = lb[q] if which == 0 else la[q]
                    best = 1.0
                    for dd in range(4):
                        r = f0 + dd // 2
                        c = f1 + dd % 2
                        if r < 0 or r >= H or c < 0 or c >= W:
                            continue
                        if ranks[r, c] != own:
                            continue
                        if _touches_jit(ranks, r, c, other):
                            er = p0 - r
                            ec = p1 - c
                            best = min(best, math.sqrt(er * er + ec * ec))
                    worst = max(worst, best)
            if not worst > bound - 0.5 * h:
                break
            if s == steps.shape[0] - 1:
                out[q] = True


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helper they call first)."""
    global _touches_jit
    _touches_jit = jit(_touches)
    return {"far": jit(far)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    one = np.ones(1, np.int64)
    out = np.zeros(1, bool)
    K["far"](pos[:1], pos[2:], ras, one, one - 1, np.array([0.25, 0.1, 0.04]), 1.0, out)
