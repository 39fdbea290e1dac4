"""The effective properties of a meshed image, in one widget (`EffectivePropertiesWidget`).

Annotations are real types (no ``from __future__ import annotations``): magicgui reads them at
run time.
"""

import napari
import numpy as np
from magicgui.widgets import CheckBox, ComboBox, Container, Label, PushButton, create_widget
from napari.qt.threading import create_worker
from napari.utils.notifications import show_error, show_info

from . import _convert as cv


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
