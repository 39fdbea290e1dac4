"""The files meshio writes (VTU, Medit) and reads (Gmsh, VTU, Medit, and the XDMF files of
morphomesh 0.1), and `to_meshio`: the mesh as a `meshio.Mesh`, in physical units, phases and
edge sets named. meshio is imported only when a file is written or read through it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .._mesh import Mesh, VolumeMesh, periodic_pairs_of
from ._frame import mesh_from_physical
from ._gmsh import msh_node_tags
from ._names import VOLUME_SIDE_NAMES, label_value, set_base
from ._parts import meshio_parts, parts_for
from ._tetra import side_codes, volume_file, volume_from_file

__all__ = ["read_medit", "read_meshio", "to_meshio", "writer"]


def to_meshio(
    mesh: Mesh,
    *,
    pixel_size: float = 1.0,
    phase_names: dict | None = None,
    gmsh_version: str = "2.2",
    file_format: str = "vtu",
):
    """The mesh as a `meshio.Mesh` in physical coordinates, with phases and edge sets named.

    Triangles come in one block per label, then one line block per edge set. Tags (Gmsh
    physical tags, Medit references) are k + 1 for the k-th label by value (phase + 1 for a
    binary mesh; Medit: the label value itself, 0 to 2**31 - 1), 100 + side for the image
    sides (0 top, 1 right, 2 bottom, 3 left) and 200 + k for the k-th interface (1000 + side
    and 2000 + k from 100 labels on, and so on); cell data ``phase`` (the label value) and
    ``side`` say the same for formats without names. Labels are named from `phase_names` (a
    mapping label -> name), else ``complement``/``object`` for a binary mesh and
    ``label_<value>`` otherwise.

    A periodic mesh (``mesh.periodic_pairs``) gets ``gmsh_periodic`` for Gmsh (the ``right``
    curve a periodic copy of ``left``, translated by W·s along x; ``top`` of ``bottom``, by
    H·s along y; the node pairs, corners included, as slave-master) and, for VTU, field data
    ``periodic_pairs`` (the (K, 2) vertex pairs, in the order of ``Mesh.periodic_pairs``).
    """
    import meshio

    return meshio.Mesh(
        **meshio_parts(
            mesh,
            pixel_size=pixel_size,
            phase_names=phase_names,
            gmsh_version=gmsh_version,
            file_format=file_format,
        )
    )


def writer(file_format: str):
    """The `MeshFormat` writer of `file_format` (``vtu`` or ``medit``) through meshio."""

    def prepare(mesh: Mesh | VolumeMesh, options):
        if isinstance(mesh, VolumeMesh):
            return _volume_vtu(mesh, options)
        parts = parts_for(mesh, options, file_format)

        def write(tmp: Path, path: Path) -> None:
            import meshio

            m = meshio.Mesh(**parts)
            m.write(tmp, file_format=file_format)
            if file_format == "vtu" and "periodic_pairs" in m.field_data:
                _add_vtu_field_data(tmp, "periodic_pairs", m.field_data["periodic_pairs"])

        return write

    return prepare


def _volume_vtu(mesh: VolumeMesh, options):
    """The writer of the VTU file of a volume: the tetrahedra (in the mesh's order, each
    positively oriented), then the surface triangles; cell data ``phase`` (the label value,
    -1 on triangles), ``tag`` (the label's or face set's tag, as in Gmsh) and ``side`` (the
    box side 0..5 of a triangle, -1 on an interface, -2 on tetrahedra)."""
    vf = volume_file(mesh, options.voxel_size, options.phase_names)
    m, f = len(vf.tetrahedra), len(vf.faces)
    cells = [("tetra", vf.tetrahedra)] + ([("triangle", vf.faces)] if f else [])
    data = {
        "phase": [vf.phase, np.full(f, -1, np.int64)],
        "tag": [vf.cell_tag, vf.face_tag],
        "side": [np.full(m, -2, np.int64), vf.face_code],
    }
    cell_data = {k: v[: len(cells)] for k, v in data.items()}

    def write(tmp: Path, path: Path) -> None:
        import meshio

        meshio.Mesh(vf.xyz, cells, cell_data=cell_data).write(tmp, file_format="vtu")

    return write


def _add_vtu_field_data(path: Path, name: str, values: np.ndarray) -> None:
    """Add an integer (K, n) array to a VTU file as ``FieldData`` (meshio writes none)."""
    values = np.asarray(values, dtype=np.int64).reshape(len(values), -1)
    text = path.read_text()
    grid = "<UnstructuredGrid>"
    if text.count(grid) != 1:
        raise RuntimeError(f"{path}: unexpected VTU layout, cannot add field data {name}")
    array = (
        f'<FieldData>\n<DataArray type="Int64" Name="{name}" '
        f'NumberOfComponents="{values.shape[1]}" NumberOfTuples="{len(values)}" format="ascii">\n'
        + "\n".join(" ".join(str(v) for v in row) for row in values.tolist())
        + "\n</DataArray>\n</FieldData>"
    )
    path.write_text(text.replace(grid, f"{grid}\n{array}", 1))


def read_medit(path: Path, s: float, label_of: dict, voxel_size=None) -> Mesh:
    """A Medit file: each triangle's reference is its label value."""
    return read_meshio(path, s, label_of, voxel_size, refs_are_labels=True)


