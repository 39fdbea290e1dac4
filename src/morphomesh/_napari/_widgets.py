"""napari widgets: one per morphological stage, and the whole pipeline off the GUI thread.

Each stage widget is a thin magicgui function of the previous stage's layers:

* contour, thin zones, skeletons, remarkable points: the segmentation (a Labels layer label by
  label, or as foreground vs background; an Image layer thresholded) → Labels / Points layers;
* PSLG: the segmentation + a Points layer of remarkable points → a Shapes layer of the PSLG;
* interior points: the segmentation + the PSLG (Shapes) → a Points layer;
* triangulation: the PSLG (Shapes) + a Points layer of interior points → a Surface layer.

Any of those layers can be edited by hand before the next stage. Each widget sets its own
parameters; the others come from its input layer's ``metadata["morphomesh"]`` (see
`_chain`). The widget reads the layers on the GUI thread, then the core runs in a napari
worker thread with a progress bar (`_chain` holds the stage generators); the layers it returns
have names derived from the segmentation and replace those of the same name, so a re-run
updates them. Every layer inherits the input's scale and translate. No algorithm lives here.

Annotations are real types (no ``from __future__ import annotations``): magicgui reads them at
run time.
"""

from dataclasses import replace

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
from napari.layers import Labels, Layer, Points, Shapes
from napari.qt.threading import GeneratorWorker, WorkerBase, create_worker
from napari.utils.notifications import show_error, show_info, show_warning

from .. import MeshParams, mesh_image_steps, mesh_labels_steps
from . import _chain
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


def _segmentation_info(layer: Layer, data, mode: str, otsu: bool, threshold: float) -> dict:
    """How the segmentation was read, for the chain metadata."""
    return {
        "layer": layer.name,
        "mode": mode,
        "otsu": bool(otsu),
        "threshold": float(threshold),
        "shape": tuple(int(v) for v in np.shape(data)),
    }


def _read_segmentation(layer: Layer, info: dict | None, upstream: str):
    """The segmentation read as the upstream stage read it (mode, threshold), checked."""
    if layer is None:
        raise ValueError("choose the segmentation layer (Labels) or Image layer")
    info = dict(info or {})
    labels_layer = type(layer).__name__ == "Labels"
    mode = info.get("mode", cv.EACH_LABEL)
    otsu = info.get("otsu", not labels_layer)
    threshold = info.get("threshold", 0.5)
    data, is_labels = _segmentation(layer, otsu, threshold, mode)
    shape = info.get("shape")
    if shape is not None and tuple(shape) != tuple(np.shape(data)):
        raise ValueError(
            f"layer '{upstream}' was made from a {shape[0]}x{shape[1]} segmentation "
            f"('{info.get('layer')}'), but '{layer.name}' is "
            f"{np.shape(data)[0]}x{np.shape(data)[1]}: choose its segmentation"
        )
    return data, is_labels, _segmentation_info(layer, data, mode, otsu, threshold)


def _drive(gen):
    return (yield from gen)


def _worker(viewer, gen, stage: str) -> GeneratorWorker:
    """A worker (not started: the widget starts it, see `_init_stage`) running a stage
    generator of `_chain`, with a progress bar; its layers replace those of the same name."""

    def returned(out):
        tuples, message = out
        replace_layers(viewer, tuples)
        if message:
            show_info(f"morphomesh: {message}")

    def errored(exc):
        show_error(f"morphomesh, stage '{stage}': {exc}")

    return create_worker(
        _drive,
        gen,
        _start_thread=False,
        _progress={"total": _chain.N_STEPS[stage], "desc": f"morphomesh: {stage}"},
        _connect={"returned": returned, "errored": errored},
    )


def _init_stage(widget) -> None:
    """Start the worker a call returns, with the call button off until it ends."""

    def launch(worker):
        if not isinstance(worker, WorkerBase):
            return
        widget.call_button.enabled = False
        worker.finished.connect(lambda: setattr(widget.call_button, "enabled", True))
        worker.start()

    widget.called.connect(launch)


