"""Coarsening: remove the vertices that a quality mesh does not need.

After Triangle (or CDT) has refined the PSLG and the interior points to the smallest-angle bound,
many of its vertices can go: the cavity a vertex leaves (its star) can often be triangulated
again, without it, with every new triangle still above the bound. Each round takes an
independent set of candidate vertices (no two share a triangle, so their stars are disjoint),
triangulates each star polygon without its centre by the triangulation of that polygon that
maximises the smallest angle (a dynamic programme over its vertices, exact for a polygon of up
to `MAX_RING` vertices), and removes the vertex when that triangulation keeps every angle at
least the bound and draws no new edge longer than the vertex's `max_edge`. So coarsening makes
no triangle under the bound (those the refiner itself left beside small input angles, which the
report explains, are only ever replaced by better ones), and the mesh is no coarser than the
caller allows: `mesh_image`
allows twice the local interior spacing, the longest edge its point process makes.

Candidates are the free vertices (interior points and the refiner's Steiner points off the
segments) and the refiner's Steiner points on interface segments, and on the image border if
the caller allows it (not for a periodic mesh, whose sides must match). Such a point's star is
two polygons, one on each side of its segment, each closed by the segment's piece from one of
its neighbours along it to the other (on the border, one: its star is an open ring from one
neighbour to the other); it goes when they can be triangulated within the bounds, and its two
subsegments then merge into one. They lie on the same PSLG segment, so the boundary is the same
set of points (on the samples this removes a fifth of those points, 1-3 % of the triangles).
The PSLG's own vertices never go, so the junctions and the corners are untouched.
"""

from __future__ import annotations

import numpy as np

from ._kernels import kernels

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
    The reference for `_coarsen_kernels`' compiled programme, which gives the same, bit for bit."""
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


def _round(pts, tri, free, h, max_edge, cos_q, area_cap, seg_nb):
    """One round of `coarsen` (the reference for the kernel ``coarsen_round``): the vertices
    removed, the triangles of their stars, the new triangles (by removed vertex, then as the
    programme unfolds them: for a vertex inside a segment, the side from its first neighbour
    along the segment, then the other side), and the vertices picked and tested.

    `seg_nb` (N, 2): for a vertex inside a straight constrained segment that may go, its two
    neighbours along it (smaller id first), -1 elsewhere. Its star is two polygons, one on
    each side of the segment, each closed by the merged subsegment; it goes when both can be
    triangulated within the bounds."""
    n = len(pts)
    T = len(tri)
    v, a, b, t_of = _picked_corners(tri, free, h, n)
    verts, start, cnt = np.unique(v, return_index=True, return_counts=True)
    tried = np.zeros(n, bool)
    tried[verts] = True
    if not len(verts):
        return np.zeros(n, bool), np.zeros(T, bool), np.zeros((0, 3), np.int64), tried
    ring, rstart, rlen, is_open = _rings(a, b, verts, start, cnt, n)
    polys = _StarPolygons(ring, rstart, rlen, is_open, seg_nb[verts], cnt)
    best, new_tris, keys = polys.triangulated(pts, ring, max_edge[verts], area_cap)
    # a vertex goes when every polygon of its star is triangulated within the bounds
    ok = polys.worst(best, len(verts)) <= cos_q  # never under the bound (the report explains
    # every triangle under it: one coarsening made would not be)
    gone = np.zeros(n, bool)
    gone[verts[ok]] = True
    dead = gone[tri].any(1)
    if not ok.any():
        return gone, dead, np.zeros((0, 3), np.int64), tried
    new_tris, keys = np.concatenate(new_tris), np.concatenate(keys)
    keep = ok[keys[:, 0]]
    new_tris, keys = new_tris[keep], keys[keep]
    order = np.lexsort((keys[:, 2], keys[:, 1], verts[keys[:, 0]]))
    return gone, dead, new_tris[order], tried


