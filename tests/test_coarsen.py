"""Coarsening: fewer vertices at the same quality bound, the boundary untouched."""

import numpy as np
import pytest
from skimage import data
from skimage.filters import threshold_otsu

import morphomesh
from morphomesh import _kernels
from morphomesh._coarsen import _best_triangulations, coarsen


def _images():
    coins = data.coins()
    yield "horse", ~data.horse().astype(bool), False
    yield "coins", coins > threshold_otsu(coins), False
    yield "micrograph", morphomesh.synthetic_micrograph((320, 320), n_particles=60, seed=1), False
    yield "grains", morphomesh.load_sample("grains"), True


def _edge_set(mesh):
    """Every edge of the mesh as a pair of coordinate pairs (independent of the numbering)."""
    T = mesh.triangles
    E = np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
    P = mesh.points
    return {tuple(np.r_[P[a], P[b]]) for a, b in np.unique(E, axis=0)}


def _lengths(mesh):
    T = mesh.triangles
    E = np.unique(np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), 1), axis=0)
    return E, np.linalg.norm(mesh.points[E[:, 0]] - mesh.points[E[:, 1]], axis=1)


def _same_boundary(fine, coarse):
    """Every constrained edge of `fine` lies on one of `coarse` of the same kind and phases,
    and the lengths add up per kind and phases: the two are the same set of points. A coarse
    edge's ends are vertices of the fine mesh."""

    def rows(m):
        """Kind and phases on each side, the edge oriented from its lexicographically first
        end (pieces of one segment then have the same orientation)."""
        p, q = m.points[m.edges[:, 0]], m.points[m.edges[:, 1]]
        flip = (p[:, 0] > q[:, 0]) | ((p[:, 0] == q[:, 0]) & (p[:, 1] > q[:, 1]))
        ph = np.where(flip[:, None], m.edge_phase[:, ::-1], m.edge_phase)
        return np.c_[m.edge_kind, ph]

    pa, pb = fine.points[fine.edges[:, 0]], fine.points[fine.edges[:, 1]]
    qa, qb = coarse.points[coarse.edges[:, 0]], coarse.points[coarse.edges[:, 1]]
    fine_pts = {tuple(x) for x in fine.points}
    assert all(tuple(x) in fine_pts for x in coarse.points[coarse.edges.ravel()])
    d = qb - qa
    L2 = np.maximum((d * d).sum(1), 1e-300)
    for i in range(0, len(pa), 512):  # fine edges in chunks, against every coarse edge
        far = np.zeros((len(pa[i : i + 512]), len(qa)))
        for p in (pa[i : i + 512], pb[i : i + 512]):
            w = p[:, None, :] - qa[None]
            t = np.clip((w * d[None]).sum(2) / L2[None], 0.0, 1.0)
            far = np.maximum(far, np.linalg.norm(w - t[..., None] * d[None], axis=2))
        same = (rows(fine)[i : i + 512, None, :] == rows(coarse)[None]).all(2)
        assert np.all(np.where(same, far, np.inf).min(1) <= 1e-9)
    for key in np.unique(rows(fine), axis=0):
        lf = np.linalg.norm(pb - pa, axis=1)[(rows(fine) == key).all(1)].sum()
        lc = np.linalg.norm(qb - qa, axis=1)[(rows(coarse) == key).all(1)].sum()
        assert np.isclose(lf, lc, rtol=1e-12), (key, lf, lc)


@pytest.mark.parametrize("name,img,labelled", list(_images()), ids=[n for n, *_ in _images()])
def test_coarsening_keeps_the_boundary_and_the_bound(name, img, labelled):
    fn = morphomesh.mesh_labels if labelled else morphomesh.mesh_image
    fine = fn(img, seed=0)
    coarse = fn(img, seed=0, coarsen=True)
    a, b = fine.mesh, coarse.mesh
    # fewer triangles: at least 4 % (measured 6-10 % on these)
    assert b.n_triangles <= 0.96 * a.n_triangles, (a.n_triangles, b.n_triangles)
    assert b.info["coarsened_vertices"] == a.n_points - b.n_points > 0
    # the boundary is the same set of points, with the same kinds and phases on each side:
    # pieces of an interface segment may have merged, nothing else changed
    _same_boundary(a, b)
    assert len(b.edges) < len(a.edges)  # some pieces merged (measured 3-13 % of the edges)
    # the quality bound holds: no triangle under min(28°, the finer mesh's smallest angle)
    bound = min(28.0, a.angles().min())
    assert b.angles().min() >= bound - 1e-9
    # no edge longer than 2θ or than the finer mesh's longest (smoothing moves vertices after
    # the cap was checked, so allow it 2 %)
    cap = max(_lengths(a)[1].max(), 2 * coarse.params.interior_spacing)
    assert _lengths(b)[1].max() <= 1.02 * cap
    # every fidelity figure the same, every check passing
    ra, rb = fine.report, coarse.report
    assert rb.ok, rb.summary()
    assert rb.hausdorff_interpixel == ra.hausdorff_interpixel
    assert rb.hausdorff_contour == ra.hausdorff_contour
    assert rb.topology == ra.topology
    assert rb.pixel_disagreement == 0.0
    assert np.isclose(b.areas().sum(), img.size)


