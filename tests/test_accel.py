"""The compiled kernels (numba, optional) against the numpy versions they replace."""

import numpy as np
import pytest
from skimage import data
from skimage.morphology import skeletonize

import morphomesh
from morphomesh import _kernels
from morphomesh import _pslg as pg
from morphomesh._pipeline import mesh_labels

pytest.importorskip("numba")


@pytest.fixture(autouse=True)
def _compiled():
    # the kernels whatever the size (small inputs alone would not load numba), in this test
    # only: the loader forgets them afterwards (tests/conftest.py)
    with _kernels.use_kernels(True):
        assert _kernels.kernels() is not None
        yield


def _masks():
    rng = np.random.default_rng(3)
    yield "article", morphomesh.article_shape()
    yield "horse", ~data.horse().astype(bool)
    yield "skeleton", skeletonize(~data.horse().astype(bool))
    yield "micrograph", morphomesh.synthetic_micrograph((256, 256), n_particles=60, seed=2)
    yield "noise", rng.uniform(size=(60, 70)) < 0.5
    yield "checkerboard", (np.indices((12, 12)).sum(0) % 2).astype(bool)


@pytest.mark.parametrize("name,mask", list(_masks()), ids=[n for n, _ in _masks()])
def test_kernels_match_numpy(name, mask, monkeypatch):
    from morphomesh._pslg import _sleeve

    res = morphomesh.mesh_image(mask, report=False, until="remarkable points")
    # one thin-contour raster for every label (X's and Xᶜ's thin contours at once)
    d = pg._dense_points(res.graph, res.thin.contour, 2.0, res.remarkable)
    for spacing, tol in ((10.0, 0.9), (4.0, 0.99), (25.0, 0.75)):
        fast = pg._reach(d, spacing, tol, 3.0)
        with monkeypatch.context() as mp:  # the sleeve scan in two threads, two halves
            mp.setattr(_sleeve, "PARALLEL_CANDIDATES", 2)
            np.testing.assert_array_equal(pg._reach(d, spacing, tol, 3.0), fast)
        with _kernels.use_kernels(False):
            slow = pg._reach(d, spacing, tol, 3.0)
            slow_path = pg._choose_path(d, slow)
        np.testing.assert_array_equal(fast, slow)
        np.testing.assert_array_equal(pg._choose_path(d, fast), slow_path)


def test_same_mesh_with_and_without_kernels():
    mask = morphomesh.synthetic_micrograph((192, 192), n_particles=40, seed=5)
    fast = morphomesh.mesh_image(mask, report=False, seed=1).mesh
    with _kernels.use_kernels(False):
        slow = morphomesh.mesh_image(mask, report=False, seed=1).mesh
    np.testing.assert_array_equal(fast.points, slow.points)
    np.testing.assert_array_equal(fast.triangles, slow.triangles)
    np.testing.assert_array_equal(fast.phase, slow.phase)


def _three_labels():
    """A label image with triple junctions: a disc cut in two labels, on the background."""
    r, c = np.mgrid[0:120, 0:140]
    lab = np.zeros((120, 140), np.int64)
    inside = np.hypot(r - 61.3, c - 70.6) < 48
    lab[inside] = 3
    lab[inside & (c + 0.4 * r > 95)] = 7
    lab[np.hypot(r - 30, c - 30) < 12] = 5  # a disc of its own, touching nothing
    return lab


