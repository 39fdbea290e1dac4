"""Compiled twins (numba) of the fidelity report's loops; registered in `_kernels`.

- ``near_segments``, ``near_crack``: the exact distances to the mesh's phase boundary and to the
  inter-pixel boundary (`metrics._NearSegments`, `metrics._NearCrack`);
- ``near_pair_segments``: the same per pair of labels (`metrics._PairSegments`);
- ``near_lists``, ``group_cells``: the (pixel, segment) pairs of `metrics._NearSegments`'
  per-pixel lists, and the lists grouped by pixel (a counting sort);
- ``sweep_rows``: the label and component along each pixel row between its crossings of the
  interfaces (`metrics._sweep_pixel_ranks`);
- ``quality``, ``edge_order``, ``edge_groups``: the report's smallest angle, radius ratio and
  area of every triangle, and the triangles' edges sorted and grouped (`metrics._quality`,
  `metrics.edge_table`);
- ``near_two_centres``: `_centres_kernels.near_pair_centres` for the two labels of an
  interface at once (`metrics._BinaryInterface`);
- ``components``: connected components of a graph given by its edges, numbered as scipy
  numbers them (`metrics._triangle_components`);
- ``image_components``: the components of every label of an image under the saddle rule,
  numbered as the numpy code numbers them (`metrics._image_components`).
"""

from __future__ import annotations

import math

import numpy as np

from ._centres_kernels import _touches


def near_segments(q, a, b, starts, seg, cells, out):
    """`metrics._NearSegments` before its fallback: the nearest segment listed in q's pixel."""
    _near_pair_segments_jit(q, q[:0, 0].astype(np.int64), a, b, seg[:0], starts, seg, cells,
                               out)  # fmt: skip


def near_pair_segments(q, qpair, a, b, spair, starts, seg, cells, out):
    """`near_segments` for the segments of the query's own pair only (`metrics._PairSegments`);
    with no pairs given (empty `qpair`), every listed segment counts."""
    paired = qpair.shape[0] > 0
    for i in range(q.shape[0]):  # the smallest square, one root: the same as the smallest root
        cell = cells[i]
        best = math.inf
        for p in range(starts[cell], starts[cell + 1]):
            s = seg[p]
            if paired and spair[s] != qpair[i]:
                continue
            abr = b[s, 0] - a[s, 0]
            abc = b[s, 1] - a[s, 1]
            qr = q[i, 0] - a[s, 0]
            qc = q[i, 1] - a[s, 1]
            ll = abr * abr + abc * abc
            t = (qr * abr + qc * abc) / (ll if ll > 0 else 1.0)
            t = min(max(t, 0.0), 1.0)
            dr = qr - t * abr
            dc = qc - t * abc
            best = min(best, dr * dr + dc * dc)
        out[i] = math.sqrt(best)


_near_pair_segments_jit = near_pair_segments  # replaced by its compiled version in `build`


def near_crack(q, h, v, out):
    """`metrics._NearCrack` before its fallback: the 12 unit crack edges around each point."""
    H1, W = h.shape
    H, W1 = v.shape
    for k in range(q.shape[0]):
        y = q[k, 0]
        x = q[k, 1]
        fy = int(math.floor(y - 0.5))
        fx = int(math.floor(x - 0.5))
        ry = int(math.floor(y + 0.5))
        rx = int(math.floor(x + 0.5))
        best = math.inf
        for vertical in range(2):  # horizontal crack edges (rows i | i + 1), then vertical
            across, along = (x, y) if vertical else (y, x)
            f, r = (fx, ry) if vertical else (fy, rx)
            for di in range(2):
                i = f + di  # the crack line across, at i + 1/2
                for dj in range(-1, 2):
                    j = r + dj  # the pixel along
                    if vertical:
                        ok = 0 <= j < H and 0 <= i < W1 and v[j, i]
                    else:
                        ok = 0 <= i < H1 and 0 <= j < W and h[i, j]
                    if ok:
                        d_across = across - (i + 0.5)
                        d_along = max(abs(along - j) - 0.5, 0.0)
                        best = min(best, d_across * d_across + d_along * d_along)
        out[k] = math.sqrt(best)  # the smallest square's root: the smallest root