def test_thin_zones_keep_their_denser_cap():
    """Beside interior points in thin zones no new edge is longer than 2θ/f: the same points
    flagged thin keep every vertex that the cap of 2θ lets go."""
    from dataclasses import replace

    from morphomesh import triangulate_pslg

    mask = np.zeros((120, 160), bool)
    mask[20:100, 30:130] = True
    res = morphomesh.mesh_image(mask, seed=0, report=False, until="interior points")
    kw = dict(min_angle=28, smoothing=3, coarsen_edge=24.0, thin_factor=3.0)
    plain = triangulate_pslg(res.pslg, res.interior, **kw)
    flagged = replace(res.interior, thin=np.ones(len(res.interior), bool))
    thin = triangulate_pslg(res.pslg, flagged, **kw)
    fine = triangulate_pslg(res.pslg, res.interior, min_angle=28, smoothing=3)
    # 2θ/f = 8 px here: no vertex of this open square can go (its neighbours are 12 px apart)
    assert fine.n_triangles == thin.n_triangles > plain.n_triangles


def test_a_regular_star_goes_and_a_fine_bound_keeps_it():
    """A vertex in the middle of a regular hexagon: its hexagon triangulated without it has
    30° as its smallest angle, so it goes under a bound of 28° and stays under 31°."""
    ang = np.arange(6) * np.pi / 3
    pts = np.r_[[[0.0, 0.0]], np.c_[np.cos(ang), np.sin(ang)]] * 5 + 10
    tri = np.array([[0, 1 + k, 1 + (k + 1) % 6] for k in range(6)])
    segs = np.array([[1 + k, 1 + (k + 1) % 6] for k in range(6)])
    locked = np.zeros(7, bool)
    p, t, s, alive, _ = coarsen(pts, tri, segs, locked, 28.0)
    assert not alive[0] and alive[1:].all() and len(t) == 4
    from morphomesh._coarsen import _max_cos3

    worst = max(_max_cos3(*p[a], *p[b], *p[c]) for a, b, c in t)
    assert np.isclose(np.degrees(np.arccos(worst)), 30.0)
    _, t, _, alive, _ = coarsen(pts, tri, segs, locked, 31.0)
    assert alive.all() and len(t) == 6
    # a short cap on new edges keeps it too: every triangulation draws a diagonal of 5√3
    _, _, _, alive, _ = coarsen(pts, tri, segs, locked, 28.0, max_edge=np.full(7, 8.0))
    assert alive.all()
    _, _, _, alive, _ = coarsen(pts, tri, segs, locked, 28.0, max_edge=np.full(7, 8.7))
    assert not alive[0]


def test_the_programme_finds_the_best_triangulation():
    """On random convex polygons the programme's smallest angle is the best of every
    triangulation (checked by enumerating them all)."""
    from morphomesh._coarsen import _max_cos3

    def all_triangulations(i, j):
        if j - i < 2:
            yield []
            return
        for m in range(i + 1, j):
            for left in all_triangulations(i, m):
                for right in all_triangulations(m, j):
                    yield left + right + [(i, m, j)]

    rng = np.random.default_rng(0)
    for k in (4, 5, 6, 7):
        ang = np.sort(rng.uniform(0, 2 * np.pi, k))
        P = np.c_[np.cos(ang), np.sin(ang)] * rng.uniform(0.5, 1.5, (k, 1))
        poly = np.arange(k)[None]
        best, tris = _best_triangulations(P, poly, np.array([np.inf]), np.inf)
        worst = [
            max(_max_cos3(*P[a], *P[b], *P[c]) for a, b, c in t)
            for t in all_triangulations(0, k - 1)
        ]
        assert np.isclose(best[0], min(worst)), k
        assert best[0] < 1  # sorted by angle around the origin: a simple polygon
        got = max(_max_cos3(*P[a], *P[b], *P[c]) for a, b, c in tris[0])
        assert np.isclose(got, best[0])


