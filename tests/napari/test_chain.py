"""The stage widgets chained through layers, in a real (headless) viewer.

Each stage runs on the previous stage's layers; fed unedited layers the chain gives
`mesh_image`'s (or `mesh_labels`') mesh exactly, and edits made by hand reach the next stage.
"""

import numpy as np
import pytest

import morphomesh
from morphomesh._napari import _convert as cv
from morphomesh._napari import _forms, _mesh_widget
from morphomesh._napari import _stage_widgets as w
from morphomesh._skeleton import RemarkablePoints

SCALE, TRANSLATE = (0.5, 0.5), (3.0, -2.0)


@pytest.fixture(autouse=True)
def no_stage_error(monkeypatch):
    """A stage that fails in its worker shows an error: here it fails the test."""
    shown = []
    monkeypatch.setattr(w, "show_error", shown.append)
    monkeypatch.setattr(_mesh_widget, "show_error", shown.append)
    yield
    assert not shown, shown


def run(qtbot, widget, *args, **kwargs):
    """Call a stage widget and wait for its worker: the layers are in the viewer after."""
    worker = widget(*args, **kwargs)
    assert isinstance(worker, w.WorkerBase)
    qtbot.waitUntil(lambda: widget.call_button.enabled, timeout=120_000)
    return worker


def chain(qtbot, viewer, seg, *, rem=None, pslg=None, interior=None, tri=None, upto=None):
    """Run the stage widgets in order, each on the layers of the one before."""
    base = seg.name
    stages = ["remarkable points", "pslg", "interior points", "triangulation"]
    stages = stages[: stages.index(upto) + 1] if upto else stages
    run(qtbot, w.remarkable_points_widget(), seg, **(rem or {}))
    if "pslg" in stages:
        run(qtbot, w.pslg_widget(), seg, viewer.layers[f"{base} remarkable points"], **(pslg or {}))
    if "interior points" in stages:
        run(
            qtbot,
            w.interior_points_widget(),
            seg,
            viewer.layers[f"{base} PSLG"],
            **(interior or {}),
        )
    if "triangulation" in stages:
        run(
            qtbot,
            w.triangulation_widget(),
            viewer.layers[f"{base} PSLG"],
            viewer.layers[f"{base} interior points"],
            **(tri or {}),
        )


def mesh_of(viewer, base):
    return viewer.layers[f"{base} mesh"].metadata["morphomesh_mesh"]


def pslg_of(viewer, base):
    layer = viewer.layers[f"{base} PSLG"]
    return cv.pslg_from_shapes(layer.data, layer.metadata)[0]


def assert_same_mesh(mesh, ref):
    assert np.array_equal(mesh.points, ref.points)
    assert np.array_equal(mesh.triangles, ref.triangles)
    assert np.array_equal(mesh.phase, ref.phase)


# --- the chain reproduces the one-call pipeline ---------------------------------------------

#: Non-default values for one field of every stage, each set in its own widget only.
WIDGET_PARAMS = {
    "rem": {"connectivity": "objects 4-connected (background 8)", "max_depth": 3.0},
    "pslg": {"spacing": 8.0, "thin_radius": 3.0, "thin_factor": 2.5, "tolerance": 0.8},
    "interior": {"interior_spacing": 10.0, "seed": 3},
    "tri": {"min_angle": 25.0, "smoothing": 2, "coarsen": True},
}
CORE_PARAMS = dict(
    connectivity=1,
    max_depth=3.0,
    spacing=8.0,
    thin_radius=3.0,
    thin_factor=2.5,
    tolerance=0.8,
    interior_spacing=10.0,
    seed=3,
    min_angle=25.0,
    smoothing=2,
    coarsen=True,
)