def _picked_corners(tri, free, h, n: int):
    """The corners (v, a, b) of the triangles around the vertices picked this round, grouped by
    vertex, in triangle order, with their triangles: an independent set of the free vertices
    of small degree, each of higher priority `h` than every neighbouring candidate (both the
    next and the previous vertex of each corner: on the border a star's last neighbour is no
    a)."""
    T = len(tri)
    v = np.concatenate([tri[:, 0], tri[:, 1], tri[:, 2]])
    a = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])
    b = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    deg = np.bincount(v, minlength=n)
    cand = free & (deg <= MAX_RING)
    pri = np.where(cand, h, -1.0)
    lose = ~cand
    lose[v[(pri[a] >= pri[v]) | (pri[b] >= pri[v])]] = True
    sel = np.flatnonzero(~lose[v])
    o = sel[np.argsort(v[sel], kind="stable")]
    return v[o], a[o], b[o], o % T


def _rings(a, b, verts, start, cnt, n: int):
    """The ring of each picked vertex, counter-clockwise, one after the other: the corner
    (v, a, b) of a counter-clockwise triangle is followed by the one whose a is this b. A closed
    ring starts at its smallest neighbour id; an open one (a vertex on the image border) at the
    corner whose a is no corner's b, and the last corner's b ends it (k + 1 vertices for k
    corners). Returns the rings, their starts and lengths, and which are open."""
    grp = np.repeat(np.arange(len(verts)), cnt)
    opening = ~np.isin(grp * n + a, grp * n + b)
    is_open = np.zeros(len(verts), bool)
    is_open[grp[opening]] = True
    ref = np.minimum.reduceat(a, start)
    ref[grp[opening]] = a[opening]
    at = _ring_order(a, b, start, cnt, n, ref)
    rlen = cnt + is_open
    rstart = np.cumsum(rlen) - rlen
    ring = np.empty(int(rlen.sum()), np.int64)
    ring[rstart[grp] + np.arange(len(a)) - start[grp]] = a[at]
    ring[(rstart + cnt)[is_open]] = b[at[start + cnt - 1]][is_open]
    return ring, rstart, rlen, is_open


class _StarPolygons:
    """The polygons to triangulate again for each picked vertex: a closed ring whole; for a
    vertex inside a segment (its neighbours along it `nb`, -1 elsewhere), the ring from one
    neighbour along the segment to the other, each way round (closed), or the open ring whole
    if its ends are those two neighbours (on the border). Polygon p belongs to vertex
    ``owner[p]`` (``part`` 0 or 1), runs ``length[p]`` ring places from ``first[p]``."""

    def __init__(self, ring, rstart, rlen, is_open, nb, cnt):
        self.rstart, self.rlen = rstart, rlen
        split = nb[:, 0] >= 0
        rgrp = np.repeat(np.arange(len(nb)), rlen)
        local = np.arange(len(ring)) - rstart[rgrp]
        pos = np.full((len(nb), 2), -1, np.int64)
        for q in range(2):
            hit = split[rgrp] & (ring == nb[rgrp, q])
            pos[rgrp[hit], q] = local[hit]
        self.whole = whole = np.flatnonzero(~is_open & ~split)
        self.halves = halves = np.flatnonzero(~is_open & split & (pos >= 0).all(1))
        ends = np.sort(pos, axis=1)
        self.opened = opened = np.flatnonzero(
            is_open & split & (ends[:, 0] == 0) & (ends[:, 1] == cnt)
        )
        n_w, n_o, n_h = len(whole), len(opened), len(halves)
        self.owner = np.r_[whole, opened, halves, halves]
        self.part = np.r_[np.zeros(n_w + n_o + n_h, np.int64), np.ones(n_h, np.int64)]
        self.first = np.r_[np.zeros(n_w + n_o, np.int64), pos[halves, 0], pos[halves, 1]]
        k_h = cnt[halves]
        self.length = np.r_[
            cnt[whole],
            cnt[opened] + 1,
            (pos[halves, 1] - pos[halves, 0]) % k_h + 1,
            (pos[halves, 0] - pos[halves, 1]) % k_h + 1,
        ]

    def triangulated(self, pts, ring, max_edge, area_cap):
        """Each polygon's best triangulation (`_best_triangulations`, polygons of one size at
        a time): its largest smallest-angle cosine (3 for a polygon under 3 vertices), and the
        triangles with their (vertex, part, place) keys, size by size."""
        owner, length = self.owner, self.length
        modulus = self.rlen[owner]
        best = np.full(len(owner), 3.0)
        new_tris, keys = [], []
        for k in np.unique(length[length >= 3]):
            idx = np.flatnonzero(length == k)
            ring_pos = (self.first[idx, None] + np.arange(k)) % modulus[idx, None]
            poly = ring[self.rstart[owner[idx], None] + ring_pos]
            cbest, tris = _best_triangulations(pts, poly, max_edge[owner[idx]], area_cap)
            best[idx] = cbest
            new_tris.append(tris.reshape(-1, 3))
            keys.append(
                np.c_[
                    np.repeat(owner[idx], k - 2),
                    np.repeat(self.part[idx], k - 2),
                    np.tile(np.arange(k - 2), len(idx)),
                ]
            )
        return best, new_tris, keys

    def worst(self, best, n_verts: int) -> np.ndarray:
        """Per picked vertex, the worst of its polygons' best cosines (3: nothing to try)."""
        n_w, n_o, n_h = len(self.whole), len(self.opened), len(self.halves)
        worst_new = np.full(n_verts, 3.0)
        worst_new[self.whole] = best[:n_w]
        worst_new[self.opened] = best[n_w : n_w + n_o]
        worst_new[self.halves] = np.maximum(
            best[n_w + n_o : n_w + n_o + n_h], best[n_w + n_o + n_h :]
        )
        return worst_new


