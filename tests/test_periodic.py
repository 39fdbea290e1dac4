"""Periodic meshes: the image as one tile of a periodic medium (`periodic=True`)."""

from dataclasses import replace

import numpy as np
import pytest

import morphomesh
from morphomesh import periodic_pairs_of

YY, XX = np.mgrid[:60, :80]


def _disc(r0, c0, rad):
    """A disc on the torus of the 60x80 tile (centre anywhere, wrapped)."""
    dy = np.minimum(np.abs(YY - r0), 60 - np.abs(YY - r0))
    dx = np.minimum(np.abs(XX - c0), 80 - np.abs(XX - c0))
    return dy**2 + dx**2 < rad**2


def _check_periodic(mesh):
    """Every side vertex has its partner at the same row (column) on the opposite side, exactly,
    and the pairs are those found from the coordinates."""
    H, W = mesh.shape
    P = mesh.periodic_pairs
    assert P is not None and P.shape[1] == 2 and len(P) >= 4
    pts = mesh.points
    a, b = pts[P[:, 0]], pts[P[:, 1]]
    lr = (a[:, 1] == -0.5) & (b[:, 1] == W - 0.5)  # left-right pairs come first
    n_lr = int(lr.sum())
    assert lr[:n_lr].all() and not lr[n_lr:].any()
    assert np.all(a[~lr, 0] == H - 0.5) and np.all(b[~lr, 0] == -0.5)
    off = np.where(lr[:, None], b - a - [0, W], b - a + [H, 0])
    assert np.abs(off).max() <= 1e-12 * max(H, W)
    np.testing.assert_array_equal(P, periodic_pairs_of(mesh, tol=0.0))
    # every side vertex is in a pair
    on_side = (pts[:, 1] == -0.5) | (pts[:, 1] == W - 0.5) | (pts[:, 0] == -0.5)
    on_side |= pts[:, 0] == H - 0.5
    assert set(np.flatnonzero(on_side)) == set(P.ravel().tolist())


def _side_edges_match(mesh):
    """The side edges of opposite sides correspond one to one (same end rows / columns)."""
    H, W = mesh.shape
    e = mesh.border_edges()
    p = mesh.points[e]
    for axis, lo, hi in ((1, -0.5, W - 0.5), (0, -0.5, H - 0.5)):
        other = 1 - axis
        on_lo = np.all(p[:, :, axis] == lo, 1)
        on_hi = np.all(p[:, :, axis] == hi, 1)
        s_lo = {tuple(sorted(x)) for x in p[on_lo][:, :, other].tolist()}
        s_hi = {tuple(sorted(x)) for x in p[on_hi][:, :, other].tolist()}
        assert s_lo == s_hi and len(s_lo) == on_lo.sum() == on_hi.sum()


CASES = {
    "disc cut by the right side": (_disc(30, 78, 15), {1: (1, 1), 0: (1, -1)}),
    "disc cut by a corner": (_disc(0, 0, 15), {1: (1, 1), 0: (1, -1)}),
    "stripe across the sides": ((XX >= 20) & (XX < 40), {1: (1, 0), 0: (1, 0)}),
    "1-px line across a side": (YY == 30, {1: (1, 0), 0: (1, 0)}),
    "1-px diagonal segment": (XX == YY, {1: (1, 1), 0: (1, -1)}),
    # on a square tile the diagonal closes through the corner: a loop around the torus
    "1-px diagonal loop": (XX[:, :60] == YY[:, :60], {1: (1, 0), 0: (1, 0)}),
    "two discs joined across the seam": (_disc(30, 2, 6) | _disc(30, 74, 6), {1: (1, 1)}),
}


@pytest.mark.parametrize("name", list(CASES))
def test_periodic_mesh_of_objects_cut_by_the_sides(name):
    mask, topo = CASES[name]
    res = morphomesh.mesh_image(mask, periodic=True, seed=0)
    mesh = res.mesh
    _check_periodic(mesh)
    _side_edges_match(mesh)
    rep = res.report
    assert rep.ok, (name, [k for k, v in rep.checks.items() if not v])
    assert rep.checks["periodic_sides_match"] and rep.periodic["match"]
    assert rep.topology["on"] == "torus"
    for label, (comp, euler) in topo.items():
        assert rep.topology["image"][label] == {"components": comp, "euler": euler}
        assert rep.topology["mesh"][label] == {"components": comp, "euler": euler}
    assert rep.hausdorff_interpixel <= 1.0 and rep.hausdorff_contour < 1.0
    assert rep.pixels_in_other_label == 0