def test_binary_chain_gives_mesh_image_mesh(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg", scale=SCALE, translate=TRANSLATE)
    chain(qtbot, viewer, seg, **WIDGET_PARAMS)
    ref = morphomesh.mesh_image(mask, report=False, **CORE_PARAMS)
    # every intermediate layer holds the core's stage, exactly
    rem = viewer.layers["seg remarkable points"]
    assert np.array_equal(rem.data, ref.remarkable.position)
    assert list(rem.features["kind"]) == list(ref.remarkable.kind_names)
    pslg = pslg_of(viewer, "seg")
    assert np.array_equal(pslg.vertices, ref.pslg.vertices)
    assert np.array_equal(pslg.segments, ref.pslg.segments)
    assert np.array_equal(viewer.layers["seg interior points"].data, ref.interior.points)
    # and the mesh is mesh_image's: same vertices, same triangles in the same order
    surf = viewer.layers["seg mesh"]
    assert type(surf).__name__ == "Surface"
    assert_same_mesh(mesh_of(viewer, "seg"), ref.mesh)
    assert np.array_equal(surf.data[2], np.repeat(ref.mesh.phase, 3))  # values: the phase
    assert surf.metadata["morphomesh"]["params"] == morphomesh.MeshParams(**CORE_PARAMS).to_dict()
    assert surf.metadata["morphomesh"]["edited"] == []
    for name in ("remarkable points", "PSLG", "interior points", "mesh"):
        layer = viewer.layers[f"seg {name}"]
        assert np.allclose(layer.scale[-2:], SCALE) and np.allclose(layer.translate, TRANSLATE)
    assert morphomesh.fidelity_report(mesh_of(viewer, "seg"), mask, connectivity=1).ok


def test_labelled_chain_gives_mesh_labels_mesh(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    labels = morphomesh.load_sample("nuclei")[:128, :128]
    seg = viewer.add_labels(labels, name="nuclei")
    chain(qtbot, viewer, seg, pslg={"tolerance": 0.8}, tri={"smoothing": 1})
    ref = morphomesh.mesh_labels(labels, report=False, tolerance=0.8, smoothing=1)
    assert_same_mesh(mesh_of(viewer, "nuclei"), ref.mesh)
    assert set(np.unique(ref.mesh.phase)) == set(np.unique(labels))
    # the PSLG's shapes know the labels on either side
    shapes = viewer.layers["nuclei PSLG"]
    inter = shapes.features[shapes.features["kind"] == "interface"]
    pairs = {tuple(sorted(p)) for p in zip(inter["left"], inter["right"], strict=True)}
    want = {tuple(sorted(p)) for p in ref.pslg.segment_labels[ref.pslg.kind == 0].tolist()}
    assert pairs == want
    # the mesh takes the Labels layer's own colours
    value = int(np.unique(labels)[1])
    t = int(np.flatnonzero(ref.mesh.phase == value)[0])
    surf = viewer.layers["nuclei mesh"]
    assert np.allclose(surf.vertex_colors[3 * t], seg.get_color(value))


def test_grey_image_is_read_the_same_way_by_every_stage(make_napari_viewer, qtbot):
    """The Otsu threshold chosen in the first stage is the one the PSLG and interior stages
    apply to the Image layer again."""
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    rng = np.random.default_rng(0)
    grey = 0.1 + 0.3 * mask + 0.03 * rng.standard_normal(mask.shape)  # Otsu near 0.25
    img = viewer.add_image(grey, name="grey")
    widget = w.remarkable_points_widget()
    widget.layer.value = img
    assert widget.otsu.value is True  # an Image layer: Otsu on
    run(qtbot, widget, img)
    run(qtbot, w.pslg_widget(), img, viewer.layers["grey remarkable points"])
    run(qtbot, w.interior_points_widget(), img, viewer.layers["grey PSLG"])
    run(
        qtbot,
        w.triangulation_widget(),
        viewer.layers["grey PSLG"],
        viewer.layers["grey interior points"],
    )
    ref = morphomesh.mesh_image(grey, threshold="otsu", report=False)
    assert_same_mesh(mesh_of(viewer, "grey"), ref.mesh)


# --- parameters set once, carried downstream ------------------------------------------------


def test_tolerance_set_in_the_pslg_stage_reaches_the_triangulation(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg)
    default = mesh_of(viewer, "seg")
    assert_same_mesh(default, morphomesh.mesh_image(mask, report=False).mesh)
    # the triangulation widget has no tolerance: it comes from the PSLG layer's metadata
    tri = w.triangulation_widget()
    assert "tolerance" not in [wd.name for wd in tri]
    assert "tolerance 0.9" in tri.upstream.value
    chain(qtbot, viewer, seg, pslg={"tolerance": 0.75, "thin_radius": 3.0})
    changed = mesh_of(viewer, "seg")
    ref = morphomesh.mesh_image(mask, report=False, tolerance=0.75, thin_radius=3.0)
    assert_same_mesh(changed, ref.mesh)
    assert not np.array_equal(changed.points, default.points)
    meta = viewer.layers["seg mesh"].metadata["morphomesh"]
    assert meta["params"]["tolerance"] == 0.75 and meta["params"]["thin_radius"] == 3.0
    # the interior points were placed with the thin radius set in the PSLG stage
    inner = viewer.layers["seg interior points"].metadata["morphomesh"]
    assert inner["params"]["thin_radius"] == 3.0


def test_connectivity_set_once_reaches_the_pslg(make_napari_viewer, qtbot):
    """Two squares touching at a corner: the connectivity (set in the remarkable points stage)
    decides whether the PSLG bridges the saddle; the PSLG widget has no connectivity field."""
    viewer = make_napari_viewer()
    mask = np.zeros((30, 30), bool)
    mask[5:15, 5:15] = True
    mask[15:25, 15:25] = True
    seg = viewer.add_labels(mask.astype(np.uint8), name="sq")
    assert "connectivity" not in [wd.name for wd in w.pslg_widget()]
    for choice, conn in _forms.CONNECTIVITY.items():
        chain(qtbot, viewer, seg, rem={"connectivity": choice}, upto="pslg")
        ref = morphomesh.mesh_image(mask, report=False, connectivity=conn, until="pslg")
        assert np.array_equal(pslg_of(viewer, "sq").vertices, ref.pslg.vertices)
        assert viewer.layers["sq PSLG"].metadata["morphomesh"]["params"]["connectivity"] == conn
    a = morphomesh.mesh_image(mask, report=False, connectivity=1, until="pslg").pslg
    b = morphomesh.mesh_image(mask, report=False, connectivity=2, until="pslg").pslg
    assert not np.array_equal(a.vertices, b.vertices)  # the test tells the two apart


# --- edits by hand ----------------------------------------------------------------------------


def _has_vertex(pslg, p):
    return bool(np.any(np.all(np.abs(pslg.vertices - p) < 1e-9, axis=1)))


def test_deleted_remarkable_point_leaves_the_pslg(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg, upto="pslg")
    ref = morphomesh.mesh_image(mask, report=False, until="pslg")
    rp, graph = ref.remarkable, ref.graph

    def without(k):
        keep = np.arange(len(rp)) != k
        r = RemarkablePoints(
            rp.position[keep], rp.origin[keep], rp.kind[keep], rp.edge[keep], rp.label[keep]
        )
        return morphomesh.build_pslg(graph, remarkable=r, thin_contour=ref.thin.contour)

    # a point that is a vertex only because it is remarkable (the core says which)
    k = next(k for k in range(len(rp)) if not _has_vertex(without(k), rp.position[k]))
    p = rp.position[k].copy()
    assert _has_vertex(pslg_of(viewer, "seg"), p)
    layer = viewer.layers["seg remarkable points"]
    layer.selected_data = {k}
    layer.remove_selected()  # what the Delete key does
    assert len(layer.data) == len(rp) - 1
    run(qtbot, w.pslg_widget(), seg, layer)
    edited = pslg_of(viewer, "seg")
    assert not _has_vertex(edited, p)
    assert np.array_equal(edited.vertices, without(k).vertices)
    # (the vertex count may stay: restoring the areas can split a chord the deletion lengthened)
    assert viewer.layers["seg PSLG"].metadata["morphomesh"]["edited"] == ["remarkable points"]


def test_added_remarkable_point_joins_the_pslg_and_the_mesh(make_napari_viewer, qtbot):
    from scipy.spatial import cKDTree

    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg, upto="pslg")
    ref = morphomesh.mesh_image(mask, report=False, until="pslg")
    graph = ref.graph
    # the contour corner farthest from every PSLG vertex
    cand = np.flatnonzero(~graph.saddle_start)
    dist, _ = cKDTree(ref.pslg.vertices).query(graph.start[cand])
    p = graph.start[cand[np.argmax(dist)]]
    assert dist.max() > 2 and not _has_vertex(ref.pslg, p)
    layer = viewer.layers["seg remarkable points"]
    layer.add([p + (0.3, -0.2)])  # a click near the corner
    run(qtbot, w.pslg_widget(), seg, layer)
    edited = pslg_of(viewer, "seg")
    assert _has_vertex(edited, p)
    v = int(np.flatnonzero(np.all(edited.vertices == p, axis=1))[0])
    assert edited.remarkable[v] >= 0
    assert viewer.layers["seg PSLG"].metadata["morphomesh"]["remarkable"]["snapped"] == 1
    # on to the mesh: the new vertex is a mesh vertex, the mesh is faithful, and it says
    # that it was edited by hand
    run(qtbot, w.interior_points_widget(), seg, viewer.layers["seg PSLG"])
    run(
        qtbot,
        w.triangulation_widget(),
        viewer.layers["seg PSLG"],
        viewer.layers["seg interior points"],
    )
    mesh = mesh_of(viewer, "seg")
    assert np.any(np.all(mesh.points == p, axis=1))
    assert "remarkable points" in viewer.layers["seg mesh"].metadata["morphomesh"]["edited"]
    assert morphomesh.fidelity_report(mesh, mask).ok


def test_moved_interior_points_are_mesh_vertices(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg, tri={"smoothing": 0})
    before = mesh_of(viewer, "seg")
    layer = viewer.layers["seg interior points"]
    moved = np.array(layer.data)
    moved[:3] += (0.7, -0.4)  # three points dragged a little
    layer.data = moved
    run(qtbot, w.triangulation_widget(), viewer.layers["seg PSLG"], layer, smoothing=0)
    mesh = mesh_of(viewer, "seg")
    n_pslg = len(pslg_of(viewer, "seg").vertices)
    # Triangle keeps its input vertices first, in order: the PSLG's, then the interior points
    assert np.array_equal(mesh.points[n_pslg : n_pslg + len(moved)], moved)
    for q in moved[:3]:
        assert np.any(np.all(mesh.points == q, axis=1))
        assert not np.any(np.all(before.points == q, axis=1))
    assert "interior points" in viewer.layers["seg mesh"].metadata["morphomesh"]["edited"]
    # a deleted interior point leaves the mesh
    gone = moved[5].copy()
    layer.selected_data = {5}
    layer.remove_selected()
    run(qtbot, w.triangulation_widget(), viewer.layers["seg PSLG"], layer, smoothing=0)
    assert not np.any(np.all(mesh_of(viewer, "seg").points == gone, axis=1))


def test_moved_pslg_vertex_is_a_mesh_vertex(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg)
    shapes = viewer.layers["seg PSLG"]
    data = [np.array(d) for d in shapes.data]
    k = int(np.argmax([len(d) for d in data]))  # the longest chain, a vertex in its middle
    m = len(data[k]) // 2
    old = data[k][m].copy()
    data[k][m] += (0.125, 0.125)
    shapes.data = data
    assert shapes.features["kind"].tolist().count("interface") > 0  # features kept
    run(qtbot, w.triangulation_widget(), shapes, viewer.layers["seg interior points"], smoothing=0)
    mesh = mesh_of(viewer, "seg")
    assert np.any(np.all(mesh.points == old + 0.125, axis=1))
    assert not np.any(np.all(mesh.points == old, axis=1))
    assert viewer.layers["seg mesh"].metadata["morphomesh"]["edited"] == ["PSLG"]
    # adding a vertex is refused with a message that says what to do
    data[k] = np.insert(data[k], 1, data[k][0] + 0.1, axis=0)
    shapes.data = data
    with pytest.raises(ValueError, match="only moving vertices"):
        w.triangulation_widget()(shapes, viewer.layers["seg interior points"])


def test_one_click_layers_chain_too(make_napari_viewer, qtbot):
    """The whole-pipeline widget's layers carry the chain metadata: triangulating them again
    gives its mesh, and moved interior points are used."""
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    widget = _mesh_widget.MeshWidget(viewer)
    widget._layer.value = seg
    widget._params["tolerance"].value = 0.8
    widget.run()
    qtbot.waitUntil(lambda: not widget.running, timeout=120_000)
    tri = w.triangulation_widget()
    run(qtbot, tri, viewer.layers["seg PSLG"], viewer.layers["seg interior points"])
    assert_same_mesh(mesh_of(viewer, "seg"), widget.result.mesh)
    assert viewer.layers["seg mesh"].metadata["morphomesh"]["params"]["tolerance"] == 0.8


def test_periodic_layers_chain_to_the_same_periodic_mesh(make_napari_viewer, qtbot):
    """Mesh segmentation with 'periodic (RVE)' on, then the PSLG, interior points and
    triangulation stages on its layers: the same periodic mesh, exactly (the remarkable points
    on the tile go back to the wrapped image's graph, the sides are matched again)."""
    viewer = make_napari_viewer()
    yy, xx = np.mgrid[:60, :80]
    mask = (np.minimum(yy, 60 - yy) ** 2 + np.minimum(xx, 80 - xx) ** 2 < 15**2) | (
        (yy - 30) ** 2 + (xx - 40) ** 2 < 8**2
    )
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    widget = _mesh_widget.MeshWidget(viewer)
    widget._layer.value = seg
    widget._periodic.value = True
    widget.run()
    qtbot.waitUntil(lambda: not widget.running, timeout=120_000)
    ref = widget.result.mesh
    assert ref.periodic_pairs is not None
    run(qtbot, w.pslg_widget(), seg, viewer.layers["seg remarkable points"])
    run(qtbot, w.interior_points_widget(), seg, viewer.layers["seg PSLG"])
    run(
        qtbot,
        w.triangulation_widget(),
        viewer.layers["seg PSLG"],
        viewer.layers["seg interior points"],
    )
    mesh = mesh_of(viewer, "seg")
    assert_same_mesh(mesh, ref)
    assert np.array_equal(mesh.periodic_pairs, ref.periodic_pairs)
    rep = morphomesh.fidelity_report(mesh, mask)
    assert rep.ok and rep.periodic["match"]


def test_periodic_chain_from_a_segmentation_gives_the_periodic_mesh(make_napari_viewer, qtbot):
    """'periodic (RVE)' in the remarkable points stage: the whole chain is periodic, and gives
    `mesh_image(..., periodic=True)`'s mesh exactly."""
    viewer = make_napari_viewer()
    yy, xx = np.mgrid[:50, :70]
    mask = (xx - yy) % 70 < 6  # a band across the sides
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg, rem={"periodic": True})
    ref = morphomesh.mesh_image(mask, periodic=True, report=False)
    mesh = mesh_of(viewer, "seg")
    assert_same_mesh(mesh, ref.mesh)
    assert np.array_equal(mesh.periodic_pairs, ref.mesh.periodic_pairs)
    assert viewer.layers["seg mesh"].metadata["morphomesh"]["params"]["periodic"] is True
    assert morphomesh.fidelity_report(mesh, mask).ok