@pytest.mark.parametrize("labelled", [False, True], ids=["binary", "labels"])
def test_far_check_kernel_matches_numpy(labelled):
    if labelled:
        res = mesh_labels(_three_labels(), report=False, until="remarkable points")
    else:
        res = morphomesh.mesh_image(
            morphomesh.article_shape(), report=False, until="remarkable points"
        )
    g = res.graph
    d = pg._dense_points(g, res.thin.contour, 2.0, res.remarkable)
    ranks, chain_ranks = g.ranks, g.chain_ranks
    if labelled:  # several pairs of labels, so the kernel's per-chord labels matter
        assert len({tuple(p) for p in chain_ranks.tolist()}) >= 3
    rng = np.random.default_rng(0)
    n = len(d.pos)
    i = rng.integers(0, n - 30, 4000)
    j = i + rng.integers(1, 30, 4000)
    fast = pg._far_from_centres(d, i, j, ranks, chain_ranks)
    with _kernels.use_kernels(False):
        slow = pg._far_from_centres(d, i, j, ranks, chain_ranks)
    assert 0 < slow.sum() < len(slow)  # both answers occur
    np.testing.assert_array_equal(fast, slow)
    # the contour pixels are those of one label along its interface with the other: with the
    # right label of each chain replaced by another one, other pixels count, in both alike
    if labelled:
        L = len(g.values)
        pairs = chain_ranks.copy()
        pairs[:, 1] = (pairs[:, 1] + rng.integers(1, L, len(pairs))) % L
        fast2 = pg._far_from_centres(d, i, j, ranks, pairs)
        with _kernels.use_kernels(False):
            slow2 = pg._far_from_centres(d, i, j, ranks, pairs)
        np.testing.assert_array_equal(fast2, slow2)
        assert not np.array_equal(slow2, slow)


@pytest.mark.parametrize("thin", [True, False], ids=["thin", "no thin"])
def test_dense_points_kernel_matches_numpy(thin):
    res = mesh_labels(_three_labels(), report=False, until="remarkable points")
    contour = res.thin.contour if thin else None
    fast = pg._dense_points(res.graph, contour, 2.0, res.remarkable, 10.0)
    with _kernels.use_kernels(False):
        slow = pg._dense_points(res.graph, contour, 2.0, res.remarkable, 10.0)
    assert fast.corner.any() and not fast.corner.all()
    for name in fast.__dataclass_fields__:
        a, b = getattr(fast, name), getattr(slow, name)
        assert a.dtype == b.dtype, name
        np.testing.assert_array_equal(a, b, err_msg=name)


@pytest.mark.parametrize("labelled", [False, True], ids=["binary", "labels"])
def test_chord_and_area_kernels_match_numpy(labelled):
    from morphomesh._pslg import _areas, _checks

    if labelled:
        res = mesh_labels(_three_labels(), report=False)
    else:
        res = morphomesh.mesh_image(morphomesh.article_shape(), report=False)
    g = res.graph
    d = pg._dense_points(g, res.thin.contour, 2.0, res.remarkable)
    rng = np.random.default_rng(1)
    n = len(d.pos)
    i = rng.integers(0, n - 30, 4000)
    j = i + rng.integers(1, 30, 4000)
    for tol in (0.9, 0.75):
        bad = _checks._chord_badness(d, i, j, tol)
        room = _areas._chord_room(d, i, j, tol, g)
        with _kernels.use_kernels(False):
            np.testing.assert_array_equal(bad, _checks._chord_badness(d, i, j, tol))
            np.testing.assert_array_equal(room, _areas._chord_room(d, i, j, tol, g))
        assert 0 < (bad > 0).sum() < len(bad)
        assert len(np.unique(room)) >= 3  # several levels of room occur
    P = res.pslg
    full = _areas._full_ranks(P.segment_ranks[P.kind == 0], P.segments, P.kind, P.vertices, g)
    for spread in (0.0, 0.3, 2.0):
        v = P.vertices + rng.uniform(-spread, spread, P.vertices.shape)
        area = _areas.label_areas(v, P.segments, P.kind, full, P.shape, len(P.values))
        with _kernels.use_kernels(False):
            slow = _areas.label_areas(v, P.segments, P.kind, full, P.shape, len(P.values))
        assert area.tobytes() == slow.tobytes()
        reach = rng.uniform(0.0, 0.25, len(P.segments))
        near = _areas._centres_within(v, P.segments, reach)
        hits = pg.segment_intersections(v, P.segments)
        dirty = rng.uniform(size=len(P.segments)) < 0.2
        some = pg.segment_intersections(v, P.segments, dirty)
        with _kernels.use_kernels(False):
            np.testing.assert_array_equal(near, _areas._centres_within(v, P.segments, reach))
            np.testing.assert_array_equal(hits, pg.segment_intersections(v, P.segments))
            np.testing.assert_array_equal(some, pg.segment_intersections(v, P.segments, dirty))
        assert set(map(tuple, some.tolist())) == {
            (a, b) for a, b in hits.tolist() if dirty[a] or dirty[b]
        }
        if spread == 2.0:
            assert len(hits) > 0 and near.any()


