import numpy as np
import pytest
from scipy.spatial import cKDTree

from morphomesh import hit_and_run

from .conftest import ring


def test_points_are_inside_spaced_and_seeded():
    x = ring((120, 120), (60, 60), 50, 20)
    p1, thin1, st = hit_and_run(x, spacing=6, seed=3)
    p2, _, _ = hit_and_run(x, spacing=6, seed=3)
    p3, _, _ = hit_and_run(x, spacing=6, seed=4)
    assert np.array_equal(p1, p2)
    assert not np.array_equal(p1, p3)
    assert len(p1) > 100
    i, j = np.rint(p1).astype(int).T
    assert x[i, j].all()
    d, _ = cKDTree(p1).query(p1, k=2)
    assert d[:, 1].min() >= 6 - 1e-9
    # close to saturation: no room left for many more points
    area = x.sum()
    assert len(p1) > 0.4 * area / 36
    assert st["points"] == len(p1)


def test_thin_zones_get_denser_points_and_avoid_is_respected():
    x = np.zeros((60, 200), bool)
    x[10:50, :] = True
    thin = np.zeros_like(x)
    thin[:, 100:] = True
    avoid = np.array([[30.0, 50.0]])
    p, t, _ = hit_and_run(
        x, spacing=8, thin=thin, thin_factor=2, avoid=avoid, avoid_factor=1.0, seed=0
    )
    left = (p[:, 1] < 95).sum()
    right = (p[:, 1] > 105).sum()
    assert right > 2.5 * left
    i, j = np.rint(p).astype(int).T
    assert np.array_equal(t, thin[i, j])
    assert np.hypot(*(p - avoid[0]).T).min() >= 8 - 1e-9


def test_empty_region_and_bad_spacing():
    p, t, _ = hit_and_run(np.zeros((10, 10), bool), spacing=3)
    assert p.shape == (0, 2)
    with pytest.raises(ValueError, match="spacing"):
        hit_and_run(np.ones((10, 10), bool), spacing=0)


def test_interior_density_follows_the_thin_zones():
    """§2.10: the interior is f times denser in thin zones. Bars of X 4 px wide (thin zones of
    X) and slits of Xᶜ 4 px wide in a block of X (thin zones of Xᶜ): the points per unit area
    inside P(X) and inside P(Xᶜ) grow with f, and the mesh stays faithful."""
    import morphomesh

    m = np.zeros((140, 160), bool)
    for k in range(3):
        m[10 + 16 * k : 14 + 16 * k, 10:150] = True  # thin bars of X
    m[70:130, 10:150] = True
    for k in range(3):
        m[78 + 16 * k : 82 + 16 * k, 20:140] = False  # thin slits of Xᶜ
    density = {}
    for f in (1, 2, 4):
        res = morphomesh.mesh_image(m, thin_factor=f, seed=0)
        assert res.report.ok, res.report.summary()
        thin = res.thin.region
        p = np.rint(res.interior.points).astype(int)
        in_thin = thin[p[:, 0], p[:, 1]]
        in_x = m[p[:, 0], p[:, 1]]
        density[f] = (
            np.count_nonzero(in_thin & in_x) / np.count_nonzero(thin & m),
            np.count_nonzero(in_thin & ~in_x) / np.count_nonzero(thin & ~m),
        )
    for phase in (0, 1):  # P(X), then P(Xᶜ)
        d1, d2, d4 = (density[f][phase] for f in (1, 2, 4))
        assert d1 < d2 < d4, (phase, density)


def test_thin_clearance_reach_is_the_square_maximum_filter():
    """The PSLG segments near a thin zone are those with a sample whose pixel has a thin pixel
    in the (2k + 1)² square around it: the maximum filter of the thin mask (image border
    included), read at the samples only."""
    from scipy import ndimage as ndi

    from morphomesh._geometry import sample_segments
    from morphomesh._points import _thin_clearance

    rng = np.random.default_rng(1)
    H, W = 70, 90
    R = (rng.random((H, W)) < 0.5).astype(np.int32)
    thin = np.zeros((H, W), bool)
    thin[rng.integers(0, H, 40), rng.integers(0, W, 40)] = True
    thin[0, 5] = thin[H - 1, W - 1] = thin[30, 0] = True  # on the border too
    vertices = rng.uniform(-0.5, [H - 0.5, W - 0.5], (120, 2))
    segments = np.c_[np.arange(0, 120, 2), np.arange(1, 120, 2)]
    (flat, keep), avoid = _thin_clearance(R, thin, vertices, segments, 2.0, 0.8, 6.0)
    # the reference: the maximum filter over the whole image
    a, b = vertices[segments[:, 0]], vertices[segments[:, 1]]
    k = int(np.ceil(float(keep.max()) + 1.5))
    reach = ndi.maximum_filter(thin.view(np.uint8), size=2 * k + 1).view(bool)
    pts, owner = sample_segments(a, b, 1.0)
    i = np.clip(np.rint(pts[:, 0]).astype(np.int64), 0, H - 1)
    j = np.clip(np.rint(pts[:, 1]).astype(np.int64), 0, W - 1)
    near = np.unique(owner[reach[i, j]])
    assert 0 < len(near) < len(segments)
    from morphomesh._points import sample_segments as coarse_samples

    coarse = coarse_samples(vertices, segments, 0.5 * 0.8 * 6.0)
    close, _ = sample_segments(a[near], b[near], 0.5 * float(keep.min()))
    np.testing.assert_array_equal(avoid, np.concatenate([coarse, close]))
