"""The options of `write_mesh` that are not the mesh's: checked once, for every format."""

from __future__ import annotations

from dataclasses import dataclass

from .._mesh import Mesh, VolumeMesh
from ._abaqus import TETRAHEDRA, TRIANGLES

__all__ = ["WriteOptions", "check_element_and_version"]


@dataclass(frozen=True)
class WriteOptions:
    """`write_mesh`'s options, as its format writers read them (`abaqus_element` None: the
    default of the mesh's kind, ``CPS3`` or ``C3D4``)."""

    pixel_size: float = 1.0
    phase_names: dict | None = None
    gmsh_version: str = "2.2"
    abaqus_element: str | None = None
    periodic_constraints: str | None = None
    voxel_size: tuple | None = None

    def element(self, mesh) -> str:
        """The Abaqus element type written for `mesh`."""
        if self.abaqus_element is not None:
            return self.abaqus_element
        return "C3D4" if isinstance(mesh, VolumeMesh) else "CPS3"

    def check(self, suffix: str, mesh: Mesh | VolumeMesh) -> None:
        """Raise ValueError for an unknown version, element type or constraint, or for
        constraints asked of a file that is not ``.inp`` or of a mesh that is not periodic;
        for a volume, for the options of a 2D mesh and for a format volumes are not written
        in; TypeError for a mesh that is neither a `Mesh` nor a `VolumeMesh`."""
        if isinstance(mesh, VolumeMesh):
            self._check_volume(suffix, mesh)
            return
        if not isinstance(mesh, Mesh):
            raise TypeError(f"mesh must be a Mesh or a VolumeMesh, got {type(mesh).__name__}")
        if self.voxel_size is not None:
            raise ValueError(
                "voxel_size is for a VolumeMesh; a 2D Mesh takes pixel_size (one number)"
            )
        check_element_and_version(self.gmsh_version, self.element(mesh))
        constraints = self.periodic_constraints
        if constraints not in (None, "temperature", "displacement"):
            raise ValueError(
                "periodic_constraints must be None, 'temperature' or 'displacement', "
                f"got {constraints!r}"
            )
        if constraints is not None and suffix != ".inp":
            raise ValueError(
                "periodic_constraints writes Abaqus *EQUATION constraints: it needs an .inp "
                f"file, not {suffix}"
            )
        if constraints is not None and mesh.periodic_pairs is None:
            raise ValueError(
                "periodic_constraints needs a periodic mesh (mesh.periodic_pairs is None: mesh "
                "with periodic=True, or set them with periodic_pairs_of for a mesh whose sides "
                "match)"
            )

    def _check_volume(self, suffix: str, mesh: VolumeMesh) -> None:
        if suffix == ".mesh":
            raise ValueError(
                "volume meshes are not written as Medit .mesh files; use .msh, .inp, .xdmf or .vtu"
            )
        if self.pixel_size != 1.0:
            raise ValueError(
                "pixel_size is for a 2D Mesh; a VolumeMesh takes voxel_size=(dz, dy, dx) "
                "(default: mesh.voxel_size)"
            )
        if self.periodic_constraints is not None:
            raise ValueError("periodic_constraints is for a periodic 2D Mesh, not a VolumeMesh")
        if self.gmsh_version not in ("2.2", "4.1"):
            raise ValueError(f"gmsh_version must be '2.2' or '4.1', got {self.gmsh_version!r}")
        element = self.element(mesh)
        if element not in TETRAHEDRA:
            raise ValueError(
                f"abaqus_element for a VolumeMesh must be one of {TETRAHEDRA}, got {element!r}"
            )


def check_element_and_version(gmsh_version: str, abaqus_element: str | None) -> None:
    """Raise ValueError unless `gmsh_version` is '2.2' or '4.1' and `abaqus_element` a triangle
    element type of `TRIANGLES` (None: the default, CPS3)."""
    if gmsh_version not in ("2.2", "4.1"):
        raise ValueError(f"gmsh_version must be '2.2' or '4.1', got {gmsh_version!r}")
    if abaqus_element is not None and abaqus_element not in TRIANGLES:
        raise ValueError(f"abaqus_element must be one of {TRIANGLES}, got {abaqus_element!r}")
