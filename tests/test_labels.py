"""`mesh_labels` on label images: every label its own region, one conforming mesh.

Each case asserts the fidelity report's checks and, independently of the report, properties
computed here from the mesh and the image alone: the labels present, the tiling of the
rectangle, the label under every pixel centre (point location by matplotlib), the components
of every label under the saddle rule, which labels touch, the junctions, and the distance
between the mesh's interfaces and the inter-pixel boundary.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy import ndimage as ndi
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from morphomesh import fidelity_report, mesh_image
from morphomesh._graph import boundary_graph
from morphomesh._pipeline import mesh_labels

# ---------------------------------------------------------------------------------------------
# independent checks
# ---------------------------------------------------------------------------------------------


def _priority(values, connectivity=2):
    """Priority of each label value at a two-label saddle: 0 lowest, then by value (reversed
    with connectivity=1)."""
    others = sorted(int(v) for v in values if v != 0)
    order = ([0] if 0 in set(int(v) for v in values) else []) + others
    prio = {v: k for k, v in enumerate(order)}
    if connectivity == 1:
        prio = {v: -k for v, k in prio.items()}
    return prio


def image_components(labels, connectivity=2) -> dict:
    """Components of every label: 4-neighbours, plus the diagonal pairs the saddle rule joins."""
    lab = np.asarray(labels)
    H, W = lab.shape
    comp = np.full(lab.shape, -1, np.int64)
    n = 0
    for v in np.unique(lab):
        c, k = ndi.label(lab == v)  # 4-connected
        comp[c > 0] = c[c > 0] - 1 + n
        n += k
    prio = _priority(np.unique(lab), connectivity)
    u, w = [], []
    tl, tr, bl, br = lab[:-1, :-1], lab[:-1, 1:], lab[1:, :-1], lab[1:, 1:]
    for i, j in zip(*np.nonzero((tl == br) | (tr == bl)), strict=True):
        a, b, c, d = tl[i, j], tr[i, j], bl[i, j], br[i, j]
        main = a == d and a != b and a != c
        anti = b == c and b != a and b != d
        if main and anti:  # a b / b a
            if prio[int(a)] > prio[int(b)]:
                anti = False
            else:
                main = False
        if main:
            u.append(comp[i, j])
            w.append(comp[i + 1, j + 1])
        if anti:
            u.append(comp[i, j + 1])
            w.append(comp[i + 1, j])
    if u:
        g = coo_matrix((np.ones(len(u)), (u, w)), shape=(n, n))
        _, merged = connected_components(g, directed=False)
        comp = merged[comp]
    out = {}
    for v in np.unique(lab):
        out[int(v)] = len(np.unique(comp[lab == v]))
    return out


def _edges(mesh):
    """Unique edges and the (one or two) triangles on them."""
    t = mesh.triangles
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(t)), 3)
    key = e[:, 0] * mesh.n_points + e[:, 1]
    order = np.argsort(key, kind="stable")
    key, owner, e = key[order], owner[order], e[order]
    first = np.r_[True, key[1:] != key[:-1]]
    uid = np.cumsum(first) - 1
    count = np.bincount(uid)
    assert count.max() <= 2, "an edge in more than two triangles"
    tri = np.full((first.sum(), 2), -1)
    tri[uid[first], 0] = owner[first]
    tri[uid[~first], 1] = owner[~first]
    return e[first], tri


def mesh_components(mesh) -> dict:
    """Components of every label's triangles, joined by shared edges."""
    edges, tri = _edges(mesh)
    both = tri[:, 1] >= 0
    t0, t1 = tri[both, 0], tri[both, 1]
    same = mesh.phase[t0] == mesh.phase[t1]
    T = mesh.n_triangles
    g = coo_matrix((np.ones(same.sum()), (t0[same], t1[same])), shape=(T, T))
    _, comp = connected_components(g, directed=False)
    return {int(v): len(np.unique(comp[mesh.phase == v])) for v in np.unique(mesh.phase)}


