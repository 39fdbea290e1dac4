"""Gmsh files: ASCII Gmsh 2.2 written without meshio where it can be (4.1 and periodic files
through meshio), and the node tags of a Gmsh file (the order of meshio's points, to read
``$Periodic``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._mesh import Mesh, VolumeMesh
from ._parts import parts_for
from ._tetra import volume_file

__all__ = ["msh_node_tags", "volume_parts", "write_gmsh22", "writer"]


def writer(mesh: Mesh | VolumeMesh, options):
    """The `MeshFormat` writer of ``.msh`` files (Gmsh ``options.gmsh_version``, ASCII)."""
    if isinstance(mesh, VolumeMesh):
        parts = volume_parts(mesh, options)
    else:
        parts = parts_for(mesh, options, "gmsh")
    fmt = "gmsh22" if options.gmsh_version == "2.2" else "gmsh"

    def write(tmp: Path, path: Path) -> None:
        if fmt == "gmsh22" and write_gmsh22(tmp, parts):
            return  # without importing meshio
        import meshio

        meshio.Mesh(**parts).write(tmp, file_format=fmt, binary=False)

    return write


_GMSH_TYPES = {"tetra": 4, "triangle": 2, "line": 1}


def volume_parts(mesh: VolumeMesh, options) -> dict:
    """The arguments of `meshio.Mesh` for the Gmsh file of a volume: the tetrahedra (type 4)
    with their label's tag (a physical volume per label), then the surface triangles (type
    2) with their face set's tag (a physical surface per interface and per box side), names
    in ``$PhysicalNames``. Gmsh 2.2 keeps the mesh's order (one block each, a tag per
    element); 4.1, one entity per tag, has a block per label and per face set (meshio writes
    it, every node in the entity of lowest dimension that holds it)."""
    vf = volume_file(mesh, options.voxel_size, options.phase_names)
    field_data = vf.field_data()
    if options.gmsh_version == "2.2":
        cells = [("tetra", vf.tetrahedra), ("triangle", vf.faces)]
        tags = [vf.cell_tag, vf.face_tag]
        point_data = {}
    else:
        cells, tags = [], []
        for p, (tag, _) in vf.labels.items():
            sel = vf.phase == p
            cells.append(("tetra", vf.tetrahedra[sel]))
            tags.append(np.full(int(sel.sum()), tag))
        for _, tag, idx, _ in vf.sets:
            cells.append(("triangle", vf.faces[idx]))
            tags.append(np.full(len(idx), tag))
        dim_tags = np.zeros((len(vf.xyz), 2), dtype=int)
        for dim in (3, 2):
            for (kind, data), t in zip(cells, tags, strict=True):
                if (kind == "tetra") == (dim == 3) and len(data):
                    dim_tags[data.ravel()] = (dim, t[0])
        # meshio lists an entity in $Entities only if a node lies in it: a label with no
        # interior node (every node on its surface) gets one of its nodes, else Gmsh stops at
        # "Unknown entity ... of dimension 3"
        for (kind, data), t in zip(cells, tags, strict=True):
            if kind == "tetra" and len(data):
                mine = (dim_tags[:, 0] == 3) & (dim_tags[:, 1] == t[0])
                if not mine.any():
                    dim_tags[data[0, 0]] = (3, t[0])
        point_data = {"gmsh:dim_tags": dim_tags}
    keep = [k for k, (_, data) in enumerate(cells) if len(data)]
    return dict(
        points=vf.xyz,
        cells=[cells[k] for k in keep],
        point_data=point_data,
        cell_data={
            "gmsh:physical": [tags[k] for k in keep],
            "gmsh:geometrical": [tags[k].copy() for k in keep],
        },
        field_data=field_data,
    )


_GMSH22_PARTS = {"points", "cells", "point_data", "cell_data", "field_data", "cell_sets",
                 "point_sets"}  # fmt: skip


def write_gmsh22(path, parts: dict) -> bool:
    """Write the mesh of `parts` (the arguments of `meshio.Mesh`, see `meshio_parts`) as
    meshio writes ASCII Gmsh 2.2 (the same bytes), a block at a time instead of a line at a
    time and without importing meshio (3300 triangles: 7 ms instead of 36 ms, and meshio's
    import, 0.05 s). Only for triangle and line blocks with physical and geometrical tags and
    physical names; False, and nothing written, for anything else (meshio writes it)."""
    tags = parts.get("cell_data") or {}
    pts = np.asarray(parts["points"])
    cells = [(kind, np.asarray(data)) for kind, data in parts["cells"]]
    if parts.get("gmsh_periodic") is not None:
        return False  # $Periodic: meshio writes it
    if (
        not set(parts) - {"gmsh_periodic"} <= _GMSH22_PARTS  # a field meshio would write
        or set(tags) != {"gmsh:physical", "gmsh:geometrical"}
        or parts.get("point_data")
        or any(kind not in _GMSH_TYPES for kind, _ in cells)
        or pts.ndim != 2
        or pts.shape[1] not in (2, 3)
        or pts.dtype.kind != "f"
    ):
        return False
    try:
        field_data = parts.get("field_data") or {}
        names = sorted((int(dim), int(num), name) for name, (num, dim) in field_data.items())
    except (TypeError, ValueError):
        return False
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros_like(pts[:, 0])])
    n = len(pts)
    out = ["$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"]
    if names:
        out.append(f"$PhysicalNames\n{len(names)}\n")
        out += ['{} {} "{}"\n'.format(*e) for e in names]
        out.append("$EndPhysicalNames\n")
    rows = np.empty((n, 4), object)
    rows[:, 0] = range(1, n + 1)
    rows[:, 1:] = pts.tolist()
    out.append(f"$Nodes\n{n}\n")
    out.append(("%d %.16e %.16e %.16e\n" * n) % tuple(rows.ravel().tolist()))
    out.append("$EndNodes\n")
    out.append(f"$Elements\n{sum(len(data) for _, data in cells)}\n")
    first = 1
    for k, (kind, data) in enumerate(cells):
        if data.dtype.kind not in "iu":
            return False
        ids = np.arange(first, first + len(data), dtype=np.int64)[:, None]
        phys = np.asarray(tags["gmsh:physical"][k]).astype(np.int32)[:, None]
        geom = np.asarray(tags["gmsh:geometrical"][k]).astype(np.int32)[:, None]
        table = np.hstack([ids, phys, geom, data.astype(np.int64) + 1])
        line = f"%d {_GMSH_TYPES[kind]} 2" + " %d" * (table.shape[1] - 1) + "\n"
        out.append((line * len(table)) % tuple(table.ravel().tolist()))
        first += len(data)
    out.append("$EndElements\n")
    with open(path, "wb") as fh:
        fh.write("".join(out).encode())
    return True


def msh_node_tags(path: Path):
    """The node tags of an ASCII Gmsh 2.2 or 4.1 file in the order of its nodes (the order of
    meshio's points), or None for a binary file."""
    with open(path, "rb") as f:
        lines = iter(f)
        for line in lines:
            if line.startswith(b"$MeshFormat"):
                version, binary = next(lines).split()[:2]
                if binary != b"0":
                    return None
            elif line.startswith(b"$Nodes"):
                break
        else:
            return None
        head = next(lines).split()
        if version.startswith(b"2"):
            return np.array([int(next(lines).split()[0]) for _ in range(int(head[0]))])
        tags = []
        for _ in range(int(head[0])):
            n = int(next(lines).split()[3])
            tags += [int(next(lines)) for _ in range(n)]
            for _ in range(n):
                next(lines)
        return np.array(tags, np.int64)