def near_lists(a, b, lo, nr, nc, gw, reach, keys, segs):
    """`metrics._NearSegments`' (cell, segment) pairs: for each segment, the pixel centres of
    its box (`lo`, `nr` rows by `nc` columns, row by row) within `reach` of it, as cell keys
    ``(r + 1) * gw + c + 1``, segment after segment, in `keys` and `segs` (only counted when
    `keys` is empty); returns how many."""
    n = 0
    fill = keys.shape[0] > 0
    for s in range(a.shape[0]):
        abr = b[s, 0] - a[s, 0]
        abc = b[s, 1] - a[s, 1]
        ll = abr * abr + abc * abc
        den = ll if ll > 0 else 1.0
        for k in range(nr[s] * nc[s]):
            r = lo[s, 0] + k // nc[s]
            c = lo[s, 1] + k % nc[s]
            qr = float(r) - a[s, 0]
            qc = float(c) - a[s, 1]
            t = (qr * abr + qc * abc) / den
            t = min(max(t, 0.0), 1.0)
            dr = qr - t * abr
            dc = qc - t * abc
            if math.sqrt(dr * dr + dc * dc) <= reach:
                if fill:
                    keys[n] = (r + 1) * gw + (c + 1)
                    segs[n] = s
                n += 1
    return n


def group_cells(keys, segs, n_cells, slot, cells, starts, seg_out):
    """`metrics._NearSegments`' lists from its (cell key, segment) pairs: the stable sort by
    key, as a counting sort. Fills `slot` (n_cells,) with each cell's place among the listed
    ones (their number where a cell is not listed), `cells` with the listed cells in order,
    `starts` with where each one's segments begin (then the total, twice) and `seg_out` with
    the segments, pair order kept within a cell. Returns the number of listed cells."""
    for c in range(n_cells):
        slot[c] = 0
    for i in range(keys.shape[0]):
        slot[keys[i]] += 1
    n_listed = 0
    for c in range(n_cells):
        if slot[c] > 0:
            n_listed += 1
    j = 0
    pos = 0
    for c in range(n_cells):
        cnt = slot[c]
        if cnt > 0:
            cells[j] = c
            starts[j] = pos
            pos += cnt
            slot[c] = j
            j += 1
        else:
            slot[c] = n_listed
    starts[n_listed] = pos
    starts[n_listed + 1] = pos
    fill = starts[:n_listed].copy()
    for i in range(keys.shape[0]):
        k = slot[keys[i]]
        seg_out[fill[k]] = segs[i]
        fill[k] += 1
    return n_listed


_touches_jit = _touches  # replaced by its compiled version in `build`


def near_two_centres(pts, ranks, a, b, out_a, out_b):
    """`_centres_kernels.near_pair_centres` for own = a, other = b (`out_a`) and own = b, other = a
    (`out_b`), the four pixels around each point looked up once for both."""
    H, W = ranks.shape
    for i in range(pts.shape[0]):
        f0 = int(math.floor(pts[i, 0]))
        f1 = int(math.floor(pts[i, 1]))
        best_a = 1.0
        best_b = 1.0
        for dd in range(4):
            r = f0 + dd // 2
            c = f1 + dd % 2
            if r < 0 or r >= H or c < 0 or c >= W:
                continue
            own = ranks[r, c]
            if own != a and own != b:
                continue
            o = b if own == a else a
            if _touches_jit(ranks, r, c, o):
                er = pts[i, 0] - r
                ec = pts[i, 1] - c
                if own == a:
                    best_a = min(best_a, er * er + ec * ec)
                else:
                    best_b = min(best_b, er * er + ec * ec)
        out_a[i] = math.sqrt(best_a)
        out_b[i] = math.sqrt(best_b)


def sweep_rows(r, c_first, ranks, comps, R, own, compo):
    """`metrics._sweep_pixel_ranks`' rows: the crossings sorted by row then column, each
    setting the rank and component from its column `c_first` on (0 before a row's first);
    `own` says where that rank is the image's (`R`), `compo` holds the component there (-1
    elsewhere)."""
    H, W = R.shape
    n = r.shape[0]
    k = 0
    for row in range(H):
        cur_r = 0
        cur_c = 0
        col = 0
        while True:
            stop = W
            if k < n and r[k] == row:
                stop = min(max(c_first[k], col), W)
            for j in range(col, stop):
                o = cur_r == R[row, j]
                own[row, j] = o
                compo[row, j] = cur_c if o else -1
            col = stop
            if k < n and r[k] == row:
                cur_r = ranks[k]
                cur_c = comps[k]
                k += 1
            else:
                break


