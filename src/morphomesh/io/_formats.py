"""`write_mesh` and `read_mesh` over a registry of formats, by suffix (as meshio's)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .._mesh import Mesh
from . import _abaqus, _gmsh, _meshio, _xdmf
from ._atomic import atomic_output
from ._frame import check_pixel_size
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
    atomically). ``read(path, pixel_size, label_of)`` gives the `Mesh` back (`label_of`: label
    value of each phase name). ``files(path)``: the files a write makes.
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
    ".mesh": MeshFormat("medit", _meshio.writer("medit"), _meshio.read_meshio),
}

#: Suffix -> meshio file format.
FORMATS = {suffix: fmt.name for suffix, fmt in REGISTRY.items()}


def mesh_files(path) -> list[Path]:
    """The files `write_mesh` writes for `path`: the file itself and its sidecars (the HDF5
    ``.h5`` of an ``.xdmf``)."""
    path = Path(path)
    fmt = REGISTRY.get(path.suffix.lower())
    return [path] if fmt is None else fmt.files(path)


def write_mesh(
    path,
    mesh: Mesh,
    *,
    pixel_size: float = 1.0,
    phase_names: dict | None = None,
    gmsh_version: str = "2.2",
    abaqus_element: str = "CPS3",
    periodic_constraints: str | None = None,
) -> Path:
    """Write the mesh to `path`, in the format its suffix names (see `FORMATS`).

    A periodic mesh (``mesh.periodic_pairs``) carries its vertex pairs in every format but
    Medit: ``$Periodic`` in Gmsh 2.2 and 4.1, field data ``periodic_pairs`` in VTU, a
    ``DataItem`` ``periodic_pairs`` of the XDMF domain, partner-ordered node sets in Abaqus;
    `read_mesh` gives them back.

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
        strain), CAX3 (axisymmetric), DC2D3 (Abaqus heat transfer; CalculiX runs heat
        transfer on CPS3 and has no DC2D3), S3, STRI3.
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
        Unknown suffix, bad pixel size or names, unknown version or element type;
        periodic_constraints for a mesh that is not periodic or a file that is not ``.inp``;
        periodic pairs that do not tie the mesh's sides.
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
    )
    options.check(suffix, mesh)
    write = REGISTRY[suffix].writer(mesh, options)
    with atomic_output(path) as tmp:
        write(tmp, path)
    return path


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
    path = Path(path)
    fmt = REGISTRY.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(f"unknown mesh format '{path.suffix}' for {path}")
    if not path.exists():
        raise FileNotFoundError(f"no such mesh file: {path}")
    s = check_pixel_size(pixel_size)
    label_of = {v: k for k, v in {0: "complement", 1: "object", **(phase_names or {})}.items()}
    return fmt.read(path, s, label_of)
