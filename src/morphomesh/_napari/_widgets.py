"""The napari widgets the manifest (``napari.yaml``) names: the stage widgets
(`_stage_widgets`, one factory), the whole pipeline (`_mesh_widget`) and the effective
properties (`_properties_widget`)."""

from ._mesh_widget import MeshWidget
from ._properties_widget import EffectivePropertiesWidget
from ._stage_widgets import (
    contour_widget,
    interior_points_widget,
    pslg_widget,
    remarkable_points_widget,
    skeletons_widget,
    thin_zones_widget,
    triangulation_widget,
)

__all__ = [
    "EffectivePropertiesWidget",
    "MeshWidget",
    "contour_widget",
    "interior_points_widget",
    "pslg_widget",
    "remarkable_points_widget",
    "skeletons_widget",
    "thin_zones_widget",
    "triangulation_widget",
]
