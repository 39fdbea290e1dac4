import numpy as np
import pytest

import morphomesh
from morphomesh import build_pslg, segment_intersections
from morphomesh._geometry import sample_segments
from morphomesh._graph import boundary_graph, label_order
from morphomesh._morphology import label_thin_zones
from morphomesh._skeleton import label_remarkable_points, label_skeletons
from morphomesh.report import hausdorff
from morphomesh.report._nearest import crack_segments as _crack_segments

from .conftest import disc, ring


def test_segment_intersections_known_cases():
    P = np.array([[0, 0], [2, 2], [0, 2], [2, 0], [3, 3], [4, 4], [1, 1], [5, 5]], float)
    # crossing pair, disjoint pair, a touching T, shared endpoint (fine), collinear overlap
    assert segment_intersections(P, [[0, 1], [2, 3]]).tolist() == [[0, 1]]
    assert len(segment_intersections(P, [[0, 2], [4, 5]])) == 0
    assert len(segment_intersections(P, [[2, 3], [6, 4]])) == 1  # (1,1) lies on 2-3
    assert len(segment_intersections(P, [[0, 2], [2, 1]])) == 0
    assert len(segment_intersections(P, [[0, 4], [6, 7]])) == 1
    # folding back on a shared endpoint
    assert len(segment_intersections(P, [[0, 4], [0, 6]])) == 1


def _remarkable(x, graph):
    found = label_skeletons(label_order(x), max_depth=4.0)
    return label_remarkable_points(graph, max_depth=4.0, skeletons_found=found)


def _pslg(x, **kw):
    graph = boundary_graph(x, connectivity=2)
    return graph, build_pslg(graph, remarkable=_remarkable(x, graph), **kw)


def three_labels(shape=(70, 80)):
    """A disc cut in two labels (3 and 7) on the background 0: two triple junctions."""
    x = disc(shape, (34.4, 40.3), 26.0).astype(np.int64) * 3
    r, c = np.mgrid[0 : shape[0], 0 : shape[1]]
    x[(x == 3) & (c + 0.3 * r > 48)] = 7
    return x


@pytest.mark.parametrize("make", [disc, ring, three_labels])
def test_pslg_is_simple_and_faithful(make):
    x = make()
    loops, g = _pslg(x, spacing=10)
    assert len(segment_intersections(g.vertices, g.segments)) == 0
    # every vertex has degree 2, except chain ends on the border and triple junctions (3)
    deg = np.bincount(g.segments.ravel(), minlength=len(g.vertices))
    assert set(deg.tolist()) <= {2, 3}
    n_junctions = 2 if make is three_labels else 0
    assert g.junction.sum() == n_junctions == len(loops.junctions)
    assert (deg[g.junction] == 3).all() and (deg == 3).sum() == n_junctions
    # the interface lies within the tolerance of the inter-pixel boundary
    crack = _crack_segments(x)
    s = g.interface_segments
    lpts, _ = sample_segments(g.vertices[s[:, 0]], g.vertices[s[:, 1]], 0.05)
    cpts, _ = sample_segments(crack[:, 0], crack[:, 1], 0.05)
    assert hausdorff(cpts, lpts, lipschitz=0.05) <= 0.9 + 0.05
    # far fewer vertices than boundary pixels
    assert len(s) < 0.4 * loops.n_edges


def test_remarkable_points_are_vertices():
    r, c = np.mgrid[0:101, 0:101]
    ang = np.arctan2(r - 50, c - 50)
    x = np.hypot(r - 50, c - 50) < 22 + 18 * (0.5 + 0.5 * np.cos(5 * ang)) ** 4
    loops, g = _pslg(x)
    rp = _remarkable(x, loops)
    assert len(rp) >= 5  # the five arms' convexities at least
    vset = {tuple(v) for v in g.vertices}
    assert all(tuple(p) in vset for p in rp.position)
    assert (g.remarkable >= 0).sum() == len(rp)


def test_segments_respect_k_and_spacing():
    x = disc((80, 80), (40.2, 39.7), 30)
    # the chords as chosen, on the contour's corners (exact_areas moves them by <= 1/4 px)
    loops, g = _pslg(x, spacing=8, k_max=3, exact_areas=False)
    v = g.vertices
    s = g.interface_segments
    L = np.hypot(*(v[s[:, 1]] - v[s[:, 0]]).T)
    assert L.max() <= 8 + 1e-9  # Euclidean <= geodesic <= λ
    # the geodesic length of each chord, from the dense loop: count boundary edges between
    assert loops.n_chains == 1 and loops.chain_closed[0]
    loop = loops.chain(0)[:-1]  # the closed chain's corners (its start is not repeated)
    arc_pos = {tuple(p): k for k, p in enumerate(loop)}
    mids = 0.5 * (loops.start + loops.end)
    for k, p in enumerate(mids):
        arc_pos.setdefault(tuple(p), k + 0.5)
    a = np.array([arc_pos[tuple(v[i])] for i in s[:, 0]])
    b = np.array([arc_pos[tuple(v[j])] for j in s[:, 1]])
    geo = (b - a) % len(loop)
    assert np.all(geo <= 3 * L + 1e-9)
    assert np.all(geo <= 8 + 1e-9)


