"""Compiled twins (numba) of `_checks._far_from_centres` and `_checks._chord_badness`, and the
helpers `_areas_kernels` shares; registered in `_kernels`."""

from __future__ import annotations

import math

import numpy as np

from .._centres_kernels import _touches

_touches_jit = _touches  # replaced by its compiled version in `build`


def _point_segment(q0, q1, a0, a1, b0, b1):
    """`_checks._point_segment` of one point: the distance from q to segment ab, the projection
    parameter t and the cross product (ab × aq), in the numpy code's order of operations."""
    ab0 = b0 - a0
    ab1 = b1 - a1
    aq0 = q0 - a0
    aq1 = q1 - a1
    ll = ab0 * ab0 + ab1 * ab1
    t = (aq0 * ab0 + aq1 * ab1) / ll if ll > 0 else 0.0
    tc = min(max(t, 0.0), 1.0)
    return math.hypot(aq0 - tc * ab0, aq1 - tc * ab1), t, ab0 * aq1 - ab1 * aq0


_point_segment_jit = _point_segment  # replaced by its compiled version in `build`


def _worst(a0, a1, dr, dc, length, h, ranks, la, lb):
    """The largest distance, capped at 1, from the samples every <= h along the chord from
    (a0, a1) by (dr, dc) to the nearest contour pixel centre of either label (la along lb, lb
    along la): one pass of `_checks._far_from_centres`.

    Consecutive samples mostly share their four pixels around, whose contour flags are then
    kept; squared distances are compared and one square root taken at the end (the root is
    monotone and correctly rounded, so this is the largest of the per-sample roots)."""
    H, W = ranks.shape
    ns = int(math.ceil(length / h)) + 1
    den = max(ns - 1, 1)
    worst = 0.0
    c0 = -(1 << 62)
    c1 = 0
    flags = np.zeros(8, np.bool_)  # pixel dd of the cell is a contour pixel of la (0-3), lb (4-7)
    for k in range(ns):
        t = k / den
        p0 = a0 + t * dr
        p1 = a1 + t * dc
        f0 = int(math.floor(p0))
        f1 = int(math.floor(p1))
        if f0 != c0 or f1 != c1:
            c0 = f0
            c1 = f1
            for dd in range(4):
                r = f0 + dd // 2
                c = f1 + dd % 2
                inside = r >= 0 and r < H and c >= 0 and c < W
                flags[dd] = inside and ranks[r, c] == la and _touches_jit(ranks, r, c, lb)
                flags[4 + dd] = inside and ranks[r, c] == lb and _touches_jit(ranks, r, c, la)
        for which in range(2):
            best = 1.0
            for dd in range(4):
                if flags[4 * which + dd]:
                    er = p0 - (f0 + dd // 2)
                    ec = p1 - (f1 + dd % 2)
                    best = min(best, er * er + ec * ec)
            worst = max(worst, best)
    return math.sqrt(worst)


_worst_jit = _worst  # replaced by its compiled version in `build`


def far(a, b, ranks, la, lb, steps, bound, out):
    """Fill ``out`` like `pslg._far_from_centres`, chord by chord."""
    for q in range(a.shape[0]):
        dr = b[q, 0] - a[q, 0]
        dc = b[q, 1] - a[q, 1]
        length = math.sqrt(dr * dr + dc * dc)
        for s in range(steps.shape[0]):
            h = steps[s]
            worst = _worst_jit(a[q, 0], a[q, 1], dr, dc, length, h, ranks, la[q], lb[q])
            if not worst > bound - 0.5 * h:
                break
            if s == steps.shape[0] - 1:
                out[q] = True


def badness(pos, chk, i, j, tol, out):
    """Fill ``out`` like `_checks._chord_badness`: the worst excess of each chord i -> j over
    the check points of the steps it replaces (> 0 fails)."""
    for q in range(i.shape[0]):
        a0 = pos[i[q], 0]
        a1 = pos[i[q], 1]
        b0 = pos[j[q], 0]
        b1 = pos[j[q], 1]
        worst = 0.0
        for m in range(i[q], j[q]):
            bad = 0.0
            for c in range(3):
                dist, t, cr = _point_segment_jit(chk[m, c, 0], chk[m, c, 1], a0, a1, b0, b1)
                bad = max(bad, dist - tol)
                if c < 2:
                    side = 1.0 if c == 0 else -1.0
                    if t > 0 and t < 1 and side * cr < 0:
                        bad = max(bad, 1.0 + abs(cr))
            worst = max(worst, bad)
        out[q] = worst


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first)."""
    global _touches_jit, _point_segment_jit, _worst_jit
    _touches_jit = jit(_touches)
    _point_segment_jit = jit(_point_segment)
    _worst_jit = jit(_worst)
    return {"far": jit(far), "badness": jit(badness)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    one = np.ones(1, np.int64)
    out = np.zeros(1, bool)
    K["far"](pos[:1], pos[2:], ras, one, one - 1, np.array([0.25, 0.1, 0.04]), 1.0, out)
    K["badness"](pos, np.zeros((3, 3, 2)), one - 1, one + 1, 0.9, np.zeros(1))
