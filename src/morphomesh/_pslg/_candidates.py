"""Candidate vertices along the chains of the boundary graph, and what each step between
two of them must keep (article §2.5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._graph import DIRECTIONS, BoundaryGraph
from .._skeleton import RemarkablePoints
from ._sleeve import _MAX_SECTION


@dataclass
class _Dense:
    pos: np.ndarray  # (n, 2) candidate vertex positions, chains one after the other
    arc: np.ndarray  # (n,) geodesic (crack) length from the chain start
    warc: np.ndarray  # (n,) thin-weighted length from the chain start
    chk: np.ndarray  # (n, 3, 2) check points of the step m -> m+1: X centre, Xᶜ centre, crack
    offsets: np.ndarray  # (K + 1,) chain k holds points offsets[k]:offsets[k+1]
    closed: np.ndarray  # (K,)
    mandatory: np.ndarray  # (n,) bool
    remarkable: np.ndarray  # (n,) int8, -1 where none
    chain_of: np.ndarray  # (n,) chain index
    last: np.ndarray  # (n,) index of the chain's last point
    corner: np.ndarray  # (n, 2) the X / Xᶜ pixel of the step is a corner pixel (two edges)


def _dense_points(
    graph: BoundaryGraph,
    thin: np.ndarray | None,
    thin_factor: float,
    remarkable: RemarkablePoints | None,
    spacing: float | None = None,
    seams: tuple | None = None,
) -> _Dense:
    E = graph.n_edges
    K = graph.n_chains
    ce = np.arange(E, dtype=np.int64)
    clen = np.diff(graph.chain_offsets)
    cid = np.repeat(np.arange(K), clen)
    pos_in_chain = np.arange(E) - graph.chain_offsets[cid]

    rem_kind = np.full(E, -1, np.int8)
    if remarkable is not None and len(remarkable):
        rem_kind[remarkable.edge] = remarkable.kind
    # closed chains start at their first remarkable point
    shift = np.zeros(K, np.int64)
    is_rem = rem_kind[ce] >= 0
    closed = graph.chain_closed
    if is_rem.any():
        r_idx = np.flatnonzero(is_rem & closed[cid])
        if len(r_idx):
            rc = cid[r_idx]
            first = np.flatnonzero(np.r_[True, rc[1:] != rc[:-1]])
            shift[rc[first]] = pos_in_chain[r_idx[first]]
    rot = graph.chain_offsets[cid] + (pos_in_chain + shift[cid]) % np.maximum(clen[cid], 1)
    ce = ce[rot]

    start_sad = graph.saddle_start[ce]
    has_b = ~start_sad  # every edge gives its midpoint too (corners alone: 11 % more vertices)
    cnt = 1 + has_b.astype(np.int64)
    # dense layout: per chain, the points of its edges then one closing point
    per_chain = np.add.reduceat(cnt, graph.chain_offsets[:-1]) + 1 if K else np.zeros(0, int)
    offsets = np.r_[0, np.cumsum(per_chain)].astype(np.int64)
    n = int(offsets[-1])
    excl = np.cumsum(cnt) - cnt  # exclusive cumsum, global
    chain_excl = excl[graph.chain_offsets[:-1]] if K else np.zeros(0, int)
    a_idx = offsets[cid] + excl - chain_excl[cid]
    b_idx = a_idx + 1

    s = graph.start[ce]
    e = graph.end[ce]
    mid = 0.5 * (s + e)
    pos = np.zeros((n, 2))
    arc = np.zeros(n)
    edge_of = np.full(n, -1, np.int64)
    is_mid = np.zeros(n, bool)
    pos[a_idx] = np.where(start_sad[:, None], mid, s)
    arc[a_idx] = pos_in_chain + np.where(start_sad, 0.5, 0.0)
    edge_of[a_idx] = ce
    is_mid[a_idx] = start_sad
    bi = b_idx[has_b]
    pos[bi] = mid[has_b]
    arc[bi] = pos_in_chain[has_b] + 0.5
    edge_of[bi] = ce[has_b]
    is_mid[bi] = True
    # closing points
    last_idx = offsets[1:] - 1
    first_idx = offsets[:-1]
    last_edge = ce[graph.chain_offsets[1:] - 1] if K else np.zeros(0, int)
    pos[last_idx] = np.where(closed[:, None], pos[first_idx], graph.end[last_edge])
    arc[last_idx] = clen + np.where(closed, arc[first_idx], 0.0)

    # check points of each step m -> m+1
    chk = np.zeros((n, 3, 2))
    valid = edge_of >= 0
    ev = edge_of[valid]
    chk[valid, 0] = graph.left[ev]
    chk[valid, 1] = graph.right[ev]
    nxt = np.minimum(np.arange(n) + 1, n - 1)
    cut = valid & is_mid & np.where(valid, graph.saddle_end[np.maximum(edge_of, 0)], False)
    # a midpoint followed by the end corner of its own edge is not a cut
    chk[:, 2] = pos[nxt]
    chk[cut, 2] = graph.end[edge_of[cut]]
    chk[~valid] = pos[~valid, None, :]
    # corner pixels: the side of the pixel across either end corner of its edge is a boundary
    # too (another label or the image border), so the contour turns around the pixel there
    corner = np.zeros((n, 2), bool)
    if len(ev):
        Rp = np.pad(graph.ranks, 1, constant_values=-1)
        step = DIRECTIONS[graph.direction[ev]]
        for c, side in ((0, graph.left[ev]), (1, graph.right[ev])):
            own = Rp[side[:, 0] + 1, side[:, 1] + 1]
            ahead = Rp[side[:, 0] + 1 + step[:, 0], side[:, 1] + 1 + step[:, 1]]
            behind = Rp[side[:, 0] + 1 - step[:, 0], side[:, 1] + 1 - step[:, 1]]
            corner[valid, c] = (ahead != own) | (behind != own)

    chain_of = np.repeat(np.arange(K), per_chain)
    # thin-weighted arc length
    w = np.ones(n)
    if thin is not None and len(ev):
        lp, rp = graph.left[ev], graph.right[ev]
        is_thin = thin[lp[:, 0], lp[:, 1]] | thin[rp[:, 0], rp[:, 1]]
        w[np.flatnonzero(valid)[is_thin]] = thin_factor
    step = np.diff(arc, append=arc[-1] if n else 0.0) * w
    step[last_idx] = 0.0
    cum = np.cumsum(step) - step
    warc = cum - np.repeat(cum[first_idx], per_chain)

    mandatory = np.zeros(n, bool)
    mandatory[first_idx] = True
    mandatory[last_idx] = True
    rk = np.full(n, -1, np.int8)
    rk[a_idx] = rem_kind[ce]
    rk[is_mid] = -1
    mandatory |= rk >= 0
    # a short closed chain also keeps the point halfway round, so that it cannot collapse to a
    # chord; a chain longer than 3λ (thin-weighted) needs at least four segments anyway
    if closed.any():
        half = arc[first_idx] + 0.5 * clen
        cidx = np.flatnonzero(closed)
        # first point of the chain with arc >= half
        key = chain_of.astype(np.float64) * (4.0 * (clen.max() + 2)) + arc
        targets = cidx.astype(np.float64) * (4.0 * (clen.max() + 2)) + half[cidx]
        hp = np.searchsorted(key, targets)
        hp = np.clip(hp, first_idx[cidx] + 1, last_idx[cidx] - 1)
        ok = last_idx[cidx] - first_idx[cidx] >= 2
        if spacing is not None:
            ok &= warc[last_idx[cidx]] <= 3.0 * spacing
        mandatory[hp[ok]] = True
    if seams is not None and n:
        # a periodic tile's sides inside a wrapped image: a chain meets or leaves a side line
        # only at a kept vertex, so no segment crosses a side and the two copies of each side
        # get the same crossing points (runs along a side keep their two ends)
        rows, cols = (np.asarray(v, np.float64) for v in seams)
        on = np.isin(pos[:, 0], rows) | np.isin(pos[:, 1], cols)
        prev_on = np.r_[False, on[:-1]]
        next_on = np.r_[on[1:], False]
        mandatory |= on & ~(prev_on & next_on)
    # long sections between mandatory points are cut, so the path search takes a bounded
    # number of steps (one more vertex per 128 px of contour at most)
    mi = np.flatnonzero(mandatory)
    gap = np.diff(mi)
    long_ = np.flatnonzero(gap > _MAX_SECTION)
    if len(long_):
        cuts = (gap[long_] - 1) // _MAX_SECTION
        base = np.repeat(mi[long_], cuts)
        step = np.arange(cuts.sum()) - np.repeat(np.cumsum(cuts) - cuts, cuts) + 1
        mandatory[base + step * _MAX_SECTION] = True
    return _Dense(
        pos=pos,
        arc=arc,
        warc=warc,
        chk=chk,
        offsets=offsets,
        closed=closed.copy(),
        mandatory=mandatory,
        remarkable=rk,
        chain_of=chain_of,
        last=np.repeat(last_idx, per_chain),
        corner=corner,
    )
