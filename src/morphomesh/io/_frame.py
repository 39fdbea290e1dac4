"""The one conversion between the mesh's frame and the files': x = (col + 0.5)·s,
y = (M − row − 0.5)·s, so the domain is [0, N·s] × [0, M·s], upright, with triangles
counter-clockwise; s is the pixel size."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._mesh import BORDER, INTERFACE, SIDE_NAMES, Mesh, check_pairs
from ._pairs import orient_pairs

__all__ = ["check_pixel_size", "mesh_from_physical", "mesh_from_sets", "physical_xy"]


def check_pixel_size(pixel_size, name: str = "pixel_size") -> float:
    """`pixel_size` as a float, or a TypeError (not a number) or ValueError (not finite and
    positive) whose message names it as `name` (the argument, or the command line's option)."""
    try:
        s = float(pixel_size)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {pixel_size!r}") from None
    if not math.isfinite(s) or s <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {pixel_size}")
    return s


def physical_xy(mesh: Mesh, s: float) -> np.ndarray:
    """(N, 2) the mesh's points in the files' frame (x, y), for pixel size `s`."""
    H, _ = mesh.shape
    return np.c_[(mesh.points[:, 1] + 0.5) * s, (H - mesh.points[:, 0] - 0.5) * s]


def mesh_from_sets(path, s, xy, tri, phase, e, set_names, pairs=None) -> Mesh:
    """`mesh_from_physical` with the edge sets given by name (``left``, ..., an interface's
    name): the side of each edge from its set's name."""
    side = np.array(
        [SIDE_NAMES.index(n.lower()) if n.lower() in SIDE_NAMES else -1 for n in set_names],
        np.int8,
    )
    return mesh_from_physical(path, s, xy, tri, phase, e, side, pairs)


def mesh_from_physical(path, s, xy, tri, phase, e, side, pairs=None) -> Mesh:
    """The Mesh of arrays read from a file (`xy` physical, `pairs` periodic vertex pairs in
    any order and orientation, None for none)."""
    W = int(round(xy[:, 0].max() / s))
    H = int(round(xy[:, 1].max() / s))
    pts = np.c_[H - xy[:, 1] / s - 0.5, xy[:, 0] / s - 0.5]
    mesh = Mesh(
        points=pts,
        triangles=np.asarray(tri, np.int64),
        phase=np.asarray(phase, np.int64),
        edges=np.asarray(e, np.int64).reshape(-1, 2),
        edge_kind=np.where(side >= 0, BORDER, INTERFACE).astype(np.int8),
        edge_side=np.asarray(side, np.int8),
        edge_phase=np.full((len(e), 2), -1, np.int64),
        shape=(H, W),
        info={"read_from": str(path), "pixel_size": s},
    )
    if pairs is None:
        return mesh
    try:
        pairs = np.concatenate(orient_pairs(pts, (H, W), pairs))
        check_pairs(mesh, pairs)
    except ValueError as exc:
        raise ValueError(f"{path}: its periodic node pairs are not the mesh's: {exc}") from None
    return dataclasses.replace(mesh, periodic_pairs=pairs)
