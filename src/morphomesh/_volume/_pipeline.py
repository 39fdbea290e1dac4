"""Volumes, stage by stage: the rule, the exact surface, its certified simplification, the
interior points and the tetrahedra (a first driver; the public API dispatches to it)."""

from __future__ import annotations

import time

import numpy as np

from .._labels import label_order
from .._mesh import VolumeMesh
from ._points import volume_interior_points, volume_thin_zones
from ._rule import saddle_rule
from ._simplify import simplify_surface
from ._surface import fine_surface
from ._tetra import label_tetrahedra, tetrahedralize

__all__ = ["mesh_volume"]


def mesh_volume(
    volume,
    *,
    spacing=6.0,
    interior_spacing=6.0,
    tolerance=1.0,
    margin=0.05,
    min_angle=20.0,
    wedge_angle=15.0,
    thin_radius=2.0,
    thin_factor=2.0,
    avoid_factor=0.8,
    connectivity=3,
    seed=0,
    voxel_size=(1.0, 1.0, 1.0),
    radius_edge=2.0,
    min_dihedral=10.0,
):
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
    surf = simplify_surface(
        fine,
        rule,
        tolerance=tolerance,
        margin=margin,
        spacing=spacing,
        min_angle=min_angle,
        wedge_angle=wedge_angle,
        voxel_size=voxel_size,
    )
    tick("simplify")
    vs = np.asarray(voxel_size, np.float64)
    thin = volume_thin_zones(order.ranks, thin_radius * vs.min(), vs)
    pts = volume_interior_points(
        order.ranks,
        spacing=interior_spacing * vs.min(),
        seed=seed,
        voxel_size=vs,
        avoid_factor=avoid_factor,
        thin=thin,
        thin_factor=thin_factor,
    )
    tick("interior")
    phys = surf.coords * vs
    nodes, tets = tetrahedralize(
        phys, surf.triangles, pts.points * vs, radius_edge=radius_edge, min_dihedral=min_dihedral
    )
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
        info={
            "timings": timings,
            "fine_triangles": fine.n_triangles,
            "surface_triangles": surf.n_triangles,
            "interior_points": len(pts),
        },
    )
    return mesh, rule, order
