"""XDMF + HDF5 files as dolfinx, meshio and ParaView read them (the meshio-to-dolfinx layout),
and reading them back (h5py is imported only when one is written or read).

``NAME.xdmf`` holds the cells (triangles, or tetrahedra for a volume) with their tags,
``NAME_facets.xdmf`` the facets (the edge sets' lines, or the face sets' triangles) with
theirs; each is one grid with its own geometry, in its own HDF5 file (``NAME.h5``,
``NAME_facets.h5``: dolfinx reads an XDMF file's data from the ``.h5`` of the same name).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._mesh import Mesh, VolumeMesh
from ._atomic import atomic_output
from ._frame import mesh_from_sets
from ._meshio import read_meshio
from ._pairs import checked_pairs
from ._parts import parts_for
from ._tetra import side_codes, volume_file, volume_from_file

__all__ = ["facets_path", "files", "read", "read_xdmf_grids", "write_xdmf", "writer"]


def facets_path(path: Path) -> Path:
    """``NAME_facets.xdmf`` beside ``NAME.xdmf``."""
    path = Path(path)
    return path.with_name(f"{path.stem}_facets{path.suffix}")


def files(path: Path) -> list[Path]:
    """The .xdmf file, its HDF5 data (the ``.h5`` beside it), and the facets' ``.xdmf`` and
    ``.h5`` (beside the target of a link: the .xdmf names its .h5 relative to itself)."""
    path = Path(path)
    real = Path(os.path.realpath(path)) if os.path.islink(path) else path
    facets = facets_path(real)
    return [path, real.with_suffix(".h5"), facets, facets.with_suffix(".h5")]


def writer(mesh: Mesh | VolumeMesh, options):
    """The `MeshFormat` writer of ``.xdmf`` files: the XML of the cells, their heavy data in
    a ``.h5`` file beside it, and the facets' XML and ``.h5``, each written atomically (they
    appear together with the ``.xdmf``, see `write_mesh`)."""
    if isinstance(mesh, VolumeMesh):
        grids = _volume_grids(mesh, options)
    else:
        grids = _mesh_grids(mesh, options)
    try:
        import h5py  # noqa: F401
    except ImportError:
        raise ValueError("writing .xdmf needs h5py: pip install h5py") from None

    def write(tmp: Path, path: Path) -> None:
        _, h5, facets, facets_h5 = files(path)
        cells, facet_grid = grids
        with atomic_output(h5) as h5tmp:
            write_xdmf(tmp, h5tmp, h5.name, **cells)
        with atomic_output(facets) as ftmp, atomic_output(facets_h5) as fh5tmp:
            write_xdmf(ftmp, fh5tmp, facets_h5.name, **facet_grid)

    return write


def _names_of(field_data: dict, dim: int) -> dict:
    return {name: int(tag) for name, (tag, d) in field_data.items() if int(d) == dim}


def _mesh_grids(mesh: Mesh, options):
    """The two grids of a 2D mesh: the triangles with cell data ``cell_tags`` (the Gmsh tags)
    and ``phase``, and node data ``periodic_x``/``periodic_y`` for a periodic mesh; the lines
    of the edge sets with ``facet_tags``."""
    parts = parts_for(mesh, options, "xdmf")
    blocks = parts["cells"]
    xy = np.ascontiguousarray(np.asarray(parts["points"])[:, :2], dtype=np.float64)
    tri_k = [k for k, (kind, _) in enumerate(blocks) if kind == "triangle"]
    line_k = [k for k, (kind, _) in enumerate(blocks) if kind == "line"]
    tags = parts["cell_data"]["tag"]
    phases = parts["cell_data"]["phase"]
    tri = np.concatenate([blocks[k][1] for k in tri_k]).astype(np.int64)
    ctag = np.concatenate([tags[k] for k in tri_k]).astype(np.int32)
    phase = np.concatenate([phases[k] for k in tri_k]).astype(np.int64)
    if line_k:
        lines = np.concatenate([blocks[k][1] for k in line_k]).astype(np.int64)
        ftag = np.concatenate([tags[k] for k in line_k]).astype(np.int32)
    else:
        lines, ftag = np.zeros((0, 2), np.int64), np.zeros(0, np.int32)
    node_data = []
    pairs = checked_pairs(mesh)
    if pairs is not None:  # each left (bottom) vertex's right (top) partner, -1 elsewhere
        from ._pairs import orient_pairs

        lr, bt = orient_pairs(mesh.points, mesh.shape, pairs)
        for name, links in (("periodic_x", lr), ("periodic_y", bt)):
            partner = np.full(len(xy), -1, np.int64)
            partner[links[:, 0]] = links[:, 1]
            node_data.append((name, partner))
    names = parts["field_data"]
    cells = dict(
        name="mesh",
        kind="Triangle",
        points=xy,
        topology=tri,
        cell_data=[("cell_tags", ctag), ("phase", phase)],
        node_data=node_data,
        names=_names_of(names, 2),
        dim=2,
    )
    facets = dict(
        name="facet_tags",
        kind="Polyline",
        points=xy,
        topology=lines,
        cell_data=[("facet_tags", ftag)],
        names=_names_of(names, 1),
        dim=1,
    )
    return cells, facets


def _volume_grids(mesh: VolumeMesh, options):
    """The two grids of a volume: the tetrahedra (in the mesh's order, each positively
    oriented) with cell data ``cell_tags`` (the Gmsh tags of the labels) and ``phase``; the
    surface triangles (in the mesh's order) with ``facet_tags`` (the face sets' tags)."""
    vf = volume_file(mesh, options.voxel_size, options.phase_names)
    names = vf.field_data()
    cells = dict(
        name="mesh",
        kind="Tetrahedron",
        points=vf.xyz,
        topology=vf.tetrahedra,
        cell_data=[("cell_tags", vf.cell_tag.astype(np.int32)), ("phase", vf.phase)],
        names=_names_of(names, 3),
        dim=3,
    )
    facets = dict(
        name="facet_tags",
        kind="Triangle",
        points=vf.xyz,
        topology=vf.faces,
        cell_data=[("facet_tags", vf.face_tag.astype(np.int32))],
        names=_names_of(names, 2),
        dim=2,
    )
    return cells, facets


def read(path: Path, s: float, label_of: dict, voxel_size=None) -> Mesh | VolumeMesh:
    """A mesh `write_mesh` wrote (this layout, or the one-file layout of morphomesh 0.2 whose
    grids ``mesh`` and ``facet_tags`` share a file), or through meshio any other."""
    grids = read_xdmf_grids(path)
    if grids is None:
        return read_meshio(path, s, label_of, voxel_size=voxel_size)
    xyz, cells, phase, facets, set_names, pairs = grids
    if cells.shape[1] == 4:
        vs = voxel_size if voxel_size is not None else (s, s, s)
        return volume_from_file(path, vs, xyz, cells, phase, facets, side_codes(set_names))
    return mesh_from_sets(path, s, xyz[:, :2], cells, phase, facets, set_names, pairs)


def _reference(h5_name: str, dataset: str) -> str:
    """The text of an HDF ``DataItem``: ``file.h5:/dataset`` (``./`` before a file name that
    starts or ends with a space, which readers strip)."""
    if h5_name != h5_name.strip():
        h5_name = f"./{h5_name}"
    return f"{h5_name}:/{dataset}"


def write_xdmf(
    path: Path,
    h5_path: Path,
    h5_name: str,
    *,
    name: str,
    kind: str,
    points: np.ndarray,
    topology: np.ndarray,
    cell_data: list,
    names: dict,
    dim: int,
    node_data: list = (),
) -> None:
    """One XDMF grid `name` in `path`, its heavy data in `h5_path` (which the XML names
    `h5_name`): the cells of XDMF type `kind` with their `cell_data` [(name, (M,) ints)], the
    first the tags dolfinx's ``read_meshtags`` reads; `points` (N, 2) or (N, 3) as geometry
    XY or XYZ; `node_data` [(name, (N,) ints)], written in the XML itself (Format="XML");
    `names` {name: tag} of dimension `dim` in an ``Information`` item, as meshio writes field
    data (meshio reads them as ``field_data``; dolfinx passes over it)."""
    import xml.etree.ElementTree as ET

    import h5py

    pts = np.ascontiguousarray(points, dtype=np.float64)
    topology = np.asarray(topology, np.int64)
    with h5py.File(h5_path, "w") as f:
        f[f"{name}/geometry"] = pts
        f[f"{name}/topology"] = topology
        for att, values in cell_data:
            f[f"{name}/{att}"] = values

    def item(parent, dataset, shape, number, precision):
        d = ET.SubElement(
            parent,
            "DataItem",
            Dimensions=" ".join(str(n) for n in shape),
            NumberType=number,
            Precision=str(precision),
            Format="HDF",
        )
        d.text = _reference(h5_name, dataset)

    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    g = ET.SubElement(domain, "Grid", Name=name, GridType="Uniform")
    if names:
        info = ET.SubElement(g, "Information", Name="Information", Value=str(len(names)))
        main = ET.Element("main")
        for key, tag in names.items():
            ET.SubElement(main, "map", key=key, dim=str(dim)).text = str(tag)
        info.text = ET.tostring(main, encoding="unicode")
    n, per_cell = topology.shape
    t = ET.SubElement(
        g, "Topology", TopologyType=kind, NumberOfElements=str(n), NodesPerElement=str(per_cell)
    )
    item(t, f"{name}/topology", topology.shape, "Int", 8)
    geometry = ET.SubElement(g, "Geometry", GeometryType="XY" if pts.shape[1] == 2 else "XYZ")
    item(geometry, f"{name}/geometry", pts.shape, "Float", 8)
    for att, values in cell_data:  # read_meshtags reads a grid's first attribute: the tags
        a = ET.SubElement(g, "Attribute", Name=att, AttributeType="Scalar", Center="Cell")
        item(a, f"{name}/{att}", values.shape, "Int", values.dtype.itemsize)
    for att, values in node_data:
        a = ET.SubElement(g, "Attribute", Name=att, AttributeType="Scalar", Center="Node")
        d = ET.SubElement(
            a, "DataItem", Dimensions=str(len(values)), NumberType="Int", Precision="8",
            Format="XML",
        )  # fmt: skip
        d.text = " ".join(map(str, np.asarray(values, np.int64).tolist()))
    ET.indent(root)
    path.write_text('<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n")


def _grids(path: Path):
    """{name: Grid element} of an XDMF file and its Domain, or None if it is no XML."""
    import xml.etree.ElementTree as ET

    try:
        domain = ET.parse(path).getroot().find("Domain")
    except (ET.ParseError, OSError):
        return None, None
    if domain is None:
        return None, None
    return {g.get("Name"): g for g in domain.findall("Grid")}, domain


def _tag_names(grid) -> dict:
    """{tag: name} of a grid's ``Information`` items: meshio's field data (this layout), or
    one item per tag (Name, Value; morphomesh 0.2)."""
    import xml.etree.ElementTree as ET

    out = {}
    for info in grid.findall("Information"):
        text = (info.text or "").strip()
        if text.startswith("<"):
            for child in ET.fromstring(text):
                out[int(child.text)] = child.get("key")
        elif info.get("Value", "").lstrip("-").isdigit():
            out[int(info.get("Value"))] = info.get("Name")
    return out


def read_xdmf_grids(path: Path):
    """(points, cells, phase, facets, face or edge set name of each facet, periodic pairs or
    None) of an XDMF file `write_mesh` wrote (with its ``_facets.xdmf``), or None for any
    other XDMF file."""
    path = Path(os.path.realpath(path))  # its .h5 is named relative to the real file
    grids, domain = _grids(path)
    if grids is None:
        return None
    if set(grids) == {"mesh", "facet_tags"}:  # morphomesh 0.2: one file
        mesh_g, facet_g, facet_file = grids["mesh"], grids["facet_tags"], path
    elif set(grids) == {"mesh"} and facets_path(path).exists():
        facet_file = facets_path(path)
        facet_grids, _ = _grids(facet_file)
        if facet_grids is None or set(facet_grids) != {"facet_tags"}:
            return None
        mesh_g, facet_g = grids["mesh"], facet_grids["facet_tags"]
    else:
        return None

    def data(node, where):
        return _hdf_item(node.find("DataItem"), where)

    def attribute(g, name, where):
        for att in g.findall("Attribute"):
            if att.get("Name") == name:
                return data(att, where)
        raise ValueError(f"{where}: grid {g.get('Name')} has no attribute {name}")

    top = mesh_g.find("Topology")
    per_cell = int(top.get("NodesPerElement", 3))
    xyz = np.asarray(data(mesh_g.find("Geometry"), path), dtype=np.float64)
    xyz = np.c_[xyz, np.zeros(len(xyz))] if xyz.shape[1] == 2 else xyz
    cells = np.asarray(data(top, path), dtype=np.int64).reshape(-1, per_cell)
    phase = np.asarray(attribute(mesh_g, "phase", path), dtype=np.int64).ravel()
    ftop = facet_g.find("Topology")
    facets = np.asarray(data(ftop, facet_file), dtype=np.int64)
    facets = facets.reshape(-1, int(ftop.get("NodesPerElement", per_cell - 1)))
    ftag = np.asarray(attribute(facet_g, "facet_tags", facet_file), dtype=np.int64).ravel()
    name_of = _tag_names(facet_g)
    pairs = _periodic_pairs(mesh_g, domain)
    return xyz, cells, phase, facets, [name_of.get(int(t), "") for t in ftag], pairs


def _periodic_pairs(mesh_g, domain):
    """The periodic vertex pairs of the node attributes ``periodic_x`` and ``periodic_y``
    (or of morphomesh 0.2's ``DataItem`` ``periodic_pairs`` of the domain), None without."""
    pairs = []
    for att in mesh_g.findall("Attribute"):
        if att.get("Name") in ("periodic_x", "periodic_y"):
            partner = np.array((att.find("DataItem").text or "").split(), dtype=np.int64)
            have = np.flatnonzero(partner >= 0)
            pairs.append(np.c_[have, partner[have]])
    if pairs:
        return np.concatenate(pairs)
    for item in domain.findall("DataItem"):
        if item.get("Name") == "periodic_pairs":
            return np.array((item.text or "").split(), dtype=np.int64).reshape(-1, 2)
    return None


def _hdf_item(item, path: Path):
    """The array an XDMF ``DataItem`` (Format="HDF", ``file.h5:/dataset``) points to, the
    file relative to the XDMF file `path`."""
    import h5py

    file, _, dataset = item.text.strip().rpartition(":")
    with h5py.File(Path(path).parent / file, "r") as f:
        return f[dataset][()]
