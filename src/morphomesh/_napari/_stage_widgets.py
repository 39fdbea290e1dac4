"""The stage widgets, one per stage of the method, all made by one factory (`_stage_widget`).

Each stage widget is a thin magicgui function of the previous stage's layers:

* contour, thin zones, skeletons, remarkable points: the segmentation (a Labels layer label by
  label, or as foreground vs background; an Image layer thresholded) → Labels / Points layers;
* PSLG: the segmentation + a Points layer of remarkable points → a Shapes layer of the PSLG;
* interior points: the segmentation + the PSLG (Shapes) → a Points layer;
* triangulation: the PSLG (Shapes) + a Points layer of interior points → a Surface layer.

Any of those layers can be edited by hand before the next stage. Each widget sets its own
parameters (their defaults, ranges and descriptions are `MeshParams`'); the others come from
its input layer's ``metadata["morphomesh"]`` (see `_chain`). The widget reads the layers on
the GUI thread, then the core runs in a napari worker thread with a progress bar (`_chain`
holds the stage generators); the layers it returns have names derived from the segmentation
and replace those of the same name, so a re-run updates them. Every layer inherits the
input's scale and translate. No algorithm lives here.

Annotations are real types (no ``from __future__ import annotations``): magicgui reads them at
run time.
"""

import inspect
import textwrap
from dataclasses import replace
from typing import NamedTuple

import napari
import numpy as np
from magicgui.widgets import Label
from napari.layers import Layer, Points, Shapes, Surface
from napari.qt.threading import GeneratorWorker, WorkerBase, create_worker
from napari.utils.notifications import show_error, show_info, show_warning

from .._params import MeshParams
from . import _chain
from . import _convert as cv
from ._dock import ScrolledFunctionGui
from ._forms import (
    MODES,
    field_arg,
    form_value,
    input_arg,
    layer_colours,
    option_arg,
    read_layer,
    read_segmentation,
    replace_layers,
    segmentation_info,
)

__all__ = [
    "contour_widget",
    "interior_points_widget",
    "pslg_widget",
    "remarkable_points_widget",
    "skeletons_widget",
    "surface_widget",
    "tetrahedra_widget",
    "thin_zones_widget",
    "triangulation_widget",
    "volume_points_widget",
]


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
        made = info.get("stage")
        if made in cv.VOLUME_CHAIN:
            order = list(cv.VOLUME_CHAIN)
        else:
            order = [s for s in cv.STAGE_FIELDS if s not in cv.VOLUME_CHAIN]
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
    summary.native.setWordWrap(True)  # a long summary does not widen the dock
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
_INPUT_STAGES = {
    "remarkable": "remarkable points",
    "pslg": "pslg",
    "interior": "interior points",
    "surface": "surface",
    "points": "volume interior points",
}


def _stage_of(layer):
    return (cv.chain_info(getattr(layer, "metadata", None)) or {}).get("stage")


# --- the stage widgets -----------------------------------------------------------------------


#: The segmentation stages' input and their reading options (see `read_layer`).
_LAYER = input_arg(
    "layer",
    Layer,
    "The segmentation (Labels: each label, or X = label > 0) or an Image layer to threshold.",
)
_READING = (
    option_arg("mode", str, cv.EACH_LABEL,
            "A Labels layer: each label its own region, or foreground vs background.",
            choices=MODES),  # fmt: skip
    option_arg("otsu", bool, False,
            "For a grey Image layer: threshold it with Otsu's method (off for Labels layers)."),
    option_arg("threshold", float, 0.5,
            "For a grey Image layer when Otsu is off: X = image > threshold."),
)  # fmt: skip


class _Segmentation(NamedTuple):
    """The segmentation a segmentation stage read: its data, as labels or a mask, the layer's
    name and metadata for the output layers, and how it was read (for the chain)."""

    data: np.ndarray
    is_labels: bool
    base: str
    meta: dict
    info: dict
    voxel_size: tuple | None = None
    colours: dict | None = None