def quality(pts, tri, k_min, sin_cos, rr, area):
    """`metrics._quality` per triangle: the vertex opposite the shortest edge (`k_min`), the
    |cross| and dot products of the two edges there (the smallest angle is their atan2, left
    to numpy, whose atan2 is not libm's to the last bit), the radius ratio and the signed
    area."""
    for t in range(tri.shape[0]):
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        # edges opposite vertices 0, 1, 2 and their squared lengths
        e00 = pts[c, 0] - pts[b, 0]
        e01 = pts[c, 1] - pts[b, 1]
        e10 = pts[a, 0] - pts[c, 0]
        e11 = pts[a, 1] - pts[c, 1]
        e20 = pts[b, 0] - pts[a, 0]
        e21 = pts[b, 1] - pts[a, 1]
        l0 = e00 * e00 + e01 * e01
        l1 = e10 * e10 + e11 * e11
        l2 = e20 * e20 + e21 * e21
        k = 0
        if l1 < l0:
            k = 1
        if l2 < (l1 if k == 1 else l0):
            k = 2
        k_min[t] = k
        v = tri[t, k]
        p = tri[t, (k + 1) % 3]
        q = tri[t, (k + 2) % 3]
        u0 = pts[p, 0] - pts[v, 0]
        u1 = pts[p, 1] - pts[v, 1]
        w0 = pts[q, 0] - pts[v, 0]
        w1 = pts[q, 1] - pts[v, 1]
        sin_cos[t, 0] = abs(u0 * w1 - u1 * w0)
        sin_cos[t, 1] = u0 * w0 + u1 * w1
        s0 = pts[b, 0] - pts[a, 0]
        s1 = pts[b, 1] - pts[a, 1]
        d0 = pts[c, 0] - pts[a, 0]
        d1 = pts[c, 1] - pts[a, 1]
        ar = 0.5 * (s0 * d1 - s1 * d0)
        area[t] = ar
        la = math.sqrt(l0)
        lb = math.sqrt(l1)
        lc = math.sqrt(l2)
        half = 0.5 * (la + lb + lc)
        r_in = abs(ar) / max(half, 1e-300)
        r_out = la * lb * lc / max(4 * abs(ar), 1e-300)
        rr[t] = 2 * r_in / max(r_out, 1e-300)


