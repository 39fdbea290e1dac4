"""The mesh as the files hold it: the arguments of `meshio.Mesh` (points in physical units,
one block of triangles per label and of lines per edge set, tags, names, periodic links),
built without importing meshio."""

from __future__ import annotations

import numpy as np

from .._mesh import SIDE_NAMES, Mesh
from ._frame import check_pixel_size, physical_xy
from ._names import edge_sets, named_phases, set_base, tag_of_set
from ._pairs import periodic_links

__all__ = ["MEDIT_MAX_REF", "check_medit_labels", "meshio_parts", "parts_for"]

#: The largest Medit reference: references are 32-bit integers (libMeshb's ``int``).
MEDIT_MAX_REF = 2**31 - 1


def check_medit_labels(names) -> None:
    """Raise ValueError unless every label value can be a Medit reference: an integer from 0
    to `MEDIT_MAX_REF` (Medit's references are 32-bit, and the tools that read the format take
    them for non-negative region numbers)."""
    bad = [p for p in sorted(names) if not 0 <= p <= MEDIT_MAX_REF]
    if bad:
        raise ValueError(
            f"Medit (.mesh) writes each triangle's label value as its reference, an integer "
            f"from 0 to {MEDIT_MAX_REF}; label {bad[0]} is not (use another format, or "
            "relabel the image)"
        )


def parts_for(mesh: Mesh, options, file_format: str) -> dict:
    """`meshio_parts` with `write_mesh`'s options (a `WriteOptions`)."""
    return meshio_parts(
        mesh,
        pixel_size=options.pixel_size,
        phase_names=options.phase_names,
        gmsh_version=options.gmsh_version,
        file_format=file_format,
    )


def meshio_parts(mesh: Mesh, *, pixel_size, phase_names, gmsh_version, file_format) -> dict:
    """The arguments of `meshio.Mesh` for `to_meshio` (see there), without importing meshio."""
    s = check_pixel_size(pixel_size)
    xy = physical_xy(mesh, s)
    names = named_phases(mesh, phase_names)
    sets = edge_sets(mesh, names, custom=bool(phase_names))
    base = set_base(len(names))
    if file_format == "medit":
        check_medit_labels(names)
    blocks, tags, phase_cd, side_cd = [], [], [], []
    field_data = {}
    for k, (p, name) in enumerate(sorted(names.items())):
        tri = mesh.triangles[mesh.phase == p]
        blocks.append(("triangle", tri))
        # the k-th label (by value) gets tag k + 1: 0/1 -> 1/2; Medit's reference is the value
        tags.append(p if file_format == "medit" else k + 1)
        phase_cd.append(np.full(len(tri), p))
        side_cd.append(np.full(len(tri), -2))
        field_data[name] = np.array([k + 1, 2])
    n_iface = 0
    for name, edges in sets:
        tag = tag_of_set(name, n_iface, base)
        n_iface += name not in SIDE_NAMES
        blocks.append(("line", edges))
        tags.append(tag)
        phase_cd.append(np.full(len(edges), -1))
        side_cd.append(np.full(len(edges), SIDE_NAMES.index(name) if name in SIDE_NAMES else -1))
        field_data[name] = np.array([tag, 1])
    periodic = periodic_links(mesh)
    gmsh_periodic = None
    if periodic is not None:
        lr, bt, _ = periodic
        if file_format == "gmsh":
            W, H = mesh.shape[1] * s, mesh.shape[0] * s
            tag = {name: tag_of_set(name, 0, base) for name in SIDE_NAMES}
            gmsh_periodic = [
                [1, (tag["right"], tag["left"]), _translation(W, 0.0), lr[:, ::-1]],
                [1, (tag["top"], tag["bottom"]), _translation(0.0, H), bt[:, ::-1]],
            ]
        elif file_format == "vtu":
            field_data["periodic_pairs"] = np.concatenate([lr, bt])
    n_blocks = len(blocks)
    all_names = [names[p] for p in sorted(names)] + [nm for nm, _ in sets]
    cell_sets = {
        nm: [np.arange(len(blocks[k][1])) if k == j else np.zeros(0, int) for k in range(n_blocks)]
        for j, nm in enumerate(all_names)
    }
    point_sets = {nm: np.unique(e) for nm, e in sets}
    if file_format != "abaqus":
        cell_sets, point_sets = {}, {}
    per_cell = [np.full(len(b[1]), t) for b, t in zip(blocks, tags, strict=True)]
    if file_format == "gmsh":
        cell_data = {"gmsh:physical": per_cell, "gmsh:geometrical": [c.copy() for c in per_cell]}
    elif file_format == "medit":
        cell_data = {"medit:ref": per_cell}
    elif file_format == "abaqus":
        cell_data = {}
    else:
        cell_data = {"tag": per_cell, "phase": phase_cd, "side": side_cd}
    if file_format in ("gmsh", "vtu", "xdmf"):
        xy = np.c_[xy, np.zeros(len(xy))]
    point_data = {}
    if gmsh_version == "4.1":
        # one entity per block; a node belongs to the entity of the lowest dimension that holds
        # it, so every curve entity has nodes (meshio drops the tags otherwise)
        dim_tags = np.zeros((len(xy), 2), dtype=int)
        for (kind, data), t in zip(blocks, tags, strict=True):
            if kind == "triangle":
                dim_tags[data.ravel()] = (2, t)
        for (kind, data), t in zip(blocks, tags, strict=True):
            if kind == "line":
                dim_tags[data.ravel()] = (1, t)
        point_data["gmsh:dim_tags"] = dim_tags
    return dict(
        points=xy,
        cells=blocks,
        point_data=point_data,
        cell_data=cell_data,
        field_data=field_data,
        cell_sets=cell_sets,
        point_sets=point_sets,
        gmsh_periodic=gmsh_periodic,
    )


def _translation(dx: float, dy: float) -> list[float]:
    """The 4×4 affine matrix of a translation, row by row, as Gmsh's ``$Periodic`` holds it."""
    return [1.0, 0.0, 0.0, dx, 0.0, 1.0, 0.0, dy, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