@pytest.mark.parametrize("n_grains", [40, 450], ids=["dense solve", "sparse solve"])
def test_pslg_of_labels_same_with_and_without_kernels(n_grains):
    # the exact areas' moves (the normal matrix built by a kernel in scipy's order, the
    # chords split and their sections chosen again) give the same graph bit for bit
    from morphomesh import samples

    lab = samples.grain_map((160, 160), n_grains=n_grains, seed=3)
    fast = mesh_labels(lab, report=False, until="pslg").pslg
    with _kernels.use_kernels(False):
        slow = mesh_labels(lab, report=False, until="pslg").pslg
    assert fast.stats["areas"]["moved"] > 0
    np.testing.assert_array_equal(fast.vertices, slow.vertices)
    np.testing.assert_array_equal(fast.segments, slow.segments)
    assert fast.stats["rounds"] == slow.stats["rounds"]


def test_label_skeletons_kernels_match_numpy():
    from morphomesh import samples
    from morphomesh._labels import label_order
    from morphomesh._skeleton import _each_label_skeletons, _end_points

    rng = np.random.default_rng(4)
    for lab in (samples.grain_map((96, 128), n_grains=30, seed=2), samples.nuclei(),
                rng.integers(0, 4, (40, 50))):  # fmt: skip
        order = label_order(lab)
        fast = _each_label_skeletons(order.ranks, order.n_labels, 4.0, 12.0)
        with _kernels.use_kernels(False):
            slow = _each_label_skeletons(order.ranks, order.n_labels, 4.0, 12.0)
        assert fast[0].any()
        np.testing.assert_array_equal(fast[0], slow[0])
        assert len(fast[2]) == len(slow[2])
        for a, b in zip(fast[2], slow[2], strict=True):
            assert a[0] == b[0]
            for x, y in zip(a[1:], b[1:], strict=True):
                np.testing.assert_array_equal(x, y)
        for labels in (None, order.ranks):
            ends = _end_points(fast[0], labels)
            with _kernels.use_kernels(False):
                np.testing.assert_array_equal(ends, _end_points(fast[0], labels))


def test_crack_edges_kernel_matches_numpy():
    from morphomesh._contour import crack_edges

    rng = np.random.default_rng(5)
    for image, offset in ((rng.integers(0, 5, (30, 40)).astype(np.int32), 1),
                          (rng.integers(0, 3, (20, 25)), 1),
                          (np.pad(rng.uniform(size=(30, 20)) < 0.5, 1), 0)):  # fmt: skip
        fast = crack_edges(image, offset)
        with _kernels.use_kernels(False):
            slow = crack_edges(image, offset)
        for name in fast.__dataclass_fields__:
            a, b = getattr(fast, name), getattr(slow, name)
            assert a.dtype == b.dtype, name
            np.testing.assert_array_equal(a, b, err_msg=name)


def test_label_order_kernel_matches_numpy():
    from morphomesh._labels import label_order

    rng = np.random.default_rng(6)
    for lab in (rng.integers(0, 7, (30, 40)), rng.integers(-5, 5, (20, 30)),
                rng.integers(3, 9, (10, 10)), rng.integers(0, 10**12, (8, 9))):  # fmt: skip
        fast = label_order(lab)
        with _kernels.use_kernels(False):
            slow = label_order(lab)
        for a, b in ((fast.values, slow.values), (fast.ranks, slow.ranks)):
            assert a.dtype == b.dtype
            np.testing.assert_array_equal(a, b)