def edge_order(tri, n_points, order):
    """`metrics.edge_table`'s ``argsort(lo * n + hi, kind='stable')`` of the triangles' edges
    (edge 3t + e from corner e to e + 1): a counting sort by the lower vertex, then each
    vertex's few edges by the higher one, ties kept in edge order."""
    m = tri.shape[0] * 3
    starts = np.zeros(n_points + 1, np.int64)
    for i in range(m):
        a = tri[i // 3, i % 3]
        b = tri[i // 3, (i % 3 + 1) % 3]
        starts[min(a, b) + 1] += 1
    for v in range(n_points):
        starts[v + 1] += starts[v]
    fill = starts[:-1].copy()
    his = np.empty(m, np.int64)
    for i in range(m):
        a = tri[i // 3, i % 3]
        b = tri[i // 3, (i % 3 + 1) % 3]
        lo = min(a, b)
        order[fill[lo]] = i
        his[fill[lo]] = max(a, b)
        fill[lo] += 1
    for v in range(n_points):  # insertion sort by the higher vertex, stable
        for j in range(starts[v] + 1, starts[v + 1]):
            h, o = his[j], order[j]
            k = j - 1
            while k >= starts[v] and his[k] > h:
                his[k + 1] = his[k]
                order[k + 1] = order[k]
                k -= 1
            his[k + 1] = h
            order[k + 1] = o


def edge_groups(tri, order, edges, etri, count, forward):
    """`metrics.edge_table` from the sorted edges (`order`): per distinct edge its vertices,
    the first and the last triangle along it, how many triangles and how many run from the
    lower vertex to the higher. Returns the number of distinct edges."""
    f = -1
    plo = -1
    phi = -1
    for i in range(order.shape[0]):
        e = order[i]
        t = e // 3
        a = tri[t, e % 3]
        b = tri[t, (e % 3 + 1) % 3]
        lo = min(a, b)
        hi = max(a, b)
        fw = 1 if a < b else 0
        if lo != plo or hi != phi:
            f += 1
            edges[f, 0] = lo
            edges[f, 1] = hi
            etri[f, 0] = t
            etri[f, 1] = -1
            count[f] = 1
            forward[f] = fw
            plo = lo
            phi = hi
        else:
            etri[f, 1] = t
            count[f] += 1
            forward[f] += fw
    return f + 1


def components(n, u, v, out):
    """Components of the graph on nodes 0..n-1 with edges u[k] - v[k] (union-find), numbered
    in the order of their smallest node, as `scipy.sparse.csgraph.connected_components`
    numbers them; fills `out` (n,) and returns how many."""
    parent = np.arange(n)
    for k in range(u.shape[0]):
        a = u[k]
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        b = v[k]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:
            if a < b:
                parent[b] = a
            else:
                parent[a] = b
    count = 0
    for i in range(n):  # roots are the smallest nodes: a root comes before its component
        r = i
        while parent[r] != r:
            r = parent[r]
        if r == i:
            out[i] = count
            count += 1
        else:
            out[i] = out[r]
    return count


def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


_find_jit = _find  # replaced by its compiled version in `build`


def image_components(R, main, anti, binary, comp):
    """`metrics._image_components`: pixels joined by a shared edge within a label, and across
    the corners the saddle rule joins (`main`: (i, j)-(i + 1, j + 1), `anti`: (i, j + 1)-
    (i + 1, j)), by union-find in raster order (a root is its set's first pixel). Numbered by
    the first pixel of each component in raster order (with `binary`, the label 1's
    components first, then the label 0's), as the numpy code's labellings and merge number
    them. Fills `comp` (int32) and returns the count."""
    find = _find_jit
    H, W = R.shape
    parent = np.empty(H * W, np.int64)
    for i in range(H):
        for j in range(W):
            p = i * W + j
            v = R[i, j]
            r = p
            for c in range(4):  # the earlier neighbours this pixel joins
                if c == 0:
                    q = p - 1 if j > 0 and R[i, j - 1] == v else -1
                elif c == 1:
                    q = p - W if i > 0 and R[i - 1, j] == v else -1
                elif c == 2:
                    q = p - W - 1 if i > 0 and j > 0 and main[i - 1, j - 1] else -1
                else:
                    q = p - W + 1 if i > 0 and j < W - 1 and anti[i - 1, j] else -1
                if q < 0:
                    continue
                b = find(parent, q)
                if r == p:
                    r = b
                elif b != r:
                    if b < r:
                        parent[r] = b
                        r = b
                    else:
                        parent[b] = r
            parent[p] = r
    for p in range(H * W):  # parents come earlier: one forward pass flattens every chain
        parent[p] = parent[parent[p]]
    label = np.full(H * W, -1, np.int64)
    n = 0
    for phase in range(2 if binary else 1):
        first = 1 - phase if binary else -1
        for i in range(H):
            for j in range(W):
                if first >= 0 and R[i, j] != first:
                    continue
                r = parent[i * W + j]
                if label[r] < 0:
                    label[r] = n
                    n += 1
                comp[i, j] = label[r]
    return n


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first)."""
    global _near_pair_segments_jit, _touches_jit, _find_jit
    _near_pair_segments_jit = jit(near_pair_segments)
    _touches_jit = jit(_touches)
    _find_jit = jit(_find)
    return {
        "near_segments": jit(near_segments),
        "near_pair_segments": _near_pair_segments_jit,
        "near_crack": jit(near_crack),
        "near_lists": jit(near_lists),
        "group_cells": jit(group_cells),
        "near_two_centres": jit(near_two_centres),
        "sweep_rows": jit(sweep_rows),
        "quality": jit(quality),
        "edge_order": jit(edge_order),
        "edge_groups": jit(edge_groups),
        "components": jit(components),
        "image_components": jit(image_components),
    }


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the report passes (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    one = np.ones(1, np.int64)
    z = np.zeros(1, np.int64)
    d = np.zeros(1)
    K["near_segments"](pos[:1], pos[:1], pos[1:2], np.zeros(2, np.int64), np.zeros(0, np.int64),
                       np.zeros(1, np.int64), d)  # fmt: skip
    K["near_crack"](pos[:1], np.ones((2, 3), bool), np.ones((3, 2), bool), d)
    K["near_pair_segments"](pos[:1], z, pos[:1], pos[1:2], z, np.zeros(2, np.int64),
                            np.zeros(0, np.int64), z, d)  # fmt: skip
    K["near_two_centres"](pos[:1], ras, 0, 1, d, d.copy())
    K["components"](2, z, z + 1, np.zeros(2, np.int32))
    K["sweep_rows"](z, z, z, z, np.zeros((1, 2), np.int32), np.zeros((1, 2), bool),
                    np.zeros((1, 2), np.int32))  # fmt: skip
    pts = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    tri1 = np.array([[0, 1, 2]], np.int64)
    K["quality"](pts, tri1, np.zeros(1, np.int64), np.zeros((1, 2)), np.zeros(1), np.zeros(1))
    o3 = np.zeros(3, np.int64)
    K["edge_order"](tri1, 4, o3)
    K["edge_groups"](tri1, o3, np.zeros((3, 2), np.int64), np.zeros((3, 2), np.int64), o3.copy(),
                     o3.copy())  # fmt: skip
    K["group_cells"](z, z, 2, np.zeros(2, np.int32), z, np.zeros(3, np.int64), z.copy())
    K["image_components"](ras, np.zeros((2, 2), bool), np.zeros((2, 2), bool), True,
                          np.zeros((3, 3), np.int32))  # fmt: skip
    lo2 = np.zeros((1, 2), np.int64)
    K["near_lists"](pos[:1], pos[1:2], lo2, one, one, 4, 1.7, np.zeros(1, np.int64), z)