def test_torus_topology_is_not_the_tile_topology():
    """A disc cut by a corner is four pieces in the tile and one particle on the torus; the
    mesh says one, and its triangles of X form one component across the sides."""
    mask = _disc(0, 0, 15)
    assert morphomesh.topology(mask)[1]["components"] == 4
    res = morphomesh.mesh_image(mask, periodic=True, seed=0)
    assert res.report.topology["mesh"][1]["components"] == 1
    plain = morphomesh.mesh_image(mask, seed=0)
    assert plain.report.topology["mesh"][1]["components"] == 4
    assert plain.mesh.periodic_pairs is None and plain.report.periodic is None


@pytest.mark.parametrize("seed", range(3))
def test_periodic_noise_images(seed):
    rng = np.random.default_rng(seed)
    mask = rng.random((40, 50)) < 0.5
    res = morphomesh.mesh_image(mask, periodic=True, seed=seed)
    _check_periodic(res.mesh)
    assert res.report.ok, [k for k, v in res.report.checks.items() if not v]
    lab = rng.integers(0, 4, (30, 40)) * 3 + 1
    res = morphomesh.mesh_labels(lab, periodic=True, seed=seed)
    _check_periodic(res.mesh)
    _side_edges_match(res.mesh)
    assert res.report.ok, [k for k, v in res.report.checks.items() if not v]
    assert set(np.unique(res.mesh.phase)) == set(np.unique(lab))


def test_periodic_grain_map_with_junctions_on_the_sides():
    """A periodic Voronoi grain map: junctions of three grains lie on and near the sides."""
    rng = np.random.default_rng(5)
    H, W = 64, 72
    seeds = rng.random((14, 2)) * [H, W]
    yy, xx = np.mgrid[:H, :W]
    d = np.full((H, W), np.inf)
    lab = np.zeros((H, W), int)
    for k, (r, c) in enumerate(seeds):
        dy = np.minimum(np.abs(yy - r), H - np.abs(yy - r))
        dx = np.minimum(np.abs(xx - c), W - np.abs(xx - c))
        dk = dy**2 + dx**2
        lab = np.where(dk < d, k + 1, lab)
        d = np.minimum(d, dk)
    res = morphomesh.mesh_labels(lab, periodic=True, seed=1)
    _check_periodic(res.mesh)
    rep = res.report
    assert rep.ok, [k for k, v in rep.checks.items() if not v]
    # every grain is one component on the torus, like in the image
    assert all(v["components"] == 1 for v in rep.topology["mesh"].values())
    assert rep.junctions["on"] == "torus" and rep.junctions["image"] > 0


def test_periodic_is_deterministic_and_near_the_plain_count():
    from skimage.filters import gaussian

    g = gaussian(np.random.default_rng(2).random((256, 256)), sigma=5, mode="wrap")
    mask = g > np.quantile(g, 0.6)
    a = morphomesh.mesh_image(mask, periodic=True, seed=3)
    b = morphomesh.mesh_image(mask, periodic=True, seed=3)
    np.testing.assert_array_equal(a.mesh.points, b.mesh.points)
    np.testing.assert_array_equal(a.mesh.triangles, b.mesh.triangles)
    np.testing.assert_array_equal(a.mesh.periodic_pairs, b.mesh.periodic_pairs)
    assert a.report.ok
    plain = morphomesh.mesh_image(mask, seed=3, report=False)
    ratio = a.mesh.n_triangles / plain.mesh.n_triangles
    assert ratio <= 1.1, ratio


def test_periodic_with_cdt():
    pytest.importorskip("pythoncdt")
    res = morphomesh.mesh_image(_disc(0, 0, 15), periodic=True, triangulator="cdt", seed=0)
    _check_periodic(res.mesh)
    assert res.report.ok


