"""Coarsening: remove the vertices that a quality mesh does not need.

After Triangle (or CDT) has refined the PSLG and the interior points to the smallest-angle bound,
many of its vertices can go: the cavity a vertex leaves (its star) can often be triangulated
again, without it, with every new triangle still above the bound. Each round takes an
independent set of candidate vertices (no two share a triangle, so their stars are disjoint),
triangulates each star polygon without its centre by the triangulation of that polygon that
maximises the smallest angle (a dynamic programme over its vertices, exact for a polygon of up
to `MAX_RING` vertices), and removes the vertex when that triangulation keeps every angle at
least min(the bound, the smallest angle its star had) and draws no new edge longer than the
vertex's `max_edge`. So no triangle falls under the bound (or under what the refiner itself left
beside a small input angle), and the mesh is no coarser than the caller allows: `mesh_image`
allows twice the local interior spacing, the longest edge its point process makes.

Candidates are the free vertices (interior points and the refiner's Steiner points off the
segments) and the Steiner points on interface segments: removing one of those merges its two
subsegments, which lie on the same PSLG segment, so the boundary is the same set of points.
The PSLG's own vertices and the vertices on the image border never go, so the interfaces,
junctions and (for periodic meshes) the sides are untouched.
"""

from __future__ import annotations

import numpy as np

from ._accel import kernels

#: Star polygons with more vertices than this are left alone (the programme costs k³).
MAX_RING = 12

#: Rounds of independent sets per pass (measured at 2048²: 6 rounds remove 1.3 times what 3
#: do); passes are separated by smoothing, which frees more.
ROUNDS = 6


def _max_cos3(ax, ay, bx, by, cx, cy):
    """`triangulate._max_cos` of the triangles (a, b, c), broadcast (2 when not CCW)."""
    e0x, e0y = cx - bx, cy - by
    e1x, e1y = ax - cx, ay - cy
    e2x, e2y = bx - ax, by - ay
    l0 = e0x * e0x + e0y * e0y
    l1 = e1x * e1x + e1y * e1y
    l2 = e2x * e2x + e2y * e2y
    c0 = -(e1x * e2x + e1y * e2y) / np.sqrt(np.maximum(l1 * l2, 1e-300))
    c1 = -(e2x * e0x + e2y * e0y) / np.sqrt(np.maximum(l2 * l0, 1e-300))
    c2 = -(e0x * e1x + e0y * e1y) / np.sqrt(np.maximum(l0 * l1, 1e-300))
    c = np.maximum(np.maximum(c0, c1), c2)
    return np.where(e2x * (-e1y) - e2y * (-e1x) > 0, c, 2.0)


