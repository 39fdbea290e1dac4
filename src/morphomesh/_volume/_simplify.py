"""The simplified surface: the exact surface of `_surface` reduced by certified half-edge
collapses (`_simplify_kernels` states the checks), patch by patch, with junction curves and box
edges simplified as chains and their ends kept.

A *patch* is the set of surface triangles between one pair of labels (or between a label and one
side of the box). Its triangles are oriented from the lower rank to the higher (from the
outside into the box on the sides).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .._geometry import unique_rows, unique_values
from ._rule import OUT, Rule
from ._surface import FineSurface, touched_voxels

__all__ = ["Surface", "simplify_surface"]

FREE, CURVE, FIXED = 0, 1, 2

#: Integer units per voxel of the simplified surface's coordinates.
UNIT = 16


@dataclass(frozen=True, eq=False)
class Surface:
    """A surface of patches (the simplified interfaces and box sides).

    Attributes
    ----------
    points : (N, 3) ndarray of int64
        Vertices in 1/16 voxel (`UNIT`).
    triangles : (T, 3) ndarray of int64
        Oriented from `patch_labels[p, 0]` to `patch_labels[p, 1]`.
    patch : (T,) ndarray of int32
    patch_labels : (NP, 2) ndarray of int32
        The ranks on the two sides of each patch (-1: outside the box).
    patch_side : (NP,) ndarray of int8
        The box side of a patch against the outside, -1 for an interface.
    vertex_type : (N,) ndarray of int8
        0 free, 1 on a curve, 2 fixed.
    """

    points: np.ndarray
    triangles: np.ndarray
    patch: np.ndarray
    patch_labels: np.ndarray
    patch_side: np.ndarray
    vertex_type: np.ndarray
    shape: tuple

    @property
    def coords(self) -> np.ndarray:
        """(N, 3) float64 vertex coordinates in voxels."""
        return self.points / UNIT

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)

    def face_fields(self, values) -> dict:
        """The `VolumeMesh` fields of these triangles: ``faces``, ``face_kind`` (1 on a box
        side), ``face_side`` and ``face_phase`` (the label values on the two sides, -1 for the
        outside); `values` is the label value of each rank."""
        lab = self.patch_labels[self.patch]
        values = np.asarray(values)
        side = self.patch_side[self.patch].astype(np.int8)
        return {
            "faces": self.triangles.astype(np.int64),
            "face_kind": (side >= 0).astype(np.int8),
            "face_side": side,
            "face_phase": np.where(lab >= 0, values[np.maximum(lab, 0)], -1).astype(np.int64),
        }


def _patches(surf: FineSurface):
    """Canonical patches: (lo, hi, side) per triangle, triangles flipped to point lo -> hi."""
    lo = np.minimum(surf.back, surf.front)
    hi = np.maximum(surf.back, surf.front)
    side = surf.side.astype(np.int64)
    key = np.stack([lo, hi, side], axis=1)
    uniq, pid = unique_rows(key, return_inverse=True)
    tri = surf.triangles.copy()
    flip = surf.back > surf.front
    tri[flip] = tri[flip][:, ::-1]
    return tri, pid.ravel().astype(np.int32), uniq


def _edge_table(tri: np.ndarray, n: int):
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    t = np.tile(np.arange(len(tri)), 3)
    a, b = np.minimum(e[:, 0], e[:, 1]), np.maximum(e[:, 0], e[:, 1])
    key = a * n + b
    order = np.argsort(key, kind="stable")
    return key[order], t[order], a[order], b[order]


def _classify(tri, pid, n):
    """Vertex types and the feature edges (where the patches meet, or an edge not shared by
    exactly two triangles of one patch)."""
    key, t, a, b = _edge_table(tri, n)
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    counts = np.diff(np.r_[starts, len(key)])
    p = pid[t]
    pmin = np.minimum.reduceat(p, starts)
    pmax = np.maximum.reduceat(p, starts)
    feat = (counts != 2) | (pmin != pmax)
    ea, eb = a[starts], b[starts]
    fa, fb = ea[feat], eb[feat]
    nfeat = np.bincount(np.r_[fa, fb], minlength=n)
    from ._simplify_setup_kernels import vertex_types

    vtype = vertex_types(tri, pid, n, nfeat, fa, fb)
    return vtype, fa, fb


def _chains(vtype, fa, fb, points):
    """Chains of feature edges between fixed vertices (closed loops get three fixed vertices).
    Returns cnb (ordered curve neighbours), vchain, vcpos, chain_start, chain_pts, vtype."""
    from ._simplify_setup_kernels import trace_chains

    n = len(vtype)
    order = np.argsort(np.r_[fa, fb], kind="stable")
    nb = np.r_[fb, fa][order]
    src = np.r_[fa, fb][order]
    start = np.searchsorted(src, np.arange(n + 1))
    vtype = vtype.copy()
    cnb, vchain, vcpos, chain_start, chain_verts = trace_chains(vtype, start, nb, n)
    return cnb, vchain, vcpos, chain_start, points[chain_verts], vtype


def _allowed(rule: Rule, uniq: np.ndarray, surf: FineSurface, pid: np.ndarray):
    """The voxels a patch may pass through, as a CSR over the padded voxels, and the centres that
    must stay within the tolerance of it.

    A patch between labels a and b may pass through the voxels of a and b that have a face
    between a and b (on a box side: the voxels of its label on that side); its centres are
    those voxels' and the centres of the voxels of a and b that hold a piece of the exact patch
    (at a bridge of the saddle rule)."""
    q = rule.ranks
    shp = np.array(q.shape)
    n_patch = len(uniq)
    lookup = {tuple(r): i for i, r in enumerate(uniq.tolist())}
    keys = []
    for a in range(3):
        sl0 = [slice(1, -1)] * 3
        sl1 = [slice(1, -1)] * 3
        sl0[a] = slice(1, -2)
        sl1[a] = slice(2, -1)
        A, B = q[tuple(sl0)], q[tuple(sl1)]
        d = np.nonzero(A != B)
        if len(d[0]) == 0:
            continue
        la, lb = A[d], B[d]
        lo, hi = np.minimum(la, lb), np.maximum(la, lb)
        pk = _patch_ids(lookup, lo, hi, np.full_like(lo, -1))
        idx0 = [d[0] + 1, d[1] + 1, d[2] + 1]
        idx1 = list(idx0)
        idx1[a] = idx1[a] + 1
        v0 = np.ravel_multi_index(idx0, q.shape)
        v1 = np.ravel_multi_index(idx1, q.shape)
        good = pk >= 0
        keys.append(v0[good] * n_patch + pk[good])
        keys.append(v1[good] * n_patch + pk[good])
    for a in range(3):
        for s in range(2):
            sl = [slice(1, -1)] * 3
            sl[a] = slice(1, 2) if s == 0 else slice(-2, -1)
            lab = q[tuple(sl)]
            idx = np.nonzero(np.ones_like(lab, bool))
            vals = lab[idx]
            pk = _patch_ids(lookup, np.full_like(vals, OUT), vals, np.full_like(vals, 2 * a + s))
            full = [idx[0] + 1, idx[1] + 1, idx[2] + 1]
            full[a] = np.full_like(idx[a], 1 if s == 0 else shp[a] - 2)
            v = np.ravel_multi_index(full, q.shape)
            good = pk >= 0
            keys.append(v[good] * n_patch + pk[good])
    keys = unique_values(np.concatenate(keys)) if keys else np.zeros(0, np.int64)
    vox = keys // n_patch
    pc = (keys % n_patch).astype(np.int32)
    astart = np.zeros(q.size + 1, np.int64)
    np.add.at(astart, vox + 1, 1)
    astart = np.cumsum(astart)
    # the centres: the allowed voxels, and the voxels of the patch's labels holding a piece of it
    inner = q[1:-1, 1:-1, 1:-1]
    extra = []
    for flat in touched_voxels(surf, inner):
        ok = flat >= 0
        lab = np.where(ok, inner.ravel()[np.maximum(flat, 0)], -9)
        mine = ok & ((lab == uniq[pid, 0]) | (lab == uniq[pid, 1]))
        ijk = np.stack(np.unravel_index(flat[mine], inner.shape), axis=1) + 1
        extra.append(np.ravel_multi_index(tuple(ijk.T), q.shape) * n_patch + pid[mine])
    ckeys = unique_values(np.concatenate([keys] + extra))
    cijk = np.stack(np.unravel_index(ckeys // n_patch, q.shape), axis=1) - 1
    return astart, pc, (4 * cijk).astype(np.int64), (ckeys % n_patch).astype(np.int32)


def _patch_ids(lookup, lo, hi, side):
    out = np.full(len(lo), -1, np.int64)
    if len(lo) == 0:
        return out
    trip = np.stack([lo, hi, side], axis=1)
    u, inv = unique_rows(trip, return_inverse=True)
    ids = np.array([lookup.get(tuple(r), -1) for r in u.tolist()], np.int64)
    return ids[inv.ravel()]


def label_volumes(points, tri, pid, uniq, alive) -> np.ndarray:
    """(R,) volume of each rank's region enclosed by the oriented patches (triangles face the
    higher rank of their patch; box sides face into the box), in the cube of `points`' unit."""
    t = tri if alive is None else tri[alive]
    p = pid if alive is None else pid[alive]
    P = np.asarray(points, np.float64)[t]
    det = np.einsum("ij,ij->i", P[:, 0], np.cross(P[:, 1], P[:, 2])) / 6.0
    lo, hi = uniq[p, 0], uniq[p, 1]
    n = int(uniq[:, 1].max()) + 1
    vol = np.zeros(n)
    inside = lo >= 0
    np.add.at(vol, lo[inside], det[inside])
    np.add.at(vol, hi, -det)
    return vol