# --- the widgets' own behaviour ---------------------------------------------------------------


def test_otsu_is_off_on_labels_layers(make_napari_viewer):
    viewer = make_napari_viewer()
    img = viewer.add_image(np.linspace(0, 1, 400).reshape(20, 20), name="grey")
    lab = viewer.add_labels(np.zeros((20, 20), np.uint8), name="lab")
    for name in ("Contour", "Thin zones", "Skeletons", "Remarkable points"):
        _, widget = viewer.window.add_plugin_dock_widget("morphomesh", name)
        widget.layer.value = lab
        assert widget.otsu.value is False and not widget.otsu.enabled
        widget.layer.value = img
        assert widget.otsu.value is True and widget.otsu.enabled
        widget.layer.value = lab
        assert widget.otsu.value is False


def test_docked_widgets_pick_the_layers_of_the_right_stage(make_napari_viewer, qtbot):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg, upto="interior points")
    viewer.add_labels(np.zeros((5, 5), np.uint8), name="other")
    _, tri = viewer.window.add_plugin_dock_widget("morphomesh", "Triangulation")
    assert tri.pslg.value.name == "seg PSLG"
    assert tri.interior.value.name == "seg interior points"  # not the remarkable points
    assert "tolerance 0.9" in tri.upstream.value and "interior spacing 12.0" in tri.upstream.value
    _, inner = viewer.window.add_plugin_dock_widget("morphomesh", "Interior points")
    assert inner.segmentation.value.name == "seg"  # from the PSLG layer's metadata