def _segment_neighbours(segs: np.ndarray, marks: np.ndarray, stay: np.ndarray, n: int):
    """(n, 2) for each vertex inside a straight constrained segment (on exactly two
    constrained edges, of the same mark >= 0) and not in `stay`: its two neighbours along the
    segment, the smaller id first; -1 elsewhere. Also, per vertex, one of those two rows."""
    nb = np.full((n, 2), -1, np.int64)
    row_of = np.full(n, -1, np.int64)
    if not len(segs):
        return nb, row_of
    ends = segs.ravel()
    other = segs[:, ::-1].ravel()
    row = np.repeat(np.arange(len(segs)), 2)
    o = np.argsort(ends, kind="stable")
    ends, other, row = ends[o], other[o], row[o]
    cnt = np.bincount(ends, minlength=n)
    at = np.searchsorted(ends, np.arange(n))
    v = np.flatnonzero((cnt == 2) & ~stay)
    i = at[v]
    r1, r2 = row[i], row[i + 1]
    good = (marks[r1] >= 0) & (marks[r1] == marks[r2])
    v, i, r1 = v[good], i[good], r1[good]
    p, q = other[i], other[i + 1]
    nb[v, 0], nb[v, 1] = np.minimum(p, q), np.maximum(p, q)
    row_of[v] = r1
    return nb, row_of


