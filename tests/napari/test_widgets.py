import numpy as np
import pytest

import morphomesh
from morphomesh._napari import _convert as cv
from morphomesh._napari import _forms, _mesh_widget, _properties_widget
from morphomesh._napari import _widgets as w

WIDGETS = [
    "Mesh segmentation",
    "Contour",
    "Thin zones",
    "Skeletons",
    "Remarkable points",
    "PSLG",
    "Interior points",
    "Triangulation",
]


def run(qtbot, widget, *args, **kwargs):
    """Call a stage widget and wait for its worker thread: its layers are then in the viewer."""
    worker = widget(*args, **kwargs)
    qtbot.waitUntil(lambda: widget.call_button.enabled, timeout=120_000)
    return worker


@pytest.fixture
def viewer_with_sample(make_napari_viewer):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    layer = viewer.add_labels(
        mask.astype(np.uint8), name="seg", scale=(0.5, 0.5), translate=(3.0, -2.0)
    )
    return viewer, layer, mask


@pytest.mark.parametrize("name", WIDGETS)
def test_every_widget_opens_from_the_manifest(make_napari_viewer, name):
    viewer = make_napari_viewer()
    dw, widget = viewer.window.add_plugin_dock_widget("morphomesh", name)
    assert widget is not None


def test_samples_open(make_napari_viewer):
    viewer = make_napari_viewer()
    viewer.open_sample("morphomesh", "article")
    viewer.open_sample("morphomesh", "coins")
    viewer.open_sample("morphomesh", "nuclei")
    viewer.open_sample("morphomesh", "grains")
    names = [layer.name for layer in viewer.layers]
    assert "article shape" in names and "coins segmentation" in names
    assert "nuclei" in names and "grains" in names
    assert len(np.unique(viewer.layers["grains"].data)) > 100


def _check_meta(new, layer):
    assert np.allclose(new.scale[-2:], layer.scale[-2:])
    assert np.allclose(new.translate[-2:], layer.translate[-2:])


def test_contour_widget_matches_the_core(viewer_with_sample, qtbot):
    viewer, layer, mask = viewer_with_sample
    widget = w.contour_widget()
    run(qtbot, widget, layer)
    out = viewer.layers["seg contour"]
    assert type(out).__name__ == "Labels"
    # each contour pixel holds 1 + the rank of its label: Xᶜ 1, X 2
    assert np.array_equal(out.data == 2, morphomesh.inner_gradient(mask))
    assert np.array_equal(out.data == 1, morphomesh.outer_gradient(mask))
    _check_meta(out, layer)
    run(qtbot, widget, layer)  # a re-run updates the same layer
    assert [lyr.name for lyr in viewer.layers].count("seg contour") == 1


def test_thin_and_skeleton_widgets(viewer_with_sample, qtbot):
    viewer, layer, mask = viewer_with_sample
    run(qtbot, w.thin_zones_widget(), layer, radius=2.0)
    tz, tzc = morphomesh.thin_zones(mask, 2.0), morphomesh.thin_zones(~mask, 2.0)
    data = viewer.layers["seg thin zones"].data
    assert np.array_equal(data > 0, tz.region | tzc.region)
    assert np.array_equal(data == 2, tz.contour | tzc.contour)
    run(qtbot, w.skeletons_widget(), layer)
    sk = viewer.layers["seg skeletons"].data
    assert np.array_equal(sk == 1, morphomesh.skeleton(mask))
    assert np.array_equal(sk == 2, morphomesh.skeleton(~mask))


def test_remarkable_points_are_coloured_by_kind(viewer_with_sample, qtbot):
    viewer, layer, mask = viewer_with_sample
    run(qtbot, w.remarkable_points_widget(), layer)
    pts = viewer.layers["seg remarkable points"]
    assert type(pts).__name__ == "Points"
    rp = morphomesh.mesh_image(mask, report=False, until="remarkable points").remarkable
    assert np.allclose(pts.data, rp.position)
    assert len(rp) > 10
    kinds = np.asarray(pts.features["kind"])
    red = np.array([1.0, 0.0, 0.0, 1.0])
    for k, colour in zip(kinds, pts.face_color, strict=True):
        assert (k == "convexity") == np.allclose(colour, red)
    _check_meta(pts, layer)


