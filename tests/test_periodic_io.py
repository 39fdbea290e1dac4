"""Periodic meshes in every format: the vertex pairs written, read back, and used by solvers.

The periodic meshes are structured triangulations of the pixel grid (`grid_mesh`: each pixel
cut into sub × sub squares, two triangles each, the phase from the image) with their edge sets
(sides and interfaces) and ``periodic_pairs = periodic_pairs_of(mesh)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from morphomesh import Mesh, periodic_pairs_of
from morphomesh._mesh import BORDER, INTERFACE


def grid_mesh(image, sub: int = 1, periodic: bool = True) -> Mesh:
    """A triangulation of the image's pixel grid with its sides and interfaces as edge sets."""
    image = np.asarray(image)
    h, w = image.shape
    r = np.linspace(-0.5, h - 0.5, h * sub + 1)
    c = np.linspace(-0.5, w - 0.5, w * sub + 1)
    rr, cc = np.meshgrid(r, c, indexing="ij")
    points = np.stack([rr.ravel(), cc.ravel()], axis=1)
    idx = np.arange(len(points)).reshape(len(r), len(c))
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c_, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tri = np.concatenate([np.stack([a, b, c_], 1), np.stack([a, c_, d], 1)]).astype(np.int64)
    ph = np.repeat(np.repeat(image, sub, axis=0), sub, axis=1).ravel()
    phase = np.concatenate([ph, ph]).astype(np.int64)
    # half-edges k -> k + 1 of every triangle; an edge seen once is on the border
    half = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    owner = np.tile(np.arange(len(tri)), 3)
    key = np.minimum(half[:, 0], half[:, 1]) * len(points) + np.maximum(half[:, 0], half[:, 1])
    _, first, inverse, count = np.unique(
        key, return_index=True, return_inverse=True, return_counts=True
    )
    other = np.full(len(first), -1)
    for k in np.flatnonzero(count[inverse] == 2):
        if k != first[inverse[k]]:
            other[inverse[k]] = owner[k]
    t0 = owner[first]
    p1 = np.where(other >= 0, phase[np.maximum(other, 0)], -1)
    keep = (other < 0) | (phase[t0] != p1)
    edges = half[first][keep]
    mid = points[edges].mean(axis=1)
    side = np.select(
        [mid[:, 0] < -0.49, mid[:, 1] > w - 0.51, mid[:, 0] > h - 0.51, mid[:, 1] < -0.49],
        [0, 1, 2, 3],
        -1,
    )
    side = np.where(other[keep] < 0, side, -1)
    mesh = Mesh(
        points,
        tri,
        phase,
        edges.astype(np.int64),
        np.where(side >= 0, BORDER, INTERFACE).astype(np.int8),
        side.astype(np.int8),
        np.stack([phase[t0[keep]], p1[keep]], axis=1).astype(np.int64),
        (h, w),
    )
    if periodic:
        mesh = dataclasses.replace(mesh, periodic_pairs=periodic_pairs_of(mesh))
    return mesh
