"""napari widgets: one per morphological stage, and the whole pipeline off the GUI thread.

Each stage widget is a thin magicgui function: it reads the chosen layer (a Labels layer label
by label, or as foreground vs background; an Image layer thresholded), runs the core up to that
stage (`morphomesh.mesh_labels_steps` or `mesh_image_steps` with ``until=stage``) and returns
layer-data tuples with names derived from the input layer, so a re-run updates the same
layers. Every layer inherits the input's scale and translate. No algorithm lives here.

Annotations are real types (no ``from __future__ import annotations``): magicgui reads them at
run time.
"""

import napari
import numpy as np
from magicgui import magic_factory
from magicgui.widgets import (
    CheckBox,
    ComboBox,
    Container,
    FloatSpinBox,
    Label,
    ProgressBar,
    PushButton,
    SpinBox,
    TextEdit,
    create_widget,
)
from napari.layers import Layer
from napari.types import LayerDataTuple
from napari.utils.notifications import show_error, show_info

from .. import MeshParams, mesh_image_steps, mesh_labels_steps
from ..morphology import inner_gradient, label_contour, outer_gradient
from ..skeleton import skeleton
from . import _convert as cv

_DEFAULTS = MeshParams()
_CONNECTIVITY = {
    "objects 8-connected (background 4)": 2,
    "objects 4-connected (background 8)": 1,
}
_MODES = [cv.EACH_LABEL, cv.FOREGROUND]


def _segmentation(layer: Layer, otsu: bool, threshold: float, mode: str = cv.EACH_LABEL):
    if layer is None:
        raise ValueError("choose a segmentation layer (Labels) or an Image layer")
    return cv.segmentation_from_layer(layer, mode=mode, threshold=None if otsu else threshold)


def _steps(data, is_labels, **kw):
    return (mesh_labels_steps if is_labels else mesh_image_steps)(data, **kw)


def _run_until(layer, stage, otsu, threshold, mode=cv.EACH_LABEL, **params):
    data, is_labels = _segmentation(layer, otsu, threshold, mode)
    gen = _steps(data, is_labels, until=stage, report=False, **params)
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value


@magic_factory(
    call_button="Contour", footprint={"choices": ["cross", "square"]}, mode={"choices": _MODES}
)
def contour_widget(
    layer: Layer,
    footprint: str = "cross",
    mode: str = cv.EACH_LABEL,
    otsu: bool = True,
    threshold: float = 0.5,
) -> LayerDataTuple:
    """Inner gradient ∂⁻ℓ of every label (binary: ∂⁻(Xᶜ) = 1, ∂⁻X = 2), as a Labels layer.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels: X = label > 0) or an Image layer to threshold.
    footprint : str
        The unit element B: the cross (pixels sharing an edge with the other phase) or the
        3×3 square (pixels touching it at a corner too).
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method.
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    data, is_labels = _segmentation(layer, otsu, threshold, mode)
    meta = cv.layer_meta(layer)
    if is_labels and footprint == "cross":
        contour = label_contour(data)
    elif is_labels:
        from scipy import ndimage as ndi

        contour = ndi.minimum_filter(data, 3, mode="nearest") != ndi.maximum_filter(
            data, 3, mode="nearest"
        )
    else:
        contour = inner_gradient(data, footprint=footprint) | outer_gradient(
            data, footprint=footprint
        )
    return cv.contour_tuple(contour, data, layer.name, meta)


@magic_factory(call_button="Thin zones", radius={"min": 0.5, "max": 50.0, "step": 0.5})
def thin_zones_widget(
    layer: Layer,
    radius: float = _DEFAULTS.thin_radius,
    otsu: bool = True,
    threshold: float = 0.5,
) -> LayerDataTuple:
    """Thin zones P(X) = X \\ (X ∘ B(r)) (1), narrow gaps P(Xᶜ) (2), their contours (3, 4).

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    radius : float
        r, in pixels: parts narrower than about 2r are thin.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method.
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    res = _run_until(layer, "thin zones", otsu, threshold, thin_radius=radius)
    return cv.thin_tuple(res.thin, layer.name, cv.layer_meta(layer))


