"""Candidate vertices along the chains of the boundary graph, and what each step between
two of them must keep (article §2.5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._contour import DIRECTIONS
from .._graph import BoundaryGraph
from .._kernels import kernels
from .._skeleton import RemarkablePoints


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


#: Candidates between mandatory points at most (bounds the path search's steps: long sections
#: are cut, one more vertex per 128 px of contour at most).
_MAX_SECTION = 256


def _dense_points(
    graph: BoundaryGraph,
    thin: np.ndarray | None,
    thin_factor: float,
    remarkable: RemarkablePoints | None,
    spacing: float | None = None,
    seams: tuple | None = None,
) -> _Dense:
    """The candidate vertices of every chain, with what each step between two of them must keep
    (see `_Dense`): the chains walked from their first remarkable point, their corners and edge
    midpoints laid out, the check points and corner pixels of each step, the thin-weighted arc
    length, and the points every path must keep."""
    ce, rem_kind = _walk_order(graph, remarkable)
    lay = _layout(graph, ce)
    K = kernels(len(lay.pos))
    if K is not None:  # the three in one pass
        chk, corner, weight = _dense_fields(K, graph, lay, thin, thin_factor)
        warc = _thin_arc(graph, lay, thin, thin_factor, weight)
    else:
        chk = _check_points(graph, lay)
        corner = _corner_pixels(graph, lay)
        warc = _thin_arc(graph, lay, thin, thin_factor)
    mandatory, rk = _mandatory(graph, lay, rem_kind[ce], warc, spacing, seams)
    return _Dense(
        pos=lay.pos,
        arc=lay.arc,
        warc=warc,
        chk=chk,
        offsets=lay.offsets,
        closed=graph.chain_closed.copy(),
        mandatory=mandatory,
        remarkable=rk,
        chain_of=lay.chain_of,
        last=np.repeat(lay.last_idx, lay.per_chain),
        corner=corner,
    )


def _walk_order(graph: BoundaryGraph, remarkable: RemarkablePoints | None):
    """The graph's edges in walking order, a closed chain from its first remarkable point, and
    the kind of remarkable point at each edge (-1 where none)."""
    E = graph.n_edges
    K = graph.n_chains
    ce = np.arange(E, dtype=np.int64)
    clen, cid, pos_in_chain = _chain_index(graph)
    rem_kind = np.full(E, -1, np.int8)
    if remarkable is not None and len(remarkable):
        rem_kind[remarkable.edge] = remarkable.kind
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
    return ce[rot], rem_kind


def _chain_index(graph: BoundaryGraph):
    """Edges per chain, and each edge's chain and place in it."""
    clen = np.diff(graph.chain_offsets)
    cid = np.repeat(np.arange(graph.n_chains), clen)
    return clen, cid, np.arange(graph.n_edges) - graph.chain_offsets[cid]


@dataclass
class _Layout:
    """Where each edge's candidates go in the dense layout: per chain, the points of its edges
    (the start corner, or the midpoint at a saddle, then the midpoint) and one closing point."""

    clen: np.ndarray  # (K,) edges per chain
    a_idx: np.ndarray  # (E,) the first candidate of each edge
    offsets: np.ndarray  # (K + 1,)
    per_chain: np.ndarray  # (K,)
    first_idx: np.ndarray  # (K,)
    last_idx: np.ndarray  # (K,) the closing points
    chain_of: np.ndarray  # (n,)
    pos: np.ndarray  # (n, 2)
    arc: np.ndarray  # (n,)
    edge_of: np.ndarray  # (n,) the edge of each candidate, -1 for closing points
    is_mid: np.ndarray  # (n,)


def _layout(graph: BoundaryGraph, ce: np.ndarray) -> _Layout:
    """The candidates' positions and geodesic lengths along their chains (see `_Layout`)."""
    K = graph.n_chains
    clen, cid, pos_in_chain = _chain_index(graph)
    start_sad = graph.saddle_start[ce]
    has_b = ~start_sad  # every edge gives its midpoint too (corners alone: 11 % more vertices)
    cnt = 1 + has_b.astype(np.int64)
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
    closed = graph.chain_closed
    pos[last_idx] = np.where(closed[:, None], pos[first_idx], graph.end[last_edge])
    arc[last_idx] = clen + np.where(closed, arc[first_idx], 0.0)
    return _Layout(
        clen=clen, a_idx=a_idx, offsets=offsets, per_chain=per_chain, first_idx=first_idx,
        last_idx=last_idx, chain_of=np.repeat(np.arange(K), per_chain), pos=pos, arc=arc,
        edge_of=edge_of, is_mid=is_mid,
    )  # fmt: skip


def _check_points(graph: BoundaryGraph, lay: _Layout) -> np.ndarray:
    """(n, 3, 2) the check points of each step m -> m + 1: its X (left) pixel centre, its Xᶜ
    (right) pixel centre, and the crack point it must stay near (the next candidate, or the
    end corner where a saddle cuts the label)."""
    n = len(lay.pos)
    chk = np.zeros((n, 3, 2))
    valid = lay.edge_of >= 0
    ev = lay.edge_of[valid]
    chk[valid, 0] = graph.left[ev]
    chk[valid, 1] = graph.right[ev]
    nxt = np.minimum(np.arange(n) + 1, n - 1)
    cut = valid & lay.is_mid & np.where(valid, graph.saddle_end[np.maximum(lay.edge_of, 0)], False)
    # a midpoint followed by the end corner of its own edge is not a cut
    chk[:, 2] = lay.pos[nxt]
    chk[cut, 2] = graph.end[lay.edge_of[cut]]
    chk[~valid] = lay.pos[~valid, None, :]
    return chk


