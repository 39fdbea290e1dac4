"""Compiled twins (numba) of `_areas._chord_room` and `_areas._centres_within`; registered in
`_kernels`."""

from __future__ import annotations

import math

import numpy as np

from . import _checks_kernels as _ck

_point_segment_jit = _ck._point_segment  # replaced by its compiled version in `build`
_worst_jit = _ck._worst


def room(pos, chk, i, j, tol, levels, ranks, la, lb, steps, out):
    """Fill ``out`` like `_areas._chord_room`: the room of each chord i -> j, the largest of
    `levels` (decreasing) under its distance bound at which the chord stays within ``1 - r``
    of the contour pixel centres of both its labels (`_checks._far_from_centres`), 0 if none.

    The far check's sample passes do not depend on the bound: each runs once per chord and
    serves every level (the numpy code runs them again for each)."""
    n_steps = steps.shape[0]
    worst = np.empty(n_steps)
    for q in range(i.shape[0]):
        a0 = pos[i[q], 0]
        a1 = pos[i[q], 1]
        b0 = pos[j[q], 0]
        b1 = pos[j[q], 1]
        haus = 0.0
        near = math.inf
        for m in range(i[q], j[q]):
            for c in range(3):
                dist, _, _ = _point_segment_jit(chk[m, c, 0], chk[m, c, 1], a0, a1, b0, b1)
                haus = max(haus, dist)
                if c < 2:
                    near = min(near, dist)
        rm = min(min(tol - haus, near), levels[0])
        dr = b0 - a0
        dc = b1 - a1
        length = math.sqrt(dr * dr + dc * dc)
        done = 0  # the sample passes computed so far
        level = 0.0
        for v in range(levels.shape[0]):
            r = levels[v]
            if not rm >= r:
                continue
            far = False
            if j[q] - i[q] > 1:  # a single step stays near its own pixels
                bound = 1.0 - r
                for s in range(n_steps):
                    if s >= done:
                        worst[s] = _worst_jit(a0, a1, dr, dc, length, steps[s], ranks, la[q], lb[q])
                        done = s + 1
                    if not worst[s] > bound - 0.5 * steps[s]:
                        break
                    if s == n_steps - 1:
                        far = True
            if not far:
                level = r
                break
        out[q] = level


def centres_within(verts, segs, reach, out):
    """Fill ``out`` like `_areas._centres_within`: a pixel centre lies within `reach` of the
    segment (its samples every 1/2 px, rounded)."""
    for s in range(segs.shape[0]):
        a0 = verts[segs[s, 0], 0]
        a1 = verts[segs[s, 0], 1]
        b0 = verts[segs[s, 1], 0]
        b1 = verts[segs[s, 1], 1]
        d0 = b0 - a0
        d1 = b1 - a1
        ns = int(math.ceil(math.hypot(d0, d1) / 0.5)) + 1
        den = max(ns - 1, 1)
        for k in range(ns):
            t = k / den
            q0 = np.rint(a0 + t * d0)
            q1 = np.rint(a1 + t * d1)
            dist, _, _ = _point_segment_jit(q0, q1, a0, a1, b0, b1)
            if dist <= reach[s] + 1e-9:
                out[s] = True
                break


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first, shared with
    `_checks_kernels`)."""
    global _point_segment_jit, _worst_jit
    _point_segment_jit = jit(_ck._point_segment)
    _worst_jit = jit(_ck._worst)
    return {"room": jit(room), "centres_within": jit(centres_within)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    one = np.ones(1, np.int64)
    levels = np.array([0.25, 0.15, 0.08, 0.04, 0.015])
    K["room"](pos, np.zeros((3, 3, 2)), one - 1, one + 1, 0.9, levels, ras, one, one - 1,
              np.array([0.25, 0.1, 0.04]), np.zeros(1))  # fmt: skip
    segs = np.array([[0, 2]], np.int64)
    K["centres_within"](pos, segs, np.array([0.1]), np.zeros(1, bool))