def test_coarsening_kernel_matches_numpy():
    pytest.importorskip("numba")
    assert _kernels.kernels() is not None
    mask = morphomesh.synthetic_micrograph((256, 256), n_particles=50, seed=3)
    res = morphomesh.mesh_image(mask, report=False)
    m = res.mesh
    locked = np.zeros(m.n_points, bool)
    locked[: len(res.pslg.vertices)] = True
    # the pieces of each interface or border segment (found by their PSLG segment) may merge
    marks = _pslg_segment_of(res.pslg, m)
    kw = dict(max_edge=np.full(m.n_points, 24.0), seg_marks=marks)
    fast = coarsen(m.points, m.triangles, m.edges, locked, 28.0, **kw)
    with _kernels.use_kernels(False):
        slow = coarsen(m.points, m.triangles, m.edges, locked, 28.0, **kw)
    assert (~fast[3]).sum() > 50
    assert len(fast[2]) < len(m.edges)  # some pieces merged
    for x, y in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(x, y)


def _pslg_segment_of(pslg, mesh):
    """For each constrained edge of the mesh, the PSLG segment it lies on (-1: none)."""
    a, b = pslg.vertices[pslg.segments[:, 0]], pslg.vertices[pslg.segments[:, 1]]
    mid = mesh.points[mesh.edges].mean(1)
    d = b - a
    w = mid[:, None, :] - a[None]
    t = np.clip((w * d[None]).sum(2) / np.maximum((d * d).sum(1), 1e-300)[None], 0, 1)
    far = np.linalg.norm(w - t[..., None] * d[None], axis=2)
    return np.where(far.min(1) < 1e-9, far.argmin(1), -1)


def test_a_vertex_inside_a_segment_goes_and_its_pieces_merge():
    """The middle vertex of a straight segment between two regular half-hexagons: without it
    each side is a trapezoid whose best triangulation has 30° angles, so under 28° it goes and
    the segment's two pieces become one; unmarked, or under 31°, it stays."""
    _load_the_kernels()  # so that the first call below runs the kernel, the last numpy
    ang = np.arange(7) * np.pi / 6 * 2 / 2  # 0, 30, ..., 180 degrees: the top half
    top = np.c_[np.cos(ang[::2]), np.sin(ang[::2])]  # 0, 60, 120, 180
    pts = np.r_[[[0.0, 0.0]], top, -top[1:3]] * 5 + 10  # centre, the upper and lower halves
    # ring around the centre (1..6), counter-clockwise: 0°, 60°, 120°, 180°, 240°, 300°
    ring = [1, 2, 3, 4, 5, 6]
    tri = np.array([[0, ring[k], ring[(k + 1) % 6]] for k in range(6)])
    segs = np.r_[[[1, 0], [0, 4]], [[ring[k], ring[(k + 1) % 6]] for k in range(6)]]
    locked = np.zeros(7, bool)
    marks = np.r_[[7, 7], -np.ones(6, np.int64)]
    p, t, s, alive, rows = coarsen(pts, tri, segs, locked, 28.0, seg_marks=marks)
    assert not alive[0] and alive[1:].all() and len(t) == 4
    # the merged edge joins the two ends along the segment and comes from one of its pieces
    merged = [tuple(sorted(e)) for e in s[np.isin(rows, [0, 1])]]
    assert merged == [tuple(sorted((0, 3)))]  # vertices 1 and 4, renumbered 0 and 3
    assert sorted(rows) == [0, 2, 3, 4, 5, 6, 7]
    # both sides keep the segment as an edge: no new triangle crosses it
    from morphomesh._coarsen import _max_cos3

    worst = max(_max_cos3(*p[a], *p[b], *p[c]) for a, b, c in t)
    assert np.isclose(np.degrees(np.arccos(worst)), 30.0)
    assert all({0, 3} <= set(x) for x in t if len({0, 3} & set(x)) == 2)
    for kw in (dict(seg_marks=None), dict(seg_marks=np.r_[[7, 8], -np.ones(6, np.int64)])):
        assert coarsen(pts, tri, segs, locked, 28.0, **kw)[3].all()  # not one segment
    assert coarsen(pts, tri, segs, locked, 31.0, seg_marks=marks)[3].all()
    with _kernels.use_kernels(False):
        slow = coarsen(pts, tri, segs, locked, 28.0, seg_marks=marks)
    for x, y in zip((p, t, s, alive, rows), slow, strict=True):
        np.testing.assert_array_equal(x, y)


