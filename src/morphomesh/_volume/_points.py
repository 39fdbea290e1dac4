"""Interior points of a volume: a seeded hit-and-run walk with repulsion in each label (§2.7 in
3D).

From the current point x a random direction is drawn (uniform on the sphere, in physical space)
and the walk moves to a uniform point of the chord of that line through x inside the label's
voxels (the connected piece of the line that holds x: the walk stays uniform in the label). A
point is kept when it lies at least the repulsion distance θ from every kept point of any label
(θ/f in the label's thin zones) and at least β·θ from the label's boundary (the voxel faces
between it and another label or the box side), measured with the Euclidean distance transform in
physical units. A background grid of cell θ/(f√3) holds at most one kept point per cell, so each
repulsion test looks at a few cells. A walk stops after a run of rejections (saturation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage as ndi

__all__ = ["VolumePoints", "volume_interior_points", "volume_thin_zones"]


@dataclass(frozen=True, eq=False)
class VolumePoints:
    """Points spread inside each label of a volume.

    Attributes
    ----------
    points : (Q, 3) ndarray of float64
        (plane, row, col) voxel coordinates.
    rank : (Q,) ndarray of int32
        The rank of the label each point lies in.
    thin : (Q,) ndarray of bool
        The point lies in a thin zone (placed at the denser spacing).
    """

    points: np.ndarray
    rank: np.ndarray
    thin: np.ndarray

    def __len__(self) -> int:
        return len(self.points)


def volume_thin_zones(ranks: np.ndarray, radius: float, voxel_size=(1.0, 1.0, 1.0)) -> np.ndarray:
    """P(ℓ) = ℓ \\ (ℓ ∘ B(r)) for every label at once, in physical units.

    The opening of label ℓ by the ball of radius r is the union of the balls of radius r whose
    centres are at least r from every other label: the dilation of {d_ℓ ≥ r} by B(r), with d_ℓ
    the distance to the label's complement. One distance transform of the complement per label
    (on its bounding box, grown by r), one of the eroded set.

    Returns
    -------
    thin : (P, R, C) ndarray of bool
    """
    ranks = np.asarray(ranks)
    vs = np.asarray(voxel_size, float)
    thin = np.zeros(ranks.shape, bool)
    grow = np.ceil(radius / vs).astype(int) + 1
    labels = ranks + 1  # find_objects wants positive labels
    for lab, sl in enumerate(ndi.find_objects(labels)):
        if sl is None:
            continue
        big = tuple(
            slice(max(s.start - g, 0), min(s.stop + g, n))
            for s, g, n in zip(sl, grow, ranks.shape)
        )
        region = ranks[big] == lab
        # the box's sides do not make a region thin: pad by reflection
        pad = [(g, g) for g in grow]
        reg = np.pad(region, pad, mode="reflect")
        d = ndi.distance_transform_edt(reg, sampling=vs)
        core = d >= radius
        if core.any():
            opened = ndi.distance_transform_edt(~core, sampling=vs) <= radius
        else:
            opened = np.zeros_like(core)
        inner = tuple(slice(g, -g) for g in grow)
        thin[big] |= region & ~opened[inner]
    return thin


def _kernels():
    from numba import njit

    @njit(cache=True)
    def walk(inside, dist, thin_mask, theta, beta, factor, vs, seed, n_walkers, max_fail,
             grid_cell, out, out_thin, n_out, cell_pts, gdims):
        """Hit-and-run walks in the voxels where inside is True (one label)."""
        np.random.seed(seed)
        P, R, C = inside.shape
        # starting points: random voxels of the label
        idx = np.flatnonzero(inside.ravel())
        if idx.shape[0] == 0:
            return n_out
        step = 0.5 * min(vs[0], min(vs[1], vs[2]))
        for w in range(n_walkers):
            v = idx[np.random.randint(idx.shape[0])]
            x0 = (v // (R * C)) * vs[0]
            x1 = ((v // C) % R) * vs[1]
            x2 = (v % C) * vs[2]
            fails = 0
            while fails < max_fail:
                # direction uniform on the sphere
                d0 = np.random.normal()
                d1 = np.random.normal()
                d2 = np.random.normal()
                nd = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                if nd == 0:
                    continue
                d0 /= nd
                d1 /= nd
                d2 /= nd
                # the chord through x: march both ways while inside
                t_hi = 0.0
                while True:
                    t = t_hi + step
                    i = int(round((x0 + t * d0) / vs[0]))
                    j = int(round((x1 + t * d1) / vs[1]))
                    k = int(round((x2 + t * d2) / vs[2]))
                    if i < 0 or j < 0 or k < 0 or i >= P or j >= R or k >= C or not inside[i, j, k]:
                        break
                    t_hi = t
                t_lo = 0.0
                while True:
                    t = t_lo - step
                    i = int(round((x0 + t * d0) / vs[0]))
                    j = int(round((x1 + t * d1) / vs[1]))
                    k = int(round((x2 + t * d2) / vs[2]))
                    if i < 0 or j < 0 or k < 0 or i >= P or j >= R or k >= C or not inside[i, j, k]:
                        break
                    t_lo = t
                t = t_lo + (t_hi - t_lo) * np.random.random()
                x0 += t * d0
                x1 += t * d1
                x2 += t * d2
                i = int(round(x0 / vs[0]))
                j = int(round(x1 / vs[1]))
                k = int(round(x2 / vs[2]))
                if i < 0 or j < 0 or k < 0 or i >= P or j >= R or k >= C or not inside[i, j, k]:
                    fails += 1
                    continue
                th = thin_mask[i, j, k]
                sp = theta / factor if th else theta
                if dist[i, j, k] < beta * sp:
                    fails += 1
                    continue
                # repulsion against every kept point (the grid is shared by all labels)
                g0 = int((x0 + 0.5 * vs[0]) // grid_cell)
                g1 = int((x1 + 0.5 * vs[1]) // grid_cell)
                g2 = int((x2 + 0.5 * vs[2]) // grid_cell)
                reach = int(math.ceil(theta / grid_cell))
                ok = True
                for a in range(max(g0 - reach, 0), min(g0 + reach, gdims[0] - 1) + 1):
                    for b in range(max(g1 - reach, 0), min(g1 + reach, gdims[1] - 1) + 1):
                        for c in range(max(g2 - reach, 0), min(g2 + reach, gdims[2] - 1) + 1):
                            q = cell_pts[(a * gdims[1] + b) * gdims[2] + c]
                            if q < 0:
                                continue
                            e0 = out[q, 0] - x0
                            e1 = out[q, 1] - x1
                            e2 = out[q, 2] - x2
                            lim = theta / factor if (out_thin[q] or th) else theta
                            if e0 * e0 + e1 * e1 + e2 * e2 < lim * lim:
                                ok = False
                                break
                        if not ok:
                            break
                    if not ok:
                        break
                cell = (g0 * gdims[1] + g1) * gdims[2] + g2
                if not ok or cell_pts[cell] >= 0 or n_out >= out.shape[0]:
                    fails += 1
                    continue
                out[n_out, 0] = x0
                out[n_out, 1] = x1
                out[n_out, 2] = x2
                out_thin[n_out] = th
                cell_pts[cell] = n_out
                n_out += 1
                fails = 0
        return n_out

    return walk


_WALK = None


def volume_interior_points(
    ranks: np.ndarray,
    *,
    spacing: float,
    seed: int = 0,
    voxel_size=(1.0, 1.0, 1.0),
    avoid_factor: float = 0.8,
    thin=None,
    thin_factor: float = 2.0,
    walkers: int = 8,
    max_fail: int = 400,
) -> VolumePoints:
    """Interior points of every label of a rank volume (see the module docstring).

    Parameters
    ----------
    ranks : (P, R, C) ndarray of int
    spacing : float
        θ, the repulsion distance, in physical units.
    voxel_size : (3,) floats
        (dz, dy, dx).
    thin : (P, R, C) ndarray of bool, optional
        Thin zones, where θ/f is used.
    """
    global _WALK
    if _WALK is None:
        _WALK = _kernels()
    ranks = np.asarray(ranks)
    vs = np.asarray(voxel_size, np.float64)
    if thin is None:
        thin = np.zeros(ranks.shape, bool)
    extent = np.array(ranks.shape) * vs
    # one kept point per grid cell: the cell's diagonal is the smallest repulsion distance
    cell = spacing / thin_factor / math.sqrt(3.0)
    gdims = np.maximum(np.ceil((extent + vs) / cell).astype(np.int64) + 1, 1)
    cell_pts = np.full(int(np.prod(gdims)), -1, np.int64)
    cap = int(np.prod(extent) / (spacing / thin_factor) ** 3 * 2 + 1024)
    out = np.empty((cap, 3), np.float64)
    out_thin = np.zeros(cap, np.bool_)
    rank_out = []
    n = 0
    labels = ranks + 1
    for lab, sl in enumerate(ndi.find_objects(labels)):
        if sl is None:
            continue
        inside = ranks == lab
        # distance to the label's boundary (another label or the box's outside)
        dist = ndi.distance_transform_edt(np.pad(inside, 1), sampling=vs)[1:-1, 1:-1, 1:-1]
        # a voxel centre at distance d from the nearest voxel of another label is d - 1/2
        # voxel from the faces between them: measured from the centre of the boundary face
        dist = dist - 0.5 * vs.min()
        before = n
        n = _WALK(inside, dist, thin, float(spacing), float(avoid_factor), float(thin_factor),
                  vs, int(seed) * 1009 + lab, walkers, max_fail, cell, out, out_thin, n,
                  cell_pts, gdims)
        rank_out.append(np.full(n - before, lab, np.int32))
    pts = out[:n] / vs  # back to voxel coordinates
    return VolumePoints(
        points=pts,
        rank=np.concatenate(rank_out) if rank_out else np.zeros(0, np.int32),
        thin=out_thin[:n].copy(),
    )
