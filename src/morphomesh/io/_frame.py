"""The one conversion between the mesh's frame and the files': x = (col + 0.5)·s,
y = (M − row − 0.5)·s, so the domain is [0, N·s] × [0, M·s], upright, with triangles
counter-clockwise; s is the pixel size. A volume's: x = (col + 0.5)·dx, y = (R − row − 0.5)·dy,
z = (plane + 0.5)·dz for a voxel size (dz, dy, dx), the box [0, C·dx] × [0, R·dy] × [0, P·dz];
this map keeps orientation (its Jacobian determinant is dx·dy·dz > 0), and the tetrahedra
are written positively oriented in (x, y, z)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._mesh import BORDER, INTERFACE, SIDE_NAMES, Mesh, check_pairs
from ._pairs import orient_pairs

__all__ = [
    "check_pixel_size",
    "check_voxel_size",
    "mesh_from_physical",
    "mesh_from_sets",
    "physical_xy",
    "physical_xyz",
    "positive_tetrahedra",
    "voxel_points",
]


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


def check_voxel_size(voxel_size, name: str = "voxel_size") -> tuple[float, float, float]:
    """`voxel_size` (dz, dy, dx) as three floats, or a TypeError (not three numbers) or
    ValueError (one not finite and positive) whose message names it as `name`."""
    try:
        values = tuple(float(v) for v in voxel_size)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be three numbers (dz, dy, dx), got {voxel_size!r}") from None
    if len(values) != 3:
        raise ValueError(f"{name} must be three numbers (dz, dy, dx), got {len(values)}")
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise ValueError(f"{name} must be three finite numbers > 0, got {voxel_size}")
    return values


def physical_xyz(points: np.ndarray, shape, voxel_size) -> np.ndarray:
    """(N, 3) (x, y, z) of (plane, row, col) voxel coordinates `points` in a box of `shape`
    (P, R, C), for `voxel_size` (dz, dy, dx)."""
    dz, dy, dx = voxel_size
    pts = np.asarray(points, np.float64)
    return np.c_[(pts[:, 2] + 0.5) * dx, (shape[1] - pts[:, 1] - 0.5) * dy, (pts[:, 0] + 0.5) * dz]


def voxel_points(xyz: np.ndarray, voxel_size) -> tuple[np.ndarray, tuple[int, int, int]]:
    """The inverse of `physical_xyz`: ((N, 3) (plane, row, col), the box's shape (P, R, C)),
    the shape from the largest coordinate along each axis (the box starts at 0)."""
    dz, dy, dx = voxel_size
    xyz = np.asarray(xyz, np.float64)
    shape = tuple(int(round(xyz[:, k].max() / d)) for k, d in ((2, dz), (1, dy), (0, dx)))
    pts = np.c_[xyz[:, 2] / dz - 0.5, shape[1] - xyz[:, 1] / dy - 0.5, xyz[:, 0] / dx - 0.5]
    return pts, shape


def positive_tetrahedra(xyz: np.ndarray, tetrahedra: np.ndarray) -> np.ndarray:
    """(M, 4) `tetrahedra` with the last two vertices swapped where the volume in the
    coordinates `xyz` is negative (each tetrahedron positively oriented, as solvers need)."""
    tet = np.asarray(tetrahedra, np.int64)
    p = xyz[tet]
    vol = np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))
    flip = vol < 0
    if not flip.any():
        return tet
    out = tet.copy()
    out[flip, 2], out[flip, 3] = tet[flip, 3], tet[flip, 2]
    return out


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