def read_meshio(
    path: Path, s: float, label_of: dict, voxel_size=None, *, refs_are_labels: bool = False
) -> Mesh | VolumeMesh:
    """Gmsh, VTU, Medit and XDMF files of morphomesh 0.1, through meshio; a `VolumeMesh` for
    a file of tetrahedra (`voxel_size` (dz, dy, dx), default s along every axis).

    `refs_are_labels`: the triangles' tags are their label values (Medit), not k + 1 for the
    k-th label."""
    import meshio

    m = meshio.read(path)
    if any(b.type == "tetra" for b in m.cells):
        vs = voxel_size if voxel_size is not None else (s, s, s)
        return _read_volume(path, m, vs, label_of)
    xy = m.points[:, :2]
    tags = (
        m.cell_data.get("gmsh:physical") or m.cell_data.get("medit:ref") or m.cell_data.get("tag")
    )
    # tag -> label value, from the names the file carries (Gmsh, XDMF/VTU field data)
    value_of_tag = {}
    for name, data in (m.field_data or {}).items():
        if name == "periodic_pairs":
            continue
        data = np.asarray(data).ravel()
        if len(data) >= 2 and int(data[1]) == 2:
            v = label_of.get(name, label_value(name))
            if v is not None:
                value_of_tag[int(data[0])] = int(v)
    phase_cd = m.cell_data.get("phase")
    tri_tags = [np.asarray(tags[k]).ravel() for k, b in enumerate(m.cells) if b.type == "triangle"]
    base = set_base(len(np.unique(np.concatenate(tri_tags))) if tri_tags else 0)
    tris, phase, edges, sides = [], [], [], []
    for k, block in enumerate(m.cells):
        tag = np.asarray(tags[k]).ravel().astype(np.int64)  # readers may merge blocks
        if block.type == "triangle":
            tris.append(block.data)
            if phase_cd is not None:
                phase.append(np.asarray(phase_cd[k]).ravel().astype(np.int64))
            elif refs_are_labels:
                phase.append(tag)
            elif value_of_tag:
                phase.append(np.vectorize(lambda t: value_of_tag.get(int(t), int(t) - 1))(tag))
            else:
                phase.append(tag - 1)
        elif block.type == "line":
            edges.append(block.data)
            sides.append(np.where((tag >= base) & (tag < base + 4), tag - base, -1))
    e = np.concatenate(edges).astype(np.int64) if edges else np.zeros((0, 2), np.int64)
    side = np.concatenate(sides).astype(np.int8) if sides else np.zeros(0, np.int8)
    tri, phase = np.concatenate(tris), np.concatenate(phase)
    pairs = (m.field_data or {}).get("periodic_pairs")  # VTU
    if m.gmsh_periodic:  # Gmsh: (dim, (tag, master tag), affine, node tag - 1 pairs) per link
        raw = [np.asarray(link[3], np.int64).reshape(-1, 2) for link in m.gmsh_periodic]
        raw = np.concatenate(
            [r for r, link in zip(raw, m.gmsh_periodic, strict=True) if link[0] <= 1]
        )
        tags = msh_node_tags(path)
        if tags is None:  # binary: meshio does not say which point a node tag is
            mesh = mesh_from_physical(path, s, xy, tri, phase, e, side)
            pairs = periodic_pairs_of(mesh, tol=1e-9 * max(mesh.shape))
            return dataclasses.replace(mesh, periodic_pairs=pairs)
        index = np.full(max(int(tags.max()), int(raw.max()) + 1) + 1, -1, np.int64)
        index[tags] = np.arange(len(tags))
        pairs = index[raw + 1]
        if (pairs < 0).any():
            raise ValueError(f"{path}: $Periodic names nodes that are not in $Nodes")
    return mesh_from_physical(path, s, xy, tri, phase, e, side, pairs)


def _read_volume(path: Path, m, voxel_size, label_of: dict) -> VolumeMesh:
    """The `VolumeMesh` of a meshio mesh of tetrahedra and surface triangles: the labels from
    cell data ``phase`` (VTU) or from the physical volumes' names (Gmsh), the face sets from
    cell data ``side`` or from the physical surfaces' names."""
    tags = m.cell_data.get("gmsh:physical") or m.cell_data.get("tag")
    phase_cd, side_cd = m.cell_data.get("phase"), m.cell_data.get("side")
    name_of = {  # (dimension, tag) -> name
        (int(np.ravel(d)[1]), int(np.ravel(d)[0])): name
        for name, d in (m.field_data or {}).items()
        if len(np.ravel(d)) >= 2
    }
    tets, phase, faces, codes = [], [], [], []
    for k, block in enumerate(m.cells):
        tag = None if tags is None else np.asarray(tags[k]).ravel().astype(np.int64)
        if block.type == "tetra":
            tets.append(block.data)
            if phase_cd is not None:
                phase.append(np.asarray(phase_cd[k]).ravel().astype(np.int64))
                continue
            if tag is None:
                raise ValueError(f"{path}: its tetrahedra carry no label (no tags, no phase)")
            value = {}
            for t in np.unique(tag).tolist():
                name = name_of.get((3, t))
                v = None if name is None else label_of.get(name, label_value(name))
                value[t] = int(v) if v is not None else t - 1
            phase.append(np.array([value[t] for t in tag.tolist()], np.int64))
        elif block.type == "triangle":
            faces.append(block.data)
            if side_cd is not None:
                codes.append(np.asarray(side_cd[k]).ravel().astype(np.int64))
            elif tag is not None:
                names = [name_of.get((2, t), "") for t in tag.tolist()]
                codes.append(side_codes(names))
            else:
                raise ValueError(f"{path}: its triangles carry no face set (no tags, no side)")
    face_arr = np.concatenate(faces) if faces else np.zeros((0, 3), np.int64)
    code = np.concatenate(codes) if codes else np.zeros(0, np.int64)
    code = np.where((code >= 0) & (code < len(VOLUME_SIDE_NAMES)), code, -1)
    return volume_from_file(
        path, voxel_size, m.points, np.concatenate(tets), np.concatenate(phase), face_arr, code
    )
