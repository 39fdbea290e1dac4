"""Mesh files a solver reads as written, with phases and edge sets named, in physical units.

Coordinates are converted once (`_frame`): x = (col + 0.5)·s, y = (M − row − 0.5)·s, so the
domain is [0, N·s] × [0, M·s], upright, with triangles counter-clockwise; s is the pixel size.

Every format carries the phase of each triangle and the edge sets — each interface between two
phases, and each side of the image (``left``, ``right``, ``bottom``, ``top``) — under names a
solver can use for materials and boundary conditions (`_names`):

======== ==================================================================================
``.msh`` Gmsh 2.2 (default) or 4.1: one physical surface per phase, one physical curve per
         edge set, named in ``$PhysicalNames``
``.vtu`` VTK: cell data ``tag``, ``phase`` and ``side`` (-1 on interfaces, -2 on triangles)
``.xdmf``XDMF + HDF5 (needs h5py), as dolfinx reads it: grid ``mesh`` holds the triangles
         with attributes ``cell_tags`` and ``phase``, grid ``facet_tags`` the side and
         interface lines with their tags; ``Information`` items name the tags
``.inp`` Abaqus: nodes, the triangles with one element set per phase, and per edge set a node
         set and an element-based surface (an interface's on the side of its first label,
         ``<name>_B`` on the other side); no line elements; plane stress ``CPS3`` by default
``.mesh``Medit: references = the label value on triangles (0 to 2**31 - 1, else a
         ValueError), edge set tag on edges
======== ==================================================================================

A periodic mesh (``Mesh.periodic_pairs``) carries its vertex pairs in every format but Medit:
``$Periodic`` in Gmsh (``right`` a copy of ``left``, ``top`` of ``bottom``), field data
``periodic_pairs`` in VTU, a ``DataItem`` ``periodic_pairs`` of the XDMF domain, node sets in
partner order in Abaqus (and, on request, ``*EQUATION`` constraints); `read_mesh` gives them
back.

Writes are atomic: the file is written next to its destination under a temporary name, then
renamed, so an error midway leaves no partial file (see `atomic_output`).

One module per format (`_gmsh`, `_abaqus`, `_xdmf`, and `_meshio` for VTU, Medit and reading
through meshio), registered by suffix in `_formats`; images are read by `images`.
"""

from ._atomic import (
    atomic_group,
    atomic_output,
    atomic_write_text,
    check_destination,
    remove_stale_temporaries,
)
from ._formats import FORMATS, mesh_files, read_mesh, write_mesh
from ._meshio import to_meshio

__all__ = [
    "FORMATS",
    "atomic_group",
    "atomic_output",
    "atomic_write_text",
    "check_destination",
    "mesh_files",
    "read_mesh",
    "remove_stale_temporaries",
    "to_meshio",
    "write_mesh",
]
