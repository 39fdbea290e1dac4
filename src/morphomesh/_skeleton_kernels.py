"""Compiled helpers (numba) of `_skeleton`: the bounding boxes of every label's region in one
pass (`_each_label_skeletons`) and the end points of a skeleton (`_end_points`); registered in
`_kernels`."""

from __future__ import annotations

import numpy as np


def region_boxes(ranks, near, n_labels, box):
    """Fill ``box`` (L, 4) with the rows and columns (first, last) of each label's pixels in
    `near` (first > last for a label with none)."""
    H, W = ranks.shape
    for k in range(n_labels):
        box[k, 0] = H
        box[k, 1] = -1
        box[k, 2] = W
        box[k, 3] = -1
    for r in range(H):
        for c in range(W):
            if near[r, c]:
                k = ranks[r, c]
                box[k, 0] = min(box[k, 0], r)
                box[k, 1] = max(box[k, 1], r)
                box[k, 2] = min(box[k, 2], c)
                box[k, 3] = max(box[k, 3], c)


def end_points(s, labels, use_labels, out):
    """Fill ``out`` like `_skeleton._end_points`: the pixels of `s` with at most one of their
    eight neighbours in `s` (of their own label, with `use_labels`)."""
    H, W = s.shape
    for r in range(H):
        for c in range(W):
            if not s[r, c]:
                continue
            count = 0
            for dr in range(-1, 2):
                for dc in range(-1, 2):
                    if dr == 0 and dc == 0:
                        continue
                    rr = r + dr
                    cc = c + dc
                    if rr < 0 or rr >= H or cc < 0 or cc >= W or not s[rr, cc]:
                        continue
                    if use_labels and labels[rr, cc] != labels[r, c]:
                        continue
                    count += 1
            out[r, c] = count <= 1


def build(jit) -> dict:
    """This module's kernels, compiled by `jit`."""
    return {"region_boxes": jit(region_boxes), "end_points": jit(end_points)}


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    ranks = np.zeros((2, 2), np.int32)
    ranks[1:] = 1
    near = np.ones((2, 2), bool)
    box = np.zeros((2, 4), np.int64)
    K["region_boxes"](ranks, near, 2, box)
    K["end_points"](near, ranks, True, np.zeros((2, 2), bool))
    K["end_points"](near, ranks.astype(np.int64), False, np.zeros((2, 2), bool))
