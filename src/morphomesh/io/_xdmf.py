"""XDMF + HDF5 files as dolfinx reads them, and reading them back (h5py is imported only
when one is written or read)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .._mesh import Mesh
from ._atomic import atomic_output
from ._frame import mesh_from_sets
from ._meshio import read_meshio
from ._pairs import checked_pairs
from ._parts import parts_for

__all__ = ["files", "read", "read_xdmf_grids", "write_xdmf", "writer"]


def files(path: Path) -> list[Path]:
    """The .xdmf file and its HDF5 data, the ``.h5`` beside it (beside the target of a link:
    the .xdmf names its .h5 relative to itself)."""
    if os.path.islink(path):
        return [path, Path(os.path.realpath(path)).with_suffix(".h5")]
    return [path, path.with_suffix(".h5")]


def writer(mesh: Mesh, options):
    """The `MeshFormat` writer of ``.xdmf`` files: the XML, and the heavy data in a ``.h5`` file
    beside it, written atomically as well."""
    parts = parts_for(mesh, options, "xdmf")
    try:
        import h5py  # noqa: F401
    except ImportError:
        raise ValueError("writing .xdmf needs h5py: pip install h5py") from None

    def write(tmp: Path, path: Path) -> None:
        import meshio

        m = meshio.Mesh(**parts)
        h5 = files(path)[1]
        with atomic_output(h5) as h5tmp:
            write_xdmf(tmp, h5tmp, h5.name, m, checked_pairs(mesh))

    return write


def read(path: Path, s: float, label_of: dict) -> Mesh:
    """A mesh `write_xdmf` wrote, or through meshio any other (morphomesh 0.1's)."""
    grids = read_xdmf_grids(path)
    if grids is None:
        return read_meshio(path, s, label_of)
    return mesh_from_sets(path, s, *grids)


def write_xdmf(path: Path, h5_path: Path, h5_name: str, m, periodic_pairs=None) -> None:
    """XDMF that dolfinx reads: grid ``mesh`` holds the triangles with the cell tags (and the
    label values, ``phase``), grid ``facet_tags`` the side and interface lines with their tags;
    both use one geometry. `m` is `to_meshio`'s mesh; the heavy data goes to `h5_path`, which
    the XML names `h5_name`.

    `periodic_pairs` ((K, 2) vertex indices, 0-based, as ``Mesh.periodic_pairs``) go into the
    XML itself, a ``DataItem`` of the domain named ``periodic_pairs`` (Format="XML"; a few
    numbers per side vertex), so that reading them needs no HDF5 library; dolfinx reads the
    grids by name and passes over it."""
    import xml.etree.ElementTree as ET

    import h5py

    xy = np.ascontiguousarray(m.points[:, :2], dtype=np.float64)
    tri_k = [k for k, b in enumerate(m.cells) if b.type == "triangle"]
    line_k = [k for k, b in enumerate(m.cells) if b.type == "line"]
    tri = np.concatenate([m.cells[k].data for k in tri_k]).astype(np.int64)
    ctag = np.concatenate([m.cell_data["tag"][k] for k in tri_k]).astype(np.int32)
    phase = np.concatenate([m.cell_data["phase"][k] for k in tri_k]).astype(np.int64)
    if line_k:
        lines = np.concatenate([m.cells[k].data for k in line_k]).astype(np.int64)
        ftag = np.concatenate([m.cell_data["tag"][k] for k in line_k]).astype(np.int32)
    else:
        lines, ftag = np.zeros((0, 2), np.int64), np.zeros(0, np.int32)
    with h5py.File(h5_path, "w") as f:
        f["mesh/geometry"] = xy
        f["mesh/topology"] = tri
        f["mesh/cell_tags"] = ctag
        f["mesh/phase"] = phase
        f["facet_tags/topology"] = lines
        f["facet_tags/values"] = ftag

    def item(parent, dataset, shape, number, precision):
        d = ET.SubElement(
            parent,
            "DataItem",
            Dimensions=" ".join(str(n) for n in shape),
            NumberType=number,
            Precision=str(precision),
            Format="HDF",
        )
        d.text = f"{h5_name}:/{dataset}"

    def grid(name, kind, topology, dim, attributes):
        g = ET.SubElement(domain, "Grid", Name=name, GridType="Uniform")
        for tag_name, (tag, d) in m.field_data.items():  # the names of the tags
            if int(d) == dim:
                ET.SubElement(g, "Information", Name=tag_name, Value=str(int(tag)))
        n, per_cell = topology.shape
        t = ET.SubElement(
            g, "Topology", TopologyType=kind, NumberOfElements=str(n), NodesPerElement=str(per_cell)
        )
        item(t, f"{name}/topology", topology.shape, "Int", 8)
        item(ET.SubElement(g, "Geometry", GeometryType="XY"), "mesh/geometry", xy.shape, "Float", 8)
        for att, dataset, values in attributes:
            a = ET.SubElement(g, "Attribute", Name=att, AttributeType="Scalar", Center="Cell")
            item(a, dataset, values.shape, "Int", values.dtype.itemsize)

    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    if periodic_pairs is not None:  # left-right, then bottom-top vertex pairs, 0-based
        pairs = np.asarray(periodic_pairs, np.int64).reshape(-1, 2)
        d = ET.SubElement(
            domain,
            "DataItem",
            Name="periodic_pairs",
            Dimensions=f"{len(pairs)} 2",
            NumberType="Int",
            Precision="8",
            Format="XML",
        )
        d.text = "\n".join(f"{a} {b}" for a, b in pairs.tolist())
    # read_meshtags reads a grid's first attribute: the tags come first
    cell_attributes = [("cell_tags", "mesh/cell_tags", ctag), ("phase", "mesh/phase", phase)]
    grid("mesh", "Triangle", tri, 2, cell_attributes)
    grid("facet_tags", "PolyLine", lines, 1, [("facet_tags", "facet_tags/values", ftag)])
    ET.indent(root)
    path.write_text('<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n")


def read_xdmf_grids(path: Path):
    """(xy, triangles, phase, edges, edge set name of each edge, periodic pairs or None) of an
    XDMF file that `write_xdmf` wrote, or None for any other XDMF file."""
    import xml.etree.ElementTree as ET

    path = Path(os.path.realpath(path))  # its .h5 is named relative to the real file
    try:
        domain = ET.parse(path).getroot().find("Domain")
    except ET.ParseError:
        return None
    grids = {g.get("Name"): g for g in (domain.findall("Grid") if domain is not None else [])}
    if set(grids) != {"mesh", "facet_tags"}:
        return None

    def data(node):
        return _hdf_item(node.find("DataItem"), path)

    def attribute(g, name):
        for att in g.findall("Attribute"):
            if att.get("Name") == name:
                return data(att)
        raise ValueError(f"{path}: grid {g.get('Name')} has no attribute {name}")

    mesh_g, facet_g = grids["mesh"], grids["facet_tags"]
    xy = np.asarray(data(mesh_g.find("Geometry")), dtype=np.float64)
    tri = np.asarray(data(mesh_g.find("Topology")), dtype=np.int64).reshape(-1, 3)
    phase = np.asarray(attribute(mesh_g, "phase"), dtype=np.int64).ravel()
    edges = np.asarray(data(facet_g.find("Topology")), dtype=np.int64).reshape(-1, 2)
    ftag = np.asarray(attribute(facet_g, "facet_tags"), dtype=np.int64).ravel()
    name_of = {int(i.get("Value")): i.get("Name") for i in facet_g.findall("Information")}
    pairs = None
    for item in domain.findall("DataItem"):
        if item.get("Name") == "periodic_pairs":
            pairs = np.array((item.text or "").split(), dtype=np.int64).reshape(-1, 2)
    return xy, tri, phase, edges, [name_of.get(int(t), "") for t in ftag], pairs


def _hdf_item(item, path: Path):
    """The array an XDMF ``DataItem`` (Format="HDF", ``file.h5:/dataset``) points to."""
    import h5py

    file, _, dataset = item.text.strip().partition(":")
    with h5py.File(path.parent / file, "r") as f:
        return f[dataset][()]