def test_stage_errors_are_clear(make_napari_viewer, qtbot, monkeypatch):
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    chain(qtbot, viewer, seg, upto="interior points")
    plain = viewer.add_shapes([np.array([[0, 0], [5, 5]])], shape_type="path", name="drawn")
    with pytest.raises(ValueError, match="not a PSLG layer of morphomesh"):
        w.interior_points_widget()(seg, plain)
    small = viewer.add_labels(mask[:50, :50].astype(np.uint8), name="small")
    with pytest.raises(ValueError, match="choose its segmentation"):
        w.interior_points_widget()(small, viewer.layers["seg PSLG"])
    inner = viewer.layers["seg interior points"]
    far = np.array(inner.data)
    far[0] = (-3.0, 10.0)
    inner.data = far
    with pytest.raises(ValueError, match="outside the image"):
        w.triangulation_widget()(viewer.layers["seg PSLG"], inner)
    # interior points placed for another PSLG: triangulated, with a warning
    far[0] = (10.0, 10.0)
    inner.data = far
    warned = []
    monkeypatch.setattr(w, "show_warning", warned.append)
    run(qtbot, w.pslg_widget(), seg, viewer.layers["seg remarkable points"], tolerance=0.75)
    run(qtbot, w.triangulation_widget(), viewer.layers["seg PSLG"], inner)
    assert warned and "another PSLG" in warned[-1]
    # a failure in the worker reaches the user, naming the stage
    shown = []
    monkeypatch.setattr(w, "show_error", shown.append)

    def broken(*a, **k):
        yield "pslg"
        raise morphomesh.StageError("boom")

    monkeypatch.setattr(w._chain, "pslg_stage", broken)
    run(qtbot, w.pslg_widget(), seg, viewer.layers["seg remarkable points"])
    assert shown and "pslg" in shown[-1] and "boom" in shown[-1]


