"""Every triangle under the requested angle bound is explained, or the report fails: at an
input angle (two boundary segments), by a seditious edge (Triangle's rule near small input
angles), or in a mesh whose segments Triangle could not split (the periodic fallback)."""

import numpy as np
import pytest

from morphomesh import fidelity_report, mesh_image, mesh_labels
from morphomesh._mesh import Mesh


def _random_labels(seed, shape=(48, 69), n=4):
    return np.random.default_rng(seed).integers(0, n, shape)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_labels_misses_are_all_explained(seed):
    """The fuzzer's case: random 4-label images leave 30-60 triangles under 28° where the
    report could only explain a fifth; Triangle's seditious-edge rule explains the rest."""
    rep = mesh_labels(_random_labels(seed), seed=0).report
    m = rep.min_angle
    assert m["below_bound"] > 20
    assert m["below_bound_seditious"] > 0 and m["below_bound_at_input_angles"] > 0
    assert m["below_bound_unexplained"] == 0
    assert m["below_bound"] == m["below_bound_seditious"] + m["below_bound_at_input_angles"]
    assert rep.ok and rep.checks["angles_under_bound_explained"]
    assert "seditious shortest edge" in rep.summary() and "UNEXPLAINED" not in rep.summary()


def test_coarsening_adds_no_triangle_under_the_bound():
    img = _random_labels(4)
    plain = mesh_labels(img, seed=0).report.min_angle
    rep = mesh_labels(img, seed=0, coarsen=True).report
    assert rep.min_angle["below_bound_unexplained"] == 0 and rep.ok
    assert rep.min_angle["below_bound"] <= plain["below_bound"]


def test_the_periodic_fallback_is_named():
    """A 3-px checkerboard tile whose side rounds do not settle: Triangle meshes it with sides
    it may not split (Y), and says so in the mesh's switches; the report names those."""
    cb = np.add.outer(np.arange(40) // 3, np.arange(52) // 3) % 2
    r = mesh_labels(cb, seed=0, periodic=True)
    assert "Y" in r.mesh.info["triangle_switches"]
    m = r.report.min_angle
    assert m["below_bound"] > 0 and m["below_bound_unexplained"] == 0
    assert m["below_bound_unsplit_segments"] > 0 and r.report.ok
    assert "could not split (Y" in r.report.summary()


def test_an_unexplained_skinny_triangle_fails_the_report():
    """Broken on purpose: an interior vertex pushed toward a neighbour makes triangles under
    the bound that no rule explains; the report fails and says so."""
    mask = np.zeros((60, 60), bool)
    mask[10:50, 12:48] = True
    res = mesh_image(mask, seed=0)
    mesh = res.mesh
    assert res.report.ok and res.report.min_angle.get("below_bound", 0) == 0
    on_edge = np.zeros(mesh.n_points, bool)
    on_edge[np.asarray(mesh.edges).ravel()] = True
    tri = mesh.triangles
    for v in np.flatnonzero(~on_edge):
        nb = np.unique(tri[(tri == v).any(1)])
        nb = nb[nb != v]
        w = nb[np.argmin(np.hypot(*(mesh.points[nb] - mesh.points[v]).T))]
        pts = mesh.points.copy()
        pts[v] += 0.6 * (pts[w] - pts[v])
        bent = Mesh(pts, tri, mesh.phase, mesh.edges, mesh.edge_kind, mesh.edge_side,
                    mesh.edge_phase, mesh.shape)  # fmt: skip
        if np.all(bent.areas() > 0):
            break
    rep = fidelity_report(bent, mask, min_angle_bound=28.0)
    assert rep.min_angle["below_bound_unexplained"] > 0
    assert not rep.ok and not rep.checks["angles_under_bound_explained"]
    assert "UNEXPLAINED" in rep.summary()
    assert set(rep.min_angle["unexplained_triangles"]) <= set(np.flatnonzero((tri == v).any(1)))