def test_labels_layer_is_meshed_label_by_label(make_napari_viewer, qtbot):
    """A scripted session: the manifest's widget on the active Labels layer, then run()."""
    viewer = make_napari_viewer()
    labels = morphomesh.load_sample("nuclei")[:128, :128]
    layer = viewer.add_labels(labels, name="nuclei")
    dock, widget = viewer.window.add_plugin_dock_widget("morphomesh", "Mesh segmentation")
    widget._layer.value = layer
    assert widget._otsu.value is False  # Otsu is for grey images
    assert widget.run() is not None
    qtbot.waitUntil(lambda: not widget.running, timeout=120_000)
    res = widget.result
    assert res.report.ok
    assert set(np.unique(res.mesh.phase)) == set(np.unique(labels))
    # the mesh takes the Labels layer's own colours
    surf = viewer.layers["nuclei mesh"]
    t = int(np.flatnonzero(res.mesh.phase == np.unique(labels)[1])[0])
    assert np.allclose(surf.vertex_colors[3 * t], layer.get_color(int(np.unique(labels)[1])))
    junctions = viewer.layers["nuclei junctions"]
    assert len(junctions.data) == int(res.pslg.junction.sum()) > 0
    # foreground vs background merges the labels again
    widget._mode.value = cv.FOREGROUND
    widget.run()
    qtbot.waitUntil(lambda: not widget.running, timeout=120_000)
    assert set(np.unique(widget.result.mesh.phase)) == {0, 1}


