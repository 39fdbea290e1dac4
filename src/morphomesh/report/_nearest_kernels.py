"""Compiled twins (numba) of the report's exact distances (`_nearest`); registered in `_kernels`.

- ``near_segments``, ``near_crack``: the exact distances to the mesh's phase boundary and to the
  inter-pixel boundary (`_nearest.NearSegments`, `_nearest.NearCrack`);
- ``near_pair_segments``: the same per pair of labels (`_nearest.PairSegments`);
- ``near_lists``, ``group_cells``: the (pixel, segment) pairs of `_nearest.NearSegments`'
  per-pixel lists, and the lists grouped by pixel (a counting sort);
- ``near_two_centres``: `_centres_kernels.near_pair_centres` for the two labels of an
  interface at once (`_nearest.two_centres`).
"""

from __future__ import annotations

import math

import numpy as np

from .._centres_kernels import _touches


def near_segments(q, a, b, starts, seg, cells, out):
    """`_nearest.NearSegments` before its fallback: the nearest segment listed in q's pixel."""
    _near_pair_segments_jit(q, q[:0, 0].astype(np.int64), a, b, seg[:0], starts, seg, cells,
                               out)  # fmt: skip


def near_pair_segments(q, qpair, a, b, spair, starts, seg, cells, out):
    """`near_segments` for the segments of the query's own pair only (`_nearest.PairSegments`);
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
    """`_nearest.NearCrack` before its fallback: the 12 unit crack edges around each point."""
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
    """`_nearest.NearSegments`' (cell, segment) pairs: for each segment, the pixel centres of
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
    """`_nearest.NearSegments`' lists from its (cell key, segment) pairs: the stable sort by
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


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first)."""
    global _near_pair_segments_jit, _touches_jit
    _near_pair_segments_jit = jit(near_pair_segments)
    _touches_jit = jit(_touches)
    return {
        "near_segments": jit(near_segments),
        "near_pair_segments": _near_pair_segments_jit,
        "near_crack": jit(near_crack),
        "near_lists": jit(near_lists),
        "group_cells": jit(group_cells),
        "near_two_centres": jit(near_two_centres),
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
    K["group_cells"](z, z, 2, np.zeros(2, np.int32), z, np.zeros(3, np.int64), z.copy())
    lo2 = np.zeros((1, 2), np.int64)
    K["near_lists"](pos[:1], pos[1:2], lo2, one, one, 4, 1.7, np.zeros(1, np.int64), z)
