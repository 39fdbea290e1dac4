"""Mesh files a solver reads: meshio formats with phases and edge sets named, in physical units.

Coordinates are converted once, here: x = (col + 0.5)·s, y = (M − row − 0.5)·s, so the domain
is [0, N·s] × [0, M·s], upright, with triangles counter-clockwise; s is the pixel size.

Every format carries the phase of each triangle and the edge sets — each interface between two
phases, and each side of the image (``left``, ``right``, ``bottom``, ``top``) — under names a
solver can use for materials and boundary conditions:

======== ==================================================================================
``.msh`` Gmsh 2.2 (default) or 4.1: one physical surface per phase, one physical curve per
         edge set, named in ``$PhysicalNames``
``.vtu`` VTK: cell data ``phase`` and ``edge_set`` (the edge set's id, -1 on triangles)
``.xdmf``XDMF + HDF5 (needs h5py): the same cell data
``.inp`` Abaqus: element sets per phase and per edge set, node sets per edge set (Abaqus
         drops cell data, so sets carry it); plane stress ``CPS3`` by default
``.mesh``Medit: references = phase + 1 on triangles, edge set id on edges
======== ==================================================================================

Writes are atomic: the file is written next to its destination under a temporary name, then
renamed, so an error midway leaves no partial file.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .mesh import BORDER, INTERFACE, SIDE_NAMES, Mesh

__all__ = ["FORMATS", "atomic_output", "atomic_write_text", "read_mesh", "to_meshio", "write_mesh"]

#: Suffix -> meshio file format.
FORMATS = {".msh": "gmsh", ".vtu": "vtu", ".xdmf": "xdmf", ".inp": "abaqus", ".mesh": "medit"}
_ABAQUS_TRIANGLES = ("CPS3", "CPE3", "CAX3", "S3", "STRI3")


@contextmanager
def atomic_output(path, suffix: str = "") -> Iterator[Path]:
    """A temporary file next to `path`, renamed to `path` only if the block succeeds.

    On any error the temporary file is removed, so no partial output is ever left.

    Raises
    ------
    OSError
        The folder does not exist or is not writable.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OSError(f"cannot write {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise OSError(f"cannot write {path}: folder {folder} is not writable")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=suffix or path.suffix, dir=folder)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_text(path, text: str) -> Path:
    """Write `text` to `path` atomically (see `atomic_output`)."""
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def _check_pixel_size(pixel_size) -> float:
    try:
        s = float(pixel_size)
    except (TypeError, ValueError):
        raise TypeError(f"pixel_size must be a number, got {pixel_size!r}") from None
    if not math.isfinite(s) or s <= 0:
        raise ValueError(f"pixel_size must be a finite number > 0, got {pixel_size}")
    return s


def _label_name(p: int) -> str:
    """Default name of label p: ``label_7``, ``label_m3`` for -3 (a word every format takes)."""
    return f"label_{p}" if p >= 0 else f"label_m{-p}"


def _label_value(name: str):
    """The label value a default name stands for, or None."""
    if not name.startswith("label_"):
        return None
    v = name[6:]
    neg = v.startswith("m")
    v = v[1:] if neg else v
    return (-int(v) if neg else int(v)) if v.isdigit() else None


def _names(mesh: Mesh, phase_names: dict | None) -> dict[int, str]:
    phases = [int(p) for p in np.unique(mesh.phase)]
    binary = set(phases) <= {0, 1}
    default = {0: "complement", 1: "object"} if binary else {}
    names = {p: default.get(p, _label_name(p)) for p in phases}
    if phase_names:
        for k, v in phase_names.items():
            if not str(v).strip() or any(c.isspace() for c in str(v)):
                raise ValueError(f"phase name {v!r} must be a non-empty word with no spaces")
            names[int(k)] = str(v)
    if len(set(names.values())) != len(names):
        raise ValueError(f"phase names must differ, got {names}")
    return names


def _edge_sets(mesh: Mesh, names: dict[int, str], custom: bool = False):
    """(name, edges) for every interface between two labels and every side of the image.

    One interface is ``interface``; several are ``interface_<a>_<b>`` after the label values
    (or after the names given for them).
    """
    out = []
    iface = mesh.edge_kind == INTERFACE
    if iface.any():
        pp = np.sort(mesh.edge_phase[iface], axis=1)
        keys, inv = np.unique(pp, axis=0, return_inverse=True)
        inv = inv.ravel()
        order = np.argsort(inv, kind="stable")
        bounds = np.searchsorted(inv[order], np.arange(len(keys) + 1))
        idx = np.flatnonzero(iface)
        binary = set(names) <= {0, 1}
        for k, (a, b) in enumerate(keys):
            sel = idx[order[bounds[k] : bounds[k + 1]]]
            if len(keys) == 1:
                label = "interface"
            elif custom or binary:
                label = f"interface_{names.get(int(a), a)}_{names.get(int(b), b)}"
            else:
                label = "interface_" + "_".join(
                    (str(v) if v >= 0 else f"m{-v}") for v in (int(a), int(b))
                )
            out.append((label, mesh.edges[sel]))
    for code in (3, 1, 2, 0):  # left, right, bottom, top
        sel = (mesh.edge_kind == BORDER) & (mesh.edge_side == code)
        if sel.any():
            out.append((SIDE_NAMES[code], mesh.edges[sel]))
    return out


def _set_base(n_labels: int) -> int:
    """Tags of the edge sets start here: 100 (sides 100-103, interfaces 200 + k), or the next
    power of ten above the label tags when there are 100 labels or more."""
    return 100 if n_labels < 100 else 10 ** (len(str(n_labels)) + 1)


def _tag_of_set(name: str, k: int, base: int = 100) -> int:
    """Physical tag (and Medit reference) of an edge set: base + side, or 2·base + k."""
    return base + SIDE_NAMES.index(name) if name in SIDE_NAMES else 2 * base + k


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
    binary mesh), 100 + side for the image sides (0 top, 1 right, 2 bottom, 3 left) and
    200 + k for the k-th interface (1000 + side and 2000 + k from 100 labels on, and so on);
    cell data ``phase`` (the label value) and ``side`` say the same for formats without
    names. Labels are named from `phase_names` (a mapping label -> name), else
    ``complement``/``object`` for a binary mesh and ``label_<value>`` otherwise.
    """
    import meshio

    s = _check_pixel_size(pixel_size)
    H, _ = mesh.shape
    xy = np.c_[(mesh.points[:, 1] + 0.5) * s, (H - mesh.points[:, 0] - 0.5) * s]
    names = _names(mesh, phase_names)
    sets = _edge_sets(mesh, names, custom=bool(phase_names))
    base = _set_base(len(names))
    blocks, tags, phase_cd, side_cd = [], [], [], []
    field_data = {}
    for k, (p, name) in enumerate(sorted(names.items())):
        tri = mesh.triangles[mesh.phase == p]
        blocks.append(("triangle", tri))
        tags.append(k + 1)  # the k-th label (by value) gets tag k + 1: 0/1 -> 1/2
        phase_cd.append(np.full(len(tri), p))
        side_cd.append(np.full(len(tri), -2))
        field_data[name] = np.array([k + 1, 2])
    n_iface = 0
    for name, edges in sets:
        tag = _tag_of_set(name, n_iface, base)
        n_iface += name not in SIDE_NAMES
        blocks.append(("line", edges))
        tags.append(tag)
        phase_cd.append(np.full(len(edges), -1))
        side_cd.append(np.full(len(edges), SIDE_NAMES.index(name) if name in SIDE_NAMES else -1))
        field_data[name] = np.array([tag, 1])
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
    return meshio.Mesh(
        xy,
        blocks,
        point_data=point_data,
        cell_data=cell_data,
        field_data=field_data,
        cell_sets=cell_sets,
        point_sets=point_sets,
    )


def write_mesh(
    path,
    mesh: Mesh,
    *,
    pixel_size: float = 1.0,
    phase_names: dict | None = None,
    gmsh_version: str = "2.2",
    abaqus_element: str = "CPS3",
) -> Path:
    """Write the mesh to `path`, in the format its suffix names (see `FORMATS`).

    Parameters
    ----------
    path : str or Path
    mesh : Mesh
    pixel_size : float
        s > 0, the size of a pixel in the solver's unit.
    phase_names : dict, optional
        Name of each phase label, e.g. ``{0: "matrix", 1: "particles"}`` (default
        ``complement``/``object``). Interfaces and image sides are named after them.
    gmsh_version : {'2.2', '4.1'}
        For ``.msh`` files.
    abaqus_element : str
        Triangle element type for ``.inp`` files: CPS3 (plane stress, default), CPE3 (plane
        strain), CAX3, S3, STRI3.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ValueError
        Unknown suffix, bad pixel size or names, unknown version or element type.
    OSError
        The folder does not exist or is not writable (nothing is left behind).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(
            f"unknown mesh format '{suffix}' for {path}; use one of {', '.join(FORMATS)}"
        )
    if gmsh_version not in ("2.2", "4.1"):
        raise ValueError(f"gmsh_version must be '2.2' or '4.1', got {gmsh_version!r}")
    if abaqus_element not in _ABAQUS_TRIANGLES:
        raise ValueError(
            f"abaqus_element must be one of {_ABAQUS_TRIANGLES}, got {abaqus_element!r}"
        )
    fmt = FORMATS[suffix]
    m = to_meshio(
        mesh,
        pixel_size=pixel_size,
        phase_names=phase_names,
        gmsh_version=gmsh_version,
        file_format=fmt,
    )
    if fmt == "gmsh":
        fmt = "gmsh22" if gmsh_version == "2.2" else "gmsh"
    if fmt == "xdmf":
        try:
            import h5py  # noqa: F401
        except ImportError:
            raise ValueError("writing .xdmf needs h5py: pip install h5py") from None
    with atomic_output(path) as tmp:
        if fmt == "abaqus":
            _write_abaqus(tmp, m, abaqus_element)
        elif fmt == "xdmf":  # the heavy data goes to a .h5 file beside it, atomic as well
            with atomic_output(path.with_suffix(".h5")) as h5tmp:
                m.write(tmp, file_format="xdmf")
                os.replace(tmp.with_suffix(".h5"), h5tmp)
                _retarget_xdmf(tmp, tmp.with_suffix(".h5").name, path.with_suffix(".h5").name)
        elif fmt in ("gmsh22", "gmsh"):
            m.write(tmp, file_format=fmt, binary=False)
        else:
            m.write(tmp, file_format=fmt)
    return path