@pytest.mark.parametrize("phase", [True, False], ids=["thin X", "thin gap"])
def test_thin_contour_is_sampled_denser(phase):
    x = np.full((30, 90), not phase)
    x[10:13, 5:85] = phase  # a 3-px strip (of X, or a gap in X): all thin at r = 2
    loops = boundary_graph(x)
    tz = label_thin_zones(label_order(x).ranks, 2)
    assert tz.contour[[10, 12], 5:85].all()  # every label's thin contour, in one raster
    plain = build_pslg(loops, spacing=20)
    dense = build_pslg(loops, spacing=20, thin_contour=tz.contour, thin_factor=2)
    assert len(dense.interface_segments) > 1.5 * len(plain.interface_segments)


def test_border_is_closed_with_four_sides():
    x = np.zeros((30, 40), bool)
    x[:10, :10] = True
    _, g = _pslg(x)
    bs = g.segments[g.kind == 1]
    assert set(g.side[g.kind == 1].tolist()) == {0, 1, 2, 3}
    # the border ring is one closed cycle
    deg = np.bincount(bs.ravel(), minlength=len(g.vertices))
    assert set(deg[deg > 0].tolist()) == {2}
    corners = {(-0.5, -0.5), (-0.5, 39.5), (29.5, 39.5), (29.5, -0.5)}
    assert corners <= {tuple(v) for v in g.vertices}


def test_bad_arguments():
    loops = boundary_graph(disc())
    with pytest.raises(ValueError, match="tolerance"):
        build_pslg(loops, tolerance=0.5)
    with pytest.raises(ValueError, match="thin_factor"):
        build_pslg(loops, thin_factor=0.5)
    with pytest.raises(ValueError, match="spacing"):
        build_pslg(loops, spacing=-1)


def _reference_path(d, valid, weight):
    """Sequential dynamic programme (right to left along each section) for `_choose_path`."""
    n, T = valid.shape
    mand = np.flatnonzero(d.mandatory)
    cost = np.zeros(n)
    choice = np.arange(n)
    for m in range(n - 1, -1, -1):
        nm = mand[mand > m]
        end = min(nm[0] if len(nm) else d.last[m], d.last[m])
        if end <= m:
            continue
        best, arg = np.inf, m
        for t in range(1, min(T - 1, end - m) + 1):
            if valid[m, t]:
                L2 = float(np.sum((d.pos[m + t] - d.pos[m]) ** 2))
                c = cost[m + t] + (1.0 + weight / max(L2, 0.09))
                if c < best:
                    best, arg = c, m + t
        choice[m] = arg
        cost[m] = 0.0 if d.mandatory[m] else best
    return choice


def test_path_choice_is_the_cheapest_path():
    from types import SimpleNamespace

    from morphomesh._pslg import _choose_path

    # a straight run of 11 candidates 1 px apart, chords of at most 4 steps: the fewest
    # segments is 3, and the balanced split (no segment of 2) is the cheapest
    n = 11
    d = SimpleNamespace(
        pos=np.c_[np.zeros(n), np.arange(n, dtype=float)],
        mandatory=np.r_[True, np.zeros(n - 2, bool), True],
        last=np.full(n, n - 1),
    )
    valid = np.zeros((n, 6), bool)
    valid[:, 1:5] = True
    choice = _choose_path(d, valid, 0.5)
    path = [0]
    while path[-1] != n - 1:
        path.append(choice[path[-1]])
    steps = np.diff(path)
    assert len(steps) == 3 and steps.min() == 3, path
    # random valid tables and positions: the same choice as a sequential programme
    rng = np.random.default_rng(1)
    for _ in range(20):
        n = int(rng.integers(5, 60))
        pos = np.cumsum(rng.uniform(0.2, 1.5, (n, 2)), axis=0)
        mandatory = rng.uniform(size=n) < 0.1
        mandatory[[0, -1]] = True
        valid = rng.uniform(size=(n, 8)) < 0.5
        valid[:, 0] = False
        valid[:, 1] = True
        mi = np.flatnonzero(mandatory)
        for m in range(n):  # chords never pass the next mandatory point
            later = mi[mi > m]
            end = later[0] if len(later) else n - 1
            valid[m, np.arange(8) > end - m] = False
        d = SimpleNamespace(pos=pos, mandatory=mandatory, last=np.full(n, n - 1))
        np.testing.assert_array_equal(_choose_path(d, valid, 0.5), _reference_path(d, valid, 0.5))


def test_long_smooth_loops_are_cut_into_bounded_sections():
    from morphomesh._pslg import _MAX_SECTION, _dense_points

    mask = disc((420, 420), (209.6, 210.3), 190.0)  # few remarkable points, a long loop
    res = morphomesh.mesh_image(mask, seed=0)
    d = _dense_points(res.graph, None, 2.0, res.remarkable)
    gaps = np.diff(np.flatnonzero(d.mandatory))
    assert gaps.max() <= _MAX_SECTION
    assert len(d.pos) > 4 * _MAX_SECTION  # the cut happened
    rep = res.report
    assert rep.ok and rep.hausdorff_contour < 1 and rep.hausdorff_interpixel <= 1
    segs = res.pslg.interface_segments
    L = np.hypot(*(res.pslg.vertices[segs[:, 0]] - res.pslg.vertices[segs[:, 1]]).T)
    # a digitised arc is a straight digital segment only over about R^(1/3) px, and the
    # segments must stay within 0.9 px of both phases' contour centres
    assert np.median(L) > 0.8 * 190 ** (1 / 3)
