"""morphomesh: finite-element meshes of segmented images: triangles in 2D, tetrahedra in 3D.

The method of N'Guyen, Kanit & Imad (Computation 2025, 13(2), 52): the morphological contour,
skeleton end points as remarkable contour points, a PSLG traced by geodesic propagation along
the contour, thin zones densified, interior points from a hit-and-run process with repulsion,
and one constrained Delaunay triangulation of the object and its complement sharing their
boundary.

>>> import morphomesh
>>> result = morphomesh.mesh_image(morphomesh.load_sample("article"), seed=0)
>>> result.mesh.points, result.mesh.triangles, result.mesh.phase  # doctest: +SKIP
>>> labels = morphomesh.load_sample("grains")   # every label its own region
>>> result = morphomesh.mesh_labels(labels, seed=0)  # doctest: +SKIP

This package imports neither napari nor Qt; the plugin lives in ``morphomesh._napari``.
"""

import importlib
from typing import TYPE_CHECKING

import lazy_loader

from ._version import __version__ as __version__

# Public names are imported on first use (lazy_loader, as scikit-image does), so that
# ``import morphomesh`` and the command line's --help and --version cost no more than they
# need; every name below is importable as before (``from morphomesh import mesh_image``,
# ``morphomesh.mesh_image``). EAGER_IMPORT=1 in the environment imports them all at once.
_EXPORTS = {
    "ContourLoops": "_contour",
    "geodesic_loops": "_contour",
    "BoundaryGraph": "_graph",
    "boundary_graph": "_graph",
    "read_mesh": "io",
    "to_meshio": "io",
    "write_mesh": "io",
    "Mesh": "_mesh",
    "LabelOrder": "_labels",
    "label_contour": "_labels",
    "label_order": "_labels",
    "MeshParams": "_params",
    "FidelityReport": "report",
    "fidelity_report": "report",
    "phase_boundary": "report",
    "topology": "report",
    "ThinZones": "_morphology",
    "inner_gradient": "_morphology",
    "label_thin_zones": "_morphology",
    "opening_disk": "_morphology",
    "outer_gradient": "_morphology",
    "thin_zones": "_morphology",
    "STAGES": "_pipeline",
    "MeshResult": "_pipeline",
    "mesh_image": "_pipeline",
    "mesh_image_steps": "_pipeline",
    "mesh_labels": "_pipeline",
    "mesh_labels_steps": "_pipeline",
    "StageError": "errors",
    "InteriorPoints": "_points",
    "hit_and_run": "_points",
    "interior_points": "_points",
    "label_interior_points": "_points",
    "PSLG": "_pslg",
    "build_pslg": "_pslg",
    "segment_intersections": "_pslg",
    "article_shape": "samples",
    "load_sample": "samples",
    "synthetic_micrograph": "samples",
    "KIND_NAMES": "_skeleton",
    "RemarkablePoints": "_skeleton",
    "end_points": "_skeleton",
    "label_remarkable_points": "_skeleton",
    "label_skeletons": "_skeleton",
    "remarkable_points": "_skeleton",
    "skeleton": "_skeleton",
    "skeletons": "_skeleton",
    "triangulate_pslg": "_triangulate",
    "EffectiveProperties": "_homogenize",
    "homogenize": "_homogenize",
    "periodic_pairs_of": "_mesh",
    "VolumeMesh": "_mesh",
    "use_kernels": "_kernels",
    "load_kernels": "_kernels",
    "VOLUME_STAGES": "_volume",
    "VolumeReport": "_volume",
}
_SUBMODULES = {"io", "samples", "batch", "cli"}  # fmt: skip

if TYPE_CHECKING:  # for type checkers and IDEs: the same names, imported eagerly
    from ._contour import ContourLoops, geodesic_loops
    from ._graph import BoundaryGraph, boundary_graph
    from ._homogenize import EffectiveProperties, homogenize
    from ._kernels import load_kernels, use_kernels
    from ._labels import LabelOrder, label_contour, label_order
    from ._mesh import Mesh, VolumeMesh, periodic_pairs_of
    from ._morphology import (
        ThinZones,
        inner_gradient,
        label_thin_zones,
        opening_disk,
        outer_gradient,
        thin_zones,
    )
    from ._params import MeshParams
    from ._pipeline import (
        STAGES,
        MeshResult,
        mesh_image,
        mesh_image_steps,
        mesh_labels,
        mesh_labels_steps,
    )
    from ._points import InteriorPoints, hit_and_run, interior_points, label_interior_points
    from ._pslg import PSLG, build_pslg, segment_intersections
    from ._skeleton import (
        KIND_NAMES,
        RemarkablePoints,
        end_points,
        label_remarkable_points,
        label_skeletons,
        remarkable_points,
        skeleton,
        skeletons,
    )
    from ._triangulate import triangulate_pslg
    from ._volume import VOLUME_STAGES, VolumeReport
    from .errors import StageError
    from .io import read_mesh, to_meshio, write_mesh
    from .report import FidelityReport, fidelity_report, phase_boundary, topology
    from .samples import article_shape, load_sample, synthetic_micrograph


_lazy_getattr, _, _ = lazy_loader.attach(
    __name__,
    submodules=_SUBMODULES,
    submod_attrs={
        module: [name for name, m in _EXPORTS.items() if m == module]
        for module in dict.fromkeys(_EXPORTS.values())
    },
)


def __getattr__(name: str):
    if name in _EXPORTS or name in _SUBMODULES:
        value = _lazy_getattr(name)
    elif name.startswith("_") and not name.startswith("__"):  # a private module, as if eager
        try:
            value = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "BoundaryGraph",
    "LabelOrder",
    "boundary_graph",
    "label_contour",
    "label_interior_points",
    "label_order",
    "label_remarkable_points",
    "label_skeletons",
    "label_thin_zones",
    "mesh_labels",
    "mesh_labels_steps",
    "KIND_NAMES",
    "PSLG",
    "STAGES",
    "ContourLoops",
    "FidelityReport",
    "InteriorPoints",
    "Mesh",
    "MeshParams",
    "MeshResult",
    "RemarkablePoints",
    "StageError",
    "ThinZones",
    "article_shape",
    "build_pslg",
    "end_points",
    "fidelity_report",
    "geodesic_loops",
    "hit_and_run",
    "inner_gradient",
    "interior_points",
    "load_sample",
    "mesh_image",
    "mesh_image_steps",
    "opening_disk",
    "outer_gradient",
    "phase_boundary",
    "read_mesh",
    "remarkable_points",
    "segment_intersections",
    "skeleton",
    "skeletons",
    "synthetic_micrograph",
    "thin_zones",
    "to_meshio",
    "topology",
    "triangulate_pslg",
    "write_mesh",
    "EffectiveProperties",
    "homogenize",
    "periodic_pairs_of",
    "use_kernels",
    "load_kernels",
    "VOLUME_STAGES",
    "VolumeMesh",
    "VolumeReport",
]