def test_remarkable_points_read_back_exactly():
    """The layer tuple read back gives the core's remarkable points (edges, kinds, labels)."""
    labels = morphomesh.load_sample("phases")[:100, :120]
    ref = morphomesh.mesh_labels(labels, report=False, until="remarkable points")
    data, meta, _ = cv.remarkable_tuple(ref.remarkable, "ph", {}, chain={})
    rp, info = cv.remarkable_from_points(data, meta["features"], ref.graph)
    assert info == {"kept": len(ref.remarkable), "snapped": 0, "dropped": 0, "merged": 0}
    for f in ("position", "origin", "kind", "edge", "label"):
        assert np.array_equal(getattr(rp, f), getattr(ref.remarkable, f)), f
    # a point far from any contour is dropped, one near a taken corner merged into it
    from scipy import ndimage as ndi

    inside = ndi.distance_transform_edt(morphomesh.label_contour(labels) == 0)
    far = np.array(np.unravel_index(np.argmax(inside), labels.shape), float)
    assert inside.max() > 3
    pts = np.r_[data, [far], data[:1] + 0.1]
    feats = {k: np.r_[v, v[:1], v[:1]] for k, v in meta["features"].items()}
    rp2, info2 = cv.remarkable_from_points(pts, feats, ref.graph)
    assert info2 == {"kept": len(data), "snapped": 1, "dropped": 1, "merged": 1}
    assert np.array_equal(rp2.edge, ref.remarkable.edge)


