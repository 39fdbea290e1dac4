"""Exact checks of the chosen chords: distances, sides, and the 1-px bound to the contour
pixel centres of both labels of a chain."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._accel import kernels
from .._geometry import cross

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


def _chord_badness(d: _Dense, i: np.ndarray, j: np.ndarray, tol: float):
    """Exact check of chords i -> j over the steps they replace: (C,) worst excess, > 0 fails."""
    cnt = j - i
    rep = np.repeat(np.arange(len(i)), cnt)
    start = np.repeat(np.cumsum(cnt) - cnt, cnt)
    mm = i[rep] + (np.arange(len(rep)) - start)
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
    return np.maximum.reduceat(bad, np.r_[0, np.cumsum(cnt)[:-1]])


def _pair_contour(ranks: np.ndarray, r, c, own, other) -> np.ndarray:
    """Pixels (r, c), inside the image, of label `own` that share an edge with one of `other`:
    the contour pixels of `own` along its interface with `other`."""
    H, W = ranks.shape
    ok = (r >= 0) & (r < H) & (c >= 0) & (c < W)
    rc, cc = np.clip(r, 0, H - 1), np.clip(c, 0, W - 1)
    hit = ok & (ranks[rc, cc] == own)
    nb = np.zeros(len(r), bool)
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        r2, c2 = rc + dr, cc + dc
        inside = (r2 >= 0) & (r2 < H) & (c2 >= 0) & (c2 < W)
        nb |= inside & (ranks[np.clip(r2, 0, H - 1), np.clip(c2, 0, W - 1)] == other)
    return hit & nb


def _near_centre_distance(pts: np.ndarray, ranks: np.ndarray, own, other) -> np.ndarray:
    """Distance from each point to the nearest contour pixel centre of label `own` along its
    interface with `other` (per point), capped at 1.

    A centre closer than 1 px differs from the point by less than 1 in each coordinate, so it is
    one of the four integer points around it: four lookups replace a nearest-neighbour search.
    """
    K = kernels(len(pts))
    if K is not None:
        best = np.empty(len(pts))
        own = np.broadcast_to(np.asarray(own, np.int64), (len(pts),))
        other = np.broadcast_to(np.asarray(other, np.int64), (len(pts),))
        K["near_pair_centres"](
            pts, ranks, np.ascontiguousarray(own), np.ascontiguousarray(other), best
        )
        return best
    f = np.floor(pts).astype(np.int64)
    best = np.ones(len(pts))
    for dr in (0, 1):
        for dc in (0, 1):
            r, c = f[:, 0] + dr, f[:, 1] + dc
            hit = _pair_contour(ranks, r, c, own, other)
            er, ec = pts[:, 0] - r, pts[:, 1] - c
            dist = np.sqrt(er * er + ec * ec)
            best = np.where(hit, np.minimum(best, dist), best)
    return best


_FAR_STEPS = (0.25, 0.1, 0.04)


def _chord_samples(a: np.ndarray, b: np.ndarray, h: float):
    """Points every <= h along each chord a → b, both ends included, and their chord."""
    dr, dc = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    ns = np.ceil(np.sqrt(dr * dr + dc * dc) / h).astype(np.int64) + 1
    rep = np.repeat(np.arange(len(a)), ns)
    k = np.arange(len(rep)) - np.repeat(np.cumsum(ns) - ns, ns)
    t = k / np.repeat(np.maximum(ns - 1, 1), ns)
    pts = np.stack([a[rep, 0] + t * dr[rep], a[rep, 1] + t * dc[rep]], 1)
    return pts, rep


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
        pts, rep = _chord_samples(d.pos[i[cand]], d.pos[j[cand]], h)
        starts = np.flatnonzero(np.r_[True, rep[1:] != rep[:-1]])  # samples come per chord
        worst = np.zeros(len(cand))
        for own, other in ((0, 1), (1, 0)):
            dist = _near_centre_distance(pts, ranks, lab[cand[rep], own], lab[cand[rep], other])
            worst = np.maximum(worst, np.maximum.reduceat(dist, starts))
        unsure = worst > bound - 0.5 * h  # 1 (no centre within a pixel) is unsure too
        if h == _FAR_STEPS[-1]:
            far[cand[unsure]] = True
        cand = cand[unsure]
    return far