def _init_segmentation_stage(widget) -> None:
    """`_init_stage`, and the Otsu box off (and the threshold unused) on a Labels layer."""
    _init_stage(widget)

    def sync(*_):
        labels = type(widget.layer.value).__name__ == "Labels"
        widget.otsu.value = not labels
        widget.otsu.enabled = not labels
        widget.threshold.enabled = not labels

    widget.layer.changed.connect(sync)
    sync()


def _upstream_summary(layers, stage: str) -> str:
    """What the input layers carry: the parameters of the stages before `stage`, and the
    segmentation they were made from."""
    shown, parts, seg = set(), [], None
    for layer in layers:
        if layer is None:
            continue
        info = cv.chain_info(getattr(layer, "metadata", None))
        if info is None:
            parts.append(f"'{layer.name}': no morphomesh metadata (defaults)")
            continue
        seg = seg or info.get("segmentation", {})
        p = info.get("params", {})
        order = list(cv.STAGE_FIELDS)
        made = info.get("stage")
        upto = order[: order.index(made) + 1] if made in order else []
        fields = [f for s in upto if s != stage for f in cv.STAGE_FIELDS[s] if f not in shown]
        shown.update(fields)
        parts += [f"{f.replace('_', ' ')} {p[f]}" for f in fields if f in p]
    if seg:
        parts.insert(0, f"segmentation '{seg.get('layer', '?')}' ({seg.get('mode', '')})")
    return ", ".join(parts)


def _init_chained_stage(widget, inputs: tuple, stage: str) -> None:
    """`_init_stage`, a line showing the parameters the input layers carry, and the
    segmentation they were made from chosen when that layer is in the viewer."""
    _init_stage(widget)
    summary = Label(value="", name="upstream", label="upstream", gui_only=True)
    sources = [getattr(widget, name) for name in inputs]
    widget.insert(max(widget.index(s) for s in sources) + 1, summary)

    def sync(*_):
        layers = [s.value for s in sources]
        summary.value = _upstream_summary(layers, stage)
        info = cv.chain_info(getattr(layers[0], "metadata", None))
        seg = getattr(widget, "segmentation", None)
        name = (info or {}).get("segmentation", {}).get("layer")
        if seg is not None and name is not None:
            match = [c for c in seg.choices if getattr(c, "name", None) == name]
            if match:
                seg.value = match[0]

    for name, s in zip(inputs, sources, strict=True):  # start with a layer of the right stage
        made = [c for c in s.choices if _stage_of(c) == _INPUT_STAGES[name]]
        if made and _stage_of(s.value) != _INPUT_STAGES[name]:
            s.value = made[-1]
        s.changed.connect(sync)
    sync()


#: The stage that makes each chained widget's input.
_INPUT_STAGES = {"remarkable": "remarkable points", "pslg": "pslg", "interior": "interior points"}


def _stage_of(layer):
    return (cv.chain_info(getattr(layer, "metadata", None)) or {}).get("stage")


