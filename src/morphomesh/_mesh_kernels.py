"""Compiled twins (numba) of the mesh's edge table (`_mesh.edge_table`); registered in
`_kernels`: ``edge_order`` and ``edge_groups``, the triangles' edges sorted and grouped."""

from __future__ import annotations

import numpy as np


def edge_order(tri, n_points, order):
    """`_mesh.edge_table`'s ``argsort(lo * n + hi, kind='stable')`` of the triangles' edges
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
    """`_mesh.edge_table` from the sorted edges (`order`): per distinct edge its vertices,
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


def build(jit) -> dict:
    """This module's kernels, compiled by `jit`."""
    return {"edge_order": jit(edge_order), "edge_groups": jit(edge_groups)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the mesh passes (compiles them)."""
    tri1 = np.array([[0, 1, 2]], np.int64)
    o3 = np.zeros(3, np.int64)
    K["edge_order"](tri1, 4, o3)
    K["edge_groups"](tri1, o3, np.zeros((3, 2), np.int64), np.zeros((3, 2), np.int64), o3.copy(),
                     o3.copy())  # fmt: skip
