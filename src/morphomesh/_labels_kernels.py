"""Compiled twin (numba) of the lookup-table branch of `_labels.label_order`; registered in
`_kernels`."""

from __future__ import annotations

import numpy as np


def value_range(lab):
    """The smallest and the largest value of `lab`."""
    flat = lab.ravel()
    lo = flat[0]
    hi = flat[0]
    for x in flat:
        if x < lo:
            lo = x
        elif x > hi:
            hi = x
    return lo, hi


def ranks_by_table(lab, lo, hi, ranks):
    """Fill ``ranks`` (int32, the shape of `lab`) with the rank of each value among the values
    present (a lookup table over lo..hi, as `label_order`), and return those values."""
    present = np.zeros(hi - lo + 1, np.bool_)
    flat = lab.ravel()
    for x in flat:
        present[x - lo] = True
    lut = np.zeros(hi - lo + 1, np.int32)
    n = 0
    for v in range(hi - lo + 1):
        if present[v]:
            lut[v] = n
            n += 1
    values = np.empty(n, np.int64)
    for v in range(hi - lo + 1):
        if present[v]:
            values[lut[v]] = v + lo
    out = ranks.ravel()
    for e in range(flat.shape[0]):
        out[e] = lut[flat[e] - lo]
    return values


def build(jit) -> dict:
    """This module's kernels, compiled by `jit`."""
    return {"value_range": jit(value_range), "ranks_by_table": jit(ranks_by_table)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    lab = np.array([[3, 1], [1, 7]], np.int64)
    lo, hi = K["value_range"](lab)
    K["ranks_by_table"](lab, lo, hi, np.zeros((2, 2), np.int32))
