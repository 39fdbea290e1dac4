"""Exact geometric predicates on integer coordinates (quarter voxels, or a fixed multiple of
them), for the simplification: orientation, segment/triangle and triangle/triangle
intersection, triangle/box overlap, ray parity, and point/triangle distance.

Every input coordinate is an integer well under 2**20, so the determinants below (products of
three differences) are exact in int64.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def orient3d(a, b, c, d):
    """det[b - a, c - a, d - a] (positive when d is above the counter-clockwise abc)."""
    bx, by, bz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    cx, cy, cz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    dx, dy, dz = d[0] - a[0], d[1] - a[1], d[2] - a[2]
    return bx * (cy * dz - cz * dy) - by * (cx * dz - cz * dx) + bz * (cx * dy - cy * dx)


@njit(cache=True, inline="always")
def _o2(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def _drop_axis(a, b, c):
    """The axis of the largest normal component of triangle abc (to project coplanar cases)."""
    ux, uy, uz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    vx, vy, vz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    nx = abs(uy * vz - uz * vy)
    ny = abs(uz * vx - ux * vz)
    nz = abs(ux * vy - uy * vx)
    if nx >= ny and nx >= nz:
        return 0
    if ny >= nz:
        return 1
    return 2


@njit(cache=True)
def _seg_seg_2d(p, q, r, s, i, j):
    """Closed segments pq and rs intersect (2D, coordinates i, j)."""
    d1 = _o2(r[i], r[j], s[i], s[j], p[i], p[j])
    d2 = _o2(r[i], r[j], s[i], s[j], q[i], q[j])
    d3 = _o2(p[i], p[j], q[i], q[j], r[i], r[j])
    d4 = _o2(p[i], p[j], q[i], q[j], s[i], s[j])
    if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and (
        (d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)
    ):
        return True
    if d1 == 0 and _on(r, s, p, i, j):
        return True
    if d2 == 0 and _on(r, s, q, i, j):
        return True
    if d3 == 0 and _on(p, q, r, i, j):
        return True
    if d4 == 0 and _on(p, q, s, i, j):
        return True
    return False


@njit(cache=True, inline="always")
def _on(a, b, c, i, j):
    """Collinear c lies within the box of segment ab."""
    return min(a[i], b[i]) <= c[i] <= max(a[i], b[i]) and min(a[j], b[j]) <= c[j] <= max(a[j], b[j])


@njit(cache=True)
def _in_tri_2d(p, a, b, c, i, j):
    """Closed 2D point-in-triangle."""
    d1 = _o2(a[i], a[j], b[i], b[j], p[i], p[j])
    d2 = _o2(b[i], b[j], c[i], c[j], p[i], p[j])
    d3 = _o2(c[i], c[j], a[i], a[j], p[i], p[j])
    return (d1 >= 0 and d2 >= 0 and d3 >= 0) or (d1 <= 0 and d2 <= 0 and d3 <= 0)


@njit(cache=True)
def seg_tri(p, q, a, b, c):
    """The closed segment pq meets the closed triangle abc."""
    sp = orient3d(a, b, c, p)
    sq = orient3d(a, b, c, q)
    if (sp > 0 and sq > 0) or (sp < 0 and sq < 0):
        return False
    if sp == 0 and sq == 0:
        ax = _drop_axis(a, b, c)
        i, j = (1, 2) if ax == 0 else ((0, 2) if ax == 1 else (0, 1))
        if _in_tri_2d(p, a, b, c, i, j) or _in_tri_2d(q, a, b, c, i, j):
            return True
        return (
            _seg_seg_2d(p, q, a, b, i, j)
            or _seg_seg_2d(p, q, b, c, i, j)
            or _seg_seg_2d(p, q, c, a, i, j)
        )
    o1 = orient3d(p, q, a, b)
    o2 = orient3d(p, q, b, c)
    o3 = orient3d(p, q, c, a)
    return (o1 >= 0 and o2 >= 0 and o3 >= 0) or (o1 <= 0 and o2 <= 0 and o3 <= 0)


@njit(cache=True)
def tri_tri_bad(P, t1, t2):
    """Triangles t1, t2 (vertex indices into P) meet other than along what they share.

    Sharing an edge: bad only when coplanar and folded onto each other. Sharing one vertex:
    bad when the edge of either opposite the shared vertex meets the other. Sharing none: bad
    when any edge of one meets the other."""
    ns = 0
    s1 = -1
    s2 = -1
    for i in range(3):
        for j in range(3):
            if t1[i] == t2[j]:
                ns += 1
                if s1 < 0:
                    s1 = i * 3 + j
                else:
                    s2 = i * 3 + j
    if ns == 3:
        return True
    a, b, c = P[t1[0]], P[t1[1]], P[t1[2]]
    d, e, f = P[t2[0]], P[t2[1]], P[t2[2]]
    # early out: one triangle strictly on one side of the other's plane (its shared vertices,
    # on the plane, aside)
    if ns < 2:
        o1 = orient3d(a, b, c, d)
        o2 = orient3d(a, b, c, e)
        o3 = orient3d(a, b, c, f)
        if (o1 >= 0 and o2 >= 0 and o3 >= 0 and (o1 > 0) + (o2 > 0) + (o3 > 0) >= 3 - ns) or (
            o1 <= 0 and o2 <= 0 and o3 <= 0 and (o1 < 0) + (o2 < 0) + (o3 < 0) >= 3 - ns
        ):
            return False
        o1 = orient3d(d, e, f, a)
        o2 = orient3d(d, e, f, b)
        o3 = orient3d(d, e, f, c)
        if (o1 >= 0 and o2 >= 0 and o3 >= 0 and (o1 > 0) + (o2 > 0) + (o3 > 0) >= 3 - ns) or (
            o1 <= 0 and o2 <= 0 and o3 <= 0 and (o1 < 0) + (o2 < 0) + (o3 < 0) >= 3 - ns
        ):
            return False
    if ns == 2:
        i1, j1 = s1 // 3, s1 % 3
        i2, j2 = s2 // 3, s2 % 3
        x = P[t1[3 - i1 - i2]]
        y = P[t2[3 - j1 - j2]]
        w1 = P[t1[i1]]
        w2 = P[t1[i2]]
        if orient3d(w1, w2, x, y) != 0:
            return False
        # coplanar: x and y on the same side of the shared edge means overlap
        ax = _drop_axis(w1, w2, x)
        i, j = (1, 2) if ax == 0 else ((0, 2) if ax == 1 else (0, 1))
        sx = _o2(w1[i], w1[j], w2[i], w2[j], x[i], x[j])
        sy = _o2(w1[i], w1[j], w2[i], w2[j], y[i], y[j])
        return (sx > 0 and sy > 0) or (sx < 0 and sy < 0)
    if ns == 1:
        i1, j1 = s1 // 3, s1 % 3
        p1 = P[t1[(i1 + 1) % 3]]
        q1 = P[t1[(i1 + 2) % 3]]
        p2 = P[t2[(j1 + 1) % 3]]
        q2 = P[t2[(j1 + 2) % 3]]
        return seg_tri(p1, q1, d, e, f) or seg_tri(p2, q2, a, b, c)
    return (
        seg_tri(a, b, d, e, f)
        or seg_tri(b, c, d, e, f)
        or seg_tri(c, a, d, e, f)
        or seg_tri(d, e, a, b, c)
        or seg_tri(e, f, a, b, c)
        or seg_tri(f, d, a, b, c)
    )


@njit(cache=True)
def tri_box_overlap(t0, t1, t2, lo, hi):
    """Closed triangle (t0, t1, t2) meets the closed box [lo, hi] (SAT, exact integers)."""
    for k in range(3):
        if max(t0[k], t1[k], t2[k]) < lo[k] or min(t0[k], t1[k], t2[k]) > hi[k]:
            return False
    # relative to the box's doubled centre, to stay in integers
    c0 = lo[0] + hi[0]
    c1 = lo[1] + hi[1]
    c2 = lo[2] + hi[2]
    h0 = hi[0] - lo[0]
    h1 = hi[1] - lo[1]
    h2 = hi[2] - lo[2]
    v00, v01, v02 = 2 * t0[0] - c0, 2 * t0[1] - c1, 2 * t0[2] - c2
    v10, v11, v12 = 2 * t1[0] - c0, 2 * t1[1] - c1, 2 * t1[2] - c2
    v20, v21, v22 = 2 * t2[0] - c0, 2 * t2[1] - c1, 2 * t2[2] - c2
    e00, e01, e02 = v10 - v00, v11 - v01, v12 - v02
    e10, e11, e12 = v20 - v10, v21 - v11, v22 - v12
    e20, e21, e22 = v00 - v20, v01 - v21, v02 - v22
    nx = e01 * e12 - e02 * e11
    ny = e02 * e10 - e00 * e12
    nz = e00 * e11 - e01 * e10
    d = nx * v00 + ny * v01 + nz * v02
    r = abs(nx) * h0 + abs(ny) * h1 + abs(nz) * h2
    if d > r or d < -r:
        return False
    for i in range(3):
        if i == 0:
            ex, ey, ez = e00, e01, e02
        elif i == 1:
            ex, ey, ez = e10, e11, e12
        else:
            ex, ey, ez = e20, e21, e22
        for ax in range(3):
            if ax == 0:
                a0, a1, a2 = 0, -ez, ey
            elif ax == 1:
                a0, a1, a2 = ez, 0, -ex
            else:
                a0, a1, a2 = -ey, ex, 0
            p0 = a0 * v00 + a1 * v01 + a2 * v02
            p1 = a0 * v10 + a1 * v11 + a2 * v12
            p2 = a0 * v20 + a1 * v21 + a2 * v22
            rr = abs(a0) * h0 + abs(a1) * h1 + abs(a2) * h2
            if min(p0, p1, p2) > rr or max(p0, p1, p2) < -rr:
                return False
    return True


#: Ray directions for the parity test, tried in turn when a ray grazes an edge or a vertex.
RAYS = np.array(
    [[1009, 1013, 1019], [-1021, 1031, 1033], [1039, -1049, 1051], [-1061, -1063, 1069]],
    np.int64,
)


@njit(cache=True, inline="always")
def _o3(ox, oy, oz, dx, dy, dz, a, b):
    """det[d, a - o, b - o]: the side of line (o, d) against edge ab."""
    ax, ay, az = a[0] - ox, a[1] - oy, a[2] - oz
    bx, by, bz = b[0] - ox, b[1] - oy, b[2] - oz
    return dx * (ay * bz - az * by) - dy * (ax * bz - az * bx) + dz * (ax * by - ay * bx)


@njit(cache=True)
def ray_hits(o, d, a, b, c):
    """Ray o + t d (t > 0) through triangle abc: 1 hit, 0 miss, -1 degenerate (grazes)."""
    ox, oy, oz = o[0], o[1], o[2]
    dx, dy, dz = d[0], d[1], d[2]
    s1 = _o3(ox, oy, oz, dx, dy, dz, a, b)
    s2 = _o3(ox, oy, oz, dx, dy, dz, b, c)
    s3 = _o3(ox, oy, oz, dx, dy, dz, c, a)
    if s1 == 0 or s2 == 0 or s3 == 0:
        # the ray's line meets the closed triangle on its boundary (or lies in its plane):
        # a degenerate case, tried again with another direction
        if (s1 >= 0 and s2 >= 0 and s3 >= 0) or (s1 <= 0 and s2 <= 0 and s3 <= 0):
            return -1
        return 0
    if not ((s1 > 0 and s2 > 0 and s3 > 0) or (s1 < 0 and s2 < 0 and s3 < 0)):
        return 0
    # in front: sign of n·(a - o) equals sign of n·d
    nx = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1])
    ny = (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2])
    nz = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    nd = nx * dx + ny * dy + nz * dz
    na = nx * (a[0] - ox) + ny * (a[1] - oy) + nz * (a[2] - oz)
    if na == 0:
        return -1
    return 1 if (na > 0) == (nd > 0) else 0


@njit(cache=True)
def point_tri_dist2(p, a, b, c):
    """Squared distance from point p to the closed triangle abc (floats)."""
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    acx, acy, acz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    apx, apy, apz = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0 and d2 <= 0:
        return apx * apx + apy * apy + apz * apz
    bpx, bpy, bpz = p[0] - b[0], p[1] - b[1], p[2] - b[2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0 and d4 <= d3:
        return bpx * bpx + bpy * bpy + bpz * bpz
    vc = d1 * d4 - d3 * d2
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        v = d1 / (d1 - d3)
        qx, qy, qz = apx - v * abx, apy - v * aby, apz - v * abz
        return qx * qx + qy * qy + qz * qz
    cpx, cpy, cpz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0 and d5 <= d6:
        return cpx * cpx + cpy * cpy + cpz * cpz
    vb = d5 * d2 - d1 * d6
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        w = d2 / (d2 - d6)
        qx, qy, qz = apx - w * acx, apy - w * acy, apz - w * acz
        return qx * qx + qy * qy + qz * qz
    va = d3 * d6 - d5 * d4
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        qx = bpx - w * (c[0] - b[0])
        qy = bpy - w * (c[1] - b[1])
        qz = bpz - w * (c[2] - b[2])
        return qx * qx + qy * qy + qz * qz
    den = 1.0 / (va + vb + vc)
    v = vb * den
    w = vc * den
    qx = apx - abx * v - acx * w
    qy = apy - aby * v - acy * w
    qz = apz - abz * v - acz * w
    return qx * qx + qy * qy + qz * qz


@njit(cache=True)
def min_angle_cos_scaled(a, b, c, sc):
    """Cosine of the smallest angle of triangle abc with coordinates scaled by sc (the voxel
    size: angles in physical space); 1.0 for a degenerate one."""
    best = -1.0
    for k in range(3):
        if k == 0:
            p, q, r = a, b, c
        elif k == 1:
            p, q, r = b, c, a
        else:
            p, q, r = c, a, b
        ux, uy, uz = (q[0] - p[0]) * sc[0], (q[1] - p[1]) * sc[1], (q[2] - p[2]) * sc[2]
        vx, vy, vz = (r[0] - p[0]) * sc[0], (r[1] - p[1]) * sc[1], (r[2] - p[2]) * sc[2]
        nu = ux * ux + uy * uy + uz * uz
        nv = vx * vx + vy * vy + vz * vz
        if nu == 0 or nv == 0:
            return 1.0
        cs = (ux * vx + uy * vy + uz * vz) / np.sqrt(nu * nv)
        if cs > best:
            best = cs
    return best


@njit(cache=True)
def min_angle_cos(a, b, c):
    """Cosine of the smallest angle of triangle abc (1.0 for a degenerate one)."""
    best = -1.0
    for k in range(3):
        if k == 0:
            p, q, r = a, b, c
        elif k == 1:
            p, q, r = b, c, a
        else:
            p, q, r = c, a, b
        ux, uy, uz = q[0] - p[0], q[1] - p[1], q[2] - p[2]
        vx, vy, vz = r[0] - p[0], r[1] - p[1], r[2] - p[2]
        nu = ux * ux + uy * uy + uz * uz
        nv = vx * vx + vy * vy + vz * vz
        if nu == 0 or nv == 0:
            return 1.0
        cs = (ux * vx + uy * vy + uz * vz) / np.sqrt(float(nu) * float(nv))
        if cs > best:
            best = cs
    return best
