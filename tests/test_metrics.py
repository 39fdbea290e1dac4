"""The fidelity report must catch broken meshes, not only bless good ones."""

import dataclasses
import subprocess
import sys

import numpy as np

from morphomesh import fidelity_report, mesh_image, phase_boundary, topology
from morphomesh._mesh import edge_table

from .conftest import disc, ring


def test_topology_of_known_shapes():
    assert topology(disc()) == {1: {"components": 1, "holes": 0}, 0: {"components": 1, "holes": 1}}
    t = topology(ring())
    assert t[1] == {"components": 1, "holes": 1} and t[0] == {"components": 2, "holes": 1}
    x = np.zeros((4, 4), bool)
    x[1, 1] = x[2, 2] = True
    assert topology(x, connectivity=2)[1]["components"] == 1
    assert topology(x, connectivity=1)[1]["components"] == 2


def test_good_mesh_report():
    x = ring()
    r = mesh_image(x)
    rep = r.report
    assert rep.ok
    assert rep.n_triangles == r.mesh.n_triangles
    assert rep.conformity["area_error"] < 1e-9
    assert abs(rep.area[1]["relative_error"]) < 0.05
    d = rep.to_dict()
    assert d["ok"] is True and "hausdorff_contour" in d
    assert "topology kept" in rep.summary()
    assert len(phase_boundary(r.mesh)) > 0


def test_flipped_phase_is_caught():
    x = ring()
    m = mesh_image(x, report=False).mesh
    # flip the phase of the triangles of X near the centre-right: a chunk changes phase
    cen = m.points[m.triangles].mean(1)
    flip = (m.phase == 1) & (np.hypot(cen[:, 0] - 32, cen[:, 1] - 48) < 5)
    assert flip.any()
    bad = dataclasses.replace(m, phase=np.where(flip, 0, m.phase))
    rep = fidelity_report(bad, x)
    assert not rep.ok
    assert rep.pixel_disagreement > 0
    assert rep.hausdorff_interpixel > 1.0


def test_missing_triangle_and_inverted_triangle_are_caught():
    x = disc()
    m = mesh_image(x, report=False).mesh
    holey = dataclasses.replace(m, triangles=m.triangles[1:], phase=m.phase[1:])
    rep = fidelity_report(holey, x)
    assert not rep.conformity["ok"]
    assert rep.conformity["area_error"] > 0
    inv = m.triangles.copy()
    inv[0] = inv[0, ::-1]
    rep = fidelity_report(dataclasses.replace(m, triangles=inv), x)
    assert rep.conformity["inverted_or_degenerate"] >= 1 and not rep.ok


def test_hausdorff_sees_a_shifted_mask():
    x = disc()
    m = mesh_image(x, report=False).mesh
    shifted = np.roll(x, 3, axis=1)
    rep = fidelity_report(m, shifted)
    assert rep.hausdorff_interpixel >= 2.5
    assert rep.hausdorff_contour >= 2.5
    assert not rep.ok


def test_edge_table_counts():
    tris = np.array([[0, 1, 2], [0, 2, 3]])
    e, t, c = edge_table(tris, 4)
    assert len(e) == 5 and c.tolist().count(2) == 1