def image_pairs(labels) -> set:
    lab = np.asarray(labels)
    a = np.r_[lab[:-1, :].ravel(), lab[:, :-1].ravel()]
    b = np.r_[lab[1:, :].ravel(), lab[:, 1:].ravel()]
    d = a != b
    return {(int(x), int(y)) for x, y in zip(np.minimum(a, b)[d], np.maximum(a, b)[d], strict=True)}


def mesh_interfaces(mesh):
    """(F, 2) vertex pairs of the edges between two labels, and their (lo, hi) label pairs."""
    edges, tri = _edges(mesh)
    both = tri[:, 1] >= 0
    pa = mesh.phase[tri[both, 0]]
    pb = mesh.phase[tri[both, 1]]
    d = pa != pb
    return edges[both][d], np.minimum(pa, pb)[d], np.maximum(pa, pb)[d]


def mesh_pairs(mesh) -> set:
    _, lo, hi = mesh_interfaces(mesh)
    return set(zip(lo.tolist(), hi.tolist(), strict=True))


def crack_segments(labels):
    """Unit inter-pixel edges between different labels: (K, 2, 2) ends, lo and hi labels."""
    lab = np.asarray(labels)
    i, j = np.nonzero(lab[:-1, :] != lab[1:, :])
    hs = np.stack([np.c_[i + 0.5, j - 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    ha, hb = lab[i, j], lab[i + 1, j]
    i, j = np.nonzero(lab[:, :-1] != lab[:, 1:])
    vs = np.stack([np.c_[i - 0.5, j + 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    va, vb = lab[i, j], lab[i, j + 1]
    a, b = np.r_[ha, va], np.r_[hb, vb]
    return np.concatenate([hs, vs]).astype(float), np.minimum(a, b), np.maximum(a, b)


def _sample(p0, p1, step):
    length = np.linalg.norm(p1 - p0, axis=1)
    n = np.maximum(np.ceil(length / step).astype(int), 1) + 1
    seg = np.repeat(np.arange(len(p0)), n)
    t = (np.arange(len(seg)) - np.repeat(np.cumsum(n) - n, n)) / (n[seg] - 1)
    return p0[seg] + t[:, None] * (p1[seg] - p0[seg]), seg


def interface_hausdorff(mesh, labels, step=0.05) -> float:
    """Worst over label pairs of the Hausdorff distance between the mesh's edges between a and
    b and the inter-pixel boundary between a and b (sampled; exact within step / 2)."""
    e, mlo, mhi = mesh_interfaces(mesh)
    crack, clo, chi = crack_segments(labels)
    if len(e) == 0 and len(crack) == 0:
        return 0.0
    if len(e) == 0 or len(crack) == 0:
        return np.inf
    vals = np.unique(np.asarray(labels))
    code = {int(v): k for k, v in enumerate(vals)}

    def lift(pts, lo, hi):  # pair code as a third coordinate, far apart
        c = np.array([code[int(a)] * len(vals) + code[int(b)] for a, b in zip(lo, hi, strict=True)])
        return np.c_[pts, 1e4 * c.astype(float)]

    pm, sm = _sample(mesh.points[e[:, 0]], mesh.points[e[:, 1]], step)
    pc, sc = _sample(crack[:, 0], crack[:, 1], step)
    qm = lift(pm, mlo[sm], mhi[sm])
    qc = lift(pc, clo[sc], chi[sc])
    d1 = cKDTree(qc).query(qm)[0].max()
    d2 = cKDTree(qm).query(qc)[0].max()
    return float(max(d1, d2))


def image_junctions(labels) -> np.ndarray:
    """Corners where three or more labels meet (not a three-label saddle), and border corners
    where an interface meets the border."""
    lab = np.asarray(labels)
    H, W = lab.shape
    out = []
    for i in range(H - 1):
        for j in range(W - 1):
            a, b, c, d = lab[i, j], lab[i, j + 1], lab[i + 1, j], lab[i + 1, j + 1]
            if len({a, b, c, d}) >= 3:
                saddle = (a == d and a != b and a != c) or (b == c and b != a and b != d)
                if not saddle:
                    out.append((i + 0.5, j + 0.5))
    for j in np.flatnonzero(lab[0, :-1] != lab[0, 1:]):
        out.append((-0.5, j + 0.5))
    for j in np.flatnonzero(lab[-1, :-1] != lab[-1, 1:]):
        out.append((H - 0.5, j + 0.5))
    for i in np.flatnonzero(lab[:-1, 0] != lab[1:, 0]):
        out.append((i + 0.5, -0.5))
    for i in np.flatnonzero(lab[:-1, -1] != lab[1:, -1]):
        out.append((i + 0.5, W - 0.5))
    return np.array(out, float).reshape(-1, 2)


def mesh_junctions(mesh) -> np.ndarray:
    """Vertices where three or more labels meet, or two on the image border."""
    H, W = mesh.shape
    labs = [set() for _ in range(mesh.n_points)]
    for t, v in zip(mesh.triangles.tolist(), mesh.phase.tolist(), strict=True):
        for p in t:
            labs[p].add(v)
    n = np.array([len(s) for s in labs])
    p = mesh.points
    border = (
        np.isclose(p[:, 0], -0.5)
        | np.isclose(p[:, 0], H - 0.5)
        | np.isclose(p[:, 1], -0.5)
        | np.isclose(p[:, 1], W - 0.5)
    )
    return p[(n >= 3) | (border & (n >= 2))]


def centres_off_label(mesh, labels) -> np.ndarray:
    """(K, 2) pixel centres not in (nor on the boundary of) a triangle of their own label.

    Point location by matplotlib's trapezoid map on (col, row); a centre found in a triangle of
    another label is accepted only if it lies on that triangle's boundary and inside or on an
    own-label triangle (brute force over them).
    """
    from matplotlib.tri import Triangulation

    lab = np.asarray(labels)
    H, W = lab.shape
    pts = mesh.points
    tri = Triangulation(pts[:, 1], pts[:, 0], mesh.triangles)
    r, c = np.mgrid[0:H, 0:W]
    r, c = r.ravel(), c.ravel()
    found = tri.get_trifinder()(c.astype(float), r.astype(float))
    own = lab[r, c]
    bad = (found < 0) | (mesh.phase[np.maximum(found, 0)] != own)
    q = np.c_[r[bad], c[bad]].astype(float)
    ok = np.zeros(len(q), bool)
    P = pts[mesh.triangles]  # (T, 3, 2)
    for k in range(len(q)):
        if found[bad][k] >= 0:
            a = P[found[bad][k]]
            d = min(_point_segment(q[k], a[m], a[(m + 1) % 3]) for m in range(3))
            if d >= 1e-9:
                continue
        sel = P[mesh.phase == own[bad][k]]
        ok[k] = bool(np.any(_barycentric_min(q[k], sel) >= -1e-9))
    return q[~ok]


def _point_segment(q, a, b):
    ab = b - a
    t = np.clip(np.dot(q - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(q - a - t * ab))


def _barycentric_min(q, P):
    """Smallest barycentric coordinate of q in each triangle of P (T, 3, 2)."""
    a, b, c = P[:, 0], P[:, 1], P[:, 2]

    def cross(u, v):
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    area = cross(b - a, c - a)
    la = cross(b - q, c - q) / area
    lb = cross(c - q, a - q) / area
    return np.minimum(np.minimum(la, lb), 1.0 - la - lb)


def assert_faithful(result, labels, connectivity=2):
    """The report's checks and the independent properties."""
    lab = np.asarray(labels)
    H, W = lab.shape
    mesh, rep = result.mesh, result.report
    assert rep is not None and rep.ok, rep.summary()
    assert all(rep.checks.values()), rep.checks
    assert rep.topology["match"] and rep.adjacency["match"] and rep.junctions["match"]
    # the labels are the input's own values, every one present
    assert mesh.phase.dtype == np.int64
    assert set(np.unique(mesh.phase).tolist()) == set(np.unique(lab).tolist())
    # a tiling of the rectangle: exact area, no flat or inverted triangle
    areas = mesh.areas()
    assert np.all(areas > 0)
    assert abs(areas.sum() - H * W) <= 1e-9 * H * W
    assert mesh.points[:, 0].min() == -0.5 and mesh.points[:, 0].max() == H - 0.5
    assert mesh.points[:, 1].min() == -0.5 and mesh.points[:, 1].max() == W - 0.5
    # every pixel centre in a triangle of its own label
    off = centres_off_label(mesh, lab)
    assert len(off) == 0, f"{len(off)} pixel centres off their label, e.g. {off[:5].tolist()}"
    # components per label under the saddle rule, as in the image
    assert mesh_components(mesh) == image_components(lab, connectivity)
    # which labels touch, and where three meet
    assert mesh_pairs(mesh) == image_pairs(lab)
    ji, jm = image_junctions(lab), mesh_junctions(mesh)
    assert len(ji) == len(jm), (len(ji), len(jm))
    if len(ji):
        assert cKDTree(jm).query(ji)[0].max() <= 1.0
        assert cKDTree(ji).query(jm)[0].max() <= 1.0
    # the boundary graph's junctions are the image's
    g = boundary_graph(lab, connectivity=connectivity)
    assert {tuple(p) for p in g.junctions.tolist()} == {tuple(p) for p in ji.tolist()}
    # interfaces within 1 px of the inter-pixel boundary of the same pair of labels
    assert interface_hausdorff(mesh, lab) <= 1.0 + 0.05


# ---------------------------------------------------------------------------------------------
# the cases
# ---------------------------------------------------------------------------------------------


def two_squares():
    lab = np.zeros((34, 50), np.int64)
    lab[7:27, 5:25] = 1
    lab[7:27, 25:45] = 2
    return lab


def four_at_a_corner():
    lab = np.empty((40, 46), np.int64)
    lab[:17, :21] = 1
    lab[:17, 21:] = 2
    lab[17:, :21] = 3
    lab[17:, 21:] = 4
    return lab


def checkerboard_cells():
    lab = np.zeros((40, 40), np.int64)
    i, j = np.indices((30, 30)) // 5
    lab[5:35, 5:35] = 1 + (i + j) % 3
    return lab


def checkerboard_pixels():
    lab = np.zeros((20, 22), np.int64)
    i, j = np.indices((10, 12))
    lab[5:15, 5:17] = 1 + (i + 2 * j) % 3
    return lab


def nested():
    r, c = np.mgrid[0:60, 0:64]
    d = np.hypot(r - 29.6, c - 32.3)
    lab = np.zeros((60, 64), np.int64)
    lab[d < 26] = 3
    lab[d < 16] = 2
    lab[d < 7] = 1
    return lab


def touching_every_side():
    lab = np.full((40, 50), 5, np.int64)
    lab[:8, :9] = 1  # top-left corner
    lab[:6, 20:30] = 2  # top side
    lab[:10, 42:] = 3  # top-right corner
    lab[15:27, 44:] = 4  # right side
    lab[33:, 43:] = 6  # bottom-right corner
    lab[34:, 18:31] = 7  # bottom side
    lab[-1, 0] = 8  # bottom-left corner pixel
    lab[16:24, :4] = 9  # left side
    lab[18:22, 18:30] = 0  # a block inside
    return lab


def line_between():
    lab = np.full((30, 36), 1, np.int64)
    lab[:, 18:] = 3
    lab[:, 17] = 2  # a 1-px vertical line from top to bottom
    return lab


def diagonal_line_between():
    lab = np.zeros((30, 30), np.int64)
    i, j = np.indices(lab.shape)
    lab[j > i] = 1
    lab[j < i] = 3
    lab[j == i] = 2  # a 1-px diagonal line, joined at three-label saddles
    return lab


def one_pixel():
    lab = np.zeros((15, 17), np.int64)
    lab[7, 8] = 4
    lab[:, 12:] = 1
    lab[5, 12] = 2  # one pixel on the interface 0|1
    lab[0, 0] = 3  # one pixel in the corner
    return lab


def many_labels():
    rng = np.random.default_rng(0)
    values = rng.permutation(256)
    cells = values.reshape(16, 16)
    return np.kron(cells, np.ones((7, 7), np.int64))


def odd_values():
    lab = np.zeros((40, 48), np.int64)
    lab[4:20, 5:30] = 7
    lab[12:36, 22:44] = 65535
    lab[25:38, 3:18] = -3
    lab[15:18, 10:14] = 0
    return lab


def instances():
    from skimage.data import binary_blobs
    from skimage.feature import peak_local_max
    from skimage.segmentation import watershed

    x = binary_blobs(256, blob_size_fraction=0.1, volume_fraction=0.5, rng=2)
    dist = ndi.distance_transform_edt(x)
    peaks = peak_local_max(dist, min_distance=5, labels=ndi.label(x)[0])
    markers = np.zeros(x.shape, np.int64)
    markers[tuple(peaks.T)] = np.arange(1, len(peaks) + 1)
    return watershed(-dist, markers, mask=x).astype(np.int64)


def grains(shape=(200, 200), n=120, seed=1):
    rng = np.random.default_rng(seed)
    seeds = np.c_[rng.uniform(0, shape[0], n), rng.uniform(0, shape[1], n)]
    r, c = np.mgrid[0 : shape[0], 0 : shape[1]]
    _, idx = cKDTree(seeds).query(np.c_[r.ravel(), c.ravel()])
    return (idx.reshape(shape) + 1).astype(np.int64)


def camera_phases():
    from skimage.data import camera
    from skimage.filters import threshold_multiotsu
    from skimage.transform import downscale_local_mean

    img = downscale_local_mean(camera().astype(float), (2, 2))
    return np.digitize(img, threshold_multiotsu(img, classes=3)).astype(np.int64)


CASES = {
    "two_squares": two_squares,
    "four_at_a_corner": four_at_a_corner,
    "checkerboard_cells": checkerboard_cells,
    "checkerboard_pixels": checkerboard_pixels,
    "nested": nested,
    "touching_every_side": touching_every_side,
    "line_between": line_between,
    "diagonal_line_between": diagonal_line_between,
    "one_pixel": one_pixel,
    "many_labels": many_labels,
    "odd_values": odd_values,
    "instances": instances,
    "grains": grains,
    "camera_phases": camera_phases,
}


@functools.cache
def meshed(name):
    lab = CASES[name]()
    return lab, mesh_labels(lab, seed=0)


@pytest.mark.parametrize("name", list(CASES))
def test_label_images_are_meshed_faithfully(name):
    lab, result = meshed(name)
    assert_faithful(result, lab)
    assert result.mask is None
    assert np.array_equal(result.labels, lab)


def test_mesh_labels_is_the_package_function():
    import morphomesh

    if hasattr(morphomesh, "mesh_labels"):
        assert morphomesh.mesh_labels is mesh_labels


def test_the_cases_are_what_they_claim():
    assert len(np.unique(many_labels())) == 256
    assert set(np.unique(odd_values()).tolist()) == {0, 7, 65535, -3}
    assert len(np.unique(grains())) >= 100 and 0 not in grains()
    assert len(np.unique(instances())) > 10
    assert set(np.unique(camera_phases()).tolist()) == {0, 1, 2}
    assert camera_phases().shape == (256, 256)
    # instances touch each other, not only the background
    assert any(a > 0 for a, _ in image_pairs(instances()))


def test_binary_labels_are_mesh_image():
    from skimage.data import horse

    mask = horse() == 0
    a = mesh_labels(mask.astype(int), seed=0)
    b = mesh_image(mask, seed=0)
    assert a.mesh.n_triangles == b.mesh.n_triangles
    assert a.report.topology["mesh"] == b.report.topology["mesh"]
    assert a.report.topology["image"] == b.report.topology["image"]
    assert np.array_equal(a.mesh.triangles, b.mesh.triangles)
    assert np.array_equal(a.mesh.points, b.mesh.points)
    assert np.array_equal(a.mesh.phase, b.mesh.phase)
    assert_faithful(a, mask.astype(int))


def test_same_seed_same_mesh():
    lab = grains((120, 140), n=12, seed=5)
    run = mesh_labels(lab, seed=3, report=False)
    assert len(run.interior) > 0  # grains large enough for the hit-and-run points
    a = run.mesh
    b = mesh_labels(lab, seed=3, report=False).mesh
    assert np.array_equal(a.points, b.points)
    assert np.array_equal(a.triangles, b.triangles)
    assert np.array_equal(a.phase, b.phase)
    c = mesh_labels(lab, seed=4, report=False).mesh
    assert not (a.points.shape == c.points.shape and np.array_equal(a.points, c.points))


# ---------------------------------------------------------------------------------------------
# the saddle rule
# ---------------------------------------------------------------------------------------------


def _embedded(block, background, size=10):
    lab = np.full((size, size), background, np.int64)
    lab[4:6, 4:6] = block
    return lab


@pytest.mark.parametrize("connectivity", [1, 2])
@pytest.mark.parametrize(
    "block, background, joined",
    [
        ([[1, 2], [2, 1]], 0, {2: 2, 1: 1}),  # higher priority (2) joins with connectivity 2
        ([[2, 1], [1, 2]], 0, {2: 2, 1: 1}),
        ([[1, 0], [0, 1]], 0, {2: 1, 1: 0}),  # the binary case: X 8-connected
        ([[-3, 4], [4, -3]], 0, {2: 4, 1: -3}),  # negative labels rank by value, above 0
        ([[0, 7], [7, 0]], 9, {2: 7, 1: 0}),  # 0 is lowest even inside a higher background
    ],
)
def test_two_label_saddle_follows_priority(block, background, joined, connectivity):
    lab = _embedded(block, background)
    result = mesh_labels(lab, connectivity=connectivity, seed=0)
    assert_faithful(result, lab, connectivity)
    winner = joined[connectivity]
    loser = ({int(v) for v in np.ravel(block)} - {winner}).pop()
    topo = result.report.topology["mesh"]
    assert topo[winner]["components"] == 1
    if loser != background:
        assert topo[loser]["components"] == 2
    assert mesh_components(result.mesh)[winner] == 1
    assert result.report.topology["image"] == topo


@pytest.mark.parametrize("connectivity", [1, 2])
@pytest.mark.parametrize(
    "block, background",
    [
        ([[1, 2], [3, 1]], 5),
        ([[0, 2], [3, 0]], 5),  # the diagonal label joins even with the lowest priority
        ([[4, 9], [1, 4]], 0),
        ([[2, 1], [1, 3]], 0),  # anti-diagonal
    ],
)
def test_three_label_saddle_joins_the_diagonal(block, background, connectivity):
    lab = _embedded(block, background)
    result = mesh_labels(lab, connectivity=connectivity, seed=0)
    assert_faithful(result, lab, connectivity)
    b = np.asarray(block)
    diag = int(b[0, 0]) if b[0, 0] == b[1, 1] else int(b[0, 1])
    others = sorted({int(v) for v in b.ravel()} - {diag})
    topo = result.report.topology["mesh"]
    assert topo[diag]["components"] == 1
    assert mesh_components(result.mesh)[diag] == 1
    # the two others do not touch
    assert tuple(others) not in mesh_pairs(result.mesh)
    assert [others[0], others[1]] not in result.report.adjacency.get("extra_in_mesh", [])


def test_checkerboard_follows_the_rule_with_both_connectivities():
    lab = np.zeros((16, 16), np.int64)
    lab[4:12, 4:12] = 1 + (np.indices((8, 8)).sum(0) % 2)  # labels 1 and 2 in a checkerboard
    for conn, winner in ((2, 2), (1, 1)):
        result = mesh_labels(lab, connectivity=conn, seed=0)
        assert_faithful(result, lab, conn)
        topo = result.report.topology["mesh"]
        loser = 3 - winner
        assert topo[winner]["components"] == 1
        assert topo[loser]["components"] == np.count_nonzero(lab == loser)


# ---------------------------------------------------------------------------------------------
# the report fails when the mesh is wrong
# ---------------------------------------------------------------------------------------------


def test_relabelled_triangle_fails_the_report():
    lab, result = meshed("nested")
    mesh = result.mesh
    # the largest triangle of label 3, given the label 1 (not adjacent to 3)
    k = int(np.argmax(np.where(mesh.phase == 3, mesh.areas(), 0.0)))
    phase = mesh.phase.copy()
    phase[k] = 1
    bad = dataclasses.replace(mesh, phase=phase)
    rep = fidelity_report(bad, lab)
    assert not rep.ok
    assert not rep.checks["topology_kept"]
    assert not rep.checks["adjacency_kept"]
    assert rep.pixels_in_other_label > 0
    assert len(centres_off_label(bad, lab)) == rep.pixels_in_other_label
    # the untouched mesh passes
    assert fidelity_report(mesh, lab).ok


def test_moved_junction_fails_the_report():
    lab, result = meshed("four_at_a_corner")
    mesh = result.mesh
    j = np.array([16.5, 20.5])  # where the four labels meet
    k = int(np.argmin(np.linalg.norm(mesh.points - j, axis=1)))
    assert np.allclose(mesh.points[k], j)
    pts = mesh.points.copy()
    pts[k] += [1.5 * 0.6, 1.5 * 0.8]  # 1.5 px away
    bad = dataclasses.replace(mesh, points=pts)
    rep = fidelity_report(bad, lab)
    assert not rep.ok
    assert rep.junctions["max_distance"] >= 1.4
    assert not (
        rep.checks["junctions_within_1px"] and rep.checks["hausdorff_interpixel_at_most_1px"]
    )
    assert interface_hausdorff(bad, lab) > 1.0


def test_label_missing_from_the_mesh_fails_the_report():
    lab, result = meshed("two_squares")
    other = lab.copy()
    other[12:20, 10:16] = 42  # a label the mesh lacks
    rep = fidelity_report(result.mesh, other)
    assert not rep.ok
    assert not rep.checks["topology_kept"]
    assert not rep.checks["adjacency_kept"]
    assert rep.pixels_in_other_label >= 48


def test_image_with_a_label_missing_fails_the_report():
    lab, result = meshed("two_squares")
    other = lab.copy()
    other[other == 2] = 1  # the mesh has a label the image lacks
    rep = fidelity_report(result.mesh, other)
    assert not rep.ok
    assert not rep.checks["conforming"]


# ---------------------------------------------------------------------------------------------
# random label images
# ---------------------------------------------------------------------------------------------


@st.composite
def label_images(draw):
    h = draw(st.integers(3, 24))
    w = draw(st.integers(3, 24))
    n = draw(st.integers(2, 5))
    values = draw(st.lists(st.integers(-5, 300), min_size=n, max_size=n, unique=True))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    kind = draw(st.sampled_from(["blocks", "coarse", "noise"]))
    if kind == "blocks":  # random rectangles painted over a background: labels touch
        lab = np.full((h, w), values[0], np.int64)
        for _ in range(draw(st.integers(1, 8))):
            r0, c0 = rng.integers(0, h), rng.integers(0, w)
            r1, c1 = rng.integers(r0 + 1, h + 1), rng.integers(c0 + 1, w + 1)
            lab[r0:r1, c0:c1] = values[rng.integers(1, n)]
    elif kind == "coarse":  # random labels on a coarse grid, upsampled
        f = draw(st.integers(2, 5))
        cells = rng.choice(values, size=(-(-h // f), -(-w // f)))
        lab = np.kron(cells, np.ones((f, f), np.int64))[:h, :w]
    else:  # random labels per pixel (saddles everywhere)
        lab = rng.choice(values, size=(h, w)).astype(np.int64)
    return np.ascontiguousarray(lab)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(lab=label_images(), connectivity=st.sampled_from([1, 2]), seed=st.integers(0, 5))
def test_random_label_images_keep_every_invariant(lab, connectivity, seed):
    assume(len(np.unique(lab)) >= 2)
    result = mesh_labels(lab, connectivity=connectivity, seed=seed, spacing=6, interior_spacing=5)
    assert_faithful(result, lab, connectivity)


@pytest.mark.parametrize("shape", [(1, 2), (1, 9), (2, 1), (7, 1)])
def test_one_row_or_column_strips_with_the_numpy_code(shape):
    """Found by the local sweep: two-label strips crashed the report's numpy crack lookup."""
    from morphomesh import _kernels

    lab = (np.arange(shape[0] * shape[1]).reshape(shape) % 3 == 1).astype(int)
    with _kernels.use_kernels(False):
        res = mesh_labels(lab, seed=0)
        binary = mesh_image(lab.astype(bool), seed=0)
    assert res.report.ok and binary.report.ok
    assert set(np.unique(res.mesh.phase)) == set(np.unique(lab))