def _stage_widget(
    name: str, stage: str, button: str, summary: str, args, run, chained=None, volume=None
):
    """A stage widget: the factory of the magicgui form (a `ScrolledFunctionGui`, which napari
    docks with its scroll area; keyword arguments are magicgui's, or a parameter's options) of
    a function named `name` of `args` (`Arg`s) and the viewer. Called, the form reads its
    layers on the GUI thread through ``run(**values)``, which returns a `_chain` stage
    generator, and starts a worker that runs it with a progress bar (`_worker`).

    With `chained` (the names of the inputs made by earlier stages) the arguments are as given;
    without, the widget is a segmentation stage: its first argument is the segmentation layer,
    its last the reading options (`_READING`), and `run` gets them read, as a `_Segmentation`
    named ``seg``. `volume`: None for a planar stage, True for a stage of volumes only, "both"
    for one that takes an image or a volume (the output layers in the volume's frame, the
    voxel size its scale).
    """
    if chained is None:
        args = (_LAYER, *args, *_READING)
    params = [
        inspect.Parameter(a.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=a.default,
                          annotation=a.kind)
        for a in args
    ]  # fmt: skip
    params.append(
        inspect.Parameter("viewer", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=None,
                          annotation=napari.Viewer)
    )  # fmt: skip
    signature = inspect.Signature(params, return_annotation=GeneratorWorker)

    def widget(*a, **kw):
        bound = signature.bind(*a, **kw)
        bound.apply_defaults()
        values = dict(bound.arguments)
        viewer = values.pop("viewer")
        if chained is None:
            layer, mode, otsu, threshold = (values.pop(k) for k in ("layer", "mode", "otsu",
                                                                    "threshold"))  # fmt: skip
            data, is_labels = read_layer(layer, otsu, threshold, mode, volume=bool(volume))
            if volume is True and np.ndim(data) != 3:
                raise ValueError(
                    f"the {stage} stage is for 3D volumes; layer '{layer.name}' is a 2D image "
                    "(its stages are the PSLG's)"
                )
            info = segmentation_info(layer, data, mode, otsu, threshold)
            if np.ndim(data) == 3:
                meta, vs = cv.volume_meta(layer), cv.voxel_size_of(layer)
            else:
                meta, vs = cv.layer_meta(layer), None
            colours = layer_colours(layer, np.unique(data)) if volume is True else None
            values["seg"] = _Segmentation(data, is_labels, layer.name, meta, info, vs, colours)
        else:
            values["viewer"] = viewer
        return _worker(viewer, run(**values), stage)

    widget.__signature__ = signature
    widget.__name__ = widget.__qualname__ = name
    widget.__doc__ = _docstring(summary, args)
    if chained is None:
        init = _init_segmentation_stage
    else:

        def init(w):
            _init_chained_stage(w, chained, stage)

    gui = {a.name: a.gui for a in args if a.gui}

    def factory(**kwargs) -> ScrolledFunctionGui:
        # docked with its scroll area, its combo boxes compact: opening the stage docks one
        # after another grows the window neither wider nor taller
        options = {k: dict(v) for k, v in gui.items()}
        for k in [k for k in kwargs if k in signature.parameters]:
            options[k] = {**options.get(k, {}), **kwargs.pop(k)}
        made = ScrolledFunctionGui(widget, call_button=button, param_options=options, **kwargs)
        init(made)
        return made

    factory.__name__ = factory.__qualname__ = name
    factory.__doc__ = widget.__doc__
    return factory


def _docstring(summary: str, args) -> str:
    """A numpydoc docstring: `summary`, then each argument's type and description."""
    lines = [summary, "", "Parameters", "----------"]
    for a in args:
        lines.append(f"{a.name} : {a.kind.__name__}")
        lines += textwrap.wrap(a.doc, 92, initial_indent="    ", subsequent_indent="    ")
    return "\n".join(lines)


def _params_of(base: MeshParams, stage: str, values: dict, names) -> MeshParams:
    """`base` with the stage's fields `names` set from the form's `values` (checked)."""
    return _chain.stage_params(base, stage, {f: form_value(f, values[f]) for f in names})