def test_the_default_keeps_every_interior_point():
    mask = morphomesh.load_sample("article")
    res = morphomesh.mesh_image(mask, seed=0, smoothing=0, report=False)
    n = len(res.pslg.vertices)
    np.testing.assert_array_equal(res.mesh.points[n : n + len(res.interior)], res.interior.points)
    with pytest.raises(TypeError, match="coarsen must be True or False"):
        morphomesh.MeshParams(coarsen=1)


def test_cdt_meshes_get_the_passes_they_need():
    """CDT's refinement leaves more to remove: passes go on while one removes 3 % of the
    triangles, so coarsened CDT comes within 10 % of Triangle's default count on the article's
    sample (measured 1.06; three passes alone give 1.18), at the same bound and boundary."""
    pytest.importorskip("pythoncdt")
    from morphomesh import triangulate_pslg

    mask = morphomesh.load_sample("article")
    default = morphomesh.mesh_image(mask, seed=0, report=False)
    coarse = morphomesh.mesh_image(mask, seed=0, triangulator="cdt", coarsen=True)
    raw = triangulate_pslg(
        coarse.pslg, coarse.interior, min_angle=28, smoothing=3, triangulator="cdt"
    )  # CDT's refinement alone
    assert coarse.mesh.n_triangles <= 1.1 * default.mesh.n_triangles
    assert coarse.report.ok, coarse.report.summary()
    assert coarse.mesh.angles().min() >= min(28.0, raw.angles().min()) - 1e-9
    _same_boundary(raw, coarse.mesh)


def test_cdt_takes_back_the_steiner_points_the_bound_does_not_need():
    """With CDT (and coarsen=False) the refiner's Steiner points that the bound does not need
    go, and only those: every interior point stays a vertex, where the process put it, and the
    count comes within 15 % of Triangle's (measured 1.08; CDT's refinement alone gives 1.56)."""
    pytest.importorskip("pythoncdt")
    from morphomesh import triangulate_pslg

    mask = morphomesh.load_sample("article")
    tri = morphomesh.mesh_image(mask, seed=0, report=False)
    cdt = morphomesh.mesh_image(mask, seed=0, triangulator="cdt", report=False)
    assert cdt.mesh.n_triangles <= 1.15 * tri.mesh.n_triangles
    raw = triangulate_pslg(cdt.pslg, cdt.interior, min_angle=28, smoothing=3, triangulator="cdt")
    assert raw.n_triangles >= 1.3 * tri.mesh.n_triangles
    # unsmoothed, the interior points are exactly where the process put them
    res = morphomesh.mesh_image(mask, seed=0, smoothing=0, triangulator="cdt")
    m = res.mesh
    assert m.info["coarsened_vertices"] > 0
    n = len(res.pslg.vertices)
    np.testing.assert_array_equal(m.points[:n], res.pslg.vertices)
    np.testing.assert_array_equal(m.points[n : n + len(res.interior)], res.interior.points)
    assert res.report.ok, res.report.summary()
    assert m.angles().min() >= min(28.0, raw.angles().min()) - 1e-9