def _best_triangulations(P, poly, max_edge, max_area):
    """For polygons `poly` (m, k) of vertex ids, counter-clockwise, the triangulation that
    minimises the largest smallest-angle cosine, with no new edge (diagonal) longer than
    `max_edge` (m,) and no triangle of area over `max_area` (inf for none). Returns that cosine
    (m,), 3 where there is none, and the (m, k-2, 3) triangles (counter-clockwise).
    The reference for `_accel`'s compiled programme, which gives the same, bit for bit."""
    m, k = poly.shape
    X, Y = P[poly, 0], P[poly, 1]  # (m, k)
    inf = 3.0
    dx = X[:, :, None] - X[:, None, :]
    dy = Y[:, :, None] - Y[:, None, :]
    diag_ok = dx * dx + dy * dy <= (max_edge * max_edge)[:, None, None]
    idx = np.arange(k)
    diag_ok[:, idx[:-1], idx[1:]] = True  # the polygon's own sides
    diag_ok[:, 0, k - 1] = True
    best = np.full((m, k, k), inf)
    choice = np.zeros((m, k, k), np.int64)
    best[:, idx[:-1], idx[1:]] = -inf
    for g in range(2, k):  # every sub-polygon of g + 1 vertices at once
        i = np.arange(k - g)
        j = i + g
        mm = i[:, None] + np.arange(1, g)  # (k - g, g - 1)
        xi, yi = X[:, i, None], Y[:, i, None]
        xj, yj = X[:, j, None], Y[:, j, None]
        xm, ym = X[:, mm], Y[:, mm]
        c = _max_cos3(xi, yi, xm, ym, xj, yj)  # (m, k - g, g - 1)
        area = 0.5 * ((xm - xi) * (yj - yi) - (ym - yi) * (xj - xi))
        c = np.where(area > max_area, inf, c)
        c = np.where(diag_ok[:, i, j, None], c, inf)
        cand = np.maximum(np.maximum(best[:, i[:, None], mm], best[:, mm, j[:, None]]), c)
        arg = np.argmin(cand, axis=2)  # (m, k - g)
        best[:, i, j] = np.take_along_axis(cand, arg[..., None], 2)[..., 0]
        choice[:, i, j] = mm[np.arange(k - g), arg]
    # unfold the choices depth first: only intervals that hold a triangle are pushed, so each
    # of the k - 2 steps pops one and emits its triangle
    tris = np.zeros((m, k - 2, 3), np.int64)
    rows = np.arange(m)
    stack_i = np.zeros((m, k), np.int64)
    stack_j = np.full((m, k), k - 1, np.int64)
    top = np.ones(m, np.int64)
    for t in range(k - 2):
        top -= 1
        i, j = stack_i[rows, top], stack_j[rows, top]
        mm = choice[rows, i, j]
        tris[:, t] = np.stack([poly[rows, i], poly[rows, mm], poly[rows, j]], 1)
        for lo, hi in ((i, mm), (mm, j)):
            push = hi - lo >= 2
            r = rows[push]
            stack_i[r, top[push]], stack_j[r, top[push]] = lo[push], hi[push]
            top[push] += 1
    return best[:, 0, k - 1], tris


def _priority(n: int, round_: int) -> np.ndarray:
    """A fixed pseudo-random priority per vertex (Knuth's multiplicative hash), new each round:
    the independent sets, and so the meshes, are the same on every run."""
    v = (np.arange(n, dtype=np.uint64) + np.uint64(round_ * 7919 + 1)) * np.uint64(2654435761)
    return ((v >> np.uint64(7)) & np.uint64(0xFFFFFF)).astype(np.float64)


def _round(pts, tri, free, h, max_edge, cos_q, area_cap):
    """One round of `coarsen` (the reference for the kernel ``coarsen_round``): the vertices
    removed, the triangles of their stars, and the new triangles (by removed vertex, then as
    the programme unfolds them)."""
    n = len(pts)
    T = len(tri)
    v = np.concatenate([tri[:, 0], tri[:, 1], tri[:, 2]])
    a = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])
    b = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    deg = np.bincount(v, minlength=n)
    cand = free & (deg <= MAX_RING)
    # an independent set: higher priority than every neighbouring candidate
    pri = np.where(cand, h, -1.0)
    lose = ~cand
    lose[v[pri[a] >= pri[v]]] = True
    sel = np.flatnonzero(~lose[v])
    o = sel[np.argsort(v[sel], kind="stable")]
    v, a, b, t_of = v[o], a[o], b[o], o % T
    verts, start, cnt = np.unique(v, return_index=True, return_counts=True)
    if not len(verts):
        return np.zeros(n, bool), np.zeros(T, bool), np.zeros((0, 3), np.int64)
    tt = tri[t_of]
    c_old = _max_cos3(*(pts[tt[:, q], s] for q in range(3) for s in (0, 1)))
    worst = np.maximum.reduceat(c_old, start)
    # the ring of each picked vertex, counter-clockwise from its smallest neighbour id: the
    # corner (v, a, b) of a counter-clockwise triangle is followed by the one whose a is this b
    ring = a[_ring_order(a, b, start, cnt, n)]
    ok = np.zeros(len(verts), bool)
    new_tris, owner = [], []
    for k in np.unique(cnt):
        idx = np.flatnonzero(cnt == k)
        poly = ring[start[idx, None] + np.arange(k)]
        cbest, tris = _best_triangulations(pts, poly, max_edge[verts[idx]], area_cap)
        ok[idx] = cbest <= np.maximum(cos_q, worst[idx])
        new_tris.append(tris[ok[idx]].reshape(-1, 3))
        owner.append(np.repeat(verts[idx][ok[idx]], k - 2))
    gone = np.zeros(n, bool)
    gone[verts[ok]] = True
    dead = gone[tri].any(1)
    if not ok.any():
        return gone, dead, np.zeros((0, 3), np.int64)
    new_tris, owner = np.concatenate(new_tris), np.concatenate(owner)
    return gone, dead, new_tris[np.argsort(owner, kind="stable")]


