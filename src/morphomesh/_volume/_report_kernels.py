"""Compiled parts of the volume report: voxel centres located in the tetrahedra, and distances
from sample points to sets of triangles (through a grid of the triangles)."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._geom_kernels import point_tri_dist2


@njit(cache=True)
def locate_centres(points, tets, tet_label, shape, eps):
    """For every voxel centre (integer lattice point), the label of the tetrahedron holding it.

    Returns (label per voxel (P*R*C,), with -1 where no tetrahedron holds it and -2 where two
    tetrahedra of different labels do; min barycentric margin seen per voxel)."""
    P, R, C = shape[0], shape[1], shape[2]
    n = P * R * C
    out = np.full(n, -1, np.int64)
    margin = np.full(n, -1.0)
    for t in range(tets.shape[0]):
        a = points[tets[t, 0]]
        b = points[tets[t, 1]]
        c = points[tets[t, 2]]
        d = points[tets[t, 3]]
        # inverse of [b - a, c - a, d - a]
        m00, m10, m20 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
        m01, m11, m21 = c[0] - a[0], c[1] - a[1], c[2] - a[2]
        m02, m12, m22 = d[0] - a[0], d[1] - a[1], d[2] - a[2]
        det = (
            m00 * (m11 * m22 - m12 * m21)
            - m01 * (m10 * m22 - m12 * m20)
            + m02 * (m10 * m21 - m11 * m20)
        )
        if det == 0:
            continue
        i00 = (m11 * m22 - m12 * m21) / det
        i01 = (m02 * m21 - m01 * m22) / det
        i02 = (m01 * m12 - m02 * m11) / det
        i10 = (m12 * m20 - m10 * m22) / det
        i11 = (m00 * m22 - m02 * m20) / det
        i12 = (m02 * m10 - m00 * m12) / det
        i20 = (m10 * m21 - m11 * m20) / det
        i21 = (m01 * m20 - m00 * m21) / det
        i22 = (m00 * m11 - m01 * m10) / det
        lo0 = int(np.ceil(min(a[0], b[0], c[0], d[0]) - eps))
        hi0 = int(np.floor(max(a[0], b[0], c[0], d[0]) + eps))
        lo1 = int(np.ceil(min(a[1], b[1], c[1], d[1]) - eps))
        hi1 = int(np.floor(max(a[1], b[1], c[1], d[1]) + eps))
        lo2 = int(np.ceil(min(a[2], b[2], c[2], d[2]) - eps))
        hi2 = int(np.floor(max(a[2], b[2], c[2], d[2]) + eps))
        for i in range(max(lo0, 0), min(hi0, P - 1) + 1):
            for j in range(max(lo1, 0), min(hi1, R - 1) + 1):
                for k in range(max(lo2, 0), min(hi2, C - 1) + 1):
                    x0 = i - a[0]
                    x1 = j - a[1]
                    x2 = k - a[2]
                    l1 = i00 * x0 + i01 * x1 + i02 * x2
                    l2 = i10 * x0 + i11 * x1 + i12 * x2
                    l3 = i20 * x0 + i21 * x1 + i22 * x2
                    l0 = 1.0 - l1 - l2 - l3
                    mn = min(l0, l1, l2, l3)
                    if mn < -eps:
                        continue
                    v = (i * R + j) * C + k
                    if out[v] == -1:
                        out[v] = tet_label[t]
                        margin[v] = mn
                    elif out[v] != tet_label[t]:
                        # on a face between two labels: keep the tetrahedron that holds it best
                        if mn > margin[v] + 2 * eps:
                            out[v] = tet_label[t]
                            margin[v] = mn
                        elif margin[v] <= mn + 2 * eps:
                            out[v] = -2
    return out, margin


@njit(cache=True)
def grid_of_triangles(P, tri, g, off, dims):
    """CSR lists of the triangles whose box meets each cell of a grid (cell g)."""
    T = tri.shape[0]
    count = np.zeros(dims[0] * dims[1] * dims[2] + 1, np.int64)
    for phase in range(2):
        if phase == 1:
            for c in range(count.shape[0] - 1):
                count[c + 1] += count[c]
            items = np.empty(count[-1], np.int64)
            fill = count[:-1].copy()
        for t in range(T):
            lo0 = min(P[tri[t, 0], 0], P[tri[t, 1], 0], P[tri[t, 2], 0])
            lo1 = min(P[tri[t, 0], 1], P[tri[t, 1], 1], P[tri[t, 2], 1])
            lo2 = min(P[tri[t, 0], 2], P[tri[t, 1], 2], P[tri[t, 2], 2])
            hi0 = max(P[tri[t, 0], 0], P[tri[t, 1], 0], P[tri[t, 2], 0])
            hi1 = max(P[tri[t, 0], 1], P[tri[t, 1], 1], P[tri[t, 2], 1])
            hi2 = max(P[tri[t, 0], 2], P[tri[t, 1], 2], P[tri[t, 2], 2])
            for i in range(int((lo0 - off[0]) // g), int((hi0 - off[0]) // g) + 1):
                for j in range(int((lo1 - off[1]) // g), int((hi1 - off[1]) // g) + 1):
                    for k in range(int((lo2 - off[2]) // g), int((hi2 - off[2]) // g) + 1):
                        cell = (i * dims[1] + j) * dims[2] + k
                        if phase == 0:
                            count[cell + 1] += 1
                        else:
                            items[fill[cell]] = t
                            fill[cell] += 1
    return count, items


@njit(cache=True, nogil=True)
def max_dist_to_triangles(q, P, tri, start, items, g, off, dims, cap):
    """max over the points of q of the distance to the nearest triangle (cells searched outwards
    up to `cap`; inf if a point has none within cap): a point's search stops at the first
    triangle nearer than the largest distance so far, which it cannot raise."""
    n = q.shape[0]
    worst = 0.0
    reach = int(np.ceil(cap / g)) + 1
    for s in range(n):
        i0 = int((q[s, 0] - off[0]) // g)
        j0 = int((q[s, 1] - off[1]) // g)
        k0 = int((q[s, 2] - off[2]) // g)
        best = np.inf
        done = False
        for r in range(reach + 1):
            for i in range(i0 - r, i0 + r + 1):
                for j in range(j0 - r, j0 + r + 1):
                    for k in range(k0 - r, k0 + r + 1):
                        if max(abs(i - i0), abs(j - j0), abs(k - k0)) != r:
                            continue
                        if i < 0 or j < 0 or k < 0 or i >= dims[0] or j >= dims[1] or k >= dims[2]:
                            continue
                        cell = (i * dims[1] + j) * dims[2] + k
                        for e in range(start[cell], start[cell + 1]):
                            t = items[e]
                            d2 = point_tri_dist2(q[s], P[tri[t, 0]], P[tri[t, 1]], P[tri[t, 2]])
                            if d2 < best:
                                best = d2
                                if best <= worst:
                                    done = True
                                    break
                        if done:
                            break
                    if done:
                        break
                if done:
                    break
            if done or (best < np.inf and np.sqrt(best) <= r * g):
                break
        if not done and best > worst:
            worst = best
    return np.sqrt(worst)


@njit(cache=True)
def sample_triangles(P, tri, step):
    """Points on every triangle no farther than `step` from one another (vertices included)."""
    T = tri.shape[0]
    total = 0
    ns = np.empty(T, np.int64)
    for t in range(T):
        a = P[tri[t, 0]]
        b = P[tri[t, 1]]
        c = P[tri[t, 2]]
        L = max(
            np.sqrt(((b - a) ** 2).sum()),
            np.sqrt(((c - a) ** 2).sum()),
            np.sqrt(((c - b) ** 2).sum()),
        )
        m = max(int(np.ceil(L / step)), 1)
        ns[t] = m
        total += (m + 1) * (m + 2) // 2
    out = np.empty((total, 3))
    owner = np.empty(total, np.int64)
    q = 0
    for t in range(T):
        a = P[tri[t, 0]]
        b = P[tri[t, 1]]
        c = P[tri[t, 2]]
        m = ns[t]
        for i in range(m + 1):
            for j in range(m + 1 - i):
                u = i / m
                v = j / m
                out[q] = a + u * (b - a) + v * (c - a)
                owner[q] = t
                q += 1
    return out, owner