def test_new_points_layers_work_as_stage_inputs(make_napari_viewer, qtbot):
    """A Points layer made by hand (no metadata, no features) serves as remarkable points and as
    interior points; the defaults stand in for the parameters it cannot carry."""
    viewer = make_napari_viewer()
    mask = morphomesh.article_shape()
    seg = viewer.add_labels(mask.astype(np.uint8), name="seg")
    empty = viewer.add_points(np.zeros((0, 2)), name="none")
    pw = w.pslg_widget()
    assert "no morphomesh metadata" in w._upstream_summary([empty], "pslg")
    run(qtbot, pw, seg, empty)
    pslg = pslg_of(viewer, "seg")
    ref = morphomesh.mesh_image(mask, report=False, until="pslg")
    no_rem = morphomesh.build_pslg(ref.graph, remarkable=None, thin_contour=ref.thin.contour)
    assert np.array_equal(pslg.vertices, no_rem.vertices)
    assert not np.any(pslg.remarkable >= 0)
    assert viewer.layers["seg PSLG"].metadata["morphomesh"]["edited"] == ["remarkable points"]
    mine = viewer.add_points([[20.0, 30.0], [100.0, 120.0], [150.0, 60.5]], name="mine")
    run(qtbot, w.triangulation_widget(), viewer.layers["seg PSLG"], mine, smoothing=0)
    mesh = mesh_of(viewer, "seg")
    assert np.array_equal(mesh.points[len(pslg.vertices) : len(pslg.vertices) + 3], mine.data)
    assert morphomesh.fidelity_report(mesh, mask).topology["match"]