def test_a_vertex_on_the_border_goes_and_its_pieces_merge():
    """The middle of a straight border piece, its star a regular half-hexagon (an open ring):
    the trapezoid left without it has 30° as its best smallest angle, so it goes under 28°
    (the border's two pieces merging) and stays under 31°."""
    _load_the_kernels()  # so that the runs outside use_kernels(False) run the kernel
    ang = np.radians([0, 60, 120, 180])
    pts = np.r_[[[10.0, 10.0]], np.c_[10 + 5 * np.sin(ang), 10 + 5 * np.cos(ang)]]
    from morphomesh._coarsen import _max_cos3

    tri = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4]])
    flip = np.array([_max_cos3(*pts[a], *pts[b], *pts[c]) == 2 for a, b, c in tri])
    tri[flip] = tri[flip][:, ::-1]  # counter-clockwise, as the mesh's are
    segs = np.array([[4, 0], [0, 1], [1, 2], [2, 3], [3, 4]])
    marks = np.array([5, 5, -1, -1, -1])
    locked = np.zeros(5, bool)
    for numpy_only in (False, True):
        ctx = _kernels.use_kernels(False) if numpy_only else _nothing()
        with ctx:
            p, t, s, alive, rows = coarsen(pts, tri, segs, locked, 28.0, seg_marks=marks)
            assert not alive[0] and alive[1:].all() and len(t) == 2
            assert sorted(map(tuple, np.sort(s, 1))) == [(0, 1), (0, 3), (1, 2), (2, 3)]
            assert coarsen(pts, tri, segs, locked, 31.0, seg_marks=marks)[3].all()
            assert coarsen(pts, tri, segs, locked, 28.0)[3].all()  # unmarked: not one segment
    worst = max(_max_cos3(*p[a], *p[b], *p[c]) for a, b, c in t)
    assert np.isclose(np.degrees(np.arccos(worst)), 30.0)


def _nothing():
    import contextlib

    return contextlib.nullcontext()


def _load_the_kernels():
    """Load the compiled kernels if numba is there (small meshes use them only once loaded)."""
    import importlib.util
    import os

    if importlib.util.find_spec("numba") and not os.environ.get("MORPHOMESH_NO_NUMBA"):
        assert _kernels.kernels() is not None


def test_a_corner_marked_as_one_segment_stays():
    """A corner whose two border pieces a caller marks as one segment has an open star of one
    triangle: nothing to triangulate again, so it stays, in the kernel as in numpy."""
    _load_the_kernels()
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    segs = np.array([[0, 1], [1, 2], [2, 3], [3, 0]])
    locked = np.array([True, False, True, True])
    marks = np.array([5, 5, -1, -1])
    assert coarsen(pts, tri, segs, locked, 28.0, seg_marks=marks)[3].all()
    with _kernels.use_kernels(False):
        assert coarsen(pts, tri, segs, locked, 28.0, seg_marks=marks)[3].all()


def test_max_edge_grades_the_coarsening_past_two_theta():
    """max_edge: the longest new edge in units of θ (2 by default, inf for no cap). Larger caps
    give edges past 2θ, the bound and the boundary the same; the default is the mesh of
    before; without coarsen it changes nothing (Triangle)."""
    img = data.binary_blobs(256, rng=1)
    base = morphomesh.mesh_image(img, coarsen=True, seed=0)
    assert morphomesh.mesh_image(img, coarsen=True, max_edge=2.0, seed=0).mesh.n_triangles == (
        base.mesh.n_triangles
    )
    theta = base.params.interior_spacing
    counts = []
    for cap in (2.0, 4.0, float("inf")):
        r = morphomesh.mesh_image(img, coarsen=True, max_edge=cap, seed=0)
        assert r.report.ok
        assert r.mesh.angles().min() >= 28.0 - 1e-6

        # the boundary: the same union of constrained edges (collinear pieces may merge)
        def length(m):
            return np.linalg.norm(np.diff(m.points[m.edges], axis=1), axis=2).sum()

        assert np.isclose(length(r.mesh), length(base.mesh), rtol=1e-12)
        e = r.mesh.points[r.mesh.triangles]
        longest = np.linalg.norm(e - np.roll(e, 1, axis=1), axis=2).max()
        counts.append((r.mesh.n_triangles, longest))
    # the angle bound, not the cap, is what stops coarsening here: about the same count (the
    # greedy rounds are not monotone in the cap), with edges past the default cap
    assert all(abs(n / counts[0][0] - 1) < 0.01 for n, _ in counts)
    assert counts[2][1] > 2 * theta  # past the default cap
    plain = morphomesh.mesh_image(img, seed=0).mesh
    same = morphomesh.mesh_image(img, max_edge=8.0, seed=0).mesh
    assert np.array_equal(plain.triangles, same.triangles)
    for bad, exc in ((0.0, ValueError), (-1.0, ValueError), ("2", TypeError), (True, TypeError)):
        with pytest.raises(exc, match="max_edge"):
            morphomesh.MeshParams(max_edge=bad)