def test_smoothing_kernel_matches_numpy():
    from morphomesh._triangulate import triangulate_pslg

    res = morphomesh.mesh_image(
        morphomesh.synthetic_micrograph((160, 160), n_particles=30, seed=4), report=False
    )
    fast = triangulate_pslg(res.pslg, res.interior, min_angle=28, smoothing=3)
    with _kernels.use_kernels(False):
        slow = triangulate_pslg(res.pslg, res.interior, min_angle=28, smoothing=3)
    np.testing.assert_array_equal(fast.points, slow.points)
    np.testing.assert_array_equal(fast.triangles, slow.triangles)


@pytest.mark.parametrize("name,mask", list(_masks())[:4], ids=[n for n, _ in list(_masks())[:4]])
def test_repulsion_kernel_matches_numpy(name, mask):
    from morphomesh._points import label_interior_points

    res = morphomesh.mesh_image(mask, report=False, until="pslg")
    g = res.graph
    kw = dict(values=g.values, spacing=6.0, thin=res.thin.region, seed=3)
    fast = label_interior_points(g.ranks, res.pslg.vertices, res.pslg.segments, **kw)
    with _kernels.use_kernels(False):
        slow = label_interior_points(g.ranks, res.pslg.vertices, res.pslg.segments, **kw)
    assert len(fast) > 10
    np.testing.assert_array_equal(fast.points, slow.points)
    np.testing.assert_array_equal(fast.thin, slow.thin)
    np.testing.assert_array_equal(fast.phase, slow.phase)


def test_small_inputs_do_not_need_numba():
    with _kernels.use_kernels(None):  # the default rule
        assert _kernels.kernels(_kernels.MIN_WORK - 1) is not None  # loaded already: used
        saved = (_kernels._KERNELS, _kernels._TRIED)
        _kernels._KERNELS, _kernels._TRIED = None, False
        try:
            assert _kernels.kernels(_kernels.MIN_WORK - 1) is None  # not loaded for little work
            assert not _kernels._TRIED
        finally:
            _kernels._KERNELS, _kernels._TRIED = saved


def test_a_numba_that_fails_falls_back_to_numpy(monkeypatch):
    def broken(numba, cache):
        raise TypeError("no such signature")

    saved = (_kernels._KERNELS, _kernels._TRIED)
    _kernels._KERNELS, _kernels._TRIED = None, False
    monkeypatch.setattr(_kernels, "_build", broken)
    try:
        with pytest.warns(RuntimeWarning, match="using the numpy code"):
            assert _kernels.kernels() is None
        mesh = morphomesh.mesh_image(morphomesh.article_shape()).report
        assert mesh.ok
    finally:
        _kernels._KERNELS, _kernels._TRIED = saved


def test_report_distance_kernels_match_numpy():
    from morphomesh.report import phase_boundary
    from morphomesh.report._nearest import NearCrack as _NearCrack
    from morphomesh.report._nearest import NearSegments as _NearSegments

    mask = morphomesh.synthetic_micrograph((160, 160), n_particles=30, seed=6)
    res = morphomesh.mesh_image(mask, report=False)
    lx = phase_boundary(res.mesh)
    a, b = res.mesh.points[lx[:, 0]], res.mesh.points[lx[:, 1]]
    rng = np.random.default_rng(2)
    q = np.concatenate(
        [rng.uniform(-0.5, 159.5, (_kernels.MIN_WORK, 2)), a + rng.normal(0, 0.5, a.shape)]
    )
    for near in (_NearSegments(a, b, mask.shape), _NearCrack(mask)):
        fast = near(q)
        with _kernels.use_kernels(False):
            slow = near(q)
        np.testing.assert_array_equal(fast, slow)
    # both labels' contour centres in one pass, against each label's own distance
    from morphomesh.report._distances import BinaryImageSide as _BinaryImageSide
    from morphomesh.report._nearest import NearCentres as _NearCentres
    from morphomesh.report._nearest import two_centres as _two_centres

    R = mask.astype(np.int32)
    img = _BinaryImageSide(R)
    near_x = _NearCentres(lambda: img.rasters()[0], R, 1, 0)
    near_c = _NearCentres(lambda: img.rasters()[1], R, 0, 1)
    fast = _two_centres(q, R, near_x, near_c)
    with _kernels.use_kernels(False):
        slow = _two_centres(q, R, near_x, near_c)
    np.testing.assert_array_equal(fast, slow)
    assert (fast < 1).mean() > 0.01 and (fast >= 1).any()
    fast = morphomesh.fidelity_report(res.mesh, mask)
    with _kernels.use_kernels(False):
        slow = morphomesh.fidelity_report(res.mesh, mask)
    assert fast.hausdorff_contour == slow.hausdorff_contour
    assert fast.hausdorff_interpixel == slow.hausdorff_interpixel


