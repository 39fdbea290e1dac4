"""Make the napari screenshots of the documentation and the README:

- docs/pages/images/napari_stages.png: every stage's layer over the sample;
- docs/pages/images/napari_widget.png: the Mesh segmentation widget docked, after a run.

    xvfb-run -a python docs/figures/make_napari_screenshot.py   (or with a display)
"""

from __future__ import annotations

import os
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")

OUT = Path(__file__).resolve().parents[1] / "pages" / "images"


def main() -> None:
    import imageio.v3 as iio
    import napari
    import numpy as np

    import morphomesh
    from morphomesh._napari import _convert as cv
    from morphomesh._napari._forms import replace_layers

    OUT.mkdir(parents=True, exist_ok=True)
    viewer = napari.Viewer(show=True)
    mask = morphomesh.load_sample("article")
    viewer.add_labels(mask.astype(np.uint8), name="seg")
    res = morphomesh.mesh_image(mask, report=False)
    replace_layers(viewer, cv.result_tuples(res, "seg", {}))
    for name in ("seg contour", "seg thin zones", "seg skeletons"):
        viewer.layers[name].visible = False
    viewer.reset_view()
    iio.imwrite(OUT / "napari_stages.png", viewer.screenshot(canvas_only=False, flash=False))
    viewer.close()

    viewer = napari.Viewer(show=True)
    viewer.window.resize(1400, 900)
    layer = viewer.add_labels(
        morphomesh.load_sample("micrograph").astype(np.uint8), name="micrograph"
    )
    _, widget = viewer.window.add_plugin_dock_widget("morphomesh", "Mesh segmentation")
    widget._layer.value = layer
    widget.run()
    app = napari.qt.get_qapp()
    while widget.running:
        app.processEvents()
        time.sleep(0.02)
    for name in (
        "micrograph contour",
        "micrograph thin zones",
        "micrograph skeletons",
        "micrograph interior points",
        "micrograph PSLG vertices",
    ):
        viewer.layers[name].visible = False
    viewer.reset_view()
    app.processEvents()
    iio.imwrite(OUT / "napari_widget.png", viewer.screenshot(canvas_only=False, flash=False))
    viewer.close()
    print(f"wrote {OUT / 'napari_stages.png'} and {OUT / 'napari_widget.png'}")


if __name__ == "__main__":
    main()