@magic_factory(call_button="Skeletons")
def skeletons_widget(layer: Layer, otsu: bool = True, threshold: float = 0.5) -> LayerDataTuple:
    """Skeletons S(X) (1) and S(Xᶜ) (2), thinned over the whole image, as a Labels layer.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method.
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    data, is_labels = _segmentation(layer, otsu, threshold)
    values = np.unique(data) if is_labels else None
    if is_labels and len(values) == 2:  # two labels: the higher is X
        data, is_labels = data == values[1], False
    if is_labels:
        res = _run_until(layer, "skeletons", otsu, threshold)
        return cv.skeleton_tuple(
            res.skeleton, res.skeleton_complement, layer.name, cv.layer_meta(layer)
        )
    return cv.skeleton_tuple(skeleton(data), skeleton(~data), layer.name, cv.layer_meta(layer))


@magic_factory(
    call_button="Remarkable points",
    connectivity={"choices": list(_CONNECTIVITY)},
    max_depth={"min": 0.5, "max": 50.0},
)
def remarkable_points_widget(
    layer: Layer,
    connectivity: str = "objects 8-connected (background 4)",
    max_depth: float = _DEFAULTS.max_depth,
    otsu: bool = True,
    threshold: float = 0.5,
) -> LayerDataTuple:
    """Skeleton end points carried to the contour: convexities red, concavities green, cusps blue.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    connectivity : str
        Which phase joins pixels that touch only at a corner.
    max_depth : float
        End points farther than this from the contour (pixels) are not remarkable.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method.
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    res = _run_until(
        layer,
        "remarkable points",
        otsu,
        threshold,
        connectivity=_CONNECTIVITY[connectivity],
        max_depth=max_depth,
    )
    return cv.remarkable_tuple(res.remarkable, layer.name, cv.layer_meta(layer))


@magic_factory(
    call_button="PSLG",
    connectivity={"choices": list(_CONNECTIVITY)},
    spacing={"min": 1.0, "max": 200.0},
    tolerance={"min": 0.75, "max": 1.5, "step": 0.05},
)
def pslg_widget(
    layer: Layer,
    spacing: float = _DEFAULTS.spacing,
    thin_radius: float = _DEFAULTS.thin_radius,
    thin_factor: float = _DEFAULTS.thin_factor,
    tolerance: float = _DEFAULTS.tolerance,
    connectivity: str = "objects 8-connected (background 4)",
    otsu: bool = True,
    threshold: float = 0.5,
) -> list[LayerDataTuple]:
    """The PSLG: one path per contour chain (Shapes) and its vertices (Points).

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    spacing : float
        λ, the largest geodesic length of a contour segment (pixels).
    thin_radius : float
        r of the opening that finds thin zones (pixels).
    thin_factor : float
        f: the contour is sampled f times denser in thin zones.
    tolerance : float
        Largest distance from a segment to the boundary it replaces (pixels).
    connectivity : str
        Which phase joins pixels that touch only at a corner.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method.
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    res = _run_until(
        layer,
        "pslg",
        otsu,
        threshold,
        spacing=spacing,
        thin_radius=thin_radius,
        thin_factor=thin_factor,
        tolerance=tolerance,
        connectivity=_CONNECTIVITY[connectivity],
    )
    meta = cv.layer_meta(layer)
    return [
        *cv.pslg_tuples(res.pslg, layer.name, meta),
        cv.junction_tuple(res.pslg, layer.name, meta),
    ]


@magic_factory(call_button="Interior points", interior_spacing={"min": 1.0, "max": 500.0})
def interior_points_widget(
    layer: Layer,
    interior_spacing: float = _DEFAULTS.interior_spacing,
    spacing: float = _DEFAULTS.spacing,
    thin_factor: float = _DEFAULTS.thin_factor,
    seed: int = 0,
    otsu: bool = True,
    threshold: float = 0.5,
) -> LayerDataTuple:
    """Interior points of X and Xᶜ from the seeded hit-and-run walk with repulsion.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    interior_spacing : float
        θ, the repulsion distance between interior points (pixels).
    spacing : float
        λ, the contour spacing of the PSLG the points keep away from (pixels).
    thin_factor : float
        f: points are f times denser in thin zones.
    seed : int
        Seed of the walk: the same seed gives the same points.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method.
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    res = _run_until(
        layer,
        "interior points",
        otsu,
        threshold,
        interior_spacing=interior_spacing,
        spacing=spacing,
        thin_factor=thin_factor,
        seed=seed,
    )
    return cv.interior_tuple(res.interior, layer.name, cv.layer_meta(layer))


