"""Volumes: the method of the article carried to 3D (METHOD.md, Part 3).

One module per stage: `_rule` (the saddle rule of the 2×2×2 blocks), `_surface` (the exact
surface of the resolved partition), then the simplified surface, the interior points and the
tetrahedralisation.
"""

from ._pipeline import (
    VOLUME_STAGES,
    interior_points_of,
    mesh_volume,
    rank_values,
    tetrahedra_of,
    volume_steps,
)
from ._report import VolumeReport, volume_report

__all__ = [
    "VOLUME_STAGES",
    "VolumeReport",
    "interior_points_of",
    "mesh_volume",
    "rank_values",
    "tetrahedra_of",
    "volume_report",
    "volume_steps",
]
