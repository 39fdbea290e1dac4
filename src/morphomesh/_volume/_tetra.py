"""The constrained tetrahedralisation of the simplified surface (TetGen), and the label of every
tetrahedron.

TetGen (`tetgen`, AGPL) tetrahedralises the piecewise linear complex of all the surface
triangles (interfaces and box sides) and the interior points, keeping every surface triangle as
a face (``-Y``: no point is added on the surface) and refining inside to the radius-edge bound
(``-q``). Each tetrahedron then takes the label of its region: the regions are the components of
the tetrahedra joined through faces that are not surface triangles, and each is named by the
label on the matching side of a surface triangle it touches; a region named twice, or never, is
an error (the surface would not separate the labels).
"""

from __future__ import annotations

import os
from contextlib import contextmanager, suppress

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["label_tetrahedra", "tetrahedralize"]


def tetrahedralize(
    points, triangles, interior=None, *, radius_edge: float = 2.0, min_dihedral: float = 10.0
):
    """Tetrahedra of the complex (physical coordinates); returns (nodes, tets)."""
    try:
        import tetgen
    except ImportError as exc:  # pragma: no cover - the extra is missing
        raise ImportError(
            "meshing a volume needs TetGen: pip install 'morphomesh[volume]' (tetgen, AGPL)"
        ) from exc
    pts = np.asarray(points, np.float64)
    if interior is not None and len(interior):
        pts = np.concatenate([pts, np.asarray(interior, np.float64)])
    tg = tetgen.TetGen(pts, np.asarray(triangles, np.int32))
    # the switches pq<ratio>/<angle>YO9/7o/150Q as keywords (a switches string makes the wheel
    # print to C stdout): quality with no Steiner point on the surface, strongest optimisation
    # aiming at dihedral angles under 150° (TetGen's default 165°: measured on an MRI-like
    # block, nuclei and a torus, the smallest angle 1.1-1.7° -> 2.1-2.6° and half to a third
    # of the tetrahedra under 5°, the count the same), quiet
    with _no_skipped_files():
        nodes, tets, _, _ = tg.tetrahedralize(
            plc=True,
            quality=True,
            nobisect=True,
            minratio=float(radius_edge),
            mindihedral=float(min_dihedral),
            opt_max_flip_level=9,
            opt_scheme=7,
            optmaxdihedral=150.0,
            quiet=True,
        )
    if not np.array_equal(nodes[: len(pts)], pts):
        raise RuntimeError("TetGen moved an input point")
    return nodes, np.asarray(tets, np.int64)


#: What TetGen writes into the working directory when it refuses a surface (the faces it
#: found intersecting), whatever its quiet switch says.
_SKIPPED = ("_skipped.node", "_skipped.face")


@contextmanager
def _no_skipped_files():
    """TetGen's `_SKIPPED` files, if it writes them here, removed again (files of those names
    that were there before, and not rewritten, are left alone)."""
    before = {}
    for name in _SKIPPED:
        try:
            before[name] = os.stat(name).st_mtime_ns
        except OSError:
            before[name] = None
    try:
        yield
    finally:
        for name in _SKIPPED:
            try:
                now = os.stat(name).st_mtime_ns
            except OSError:
                continue
            if before[name] is None or now != before[name]:
                with suppress(OSError):
                    os.remove(name)


def label_tetrahedra(nodes, tets, triangles, back, front):
    """(K,) rank of each tetrahedron's region, from the sides of the surface triangles."""
    tets = np.asarray(tets, np.int64)
    nodes = np.asarray(nodes, np.float64)
    n_points = len(nodes)
    K = len(tets)
    faces = np.concatenate(
        [tets[:, [1, 2, 3]], tets[:, [0, 3, 2]], tets[:, [0, 1, 3]], tets[:, [0, 2, 1]]]
    )
    opposite = np.concatenate([tets[:, 0], tets[:, 1], tets[:, 2], tets[:, 3]])
    # make every face outward: its normal points away from the opposite vertex
    p = nodes[faces]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    inward = np.einsum("ij,ij->i", n, nodes[opposite] - p[:, 0]) > 0
    faces[inward] = faces[inward][:, ::-1]
    owner = np.tile(np.arange(K), 4)
    sf = np.sort(faces, axis=1)
    fkey = (sf[:, 0] * n_points + sf[:, 1]) * n_points + sf[:, 2]
    st = np.sort(np.asarray(triangles, np.int64), axis=1)
    skey = (st[:, 0] * n_points + st[:, 1]) * n_points + st[:, 2]
    order = np.argsort(skey)
    skey_sorted = skey[order]
    pos = np.searchsorted(skey_sorted, fkey)
    pos = np.minimum(pos, len(skey_sorted) - 1)
    on_surface = skey_sorted[pos] == fkey
    # regions: tets joined through the faces that are not surface triangles
    o = np.argsort(fkey, kind="stable")
    fk = fkey[o]
    ow = owner[o]
    surf_o = on_surface[o]
    pair = np.flatnonzero((fk[1:] == fk[:-1]) & ~surf_o[1:])
    g = coo_matrix((np.ones(len(pair), np.int8), (ow[pair], ow[pair + 1])), shape=(K, K))
    nreg, region = connected_components(g, directed=False)
    # name each region from the surface triangles it touches: the tet's outward face against
    # the triangle's orientation gives the side
    tri_idx = order[pos[on_surface]]
    tri = np.asarray(triangles, np.int64)[tri_idx]
    f = faces[on_surface]
    # orientation of the tet's outward face against the triangle's: same cyclic order means the
    # triangle's normal points out of the tet, so the tet is on its back side
    same = _same_cycle(f, tri)
    side_label = np.where(same, np.asarray(back)[tri_idx], np.asarray(front)[tri_idx])
    reg = region[owner[on_surface]]
    lab = np.full(nreg, -2, np.int64)
    lab[reg] = side_label
    # every region named exactly one way
    check = lab[reg] != side_label
    if np.any(check) or np.any(lab < 0):
        raise RuntimeError(
            "the surface does not separate the labels: "
            f"{int(np.sum(lab < 0))} regions without a label, {int(np.sum(check))} conflicts"
        )
    return lab[region]


def _same_cycle(a, b):
    """Rows of a and b (triangles with the same vertices) have the same cyclic order."""
    # rotate a so that its smallest vertex comes first, likewise b, and compare the second
    ra = np.argmin(a, axis=1)
    rb = np.argmin(b, axis=1)
    a1 = a[np.arange(len(a)), (ra + 1) % 3]
    b1 = b[np.arange(len(b)), (rb + 1) % 3]
    return a1 == b1