def test_pair_distance_kernels_match_numpy():
    """The labelled report's distances per pair of labels: kernels and numpy, bit for bit."""
    from morphomesh._centres import near_centre_distance
    from morphomesh.report._distances import crack_pairs as _crack_pairs
    from morphomesh.report._nearest import PairSegments as _PairSegments

    labels = morphomesh.load_sample("nuclei")[:160, :160]
    res = mesh_labels(labels, report=False)
    R = res.graph.ranks
    crack, pair, _ = _crack_pairs(R)
    rng = np.random.default_rng(5)
    k = rng.integers(0, len(crack), _kernels.MIN_WORK)
    q = crack[k, 0] + rng.uniform(-1.2, 1.2, (len(k), 2))
    qpair = pair[k].copy()
    qpair[::7] = pair[rng.integers(0, len(pair), len(qpair[::7]))]  # other pairs too
    near = _PairSegments(crack[:, 0], crack[:, 1], pair, R.shape)
    fast = near(q, qpair)
    with _kernels.use_kernels(False):
        slow = near(q, qpair)
    np.testing.assert_array_equal(fast, slow)
    assert np.isfinite(fast).mean() > 0.9
    L = int(R.max()) + 1
    own, other = qpair // L, qpair % L
    fast = near_centre_distance(q, R, own, other)
    with _kernels.use_kernels(False):
        slow = near_centre_distance(q, R, own, other)
    np.testing.assert_array_equal(fast, slow)
    assert (fast < 1).mean() > 0.5
    rep = morphomesh.fidelity_report(res.mesh, labels)
    with _kernels.use_kernels(False):
        rep_np = morphomesh.fidelity_report(res.mesh, labels)
    assert rep.interfaces == rep_np.interfaces and rep.ok and rep_np.ok


def test_segment_sampling_kernel_matches_numpy():
    from morphomesh._geometry import sample_segments

    rng = np.random.default_rng(4)
    a = rng.uniform(-1, 200, (_kernels.MIN_WORK, 2))
    b = a + rng.normal(0, 3, a.shape)
    b[:10] = a[:10]  # zero-length segments: one point each
    for h in (0.02, 0.5, 7.0):
        fast = sample_segments(a, b, h)
        with _kernels.use_kernels(False):
            slow = sample_segments(a, b, h)
        np.testing.assert_array_equal(fast[0], slow[0])
        np.testing.assert_array_equal(fast[1], slow[1])


