"""Volumes, stage by stage: the rule, the exact surface, its certified simplification, the
interior points and the tetrahedra (a first driver; the public API dispatches to it)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .._graph import label_order
from ._points import volume_interior_points, volume_thin_zones
from ._rule import saddle_rule
from ._simplify import simplify_surface
from ._surface import fine_surface
from ._tetra import label_tetrahedra, tetrahedralize

__all__ = ["VolumeMesh", "mesh_volume"]


@dataclass(frozen=True, eq=False)
class VolumeMesh:
    """A conforming tetrahedral mesh of the whole box, every label.

    Coordinates are (plane, row, col) in voxels: voxel (i, j, k) is the cube
    [i ± 0.5] × [j ± 0.5] × [k ± 0.5]; `voxel_size` (dz, dy, dx) gives the physical size.

    Attributes
    ----------
    points : (N, 3) ndarray of float64
    tetrahedra : (M, 4) ndarray of int64
    phase : (M,) ndarray of int64
        The input's label value under each tetrahedron.
    faces : (F, 3) ndarray of int64
        The surface triangles: interfaces between labels and the six box sides, oriented from
        ``face_phase[:, 0]`` to ``face_phase[:, 1]``.
    face_kind : (F,) ndarray of int8
        0 interface, 1 box side.
    face_side : (F,) ndarray of int8
        Box side (0, 1: plane low, high; 2, 3: row; 4, 5: col) of a side face, -1 else.
    face_phase : (F, 2) ndarray of int64
        Label behind and in front of each face (on a box side: the label inside; the outside is
        -1 where -1 is not a label).
    shape : tuple
    voxel_size : tuple
    info : dict
    """

    points: np.ndarray
    tetrahedra: np.ndarray
    phase: np.ndarray
    faces: np.ndarray
    face_kind: np.ndarray
    face_side: np.ndarray
    face_phase: np.ndarray
    shape: tuple
    voxel_size: tuple = (1.0, 1.0, 1.0)
    info: dict = field(default_factory=dict)

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_tetrahedra(self) -> int:
        return len(self.tetrahedra)

    def volumes(self) -> np.ndarray:
        """(M,) signed volume of each tetrahedron, in physical units."""
        p = self.points[self.tetrahedra] * np.asarray(self.voxel_size)
        return np.einsum("ij,ij->i", p[:, 1] - p[:, 0],
                         np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0])) / 6.0

    def __repr__(self) -> str:
        return (f"VolumeMesh({self.n_points} points, {self.n_tetrahedra} tetrahedra, "
                f"{len(np.unique(self.phase))} labels, {len(self.faces)} faces, "
                f"shape={self.shape})")


def mesh_volume(volume, *, spacing=6.0, interior_spacing=6.0, tolerance=1.0, margin=0.05,
                min_angle=20.0, wedge_angle=15.0, thin_radius=2.0, thin_factor=2.0,
                avoid_factor=0.8, connectivity=3, seed=0, voxel_size=(1.0, 1.0, 1.0),
                radius_edge=2.0, min_dihedral=10.0):
    """Mesh a 3D label volume (a first driver; see the module docstring)."""
    timings = {}
    t0 = time.perf_counter()

    def tick(name):
        nonlocal t0
        t = time.perf_counter()
        timings[name] = t - t0
        t0 = t

    vol = np.asarray(volume)
    order = label_order(vol)
    rule = saddle_rule(order.ranks, connectivity)
    tick("rule")
    fine = fine_surface(rule)
    tick("surface")
    surf = simplify_surface(fine, rule, tolerance=tolerance, margin=margin, spacing=spacing,
                            min_angle=min_angle, wedge_angle=wedge_angle, voxel_size=voxel_size)
    tick("simplify")
    vs = np.asarray(voxel_size, np.float64)
    thin = volume_thin_zones(order.ranks, thin_radius * vs.min(), vs)
    pts = volume_interior_points(order.ranks, spacing=interior_spacing * vs.min(), seed=seed,
                                 voxel_size=vs, avoid_factor=avoid_factor, thin=thin,
                                 thin_factor=thin_factor)
    tick("interior")
    phys = surf.coords * vs
    nodes, tets = tetrahedralize(phys, surf.triangles, pts.points * vs,
                                 radius_edge=radius_edge, min_dihedral=min_dihedral)
    lab = surf.patch_labels[surf.patch]
    rank = label_tetrahedra(nodes, tets, surf.triangles, lab[:, 0], lab[:, 1])
    tick("tetrahedra")
    side = surf.patch_side[surf.patch].astype(np.int8)
    values = order.values
    fp = np.where(lab >= 0, values[np.maximum(lab, 0)], -1)
    mesh = VolumeMesh(
        points=nodes / vs,
        tetrahedra=tets,
        phase=values[rank],
        faces=surf.triangles.astype(np.int64),
        face_kind=(side >= 0).astype(np.int8),
        face_side=side,
        face_phase=fp.astype(np.int64),
        shape=vol.shape,
        voxel_size=tuple(float(x) for x in vs),
        info={"timings": timings, "fine_triangles": fine.n_triangles,
              "surface_triangles": surf.n_triangles, "interior_points": len(pts)},
    )
    return mesh, rule, order