@magic_factory(call_button="Triangulate", min_angle={"min": 0.0, "max": 34.0})
def triangulation_widget(
    layer: Layer,
    spacing: float = _DEFAULTS.spacing,
    interior_spacing: float = _DEFAULTS.interior_spacing,
    min_angle: float = _DEFAULTS.min_angle,
    seed: int = 0,
    as_shapes: bool = False,
    otsu: bool = True,
    threshold: float = 0.5,
) -> list[LayerDataTuple]:
    """The constrained Delaunay triangulation of both phases, drawn over the image.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    spacing : float
        λ, the contour spacing (pixels).
    interior_spacing : float
        θ, the interior spacing (pixels).
    min_angle : float
        Triangle's quality bound (degrees).
    seed : int
        Seed of the interior point process.
    as_shapes : bool
        Also add the triangles as a Shapes layer (selectable; up to 5000 triangles).
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method.
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    res = _run_until(
        layer,
        "triangulation",
        otsu,
        threshold,
        spacing=spacing,
        interior_spacing=interior_spacing,
        min_angle=min_angle,
        seed=seed,
    )
    meta = cv.layer_meta(layer)
    colours = _colours(layer, res.mesh)
    out = [cv.mesh_surface_tuple(res.mesh, layer.name, meta, colours)]
    if as_shapes:
        out.append(cv.mesh_shapes_tuple(res.mesh, layer.name, meta, colours))
    return out


def _colours(layer, mesh):
    """A Labels layer's own colours for the mesh's labels (None for binary or Image layers)."""
    values = np.unique(mesh.phase)
    if type(layer).__name__ != "Labels" or set(values.tolist()) <= {0, 1}:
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


class MeshWidget(Container):
    """The whole pipeline in one widget, run off the GUI thread with a progress bar per stage.

    Adds every stage's layer over the input and shows the fidelity report (Hausdorff
    distances, topology, element count, angle quality). A failure is shown as a napari
    notification naming the stage.
    """

    def __init__(self, napari_viewer: napari.viewer.Viewer):
        super().__init__(labels=True)
        viewer = napari_viewer
        self._viewer = viewer
        self.worker = None
        self.result = None
        self.running = False
        self._layer = create_widget(annotation=Layer, label="segmentation")
        fields = MeshParams.__dataclass_fields__
        self._params = {}
        for name in (
            "spacing",
            "interior_spacing",
            "thin_radius",
            "thin_factor",
            "tolerance",
            "min_angle",
        ):
            w = FloatSpinBox(
                value=getattr(_DEFAULTS, name),
                min=0.0 if name == "min_angle" else 0.05,
                max=1000.0,
                step=0.05 if name == "tolerance" else 0.5,
                label=name.replace("_", " "),
                tooltip=_tooltip(name),
            )
            self._params[name] = w
        self._params["smoothing"] = SpinBox(
            value=_DEFAULTS.smoothing,
            min=0,
            max=50,
            label="smoothing",
            tooltip=_tooltip("smoothing"),
        )
        self._params["seed"] = SpinBox(
            value=0, min=0, max=2**31 - 1, label="seed", tooltip=_tooltip("seed")
        )
        self._connectivity = ComboBox(
            choices=list(_CONNECTIVITY), label="connectivity", tooltip=_tooltip("connectivity")
        )
        self._triangulator = ComboBox(
            choices=["triangle", "cdt"],
            value="triangle",
            label="triangulator",
            tooltip=_tooltip("triangulator"),
        )
        self._mode = ComboBox(
            choices=_MODES,
            value=cv.EACH_LABEL,
            label="labels",
            tooltip="a Labels layer: mesh each label as its own region, or foreground "
            "(label > 0) vs background",
        )
        self._otsu = CheckBox(value=True, label="otsu (grey images)")
        self._threshold = FloatSpinBox(value=0.5, min=-1e9, max=1e9, label="threshold")
        self._shapes = CheckBox(value=False, label="triangles as shapes")
        self._button = PushButton(text="Mesh segmentation")
        self._progress = ProgressBar(value=0, min=0, max=100, label="progress")
        self._stage = Label(value="", label="stage")
        self._report = TextEdit(value="", label="report")
        self._report.native.setReadOnly(True)
        assert set(self._params) <= set(fields)
        self.extend(
            [
                self._layer,
                *self._params.values(),
                self._connectivity,
                self._triangulator,
                self._mode,
                self._otsu,
                self._threshold,
                self._shapes,
                self._button,
                self._progress,
                self._stage,
                self._report,
            ]
        )
        self._button.changed.connect(self.run)
        self._layer.changed.connect(self._on_layer)
        self._on_layer()
        viewer.layers.events.inserted.connect(self._layer.reset_choices)
        viewer.layers.events.removed.connect(self._layer.reset_choices)

    def _on_layer(self, *_):
        """Otsu is for grey Image layers: off for a Labels layer."""
        layer = self._layer.value
        self._otsu.value = type(layer).__name__ != "Labels"

    def params(self) -> MeshParams:
        """The parameters as set in the widget."""
        values = {k: w.value for k, w in self._params.items()}
        values["connectivity"] = _CONNECTIVITY[self._connectivity.value]
        values["triangulator"] = self._triangulator.value
        return MeshParams(**values)

    def run(self, *_):
        """Start the pipeline in a worker thread; returns the worker (None on bad input)."""
        from napari.qt.threading import create_worker

        layer = self._layer.value
        try:
            data, is_labels = _segmentation(
                layer, self._otsu.value, self._threshold.value, self._mode.value
            )
            params = self.params()
        except (ValueError, TypeError) as exc:
            self._fail(exc)
            return None
        self._base = layer.name
        self._meta = cv.layer_meta(layer)
        self._button.enabled = False
        self._progress.value = 0
        self._report.value = ""
        self.running = True
        self._layer_obj = layer
        self.worker = create_worker(
            mesh_labels_steps if is_labels else mesh_image_steps,
            data,
            params=params,
            _connect={
                "yielded": self._on_progress,
                "returned": self._on_done,
                "errored": self._fail,  # handled here: not re-raised in the event loop
                "finished": self._on_finished,
            },
        )
        return self.worker

    def _on_progress(self, step):
        stage, fraction = step
        self._stage.value = stage
        self._progress.value = int(round(100 * fraction))

    def _on_done(self, result):
        self.result = result
        replace_layers(
            self._viewer,
            cv.result_tuples(
                result,
                self._base,
                self._meta,
                with_shapes=self._shapes.value,
                colours=_colours(self._layer_obj, result.mesh),
            ),
        )
        self._progress.value = 100
        self._stage.value = "done"
        self._report.value = result.report.summary()
        show_info(
            f"morphomesh: {result.mesh.n_triangles} triangles; "
            f"{'all checks pass' if result.report.ok else 'some checks FAILED'}"
        )

    def _fail(self, exc):
        self._stage.value = "failed"
        self._report.value = f"{type(exc).__name__}: {exc}"
        show_error(f"morphomesh: {exc}")

    def _on_finished(self):
        self._button.enabled = True
        self.running = False


def _tooltip(name: str) -> str:
    """The parameter's description from `MeshParams`' docstring."""
    doc = MeshParams.__doc__ or ""
    lines = doc.splitlines()
    for k, line in enumerate(lines):
        if line.strip().startswith(f"{name} :"):
            out = []
            for nxt in lines[k + 1 :]:
                if not nxt.startswith(" " * 8):
                    break
                out.append(nxt.strip())
            return " ".join(out)
    return ""
