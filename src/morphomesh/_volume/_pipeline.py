"""Volumes, stage by stage: the saddle rule, the exact surface, its certified simplification,
the interior points, the tetrahedra and the report (`morphomesh.mesh_labels` and `mesh_image`
run these on a 3D array).

`volume_steps` is the generator the public functions drive (it yields ``(stage, fraction)``
before each stage, as the planar pipeline does, and returns the fields of the `MeshResult`);
`mesh_volume` runs it to the end and returns the mesh alone.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .._labels import label_order
from .._mesh import VolumeMesh
from ._points import volume_interior_points, volume_thin_zones
from ._rule import saddle_rule
from ._simplify import simplify_surface
from ._surface import fine_surface
from ._tetra import label_tetrahedra, optimize_tetrahedra, tetrahedralize

__all__ = [
    "VOLUME_STAGES",
    "check_voxel_size",
    "interior_points_of",
    "mesh_volume",
    "rank_values",
    "tetrahedra_of",
    "volume_steps",
]

#: The stages of a volume, in order (``until=`` takes these names).
VOLUME_STAGES = (
    "saddle rule",
    "surface",
    "simplification",
    "interior points",
    "tetrahedra",
    "report",
)

#: The smallest angle of a simplified surface triangle, and between two surface triangles
#: meeting along an edge (degrees, in physical space); the tetrahedra's radius-edge bound and
#: the smallest dihedral angle TetGen refines towards. The tetrahedra's angles follow the
#: surface triangles' (TetGen may not split them): measured on the eleven 32³ test volumes of
#: `benchmarks/bench_volumes.py`, a bound of 20° left the 5th percentile of the smallest
#: dihedral angle under 20° on five and the smallest under 5° on six; 27° lifts the 5th
#: percentile to 20.4-26.8° on all eleven and the smallest over 5° on nine, for 1.1-2.1x the
#: tetrahedra (100³ nuclei: 0.048 -> 0.074 per voxel).
SURFACE_MIN_ANGLE = 27.0
WEDGE_ANGLE = 15.0
RADIUS_EDGE = 2.0
MIN_DIHEDRAL = 10.0
#: Centres of voxels stay this far (voxels) from the simplified surface.
MARGIN = 0.05


def check_voxel_size(voxel_size) -> tuple:
    """(dz, dy, dx) as three positive finite floats, or a ValueError naming the problem."""
    if voxel_size is None:
        return (1.0, 1.0, 1.0)
    if isinstance(voxel_size, (int, float, np.number)) and not isinstance(voxel_size, bool):
        voxel_size = (voxel_size,) * 3
    try:
        vs = tuple(float(v) for v in voxel_size)
    except (TypeError, ValueError):
        raise ValueError(
            f"voxel_size must be three numbers (dz, dy, dx), got {voxel_size!r}"
        ) from None
    if len(vs) != 3:
        raise ValueError(f"voxel_size must be three numbers (dz, dy, dx), got {len(vs)}: {vs}")
    if not all(math.isfinite(v) and v > 0 for v in vs):
        raise ValueError(f"voxel_size must be positive and finite, got {vs}")
    return vs


def _connectivity_3d(connectivity: int) -> int:
    """The planar rule's name carried to 3D: 2 (objects 8-connected) -> objects 26-connected,
    the background 6-connected; 1 the opposite."""
    return 3 if int(connectivity) == 2 else 1


def volume_steps(ranks_image, p, voxel_size, *, report: bool = True, until: str | None = None):
    """The stages on a checked 3D label array and parameters (a `MeshParams`): yields
    ``(stage, fraction)`` before each stage; returns a dict of the result's fields (``mesh``,
    ``report``, ``surface``, ``interior``, ``timings``, ``rule``, ``order``)."""
    if until is not None and until not in VOLUME_STAGES:
        raise ValueError(f"until must be one of {VOLUME_STAGES} for a volume, got {until!r}")
    if p.periodic:
        raise ValueError("periodic=True is for 2D images: periodic volumes are not supported")
    names = VOLUME_STAGES[: VOLUME_STAGES.index(until) + 1] if until else VOLUME_STAGES
    if not report and until is None:
        names = names[:-1]
    vs = np.asarray(check_voxel_size(voxel_size), np.float64)
    vol = np.asarray(ranks_image)
    out: dict = {"timings": {}}
    timings = out["timings"]
    state: dict = {}

    def rule_stage():
        order = label_order(vol)
        state["order"] = order
        state["rule"] = saddle_rule(order.ranks, _connectivity_3d(p.connectivity))
        state["values"] = rank_values(order, state["rule"])
        out.update(rule=state["rule"], order=order)

    def surface_stage():
        state["fine"] = fine_surface(state["rule"])
        out["fine"] = state["fine"]

    def simplify_stage():
        state["surf"] = simplify_surface(
            state["fine"],
            state["rule"],
            tolerance=p.tolerance,
            margin=MARGIN,
            spacing=p.spacing * vs.min(),
            min_angle=SURFACE_MIN_ANGLE,
            wedge_angle=WEDGE_ANGLE,
            voxel_size=tuple(vs),
        )
        out["surface"] = state["surf"]

    def interior_stage():
        out["interior"], out["thin"] = interior_points_of(state["order"].ranks, p, vs)

    def tetra_stage():
        out["mesh"] = tetrahedra_of(
            state["surf"], out["interior"].points, state["values"], vol.shape, vs,
            fine_triangles=state["fine"].n_triangles,
        )  # fmt: skip

    def report_stage():
        from ._report import volume_report

        out["report"] = volume_report(out["mesh"], state["rule"], state["fine"], state["values"])

    stages = dict(
        zip(
            VOLUME_STAGES,
            (rule_stage, surface_stage, simplify_stage, interior_stage, tetra_stage, report_stage),
            strict=True,
        )
    )
    clock = time.perf_counter()
    for k, name in enumerate(names):
        yield name, k / len(names)
        stages[name]()
        now = time.perf_counter()
        timings[name], clock = now - clock, now
    timings["total"] = sum(timings.values())
    return out


def rank_values(order, rule) -> np.ndarray:
    """The label value of each rank of the rule (connectivity 1 reverses the ranks)."""
    return order.values if rule.connectivity == 3 else order.values[::-1]


def interior_points_of(ranks, p, voxel_size):
    """The interior points of a rank volume with the parameters `p` (a `MeshParams`):
    ``(VolumePoints, thin zones)``, as the pipeline places them."""
    vs = np.asarray(check_voxel_size(voxel_size), np.float64)
    thin = volume_thin_zones(ranks, p.thin_radius * vs.min(), vs)
    points = volume_interior_points(
        ranks,
        spacing=p.interior_spacing * vs.min(),
        seed=p.seed,
        voxel_size=vs,
        avoid_factor=p.avoid_factor,
        thin=thin,
        thin_factor=p.thin_factor,
    )
    return points, thin


def tetrahedra_of(surf, interior, values, shape, voxel_size, *, fine_triangles=None) -> VolumeMesh:
    """The `VolumeMesh` of a simplified surface and interior points (voxel coordinates, (Q, 3)):
    TetGen, each tetrahedron's label, gmsh's optimisation. `values` is the label value of each
    rank of the surface's patches (`rank_values`)."""
    vs = np.asarray(check_voxel_size(voxel_size), np.float64)
    interior = np.asarray(interior, np.float64).reshape(-1, 3)
    nodes, tets = tetrahedralize(
        surf.coords,
        surf.triangles,
        interior,
        radius_edge=RADIUS_EDGE,
        min_dihedral=MIN_DIHEDRAL,
        voxel_size=vs,
    )
    lab = surf.patch_labels[surf.patch]
    rank = label_tetrahedra(nodes, tets, surf.triangles, lab[:, 0], lab[:, 1])
    nodes, tets, rank, optimised = optimize_tetrahedra(
        nodes, tets, rank, surf.triangles, len(surf.coords)
    )
    return VolumeMesh(
        points=nodes / vs,
        tetrahedra=tets,
        phase=np.asarray(values)[rank],
        **surf.face_fields(values),
        shape=tuple(int(v) for v in shape),
        voxel_size=tuple(float(x) for x in vs),
        info={
            "fine_triangles": fine_triangles,
            "surface_triangles": surf.n_triangles,
            "interior_points": len(interior),
            "optimised": optimised,
        },
    )


def mesh_volume(volume, p=None, *, voxel_size=None, report: bool = False):
    """Run every stage on a 3D label array; returns ``(mesh, rule, order)`` (the report, if
    asked, is ``mesh.info['report']``). A helper for scripts and tests; the public functions
    are `morphomesh.mesh_labels` and `mesh_image`."""
    from .._params import MeshParams

    steps = volume_steps(
        np.asarray(volume), p if p is not None else MeshParams(), voxel_size, report=report
    )
    while True:
        try:
            next(steps)
        except StopIteration as stop:
            out = stop.value
            break
    mesh = out["mesh"]
    mesh.info["timings"] = out["timings"]
    if report:
        mesh.info["report"] = out["report"]
    return mesh, out["rule"], out["order"]
