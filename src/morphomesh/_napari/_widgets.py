"""The napari widgets the manifest (``napari.yaml``) names: the stage widgets
(`_stage_widgets`, one factory), the whole pipeline (`_mesh_widget`) and the effective
properties (`_properties_widget`)."""

from . import _stage_widgets
from ._mesh_widget import MeshWidget
from ._properties_widget import EffectivePropertiesWidget
from ._stage_widgets import *  # noqa: F403  (the seven stage widgets)

__all__ = ["EffectivePropertiesWidget", "MeshWidget", *_stage_widgets.__all__]