def _retarget_xdmf(xdmf: Path, old: str, new: str) -> None:
    text = xdmf.read_text()
    xdmf.write_text(text.replace(old, new))


def _write_abaqus(path: Path, m, element: str) -> None:
    """Abaqus input: the triangles (one element set per phase), edge sets as element sets of
    2-node line elements and as node sets."""
    import meshio
    from meshio.abaqus import _abaqus

    saved = dict(_abaqus.meshio_to_abaqus_type)
    try:
        _abaqus.meshio_to_abaqus_type["triangle"] = element
        _abaqus.meshio_to_abaqus_type["line"] = "T2D2"
        plain = meshio.Mesh(m.points, m.cells, cell_sets=m.cell_sets, point_sets=m.point_sets)
        plain.write(path, file_format="abaqus")
    finally:
        _abaqus.meshio_to_abaqus_type.clear()
        _abaqus.meshio_to_abaqus_type.update(saved)


def read_mesh(path, *, pixel_size: float = 1.0, phase_names: dict | None = None) -> Mesh:
    """Read a mesh written by `write_mesh` back into a `Mesh` in pixel coordinates.

    Parameters
    ----------
    path : str or Path
    pixel_size : float
        s, the pixel size it was written with.
    phase_names : dict, optional
        The phase names it was written with (Abaqus files keep phases only as named sets).

    Returns
    -------
    Mesh
        Points, triangles, phases and the edge sets (interfaces and image sides).
    """
    import meshio

    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"unknown mesh format '{path.suffix}' for {path}")
    if not path.exists():
        raise FileNotFoundError(f"no such mesh file: {path}")
    s = _check_pixel_size(pixel_size)
    if path.suffix.lower() == ".inp":
        from meshio.abaqus import _abaqus

        # meshio's reader does not know every 3-node triangle type that Abaqus has
        missing = {
            t: "triangle" for t in _ABAQUS_TRIANGLES if t not in _abaqus.abaqus_to_meshio_type
        }
        _abaqus.abaqus_to_meshio_type.update(missing)
        try:
            m = meshio.read(path)
        finally:
            for t in missing:
                _abaqus.abaqus_to_meshio_type.pop(t, None)
    else:
        m = meshio.read(path)
    xy = m.points[:, :2]
    W = int(round(xy[:, 0].max() / s))
    H = int(round(xy[:, 1].max() / s))
    pts = np.c_[H - xy[:, 1] / s - 0.5, xy[:, 0] / s - 0.5]
    tags = (
        m.cell_data.get("gmsh:physical") or m.cell_data.get("medit:ref") or m.cell_data.get("tag")
    )
    label_of = {v: k for k, v in {0: "complement", 1: "object", **(phase_names or {})}.items()}
    # tag -> label value, from the names the file carries (Gmsh, XDMF/VTU field data)
    value_of_tag = {}
    for name, data in (m.field_data or {}).items():
        data = np.asarray(data).ravel()
        if len(data) >= 2 and int(data[1]) == 2:
            v = label_of.get(name, _label_value(name))
            if v is not None:
                value_of_tag[int(data[0])] = int(v)
    phase_cd = m.cell_data.get("phase")
    n_named = len([1 for b in m.cells if b.type == "triangle"])
    base = _set_base(n_named)
    set_of_block = {}
    for name, blocks in (m.cell_sets or {}).items():
        for k, b in enumerate(blocks):
            if len(b):
                set_of_block[k] = name
    tris, phase, edges, sides = [], [], [], []
    for k, block in enumerate(m.cells):
        n = len(block.data)
        if tags is not None:  # readers may merge blocks: tags are read per cell
            tag = np.asarray(tags[k]).ravel().astype(np.int64)
        else:  # Abaqus: the named sets
            name = set_of_block.get(k, "")
            v = label_of.get(name, _label_value(name))
            if block.type == "triangle" and v is not None:
                t = -1
                tag = None
                phase.append(np.full(n, int(v)))
            else:
                t = base + SIDE_NAMES.index(name) if name in SIDE_NAMES else 2 * base
                tag = np.full(n, t)
        if block.type == "triangle":
            tris.append(block.data)
            if tag is None:
                pass
            elif phase_cd is not None:
                phase.append(np.asarray(phase_cd[k]).ravel().astype(np.int64))
            elif value_of_tag:
                phase.append(np.vectorize(lambda t: value_of_tag.get(int(t), int(t) - 1))(tag))
            else:
                phase.append(tag - 1)
        elif block.type == "line":
            edges.append(block.data)
            sides.append(np.where((tag >= base) & (tag < base + 4), tag - base, -1))
    e = np.concatenate(edges).astype(np.int64) if edges else np.zeros((0, 2), np.int64)
    side = np.concatenate(sides).astype(np.int8) if sides else np.zeros(0, np.int8)
    return Mesh(
        points=pts,
        triangles=np.concatenate(tris).astype(np.int64),
        phase=np.concatenate(phase).astype(np.int64),
        edges=e,
        edge_kind=np.where(side >= 0, BORDER, INTERFACE).astype(np.int8),
        edge_side=side,
        edge_phase=np.full((len(e), 2), -1, np.int64),
        shape=(H, W),
        info={"read_from": str(path), "pixel_size": s},
    )