def _ring_order(a, b, start, cnt, n, ref):
    """Positions (into the corners (v, a, b), grouped by v from `start`) of each star's corners
    in ring order, from the corner whose a is `ref` (one neighbour id per star)."""
    group = np.repeat(np.arange(len(start)), cnt)
    # the corner whose a is this corner's b, in the same star
    key = group * n + a
    order = np.argsort(key, kind="stable")
    # (an open ring's last corner has none: any index, never read as its ring has ended)
    succ = order[np.minimum(np.searchsorted(key[order], group * n + b), len(a) - 1)]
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
    seg_marks: np.ndarray | None = None,
):
    """Remove vertices while every new triangle is at least `min_angle`.

    Parameters
    ----------
    pts, tri : the mesh ((N, 2) points, (T, 3) counter-clockwise triangles).
    segs : (E, 2) constrained edges: their vertices stay, and so do the edges, except as
        `seg_marks` allows.
    locked : (N,) bool, other vertices that stay.
    min_angle : the bound (degrees).
    max_edge : (N,) no new edge in the cavity of a vertex longer than this (px), if given
        (the merged piece of a segment is no new edge: it lies on the caller's segment, and is
        not held to it).
    max_area : no new triangle larger than this (px²), if given.
    seg_marks : (E,) int, optional
        Constrained edges with the same mark (>= 0) are pieces of one straight segment: a
        vertex on exactly two of them (and not locked) may go, its two edges then merged into
        one. -1 (the default for all): never merged.

    Returns
    -------
    pts, tri, segs : the coarser mesh, renumbered.
    alive : (N,) bool, the vertices kept (in order: the new numbering).
    seg_rows : (E',) int, for each constrained edge of the result the row of `segs` it
        comes from (a merged edge: the row of one of its pieces).
    """
    n = len(pts)
    pts = np.ascontiguousarray(pts, np.float64)
    tri = np.asarray(tri, np.int64)
    segs = np.asarray(segs, np.int64).reshape(-1, 2)
    marks = (
        np.full(len(segs), -1, np.int64) if seg_marks is None else np.asarray(seg_marks, np.int64)
    )
    if marks.shape != (len(segs),):
        raise ValueError(f"seg_marks must have one mark per constrained edge ({len(segs)})")
    rows = np.arange(len(segs))
    max_edge = np.full(n, np.inf) if max_edge is None else np.asarray(max_edge, np.float64)
    area_cap = np.inf if max_area is None else float(max_area)
    alive = np.ones(n, bool)
    cos_q = float(np.cos(np.radians(min_angle)))
    free0 = ~locked & (np.bincount(segs.ravel(), minlength=n) == 0)  # on no constrained edge
    mergeable = bool((marks >= 0).any())
    rounds = ROUNDS if rounds is None else int(rounds)
    K = kernels(len(tri) * rounds)
    # vertices tested and kept whose star has not changed since: they would fail again, so
    # they are no candidates (nor block their neighbours' candidacy)
    kept = np.zeros(n, bool)
    for r in range(rounds):
        if mergeable:
            seg_nb, row_of = _segment_neighbours(segs, marks, locked | ~alive, n)
        else:
            seg_nb, row_of = np.full((n, 2), -1, np.int64), np.full(n, -1, np.int64)
        free = alive & (free0 | (seg_nb[:, 0] >= 0)) & ~kept
        if not free.any():
            break
        h = _priority(n, r)
        if K is not None:
            gone = np.zeros(n, bool)
            dead = np.zeros(len(tri), bool)
            new = np.empty((len(tri), 3), np.int64)
            tried = np.zeros(n, bool)
            n_new = K["coarsen_round"](
                pts, tri, free, h, max_edge, cos_q, area_cap, MAX_RING, seg_nb, gone, dead, new,
                tried,
            )  # fmt: skip
            new = new[:n_new]
        else:
            gone, dead, new, tried = _round(
                pts, tri, free, h, max_edge, cos_q, area_cap, seg_nb
            )  # fmt: skip
        kept |= tried & ~gone
        kept[new.ravel()] = False  # their stars changed
        if not gone.any():
            continue
        tri = np.concatenate([tri[~dead], new])
        alive &= ~gone
        merged = np.flatnonzero(gone & (seg_nb[:, 0] >= 0))
        if len(merged):  # the two pieces of a segment around each removed vertex become one
            keep = ~gone[segs].any(1)
            segs = np.concatenate([segs[keep], seg_nb[merged]])
            src = row_of[merged]
            marks = np.concatenate([marks[keep], marks[src]])
            rows = np.concatenate([rows[keep], rows[src]])
    new_id = np.cumsum(alive) - 1
    return pts[alive], new_id[tri], new_id[segs], alive, rows
