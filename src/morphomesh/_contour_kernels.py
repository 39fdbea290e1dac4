"""Compiled twin (numba) of the pixel pairs of `_contour.crack_edges`; registered in
`_kernels`."""

from __future__ import annotations

import numpy as np


def crack_pairs(image):
    """The first pixel (i, j) of every pair of different values, direction by direction as
    `_contour._CRACK_TABLE` lists them (east: the pixel above is the higher; south: the pixel
    on the right; west: the pixel below; north: the pixel on the left), each in row-major order
    like ``np.nonzero``; and how many of each direction."""
    H, W = image.shape
    counts = np.zeros(4, np.int64)
    for i in range(H):
        for j in range(W):
            a = image[i, j]
            if i + 1 < H:
                b = image[i + 1, j]
                if a > b:
                    counts[0] += 1
                elif a < b:
                    counts[2] += 1
            if j + 1 < W:
                b = image[i, j + 1]
                if a < b:
                    counts[1] += 1
                elif a > b:
                    counts[3] += 1
    n = counts.sum()
    ii = np.empty(n, np.int64)
    jj = np.empty(n, np.int64)
    at = np.zeros(4, np.int64)
    at[1] = counts[0]
    at[2] = counts[0] + counts[1]
    at[3] = counts[0] + counts[1] + counts[2]
    for i in range(H):
        for j in range(W):
            a = image[i, j]
            if i + 1 < H:
                b = image[i + 1, j]
                d = 0 if a > b else (2 if a < b else -1)
                if d >= 0:
                    ii[at[d]] = i
                    jj[at[d]] = j
                    at[d] += 1
            if j + 1 < W:
                b = image[i, j + 1]
                d = 1 if a < b else (3 if a > b else -1)
                if d >= 0:
                    ii[at[d]] = i
                    jj[at[d]] = j
                    at[d] += 1
    return ii, jj, counts


def build(jit) -> dict:
    """This module's kernels, compiled by `jit`."""
    return {"crack_pairs": jit(crack_pairs)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    image = np.zeros((3, 3), np.int32)
    image[1:] = 1
    K["crack_pairs"](image)
    K["crack_pairs"](image.astype(np.int64))
    K["crack_pairs"](image.astype(bool))
