"""Exact phase areas (``exact_areas``, on by default): each label's mesh area equals its pixel
count n within 0.001·n + 0.5 px², on thin networks and small labels, with every fidelity check
still passing and every vertex within 1/4 px of its place on the inter-pixel boundary."""

import numpy as np
import pytest
from skimage import data, filters, morphology, segmentation

from morphomesh import mesh_image, mesh_labels, samples
from morphomesh._pslg._areas import area_bound, label_areas


def _grid():
    g = np.zeros((90, 120), np.int64)
    g[::10] = 1
    g[:, ::10] = 1
    return g


def _skeleton():
    coins = data.coins()
    return morphology.skeletonize(coins > filters.threshold_otsu(coins)).astype(np.int64)


def _grain_boundaries():
    g = samples.grain_map((160, 160), n_grains=50, seed=0)
    return segmentation.find_boundaries(g, mode="inner").astype(np.int64)


def _nuclei():
    return samples.nuclei((160, 160))


IMAGES = {
    "1px-grid": _grid,
    "skeleton of coins": _skeleton,
    "grain boundaries": _grain_boundaries,
    "touching nuclei": _nuclei,
}


def _errors(res):
    """(label, |mesh − n| − bound) of every label, from the mesh itself (not the report)."""
    m = res.mesh
    pts = m.points[m.triangles]
    a = 0.5 * np.abs(
        (pts[:, 1, 0] - pts[:, 0, 0]) * (pts[:, 2, 1] - pts[:, 0, 1])
        - (pts[:, 1, 1] - pts[:, 0, 1]) * (pts[:, 2, 0] - pts[:, 0, 0])
    )
    out = {}
    for v in np.unique(res.labels):
        n = int(np.count_nonzero(res.labels == v))
        out[int(v)] = abs(a[m.phase == v].sum() - n) - float(area_bound(n))
    return out


@pytest.mark.parametrize("name", list(IMAGES))
def test_every_label_area_equals_its_pixels(name):
    img = IMAGES[name]()
    res = mesh_labels(img, seed=0)
    rep = res.report
    assert rep.ok, rep.summary()
    assert rep.hausdorff_interpixel < 1 and rep.hausdorff_contour < 1
    assert rep.topology["match"] and rep.pixels_in_other_label == 0
    assert max(_errors(res).values()) <= 0, name
    assert rep.areas_off == [] and "every label within" in rep.summary()
    # the same images without it: some label is off (the check above can fail)
    off = mesh_labels(img, seed=0, exact_areas=False)
    assert max(_errors(off).values()) > 0
    assert off.report.areas_off and "labels off their pixel count" in off.report.summary()


def test_moves_stay_within_a_quarter_pixel_and_off_keeps_the_lattice():
    img = _skeleton()
    on = mesh_labels(img, seed=0, report=False).pslg.vertices
    off = mesh_labels(img, seed=0, report=False, exact_areas=False).pslg.vertices
    # off: every vertex a pixel corner or edge midpoint (multiples of 1/2), as before
    assert np.array_equal(off * 2, np.rint(off * 2))
    dist = np.hypot(*(on * 2 - np.rint(on * 2)).T) / 2
    assert dist.max() <= 0.25 + 1e-9
    assert np.count_nonzero(dist > 0) > 100  # it moved vertices


def test_polygon_areas_are_the_mesh_areas_and_deterministic():
    img = _nuclei()
    a = mesh_labels(img, seed=3, report=False)
    b = mesh_labels(img, seed=3, report=False)
    assert np.array_equal(a.pslg.vertices, b.pslg.vertices)
    assert np.array_equal(a.mesh.triangles, b.mesh.triangles)
    from types import SimpleNamespace

    from morphomesh._pslg._areas import _full_ranks

    p = a.pslg
    ranks = np.searchsorted(p.values, a.labels)
    graph = SimpleNamespace(shape=p.shape, ranks=ranks)  # the parts _full_ranks reads
    full = _full_ranks(p.segment_ranks[p.kind == 0], p.segments, p.kind, p.vertices, graph)
    poly = label_areas(p.vertices, p.segments, p.kind, full, p.shape, len(p.values))
    mesh = np.array([a.mesh.areas()[a.mesh.phase == v].sum() for v in p.values])
    assert np.allclose(poly, mesh, atol=1e-6)
    assert np.allclose(poly, np.bincount(ranks.ravel()), atol=0.5 + 0.001 * poly)


def test_binary_horse_and_periodic_tiles():
    horse = ~data.horse()
    rep = mesh_image(horse, seed=0).report
    assert rep.ok and rep.areas_off == [] and rep.worst_area_error < 0.5
    # a periodic tile keeps its chords (documented): still a valid mesh
    tile = mesh_labels(_grid()[:40, :40], periodic=True, seed=0).report
    assert tile.ok
