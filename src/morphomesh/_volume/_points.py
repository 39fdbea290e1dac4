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
            for s, g, n in zip(sl, grow, ranks.shape, strict=True)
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
    from ._points_kernels import walk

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
        n = walk(
            np.random.default_rng([int(seed), lab]),
            inside,
            dist,
            thin,
            float(spacing),
            float(avoid_factor),
            float(thin_factor),
            vs,
            walkers,
            max_fail,
            cell,
            out,
            out_thin,
            n,
            cell_pts,
            gdims,
        )
        rank_out.append(np.full(n - before, lab, np.int32))
    pts = out[:n] / vs  # back to voxel coordinates
    return VolumePoints(
        points=pts,
        rank=np.concatenate(rank_out) if rank_out else np.zeros(0, np.int32),
        thin=out_thin[:n].copy(),
    )