def restore_hpatch(pos, tri, pid, alive, uniq, target, n_ranks) -> np.ndarray:
    """The offset (voxels, along the patch's normal: into its higher rank) of the free vertices
    of each patch that moves every rank's volume to `target` (voxels³; `pos` in units): the volume
    each interface patch passes from its higher rank to its lower is w (φ_lo − φ_hi) for a
    weight w, its area, with φ solving the area-weighted graph Laplacian of the ranks
    L φ = target − volume (the least change that balances every rank); the offset is then
    φ_lo − φ_hi, at most half a voxel. Box sides do not move."""
    P = np.asarray(pos, np.float64) / UNIT
    err = np.asarray(target, np.float64) - label_volumes(P, tri, pid, uniq, alive)
    t = tri[alive]
    p = pid[alive]
    X = P[t]
    area = 0.5 * np.linalg.norm(np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), axis=1)
    w = np.bincount(p, weights=area, minlength=len(uniq))
    lo, hi = uniq[:, 0], uniq[:, 1]
    iface = (lo >= 0) & (uniq[:, 2] < 0) & (w > 0)
    L = np.zeros((n_ranks, n_ranks))
    for k in np.flatnonzero(iface):
        a, b = lo[k], hi[k]
        L[a, a] += w[k]
        L[b, b] += w[k]
        L[a, b] -= w[k]
        L[b, a] -= w[k]
    phi = np.linalg.pinv(L) @ err
    h = np.zeros(len(uniq))
    h[iface] = np.clip(phi[lo[iface]] - phi[hi[iface]], -0.5, 0.5)
    h[np.abs(h) < 0.5 / UNIT] = 0.0  # a move under half a unit rounds to none
    return h


