"""Compiled twin (numba) of `_geometry.sample_segments`; registered in `_kernels`."""

from __future__ import annotations

import numpy as np


def sample_segments(a, b, ns, out, owner):
    """`_geometry.sample_segments`: ns[s] points from a[s] to b[s], ends included."""
    q = 0
    for s in range(a.shape[0]):
        n = ns[s]
        den = max(n - 1, 1)
        dr = b[s, 0] - a[s, 0]
        dc = b[s, 1] - a[s, 1]
        for k in range(n):
            t = k / den
            out[q, 0] = a[s, 0] + t * dr
            out[q, 1] = a[s, 1] + t * dc
            owner[q] = s
            q += 1


def build(jit) -> dict:
    """This module's kernels, compiled by `jit`."""
    return {"sample_segments": jit(sample_segments)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    ns = np.array([2], np.int64)
    K["sample_segments"](pos[:1], pos[1:2], ns, np.zeros((2, 2)), np.zeros(2, np.int64))
