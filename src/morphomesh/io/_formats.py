"""`write_mesh` and `read_mesh` over a registry of formats, by suffix (as meshio's)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .._mesh import Mesh, VolumeMesh
from . import _abaqus, _gmsh, _meshio, _xdmf
from ._atomic import atomic_group, atomic_output
from ._frame import check_pixel_size, check_voxel_size
from ._names import check_sidecar_name
from ._options import WriteOptions

__all__ = ["FORMATS", "REGISTRY", "MeshFormat", "mesh_files", "read_mesh", "write_mesh"]


def _one_file(path: Path) -> list[Path]:
    return [path]


@dataclass(frozen=True)
class MeshFormat:
    """A file format: its name in meshio, how a mesh is written and read.

    ``writer(mesh, options)`` checks everything about the mesh and the `WriteOptions` before
    any file exists and returns ``write(tmp, path)``, which writes the file `path` names to the
    temporary file `tmp` (renamed to `path` afterwards; sidecar files it writes itself, each
    through `atomic_output`: they appear with `path`, or none does).
    ``read(path, pixel_size, label_of, voxel_size=None)`` gives the `Mesh` or `VolumeMesh`
    back (`label_of`: label value of each phase name). ``files(path)``: the files a write
    makes.
    """

    name: str
    writer: Callable
    read: Callable
    files: Callable[[Path], list[Path]] = _one_file


#: Suffix -> format.
REGISTRY: dict[str, MeshFormat] = {
    ".msh": MeshFormat("gmsh", _gmsh.writer, _meshio.read_meshio),
    ".vtu": MeshFormat("vtu", _meshio.writer("vtu"), _meshio.read_meshio),
    ".xdmf": MeshFormat("xdmf", _xdmf.writer, _xdmf.read, _xdmf.files),
    ".inp": MeshFormat("abaqus", _abaqus.writer, _abaqus.read),
    ".mesh": MeshFormat("medit", _meshio.writer("medit"), _meshio.read_medit),
}

#: Suffix -> meshio file format.
FORMATS = {suffix: fmt.name for suffix, fmt in REGISTRY.items()}


def mesh_files(path) -> list[Path]:
    """The files `write_mesh` writes for `path`: the file itself and its sidecars (for an
    ``.xdmf``: its ``.h5``, and ``<name>_facets.xdmf`` with its ``.h5``). A ValueError if a
    sidecar's name cannot be written in its file (a ``:``)."""
    path = Path(path)
    fmt = REGISTRY.get(path.suffix.lower())
    if fmt is None:
        return [path]
    files = fmt.files(path)
    for sidecar in files[1:]:
        check_sidecar_name(sidecar)
    return files