def simplify_surface(
    surf: FineSurface,
    rule: Rule,
    *,
    tolerance: float = 1.0,
    margin: float = 0.25,
    spacing: float = 8.0,
    min_angle: float = 20.0,
    rounds: int = 4,
    wedge_angle: float = 15.0,
    voxel_size=(1.0, 1.0, 1.0),
    restore: int = 6,
) -> Surface:
    """Simplify the exact surface within the bounds (see `_simplify_kernels`).

    Parameters
    ----------
    tolerance : float
        Hausdorff bound to the exact surface, in voxels (item 7).
    margin : float
        Smallest distance from a voxel centre to the surface, in voxels (item 6).
    spacing : float
        Longest edge a collapse may create, in units of the smallest voxel side.
    voxel_size : (3,) floats
        (dz, dy, dx): angles and lengths are measured in physical space; the bounds on distance
        (tolerance, margin) are per axis, in voxels.
    min_angle : float
        Angle bound of the new triangles, in degrees (item 3).
    restore : int
        Passes that move free vertices along their normal to give each label back the volume
        its exact surface encloses (`restore_hpatch`), each move certified like any other.
    """
    from . import _simplify_kernels as K

    tri, pid, uniq = _patches(surf)
    target = label_volumes(surf.coords, tri, pid, uniq, None)  # voxels³, the exact surface's
    n = len(surf.points)
    vtype, fa, fb = _classify(tri, pid, n)
    cnb, vchain, vcpos, chain_start, chain_pts, vtype = _chains(vtype, fa, fb, surf.points)
    astart, apid, cen_pos, cen_patch = _allowed(rule, uniq, surf, pid)
    patch_box = uniq[:, 2] >= 0
    up = UNIT // 4  # quarter voxels to units
    pos = np.zeros((n + 1, 3), np.int64)
    pos[:n] = surf.points * up
    posf = pos.astype(np.float64)
    tri = tri.astype(np.int64).copy()
    T = len(tri)
    alive = np.ones(T, bool)
    valive = np.ones(n, bool)
    mesh = (pos, posf, tri, pid, alive, valive, vtype.astype(np.int8))
    curves = (cnb, vchain, vcpos, chain_start, (chain_pts * up).astype(np.int64))
    lists = K.build_lists(tri, n)
    fine_pts = (surf.points[tri] * up).astype(np.int64)
    ref = (
        fine_pts,
        np.r_[pid, cen_patch].astype(np.int32),
        cen_pos * up,
        astart,
        apid,
        patch_box,
        np.array(rule.ranks.shape, np.int64),
    )
    # shapes and lengths in physical space: a unit of the grid is voxel_size / UNIT
    sc = np.asarray(voxel_size, np.float64) / np.min(voxel_size)
    par = (
        UNIT,
        float((UNIT * tolerance) ** 2),
        float((UNIT * margin) ** 2),
        float((UNIT * spacing) ** 2),
        float(np.cos(np.radians(min_angle))),
        float(np.cos(np.radians(wedge_angle))),
        sc,
    )
    work = (
        np.zeros(T, np.int64),
        np.zeros(T, np.int64),
        np.empty(1 << 16, np.int64),
        np.empty(1 << 16, np.int64),
        np.empty(1 << 16, np.int64),
    )
    ctr = np.zeros(8, np.int64)
    stats = np.zeros(16, np.int64)
    ver = np.zeros(n, np.int64)
    g = UNIT
    off = pos[:n].min(axis=0) - g
    dims = (pos[:n].max(axis=0) - off) // g + 2

    room = [1 << 16]

    def grid():
        # room for as many changes again as the grid holds: a full grid (stale entries of
        # changed triangles piling up) is rebuilt, with more room each time it fills at once
        cap = 8 * int(alive.sum()) + room[0]
        while True:
            built, used = K.grid_build(tri, alive, pos, g, off, dims, cap)
            if used >= 0 and 2 * used <= cap:
                break
            cap *= 2
        ctr[K.C_NENT] = used
        return built

    gr = grid()
    cov, n_bad = K.initial_covers(
        tri, alive, pos, posf, fine_pts, ref[1], ref[2], pid, gr, par[1], len(tri)
    )

    times = []

    def run(name, *args):
        nonlocal gr
        fn = getattr(K, name)
        t0 = time.perf_counter()
        before = stats.copy()
        while not fn(mesh, curves, lists, gr, cov, ref, par, work, ctr, stats, *args):
            room[0] *= 2
            gr = grid()
        gr = grid()
        times.append(
            (
                name,
                round(time.perf_counter() - t0, 3),
                int(alive.sum()),
                (stats - before)[[K.S_COLLAPSE, K.S_MOVE, K.S_FLIP]].tolist(),
            )
        )

    run("collapse_pass", ver, True)
    for _ in range(rounds):
        run("move_pass")
        run("flip_pass")
        ver += 1
        run("collapse_pass", ver, False)
    # the moves round the staircase off, and thin parts shrink towards their voxel centres:
    # give each label back the volume of the exact surface, where the checks allow
    for _ in range(restore):
        hp = restore_hpatch(pos[:n], tri, pid, alive, uniq, target, len(target))
        if not np.any(hp):
            break
        run("restore_pass", hp * UNIT, np.zeros(n, bool))
        run("flip_pass")
    simplify_surface.stats = stats
    simplify_surface.times = times
    return _surface_of(pos[:n], tri, pid, alive, uniq, vtype, surf.shape)


def _surface_of(pos, tri, pid, alive, uniq, vtype, shape) -> Surface:
    """The `Surface` of the triangles still alive, its vertices renumbered."""
    used = np.zeros(len(pos), bool)
    used[tri[alive].ravel()] = True
    remap = np.cumsum(used) - 1
    return Surface(
        points=pos[used],
        triangles=remap[tri[alive]],
        patch=pid[alive],
        patch_labels=uniq[:, :2].astype(np.int32),
        patch_side=uniq[:, 2].astype(np.int8),
        vertex_type=vtype[used],
        shape=shape,
    )