# --- the stages of a volume ----------------------------------------------------------------


def _two_cells():
    """Two labels side by side in a background, and a thin sheet: junction curves, thin zones."""
    v = np.zeros((10, 14, 18), np.int32)
    v[2:8, 3:11, 3:9] = 1
    v[2:8, 3:11, 9:15] = 2
    v[1:9, 12, 2:16] = 3
    return v


def test_volume_chain_gives_mesh_labels_mesh(make_napari_viewer, qtbot, tmp_path):
    """Surface, interior points and tetrahedra stages on a 3D Labels layer give the mesh
    `mesh_labels` gives (same parameters, same voxel size: the layer's scale), with its report;
    the contour and thin zones stages take the volume too."""
    viewer = make_napari_viewer()
    v = _two_cells()
    seg = viewer.add_labels(v, name="cells", scale=(2.0, 1.0, 1.0), translate=(1.0, 0, 0))
    run(qtbot, w.contour_widget(), seg)
    contour = viewer.layers["cells contour"]
    assert contour.data.shape == v.shape and tuple(contour.scale) == (2.0, 1.0, 1.0)
    # a contour voxel has another label among its 6 neighbours, and nothing else is contour
    assert contour.data[2, 5, 8] > 0 and contour.data[2, 5, 9] > 0 and contour.data[4, 6, 6] == 0
    run(qtbot, w.thin_zones_widget(), seg, radius=2.0)
    thin = viewer.layers["cells thin zones"].data
    assert thin.shape == v.shape and thin[4, 12, 8] == 1 and thin[4, 6, 5] == 0
    run(qtbot, w.surface_widget(), seg, tolerance=0.8)
    surf = viewer.layers["cells surface"]
    assert surf.data[0].shape[1] == 3 and tuple(surf.scale) == (2.0, 1.0, 1.0)
    assert type(viewer.layers["cells junction curves"]).__name__ == "Vectors"
    run(qtbot, w.volume_points_widget(), seg, seed=3, interior_spacing=3.0)
    pts = viewer.layers["cells interior points"]
    assert pts.data.shape[1] == 3 and len(pts.data) > 0
    assert set(pts.features["label"]) <= {0, 1, 2, 3}
    tet = w.tetrahedra_widget()
    assert tet.surface.value is surf and tet.points.value is pts  # chained by stage
    # the planar triangulation neither picks the volume's points as an image's (their stage
    # differs) nor takes them
    assert cv.chain_info(pts.metadata)["stage"] == "volume interior points"
    with pytest.raises(ValueError, match="3D points"):
        cv.interior_from_points(pts.data, pts.features, (14, 18), name=pts.name)
    run(qtbot, tet, surf, pts)
    layer = viewer.layers["cells mesh"]
    mesh = layer.metadata["morphomesh_mesh"]
    ref = morphomesh.mesh_labels(
        v, voxel_size=(2.0, 1.0, 1.0), tolerance=0.8, seed=3, interior_spacing=3.0
    )
    assert np.array_equal(mesh.points, ref.mesh.points)
    assert np.array_equal(mesh.tetrahedra, ref.mesh.tetrahedra)
    assert np.array_equal(mesh.phase, ref.mesh.phase)
    assert mesh.info["report"].ok and ref.report.ok
    assert layer.metadata[cv.CHAIN_KEY]["params"]["tolerance"] == 0.8
    assert layer.save(str(tmp_path / "cells.msh"), plugin="morphomesh")
    assert layer.metadata[cv.CHAIN_KEY]["edited"] == []
    # a point added by hand reaches the tetrahedra (gmsh may move it: interior nodes move)
    before = mesh
    pts.data = np.concatenate([pts.data, [(4.3, 6.2, 5.1)]])
    run(qtbot, tet, surf, pts)
    layer = viewer.layers["cells mesh"]
    mesh = layer.metadata["morphomesh_mesh"]
    assert layer.metadata[cv.CHAIN_KEY]["edited"] == ["interior points"]
    assert mesh.n_points == before.n_points + 1 and mesh.info["interior_points"] == len(pts.data)
    assert mesh.info["report"].ok


