"""napari comfort figures: time to add the mesh layer, and GUI-thread work of the mesh widget.

    python benchmarks/bench_napari.py           # needs a display (or: xvfb-run -a python ...)

Prints the time to add a Surface layer of ~200 000 triangles (the Shapes alternative is timed on
2 000 triangles only, as it is far slower), and how long `MeshWidget.run` keeps the GUI thread
on a 2048² segmentation before the worker thread takes over.
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")


def main() -> int:
    import napari
    import numpy as np

    import morphomesh
    from morphomesh._napari import _convert as cv
    from morphomesh._napari import _widgets as w
    from morphomesh._napari._forms import replace_layers

    viewer = napari.Viewer(show=False)
    mask = morphomesh.synthetic_micrograph((2048, 2048), n_particles=300, mean_radius=36.0)
    layer = viewer.add_labels(mask.astype(np.uint8), name="seg")
    res = morphomesh.mesh_image(mask, report=False)
    print(f"mesh of {res.mesh.n_triangles} triangles")
    t = time.perf_counter()
    replace_layers(viewer, [cv.mesh_surface_tuple(res.mesh, "seg", {})])
    print(f"add Surface layer ({res.mesh.n_triangles} triangles): {time.perf_counter() - t:.3f} s")
    t = time.perf_counter()
    replace_layers(viewer, [cv.mesh_surface_tuple(res.mesh, "seg", {})])
    print(f"replace Surface layer: {time.perf_counter() - t:.3f} s")
    small = morphomesh.mesh_image(morphomesh.article_shape(), report=False).mesh
    t = time.perf_counter()
    replace_layers(viewer, [cv.mesh_shapes_tuple(small, "small", {})])
    print(f"add Shapes layer ({small.n_triangles} triangles): {time.perf_counter() - t:.3f} s")
    widget = w.MeshWidget(viewer)
    widget._layer.value = layer
    t = time.perf_counter()
    worker = widget.run()
    gui = time.perf_counter() - t
    print(f"MeshWidget.run on the GUI thread before the worker starts: {gui:.3f} s")
    app = napari.qt.get_qapp()
    t = time.perf_counter()
    while widget.running:
        app.processEvents()
        time.sleep(0.01)
    print(
        f"worker + adding every stage's layer: {time.perf_counter() - t:.2f} s "
        f"(report: {'ok' if widget.result.report.ok else 'FAILED'})"
    )
    del worker
    viewer.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
