"""Compiled twin (numba) of the report's pixel sweep (`_pixels.sweep_pixel_ranks`); registered
in `_kernels`: ``sweep_rows``, the label and component along each pixel row between its
crossings of the interfaces."""

from __future__ import annotations

import numpy as np


def sweep_rows(r, c_first, ranks, comps, R, own, compo):
    """`_pixels.sweep_pixel_ranks`' rows: the crossings sorted by row then column, each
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


def build(jit) -> dict:
    """This module's kernel, compiled by `jit`."""
    return {"sweep_rows": jit(sweep_rows)}


def smoke(K: dict) -> None:
    """Call the kernel once on tiny inputs of the types the report passes (compiles it)."""
    z = np.zeros(1, np.int64)
    K["sweep_rows"](z, z, z, z, np.zeros((1, 2), np.int32), np.zeros((1, 2), bool),
                    np.zeros((1, 2), np.int32))  # fmt: skip
