"""Property tests: random masks, every invariant of the report must hold."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from morphomesh import mesh_image, segment_intersections


@st.composite
def masks(draw):
    h = draw(st.integers(3, 28))
    w = draw(st.integers(3, 28))
    p = draw(st.floats(0.05, 0.95))
    seed = draw(st.integers(0, 2**32 - 1))
    x = np.random.default_rng(seed).random((h, w)) < p
    if draw(st.booleans()):
        from scipy import ndimage as ndi

        x = ndi.binary_opening(x) | ndi.binary_closing(x) & x
    return x


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(x=masks(), connectivity=st.sampled_from([1, 2]), seed=st.integers(0, 5))
def test_random_masks_keep_every_invariant(x, connectivity, seed):
    result = mesh_image(x, connectivity=connectivity, seed=seed, spacing=6, interior_spacing=5)
    rep = result.report
    assert rep.ok, rep.summary()
    g = result.pslg
    assert len(segment_intersections(g.vertices, g.segments)) == 0


def test_smoothing_never_flattens_a_triangle_even_without_a_quality_bound():
    """With min_angle=0 (no refinement) and small interior spacing and keep-away, smoothing
    keeps every triangle at least min(its angle before, 10°), and coarsening keeps the smallest
    angle at least min(the smallest before, 10°); nothing degenerate passes."""
    import morphomesh

    rng = np.random.default_rng(11)
    kw = dict(spacing=40, interior_spacing=2, tolerance=0.75, min_angle=0, thin_radius=0.5,
              max_depth=0.5, k_max=1, avoid_factor=0.1)  # fmt: skip
    for i in range(40):
        H, W = rng.integers(3, 30, 2)
        m = rng.random((H, W)) < 0.5
        before = morphomesh.mesh_image(m, seed=i, smoothing=0, coarsen=False, report=False, **kw)
        after = morphomesh.mesh_image(m, seed=i, smoothing=3, coarsen=False, **kw)
        assert np.array_equal(before.mesh.triangles, after.mesh.triangles)
        a0 = before.mesh.angles().min(1)
        a1 = after.mesh.angles().min(1)
        assert np.all(a1 >= np.minimum(a0, 10.0) - 1e-9), i
        assert after.report.conformity["degenerate_triangles"] == 0, i
        coarse = morphomesh.mesh_image(m, seed=i, smoothing=3, coarsen=True, **kw)
        assert coarse.mesh.angles().min() >= min(a0.min(), 10.0) - 1e-9, i
        assert coarse.report.ok, (i, coarse.report.summary())


@st.composite
def limit_params(draw):
    """Every parameter drawn over its whole accepted range, its limits included."""
    spacing = draw(st.sampled_from([1.0, 2.0, 6.0, 25.0, 1e4]))
    interior = draw(st.sampled_from([1.0, 2.0, 5.0, 30.0, 1e4]))
    f = draw(st.sampled_from([1.0, 2.0, 4.0]))
    f = min(f, 2 * spacing, 2 * interior)
    beta = max(draw(st.sampled_from([0.1, 0.8, 3.0])), 0.1 * f / interior)
    return dict(
        spacing=spacing,
        interior_spacing=interior,
        thin_factor=f,
        avoid_factor=beta,
        thin_radius=draw(st.sampled_from([0.5, 2.0, 6.0])),
        tolerance=draw(st.sampled_from([0.75, 0.9, 1.5])),
        k_max=draw(st.sampled_from([1.0, 3.0, 10.0])),
        min_angle=draw(st.sampled_from([0.0, 20.0, 28.0, 33.0])),
        smoothing=draw(st.sampled_from([0, 1, 3])),
        max_depth=draw(st.sampled_from([0.5, 4.0, 1e6])),
        connectivity=draw(st.sampled_from([1, 2])),
        seed=draw(st.integers(0, 2**31)),
    )


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(x=masks(), kw=limit_params())
def test_limit_parameters_keep_every_invariant(x, kw):
    """Issue 13: at the edges of every parameter's range (smallest spacings, no quality bound or
    the largest, no smoothing, huge depths and spacings), every check of the report holds and no
    triangle is degenerate; the same seed gives the same mesh."""
    result = mesh_image(x, **kw)
    rep = result.report
    assert rep.ok, (kw, rep.summary())
    assert rep.conformity["degenerate_triangles"] == 0
    if kw["seed"] % 8 == 0:
        again = mesh_image(x, report=False, **kw).mesh
        assert np.array_equal(again.points, result.mesh.points)
        assert np.array_equal(again.triangles, result.mesh.triangles)


@st.composite
def label_images(draw):
    h = draw(st.integers(2, 24))
    w = draw(st.integers(2, 24))
    k = draw(st.integers(3, 5))
    seed = draw(st.integers(0, 2**32 - 1))
    lab = np.random.default_rng(seed).integers(-2, k - 2, (h, w))
    if draw(st.booleans()):
        from scipy import ndimage as ndi

        lab = ndi.median_filter(lab, size=3)
    return lab


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lab=label_images(), kw=limit_params())
def test_limit_parameters_on_label_images(lab, kw):
    from morphomesh import mesh_labels

    rep = mesh_labels(lab, **kw).report
    assert rep.ok, (kw, rep.summary())
    assert rep.conformity["degenerate_triangles"] == 0
