"""Exact checks of the chosen chords: distances, sides, and the 1-px bound to the contour
pixel centres of both labels of a chain."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._centres import near_centre_distance
from .._geometry import cross, sample_segments
from .._kernels import kernels

if TYPE_CHECKING:
    from ._candidates import _Dense


def _point_segment(q, a, b):
    """Distance from q to segment ab, the projection parameter t, and the cross product."""
    ab = b - a
    aq = q - a
    ll = (ab * ab).sum(-1)
    t = np.where(ll > 0, (aq * ab).sum(-1) / np.where(ll > 0, ll, 1.0), 0.0)
    tc = np.clip(t, 0.0, 1.0)
    diff = aq - tc[..., None] * ab
    return np.hypot(diff[..., 0], diff[..., 1]), t, cross(ab, aq)


def _replaced_steps(i: np.ndarray, j: np.ndarray):
    """The steps m -> m + 1 that chords i -> j replace, chord after chord: each step's chord,
    the step's start m, and where each chord's steps begin (for ``reduceat``)."""
    cnt = j - i
    rep = np.repeat(np.arange(len(i)), cnt)
    first = np.cumsum(cnt) - cnt
    mm = i[rep] + (np.arange(len(rep)) - np.repeat(first, cnt))
    return rep, mm, first


def _chord_badness(d: _Dense, i: np.ndarray, j: np.ndarray, tol: float):
    """Exact check of chords i -> j over the steps they replace: (C,) worst excess, > 0 fails."""
    K = kernels(int(np.sum(j - i)) if len(i) else 0)
    if K is not None:
        out = np.zeros(len(i))
        if len(i):
            K["badness"](d.pos, d.chk, _int64(i), _int64(j), float(tol), out)
        return out
    rep, mm, first = _replaced_steps(i, j)
    a = d.pos[i[rep]]
    b = d.pos[j[rep]]
    bad = np.zeros(len(mm))
    for c, side in ((0, 1.0), (1, -1.0), (2, 0.0)):
        dist, t, cr = _point_segment(d.chk[mm, c], a, b)
        bad = np.maximum(bad, dist - tol)
        if side != 0:
            inside = (t > 0) & (t < 1)
            wrong = inside & (side * cr < 0)
            bad = np.where(wrong, np.maximum(bad, 1.0 + np.abs(cr)), bad)
    if len(i) == 0:
        return np.zeros(0)
    return np.maximum.reduceat(bad, first)


def _int64(a) -> np.ndarray:
    """`a` as a contiguous int64 array (what the kernels take)."""
    return np.ascontiguousarray(a, dtype=np.int64)


_FAR_STEPS = (0.25, 0.1, 0.04)


def _far_from_centres(d: _Dense, i, j, ranks, chain_ranks, bound: float = 1.0) -> np.ndarray:
    """Chords with a point 1 px or more from every contour pixel centre of one of its labels.

    The contour pixels of label a along chain (a, b) are the pixels of a sharing an edge with a
    pixel of b. Distance to a point set is 1-Lipschitz along the chord, so a chord sampled every
    h with all samples closer than ``1 - h/2`` is closer than 1 everywhere. A coarse pass
    (h = 1/4) clears half the chords, h = 1/10 nearly all the rest, h = 1/25 decides.
    """
    far = np.zeros(len(i), bool)
    cand = np.flatnonzero(j - i > 1)  # a single step stays within 0.8 px of its own pixels
    lab = chain_ranks[d.chain_of[i]] if len(i) else np.zeros((0, 2), np.int64)
    K = kernels(8 * len(cand))
    if K is not None:
        if len(cand):
            a, b = d.pos[i[cand]], d.pos[j[cand]]
            steps = np.asarray(_FAR_STEPS)
            out = np.zeros(len(cand), bool)
            la = np.ascontiguousarray(lab[cand, 0], dtype=np.int64)
            lb = np.ascontiguousarray(lab[cand, 1], dtype=np.int64)
            K["far"](a, b, ranks, la, lb, steps, float(bound), out)
            far[cand] = out
        return far
    for h in _FAR_STEPS:
        if len(cand) == 0:
            break
        pts, rep = sample_segments(d.pos[i[cand]], d.pos[j[cand]], h)
        starts = np.flatnonzero(np.r_[True, rep[1:] != rep[:-1]])  # samples come per chord
        worst = np.zeros(len(cand))
        for own, other in ((0, 1), (1, 0)):
            dist = near_centre_distance(pts, ranks, lab[cand[rep], own], lab[cand[rep], other])
            worst = np.maximum(worst, np.maximum.reduceat(dist, starts))
        unsure = worst > bound - 0.5 * h  # 1 (no centre within a pixel) is unsure too
        if h == _FAR_STEPS[-1]:
            far[cand[unsure]] = True
        cand = cand[unsure]
    return far
