"""The constrained tetrahedralisation of the simplified surface (TetGen), the label of every
tetrahedron, and the optimisation of the tetrahedra inside each label (gmsh).

TetGen (`tetgen`, AGPL) tetrahedralises the piecewise linear complex of all the surface
triangles (interfaces and box sides) and the interior points, keeping every surface triangle as
a face (``-Y``: no point is added on the surface) and refining inside to the radius-edge bound
(``-q``). Each tetrahedron then takes the label of its region: the regions are the components of
the tetrahedra joined through faces that are not surface triangles, and each is named by the
label on the matching side of a surface triangle it touches; a region named twice, or never, is
an error (the surface would not separate the labels).

TetGen's refinement bounds the radius-edge ratio, not the dihedral angles: it leaves slivers
(measured: smallest dihedral 1.2-2.2°, 5th percentile 14-16° on nuclei, an MRI-like block, a
torus and grains). `optimize_tetrahedra` hands each label's tetrahedra to gmsh's tetrahedral
optimiser (`gmsh`, GPL-2.0+), which swaps edges and faces and moves the interior nodes inside
each label, never a surface node and never across a surface triangle: the surface, and so every
fidelity figure, is unchanged, and the 5th percentile rose to 20.8-22.4° on the same volumes.
"""

from __future__ import annotations

import os
import threading
import warnings
from contextlib import contextmanager, suppress

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .._geometry import triangle_keys

__all__ = ["label_tetrahedra", "optimize_tetrahedra", "tetrahedralize"]

#: gmsh's optimiser works on the tetrahedra whose quality (gmsh's gamma, 1 for the regular
#: tetrahedron) is under this (its default 0.3): measured on nuclei and an MRI-like block, 0.5
#: takes the 5th percentile of the smallest dihedral angle from 18.7-20.3° (0.3) to 20.8-22.3°
#: for 0.1 s more.
OPTIMIZE_THRESHOLD = 0.5


def tetrahedralize(
    points,
    triangles,
    interior=None,
    *,
    radius_edge: float = 2.0,
    min_dihedral: float = 10.0,
    voxel_size=None,
):
    """Tetrahedra of the complex; returns (nodes, tets).

    With `voxel_size`, `points` and `interior` are in voxels and the complex is tetrahedralised
    in physical space (``points * voxel_size``, the nodes returned there too). TetGen can fail
    to recover a surface edge there without saying so (seen on a random 10×11×9 volume with
    voxels of 0.5×3×3: two triangles of a non-planar pair lost their diagonal); every surface
    triangle is checked to be a face, and where one is missing the same complex is
    tetrahedralised again in voxel space, which an affine map carries to physical space as a
    valid constrained tetrahedralisation (only its quality refinement was judged there)."""
    try:
        import tetgen  # noqa: F401
    except ImportError as exc:  # pragma: no cover - the extra is missing
        raise ImportError(
            "meshing a volume needs TetGen: pip install 'morphomesh[volume]' (tetgen, AGPL)"
        ) from exc
    pts = np.asarray(points, np.float64)
    if interior is not None and len(interior):
        pts = np.concatenate([pts, np.asarray(interior, np.float64).reshape(-1, 3)])
    tri = np.asarray(triangles, np.int64)
    scale = None if voxel_size is None else np.asarray(voxel_size, np.float64)
    physical = pts if scale is None else pts * scale
    nodes, tets = _tetgen(physical, tri, radius_edge, min_dihedral)
    if _missing_faces(tets, tri) and scale is not None and np.any(scale != scale[0]):
        nodes, tets = _tetgen(pts, tri, radius_edge, min_dihedral)
        nodes = nodes * scale  # the input rows: the same product as `physical`
    missing = _missing_faces(tets, tri)
    if missing:
        raise RuntimeError(
            f"TetGen did not keep {missing} of the {len(tri)} surface triangles as faces of "
            "its tetrahedra"
        )
    return nodes, tets


def _tetgen(pts, triangles, radius_edge: float, min_dihedral: float):
    """One TetGen run on the complex (points (N, 3), triangles) with the project's switches."""
    import tetgen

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


def _missing_faces(tets, triangles) -> int:
    """How many of the triangles are not a face of the tetrahedra."""
    if not len(triangles):
        return 0
    f = np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]],
                        tets[:, [0, 1, 2]]])  # fmt: skip
    tkey, fkey = triangle_keys(np.asarray(triangles, np.int64), f)
    return int(np.count_nonzero(~np.isin(tkey, fkey)))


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
    fkey, skey = triangle_keys(faces, np.asarray(triangles, np.int64))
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


_GMSH_LOCK = threading.Lock()