def test_small_images_do_not_load_numba():
    """Loading numba costs more than the numpy code loses on a small image (the command line on
    a 328×400 mask: about 1.2 s instead of 1.9 s), so the pipeline does not load it there; the
    results are the same either way (the tests above)."""
    import subprocess
    import sys

    code = (
        "import sys, numpy as np, morphomesh\n"
        "from skimage import data\n"
        "r = morphomesh.mesh_image(~data.horse().astype(bool))\n"
        "assert r.report.ok\n"
        "print('numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_segment_lists_kernel_matches_numpy():
    """`_NearSegments`' per-pixel lists: kernel and numpy, the same pairs in the same order."""
    from morphomesh.report import phase_boundary
    from morphomesh.report._nearest import NearSegments as _NearSegments

    mask = morphomesh.synthetic_micrograph((200, 200), n_particles=40, seed=3)
    res = morphomesh.mesh_image(mask, report=False)
    lx = phase_boundary(res.mesh)
    a, b = res.mesh.points[lx[:, 0]], res.mesh.points[lx[:, 1]]
    a = np.concatenate([a, [[-0.5, -0.5], [3.0, 3.0]]])  # a corner and a point-like segment
    b = np.concatenate([b, [[-0.5, 199.5], [3.0, 3.0]]])
    fast = _NearSegments(a, b, mask.shape)
    with _kernels.use_kernels(False):
        slow = _NearSegments(a, b, mask.shape)
    for name in ("seg", "cells", "starts"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
    assert len(fast.seg) > 20 * len(a)
    # the pixels' slots: from the table (many points) and by the sorted search (few)
    q = np.random.default_rng(0).uniform(-1.5, 200.5, (20_000, 2))
    by_table = fast._cells(q)
    assert fast._slot is not None
    by_search = np.concatenate([fast._cells(q[i : i + 1000]) for i in range(0, len(q), 1000)])
    np.testing.assert_array_equal(by_table, by_search)
    assert (by_table < len(fast.cells)).mean() > 0.1


@pytest.mark.parametrize("sample", ["micrograph", "nuclei"])
def test_pixel_sweep_kernel_matches_numpy(sample):
    """The report's sweep of the pixel rows across the interfaces: kernel and numpy."""
    from morphomesh._graph import label_order
    from morphomesh._mesh import edge_table
    from morphomesh.report._labels import ranks_of_triangles as _ranks_of_triangles
    from morphomesh.report._pixels import sweep_pixel_ranks as _sweep_pixel_ranks
    from morphomesh.report._topology import triangle_components as _triangle_components

    img = morphomesh.load_sample(sample)[:180, :200]
    mesh = (mesh_labels if img.dtype != bool else morphomesh.mesh_image)(img, report=False).mesh
    order = label_order(img)
    rank_of_tri, _ = _ranks_of_triangles(mesh, order.values)
    table = edge_table(mesh.triangles, mesh.n_points)
    comp, _ = _triangle_components(mesh, table)
    fast = _sweep_pixel_ranks(mesh, rank_of_tri, comp, table, order.ranks)
    with _kernels.use_kernels(False):
        slow = _sweep_pixel_ranks(mesh, rank_of_tri, comp, table, order.ranks)
    for f, s in zip(fast, slow, strict=True):
        assert f.dtype == s.dtype
        np.testing.assert_array_equal(f, s)
    assert fast[0].mean() > 0.99 and (fast[1] >= 0).mean() > 0.99


def test_quality_and_edge_table_kernels_match_numpy():
    """The report's per-triangle quality and its edge table: kernels and numpy, bit for bit,
    on a mesh and on a broken one (a triangle twice, one flipped: edges used three times)."""
    import dataclasses

    from morphomesh._mesh import edge_table
    from morphomesh.report._quality import measure_quality as _quality

    mask = morphomesh.synthetic_micrograph((200, 200), n_particles=40, seed=4)
    mesh = morphomesh.mesh_image(mask, report=False).mesh
    tris = mesh.triangles
    broken = dataclasses.replace(
        mesh, triangles=np.concatenate([tris, tris[:5], tris[5:9, ::-1]]),
        phase=np.concatenate([mesh.phase, mesh.phase[:9]]),
    )  # fmt: skip
    for m in (mesh, broken):
        fast_q = _quality(m, 28.0)
        fast_e = edge_table(m.triangles, m.n_points, directions=True)
        fast_e3 = edge_table(m.triangles, m.n_points)
        with _kernels.use_kernels(False):
            slow_q = _quality(m, 28.0)
            slow_e = edge_table(m.triangles, m.n_points, directions=True)
        assert fast_q[:2] == slow_q[:2]
        for f, s in zip(fast_q[2:] + fast_e, slow_q[2:] + slow_e, strict=True):
            assert f.dtype == s.dtype
            np.testing.assert_array_equal(f, s)
        for f, s in zip(fast_e3, slow_e[:3], strict=True):
            np.testing.assert_array_equal(f, s)
    assert slow_e[2].max() >= 3


def test_components_kernel_numbers_as_scipy():
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from morphomesh.report._topology import triangle_components as _triangle_components

    rng = np.random.default_rng(7)
    K = _kernels.kernels()
    for n, m in ((1, 0), (10, 3), (500, 300), (5000, 4000), (5000, 9000)):
        u, v = rng.integers(0, n, m), rng.integers(0, n, m)
        want_n, want = connected_components(coo_matrix((np.ones(m), (u, v)), shape=(n, n)), False)
        got = np.empty(n, np.int32)
        assert K["components"](n, u, v, got) == want_n
        np.testing.assert_array_equal(got, want)
    mask = morphomesh.synthetic_micrograph((200, 200), n_particles=40, seed=4)
    mesh = morphomesh.mesh_image(mask, report=False).mesh
    fast = _triangle_components(mesh)
    with _kernels.use_kernels(False):
        slow = _triangle_components(mesh)
    np.testing.assert_array_equal(fast[0], slow[0])
    assert fast[1] == slow[1] > 2 and fast[0].dtype == slow[0].dtype


@pytest.mark.parametrize("labelled", [False, True], ids=["region", "labels"])
def test_walk_kernels_match_numpy(labelled):
    """The hit-and-run steps compiled around numpy's draws: the same points, bit for bit."""
    from morphomesh._points import hit_and_run

    _kernels.kernels()
    lab = _three_labels()
    region = lab > 0
    kw = dict(spacing=5.0, seed=3, margin=2.5, walkers=512)
    if labelled:
        kw.update(labels=lab)
    fast = hit_and_run(region, **kw)
    with _kernels.use_kernels(False):
        slow = hit_and_run(region, **kw)
    np.testing.assert_array_equal(fast[0], slow[0])
    np.testing.assert_array_equal(fast[1], slow[1])
    assert len(fast[0]) > 100 and fast[2] == slow[2]


@pytest.mark.parametrize("connectivity", [1, 2])
def test_image_components_kernel_matches_numpy(connectivity):
    """The image's components under the saddle rule: the union-find kernel numbers them as
    the numpy code's labellings and merge do (binary masks and label images)."""
    from morphomesh.report._topology import image_components as _image_components

    rng = np.random.default_rng(connectivity)
    _kernels.kernels()
    images = [rng.random((50, 60)) < p for p in (0.3, 0.5, 0.7)]
    images += [rng.integers(0, k, (40, 45)) for k in (1, 3, 6)]
    images += [morphomesh.article_shape(), _three_labels()]
    for img in images:
        R = morphomesh._graph.label_order(img).ranks
        fast = _image_components(R, connectivity)
        with _kernels.use_kernels(False):
            slow = _image_components(R, connectivity)
        assert fast[1] == slow[1] and fast[0].dtype == slow[0].dtype
        np.testing.assert_array_equal(fast[0], slow[0])


def test_load_kernels_in_the_background_serves_small_images():
    """A long-lived process loads the kernels beside its work (napari's Mesh segmentation does
    on opening): afterwards the default rule gives them to a small image too, and the mesh is
    the numpy code's, bit for bit."""
    import subprocess
    import sys

    pytest.importorskip("numba")
    code = (
        "import numpy as np, morphomesh\n"
        "from morphomesh import _kernels\n"
        "img = morphomesh.load_sample('article')\n"
        "assert _kernels.kernels(work=10) is None  # small work: not loaded by itself\n"
        "with morphomesh.use_kernels(False):\n"
        "    ref = morphomesh.mesh_image(img, report=False).mesh\n"
        "t = morphomesh.load_kernels(background=True)\n"
        "t.join()\n"
        "assert _kernels.kernels(work=10) is not None\n"
        "m = morphomesh.mesh_image(img, report=False).mesh\n"
        "assert np.array_equal(m.points, ref.points)\n"
        "assert np.array_equal(m.triangles, ref.triangles)\n"
        "assert morphomesh.load_kernels(background=True) is None  # loaded: nothing to do\n"
        "print('ok')\n"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "MORPHOMESH_NO_NUMBA"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600, env=env)  # fmt: skip
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]
