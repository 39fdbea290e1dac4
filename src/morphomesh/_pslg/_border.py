"""The image rectangle's ring of vertices and the assembly of the graph's vertices and segments."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ._candidates import _Dense


def _border_vertices(shape, ends: np.ndarray, spacing: float):
    """Points along the image rectangle: corners, chain ends, and fill points."""
    H, W = shape
    r0, r1, c0, c1 = -0.5, H - 0.5, -0.5, W - 0.5
    # parametrise the rectangle clockwise on screen from the top-left corner
    per = 2.0 * (W + H)

    def param(p):
        r, c = p[:, 0], p[:, 1]
        s = np.where(
            r == r0,
            c - c0,
            np.where(
                c == c1, W + (r - r0), np.where(r == r1, W + H + (c1 - c), 2 * W + H + (r1 - r))
            ),
        )
        return s

    corners = np.array([[r0, c0], [r0, c1], [r1, c1], [r1, c0]])
    fixed = np.concatenate([corners, ends]) if len(ends) else corners
    s = param(fixed)
    order = np.argsort(s, kind="stable")
    s_sorted = s[order]
    gaps = np.diff(np.r_[s_sorted, s_sorted[0] + per])
    n_fill = np.maximum(np.ceil(gaps / spacing - 1e-9).astype(np.int64) - 1, 0)
    rep = np.repeat(np.arange(len(s_sorted)), n_fill)
    k = np.arange(len(rep)) - np.repeat(np.cumsum(n_fill) - n_fill, n_fill) + 1
    s_fill = (s_sorted[rep] + gaps[rep] * k / (n_fill[rep] + 1)) % per

    def point(s):
        s = np.asarray(s)
        out = np.zeros((len(s), 2))
        top = s < W
        right = (s >= W) & (s < W + H)
        bottom = (s >= W + H) & (s < 2 * W + H)
        left = s >= 2 * W + H
        out[top] = np.c_[np.full(top.sum(), r0), c0 + s[top]]
        out[right] = np.c_[r0 + (s[right] - W), np.full(right.sum(), c1)]
        out[bottom] = np.c_[np.full(bottom.sum(), r1), c1 - (s[bottom] - W - H)]
        out[left] = np.c_[r1 - (s[left] - 2 * W - H), np.full(left.sum(), c0)]
        return out

    # snap fill points to multiples of 1/2 so all PSLG coordinates stay exact
    fill = np.round(point(s_fill) * 2.0) / 2.0
    if len(fill):
        s_snap = param(fill)
        clash = (
            np.isin(s_snap, s_sorted)
            | np.r_[False, np.diff(np.sort(s_snap)) == 0][
                np.argsort(np.argsort(s_snap, kind="stable"), kind="stable")
            ]
        )
        fill = fill[~clash]
    return fixed, fill, param, per


def _on_rectangle(p: np.ndarray, shape) -> np.ndarray:
    """(n,) the points lie on the image rectangle's sides."""
    H, W = shape
    return (p[:, 0] == -0.5) | (p[:, 0] == H - 0.5) | (p[:, 1] == -0.5) | (p[:, 1] == W - 0.5)


def _junction_mask(verts: np.ndarray, junctions, shape) -> np.ndarray:
    """(V,) the vertex is one of the graph's `junctions` (corners: exact multiples of 1/2)."""
    if not len(junctions):
        return np.zeros(len(verts), bool)
    key = np.rint(verts * 2).astype(np.int64)
    jk = np.rint(np.asarray(junctions) * 2).astype(np.int64)
    W2 = 2 * shape[1] + 4
    out = np.isin((key[:, 0] + 2) * W2 + key[:, 1] + 2, (jk[:, 0] + 2) * W2 + jk[:, 1] + 2)
    return out & np.isclose(verts * 2, np.rint(verts * 2)).all(1)


def _assemble(d: _Dense, kept, i, j, fixed, fill, param, per, shape):
    """Vertices and segments of the graph: chain vertices, then border vertices."""
    n = len(d.pos)
    vid = np.full(n, -1, np.int64)
    # closing point of a closed chain is the chain's first vertex
    is_close = np.zeros(n, bool)
    if n:
        lasts = d.offsets[1:] - 1
        is_close[lasts[d.closed]] = True
    own = kept[~is_close[kept]]
    open_last = d.offsets[1:][~d.closed] - 1 if n else np.zeros(0, np.int64)
    open_first = d.offsets[:-1][~d.closed] if n else np.zeros(0, np.int64)
    # the chains that end at one junction share its vertex
    is_end = np.zeros(n, bool)
    is_end[open_first] = True
    is_end[open_last] = True
    rep = np.arange(len(own))
    e_own = np.flatnonzero(is_end[own])
    if len(e_own):
        key = np.rint(d.pos[own[e_own]] * 4).astype(np.int64)
        _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
        rep[e_own] = e_own[first[inv.ravel()]]
    uniq, new_id = np.unique(rep, return_inverse=True)
    vid[own] = new_id.ravel()
    if n:
        lasts = d.offsets[1:] - 1
        firsts = d.offsets[:-1]
        vid[lasts[d.closed]] = vid[firsts[d.closed]]
    chain_pts = d.pos[own[uniq]]
    # open chain ends on the rectangle are border points (the others are inner junctions)
    H, W = shape
    ends = np.unique(np.concatenate([vid[open_first], vid[open_last]]))
    ends = ends[_on_rectangle(chain_pts[ends], shape)] if len(ends) else ends
    corners = fixed[:4]
    n_chain = len(chain_pts)
    verts = np.concatenate([chain_pts, corners, fill])
    corner_ids = n_chain + np.arange(4)
    fill_ids = n_chain + 4 + np.arange(len(fill))
    border_pts_ids = np.concatenate([ends, corner_ids, fill_ids])
    border_pts = verts[border_pts_ids]
    s = param(border_pts)
    order = np.lexsort((border_pts_ids, s))
    ring = border_pts_ids[order]
    # drop duplicate positions (a chain end at a corner of the image)
    s_sorted = s[order]
    dup = np.r_[False, np.diff(s_sorted) == 0]
    ring = ring[~dup]
    bsegs = np.stack([ring, np.roll(ring, -1)], 1)
    smid = param(0.5 * (verts[bsegs[:, 0]] + verts[bsegs[:, 1]]))
    # segment between last and first wraps: its midpoint parameter is on the left side
    bside = np.where(smid < W, 0, np.where(smid < W + H, 1, np.where(smid < 2 * W + H, 2, 3)))
    isegs = np.stack([vid[i], vid[j]], 1) if len(i) else np.zeros((0, 2), np.int64)
    segs = np.concatenate([isegs, bsegs]).astype(np.int64)
    kind = np.r_[np.zeros(len(isegs), np.int8), np.ones(len(bsegs), np.int8)]
    side = np.r_[np.full(len(isegs), -1, np.int8), bside.astype(np.int8)]
    return verts, segs, kind, side, vid