def test_periodic_coarsening_keeps_the_sides_and_runs_once():
    """Coarsening a periodic mesh removes no side vertex, so the side rounds run without it
    and the last triangulation alone is coarsened: the same mesh as coarsening every round,
    fewer triangles than without, sides still matching."""
    from morphomesh import _periodic
    from morphomesh._stages import coarsening as _coarsening
    from morphomesh._triangulate import triangulate_pslg

    mask = _disc(0, 0, 15)  # a disc at a corner: cut by two sides
    plain = morphomesh.mesh_image(mask, periodic=True, seed=0, report=False)
    res = morphomesh.mesh_image(mask, periodic=True, coarsen=True, seed=0)
    _check_periodic(res.mesh)
    assert res.report.ok, res.report.summary()
    assert res.mesh.n_triangles < plain.mesh.n_triangles
    assert res.mesh.info["periodic_side_rounds"] >= 1  # the side rounds did run
    # the same tile through triangulate_periodic: coarsened on the last call only, and the
    # same mesh as coarsening every round (the side points do not depend on it)
    p = res.params
    kw = dict(min_angle=p.min_angle, smoothing=p.smoothing, default_phase=0, **_coarsening(p))
    calls = []

    def once(pslg, interior, **k):
        calls.append(k.get("coarsen_edge"))
        return triangulate_pslg(pslg, interior, **k)

    def every_round(pslg, interior, **k):
        return triangulate_pslg(pslg, interior, **{**kw, **k})

    for fn in (once, every_round):
        mesh = _periodic.triangulate_periodic(res.pslg, res.interior, fn, **kw)
        np.testing.assert_array_equal(mesh.points, res.mesh.points)
        np.testing.assert_array_equal(mesh.triangles, res.mesh.triangles)
    assert len(calls) >= 2 and calls[-1] is not None and set(calls[:-1]) == {None}
    with pytest.raises(ValueError, match="coarsen_border"):
        _periodic.triangulate_periodic(
            res.pslg, res.interior, once, **{**kw, "coarsen_border": True}
        )


def test_periodic_stages_keep_the_tile_shape():
    mask = _disc(30, 78, 15)
    res = morphomesh.mesh_image(mask, periodic=True, until="interior points")
    assert res.mesh is None
    assert res.contour.shape == res.thin.region.shape == res.skeleton.shape == mask.shape
    assert res.pslg.shape == mask.shape
    v = res.pslg.vertices
    assert v[:, 0].min() >= -0.5 and v[:, 0].max() <= 59.5
    assert v[:, 1].min() >= -0.5 and v[:, 1].max() <= 79.5
    assert res.pslg.stats["periodic_margin"] > 0


def test_report_fails_a_mesh_whose_sides_do_not_match():
    mask = _disc(30, 78, 15)
    plain = morphomesh.mesh_image(mask, seed=0).mesh
    fake = replace(plain, periodic_pairs=np.zeros((0, 2), np.int64))
    rep = morphomesh.fidelity_report(fake, mask)
    assert not rep.ok and not rep.checks["periodic_sides_match"]
    assert rep.periodic["unmatched_vertices"] > 0
    # a periodic mesh with one right-side vertex moved along its side
    mesh = morphomesh.mesh_image(mask, periodic=True, seed=0).mesh
    pts = mesh.points.copy()
    k = mesh.periodic_pairs[3, 1]
    pts[k, 0] += 0.01
    rep = morphomesh.fidelity_report(replace(mesh, points=pts), mask)
    assert not rep.checks["periodic_sides_match"]


def test_report_fails_a_phase_change_across_the_side():
    """Flipping the triangles of X along the right side breaks the torus topology or the
    interfaces, although the tile alone may still look right."""
    mask = _disc(30, 78, 15)
    mesh = morphomesh.mesh_image(mask, periodic=True, seed=0).mesh
    W = mesh.shape[1]
    touch = (mesh.points[mesh.triangles][:, :, 1] == W - 0.5).any(1) & (mesh.phase == 1)
    phase = mesh.phase.copy()
    phase[touch] = 0
    rep = morphomesh.fidelity_report(replace(mesh, phase=phase), mask)
    assert not rep.ok
    assert not rep.checks["topology_kept"] or not rep.checks["hausdorff_interpixel_at_most_1px"]


def test_periodic_parameter_is_checked():
    with pytest.raises(TypeError, match="periodic"):
        morphomesh.mesh_image(_disc(0, 0, 5), periodic="yes")


def test_homogenize_a_periodic_laminate_gives_the_means():
    pytest.importorskip("skfem")
    mask = (XX >= 20) & (XX < 50)  # 30 of 80 columns
    mesh = morphomesh.mesh_image(mask, periodic=True, seed=0).mesh
    k0, k1 = 1.0, 10.0
    eff = morphomesh.homogenize(mesh, conductivity={0: k0, 1: k1}, element="P1")
    f = 30 / 80
    arith, harm = f * k1 + (1 - f) * k0, 1 / (f / k1 + (1 - f) / k0)
    K = eff.tensor
    # the tensor is in the (row, col) frame: along the layers (rows) and across them (columns)
    assert K[0, 0] == pytest.approx(arith, rel=1e-8)
    assert K[1, 1] == pytest.approx(harm, rel=1e-8)
    assert abs(K[0, 1]) < 1e-8
    kin = morphomesh.homogenize(
        mesh, conductivity={0: k0, 1: k1}, element="P1", boundary="dirichlet"
    ).tensor
    assert np.linalg.eigvalsh(kin - K).min() >= -1e-9  # kinematic is the upper one