@magic_factory(
    call_button="Contour",
    footprint={"choices": ["cross", "square"]},
    mode={"choices": _MODES},
    widget_init=_init_segmentation_stage,
)
def contour_widget(
    layer: Layer,
    footprint: str = "cross",
    mode: str = cv.EACH_LABEL,
    otsu: bool = False,
    threshold: float = 0.5,
    viewer: napari.Viewer = None,
) -> GeneratorWorker:
    """Inner gradient ∂⁻ℓ of every label (binary: ∂⁻(Xᶜ) = 1, ∂⁻X = 2), as a Labels layer.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels: each label, or X = label > 0) or an Image layer to threshold.
    footprint : str
        The unit element B: the cross (pixels sharing an edge with the other phase) or the
        3×3 square (pixels touching it at a corner too).
    mode : str
        A Labels layer: each label its own region, or foreground vs background.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method (off for Labels layers).
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    data, is_labels = _segmentation(layer, otsu, threshold, mode)
    gen = _chain.contour_stage(
        data, is_labels, footprint=footprint, base=layer.name, meta=cv.layer_meta(layer)
    )
    return _worker(viewer, gen, "contour")


@magic_factory(
    call_button="Thin zones",
    radius={"min": 0.5, "max": 50.0, "step": 0.5},
    mode={"choices": _MODES},
    widget_init=_init_segmentation_stage,
)
def thin_zones_widget(
    layer: Layer,
    radius: float = _DEFAULTS.thin_radius,
    mode: str = cv.EACH_LABEL,
    otsu: bool = False,
    threshold: float = 0.5,
    viewer: napari.Viewer = None,
) -> GeneratorWorker:
    """Thin zones P(ℓ) of every label (1) and their contour part P_g (2), as a Labels layer.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    radius : float
        r, in pixels: parts narrower than about 2r are thin.
    mode : str
        A Labels layer: each label its own region, or foreground vs background.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method (off for Labels layers).
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    data, is_labels = _segmentation(layer, otsu, threshold, mode)
    gen = _chain.thin_zones_stage(
        data, is_labels, radius=radius, base=layer.name, meta=cv.layer_meta(layer)
    )
    return _worker(viewer, gen, "thin zones")


