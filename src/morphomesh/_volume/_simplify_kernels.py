"""The certified simplification of the exact surface (compiled; `_simplify` drives it).

Three local changes, each kept only if every check below holds afterwards:

* a half-edge *collapse* u -> v removes vertex u: its triangles not on the edge uv are
  re-attached to v, the others vanish (shortest edges first);
* a *move* takes a vertex towards the centroid of its neighbours (along its curve for a curve
  vertex): it takes the staircase off the voxel corners;
* a *flip* swaps the diagonal of two triangles of one patch when that raises their smallest
  angle.

Coordinates are integers (1/16 voxel), so every predicate is exact. The checks:

1. type: a free vertex (inside one patch) collapses to any neighbour over an interior edge; a
   curve vertex (on a junction curve, a box edge, an interface meeting a box side) only to its
   neighbour along the curve, and a curve keeps three vertices; fixed vertices (curve ends,
   junction points, box corners, pinches) stay;
2. topology: the link condition (the common neighbours of u and v are exactly the third
   vertices of the triangles on uv); a flip's new diagonal is not an edge already;
3. shape: no new triangle degenerate, flipped against the one it replaces, with an angle under
   the bound (unless the one it replaces was worse), or with an edge longer than the spacing;
4. the new triangles of a patch between labels a and b lie in the closed voxels of a and b that
   have a face between a and b (so every point of them is within one voxel of those faces and
   of those voxels' centres); on a box side, in the voxels of its label on that side;
5. no new triangle meets another triangle other than along what they share;
6. no voxel centre lies in the region swept by the change (ray parity on the closed surface of
   the old and the new triangles), nor closer than the margin to a new triangle;
7. every triangle of the exact surface stays within the tolerance of one triangle of its patch
   (its three vertices within the tolerance of that triangle, hence all of it), and so does
   every centre of a voxel of item 4; along a curve, every point of the exact curve stays within
   the tolerance of the new curve edges.

A flat change (every vertex in one plane, no triangle flipped) covers the same polygon as before,
so items 4 to 6 hold as they did and are not checked again. Each item (an exact triangle or a
centre) is *covered* by the current triangle that certifies it; the items a change must
certify again are those of the triangles it replaces, kept in one list per triangle.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._geom_kernels import (
    RAYS,
    min_angle_cos_scaled,
    orient3d,
    point_tri_dist2,
    ray_hits,
    tri_box_overlap,
    tri_tri_bad,
)

FREE, CURVE, FIXED = 0, 1, 2

# counters in `ctr`
C_STAMP, C_SSTAMP, C_NENT = 0, 1, 2
# statistics in `stats`
(
    S_LINK,
    S_SHAPE,
    S_CURVE,
    S_ALLOWED,
    S_MEET,
    S_SWEPT,
    S_COVER,
    S_COLLAPSE,
    S_MARGIN,
    S_FLIPPED,
    S_MOVE,
    S_FLIP,
    S_FLAT,
) = range(13)


# --------------------------------------------------------------------------------------------
# incidence lists: every corner (3 t + k) of a triangle is in the list of its vertex


@njit(cache=True)
def build_lists(tri, n_vert):
    T = tri.shape[0]
    head = np.full(n_vert, -1, np.int64)
    tail = np.full(n_vert, -1, np.int64)
    nxt = np.full(3 * T, -1, np.int64)
    for c in range(3 * T):
        v = tri[c // 3, c % 3]
        if head[v] < 0:
            head[v] = c
        else:
            nxt[tail[v]] = c
        tail[v] = c
    return head, tail, nxt


@njit(cache=True)
def gather_star(u, head, tail, nxt, alive, tri, out):
    """Alive triangles at u into `out`; drops dead corners from u's list on the way."""
    n = 0
    prev = -1
    c = head[u]
    while c >= 0:
        t = c // 3
        nc = nxt[c]
        if alive[t] and tri[t, c % 3] == u:
            out[n] = t
            n += 1
            prev = c
        else:
            if prev < 0:
                head[u] = nc
            else:
                nxt[prev] = nc
            if nc < 0:
                tail[u] = prev
        c = nc
    return n


@njit(cache=True)
def list_remove(x, c, head, tail, nxt):
    """Take corner c out of vertex x's list."""
    prev = -1
    e = head[x]
    while e >= 0:
        if e == c:
            if prev < 0:
                head[x] = nxt[e]
            else:
                nxt[prev] = nxt[e]
            if tail[x] == e:
                tail[x] = prev
            nxt[e] = -1
            return
        prev = e
        e = nxt[e]


@njit(cache=True)
def list_append(x, c, head, tail, nxt):
    nxt[c] = -1
    if head[x] < 0:
        head[x] = c
    else:
        nxt[tail[x]] = c
    tail[x] = c


# --------------------------------------------------------------------------------------------
# the grid of current triangles (entries appended; a pass starts from a fresh grid)


@njit(cache=True)
def _tri_bbox(p0, p1, p2):
    return (
        min(p0[0], p1[0], p2[0]),
        min(p0[1], p1[1], p2[1]),
        min(p0[2], p1[2], p2[2]),
        max(p0[0], p1[0], p2[0]),
        max(p0[1], p1[1], p2[1]),
        max(p0[2], p1[2], p2[2]),
    )


@njit(cache=True)
def grid_insert(t, tri, pos, grid, ctr):
    """Register triangle t in the cells its closed triangle meets (False when out of room),
    and keep its box in tbox."""
    g, off, dims, chead, enext, etri, tbox, seen2, scratch = grid
    p0 = pos[tri[t, 0]]
    p1 = pos[tri[t, 1]]
    p2 = pos[tri[t, 2]]
    lo0, lo1, lo2, hi0, hi1, hi2 = _tri_bbox(p0, p1, p2)
    tbox[t, 0] = lo0
    tbox[t, 1] = lo1
    tbox[t, 2] = lo2
    tbox[t, 3] = hi0
    tbox[t, 4] = hi1
    tbox[t, 5] = hi2
    n = ctr[C_NENT]
    i0, i1 = (lo0 - off[0]) // g, (hi0 - off[0]) // g
    j0, j1 = (lo1 - off[1]) // g, (hi1 - off[1]) // g
    k0, k1 = (lo2 - off[2]) // g, (hi2 - off[2]) // g
    big = (i1 - i0 + 1) * (j1 - j0 + 1) * (k1 - k0 + 1) > 8
    lo = grid[8][0:3]
    hi = grid[8][3:6]
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            for k in range(k0, k1 + 1):
                if big:
                    lo[0] = off[0] + i * g
                    lo[1] = off[1] + j * g
                    lo[2] = off[2] + k * g
                    hi[0] = lo[0] + g
                    hi[1] = lo[1] + g
                    hi[2] = lo[2] + g
                    if not tri_box_overlap(p0, p1, p2, lo, hi):
                        continue
                cell = (i * dims[1] + j) * dims[2] + k
                if n >= etri.shape[0]:
                    return False
                etri[n] = t
                enext[n] = chead[cell]
                chead[cell] = n
                n += 1
    ctr[C_NENT] = n
    return True