def optimize_tetrahedra(
    nodes, tets, rank, triangles, n_fixed: int, *, threshold=OPTIMIZE_THRESHOLD
):
    """Each label's tetrahedra optimised by gmsh; returns ``(nodes, tets, rank, True)``, or the
    input unchanged and False when gmsh cannot be loaded (not installed, or its library missing
    a system library) or its result fails a check (with a warning).

    The first `n_fixed` nodes (the surface's) and the `triangles` stay as they are: the
    triangles bound one discrete volume per label, whose interior nodes gmsh may move and whose
    tetrahedra it may swap. Nodes no tetrahedron uses any more are dropped (the fixed ones
    kept, in their order). The result is checked: the fixed nodes unmoved, every triangle a
    face, every tetrahedron positive.
    """
    try:
        import gmsh
    except (ImportError, OSError):  # not installed, or its library cannot load (libGLU, ...)
        return nodes, tets, rank, False
    try:
        out = _gmsh_optimize(gmsh, nodes, tets, rank, triangles, n_fixed, threshold)
    except Exception as exc:  # gmsh failed: TetGen's tetrahedra are a valid mesh
        out, why = None, f"gmsh failed ({exc})"
    else:
        why = _optimized_wrong(out, nodes, triangles, n_fixed)
    if why:
        warnings.warn(
            f"morphomesh: {why}; the tetrahedra are TetGen's, not optimised", RuntimeWarning,
            stacklevel=2,
        )  # fmt: skip
        return nodes, tets, rank, False
    return (*out, True)


def _optimized_wrong(out, nodes, triangles, n_fixed: int) -> str:
    """What is wrong with gmsh's result ('' for nothing)."""
    new_nodes, t, _ = out
    if not np.array_equal(new_nodes[:n_fixed], np.asarray(nodes, np.float64)[:n_fixed]):
        return "gmsh moved a surface node"
    if _missing_faces(t, triangles):
        return "gmsh lost a surface triangle"
    p = new_nodes[t]
    if np.any(np.einsum("ij,ij->i", p[:, 1] - p[:, 0],
                        np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0])) <= 0):  # fmt: skip
        return "gmsh left an inverted tetrahedron"
    return ""


def _gmsh_optimize(gmsh, nodes, tets, rank, triangles, n_fixed: int, threshold):
    """gmsh's optimiser on each label's tetrahedra (see `optimize_tetrahedra`): the nodes (the
    unused ones dropped), the tetrahedra and their ranks."""
    nodes = np.asarray(nodes, np.float64)
    tets = np.asarray(tets, np.int64)
    rank = np.asarray(rank, np.int64)
    labels = np.unique(rank)
    owner = np.full(len(nodes), -1, np.int64)
    owner[tets.ravel()] = np.repeat(rank, 4)
    with _GMSH_LOCK:
        mine = not gmsh.isInitialized()
        if mine:
            gmsh.initialize(["-noenv"], readConfigFiles=False, interruptible=False)
        else:
            before_model = gmsh.model.getCurrent()
            saved = {k: gmsh.option.getNumber(k) for k in _GMSH_OPTIONS}
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.option.setNumber("General.NumThreads", 1)
            gmsh.option.setNumber("Mesh.OptimizeThreshold", float(threshold))
            gmsh.model.add("morphomesh-optimize")
            gmsh.model.addDiscreteEntity(2, 1)
            fixed = np.arange(n_fixed)
            gmsh.model.mesh.addNodes(2, 1, fixed + 1, nodes[:n_fixed].ravel())
            gmsh.model.mesh.addElementsByType(1, 2, [], np.asarray(triangles, np.int64).ravel() + 1)
            for lab in labels:
                gmsh.model.addDiscreteEntity(3, int(lab) + 1, [1])
                free = np.flatnonzero(owner[n_fixed:] == lab) + n_fixed
                if len(free):
                    gmsh.model.mesh.addNodes(3, int(lab) + 1, free + 1, nodes[free].ravel())
            for lab in labels:
                gmsh.model.mesh.addElementsByType(
                    int(lab) + 1, 4, [], tets[rank == lab].ravel() + 1
                )
            gmsh.model.mesh.optimize("", force=True)
            tags, xyz, _ = gmsh.model.mesh.getNodes()
            new_nodes = np.zeros((int(tags.max()) + 1, 3))
            new_nodes[tags] = np.asarray(xyz).reshape(-1, 3)
            out_t, out_r = [], []
            for lab in labels:
                _, conn = gmsh.model.mesh.getElementsByType(4, int(lab) + 1)
                out_t.append(np.asarray(conn, np.int64).reshape(-1, 4) - 1)
                out_r.append(np.full(len(out_t[-1]), lab, np.int64))
        finally:
            if mine:
                gmsh.finalize()
            else:
                gmsh.model.remove()
                with suppress(Exception):
                    gmsh.model.setCurrent(before_model)
                for k, v in saved.items():
                    gmsh.option.setNumber(k, v)
    new_nodes = new_nodes[1:]
    t = np.concatenate(out_t)
    r = np.concatenate(out_r)
    # drop the nodes no tetrahedron uses any more, keep the fixed ones in their order
    keep = np.zeros(len(new_nodes), bool)
    keep[:n_fixed] = True
    keep[t.ravel()] = True
    index = np.cumsum(keep) - 1
    return new_nodes[keep], index[t], r


#: gmsh options `optimize_tetrahedra` sets, restored when gmsh was the caller's.
_GMSH_OPTIONS = ("General.Terminal", "General.NumThreads", "Mesh.OptimizeThreshold")