def _corner_pixels(graph: BoundaryGraph, lay: _Layout) -> np.ndarray:
    """(n, 2) the X / Xᶜ pixel of each step is a corner pixel: the side of the pixel across
    either end corner of its edge is a boundary too (another label or the image border), so the
    contour turns around the pixel there."""
    corner = np.zeros((len(lay.pos), 2), bool)
    valid = lay.edge_of >= 0
    ev = lay.edge_of[valid]
    if len(ev):
        Rp = np.pad(graph.ranks, 1, constant_values=-1)
        step = DIRECTIONS[graph.direction[ev]]
        for c, side in ((0, graph.left[ev]), (1, graph.right[ev])):
            own = Rp[side[:, 0] + 1, side[:, 1] + 1]
            ahead = Rp[side[:, 0] + 1 + step[:, 0], side[:, 1] + 1 + step[:, 1]]
            behind = Rp[side[:, 0] + 1 - step[:, 0], side[:, 1] + 1 - step[:, 1]]
            corner[valid, c] = (ahead != own) | (behind != own)
    return corner


def _dense_fields(K, graph: BoundaryGraph, lay: _Layout, thin, thin_factor: float):
    """`_check_points`, `_corner_pixels` and the step weights of `_thin_arc`, by the compiled
    kernel ``dense_fields``."""
    n = len(lay.pos)
    chk = np.empty((n, 3, 2))
    corner = np.zeros((n, 2), bool)
    weight = np.ones(n)
    use = thin is not None
    th = np.ascontiguousarray(thin, dtype=bool) if use else np.zeros((1, 1), bool)
    c = np.ascontiguousarray
    K["dense_fields"](lay.pos, lay.edge_of, lay.is_mid, c(graph.left, np.int64),
                      c(graph.right, np.int64), c(graph.end, np.float64), c(graph.saddle_end, bool),
                      c(graph.direction, np.int8), DIRECTIONS, c(graph.ranks, np.int32), th, use,
                      float(thin_factor), chk, corner, weight)  # fmt: skip
    return chk, corner, weight


def _thin_arc(graph: BoundaryGraph, lay: _Layout, thin, thin_factor: float,
              w: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """(n,) the thin-weighted length from each chain's start: a step counts `thin_factor`
    times if the pixel on either side of it is thin (`w`, the weight of each step, if the
    caller has it)."""
    n = len(lay.pos)
    if w is None:
        w = np.ones(n)
        valid = lay.edge_of >= 0
        ev = lay.edge_of[valid]
        if thin is not None and len(ev):
            lp, rp = graph.left[ev], graph.right[ev]
            is_thin = thin[lp[:, 0], lp[:, 1]] | thin[rp[:, 0], rp[:, 1]]
            w[np.flatnonzero(valid)[is_thin]] = thin_factor
    step = np.diff(lay.arc, append=lay.arc[-1] if n else 0.0) * w
    step[lay.last_idx] = 0.0
    cum = np.cumsum(step) - step
    return cum - np.repeat(cum[lay.first_idx], lay.per_chain)


def _mandatory(graph: BoundaryGraph, lay: _Layout, rem_kind, warc, spacing, seams):
    """(n,) the candidates every path keeps: the chains' ends and remarkable points, the point
    halfway round a short closed chain, where a chain meets a periodic tile's side, and enough
    to cut long sections at `_MAX_SECTION`; and (n,) the kind of remarkable point of each."""
    n = len(lay.pos)
    first_idx, last_idx, clen, closed = lay.first_idx, lay.last_idx, lay.clen, graph.chain_closed
    mandatory = np.zeros(n, bool)
    mandatory[first_idx] = True
    mandatory[last_idx] = True
    rk = np.full(n, -1, np.int8)
    rk[lay.a_idx] = rem_kind
    rk[lay.is_mid] = -1
    mandatory |= rk >= 0
    # a short closed chain also keeps the point halfway round, so that it cannot collapse to a
    # chord; a chain longer than 3λ (thin-weighted) needs at least four segments anyway
    if closed.any():
        half = lay.arc[first_idx] + 0.5 * clen
        cidx = np.flatnonzero(closed)
        # first point of the chain with arc >= half
        key = lay.chain_of.astype(np.float64) * (4.0 * (clen.max() + 2)) + lay.arc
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
        on = np.isin(lay.pos[:, 0], rows) | np.isin(lay.pos[:, 1], cols)
        prev_on = np.r_[False, on[:-1]]
        next_on = np.r_[on[1:], False]
        mandatory |= on & ~(prev_on & next_on)
    # long sections between mandatory points are cut, so the path search takes a bounded
    # number of steps
    mi = np.flatnonzero(mandatory)
    gap = np.diff(mi)
    long_ = np.flatnonzero(gap > _MAX_SECTION)
    if len(long_):
        cuts = (gap[long_] - 1) // _MAX_SECTION
        base = np.repeat(mi[long_], cuts)
        step = np.arange(cuts.sum()) - np.repeat(np.cumsum(cuts) - cuts, cuts) + 1
        mandatory[base + step * _MAX_SECTION] = True
    return mandatory, rk