contour_widget = _stage_widget(
    "contour_widget", "contour", "Contour",
    "Inner gradient ∂⁻ℓ of every label (binary: ∂⁻(Xᶜ) = 1, ∂⁻X = 2), as a Labels layer; on "
    "a volume, the voxels with another label among their 6 (cross) or 26 neighbours.",
    [option_arg("footprint", str, "cross",
             "The unit element B: the cross (pixels sharing an edge with the other phase) or "
             "the 3×3 square (pixels touching it at a corner too).",
             choices=["cross", "square"])],
    lambda seg, footprint: _chain.contour_stage(
        seg.data, seg.is_labels, footprint=footprint, base=seg.base, meta=seg.meta
    ),
    volume="both",
)  # fmt: skip

thin_zones_widget = _stage_widget(
    "thin_zones_widget", "thin zones", "Thin zones",
    "Thin zones P(ℓ) of every label (1) and their contour part P_g (2), as a Labels layer; on "
    "a volume P(ℓ) by the 3D opening, the radius in units of the smallest voxel side.",
    [field_arg("radius", "thin_radius")],
    lambda seg, radius: _chain.thin_zones_stage(
        seg.data, seg.is_labels, radius=radius, base=seg.base, meta=seg.meta,
        voxel_size=seg.voxel_size,
    ),
    volume="both",
)  # fmt: skip

skeletons_widget = _stage_widget(
    "skeletons_widget", "skeletons", "Skeletons",
    "Skeletons S(X) (1) and S(Xᶜ) (2), as a Labels layer.",
    [],
    lambda seg: _chain.skeletons_stage(seg.data, seg.is_labels, base=seg.base, meta=seg.meta),
)  # fmt: skip

remarkable_points_widget = _stage_widget(
    "remarkable_points_widget", "remarkable points", "Remarkable points",
    "The first stage of the chain: skeleton end points carried to the contour, as a Points "
    "layer (convexities red, concavities green, cusps blue). Its kind, label and graph edge "
    "are the layer's features; how the segmentation was read and the parameters are in its "
    "metadata, for the PSLG stage. Add, delete or move points by hand, then run the PSLG stage "
    "on the edited layer.",
    [field_arg(f) for f in cv.STAGE_FIELDS["remarkable points"]],
    lambda seg, **values: _chain.remarkable_stage(
        seg.data, seg.is_labels,
        params=_params_of(MeshParams(), "remarkable points", values, values),
        base=seg.base, meta=seg.meta, segmentation=seg.info,
    ),
)  # fmt: skip


def _pslg_run(viewer, segmentation, remarkable, **values):
    """The PSLG stage's layers read: the segmentation as the remarkable points stage read it
    (with its connectivity, from the Points layer's metadata), the points as edited."""
    if remarkable is None:
        raise ValueError("choose a Points layer of remarkable points")
    info = cv.chain_info(remarkable.metadata)
    data, is_labels, seg = read_segmentation(segmentation, _seg(info), remarkable.name)
    params = _params_of(_chain.params_from(info), "pslg", values, cv.STAGE_FIELDS["pslg"])
    return _chain.pslg_stage(
        data,
        is_labels,
        np.array(remarkable.data, dtype=np.float64),
        remarkable.features.copy(),
        params=params,
        base=segmentation.name,
        meta=cv.layer_meta(segmentation),
        segmentation=seg,
        sources={"segmentation": segmentation.name, "remarkable points": remarkable.name},
        edited=["remarkable points"] if cv.edited(remarkable.data, remarkable.metadata) else [],
    )


pslg_widget = _stage_widget(
    "pslg_widget", "pslg", "PSLG",
    "The PSLG from the segmentation and a layer of remarkable points (as edited): one path per "
    "interface chain and per border segment (Shapes), its vertices and junctions (Points). The "
    "segmentation is read as the remarkable points stage read it, with its connectivity (both "
    "from the Points layer's metadata). Points added by hand go to the nearest contour corner. "
    "The Shapes layer carries the PSLG and every parameter so far, for the next stages.",
    [input_arg("segmentation", Layer, "The segmentation the remarkable points were found on."),
     input_arg("remarkable", Points,
            "The remarkable points (the output of the remarkable points stage, edited or not; "
            "a new Points layer works too: default connectivity)."),
     *(field_arg(f) for f in cv.STAGE_FIELDS["pslg"])],
    _pslg_run, chained=("remarkable",),
)  # fmt: skip