def _ring_order(a, b, start, cnt, n):
    """Positions (into the corners (v, a, b), grouped by v from `start`) of each star's corners
    in ring order, from the corner of its smallest neighbour id."""
    group = np.repeat(np.arange(len(start)), cnt)
    # the corner whose a is this corner's b, in the same star
    key = group * n + a
    order = np.argsort(key, kind="stable")
    succ = order[np.searchsorted(key[order], group * n + b)]
    ref = np.minimum.reduceat(a, start)
    cur = order[np.searchsorted(key[order], np.arange(len(start)) * n + ref)]
    pos = np.empty(len(a), np.int64)
    for step in range(int(cnt.max(initial=0))):
        live = step < cnt
        pos[start[live] + step] = cur[live]
        cur = succ[cur]
    return pos


def coarsen(
    pts: np.ndarray,
    tri: np.ndarray,
    segs: np.ndarray,
    locked: np.ndarray,
    min_angle: float,
    *,
    max_edge: np.ndarray | None = None,
    max_area: float | None = None,
    rounds: int | None = None,
):
    """Remove vertices while every triangle stays at least min(`min_angle`, its star's angle).

    Parameters
    ----------
    pts, tri : the mesh ((N, 2) points, (T, 3) counter-clockwise triangles).
    segs : (E, 2) constrained edges: their vertices stay, and so do the edges.
    locked : (N,) bool, other vertices that stay.
    min_angle : the bound (degrees).
    max_edge : (N,) no new edge in the cavity of a vertex longer than this (px), if given.
    max_area : no new triangle larger than this (px²), if given.

    Returns
    -------
    pts, tri, segs : the coarser mesh, renumbered.
    alive : (N,) bool, the vertices kept (in order: the new numbering).
    """
    n = len(pts)
    pts = np.ascontiguousarray(pts, np.float64)
    tri = np.asarray(tri, np.int64)
    segs = np.asarray(segs, np.int64).reshape(-1, 2)
    max_edge = np.full(n, np.inf) if max_edge is None else np.asarray(max_edge, np.float64)
    area_cap = np.inf if max_area is None else float(max_area)
    alive = np.ones(n, bool)
    cos_q = float(np.cos(np.radians(min_angle)))
    free0 = ~locked & (np.bincount(segs.ravel(), minlength=n) == 0)  # on no constrained edge
    rounds = ROUNDS if rounds is None else int(rounds)
    K = kernels(len(tri) * rounds)
    for r in range(rounds):
        free = alive & free0
        if not free.any():
            break
        h = _priority(n, r)
        if K is not None:
            gone = np.zeros(n, bool)
            dead = np.zeros(len(tri), bool)
            new = np.empty((len(tri), 3), np.int64)
            n_new = K["coarsen_round"](
                pts, tri, free, h, max_edge, cos_q, area_cap, MAX_RING, gone, dead, new
            )
            new = new[:n_new]
        else:
            gone, dead, new = _round(pts, tri, free, h, max_edge, cos_q, area_cap)
        if not gone.any():
            continue
        tri = np.concatenate([tri[~dead], new])
        alive &= ~gone
    new_id = np.cumsum(alive) - 1
    return pts[alive], new_id[tri], new_id[segs], alive
