"""The whole pipeline in one widget (`MeshWidget`), its fields made from `MeshParams`.

Annotations are real types (no ``from __future__ import annotations``): magicgui reads them at
run time.
"""

import napari
import numpy as np
from magicgui.widgets import (
    CheckBox,
    ComboBox,
    Container,
    FloatSpinBox,
    Label,
    ProgressBar,
    PushButton,
    TextEdit,
    create_widget,
)
from napari.layers import Layer
from napari.utils.notifications import show_error, show_info

from .. import MeshParams, mesh_image_steps, mesh_labels_steps
from . import _convert as cv
from ._dock import Collapsible, ScrolledContainer, compact
from ._forms import (
    CONNECTIVITY,
    MODES,
    field_arg,
    layer_colours,
    read_layer,
    replace_layers,
    segmentation_info,
)


class MeshWidget(ScrolledContainer):
    """The whole pipeline in one widget, run off the GUI thread with a progress bar per stage.

    Adds every stage's layer over the input and shows the fidelity report (Hausdorff
    distances, topology, element count, angle quality). A failure is shown as a napari
    notification naming the stage. The remarkable points, PSLG and interior points layers carry
    the chain metadata, so the stage widgets can take over from them (edit the interior points,
    triangulate again).

    The dock scrolls and folds, so that the viewer keeps its canvas: the rarely changed
    parameters (`ADVANCED_FIELDS`, the connectivity rule, the triangulator, coarsening, the
    triangles as shapes) are under "advanced", closed; the report is in a section of its own,
    opened when a run ends.
    """

    #: The `MeshParams` fields shown at once; the others are under "advanced".
    MAIN_FIELDS = ("spacing", "interior_spacing", "tolerance", "min_angle")
    ADVANCED_FIELDS = ("thin_radius", "thin_factor", "smoothing", "seed", "max_edge")

    def __init__(self, napari_viewer: napari.viewer.Viewer):
        super().__init__(labels=False)
        viewer = napari_viewer
        self._viewer = viewer
        # a napari session lives long: the compiled kernels load beside it (in a thread, used
        # once ready), so that every image, small ones included, gets them; same meshes
        from .._kernels import load_kernels

        self._kernel_loader = load_kernels(background=True)
        self.worker = None
        self.result = None
        self.running = False
        self._layer = create_widget(annotation=Layer, label="segmentation")
        self._params = {name: _form(name) for name in self.MAIN_FIELDS + self.ADVANCED_FIELDS}
        self._connectivity = _form("connectivity")
        self._triangulator = _form("triangulator")
        self._periodic = _form("periodic")
        self._coarsen = _form("coarsen")
        self._exact_areas = _form("exact_areas")
        self._mode = ComboBox(
            choices=MODES,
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
        self._report.native.setMinimumHeight(120)
        compact([self._layer, self._mode, self._connectivity, self._triangulator])
        self._advanced = Collapsible(
            "advanced",
            [
                *(self._params[k] for k in self.ADVANCED_FIELDS),
                self._connectivity,
                self._triangulator,
                self._coarsen,
                self._exact_areas,
                self._shapes,
            ],
            tooltip="the parameters rarely changed: thin zones, smoothing, seed, "
            "connectivity, triangulator, coarsening, exact areas, the triangles as shapes",
        )
        self._report_box = Collapsible(
            "report", [self._report], labels=False, tooltip="the fidelity report of the last run"
        )
        self.extend(
            [
                _box([self._layer, self._mode, self._otsu, self._threshold]),
                _box([*(self._params[k] for k in self.MAIN_FIELDS), self._periodic]),
                self._advanced,
                _box([self._button, self._progress, self._stage]),
                self._report_box,
            ]
        )
        self.fit_width()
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
        values["connectivity"] = CONNECTIVITY[self._connectivity.value]
        values["triangulator"] = self._triangulator.value
        values["periodic"] = bool(self._periodic.value)
        values["coarsen"] = bool(self._coarsen.value)
        values["exact_areas"] = bool(self._exact_areas.value)
        return MeshParams(**values)

    def run(self, *_):
        """Start the pipeline in a worker thread; returns the worker (None on bad input)."""
        from napari.qt.threading import create_worker

        layer = self._layer.value
        try:
            data, is_labels = read_layer(
                layer, self._otsu.value, self._threshold.value, self._mode.value, volume=True
            )
            params = self.params()
            extra = {}
            if np.ndim(data) == 3:  # a stack: meshed as a volume, its voxels the layer's scale
                if params.periodic:
                    raise ValueError("periodic (RVE) is for 2D images, not for a 3D stack")
                extra["voxel_size"] = cv.voxel_size_of(layer)
        except (ValueError, TypeError) as exc:
            self._fail(exc)
            return None
        self._base = layer.name
        self._meta = cv.layer_meta(layer)
        self._seg_info = segmentation_info(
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
            **extra,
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
        if result.labels.ndim == 3:
            self._on_volume(result)
            return
        replace_layers(
            self._viewer,
            cv.result_tuples(
                result,
                self._base,
                self._meta,
                with_shapes=self._shapes.value,
                colours=layer_colours(self._layer_obj, result.mesh.phase),
                segmentation=self._seg_info,
            ),
        )
        self._progress.value = 100
        self._stage.value = "done"
        self._report.value = result.report.summary()
        self._report_box.expanded = True
        show_info(
            f"morphomesh: {result.mesh.n_triangles} triangles; "
            f"{'all checks pass' if result.report.ok else 'some checks FAILED'}"
        )

    def _on_volume(self, result):
        """A volume's mesh: its interfaces (Surface) and interior points over the stack, the
        viewer in 3D."""
        replace_layers(
            self._viewer,
            cv.volume_tuples(
                result,
                self._base,
                self._layer_obj,
                colours=layer_colours(self._layer_obj, result.mesh.phase),
            ),
        )
        self._viewer.dims.ndisplay = 3
        self._progress.value = 100
        self._stage.value = "done"
        rep = result.report
        self._report.value = rep.summary() if rep is not None else ""
        self._report_box.expanded = True
        verdict = "" if rep is None else "; all checks pass" if rep.ok else "; some checks FAILED"
        show_info(f"morphomesh: {result.mesh.n_tetrahedra} tetrahedra{verdict}")

    def _fail(self, exc):
        self._stage.value = "failed"
        self._report.value = f"{type(exc).__name__}: {exc}"
        self._report_box.expanded = True
        show_error(f"morphomesh: {exc}")

    def _on_finished(self):
        self._button.enabled = True
        self.running = False


def _box(widgets) -> Container:
    """A labelled group of the dock's widgets, with no margins of its own."""
    box = Container(labels=True, widgets=widgets)
    box.margins = (0, 0, 0, 0)
    return box


def _form(name: str):
    """The magicgui widget of the `MeshParams` field `name`: its default, range or choices,
    and its description as the tooltip."""
    a = field_arg(name)
    gui = dict(a.gui)
    label = gui.pop("label", name.replace("_", " "))
    return create_widget(value=a.default, annotation=a.kind, label=label,
                         options=dict(gui, tooltip=a.doc))  # fmt: skip
