"""Contour pixel centres of a label along one neighbour: membership and the distance below 1 px
(shared by the PSLG's exact checks and the fidelity report)."""

from __future__ import annotations

import numpy as np

from ._kernels import kernels

__all__ = ["near_centre_distance", "pair_contour"]


def pair_contour(ranks: np.ndarray, r, c, own, other) -> np.ndarray:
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


def near_centre_distance(pts: np.ndarray, ranks: np.ndarray, own, other) -> np.ndarray:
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
            hit = pair_contour(ranks, r, c, own, other)
            er, ec = pts[:, 0] - r, pts[:, 1] - c
            dist = np.sqrt(er * er + ec * ec)
            best = np.where(hit, np.minimum(best, dist), best)
    return best
