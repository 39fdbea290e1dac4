"""The options of `write_mesh` that are not the mesh's: checked once, for every format."""

from __future__ import annotations

from dataclasses import dataclass

from .._mesh import Mesh
from ._abaqus import TRIANGLES

__all__ = ["WriteOptions", "check_element_and_version"]


@dataclass(frozen=True)
class WriteOptions:
    """`write_mesh`'s options, as its format writers read them."""

    pixel_size: float = 1.0
    phase_names: dict | None = None
    gmsh_version: str = "2.2"
    abaqus_element: str = "CPS3"
    periodic_constraints: str | None = None

    def check(self, suffix: str, mesh: Mesh) -> None:
        """Raise ValueError for an unknown version, element type or constraint, or for
        constraints asked of a file that is not ``.inp`` or of a mesh that is not periodic."""
        check_element_and_version(self.gmsh_version, self.abaqus_element)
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


def check_element_and_version(gmsh_version: str, abaqus_element: str) -> None:
    """Raise ValueError unless `gmsh_version` is '2.2' or '4.1' and `abaqus_element` a triangle
    element type of `TRIANGLES`."""
    if gmsh_version not in ("2.2", "4.1"):
        raise ValueError(f"gmsh_version must be '2.2' or '4.1', got {gmsh_version!r}")
    if abaqus_element not in TRIANGLES:
        raise ValueError(f"abaqus_element must be one of {TRIANGLES}, got {abaqus_element!r}")
