"""Make docs/pages/images/napari_stages.png: napari with every stage's layer over the sample.

xvfb-run -a python docs/figures/make_napari_screenshot.py   (or with a display)
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")

OUT = Path(__file__).resolve().parents[1] / "pages" / "images" / "napari_stages.png"


def main() -> None:
    import imageio.v3 as iio
    import napari
    import numpy as np

    import morphomesh
    from morphomesh._napari import _convert as cv
    from morphomesh._napari._widgets import replace_layers

    viewer = napari.Viewer(show=True)
    mask = morphomesh.load_sample("article")
    viewer.add_labels(mask.astype(np.uint8), name="seg")
    res = morphomesh.mesh_image(mask, report=False)
    replace_layers(viewer, cv.result_tuples(res, "seg", {}))
    for name in ("seg contour", "seg thin zones", "seg skeletons"):
        viewer.layers[name].visible = False
    viewer.reset_view()
    shot = viewer.screenshot(canvas_only=False, flash=False)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(OUT, shot)
    viewer.close()
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
