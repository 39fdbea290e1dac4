"""What the napari widgets share: the `MeshParams` fields as form fields (their defaults,
ranges and descriptions from the one source), the segmentation read from a layer, and the
layers a stage returns put in the viewer.

Annotations are real types (no ``from __future__ import annotations``): magicgui reads them at
run time.
"""

import inspect
from dataclasses import fields
from typing import NamedTuple

import napari
import numpy as np
from napari.layers import Labels, Layer

from .._params import TRIANGULATORS, MeshParams, field_docs
from . import _convert as cv

DEFAULTS = MeshParams()
#: Each `MeshParams` field's type and description (the widgets' tooltips).
FIELD_DOCS = field_docs(MeshParams)
CONNECTIVITY = {
    "objects 8-connected (background 4)": 2,
    "objects 4-connected (background 8)": 1,
}
MODES = [cv.EACH_LABEL, cv.FOREGROUND]


class Arg(NamedTuple):
    """A parameter of a stage widget: its name, type, default (`inspect.Parameter.empty` for
    an input layer), description (the tooltip) and magicgui options."""

    name: str
    kind: type
    default: object
    doc: str
    gui: dict


def input_arg(name: str, kind: type, doc: str) -> Arg:
    """An input layer."""
    return Arg(name, kind, inspect.Parameter.empty, doc, {})


def option_arg(name: str, kind: type, default, doc: str, **gui) -> Arg:
    """An option of the widget that no `MeshParams` field holds."""
    return Arg(name, kind, default, doc, gui)


#: How a form offers the fields that are not numbers: the connectivity rule in words, the
#: triangulator by name, the periodic box with its label.
FIELD_FORMS = {
    "connectivity": (str, "objects 8-connected (background 4)", {"choices": list(CONNECTIVITY)}),
    "triangulator": (str, DEFAULTS.triangulator, {"choices": list(TRIANGULATORS)}),
    "periodic": (bool, DEFAULTS.periodic, {"label": "periodic (RVE)"}),
}


def field_arg(name: str, field: str | None = None) -> Arg:
    """The `MeshParams` field `field` (default: `name`) as the widget parameter `name`, with the
    field's default, range (``metadata["widget"]``) and description."""
    field = field or name
    if field in FIELD_FORMS:
        kind, default, gui = FIELD_FORMS[field]
    else:
        default = getattr(DEFAULTS, field)
        kind, gui = type(default), dict(FIELD_METADATA[field].get("widget", {}))
    return Arg(name, kind, default, FIELD_DOCS[field][1], gui)


FIELD_METADATA = {f.name: f.metadata for f in fields(MeshParams)}


def form_value(field: str, value):
    """A field's value as the form gives it, as `MeshParams` takes it."""
    if field == "connectivity":
        return CONNECTIVITY[value]
    return bool(value) if field == "periodic" else value


def read_layer(
    layer: Layer, otsu: bool, threshold: float, mode: str = cv.EACH_LABEL, volume: bool = False
):
    if layer is None:
        raise ValueError("choose a segmentation layer (Labels) or an Image layer")
    return cv.segmentation_from_layer(
        layer, mode=mode, threshold=None if otsu else threshold, volume=volume
    )


def segmentation_info(layer: Layer, data, mode: str, otsu: bool, threshold: float) -> dict:
    """How the segmentation was read, for the chain metadata."""
    return {
        "layer": layer.name,
        "mode": mode,
        "otsu": bool(otsu),
        "threshold": float(threshold),
        "shape": tuple(int(v) for v in np.shape(data)),
    }


def read_segmentation(layer: Layer, info: dict | None, upstream: str):
    """The segmentation read as the upstream stage read it (mode, threshold), checked."""
    if layer is None:
        raise ValueError("choose the segmentation layer (Labels) or Image layer")
    info = dict(info or {})
    labels_layer = type(layer).__name__ == "Labels"
    mode = info.get("mode", cv.EACH_LABEL)
    otsu = info.get("otsu", not labels_layer)
    threshold = info.get("threshold", 0.5)
    data, is_labels = read_layer(layer, otsu, threshold, mode)
    shape = info.get("shape")
    if shape is not None and tuple(shape) != tuple(np.shape(data)):
        raise ValueError(
            f"layer '{upstream}' was made from a {shape[0]}x{shape[1]} segmentation "
            f"('{info.get('layer')}'), but '{layer.name}' is "
            f"{np.shape(data)[0]}x{np.shape(data)[1]}: choose its segmentation"
        )
    return data, is_labels, segmentation_info(layer, data, mode, otsu, threshold)


def layer_colours(layer, values):
    """A Labels layer's own colours for these label values (None for binary or Image layers,
    or no layer)."""
    values = np.unique(np.asarray(values))
    # isinstance, not the type's name: the viewer magicgui gives widgets wraps its layers
    if not isinstance(layer, Labels) or set(values.tolist()) <= {0, 1}:
        return None
    return dict(zip(values.tolist(), cv.label_colours(layer, values), strict=True))


def replace_layers(viewer: napari.Viewer, tuples) -> list[Layer]:
    """Add layer-data tuples to the viewer, replacing layers of the same name in place."""
    added = []
    for data, meta, kind in tuples:
        layer = Layer.create(data, dict(meta), kind)
        name = meta["name"]
        if name in viewer.layers:
            idx = viewer.layers.index(name)
            viewer.layers.pop(idx)
            viewer.layers.insert(idx, layer)
        else:
            viewer.add_layer(layer)
        added.append(layer)
    return added
