"""The fidelity report: how faithful a mesh is to the pixels, and how good its triangles are.

Used by the tests, the benchmarks, the napari widget and the command line. Every figure is
computed from the mesh and the image alone, so it can be checked on any mesh, however it was
made. One check per module:

- `_distances`: the Hausdorff distances of every interface (with the point-to-set distances of
  `_nearest`);
- `_topology`: components and holes of every label, image against mesh;
- `_junctions`: which labels touch, and where three meet;
- `_pixels`: the pixel centres in a triangle of their own label;
- `_quality`: angles, radius ratios, areas and conformity;
- `_torus`: the checks of a periodic mesh, on the torus;

with the image's figures computed once (`_image_side`), the mesh's (`_mesh_side`), and
`fidelity_report` (`_report`) running the flat (`_flat`) or the torus checks in a pool
(`_executor`).
"""

from ._executor import SIDE_BY_SIDE_PIXELS
from ._image_side import ImageSide
from ._labels import phase_boundary
from ._nearest import hausdorff
from ._pixels import pixel_phase
from ._report import fidelity_report
from ._topology import topology
from ._value import FidelityReport

__all__ = [
    "SIDE_BY_SIDE_PIXELS",
    "FidelityReport",
    "ImageSide",
    "fidelity_report",
    "hausdorff",
    "phase_boundary",
    "pixel_phase",
    "topology",
]