def test_refined_mesh_keeps_geometry_phases_and_periodicity():
    mask = _disc(0, 0, 15)
    mesh = morphomesh.mesh_image(mask, periodic=True, seed=0).mesh
    fine = mesh.refined()
    assert fine.n_triangles == 4 * mesh.n_triangles
    assert np.isclose(fine.areas().sum(), mesh.areas().sum()) and fine.areas().min() > 0
    _check_periodic(fine)
    _side_edges_match(fine)
    rep = morphomesh.fidelity_report(fine, mask)
    assert rep.ok, [k for k, v in rep.checks.items() if not v]
    assert len(fine.edges) == 2 * len(mesh.edges)
    plain = morphomesh.mesh_image(mask, seed=0).mesh.refined()
    assert plain.periodic_pairs is None and morphomesh.fidelity_report(plain, mask).ok


def test_random_periodic_images_at_drawn_parameters():
    """Random masks and label images (noise, smooth fields, tiles as narrow as 8 px) with the
    parameters drawn over their range: every periodic mesh passes its report on the torus and
    has exact partners; CDT may refuse by name (it cannot be kept from splitting the sides)."""
    from scipy import ndimage as ndi

    rng = np.random.default_rng(2026)
    refused = 0
    for _ in range(40):
        H, W = (int(v) for v in rng.integers(8, 70, 2))
        kind = rng.integers(0, 4)
        if kind == 0:
            img = rng.random((H, W)) < rng.uniform(0.2, 0.8)
        elif kind in (1, 2):
            g = ndi.gaussian_filter(rng.random((H, W)), rng.uniform(1, 5), mode="wrap")
            img = g > np.quantile(g, rng.uniform(0.2, 0.8))
            if kind == 2:
                img = np.digitize(g, np.quantile(g, [0.3, 0.6, 0.8]))
        else:
            img = rng.integers(0, int(rng.integers(2, 6)), (H, W))
        params = dict(
            seed=int(rng.integers(0, 100)),
            spacing=float(rng.uniform(2, 20)),
            interior_spacing=float(rng.uniform(3, 20)),
            thin_factor=float(rng.choice([1, 2, 3])),
            min_angle=float(rng.choice([0, 20, 28, 30])),
            connectivity=int(rng.choice([1, 2])),
            smoothing=int(rng.choice([0, 3])),
            triangulator=str(rng.choice(["triangle", "triangle", "triangle", "cdt"])),
        )
        if params["triangulator"] == "cdt" and not _has_cdt():
            params["triangulator"] = "triangle"
        fn = morphomesh.mesh_image if img.dtype == bool else morphomesh.mesh_labels
        try:
            res = fn(img, periodic=True, **params)
        except ValueError as exc:
            assert params["triangulator"] == "cdt" and "triangulator='triangle'" in str(exc)
            refused += 1
            continue
        _check_periodic(res.mesh)
        assert res.report.ok, (H, W, kind, params, res.report.checks)
    assert refused <= 6


def _has_cdt():
    try:
        import pythoncdt  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.parametrize(
    "img",
    [
        np.zeros((20, 30), bool),
        np.full((10, 10), 7),
        np.random.default_rng(0).random((1, 50)) < 0.5,
        np.random.default_rng(1).random((40, 1)) < 0.5,
        np.random.default_rng(2).random((3, 3)) < 0.5,
        np.array([[1, 0], [0, 1]], bool),  # a saddle on every corner of the torus
    ],
    ids=["one label", "one label value 7", "1 x 50", "40 x 1", "3 x 3", "2 x 2 saddle"],
)
def test_periodic_limit_images(img):
    fn = morphomesh.mesh_image if img.dtype == bool else morphomesh.mesh_labels
    res = fn(img, periodic=True, seed=0)
    _check_periodic(res.mesh)
    assert res.report.ok, [k for k, v in res.report.checks.items() if not v]
    assert res.report.topology["image"] == res.report.topology["mesh"]