def _interior_run(viewer, segmentation, pslg, **values):
    """The interior points stage's layers read: the PSLG as edited, the segmentation as the
    chain read it; the thin radius and factor from the PSLG layer's metadata."""
    if pslg is None:
        raise ValueError("choose the PSLG layer (Shapes) of the PSLG stage")
    info = cv.chain_info(pslg.metadata)
    graph, moved = cv.pslg_from_shapes(pslg.data, pslg.metadata, name=pslg.name)
    data, is_labels, seg = read_segmentation(segmentation, _seg(info), pslg.name)
    stage = "interior points"
    params = _params_of(_chain.params_from(info), stage, values, cv.STAGE_FIELDS[stage])
    return _chain.interior_stage(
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


interior_points_widget = _stage_widget(
    "interior_points_widget", "interior points", "Interior points",
    "Interior points of every region, kept away from the PSLG (as edited), by the seeded "
    "hit-and-run walk with repulsion, as a Points layer. The thin radius and factor come from "
    "the PSLG layer's metadata. Move, add or delete points by hand, then triangulate the "
    "edited layer.",
    [input_arg("segmentation", Layer, "The segmentation the PSLG was built on."),
     input_arg("pslg", Shapes,
            "The PSLG layer of the PSLG stage (vertices may have been moved by hand)."),
     *(field_arg(f) for f in cv.STAGE_FIELDS["interior points"])],
    _interior_run, chained=("pslg",),
)  # fmt: skip


def _triangulation_run(viewer, pslg, interior, **values):
    """The triangulation stage's layers read: the PSLG and the interior points as edited, the
    parameters of the stages before from their layers' metadata."""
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
    params = _params_of(params, "triangulation", values, cv.STAGE_FIELDS["triangulation"])
    seg = _seg(info)
    base, source = _segmentation_layer(viewer, seg, pslg.name)
    return _chain.triangulation_stage(
        graph,
        points,
        params=params,
        base=base,
        meta=cv.layer_meta(pslg),
        segmentation=seg,
        sources={"pslg": pslg.name, "interior points": interior.name},
        edited=edited,
        colours=layer_colours(source, graph.values),
    )


triangulation_widget = _stage_widget(
    "triangulation_widget", "triangulation", "Triangulate",
    "The constrained Delaunay triangulation of the PSLG (as edited) and the interior points "
    "(as edited), drawn over the image as a Surface layer (values: the phase). Every other "
    "parameter comes from the input layers' metadata; fed the unedited layers of the stages "
    "before, the mesh is `mesh_image`'s (or `mesh_labels`') with those parameters.",
    [input_arg("pslg", Shapes, "The PSLG layer of the PSLG stage."),
     input_arg("interior", Points,
            "The interior points (the interior points stage's layer, edited or not)."),
     *(field_arg(f) for f in cv.STAGE_FIELDS["triangulation"])],
    _triangulation_run, chained=("pslg", "interior"),
)  # fmt: skip


def _edited(pslg_info, moved: int) -> list:
    """The layers edited by hand up to the PSLG layer (its own vertices moved or not)."""
    out = list((pslg_info or {}).get("edited", []))
    return out + ["PSLG"] if moved else out


def _segmentation_layer(viewer, seg: dict, fallback: str):
    """The name the output layers take (the segmentation's, else `fallback`) and the
    segmentation layer itself when it is in the viewer (for its colours), else None."""
    base = seg.get("layer") or fallback
    source = viewer.layers[base] if viewer is not None and base in viewer.layers else None
    return base, source


def _seg(info) -> dict:
    return dict((info or {}).get("segmentation") or {})


# --- the stages of a volume ------------------------------------------------------------------


def _volume_params(stage: str, values: dict) -> MeshParams:
    return _params_of(MeshParams(), stage, values, cv.STAGE_FIELDS[stage])


surface_widget = _stage_widget(
    "surface_widget", "surface", "Surface",
    "A volume's certified simplified surface (the PSLG of a volume): every interface between "
    "two labels and every box side, simplified from the voxel faces within the tolerance, "
    "every voxel centre on its own side, as a Surface in the labels' colours, with the "
    "junction curves (Vectors) and points. The Surface layer carries the surface and the "
    "parameters, for the tetrahedra stage.",
    [field_arg(f) for f in cv.STAGE_FIELDS["surface"]],
    lambda seg, **values: _chain.surface_stage(
        seg.data, seg.is_labels, params=_volume_params("surface", values),
        voxel_size=seg.voxel_size, base=seg.base, meta=seg.meta, segmentation=seg.info,
        colours=seg.colours,
    ),
    volume=True,
)  # fmt: skip

volume_points_widget = _stage_widget(
    "volume_points_widget", "volume interior points", "Interior points",
    "Interior points of every label of a volume, by the seeded 3D hit-and-run walk with "
    "repulsion (denser in the thin zones), as a 3D Points layer (features: label, thin). Move, "
    "add or delete points by hand, then run the tetrahedra stage on the edited layer.",
    [field_arg(f) for f in cv.STAGE_FIELDS["volume interior points"]],
    lambda seg, **values: _chain.volume_interior_stage(
        seg.data, seg.is_labels, params=_volume_params("volume interior points", values),
        voxel_size=seg.voxel_size, base=seg.base, meta=seg.meta, segmentation=seg.info,
    ),
    volume=True,
)  # fmt: skip


def _tetrahedra_run(viewer, surface, points, report=True):
    """The tetrahedra stage's layers read: the surface stage's Surface layer (the surface in
    its metadata), the interior points as edited (or none)."""
    state = (getattr(surface, "metadata", None) or {}).get("morphomesh_surface")
    if state is None:
        raise ValueError("choose the Surface layer of the surface stage (its metadata holds the "
                         "surface)")  # fmt: skip
    info = cv.chain_info(surface.metadata)
    params = _chain.params_from(info)
    interior, points = points, np.zeros((0, 3))
    edited = []
    sources = {"surface": surface.name}
    if interior is not None:
        inner = cv.chain_info(interior.metadata)
        shape = ((inner or {}).get("segmentation") or {}).get("shape")
        if shape is not None and tuple(shape) != tuple(state["shape"]):
            raise ValueError(
                f"the points of '{interior.name}' were placed in a {'x'.join(map(str, shape))} "
                f"volume but the surface '{surface.name}' is of a "
                f"{'x'.join(map(str, state['shape']))} volume"
            )
        if inner is not None:
            carried = _chain.params_from(inner)
            fields = cv.STAGE_FIELDS["volume interior points"]
            params = replace(params, **{f: getattr(carried, f) for f in fields})
        if cv.edited(interior.data, interior.metadata):
            edited.append("interior points")
        points, sources["interior points"] = np.asarray(interior.data), interior.name
    seg = _seg(info)
    base, source = _segmentation_layer(viewer, seg, surface.name)
    return _chain.tetrahedra_stage(
        state,
        points,
        params=params,
        base=base,
        meta=cv.volume_meta(surface),
        segmentation=seg,
        sources=sources,
        edited=edited,
        colours=layer_colours(source, state["values"]),
        report=bool(report),
    )


tetrahedra_widget = _stage_widget(
    "tetrahedra_widget", "tetrahedra", "Tetrahedra",
    "The constrained tetrahedralisation of the surface (the surface stage's layer) and the "
    "interior points (as edited; none: TetGen's own): TetGen with no point added on the "
    "surface, each label's tetrahedra optimised by gmsh, drawn as the interfaces of the mesh "
    "(a Surface; its layer writes the mesh to a file). Fed the unedited layers, the mesh is "
    "`mesh_labels`' (or `mesh_image`'s) with those parameters; the report checks it against "
    "the voxels.",
    [input_arg("surface", Surface, "The Surface layer of the surface stage."),
     input_arg("points", Points,
            "The interior points (the volume's interior points stage, edited or not)."),
     option_arg("report", bool, True, "Check the mesh against the voxels (the report).")],
    _tetrahedra_run, chained=("surface", "points"),
)  # fmt: skip