def test_import_needs_no_qt():
    code = (
        "import sys, morphomesh; "
        "bad = [m for m in ('napari', 'qtpy', 'PyQt5', 'PyQt6', 'PySide2', 'PySide6', "
        "'magicgui') if m in sys.modules]; "
        "print(','.join(bad)); sys.exit(1 if bad else 0)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def _brute(q, a, b):
    from morphomesh._geometry import segment_distance as _exact_segment_distance

    return np.array([_exact_segment_distance(np.repeat(p[None], len(a), 0), a, b).min() for p in q])


def test_near_distances_are_exact_below_a_pixel():
    from morphomesh import _kernels
    from morphomesh.report._nearest import NearCrack as _NearCrack
    from morphomesh.report._nearest import NearSegments as _NearSegments
    from morphomesh.report._nearest import crack_segments as _crack_segments

    mask = disc((60, 70), (29.3, 35.1), 17.0) & ~disc((60, 70), (29.0, 33.0), 6.0)
    result = mesh_image(mask, report=False)
    lx = phase_boundary(result.mesh)
    a, b = result.mesh.points[lx[:, 0]], result.mesh.points[lx[:, 1]]
    crack = _crack_segments(mask)
    rng = np.random.default_rng(0)
    near_pts = np.repeat(a, 4, 0)
    q = np.concatenate(
        [rng.uniform(-0.5, 59.5, (300, 2)), near_pts + rng.normal(0, 0.5, near_pts.shape)]
    )
    with _kernels.use_kernels(False):  # the numpy code (the kernels are compared in test_accel)
        for near, sa, sb in ((_NearSegments(a, b, mask.shape), a, b),
                             (_NearCrack(mask), crack[:, 0], crack[:, 1])):  # fmt: skip
            got, exact = near(q), _brute(q, sa, sb)
            close = exact < 1.0
            assert close.sum() > 100 and (~close).sum() > 100
            np.testing.assert_allclose(got[close], exact[close], rtol=0, atol=1e-12)
            assert np.all(got[~close] >= exact[~close] - 1e-12)  # the fallback bounds above


def _pixels_by_sweep(mesh, lab):
    from morphomesh._graph import label_order
    from morphomesh.report._pixels import pixel_phase, sweep_pixel_ranks
    from morphomesh.report._topology import triangle_components

    order = label_order(lab)
    values = order.values
    pos = np.clip(np.searchsorted(np.sort(values), mesh.phase), 0, order.n_labels - 1)
    rank_of_tri = np.argsort(values)[pos]
    table = edge_table(mesh.triangles, mesh.n_points)
    comp, n = triangle_components(mesh, table)
    swept = sweep_pixel_ranks(mesh, rank_of_tri, comp, table, order.ranks)
    assert swept is not None
    own, component, alt = swept
    if len(alt):
        rr, cc, ar, _ = alt.T
        hit = ar == order.ranks[rr, cc]
        own[rr[hit], cc[hit]] = True
    return own, pixel_phase(mesh, lab, components=(comp, n))[0]


def test_interface_sweep_equals_scan_conversion_of_every_triangle():
    """The report's fast pixel check (a sweep across the interfaces) gives, pixel for pixel,
    what scan-converting every triangle gives: on good meshes and on meshes with a triangle
    given the wrong label, binary and labelled, with and without quality refinement."""
    from scipy import ndimage as ndi

    rng = np.random.default_rng(5)
    for i in range(24):
        H, W = rng.integers(2, 45, 2)
        if i % 3 == 0:
            lab = (rng.random((H, W)) < 0.5).astype(np.int64)
        elif i % 3 == 1:
            lab = rng.integers(0, 4, (H, W))
        else:
            lab = (ndi.gaussian_filter(rng.random((H, W)), 2) > 0.5).astype(np.int64)
        from morphomesh import mesh_labels

        for kw in ({}, {"smoothing": 0, "min_angle": 0}):
            mesh = mesh_labels(lab, report=False, seed=i, **kw).mesh
            phase = mesh.phase.copy()
            j = rng.integers(len(phase))
            phase[j] = (phase[j] + 1) % (lab.max() + 1)
            for m in (mesh, dataclasses.replace(mesh, phase=phase)):
                fast, slow = _pixels_by_sweep(m, lab)
                np.testing.assert_array_equal(fast, slow)


def test_edge_run_twice_one_way_fails_conformity():
    mask = disc((30, 30), (14.3, 15.6), 9.0)
    mesh = mesh_image(mask, report=False, seed=0).mesh
    tris = mesh.triangles.copy()
    tris[0] = tris[0, ::-1]  # one triangle turned over: its edges now run as its neighbours'
    bad = dataclasses.replace(mesh, triangles=tris)
    assert fidelity_report(mesh, mask).conformity["edges_run_twice_one_way"] == 0
    rep = fidelity_report(bad, mask)
    assert rep.conformity["edges_run_twice_one_way"] >= 2  # its edges inside the image
    assert not rep.ok


def test_a_flat_triangle_fails_the_report():
    """A triangle of positive but negligible area (a vertex 1e-9 px off its opposite edge, as
    smoothing can make with min_angle=0) is degenerate: the report fails it."""
    from morphomesh import Mesh

    def mesh_with(m_row):
        pts = np.array([[-0.5, -0.5], [-0.5, 1.5], [1.5, 1.5], [1.5, -0.5], [m_row, 0.5]])
        tris = np.array([[3, 2, 4], [0, 3, 4], [0, 4, 2], [0, 2, 1]])
        e = np.zeros((0, 2), np.int64)
        m = Mesh(pts, tris, np.zeros(4, np.int64), e, e[:, 0].astype(np.int8),
                 e[:, 0].astype(np.int8), e, (2, 2))  # fmt: skip
        area = m.areas()
        if np.any(area < 0):  # orient every triangle counter-clockwise in this convention
            tris = np.where((area < 0)[:, None], tris[:, ::-1], tris)
            m = dataclasses.replace(m, triangles=tris)
        return m

    lab = np.zeros((2, 2), np.int64)
    good = fidelity_report(mesh_with(0.9), lab)
    assert good.conformity["degenerate_triangles"] == 0 and good.checks["conforming"]
    flat = fidelity_report(mesh_with(1.5 - 1e-9), lab)
    assert flat.conformity["inverted_or_degenerate"] == 0  # positive area: the old test passed
    assert flat.conformity["degenerate_triangles"] == 1
    assert not flat.ok


def test_the_report_says_why_angles_are_under_the_bound():
    """Triangles under the requested min_angle are counted, and those whose smallest angle is
    an angle of the PSLG itself (between two constrained edges) are told apart."""
    import morphomesh

    res = morphomesh.mesh_image(morphomesh.load_sample("article"), seed=0)
    m = res.report.min_angle
    assert m["bound"] == 28.0
    under = int(np.count_nonzero(res.mesh.angles().min(1) < 28.0 - 1e-6))
    assert m["below_bound"] == under > 0  # the sample has sharp corners
    assert 0 < m["below_bound_at_input_angles"] <= under
    assert f"{under} under the requested 28 deg" in res.report.summary()
    rep = fidelity_report(res.mesh, res.mask)  # no bound given: nothing said
    assert "bound" not in rep.min_angle and "requested" not in rep.summary()


def test_report_with_the_image_side_given_is_the_same_and_still_catches_broken_meshes():
    """The pipeline hands the report its image's figures (computed in a background thread from
    the image alone); the mesh is still measured itself: the same report as without them, and
    a broken mesh fails the same way."""
    from morphomesh._graph import label_order
    from morphomesh.report import ImageSide

    from .conftest import ring

    x = ring()
    res = mesh_image(x)
    order = label_order(x)
    image = ImageSide(order, 2)
    assert res.report.to_dict() == fidelity_report(res.mesh, x, min_angle_bound=28).to_dict()
    assert fidelity_report(res.mesh, x, order=order, image=image, min_angle_bound=28).to_dict() == (
        res.report.to_dict()
    )
    assert res.background["report: image side"] > 0 and res.background["boundary graph"] > 0
    assert "topology: image" in res.report_timings
    m = res.mesh
    cen = m.points[m.triangles].mean(1)
    flip = (m.phase == 1) & (np.hypot(cen[:, 0] - 32, cen[:, 1] - 48) < 5)
    bad = dataclasses.replace(m, phase=np.where(flip, 0, m.phase))
    for rep in (fidelity_report(bad, x, order=order, image=image), fidelity_report(bad, x)):
        assert not rep.ok and rep.pixel_disagreement > 0 and rep.hausdorff_interpixel > 1.0
    moved = m.points.copy()
    far_side = [x.shape[0] - 0.5, x.shape[1] - 0.5]
    inner = ~np.isclose(moved, -0.5).any(1) & ~np.isclose(moved, far_side).any(1)
    moved[inner] += 2.5  # every vertex inside the rectangle moved off the pixels
    shifted = dataclasses.replace(m, points=moved)
    rep = fidelity_report(shifted, x, order=order, image=image)
    assert rep.to_dict() == fidelity_report(shifted, x).to_dict() and not rep.ok
    # figures of another image are not used: the report computes its own
    other = ImageSide(label_order(np.roll(x, 3, axis=1)), 2)
    assert (
        fidelity_report(m, x, order=order, image=other, min_angle_bound=28).to_dict()
        == res.report.to_dict()
    )


def test_unique_rows_and_values_match_numpy():
    """The sort-based `unique_rows` and `unique_values` give exactly numpy's answers (values,
    order, dtype, inverse), the wide-key fallback and NaN included."""
    from morphomesh._geometry import unique_rows, unique_values

    rng = np.random.default_rng(3)
    for dtype, lo, hi in ((np.int64, -4, 5), (np.int32, -4, 5), (np.uint8, 0, 5), (bool, 0, 2)):
        for shape in ((2000, 3), (40, 2), (1, 4), (9, 1)):
            a = rng.integers(lo, hi, shape).astype(dtype)
            want, inv = np.unique(a, axis=0, return_inverse=True)
            got, ginv = unique_rows(a, return_inverse=True)
            assert got.dtype == want.dtype and np.array_equal(got, want)
            assert np.array_equal(ginv, inv.ravel())
            assert np.array_equal(unique_rows(a), want)
            assert np.array_equal(unique_values(a), np.unique(a))
    wide = np.array([[2**40, -(2**40), 5], [0, 0, 0], [2**40, -(2**40), 5]])  # keys past 2^62
    assert np.array_equal(unique_rows(wide), np.unique(wide, axis=0))
    f = np.array([1.0, np.nan, 2.0, np.nan, 1.0])
    assert np.array_equal(unique_values(f), np.unique(f), equal_nan=True)
    assert unique_values(np.zeros(0, np.int64)).shape == (0,)