def write_mesh(
    path,
    mesh: Mesh | VolumeMesh,
    *,
    pixel_size: float = 1.0,
    voxel_size=None,
    phase_names: dict | None = None,
    gmsh_version: str = "2.2",
    abaqus_element: str | None = None,
    periodic_constraints: str | None = None,
) -> Path:
    """Write the mesh to `path`, in the format its suffix names (see `FORMATS`).

    A `VolumeMesh` is written in physical coordinates x = (col + 0.5)·dx,
    y = (R − row − 0.5)·dy, z = (plane + 0.5)·dz, every tetrahedron positively oriented, with
    its labels and its face sets (each interface between two labels, each side of the box:
    ``bottom``/``top`` the first/last plane, ``back``/``front`` the first/last row,
    ``left``/``right`` the first/last column) as ``.msh``, ``.inp``, ``.xdmf`` or ``.vtu``.

    A periodic mesh (``mesh.periodic_pairs``) carries its vertex pairs in every format but
    Medit: ``$Periodic`` in Gmsh 2.2 and 4.1, field data ``periodic_pairs`` in VTU, a
    ``DataItem`` ``periodic_pairs`` of the XDMF domain, partner-ordered node sets in Abaqus;
    `read_mesh` gives them back.

    Parameters
    ----------
    path : str or Path
    mesh : Mesh or VolumeMesh
    pixel_size : float
        s > 0, the size of a pixel in the solver's unit (a 2D `Mesh`).
    voxel_size : (3,) tuple of float, optional
        (dz, dy, dx) > 0, the size of a voxel in the solver's unit (a `VolumeMesh`; default
        ``mesh.voxel_size``).
    phase_names : dict, optional
        Name of each phase label, e.g. ``{0: "matrix", 1: "particles"}`` (default
        ``complement``/``object``). Interfaces and image sides are named after them.
    gmsh_version : {'2.2', '4.1'}
        For ``.msh`` files.
    abaqus_element : str, optional
        Element type for ``.inp`` files. Triangles: CPS3 (plane stress, default), CPE3 (plane
        strain), CAX3 (axisymmetric), DC2D3 (Abaqus heat transfer; CalculiX runs heat
        transfer on CPS3 and has no DC2D3), S3, STRI3. Tetrahedra: C3D4 (default; CalculiX
        runs heat transfer on it too), DC3D4 (Abaqus heat transfer).
    periodic_constraints : {None, 'temperature', 'displacement'}
        For ``.inp`` files of a periodic mesh: ``*EQUATION`` constraints that tie each
        right (top) node to its left (bottom) partner through two reference nodes, node sets
        ``ref_x`` and ``ref_y``, whose degrees of freedom are the jumps across the cell
        (temperature, DOF 11; or in-plane displacement, DOFs 1 and 2); see the Formats page
        of the docs, "Periodic meshes".

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ValueError
        Unknown suffix, bad pixel or voxel size or names, unknown version or element type;
        periodic_constraints for a mesh that is not periodic or a file that is not ``.inp``;
        periodic pairs that do not tie the mesh's sides; a volume as Medit ``.mesh``, or with
        the options of a 2D mesh (pixel_size, periodic_constraints, a triangle element).
    TypeError
        A mesh that is neither a `Mesh` nor a `VolumeMesh`, a voxel size that is not three
        numbers.
    OSError
        The folder does not exist or is not writable (nothing is left behind).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in REGISTRY:
        raise ValueError(
            f"unknown mesh format '{suffix}' for {path}; use one of {', '.join(FORMATS)}"
        )
    options = WriteOptions(
        pixel_size=pixel_size,
        phase_names=phase_names,
        gmsh_version=gmsh_version,
        abaqus_element=abaqus_element,
        periodic_constraints=periodic_constraints,
        voxel_size=voxel_size,
    )
    options.check(suffix, mesh)
    mesh_files(path)  # the sidecars' names
    write = REGISTRY[suffix].writer(mesh, options)
    with atomic_group(), atomic_output(path) as tmp:  # sidecars appear with the file
        write(tmp, path)
    return path


def read_mesh(
    path, *, pixel_size: float = 1.0, voxel_size=None, phase_names: dict | None = None
) -> Mesh | VolumeMesh:
    """Read a mesh written by `write_mesh` back into a `Mesh` in pixel coordinates, or a
    `VolumeMesh` in voxel coordinates for a file of tetrahedra.

    A 2D mesh comes back with its triangles grouped by label value (the files hold one block
    or set per label), each group in the mesh's order: the i-th triangle read is triangle
    ``order[i]`` of the mesh written, ``order = np.argsort(mesh.phase, kind="stable")``, so a
    per-triangle array ``a`` of the written mesh lines up with the one read as ``a[order]``
    (tested for every format). The points keep their order, but in Gmsh 4.1 (entity by
    entity).

    A volume comes back with the points in the file's order, the tetrahedra in the mesh's
    order (each positively oriented: two vertices of a tetrahedron that was not are swapped),
    and its faces with their kind, side and two labels (those from the tetrahedra beside each
    face). The faces keep the mesh's order and orientation in ``.msh`` 2.2, ``.xdmf`` and
    ``.vtu``; ``.msh`` 4.1 and ``.inp`` give them set by set (the interfaces by label pair,
    then the box sides), an Abaqus face turned as its element's face S1..S4 lists its nodes.

    Parameters
    ----------
    path : str or Path
    pixel_size : float
        s, the pixel size it was written with.
    voxel_size : (3,) tuple of float, optional
        (dz, dy, dx), the voxel size a volume was written with (default: `pixel_size` along
        every axis).
    phase_names : dict, optional
        The phase names it was written with (Abaqus files keep phases only as named sets).

    Returns
    -------
    Mesh or VolumeMesh
        Points, triangles (tetrahedra), phases and the edge sets (face sets): interfaces and
        image (box) sides.
    """
    path = Path(path)
    fmt = REGISTRY.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(f"unknown mesh format '{path.suffix}' for {path}")
    if not path.exists():
        raise FileNotFoundError(f"no such mesh file: {path}")
    s = check_pixel_size(pixel_size)
    vs = None if voxel_size is None else check_voxel_size(voxel_size)
    label_of = {v: k for k, v in {0: "complement", 1: "object", **(phase_names or {})}.items()}
    return fmt.read(path, s, label_of, voxel_size=vs)