def test_volume_stages_name_what_is_wrong(make_napari_viewer, qtbot, monkeypatch):
    viewer = make_napari_viewer()
    image = viewer.add_labels(np.zeros((20, 20), np.int32) + np.eye(20, dtype=np.int32))
    with pytest.raises(ValueError, match="for 3D volumes"):
        w.surface_widget()(image)
    with pytest.raises(ValueError, match="for 3D volumes"):
        w.volume_points_widget()(image)
    stray = viewer.add_surface((np.zeros((3, 3)), np.array([[0, 1, 2]])), name="stray")
    with pytest.raises(ValueError, match="Surface layer of the surface stage"):
        w.tetrahedra_widget()(stray, None)
    seg = viewer.add_labels(_two_cells(), name="cells")
    run(qtbot, w.surface_widget(), seg)
    outside = viewer.add_points(np.array([[4.0, 5.0, 30.0]]), name="outside")
    shown = []
    monkeypatch.setattr(w, "show_error", shown.append)
    run(qtbot, w.tetrahedra_widget(), viewer.layers["cells surface"], outside)
    assert shown and "not inside the 10x14x18 volume" in str(shown[0])


def test_volume_stages_on_a_single_label(make_napari_viewer, qtbot):
    """One label fills the stack: the surface is the box's sides alone (drawn, as napari
    cannot draw an empty Surface), and the tetrahedra stage still meshes the box; so does
    Mesh segmentation."""
    viewer = make_napari_viewer()
    seg = viewer.add_labels(np.ones((6, 7, 8), np.int32), name="one")
    run(qtbot, w.surface_widget(), seg)
    layer = viewer.layers["one surface"]  # no interface: the box sides are drawn
    surf = layer.metadata["morphomesh_surface"]["surface"]
    assert len(layer.data[1]) == surf.n_triangles > 0 and (surf.patch_side >= 0).all()
    run(qtbot, w.tetrahedra_widget(), viewer.layers["one surface"], None)
    mesh = viewer.layers["one mesh"].metadata["morphomesh_mesh"]
    assert mesh.n_tetrahedra > 0 and mesh.info["report"].ok
    assert np.isclose(mesh.volumes().sum(), 6 * 7 * 8)
    widget = _mesh_widget.MeshWidget(viewer)
    widget._layer.value = seg
    assert widget.run() is not None
    qtbot.waitUntil(lambda: not widget.running, timeout=120_000)
    assert widget.result.report.ok and len(viewer.layers["one mesh"].data[1]) > 0