@magic_factory(
    call_button="Skeletons", mode={"choices": _MODES}, widget_init=_init_segmentation_stage
)
def skeletons_widget(
    layer: Layer,
    mode: str = cv.EACH_LABEL,
    otsu: bool = False,
    threshold: float = 0.5,
    viewer: napari.Viewer = None,
) -> GeneratorWorker:
    """Skeletons S(X) (1) and S(Xᶜ) (2), as a Labels layer.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    mode : str
        A Labels layer: each label its own region, or foreground vs background.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method (off for Labels layers).
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    data, is_labels = _segmentation(layer, otsu, threshold, mode)
    gen = _chain.skeletons_stage(data, is_labels, base=layer.name, meta=cv.layer_meta(layer))
    return _worker(viewer, gen, "skeletons")


@magic_factory(
    call_button="Remarkable points",
    connectivity={"choices": list(_CONNECTIVITY)},
    max_depth={"min": 0.5, "max": 50.0},
    periodic={"label": "periodic (RVE)"},
    mode={"choices": _MODES},
    widget_init=_init_segmentation_stage,
)
def remarkable_points_widget(
    layer: Layer,
    connectivity: str = "objects 8-connected (background 4)",
    max_depth: float = _DEFAULTS.max_depth,
    periodic: bool = False,
    mode: str = cv.EACH_LABEL,
    otsu: bool = False,
    threshold: float = 0.5,
    viewer: napari.Viewer = None,
) -> GeneratorWorker:
    """The first stage of the chain: skeleton end points carried to the contour, as a Points
    layer (convexities red, concavities green, cusps blue).

    Its kind, label and graph edge are the layer's features; how the segmentation was read
    and the parameters are in its metadata, for the PSLG stage. Add, delete or move points
    by hand, then run the PSLG stage on the edited layer.

    Parameters
    ----------
    layer : Layer
        The segmentation (Labels) or an Image layer to threshold.
    connectivity : str
        Which phase joins pixels that touch only at a corner (used by every later stage).
    max_depth : float
        End points farther than this from the contour (pixels) are not remarkable.
    periodic : bool
        The segmentation is one tile of a periodic medium: the chain meshes it periodically
        (its later stages take this from the layers).
    mode : str
        A Labels layer: each label its own region, or foreground vs background.
    otsu : bool
        For a grey Image layer: threshold it with Otsu's method (off for Labels layers).
    threshold : float
        For a grey Image layer when Otsu is off: X = image > threshold.
    """
    data, is_labels = _segmentation(layer, otsu, threshold, mode)
    params = _chain.stage_params(
        MeshParams(),
        "remarkable points",
        {
            "connectivity": _CONNECTIVITY[connectivity],
            "max_depth": max_depth,
            "periodic": bool(periodic),
        },
    )
    gen = _chain.remarkable_stage(
        data,
        is_labels,
        params=params,
        base=layer.name,
        meta=cv.layer_meta(layer),
        segmentation=_segmentation_info(layer, data, mode, otsu, threshold),
    )
    return _worker(viewer, gen, "remarkable points")


@magic_factory(
    call_button="PSLG",
    spacing={"min": 1.0, "max": 200.0},
    tolerance={"min": 0.75, "max": 1.5, "step": 0.05},
    k_max={"min": 1.0, "max": 10.0},
    widget_init=lambda w: _init_chained_stage(w, ("remarkable",), "pslg"),
)
def pslg_widget(
    segmentation: Layer,
    remarkable: Points,
    spacing: float = _DEFAULTS.spacing,
    thin_radius: float = _DEFAULTS.thin_radius,
    thin_factor: float = _DEFAULTS.thin_factor,
    tolerance: float = _DEFAULTS.tolerance,
    k_max: float = _DEFAULTS.k_max,
    viewer: napari.Viewer = None,
) -> GeneratorWorker:
    """The PSLG from the segmentation and a layer of remarkable points (as edited): one path
    per interface chain and per border segment (Shapes), its vertices and junctions (Points).

    The segmentation is read as the remarkable points stage read it, with its connectivity
    (both from the Points layer's metadata). Points added by hand go to the nearest contour
    corner. The Shapes layer carries the PSLG and every parameter so far, for the next stages.

    Parameters
    ----------
    segmentation : Layer
        The segmentation the remarkable points were found on.
    remarkable : Points
        The remarkable points (the output of the remarkable points stage, edited or not; a new
        Points layer works too: default connectivity).
    spacing : float
        λ, the largest geodesic length of a contour segment (pixels).
    thin_radius : float
        r of the opening that finds thin zones (pixels); also used for the interior points.
    thin_factor : float
        f: the contour, and the interior points, are f times denser in thin zones.
    tolerance : float
        Largest distance from a segment to the boundary it replaces (pixels).
    k_max : float
        Largest ratio of geodesic to Euclidean length of a segment.
    """
    if remarkable is None:
        raise ValueError("choose a Points layer of remarkable points")
    info = cv.chain_info(remarkable.metadata)
    data, is_labels, seg = _read_segmentation(segmentation, _seg(info), remarkable.name)
    params = _chain.stage_params(
        _chain.params_from(info),
        "pslg",
        dict(
            spacing=spacing,
            thin_radius=thin_radius,
            thin_factor=thin_factor,
            tolerance=tolerance,
            k_max=k_max,
        ),
    )
    features = remarkable.features.copy()
    gen = _chain.pslg_stage(
        data,
        is_labels,
        np.array(remarkable.data, dtype=np.float64),
        features,
        params=params,
        base=segmentation.name,
        meta=cv.layer_meta(segmentation),
        segmentation=seg,
        sources={"segmentation": segmentation.name, "remarkable points": remarkable.name},
        edited=["remarkable points"] if cv.edited(remarkable.data, remarkable.metadata) else [],
    )
    return _worker(viewer, gen, "pslg")


@magic_factory(
    call_button="Interior points",
    interior_spacing={"min": 1.0, "max": 500.0},
    seed={"min": 0, "max": 2**31 - 1},
    widget_init=lambda w: _init_chained_stage(w, ("pslg",), "interior points"),
)
def interior_points_widget(
    segmentation: Layer,
    pslg: Shapes,
    interior_spacing: float = _DEFAULTS.interior_spacing,
    avoid_factor: float = _DEFAULTS.avoid_factor,
    seed: int = 0,
    viewer: napari.Viewer = None,
) -> GeneratorWorker:
    """Interior points of every region, kept away from the PSLG (as edited), by the seeded
    hit-and-run walk with repulsion, as a Points layer.

    The thin radius and factor come from the PSLG layer's metadata. Move, add or delete
    points by hand, then triangulate the edited layer.

    Parameters
    ----------
    segmentation : Layer
        The segmentation the PSLG was built on.
    pslg : Shapes
        The PSLG layer of the PSLG stage (vertices may have been moved by hand).
    interior_spacing : float
        θ, the repulsion distance between interior points (pixels).
    avoid_factor : float
        β: points stay β × their spacing away from the PSLG.
    seed : int
        Seed of the walk: the same seed gives the same points.
    """
    if pslg is None:
        raise ValueError("choose the PSLG layer (Shapes) of the PSLG stage")
    info = cv.chain_info(pslg.metadata)
    graph, moved = cv.pslg_from_shapes(pslg.data, pslg.metadata, name=pslg.name)
    data, is_labels, seg = _read_segmentation(segmentation, _seg(info), pslg.name)
    params = _chain.stage_params(
        _chain.params_from(info),
        "interior points",
        dict(interior_spacing=interior_spacing, avoid_factor=avoid_factor, seed=seed),
    )
    gen = _chain.interior_stage(
        data,
        is_labels,
        graph,
        params=params,
        base=segmentation.name,
        meta=cv.layer_meta(segmentation),
        segmentation=seg,
        sources={"segmentation": segmentation.name, "pslg": pslg.name},
        edited=_edited(info, moved),
    )
    return _worker(viewer, gen, "interior points")


@magic_factory(
    call_button="Triangulate",
    min_angle={"min": 0.0, "max": 34.0},
    smoothing={"min": 0, "max": 50},
    triangulator={"choices": ["triangle", "cdt"]},
    widget_init=lambda w: _init_chained_stage(w, ("pslg", "interior"), "triangulation"),
)
def triangulation_widget(
    pslg: Shapes,
    interior: Points,
    min_angle: float = _DEFAULTS.min_angle,
    smoothing: int = _DEFAULTS.smoothing,
    triangulator: str = _DEFAULTS.triangulator,
    coarsen: bool = _DEFAULTS.coarsen,
    viewer: napari.Viewer = None,
) -> GeneratorWorker:
    """The constrained Delaunay triangulation of the PSLG (as edited) and the interior points
    (as edited), drawn over the image as a Surface layer (values: the phase).

    Every other parameter comes from the input layers' metadata; fed the unedited layers of
    the stages before, the mesh is `mesh_image`'s (or `mesh_labels`') with those parameters.

    Parameters
    ----------
    pslg : Shapes
        The PSLG layer of the PSLG stage.
    interior : Points
        The interior points (the interior points stage's layer, edited or not).
    min_angle : float
        Triangle's quality bound (degrees).
    smoothing : int
        Rounds of guarded smoothing of the free vertices (0: the interior points stay where
        they are).
    triangulator : str
        'triangle' (Shewchuk's Triangle) or 'cdt' (the CDT library, MPL-2.0; its Steiner
        points the bound does not need are then removed, the interior points kept).
    coarsen : bool
        Remove the vertices the quality bound does not need after refinement (fewer
        triangles, the boundary the same set of points; the edited interior points may then not
        all be vertices).
    """
    if pslg is None or interior is None:
        raise ValueError("choose the PSLG layer (Shapes) and a Points layer of interior points")
    info = cv.chain_info(pslg.metadata)
    graph, moved = cv.pslg_from_shapes(pslg.data, pslg.metadata, name=pslg.name)
    points = cv.interior_from_points(
        interior.data, interior.features, graph.shape, name=interior.name
    )
    inner = cv.chain_info(interior.metadata)
    params = _chain.params_from(info)
    edited = _edited(info, moved)
    if inner is not None:
        carried = _chain.params_from(inner)
        params = replace(
            params, **{f: getattr(carried, f) for f in cv.STAGE_FIELDS["interior points"]}
        )
        if inner.get("pslg_key") != cv.fingerprint(graph.vertices):
            show_warning(
                f"morphomesh: the points of '{interior.name}' were placed for another PSLG "
                f"than '{pslg.name}' (built or edited since): run the interior points stage "
                "again to keep them away from its segments"
            )
    if cv.edited(interior.data, interior.metadata):
        edited.append("interior points")
    params = _chain.stage_params(
        params,
        "triangulation",
        dict(min_angle=min_angle, smoothing=smoothing, triangulator=triangulator, coarsen=coarsen),
    )
    seg = _seg(info)
    base = seg.get("layer") or pslg.name
    source = viewer.layers[base] if viewer is not None and base in viewer.layers else None
    gen = _chain.triangulation_stage(
        graph,
        points,
        params=params,
        base=base,
        meta=cv.layer_meta(pslg),
        segmentation=seg,
        sources={"pslg": pslg.name, "interior points": interior.name},
        edited=edited,
        colours=_colours(source, graph.values),
    )
    return _worker(viewer, gen, "triangulation")


def _edited(pslg_info, moved: int) -> list:
    """The layers edited by hand up to the PSLG layer (its own vertices moved or not)."""
    out = list((pslg_info or {}).get("edited", []))
    return out + ["PSLG"] if moved else out


def _seg(info) -> dict:
    return dict((info or {}).get("segmentation") or {})


def _colours(layer, values):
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


class MeshWidget(Container):
    """The whole pipeline in one widget, run off the GUI thread with a progress bar per stage.

    Adds every stage's layer over the input and shows the fidelity report (Hausdorff
    distances, topology, element count, angle quality). A failure is shown as a napari
    notification naming the stage. The remarkable points, PSLG and interior points layers carry
    the chain metadata, so the stage widgets can take over from them (edit the interior points,
    triangulate again).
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
        self._periodic = CheckBox(value=False, label="periodic (RVE)", tooltip=_tooltip("periodic"))
        self._coarsen = CheckBox(
            value=_DEFAULTS.coarsen, label="coarsen", tooltip=_tooltip("coarsen")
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
                self._periodic,
                self._coarsen,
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
        values["periodic"] = bool(self._periodic.value)
        values["coarsen"] = bool(self._coarsen.value)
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
        self._seg_info = _segmentation_info(
            layer, data, self._mode.value, self._otsu.value, self._threshold.value
        )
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
                colours=_colours(self._layer_obj, result.mesh.phase),
                segmentation=self._seg_info,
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


class EffectivePropertiesWidget(Container):
    """Effective properties of a meshed image: one conductivity (or E, ν) per phase or label,
    the tensor shown in the widget, the fluctuation field of the first load case drawn as the
    values of a Surface layer over the image.

    With "periodic" on (the default for a periodic mesh: "periodic (RVE)" on in Mesh
    segmentation), the fluctuations are periodic: the effective tensor of the periodic medium
    the image is one tile of. Off, they vanish on the sides (kinematic, Dirichlet conditions):
    the apparent tensor of the window, above the periodic one. A mesh that is not periodic
    takes kinematic conditions only."""

    def __init__(self, viewer: napari.Viewer):
        super().__init__(labels=True)
        from napari.layers import Surface

        self.viewer = viewer
        self._surface = Surface
        self._layer = ComboBox(label="mesh layer", choices=self._mesh_layers)
        self._kind = ComboBox(label="property", choices=["conductivity", "stiffness"])
        self._values = create_widget(label="k or E per label", annotation=str, value="1, 10")
        self._nu = create_widget(label="ν per label (stiffness)", annotation=str, value="0.3, 0.3")
        self._element = ComboBox(label="element", choices=["P1", "P2"])
        self._periodic = CheckBox(
            label="periodic",
            value=False,
            tooltip="periodic fluctuations (a mesh meshed with 'periodic (RVE)' on); off: "
            "kinematic (Dirichlet) conditions on the sides",
        )
        self._run = PushButton(text="Compute")
        self._result = Label(label="tensor", value="")
        self._boundary = Label(label="conditions", value="")
        self.extend([self._layer, self._kind, self._values, self._nu, self._element,
                     self._periodic, self._run, self._result, self._boundary])  # fmt: skip
        self._run.changed.connect(self.compute)
        self._layer.changed.connect(self._on_layer)
        self._on_layer()
        viewer.layers.events.inserted.connect(lambda e: self._layer.reset_choices())
        viewer.layers.events.removed.connect(lambda e: self._layer.reset_choices())
        self.worker = None

    def _mesh_layers(self, _=None):
        return [ly for ly in self.viewer.layers if "morphomesh_mesh" in ly.metadata]

    def _on_layer(self, *_):
        """Periodic on for a periodic mesh, off otherwise (the user may change it)."""
        layer = self._layer.value
        mesh = None if layer is None else layer.metadata.get("morphomesh_mesh")
        self._periodic.value = getattr(mesh, "periodic_pairs", None) is not None

    @staticmethod
    def _numbers(text: str, what: str, n: int) -> list[float]:
        try:
            vals = [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
        except ValueError:
            raise ValueError(f"{what}: numbers separated by commas, got {text!r}") from None
        if len(vals) != n:
            raise ValueError(f"{what}: {n} values needed (one per label), got {len(vals)}")
        return vals

    def compute(self, *_):
        """Read the inputs here (main thread), solve in a worker, show the result."""
        from .._homogenize import homogenize

        layer = self._layer.value
        if layer is None:
            show_error("morphomesh: choose a mesh layer (mesh a segmentation first)")
            return None
        mesh, pixel_size = cv.mesh_from_layer_data(layer.data, {"metadata": layer.metadata,
                                                                "scale": layer.scale})  # fmt: skip
        labels = np.unique(mesh.phase)
        try:
            vals = self._numbers(self._values.value, "values", len(labels))
            if self._kind.value == "conductivity":
                kw = {"conductivity": dict(zip(labels.tolist(), vals, strict=True))}
            else:
                nus = self._numbers(self._nu.value, "ν", len(labels))
                kw = {"stiffness": {int(v): (e, nu) for v, e, nu in zip(labels, vals, nus,
                                                                         strict=True)}}  # fmt: skip
        except ValueError as exc:
            show_error(f"morphomesh: {exc}")
            return None
        element, name = self._element.value, layer.name
        boundary = "periodic" if self._periodic.value else "dirichlet"
        if boundary == "periodic" and getattr(mesh, "periodic_pairs", None) is None:
            show_error(
                f"morphomesh: the mesh of '{name}' is not periodic (its sides do not match): "
                "mesh the segmentation with 'periodic (RVE)' on in Mesh segmentation, or turn "
                "'periodic' off here for kinematic (Dirichlet) conditions"
            )
            return None
        words = {
            "periodic": "periodic fluctuations",
            "dirichlet": "kinematic (Dirichlet) sides",
        }[boundary]

        def done(res):
            t = np.asarray(res.tensor)
            self._result.value = "\n".join("  ".join(f"{v:.5g}" for v in row) for row in t)
            field = (
                res.fluctuations[0]
                if res.kind == "conductivity"
                else np.hypot(*res.fluctuations[0].T)
            )
            data = (mesh.points, mesh.triangles, np.asarray(field, float))
            out = f"{name} fluctuation"
            self._boundary.value = words
            meta = {
                "morphomesh_effective": {
                    "tensor": t.tolist(),
                    "kind": res.kind,
                    "boundary": res.boundary,
                    "element": res.element,
                }
            }
            if out in self.viewer.layers:
                self.viewer.layers[out].data = data
                self.viewer.layers[out].metadata.update(meta)
            else:
                self.viewer.add_surface(data, name=out, colormap="viridis", metadata=meta,
                                        scale=layer.scale)  # fmt: skip
            show_info(f"morphomesh: effective {res.kind} ({words}): {self._result.value}")

        self._run.enabled = False
        self.worker = create_worker(
            homogenize,
            mesh,
            boundary=boundary,
            element=element,
            pixel_size=pixel_size,
            **kw,
            _progress={"desc": "morphomesh: effective properties"},
            _connect={
                "returned": done,
                "errored": lambda exc: show_error(f"morphomesh: {exc}"),
                "finished": lambda: setattr(self._run, "enabled", True),
            },
        )
        return self.worker
