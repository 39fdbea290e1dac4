"""Compiled twins (numba) of the report's components (`_topology`); registered in `_kernels`.

- ``components``: connected components of a graph given by its edges, numbered as scipy
  numbers them (`_topology.triangle_components`);
- ``image_components``: the components of every label of an image under the saddle rule,
  numbered as the numpy code numbers them (`_topology.image_components`).
"""

from __future__ import annotations

import numpy as np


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
    """`_topology.image_components`: pixels joined by a shared edge within a label, and across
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
    """This module's kernels, compiled by `jit` (the helper they call first)."""
    global _find_jit
    _find_jit = jit(_find)
    return {"components": jit(components), "image_components": jit(image_components)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the report passes (compiles them)."""
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    z = np.zeros(1, np.int64)
    K["components"](2, z, z + 1, np.zeros(2, np.int32))
    K["image_components"](ras, np.zeros((2, 2), bool), np.zeros((2, 2), bool), True,
                          np.zeros((3, 3), np.int32))  # fmt: skip