def test_stage_widgets_accept_labels(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    labels = morphomesh.load_sample("phases")[:100, :120]
    layer = viewer.add_labels(labels, name="ph")
    run(qtbot, w.contour_widget(), layer)
    assert len(np.unique(viewer.layers["ph contour"].data)) == len(np.unique(labels)) + 1
    run(qtbot, w.skeletons_widget(), layer)
    ref = morphomesh.mesh_labels(labels, report=False, until="skeletons")
    assert np.array_equal(
        viewer.layers["ph skeletons"].data == 1, ref.skeleton & ~ref.skeleton_complement
    )
    run(qtbot, w.remarkable_points_widget(), layer)
    pts = viewer.layers["ph remarkable points"]
    rp = morphomesh.mesh_labels(labels, report=False, until="remarkable points").remarkable
    assert np.array_equal(pts.data, rp.position)
    assert np.array_equal(pts.features["label"], rp.label)


def test_image_layer_needs_2d_and_is_thresholded(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    img = viewer.add_image(np.random.default_rng(0).random((3, 20, 20)), name="stack")
    with pytest.raises(ValueError, match="planar method's: pick one plane"):
        w.skeletons_widget()(img)
    four = viewer.add_image(np.zeros((2, 3, 20, 20)), name="4d")
    with pytest.raises(ValueError, match="2D images and 3D volumes"):
        w.contour_widget()(four)
    grey = viewer.add_image(np.linspace(0, 1, 400).reshape(20, 20), name="grey")
    run(qtbot, w.contour_widget(), grey, otsu=False, threshold=0.5)
    assert "grey contour" in viewer.layers


def test_mesh_widget_runs_off_the_gui_thread(viewer_with_sample, qtbot):
    viewer, layer, mask = viewer_with_sample
    widget = w.MeshWidget(viewer)
    widget._layer.value = layer
    stages = []
    worker = widget.run()
    worker.yielded.connect(lambda s: stages.append(s[0]))
    qtbot.waitUntil(lambda: not widget.running, timeout=120_000)
    res = widget.result
    assert res is not None and res.report.ok
    for suffix, kind in [
        ("contour", "Labels"),
        ("thin zones", "Labels"),
        ("skeletons", "Labels"),
        ("mesh", "Surface"),
        ("PSLG", "Shapes"),
        ("PSLG vertices", "Points"),
        ("interior points", "Points"),
        ("remarkable points", "Points"),
    ]:
        lyr = viewer.layers[f"seg {suffix}"]
        assert type(lyr).__name__ == kind
        _check_meta(lyr, layer)
    assert "Hausdorff" in widget._report.value and "topology kept" in widget._report.value
    assert widget._report_box.expanded  # the report's section opens when a run ends
    assert widget._progress.value == 100
    assert set(stages) <= set(morphomesh.STAGES) and len(stages) >= 1
    n_layers = len(viewer.layers)
    assert widget.run() is not None  # a re-run replaces the layers
    qtbot.waitUntil(lambda: not widget.running, timeout=120_000)
    assert len(viewer.layers) == n_layers


def test_errors_reach_the_user(viewer_with_sample, qtbot, monkeypatch):
    viewer, layer, mask = viewer_with_sample
    shown = []
    monkeypatch.setattr(_mesh_widget, "show_error", lambda msg: shown.append(msg))
    widget = w.MeshWidget(viewer)
    pts = viewer.add_points(np.zeros((2, 2)), name="pts")
    widget._layer.value = pts
    assert widget.run() is None
    assert shown and "Points layer" in shown[-1]

    def broken(*a, **k):
        yield "contour", 0.0
        raise morphomesh.StageError("stage 'pslg' failed: boom")

    monkeypatch.setattr(_mesh_widget, "mesh_image_steps", broken)
    monkeypatch.setattr(_mesh_widget, "mesh_labels_steps", broken)
    widget._layer.value = layer
    assert widget.run() is not None
    qtbot.waitUntil(lambda: not widget.running, timeout=60_000)
    assert "boom" in shown[-1] and "pslg" in shown[-1]
    assert widget._stage.value == "failed"


def test_screenshot_shows_the_mesh_over_the_image(make_napari_viewer):
    viewer = make_napari_viewer(show=True)
    mask = morphomesh.article_shape()
    viewer.add_labels(mask.astype(np.uint8), name="seg")
    res = morphomesh.mesh_image(mask, report=False)
    _forms.replace_layers(viewer, [cv.mesh_surface_tuple(res.mesh, "seg", {})])
    viewer.reset_view()
    shot = viewer.screenshot(canvas_only=True, flash=False)
    assert shot.ndim == 3 and shot.shape[2] == 4
    rgb = shot[..., :3].astype(int)
    orange = (np.abs(rgb - (cv.PHASE_COLOURS[1, :3] * 255).astype(int)).sum(-1) < 90).mean()
    # the complement's colour at the layer's opacity over the black canvas
    over_black = (cv.PHASE_COLOURS[0, :3] * 255 * 0.8).astype(int)
    blue = (np.abs(rgb - over_black).sum(-1) < 60).mean()
    assert orange > 0.02 and blue > 0.05


def test_mesh_layer_writer_and_reader(make_napari_viewer, tmp_path):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    res = morphomesh.mesh_image(mask, report=False)
    _forms.replace_layers(viewer, [cv.mesh_surface_tuple(res.mesh, "seg", {"scale": (0.5, 0.5)})])
    layer = viewer.layers["seg mesh"]
    out = tmp_path / "m.msh"
    written = layer.save(str(out), plugin="morphomesh")
    assert out.exists() and written
    back = morphomesh.read_mesh(out, pixel_size=0.5)
    assert back.n_triangles == res.mesh.n_triangles
    layers = viewer.open(str(out), plugin="morphomesh")
    assert type(layers[0]).__name__ == "Surface"
    assert len(layers[0].data[1]) == res.mesh.n_triangles
    # a surface that is not a morphomesh mesh gets a clear error, and no file
    from morphomesh._napari._io import write_mesh_layer

    other = viewer.add_surface((np.zeros((3, 2)), np.array([[0, 1, 2]])), name="other")
    with pytest.raises(ValueError, match="not a morphomesh mesh layer"):
        write_mesh_layer(str(tmp_path / "x.msh"), other.data, other._get_state())
    assert not (tmp_path / "x.msh").exists()


def test_effective_properties_widget_shows_the_tensor_and_the_fluctuations(
    make_napari_viewer, qtbot
):
    """Issue 10's widget: on a mesh layer of a laminate, the tensor shown is the solver's (the
    arithmetic mean along the layers), and the fluctuation field is a Surface layer's values."""
    from morphomesh import homogenize
    from morphomesh._napari import _convert as cv
    from morphomesh._napari._widgets import EffectivePropertiesWidget

    viewer = make_napari_viewer()
    m = np.zeros((30, 45), bool)
    m[:, 15:30] = True
    mesh = morphomesh.mesh_image(m, report=False).mesh
    data, meta, _ = cv.mesh_surface_tuple(mesh, "lam", {})
    viewer.add_surface(data, **meta)
    w = EffectivePropertiesWidget(viewer)
    w._layer.reset_choices()
    w._values.value = "1, 10"
    worker = w.compute()
    qtbot.waitUntil(lambda: w._run.enabled and w._result.value != "", timeout=60_000)
    assert worker is not None
    ref = homogenize(mesh, conductivity={0: 1.0, 1: 10.0}, boundary="dirichlet").tensor
    shown = np.array([[float(v) for v in row.split()] for row in w._result.value.splitlines()])
    np.testing.assert_allclose(shown, ref, rtol=1e-4, atol=1e-9)
    assert abs(shown[0, 0] - (2 / 3 + 10 / 3)) < 1e-3  # along the layers: arithmetic mean
    fl = (
        viewer.layers["lam mesh fluctuation"]
        if "lam mesh fluctuation" in viewer.layers
        else [ly for ly in viewer.layers if ly.name.endswith("fluctuation")][0]
    )
    assert fl.data[2].shape == (mesh.n_points,)
    assert fl.metadata["morphomesh_effective"]["kind"] == "conductivity"
    w._values.value = "1"  # wrong count: an error, no worker
    assert w.compute() is None


def test_periodic_mesh_then_effective_properties_give_the_laminate_means(
    make_napari_viewer, qtbot, monkeypatch
):
    """Mesh segmentation with 'periodic (RVE)' on, then Effective properties (periodic by
    default on that mesh): a laminate gives the arithmetic mean along the layers and the
    harmonic mean across. Periodic off: the kinematic tensor, above the periodic one in the
    Loewner order (equal along the layers). A mesh that is not periodic with periodic asked:
    a message saying to mesh with periodic on."""
    from morphomesh._napari._widgets import EffectivePropertiesWidget

    viewer = make_napari_viewer()
    m = np.zeros((40, 60), np.uint8)
    m[:, 20:40] = 1  # layers normal to the columns
    viewer.add_labels(m, name="lam")
    mw = w.MeshWidget(viewer)
    mw._layer.value = viewer.layers["lam"]
    mw._periodic.value = True
    assert mw.params().periodic
    mw.run()
    qtbot.waitUntil(lambda: not mw.running, timeout=120_000)
    res = mw.result
    assert res is not None and res.report.ok, mw._report.value
    assert res.mesh.periodic_pairs is not None and len(res.mesh.periodic_pairs) > 0
    assert "periodic: sides match" in mw._report.value
    assert "topology on the torus kept" in mw._report.value
    rem = viewer.layers["lam remarkable points"].data  # shifted back onto the tile
    assert np.all(rem >= -0.5) and np.all(rem <= np.array(m.shape) - 0.5)
    mesh_layer = viewer.layers["lam mesh"]
    assert mesh_layer.metadata["morphomesh_mesh"].periodic_pairs is not None

    ew = EffectivePropertiesWidget(viewer)
    ew._layer.reset_choices()
    ew._layer.value = mesh_layer
    assert ew._periodic.value  # on by default for a periodic mesh
    ew._values.value = "1, 10"

    def solve():
        assert ew.compute() is not None
        qtbot.waitUntil(lambda: ew._run.enabled and ew._result.value != "", timeout=60_000)
        meta = viewer.layers["lam mesh fluctuation"].metadata["morphomesh_effective"]
        return np.array(meta["tensor"]), meta["boundary"], ew._boundary.value

    arithmetic, harmonic = 2 / 3 + 10 / 3, 1 / (2 / 3 + 1 / 30)
    K, boundary, words = solve()
    assert boundary == "periodic" and words == "periodic fluctuations"
    np.testing.assert_allclose(np.diag(K), [arithmetic, harmonic], rtol=1e-8)
    assert abs(K[0, 1]) < 1e-8
    ew._result.value = ""
    ew._periodic.value = False
    Kd, boundary, words = solve()
    assert boundary == "dirichlet" and words == "kinematic (Dirichlet) sides"
    assert abs(Kd[0, 0] - arithmetic) < 1e-8 * arithmetic  # along the layers: the same
    assert Kd[1, 1] > harmonic * (1 + 1e-3)  # across: the kinematic sides stiffen it
    gap = np.linalg.eigvalsh(0.5 * (Kd - K + (Kd - K).T))
    assert gap.min() > -1e-10 * arithmetic  # Dirichlet >= periodic (Loewner order)

    # a mesh that is not periodic: periodic off by default, and refused if asked for
    shown = []
    monkeypatch.setattr(_properties_widget, "show_error", lambda msg: shown.append(msg))
    plain = morphomesh.mesh_image(m.astype(bool), report=False).mesh
    data, meta, _ = cv.mesh_surface_tuple(plain, "window", {})
    viewer.add_surface(data, **meta)
    ew._layer.reset_choices()
    ew._layer.value = viewer.layers["window mesh"]
    assert not ew._periodic.value
    ew._periodic.value = True
    assert ew.compute() is None
    assert shown and "not periodic" in shown[-1] and "'periodic (RVE)' on" in shown[-1]


def test_the_stage_chain_meshes_periodic_layers_as_the_pipeline_does():
    """The layers of a periodic mesh (their metadata says periodic) chain too: the interior
    points and the triangulation of the periodic PSLG are the pipeline's, exactly, and the mesh
    is periodic."""
    from morphomesh._napari import _chain

    yy, xx = np.mgrid[:40, :60]
    m = (np.minimum(yy, 40 - yy) ** 2 + np.minimum(xx, 60 - xx) ** 2) < 12**2  # cut by a corner
    res = morphomesh.mesh_image(m, periodic=True, report=False)
    p = res.params
    kw = dict(base="x", meta={}, segmentation={"layer": "x"}, sources={"segmentation": "x"})
    (tup,), _ = _chain.run(_chain.interior_stage(m, False, res.pslg, params=p, **kw))
    assert np.array_equal(tup[0], res.interior.points)
    (tup,), _ = _chain.run(_chain.triangulation_stage(res.pslg, res.interior, params=p, **kw))
    mesh = tup[1]["metadata"]["morphomesh_mesh"]
    assert np.array_equal(mesh.points, res.mesh.points)
    assert np.array_equal(mesh.triangles, res.mesh.triangles)
    assert np.array_equal(mesh.periodic_pairs, res.mesh.periodic_pairs)
    assert morphomesh.fidelity_report(mesh, m).ok


def test_a_3d_labels_layer_is_meshed_as_a_volume(make_napari_viewer, qtbot, tmp_path):
    """A stack in a Labels layer: Mesh segmentation meshes it as a volume in a worker thread,
    the layer's scale as the voxel size; the interfaces (Surface) and interior points come over
    the stack in 3D, the mesh layer saves as a volume file."""
    pytest.importorskip("tetgen")
    viewer = make_napari_viewer()
    v = np.zeros((10, 14, 14), np.int32)
    v[2:8, 3:11, 3:11] = 1
    v[4:6, 5:9, 5:9] = 2
    layer = viewer.add_labels(v, name="stack", scale=(2.0, 1.0, 1.0))
    dock, widget = viewer.window.add_plugin_dock_widget("morphomesh", "Mesh segmentation")
    widget._layer.value = layer
    assert widget.run() is not None
    qtbot.waitUntil(lambda: not widget.running, timeout=300_000)
    res = widget.result
    assert isinstance(res.mesh, morphomesh.VolumeMesh), widget._report.value
    assert res.report.ok and res.mesh.voxel_size == (2.0, 1.0, 1.0)
    assert set(np.unique(res.mesh.phase)) == {0, 1, 2}
    surf = viewer.layers["stack mesh"]
    assert surf.data[0].shape[1] == 3 and tuple(surf.scale) == (2.0, 1.0, 1.0)
    assert len(surf.data[1]) == int((res.mesh.face_kind == 0).sum())
    assert viewer.dims.ndisplay == 3
    assert "tetrahedra" in widget._report.value
    # the layer's own colours: a triangle between 1 and 2 takes label 2's
    t = int(np.flatnonzero(surf.data[2] == 2)[0])
    assert np.allclose(surf.vertex_colors[t], layer.get_color(2))
    out = tmp_path / "v.msh"
    assert surf.save(str(out), plugin="morphomesh")
    back = morphomesh.read_mesh(out, voxel_size=(2.0, 1.0, 1.0))
    assert back.n_tetrahedra == res.mesh.n_tetrahedra
    # the planar stages stay 2D, and say where a stack goes
    with pytest.raises(ValueError, match="Mesh segmentation or the volume stages"):
        w.remarkable_points_widget()(layer)
    # nested labels meet nowhere in threes and not at the sides: no junction layer
    assert "stack junction curves" not in viewer.layers
    # two labels side by side: their junction curve comes as vectors over the stack
    side = np.zeros((10, 14, 18), np.int32)
    side[2:8, 3:11, 3:9] = 1
    side[2:8, 3:11, 9:15] = 2
    two = viewer.add_labels(side, name="two", scale=(2.0, 1.0, 1.0))
    widget._layer.value = two
    assert widget.run() is not None
    qtbot.waitUntil(lambda: not widget.running, timeout=300_000)
    curves = viewer.layers["two junction curves"]
    edges = widget.result.mesh.junction_edges()
    assert type(curves).__name__ == "Vectors" and len(curves.data) == len(edges) > 0
    assert tuple(curves.scale) == (2.0, 1.0, 1.0)
    assert np.allclose(curves.data[:, 0], widget.result.mesh.points[edges[:, 0]])


def _settle(qtbot):
    """Let Qt lay the window out (the docks' sizes, the canvas's)."""
    from qtpy.QtWidgets import QApplication

    for _ in range(3):
        QApplication.processEvents()
        qtbot.wait(20)


def test_the_window_keeps_its_canvas(make_napari_viewer, qtbot):
    """Issue 22 §5: the docks scroll and fold. In a 1280x800 window the Mesh segmentation dock
    asks for at most 450 px of height (651 px before), its content folded shows whole in that
    much, and the canvas keeps at least 40 % of the window (a long layer name does not widen
    the dock); opening a section scrolls the dock, it does not grow the window. Opening the
    stage docks one after another grows the window neither wider nor taller (1280x1687
    before)."""
    long_name = "a segmentation with a long name, as layers have"
    viewer = make_napari_viewer(show=True)
    viewer.add_labels(np.zeros((60, 60), np.uint8), name=long_name)
    window = viewer.window._qt_window
    window.resize(1280, 800)
    _settle(qtbot)
    dock, widget = viewer.window.add_plugin_dock_widget("morphomesh", "Mesh segmentation")
    _settle(qtbot)
    canvas = viewer.window._qt_viewer.canvas.native

    def fits():
        assert (window.width(), window.height()) == (1280, 800)
        assert dock.minimumSizeHint().height() <= 450
        assert canvas.width() * canvas.height() >= 0.4 * 1280 * 800, canvas.size()

    fits()
    assert dock.widget() is widget.root_native_widget  # the scroll area is docked
    assert widget.inner.minimumSizeHint().height() <= 450  # folded, no scrolling needed
    seed = widget._params["seed"].native
    assert not widget._advanced.expanded and not seed.isVisible()
    assert not widget._report_box.expanded
    widget._advanced.header.native.click()
    widget._report_box.header.native.click()
    _settle(qtbot)
    assert widget._advanced.expanded and widget._report_box.expanded and seed.isVisible()
    assert widget.inner.minimumSizeHint().height() > 450  # now it scrolls
    fits()
    assert widget.inner.minimumSizeHint().width() <= dock.widget().viewport().width()
    widget._advanced.header.native.click()
    assert not widget._advanced.expanded and not seed.isVisible()

    viewer = make_napari_viewer(show=True)
    viewer.add_labels(np.zeros((60, 60), np.uint8), name=long_name)
    window = viewer.window._qt_window
    window.resize(1280, 800)
    _settle(qtbot)
    for name in WIDGETS[1:]:
        dock, stage = viewer.window.add_plugin_dock_widget("morphomesh", name)
        _settle(qtbot)
        assert dock.widget() is stage.root_native_widget, name
        assert (window.width(), window.height()) == (1280, 800), name


def test_the_mesh_dock_loads_the_kernels_beside_the_session(make_napari_viewer):
    """Opening Mesh segmentation loads the compiled kernels in a thread (a session is long), so
    small images get them too; nothing to wait for in the GUI thread."""
    pytest.importorskip("numba")
    from morphomesh import _kernels

    viewer = make_napari_viewer()
    widget = w.MeshWidget(viewer)
    if widget._kernel_loader is not None:  # None: loaded already in this process
        assert widget._kernel_loader.daemon
        widget._kernel_loader.join(300)
    assert _kernels._TRIED and _kernels.kernels(work=10) is not None


def test_tiff_stack_opens_with_its_voxel_size_and_meshes_in_it(make_napari_viewer, qtbot, tmp_path):
    """The plugin's TIFF reader gives a stack whose OME or ImageJ metadata holds a voxel size
    that size as the layer's scale (a Labels layer for integer pixels); *Mesh segmentation*
    meshes it in those units. A plain TIFF, a 2D one or a mesh file is left to other readers."""
    import tifffile

    from morphomesh._napari import _io

    v = np.zeros((6, 10, 12), np.uint8)
    v[1:5, 3:7, 4:9] = 1
    stack = tmp_path / "cell.tif"
    tifffile.imwrite(stack, v, imagej=True, resolution=(2.0, 4.0),
                     metadata={"spacing": 3.0, "unit": "um", "axes": "ZYX"})  # fmt: skip
    tifffile.imwrite(tmp_path / "plain.tif", v, photometric="minisblack")
    tifffile.imwrite(tmp_path / "flat.tif", v[0], imagej=True, resolution=(2.0, 4.0))
    assert _io.get_stack_reader(str(stack)) is _io.read_stack_layer
    for other in ("plain.tif", "flat.tif", "cell.msh"):
        assert _io.get_stack_reader(str(tmp_path / other)) is None
    viewer = make_napari_viewer()
    (layer,) = viewer.open(str(stack), plugin="morphomesh")
    assert type(layer).__name__ == "Labels" and np.array_equal(layer.data, v)
    assert tuple(layer.scale) == (3.0, 0.25, 0.5) and layer.metadata["unit"] == "um"
    widget = w.MeshWidget(viewer)
    widget._layer.value = layer
    assert widget.run() is not None
    qtbot.waitUntil(lambda: not widget.running, timeout=300_000)
    mesh = widget.result.mesh
    assert mesh.voxel_size == (3.0, 0.25, 0.5) and widget.result.report.ok
    assert np.isclose(np.abs(mesh.volumes()).sum(), v.size * 3.0 * 0.25 * 0.5)
    # a raw uint16 stack (intensities, every voxel its own value) opens as an Image layer
    raw = np.random.default_rng(0).integers(0, 4000, (6, 10, 12)).astype(np.uint16)
    tifffile.imwrite(tmp_path / "raw.tif", raw, imagej=True, resolution=(2.0, 4.0),
                     metadata={"spacing": 3.0, "unit": "um", "axes": "ZYX"})  # fmt: skip
    (img,) = viewer.open(str(tmp_path / "raw.tif"), plugin="morphomesh")
    assert type(img).__name__ == "Image" and tuple(img.scale) == (3.0, 0.25, 0.5)