@njit(cache=True)
def grid_build(tri, alive, pos, g, off, dims, cap):
    chead = np.full(dims[0] * dims[1] * dims[2], -1, np.int64)
    etri = np.empty(cap, np.int64)
    enext = np.empty(cap, np.int64)
    tbox = np.empty((tri.shape[0], 6), np.int64)
    seen2 = np.zeros(tri.shape[0], np.int64)
    scratch = np.zeros(6, np.int64)
    grid = (g, off, dims, chead, enext, etri, tbox, seen2, scratch)
    ctr = np.zeros(1 + C_NENT, np.int64)
    for t in range(tri.shape[0]):
        if alive[t]:
            if not grid_insert(t, tri, pos, grid, ctr):
                return grid, -1
    return grid, ctr[C_NENT]


# --------------------------------------------------------------------------------------------
# checks


@njit(cache=True)
def _allowed(astart, apid, vox, pid):
    for e in range(astart[vox], astart[vox + 1]):
        if apid[e] == pid:
            return True
    return False


@njit(cache=True)
def tri_in_allowed(p0, p1, p2, pid, astart, apid, qshape, box_patch, U, a, b, c, lo, hi):
    """Item 4: the triangle (units of 1/U voxel) shrunk by 1/64 towards its centroid meets no
    voxel that is not allowed for its patch (a, b, c, lo, hi: scratch (3,) arrays)."""
    S = 192
    for k in range(3):
        s = p0[k] + p1[k] + p2[k]
        a[k] = 189 * p0[k] + s
        b[k] = 189 * p1[k] + s
        c[k] = 189 * p2[k] + s
    i0 = (min(p0[0], p1[0], p2[0]) - U // 2) // U
    i1 = (max(p0[0], p1[0], p2[0]) + U // 2) // U
    j0 = (min(p0[1], p1[1], p2[1]) - U // 2) // U
    j1 = (max(p0[1], p1[1], p2[1]) + U // 2) // U
    k0 = (min(p0[2], p1[2], p2[2]) - U // 2) // U
    k1 = (max(p0[2], p1[2], p2[2]) + U // 2) // U
    P, R, C = qshape[0] - 2, qshape[1] - 2, qshape[2] - 2
    h = U // 2
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            for k in range(k0, k1 + 1):
                if i < 0 or j < 0 or k < 0 or i >= P or j >= R or k >= C:
                    if box_patch:
                        continue
                elif _allowed(
                    astart, apid, ((i + 1) * qshape[1] + (j + 1)) * qshape[2] + k + 1, pid
                ):
                    continue
                lo[0] = S * (U * i - h)
                lo[1] = S * (U * j - h)
                lo[2] = S * (U * k - h)
                hi[0] = S * (U * i + h)
                hi[1] = S * (U * j + h)
                hi[2] = S * (U * k + h)
                if tri_box_overlap(a, b, c, lo, hi):
                    return False
    return True


@njit(cache=True)
def seg_dist2(p, a, b):
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    apx, apy, apz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    ll = abx * abx + aby * aby + abz * abz
    t = 0.0
    if ll > 0:
        t = (apx * abx + apy * aby + apz * abz) / ll
        t = min(1.0, max(0.0, t))
    dx, dy, dz = apx - t * abx, apy - t * aby, apz - t * abz
    return dx * dx + dy * dy + dz * dz


@njit(cache=True)
def _shape_ok(newt, newid, nn, tri, pos, cos_bound, max_edge2, sc, stats):
    """Item 3 for every new triangle against the triangle it replaces."""
    for s in range(nn):
        t = newid[s]
        a0 = pos[newt[s, 0]]
        a1 = pos[newt[s, 1]]
        a2 = pos[newt[s, 2]]
        b0 = pos[tri[t, 0]]
        b1 = pos[tri[t, 1]]
        b2 = pos[tri[t, 2]]
        n1x = (a1[1] - a0[1]) * (a2[2] - a0[2]) - (a1[2] - a0[2]) * (a2[1] - a0[1])
        n1y = (a1[2] - a0[2]) * (a2[0] - a0[0]) - (a1[0] - a0[0]) * (a2[2] - a0[2])
        n1z = (a1[0] - a0[0]) * (a2[1] - a0[1]) - (a1[1] - a0[1]) * (a2[0] - a0[0])
        if n1x == 0 and n1y == 0 and n1z == 0:
            stats[S_SHAPE] += 1
            return False
        n0x = (b1[1] - b0[1]) * (b2[2] - b0[2]) - (b1[2] - b0[2]) * (b2[1] - b0[1])
        n0y = (b1[2] - b0[2]) * (b2[0] - b0[0]) - (b1[0] - b0[0]) * (b2[2] - b0[2])
        n0z = (b1[0] - b0[0]) * (b2[1] - b0[1]) - (b1[1] - b0[1]) * (b2[0] - b0[0])
        if float(n1x) * n0x + float(n1y) * n0y + float(n1z) * n0z <= 0:
            stats[S_FLIPPED] += 1
            return False
        cs_new = min_angle_cos_scaled(a0, a1, a2, sc)
        if cs_new > cos_bound and cs_new > min_angle_cos_scaled(b0, b1, b2, sc) + 1e-12:
            stats[S_SHAPE] += 1
            return False
        for k in range(3):
            p = pos[newt[s, k]]
            q = pos[newt[s, (k + 1) % 3]]
            dx = (p[0] - q[0]) * sc[0]
            dy = (p[1] - q[1]) * sc[1]
            dz = (p[2] - q[2]) * sc[2]
            if dx * dx + dy * dy + dz * dz > max_edge2:
                stats[S_SHAPE] += 1
                return False
    return True


@njit(cache=True)
def _half_plane_cos(a, b, c, d, sc):
    """Cosine of the angle between the half-planes of triangles abc and abd along edge ab
    (coordinates scaled by sc)."""
    ex, ey, ez = (b[0] - a[0]) * sc[0], (b[1] - a[1]) * sc[1], (b[2] - a[2]) * sc[2]
    ee = ex * ex + ey * ey + ez * ez
    if ee == 0:
        return 1.0
    ux, uy, uz = (c[0] - a[0]) * sc[0], (c[1] - a[1]) * sc[1], (c[2] - a[2]) * sc[2]
    vx, vy, vz = (d[0] - a[0]) * sc[0], (d[1] - a[1]) * sc[1], (d[2] - a[2]) * sc[2]
    fu = (ux * ex + uy * ey + uz * ez) / ee
    fv = (vx * ex + vy * ey + vz * ez) / ee
    ux, uy, uz = ux - fu * ex, uy - fu * ey, uz - fu * ez
    vx, vy, vz = vx - fv * ex, vy - fv * ey, vz - fv * ez
    nu = np.sqrt(ux * ux + uy * uy + uz * uz)
    nv = np.sqrt(vx * vx + vy * vy + vz * vz)
    if nu == 0 or nv == 0:
        return 1.0
    return (ux * vx + uy * vy + uz * vz) / (nu * nv)


@njit(cache=True)
def _wedges_ok(newt, nn, tri, pos, alive, tmark, stamp, lists, buf, cos_wedge, sc):
    """Item 3 (wedges): no new triangle makes an angle under the bound with a triangle it
    shares an edge with (such a wedge leaves only slivers to the tetrahedra)."""
    head, tail, nxt = lists
    for s in range(nn):
        for k in range(3):
            p = newt[s, k]
            q = newt[s, (k + 1) % 3]
            r = newt[s, (k + 2) % 3]
            # the other new triangles on pq
            for s2 in range(nn):
                if s2 == s:
                    continue
                for k2 in range(3):
                    a = newt[s2, k2]
                    b = newt[s2, (k2 + 1) % 3]
                    if (a == p and b == q) or (a == q and b == p):
                        x = newt[s2, (k2 + 2) % 3]
                        if _half_plane_cos(pos[p], pos[q], pos[r], pos[x], sc) > cos_wedge:
                            return False
            # the current triangles on pq outside the change (none at a moved vertex: its
            # scratch copy, past the last vertex, has no list)
            if p >= head.shape[0] or q >= head.shape[0]:
                continue
            n = gather_star(p, head, tail, nxt, alive, tri, buf)
            for i in range(n):
                t = buf[i]
                if tmark[t] == stamp:
                    continue
                has_q = tri[t, 0] == q or tri[t, 1] == q or tri[t, 2] == q
                if not has_q:
                    continue
                x = tri[t, 0] + tri[t, 1] + tri[t, 2] - p - q
                if _half_plane_cos(pos[p], pos[q], pos[r], pos[x], sc) > cos_wedge:
                    return False
    return True


@njit(cache=True)
def _flat(star, ns, newt, nn, tri, pos):
    """Every vertex of the old and the new triangles lies in the plane of the first one."""
    a = pos[tri[star[0], 0]]
    b = pos[tri[star[0], 1]]
    c = pos[tri[star[0], 2]]
    for s in range(ns):
        for k in range(3):
            if orient3d(a, b, c, pos[tri[star[s], k]]) != 0:
                return False
    for s in range(nn):
        for k in range(3):
            if orient3d(a, b, c, pos[newt[s, k]]) != 0:
                return False
    return True


@njit(cache=True)
def _meets_nothing(newt, nn, tri, pos, alive, tmark, stamp, seen, ctr, grid, cand, tbox, seen2):
    """Item 5: candidates collected once over the new triangles' box, then tested."""
    g, off, dims, chead, enext, etri, tbox_, seen2_, scratch_ = grid
    lo0, lo1, lo2, hi0, hi1, hi2 = _tri_bbox(pos[newt[0, 0]], pos[newt[0, 1]], pos[newt[0, 2]])
    for s in range(1, nn):
        b0, b1, b2, c0, c1, c2 = _tri_bbox(pos[newt[s, 0]], pos[newt[s, 1]], pos[newt[s, 2]])
        lo0 = min(lo0, b0)
        lo1 = min(lo1, b1)
        lo2 = min(lo2, b2)
        hi0 = max(hi0, c0)
        hi1 = max(hi1, c1)
        hi2 = max(hi2, c2)
    ctr[C_SSTAMP] += 1
    ss = ctr[C_SSTAMP]
    nc = 0
    for i in range((lo0 - off[0]) // g, (hi0 - off[0]) // g + 1):
        for j in range((lo1 - off[1]) // g, (hi1 - off[1]) // g + 1):
            for k in range((lo2 - off[2]) // g, (hi2 - off[2]) // g + 1):
                if i < 0 or j < 0 or k < 0 or i >= dims[0] or j >= dims[1] or k >= dims[2]:
                    continue
                cell = (i * dims[1] + j) * dims[2] + k
                # the cell's box: entries of dead triangles, of triangles that moved away, and
                # repeated ones (a triangle registered again after a change) are unlinked
                x0 = off[0] + i * g
                x1 = off[1] + j * g
                x2 = off[2] + k * g
                ctr[C_SSTAMP] += 1
                cs = ctr[C_SSTAMP]
                prev = -1
                e = chead[cell]
                while e >= 0:
                    t2 = etri[e]
                    nx = enext[e]
                    if (
                        not alive[t2]
                        or seen2[t2] == cs
                        or tbox[t2, 3] < x0
                        or tbox[t2, 0] > x0 + g
                        or tbox[t2, 4] < x1
                        or tbox[t2, 1] > x1 + g
                        or tbox[t2, 5] < x2
                        or tbox[t2, 2] > x2 + g
                    ):
                        if prev < 0:
                            chead[cell] = nx
                        else:
                            enext[prev] = nx
                        e = nx
                        continue
                    seen2[t2] = cs
                    prev = e
                    e = nx
                    if seen[t2] == ss:
                        continue
                    seen[t2] = ss
                    if tmark[t2] == stamp:
                        continue
                    if (
                        tbox[t2, 3] < lo0
                        or tbox[t2, 0] > hi0
                        or tbox[t2, 4] < lo1
                        or tbox[t2, 1] > hi1
                        or tbox[t2, 5] < lo2
                        or tbox[t2, 2] > hi2
                    ):
                        continue
                    if nc >= cand.shape[0]:
                        return False
                    cand[nc] = t2
                    nc += 1
    for s in range(nn):
        a0, a1, a2, d0, d1, d2 = _tri_bbox(pos[newt[s, 0]], pos[newt[s, 1]], pos[newt[s, 2]])
        for q in range(nc):
            t2 = cand[q]
            if (
                tbox[t2, 3] < a0
                or tbox[t2, 0] > d0
                or tbox[t2, 4] < a1
                or tbox[t2, 1] > d1
                or tbox[t2, 5] < a2
                or tbox[t2, 2] > d2
            ):
                continue
            if tri_tri_bad(pos, newt[s], tri[t2]):
                return False
        for s2 in range(s):
            if tri_tri_bad(pos, newt[s], newt[s2]):
                return False
    return True


@njit(cache=True)
def _swept(o, star, ns, newt, newid, nn, tri, tpatch, pos, closers, ncl):
    """Centre o lies inside one patch's closed surface of old and new triangles (closed along
    a curve by the `closers` triangles)."""
    for r in range(RAYS.shape[0]):
        d = RAYS[r]
        degenerate = False
        bad = False
        for s0 in range(ns):
            pid = tpatch[star[s0]]
            first = True
            for s1 in range(s0):
                if tpatch[star[s1]] == pid:
                    first = False
                    break
            if not first:
                continue
            cnt = 0
            for s in range(ns):
                t = star[s]
                if tpatch[t] != pid:
                    continue
                h = ray_hits(o, d, pos[tri[t, 0]], pos[tri[t, 1]], pos[tri[t, 2]])
                if h < 0:
                    degenerate = True
                    break
                cnt += h
            if degenerate:
                break
            for s in range(nn):
                if tpatch[newid[s]] != pid:
                    continue
                h = ray_hits(o, d, pos[newt[s, 0]], pos[newt[s, 1]], pos[newt[s, 2]])
                if h < 0:
                    degenerate = True
                    break
                cnt += h
            if degenerate:
                break
            for c in range(ncl):
                a = pos[closers[c, 0]]
                b = pos[closers[c, 1]]
                e = pos[closers[c, 2]]
                cx = (b[1] - a[1]) * (e[2] - a[2]) - (b[2] - a[2]) * (e[1] - a[1])
                cy = (b[2] - a[2]) * (e[0] - a[0]) - (b[0] - a[0]) * (e[2] - a[2])
                cz = (b[0] - a[0]) * (e[1] - a[1]) - (b[1] - a[1]) * (e[0] - a[0])
                if cx != 0 or cy != 0 or cz != 0:
                    h = ray_hits(o, d, a, b, e)
                    if h < 0:
                        degenerate = True
                        break
                    cnt += h
            if degenerate:
                break
            if cnt % 2 == 1:
                bad = True
                break
        if degenerate:
            continue
        return bad
    return True  # every ray grazed: refuse


@njit(cache=True)
def _margin_ok(newt, nn, pos, posf, mu2, U, stats):
    """Item 6, the margin: no voxel centre closer than the margin to a new triangle."""
    mu = 0
    while mu * mu < mu2:
        mu += 1
    of = np.empty(3, np.float64)
    for s in range(nn):
        lo0, lo1, lo2, hi0, hi1, hi2 = _tri_bbox(pos[newt[s, 0]], pos[newt[s, 1]], pos[newt[s, 2]])
        for i in range(-((mu - lo0) // U), (hi0 + mu) // U + 1):
            for j in range(-((mu - lo1) // U), (hi1 + mu) // U + 1):
                for k in range(-((mu - lo2) // U), (hi2 + mu) // U + 1):
                    of[0] = U * i
                    of[1] = U * j
                    of[2] = U * k
                    if (
                        point_tri_dist2(of, posf[newt[s, 0]], posf[newt[s, 1]], posf[newt[s, 2]])
                        < mu2
                    ):
                        stats[S_MARGIN] += 1
                        return False
    return True


@njit(cache=True)
def _swept_ok(star, ns, newt, newid, nn, tri, tpatch, pos, U, closers, ncl, stats):
    """Item 6, the sweep: no voxel centre inside a patch's closed surface of old and new
    triangles (centres in the box of the old triangles, which holds the new ones)."""
    o = np.empty(3, np.int64)
    lo0, lo1, lo2, hi0, hi1, hi2 = _tri_bbox(
        pos[tri[star[0], 0]], pos[tri[star[0], 1]], pos[tri[star[0], 2]]
    )
    for s in range(1, ns):
        b0, b1, b2, c0, c1, c2 = _tri_bbox(
            pos[tri[star[s], 0]], pos[tri[star[s], 1]], pos[tri[star[s], 2]]
        )
        lo0 = min(lo0, b0)
        lo1 = min(lo1, b1)
        lo2 = min(lo2, b2)
        hi0 = max(hi0, c0)
        hi1 = max(hi1, c1)
        hi2 = max(hi2, c2)
    for s in range(nn):
        b0, b1, b2, c0, c1, c2 = _tri_bbox(pos[newt[s, 0]], pos[newt[s, 1]], pos[newt[s, 2]])
        lo0 = min(lo0, b0)
        lo1 = min(lo1, b1)
        lo2 = min(lo2, b2)
        hi0 = max(hi0, c0)
        hi1 = max(hi1, c1)
        hi2 = max(hi2, c2)
    for i in range(-((-lo0) // U), hi0 // U + 1):
        for j in range(-((-lo1) // U), hi1 // U + 1):
            for k in range(-((-lo2) // U), hi2 // U + 1):
                o[0] = U * i
                o[1] = U * j
                o[2] = U * k
                if _swept(o, star, ns, newt, newid, nn, tri, tpatch, pos, closers, ncl):
                    stats[S_SWEPT] += 1
                    return False
    return True


@njit(cache=True)
def _item_dist_ok(item, F, fine_pts, cen_pos, tri_pts, tol2, p):
    """Item `item` (an exact triangle below F, else a centre) within the tolerance of the
    triangle with vertex positions tri_pts (3, 3); p: a (3,) float scratch."""
    if item < F:
        for k in range(3):
            for q in range(3):
                p[q] = fine_pts[item, k, q]
            if point_tri_dist2(p, tri_pts[0], tri_pts[1], tri_pts[2]) > tol2:
                return False
        return True
    for q in range(3):
        p[q] = cen_pos[item - F, q]
    return point_tri_dist2(p, tri_pts[0], tri_pts[1], tri_pts[2]) <= tol2


@njit(cache=True)
def _covers_ok(
    star, ns, newt, newid, nn, tpatch, posf, cov, item_patch, fine_pts, cen_pos, F, tol2, ibuf, itri
):
    """Item 7: every item of the old triangles finds a new triangle of its patch (the one that
    took its old cover's place first). Returns the number of items (in ibuf, their new covers in
    itri), -1 if one fails."""
    cov_head, cov_next, cov_of = cov
    m = 0
    tp = np.empty((3, 3), np.float64)
    pscr = np.empty(3, np.float64)
    tol = np.sqrt(tol2)
    # boxes of the new triangles, grown by the tolerance
    box = np.empty((nn, 6), np.float64)
    for q in range(nn):
        for r in range(3):
            a = posf[newt[q, 0], r]
            b = posf[newt[q, 1], r]
            c = posf[newt[q, 2], r]
            box[q, r] = min(a, b, c) - tol
            box[q, 3 + r] = max(a, b, c) + tol
    for s in range(ns):
        it = cov_head[star[s]]
        while it >= 0:
            found = -1
            for qq in range(nn + 1):
                if qq == 0:
                    q = -1
                    for r in range(nn):  # the new triangle with the old cover's id
                        if newid[r] == star[s]:
                            q = r
                    if q < 0:
                        continue
                else:
                    q = qq - 1
                    if newid[q] == star[s]:
                        continue
                t = newid[q]
                if tpatch[t] != item_patch[it]:
                    continue
                inside = True
                if it < F:
                    for k in range(3):
                        for r in range(3):
                            x = fine_pts[it, k, r]
                            if x < box[q, r] or x > box[q, 3 + r]:
                                inside = False
                else:
                    for r in range(3):
                        x = cen_pos[it - F, r]
                        if x < box[q, r] or x > box[q, 3 + r]:
                            inside = False
                if not inside:
                    continue
                for k in range(3):
                    for r in range(3):
                        tp[k, r] = posf[newt[q, k], r]
                if _item_dist_ok(it, F, fine_pts, cen_pos, tp, tol2, pscr):
                    found = t
                    break
            if found < 0 or m >= ibuf.shape[0] - 16:
                return -1
            ibuf[m] = it
            itri[m] = found
            m += 1
            it = cov_next[it]
    return m


@njit(cache=True)
def _commit_covers(star, ns, cov, ibuf, itri, m):
    cov_head, cov_next, cov_of = cov
    for s in range(ns):
        cov_head[star[s]] = -1
    for q in range(m):
        it = ibuf[q]
        t = itri[q]
        cov_of[it] = t
        cov_next[it] = cov_head[t]
        cov_head[t] = it


@njit(cache=True)
def _chain_ok(chain_pts, base, lo_i, hi_i, a, b, c, two, tol2):
    """Every exact curve point lo_i..hi_i within the tolerance of segment ab (or of ab and bc
    when `two`)."""
    for i in range(lo_i, hi_i + 1):
        p = chain_pts[base + i].astype(np.float64)
        d = seg_dist2(p, a, b)
        if two:
            d = min(d, seg_dist2(p, b, c))
        if d > tol2:
            return False
    return True


@njit(cache=True)
def check(
    u,
    v,
    w_other,
    star,
    ns,
    newt,
    newid,
    nn,
    closers,
    ncl,
    flat_only,
    collapse,
    mesh,
    curves,
    lists,
    grid,
    cov,
    ref,
    par,
    work,
    ctr,
    stats,
):
    """Items 3 to 7 for replacing the star of u by the new triangles. Returns the number of
    items to re-cover (in work's buffers), -1 when a check fails."""
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    cnb, vchain, vcpos, chain_start, chain_pts = curves
    fine_pts, item_patch, cen_pos, astart, apid, patch_box, qshape = ref
    U, tol2, mu2, max_edge2, cos_bound, cos_wedge, sc = par
    tmark, seen, cand, ibuf, itri = work
    stamp = ctr[C_STAMP]
    F = fine_pts.shape[0]
    s_a = itri[-15:-12]
    s_b = itri[-12:-9]
    s_c = itri[-9:-6]
    s_lo = itri[-6:-3]
    s_hi = itri[-3:]
    if not _shape_ok(newt, newid, nn, tri, pos, cos_bound, max_edge2, sc, stats):
        return -1
    flat = _flat(star, ns, newt, nn, tri, pos)
    if flat_only and not flat:
        return -1
    if not flat and not _wedges_ok(
        newt, nn, tri, pos, alive, tmark, stamp, lists, cand[:4096], cos_wedge, sc
    ):
        stats[S_SHAPE] += 1
        return -1
    if vtype[u] == CURVE:
        h = vchain[u]
        base = chain_start[h]
        last = chain_start[h + 1] - base - 1
        c0 = cnb[u, 0]
        c1 = cnb[u, 1]
        lo_i = vcpos[c0] if vtype[c0] == CURVE else 0
        hi_i = vcpos[c1] if vtype[c1] == CURVE else last
        if collapse:
            good = _chain_ok(
                chain_pts, base, lo_i, hi_i, posf[w_other], posf[v], posf[v], False, tol2
            )
        else:
            good = _chain_ok(chain_pts, base, lo_i, hi_i, posf[c0], posf[v], posf[c1], True, tol2)
        if not good:
            stats[S_CURVE] += 1
            return -1
    if flat:
        stats[S_FLAT] += 1
    else:
        # cheapest and most often failing first: the allowed voxels, the margin
        for s in range(nn):
            t = newid[s]
            if not tri_in_allowed(
                pos[newt[s, 0]],
                pos[newt[s, 1]],
                pos[newt[s, 2]],
                tpatch[t],
                astart,
                apid,
                qshape,
                patch_box[tpatch[t]],
                U,
                s_a,
                s_b,
                s_c,
                s_lo,
                s_hi,
            ):
                stats[S_ALLOWED] += 1
                return -1
        if not _margin_ok(newt, nn, pos, posf, mu2, U, stats):
            return -1
    m = _covers_ok(
        star,
        ns,
        newt,
        newid,
        nn,
        tpatch,
        posf,
        cov,
        item_patch,
        fine_pts,
        cen_pos,
        F,
        tol2,
        ibuf,
        itri,
    )
    if m < 0:
        stats[S_COVER] += 1
        return m
    if not flat:
        if not _swept_ok(star, ns, newt, newid, nn, tri, tpatch, pos, U, closers, ncl, stats):
            return -1
        if not _meets_nothing(
            newt, nn, tri, pos, alive, tmark, stamp, seen, ctr, grid, cand, grid[6], grid[7]
        ):
            stats[S_MEET] += 1
            return -1
    return m


# --------------------------------------------------------------------------------------------
# the three passes


@njit(cache=True)
def _push(u, cost, ver, heap, hn):
    hcost, hu, hv = heap
    if hn >= hcost.shape[0]:
        return -1
    hcost[hn] = cost
    hu[hn] = u
    hv[hn] = ver[u]
    i = hn
    while i > 0:
        p = (i - 1) // 2
        if hcost[p] <= hcost[i]:
            break
        hcost[i], hcost[p] = hcost[p], hcost[i]
        hu[i], hu[p] = hu[p], hu[i]
        hv[i], hv[p] = hv[p], hv[i]
        i = p
    return hn + 1


@njit(cache=True)
def _pop(heap, hn):
    hcost, hu, hv = heap
    last = hn - 1
    u, vu = hu[0], hv[0]
    hcost[0] = hcost[last]
    hu[0] = hu[last]
    hv[0] = hv[last]
    i = 0
    n = last
    while True:
        lft = 2 * i + 1
        if lft >= n:
            break
        m = lft
        if lft + 1 < n and hcost[lft + 1] < hcost[lft]:
            m = lft + 1
        if hcost[i] <= hcost[m]:
            break
        hcost[i], hcost[m] = hcost[m], hcost[i]
        hu[i], hu[m] = hu[m], hu[i]
        hv[i], hv[m] = hv[m], hv[i]
        i = m
    return u, vu


@njit(cache=True)
def _targets(u, mesh, curves, lists, star, ns, out, dist):
    """Candidate targets of u's collapse, nearest first: its neighbours over interior edges
    (free), or its two curve neighbours."""
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    cnb = curves[0]
    n = 0
    if vtype[u] == CURVE:
        for k in range(2):
            if cnb[u, k] >= 0:
                out[n] = cnb[u, k]
                n += 1
    else:
        for s in range(ns):
            t = star[s]
            for k in range(3):
                if tri[t, k] == u:
                    out[n] = tri[t, (k + 1) % 3]
                    n += 1
    for i in range(n):
        x = out[i]
        dx = pos[x, 0] - pos[u, 0]
        dy = pos[x, 1] - pos[u, 1]
        dz = pos[x, 2] - pos[u, 2]
        dist[i] = float(dx * dx + dy * dy + dz * dz)
    # insertion sort (a handful of neighbours)
    for i in range(1, n):
        j = i
        while j > 0 and dist[j - 1] > dist[j]:
            dist[j - 1], dist[j] = dist[j], dist[j - 1]
            out[j - 1], out[j] = out[j], out[j - 1]
            j -= 1
    return n


@njit(cache=True)
def _push_vertex(u, mesh, curves, lists, ver, heap, hn, buf, tg, dist):
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    head, tail, nxt = lists
    if vtype[u] == FIXED or not valive[u]:
        return hn
    ns = gather_star(u, head, tail, nxt, alive, tri, buf)
    n = _targets(u, mesh, curves, lists, buf, ns, tg, dist)
    if n == 0:
        return hn
    return _push(u, dist[0], ver, heap, hn)


@njit(cache=True)
def collapse_pass(mesh, curves, lists, grid, cov, ref, par, work, ctr, stats, ver, flat_only):
    """Collapses, vertices with the shortest edge first, each to its nearest neighbour that
    passes, until none does."""
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    cnb, vchain, vcpos, chain_start, chain_pts = curves
    head, tail, nxt = lists
    tmark, seen, cand, ibuf, itri = work
    N = valive.shape[0]
    cap = 2 * N + 4096
    heap = (np.empty(cap, np.float64), np.empty(cap, np.int64), np.empty(cap, np.int64))
    star = np.empty(4096, np.int64)
    star2 = np.empty(4096, np.int64)
    newt = np.empty((4096, 3), np.int64)
    newid = np.empty(4096, np.int64)
    closers = np.empty((2, 3), np.int64)
    tg = np.empty(4096, np.int64)
    dist = np.empty(4096, np.float64)
    vmark = np.zeros(N, np.int64)
    vmark2 = np.zeros(N, np.int64)
    hn = 0
    for u in range(N):
        hn = _push_vertex(u, mesh, curves, lists, ver, heap, hn, star, tg, dist)
    while hn > 0:
        u, vu_ = _pop(heap, hn)
        hn -= 1
        if not valive[u] or ver[u] != vu_:
            continue
        ns = gather_star(u, head, tail, nxt, alive, tri, star)
        if ns == 0 or ns > 2000:
            continue
        ntg = _targets(u, mesh, curves, lists, star, ns, tg, dist)
        done = False
        for ti in range(ntg):
            v = tg[ti]
            ctr[C_STAMP] += 1
            stamp = ctr[C_STAMP]
            nk = 0
            for s in range(ns):
                t = star[s]
                tmark[t] = stamp
                if tri[t, 0] == v or tri[t, 1] == v or tri[t, 2] == v:
                    nk += 1
            if nk == 0:
                continue
            w_other = -1
            if vtype[u] == CURVE:
                w_other = cnb[u, 1] if cnb[u, 0] == v else cnb[u, 0]
                if w_other == v or cnb[v, 0] == w_other or cnb[v, 1] == w_other:
                    continue
            elif nk != 2:
                continue
            # link condition
            nv2 = gather_star(v, head, tail, nxt, alive, tri, star2)
            for s in range(nv2):
                for k in range(3):
                    vmark[tri[star2[s], k]] = stamp
            for s in range(ns):
                t = star[s]
                if tri[t, 0] == v or tri[t, 1] == v or tri[t, 2] == v:
                    for k in range(3):
                        vmark2[tri[t, k]] = stamp
            link_ok = True
            for s in range(ns):
                for k in range(3):
                    x = tri[star[s], k]
                    if x != u and x != v and vmark[x] == stamp and vmark2[x] != stamp:
                        link_ok = False
            if not link_ok:
                stats[S_LINK] += 1
                continue
            nn = 0
            for s in range(ns):
                t = star[s]
                if tri[t, 0] == v or tri[t, 1] == v or tri[t, 2] == v:
                    continue
                for k in range(3):
                    newt[nn, k] = v if tri[t, k] == u else tri[t, k]
                newid[nn] = t
                nn += 1
            ncl = 0
            if vtype[u] == CURVE:
                closers[0, 0] = w_other
                closers[0, 1] = u
                closers[0, 2] = v
                ncl = 1
            m = check(
                u,
                v,
                w_other,
                star,
                ns,
                newt,
                newid,
                nn,
                closers,
                ncl,
                flat_only,
                True,
                mesh,
                curves,
                lists,
                grid,
                cov,
                ref,
                par,
                work,
                ctr,
                stats,
            )
            if m < 0:
                continue
            if ctr[C_NENT] + 512 * nn >= grid[5].shape[0]:
                return False  # the caller rebuilds the grid and goes on
            for s in range(ns):
                t = star[s]
                if tri[t, 0] == v or tri[t, 1] == v or tri[t, 2] == v:
                    alive[t] = False
            for s in range(nn):
                t = newid[s]
                for k in range(3):
                    tri[t, k] = newt[s, k]
                grid_insert(t, tri, pos, grid, ctr)
            _commit_covers(star, ns, cov, ibuf, itri, m)
            if head[u] >= 0:
                if head[v] < 0:
                    head[v] = head[u]
                else:
                    nxt[tail[v]] = head[u]
                tail[v] = tail[u]
            head[u] = -1
            tail[u] = -1
            valive[u] = False
            stats[S_COLLAPSE] += 1
            if vtype[u] == CURVE:
                if v == cnb[u, 1]:
                    if vtype[v] == CURVE:
                        cnb[v, 0] = w_other
                    if vtype[w_other] == CURVE:
                        cnb[w_other, 1] = v
                else:
                    if vtype[v] == CURVE:
                        cnb[v, 1] = w_other
                    if vtype[w_other] == CURVE:
                        cnb[w_other, 0] = v
            # re-push v and the link of u
            if hn + nn + 16 >= heap[0].shape[0]:
                heap = _grow_heap(heap, hn)
            ctr[C_STAMP] += 1
            stamp = ctr[C_STAMP]
            for s in range(nn):
                for k in range(3):
                    x = newt[s, k]
                    if vmark[x] != stamp:
                        vmark[x] = stamp
                        ver[x] += 1
                        hn = _push_vertex(
                            x, mesh, curves, lists, ver, heap, hn, star2, tg[2048:], dist[2048:]
                        )
            done = True
            break
        _ = done
    return True


@njit(cache=True)
def _grow_heap(heap, hn):
    hcost, hu, hv = heap
    cap = 2 * hcost.shape[0]
    a = np.empty(cap, np.float64)
    a[:hn] = hcost[:hn]
    b = np.empty(cap, np.int64)
    b[:hn] = hu[:hn]
    c = np.empty(cap, np.int64)
    c[:hn] = hv[:hn]
    return (a, b, c)


@njit(cache=True)
def move_pass(mesh, curves, lists, grid, cov, ref, par, work, ctr, stats):
    """Every vertex that is not fixed towards the centroid of its neighbours, if it passes."""
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    cnb = curves[0]
    head, tail, nxt = lists
    tmark, seen, cand, ibuf, itri = work
    N = valive.shape[0]
    SCR = N
    star = np.empty(4096, np.int64)
    newt = np.empty((4096, 3), np.int64)
    newid = np.empty(4096, np.int64)
    closers = np.empty((2, 3), np.int64)
    vmark = np.zeros(N, np.int64)
    for u in range(N):
        if not valive[u] or vtype[u] == FIXED:
            continue
        ns = gather_star(u, head, tail, nxt, alive, tri, star)
        if ns == 0 or ns > 2000:
            continue
        sx = 0.0
        sy = 0.0
        sz = 0.0
        cnt = 0
        ctr[C_STAMP] += 1
        stamp = ctr[C_STAMP]
        if vtype[u] == CURVE:
            for k in range(2):
                x = cnb[u, k]
                sx += pos[x, 0]
                sy += pos[x, 1]
                sz += pos[x, 2]
                cnt += 1
        else:
            for s in range(ns):
                for k in range(3):
                    x = tri[star[s], k]
                    if x != u and vmark[x] != stamp:
                        vmark[x] = stamp
                        sx += pos[x, 0]
                        sy += pos[x, 1]
                        sz += pos[x, 2]
                        cnt += 1
        if cnt == 0:
            continue
        for damp in (0.5, 0.25):
            ctr[C_STAMP] += 1
            stamp = ctr[C_STAMP]
            for s in range(ns):
                tmark[star[s]] = stamp
            pos[SCR, 0] = int(round(pos[u, 0] + damp * (sx / cnt - pos[u, 0])))
            pos[SCR, 1] = int(round(pos[u, 1] + damp * (sy / cnt - pos[u, 1])))
            pos[SCR, 2] = int(round(pos[u, 2] + damp * (sz / cnt - pos[u, 2])))
            if pos[SCR, 0] == pos[u, 0] and pos[SCR, 1] == pos[u, 1] and pos[SCR, 2] == pos[u, 2]:
                break
            ncl = 0
            if vtype[u] == CURVE:
                closers[0, 0] = cnb[u, 0]
                closers[0, 1] = u
                closers[0, 2] = SCR
                closers[1, 0] = u
                closers[1, 1] = cnb[u, 1]
                closers[1, 2] = SCR
                ncl = 2
            done = _try_move(
                u, SCR, star, ns, newt, newid, closers, ncl,
                mesh, curves, lists, grid, cov, ref, par, work, ctr, stats,
            )  # fmt: skip
            if done < 0:
                return False
            if done:
                break
    return True


@njit(cache=True)
def _try_move(u, SCR, star, ns, newt, newid, closers, ncl, mesh, curves, lists, grid, cov, ref,
              par, work, ctr, stats):  # fmt: skip
    """Move vertex u to the position written in pos[SCR] if every check holds (the star's
    triangles are marked in tmark by the caller; `closers` close a curve vertex's sweep):
    1 moved, 0 refused, -1 the grid is full (the pass stops and is run again)."""
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    tmark, seen, cand, ibuf, itri = work
    for k in range(3):
        posf[SCR, k] = pos[SCR, k]
    for s in range(ns):
        t = star[s]
        for k in range(3):
            newt[s, k] = SCR if tri[t, k] == u else tri[t, k]
        newid[s] = t
    m = check(
        u, SCR, -1, star, ns, newt, newid, ns, closers, ncl, False, False,
        mesh, curves, lists, grid, cov, ref, par, work, ctr, stats,
    )  # fmt: skip
    if m < 0:
        return 0
    if ctr[C_NENT] + 512 * ns >= grid[5].shape[0]:
        return -1
    for k in range(3):
        pos[u, k] = pos[SCR, k]
        posf[u, k] = pos[SCR, k]
    for s in range(ns):
        grid_insert(star[s], tri, pos, grid, ctr)
    _commit_covers(star, ns, cov, ibuf, itri, m)
    stats[S_MOVE] += 1
    return 1


@njit(cache=True)
def restore_pass(mesh, curves, lists, grid, cov, ref, par, work, ctr, stats, hpatch, done):
    """Every free vertex along the normal of its star by ``hpatch[patch]`` units (towards the
    higher label, which the patch's triangles face), if it passes the checks: the volume moved
    from one label to the other is hpatch times the star's area, so one pass moves about
    hpatch times the patch's area (`_simplify.restore_hpatch` chooses hpatch). A vertex moves
    once (`done`: a pass cut short by a full grid and run again passes over the moved ones)."""
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    head, tail, nxt = lists
    tmark, seen, cand, ibuf, itri = work
    N = valive.shape[0]
    SCR = N
    star = np.empty(4096, np.int64)
    newt = np.empty((4096, 3), np.int64)
    newid = np.empty(4096, np.int64)
    closers = np.empty((2, 3), np.int64)
    for u in range(N):
        if not valive[u] or vtype[u] != FREE or done[u]:
            continue
        ns = gather_star(u, head, tail, nxt, alive, tri, star)
        if ns == 0 or ns > 2000:
            continue
        h = hpatch[tpatch[star[0]]]
        if h == 0.0:
            continue
        cx = 0.0
        cy = 0.0
        cz = 0.0
        for s in range(ns):
            t = star[s]
            a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
            ex = float(pos[b, 0] - pos[a, 0])
            ey = float(pos[b, 1] - pos[a, 1])
            ez = float(pos[b, 2] - pos[a, 2])
            fx = float(pos[c, 0] - pos[a, 0])
            fy = float(pos[c, 1] - pos[a, 1])
            fz = float(pos[c, 2] - pos[a, 2])
            cx += ey * fz - ez * fy
            cy += ez * fx - ex * fz
            cz += ex * fy - ey * fx
        norm = np.sqrt(cx * cx + cy * cy + cz * cz)
        if norm == 0.0:
            continue
        for damp in (1.0, 0.5, 0.25):
            ctr[C_STAMP] += 1
            stamp = ctr[C_STAMP]
            for s in range(ns):
                tmark[star[s]] = stamp
            step = damp * h / norm
            pos[SCR, 0] = int(round(pos[u, 0] + step * cx))
            pos[SCR, 1] = int(round(pos[u, 1] + step * cy))
            pos[SCR, 2] = int(round(pos[u, 2] + step * cz))
            if pos[SCR, 0] == pos[u, 0] and pos[SCR, 1] == pos[u, 1] and pos[SCR, 2] == pos[u, 2]:
                break
            moved = _try_move(
                u, SCR, star, ns, newt, newid, closers, 0,
                mesh, curves, lists, grid, cov, ref, par, work, ctr, stats,
            )  # fmt: skip
            if moved < 0:
                return False
            if moved:
                done[u] = True
                break
    return True


@njit(cache=True)
def flip_pass(mesh, curves, lists, grid, cov, ref, par, work, ctr, stats):
    """Flip the diagonal of two triangles of one patch where it raises their smallest angle."""
    pos, posf, tri, tpatch, alive, valive, vtype = mesh
    head, tail, nxt = lists
    tmark, seen, cand, ibuf, itri = work
    T = tri.shape[0]
    star = np.empty(4096, np.int64)
    star2 = np.empty(4096, np.int64)
    newt = np.empty((2, 3), np.int64)
    newid = np.empty(2, np.int64)
    pair = np.empty(2, np.int64)
    closers = np.empty((2, 3), np.int64)
    for t in range(T):
        for k in range(3):
            if not alive[t]:
                break
            u = tri[t, k]
            v = tri[t, (k + 1) % 3]
            a = tri[t, (k + 2) % 3]
            ns = gather_star(u, head, tail, nxt, alive, tri, star)
            t2 = -1
            n_on = 0
            for s in range(ns):
                x = star[s]
                if x != t and (tri[x, 0] == v or tri[x, 1] == v or tri[x, 2] == v):
                    t2 = x
                    n_on += 1
            if n_on != 1 or tpatch[t2] != tpatch[t]:
                continue
            b = tri[t2, 0] + tri[t2, 1] + tri[t2, 2] - u - v
            if b == a:
                continue
            nb = gather_star(a, head, tail, nxt, alive, tri, star2)
            exists = False
            for s in range(nb):
                x = star2[s]
                if tri[x, 0] == b or tri[x, 1] == b or tri[x, 2] == b:
                    exists = True
            if exists:
                continue
            sc = par[6]
            c_old = max(
                min_angle_cos_scaled(pos[u], pos[v], pos[a], sc),
                min_angle_cos_scaled(pos[v], pos[u], pos[b], sc),
            )
            c_new = max(
                min_angle_cos_scaled(pos[u], pos[b], pos[a], sc),
                min_angle_cos_scaled(pos[b], pos[v], pos[a], sc),
            )
            if c_new >= c_old - 1e-9:
                continue
            ctr[C_STAMP] += 1
            stamp = ctr[C_STAMP]
            pair[0] = t
            pair[1] = t2
            tmark[t] = stamp
            tmark[t2] = stamp
            newt[0, 0] = u
            newt[0, 1] = b
            newt[0, 2] = a
            newt[1, 0] = b
            newt[1, 1] = v
            newt[1, 2] = a
            newid[0] = t
            newid[1] = t2
            m = check(
                a,
                b,
                -1,
                pair,
                2,
                newt,
                newid,
                2,
                closers,
                0,
                False,
                False,
                mesh,
                curves,
                lists,
                grid,
                cov,
                ref,
                par,
                work,
                ctr,
                stats,
            )
            if m < 0:
                continue
            if ctr[C_NENT] + 1024 >= grid[5].shape[0]:
                return False
            ku = 0
            for q in range(3):
                if tri[t, q] == u:
                    ku = q
            cv = 3 * t + (ku + 1) % 3
            list_remove(v, cv, head, tail, nxt)
            tri[t, (ku + 1) % 3] = b
            list_append(b, cv, head, tail, nxt)
            kv = 0
            for q in range(3):
                if tri[t2, q] == v:
                    kv = q
            c0 = 3 * t2 + kv
            c1 = 3 * t2 + (kv + 1) % 3
            c2 = 3 * t2 + (kv + 2) % 3
            list_remove(v, c0, head, tail, nxt)
            list_remove(u, c1, head, tail, nxt)
            list_remove(b, c2, head, tail, nxt)
            tri[t2, kv] = b
            tri[t2, (kv + 1) % 3] = v
            tri[t2, (kv + 2) % 3] = a
            list_append(b, c0, head, tail, nxt)
            list_append(v, c1, head, tail, nxt)
            list_append(a, c2, head, tail, nxt)
            grid_insert(t, tri, pos, grid, ctr)
            grid_insert(t2, tri, pos, grid, ctr)
            _commit_covers(pair, 2, cov, ibuf, itri, m)
            stats[S_FLIP] += 1
    return True


@njit(cache=True)
def initial_covers(tri, alive, pos, posf, fine_pts, item_patch, cen_pos, tpatch, grid, tol2, F):
    """Cover lists: each exact triangle by itself, each centre by a nearby exact triangle of
    its patch within the tolerance (-1 in `bad` when none)."""
    g, off, dims, chead, enext, etri, tbox, seen2, scratch = grid
    T = tri.shape[0]
    B = cen_pos.shape[0]
    cov_head = np.full(T, -1, np.int64)
    cov_next = np.full(F + B, -1, np.int64)
    cov_of = np.full(F + B, -1, np.int64)
    for f in range(F):
        cov_of[f] = f
        cov_next[f] = cov_head[f]
        cov_head[f] = f
    tp = np.empty((3, 3), np.float64)
    pscr = np.empty(3, np.float64)
    n_bad = 0
    for b in range(B):
        it = F + b
        i0 = (cen_pos[b, 0] - off[0]) // g
        j0 = (cen_pos[b, 1] - off[1]) // g
        k0 = (cen_pos[b, 2] - off[2]) // g
        found = -1
        for i in range(max(i0 - 1, 0), min(i0 + 1, dims[0] - 1) + 1):
            for j in range(max(j0 - 1, 0), min(j0 + 1, dims[1] - 1) + 1):
                for k in range(max(k0 - 1, 0), min(k0 + 1, dims[2] - 1) + 1):
                    e = chead[(i * dims[1] + j) * dims[2] + k]
                    while e >= 0 and found < 0:
                        t = etri[e]
                        e = enext[e]
                        if tpatch[t] != item_patch[it]:
                            continue
                        for q in range(3):
                            for r in range(3):
                                tp[q, r] = posf[tri[t, q], r]
                        if _item_dist_ok(it, F, fine_pts, cen_pos, tp, tol2, pscr):
                            found = t
        if found < 0:
            n_bad += 1
            continue
        cov_of[it] = found
        cov_next[it] = cov_head[found]
        cov_head[found] = it
    return (cov_head, cov_next, cov_of), n_bad
