"""Stage 4: ordered contour loops by geodesic propagation along the contour (article §2.5).

The article grows a seed P₀ by unit geodesic dilations δ_G(P) = δ_B(P) ∩ G inside the contour
G = ∂⁻X, placing a vertex every λ steps, until idempotence closes the loop. Walking the
inter-pixel (crack) boundary between X and Xᶜ visits the same loop in the same order: every step
of the walk is one geodesic step along ∂⁻X, and the geodesic distance from the seed is the arc
length along the walk. The walk is done for all loops at once: every boundary edge gets its
successor from the 2×2 pixel block at its end, and loops are read off that permutation by
pointer jumping, with no per-pixel Python loop.

Where two pixels of X touch only at a corner (a saddle), the connectivity rule decides: with X
8-connected (``connectivity=2``, the default) the walk around X turns so as to keep both pixels
in one loop; with ``connectivity=1`` they are kept apart and the complement is joined instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._kernels import kernels
from ._validate import as_mask, check_connectivity

__all__ = ["ContourLoops", "CrackEdges", "DIRECTIONS", "crack_edges", "geodesic_loops"]

#: Unit steps (drow, dcol) of the four edge directions: east, south, west, north.
DIRECTIONS = np.array([[0, 1], [1, 0], [0, -1], [-1, 0]], dtype=np.int64)

#: The four directions of a crack edge between two pixels of different values, the higher on
#: its left: (axis of the pixel pair, the first pixel of the pair is the higher, the start
#: corner's offset from the first pixel). East and west edges separate a pixel from the one
#: below it, south and north edges a pixel from the one on its right.
_CRACK_TABLE = (
    (0, True, (1, 0)),  # east: the pixel above is the higher
    (1, False, (0, 1)),  # south: the pixel on the right
    (0, False, (1, 1)),  # west: the pixel below
    (1, True, (1, 1)),  # north: the pixel on the left
)


@dataclass(frozen=True, eq=False)
class CrackEdges:
    """The directed crack edges of an image, the higher value on their left, direction by
    direction (east, south, west, north), in the lattice of the image padded by one pixel.

    Attributes
    ----------
    sr, sc, er, ec : (E,) ndarray of int64
        Start and end corners: corner (r, c) of the padded lattice is the point
        (r - 1.5, c - 1.5) of the image.
    dirs : (E,) ndarray of int8
        The direction (an index into `DIRECTIONS`).
    left, right : (E, 2) ndarray of int64
        The higher and the lower pixel, in the padded image.
    start_id, end_id : (E,) ndarray of int64
        The corners as flat indices (``r * C + c``, C corners per row).
    horizontal, vertical : ndarray of bool
        The pixels that differ from the one below (``(M - 1, N)``) and from the one on their
        right (``(M, N - 1)``).
    """

    sr: np.ndarray
    sc: np.ndarray
    er: np.ndarray
    ec: np.ndarray
    dirs: np.ndarray
    left: np.ndarray
    right: np.ndarray
    start_id: np.ndarray
    end_id: np.ndarray
    horizontal: np.ndarray
    vertical: np.ndarray

    def corners(self, order: np.ndarray):
        """The start and end corners of the edges `order`, in image coordinates."""
        start = np.stack([self.sr[order] - 1.5, self.sc[order] - 1.5], 1)
        end = np.stack([self.er[order] - 1.5, self.ec[order] - 1.5], 1)
        return start, end


def crack_edges(image: np.ndarray, offset: int) -> CrackEdges:
    """The crack edges between pixels of different values of `image` (`_CRACK_TABLE`): one
    pass, the same for every direction. `offset` is 1 for an image given unpadded (its pixel
    (i, j) is (i + 1, j + 1) of the padded lattice), 0 for one padded already."""
    pairs = ((image[:-1, :], image[1:, :]), (image[:, :-1], image[:, 1:]))
    differ = [a != b for a, b in pairs]
    K = kernels(image.size)
    if K is not None and image.ndim == 2 and image.dtype in (np.int32, np.int64, np.bool_):
        # the pairs of every direction in one pass (each in np.nonzero's order)
        ii, jj, n = K["crack_pairs"](np.ascontiguousarray(image))
        cut = np.r_[0, np.cumsum(n)]
        found = [(ii[cut[d] : cut[d + 1]], jj[cut[d] : cut[d + 1]]) for d in range(4)]
    else:
        higher = [a > b for a, b in pairs]
        found = [
            np.nonzero(differ[axis] & (higher[axis] if first_higher else ~higher[axis]))
            for axis, first_higher, _ in _CRACK_TABLE
        ]
    sr, sc, left, right, counts = [], [], [], [], []
    for (axis, first_higher, (dr, dc)), (i, j) in zip(_CRACK_TABLE, found, strict=True):
        i, j = i + offset, j + offset
        first = np.stack([i, j], 1)
        second = np.stack([i + 1 - axis, j + axis], 1)
        sr.append(i + dr)
        sc.append(j + dc)
        left.append(first if first_higher else second)
        right.append(second if first_higher else first)
        counts.append(len(i))
    sr = np.concatenate(sr).astype(np.int64)
    sc = np.concatenate(sc).astype(np.int64)
    dirs = np.repeat(np.arange(4, dtype=np.int8), counts)
    er = sr + DIRECTIONS[dirs, 0]
    ec = sc + DIRECTIONS[dirs, 1]
    C = image.shape[1] + 1 + 2 * offset  # corners per row of the padded lattice
    return CrackEdges(
        sr=sr, sc=sc, er=er, ec=ec, dirs=dirs,
        left=np.concatenate(left).astype(np.int64).reshape(-1, 2),
        right=np.concatenate(right).astype(np.int64).reshape(-1, 2),
        start_id=sr * C + sc, end_id=er * C + ec, horizontal=differ[0], vertical=differ[1],
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class ContourLoops:
    """The boundary of one phase as ordered loops of directed inter-pixel edges.

    Edges are unit steps between pixel corners. Each is directed so that the phase lies on its
    left as seen on screen (rows down, columns right); in the exported frame (x right, y up) the
    outer boundaries run counter-clockwise and the holes clockwise. Coordinates are (row, col)
    with pixel centres on integers, so corners have half-integer coordinates.

    Attributes
    ----------
    shape : tuple of int
        (M, N), the image shape.
    connectivity : int
        1 or 2, the connectivity of the traced phase.
    start, end : (E, 2) ndarray of float64
        The corners each edge joins, in loop order.
    direction : (E,) ndarray of int8
        0 east, 1 south, 2 west, 3 north.
    left, right : (E, 2) ndarray of int64
        The pixel on each side: `left` in the phase, `right` outside it (it may be outside the
        image on a border edge).
    border : (E,) ndarray of bool
        The edge lies on the image border (the phase touches the side of the image there).
    saddle_end : (E,) ndarray of bool
        The edge's end corner is a saddle (two pixels of the phase touching at a corner).
    offsets : (L + 1,) ndarray of int64
        Loop k holds the edges ``offsets[k]:offsets[k + 1]``, in walking order.
    area : (L,) ndarray of float64
        Signed area enclosed by each loop: positive for an outer boundary, negative for a hole.
    chain_edges : (C,) ndarray of int64
        Edge indices of the interface chains, grouped by chain, in walking order: the loops
        with their border edges taken out. A loop that never touches the image border is one
        closed chain; a loop along the border splits into open chains whose two ends lie on the
        image border.
    chain_offsets : (K + 1,) ndarray of int64
        Chain k holds ``chain_edges[chain_offsets[k]:chain_offsets[k + 1]]``.
    chain_closed : (K,) ndarray of bool
    chain_loop : (K,) ndarray of int64
        The loop each chain belongs to.
    """

    shape: tuple
    connectivity: int
    start: np.ndarray
    end: np.ndarray
    direction: np.ndarray
    left: np.ndarray
    right: np.ndarray
    border: np.ndarray
    saddle_end: np.ndarray
    offsets: np.ndarray
    area: np.ndarray
    chain_edges: np.ndarray
    chain_offsets: np.ndarray
    chain_closed: np.ndarray
    chain_loop: np.ndarray

    @property
    def n_loops(self) -> int:
        return len(self.offsets) - 1

    @property
    def n_chains(self) -> int:
        return len(self.chain_offsets) - 1

    @property
    def is_hole(self) -> np.ndarray:
        """(L,) bool: the loop bounds a hole of the phase."""
        return self.area < 0

    def loop(self, k: int) -> np.ndarray:
        """(n, 2) corners of loop k in walking order (the first corner is not repeated)."""
        return self.start[self.offsets[k] : self.offsets[k + 1]]

    def loops(self) -> list[np.ndarray]:
        """Every loop as an (n, 2) array of corners."""
        return [self.loop(k) for k in range(self.n_loops)]

    def chain(self, k: int) -> np.ndarray:
        """Edge indices of chain k."""
        return self.chain_edges[self.chain_offsets[k] : self.chain_offsets[k + 1]]

    def arc_length(self) -> np.ndarray:
        """(E,) geodesic distance of each edge's start from its loop's seed, in pixels."""
        pos = np.arange(len(self.start), dtype=np.int64)
        return (pos - np.repeat(self.offsets[:-1], np.diff(self.offsets))).astype(np.float64)

    def __repr__(self) -> str:
        return (
            f"ContourLoops({self.n_loops} loops, {self.n_chains} chains, {len(self.start)} edges, "
            f"shape={self.shape})"
        )


def _pointer_labels(succ: np.ndarray) -> np.ndarray:
    """Smallest index on each cycle of the permutation `succ` (pointer jumping)."""
    label = np.arange(len(succ), dtype=np.int64)
    jump = succ.copy()
    while True:
        new = np.minimum(label, label[jump])
        if np.array_equal(new, new[succ]):
            return new
        label = new
        jump = jump[jump]


def _run_rank(perm: np.ndarray, is_start: np.ndarray):
    """In the permutation `perm` cut before every start: for each element, the steps to the
    last element of its run and that last element (pointer jumping)."""
    n = len(perm)
    idx = np.arange(n, dtype=np.int64)
    last = is_start[perm]
    nxt = np.where(last, idx, perm)
    dist = np.where(last, 0, 1).astype(np.int64)
    while True:
        done = nxt[nxt] == nxt
        dist = dist + dist[nxt]
        nxt = nxt[nxt]
        if done.all():
            return dist, nxt


def _list_rank(succ: np.ndarray, is_start: np.ndarray) -> np.ndarray:
    """Distance of each element to its cycle's start, cutting every cycle before its start."""
    dist, _ = _run_rank(succ, is_start)
    # dist = steps to the last element of the list; rank = length - 1 - dist
    length = np.zeros(len(succ), dtype=np.int64)
    starts = np.flatnonzero(is_start)
    length[starts] = dist[starts] + 1
    return dist, length


def geodesic_loops(mask, *, connectivity: int = 2) -> ContourLoops:
    """Trace the boundary of X as ordered closed loops (one per outer boundary and per hole).

    Parameters
    ----------
    mask : (M, N) array_like of bool
        The phase X to trace (pass ``~mask`` with ``connectivity=3 - c`` for Xᶜ).
    connectivity : {1, 2}
        Connectivity of X: 2 (default) joins pixels that touch at a corner.

    Returns
    -------
    ContourLoops
        Loops closed along the image border where X touches it, and the interface chains.

    Notes
    -----
    Walking the crack boundary is the article's geodesic propagation δ_G^(n)(P₀) along
    G = ∂⁻X: each step moves to the next contour edge, the walk stops where it started
    (idempotence, eq. 7), and the arc length is the geodesic distance from the seed.
    """
    x = as_mask(mask)
    conn = check_connectivity(connectivity)
    H, W = x.shape
    P = np.pad(x, 1)
    cr = crack_edges(P, offset=0)  # X on the left of every edge
    E = len(cr.sr)
    if E == 0:
        return _no_loops((H, W), conn)
    saddle_flat = _saddle_corners(P, H, W)
    succ = _successors(cr, saddle_flat, conn)
    order, offsets = _loops(succ)
    start, end = cr.corners(order)
    right = cr.right[order] - 1
    border = (right[:, 0] < 0) | (right[:, 0] >= H) | (right[:, 1] < 0) | (right[:, 1] >= W)
    # signed area (shoelace in x = col, y = -row) per loop
    cross = start[:, 1] * (-end[:, 0]) - end[:, 1] * (-start[:, 0])
    area = 0.5 * np.add.reduceat(cross, offsets[:-1])
    chain_edges, chain_offsets, chain_closed, chain_loop = _chains(border, offsets)
    return ContourLoops(
        shape=(H, W),
        connectivity=conn,
        start=start,
        end=end,
        direction=cr.dirs[order],
        left=cr.left[order] - 1,
        right=right,
        border=border,
        saddle_end=saddle_flat[cr.end_id][order],
        offsets=offsets,
        area=area,
        chain_edges=chain_edges,
        chain_offsets=chain_offsets,
        chain_closed=chain_closed,
        chain_loop=chain_loop,
    )


def _no_loops(shape, conn: int) -> ContourLoops:
    """The loops of a phase with no boundary (empty, or the whole image)."""
    z2, zi = np.zeros((0, 2)), np.zeros(0, np.int64)
    return ContourLoops(
        shape=shape, connectivity=conn, start=z2, end=z2.copy(), direction=np.zeros(0, np.int8),
        left=np.zeros((0, 2), np.int64), right=np.zeros((0, 2), np.int64),
        border=np.zeros(0, bool), saddle_end=np.zeros(0, bool), offsets=np.zeros(1, np.int64),
        area=np.zeros(0), chain_edges=zi, chain_offsets=np.zeros(1, np.int64),
        chain_closed=np.zeros(0, bool), chain_loop=zi.copy(),
    )  # fmt: skip


def _saddle_corners(P: np.ndarray, H: int, W: int) -> np.ndarray:
    """Flat (over the padded corner lattice) bool: the corner is a saddle of the padded mask P,
    a 2x2 block with two diagonal X pixels."""
    tl, tr, bl, br = P[:-1, :-1], P[:-1, 1:], P[1:, :-1], P[1:, 1:]
    sad = (tl == br) & (tr == bl) & (tl != tr)  # corner (r, c) -> block rows r-1..r
    saddle_grid = np.zeros((H + 3, W + 3), bool)
    saddle_grid[1:-1, 1:-1] = sad
    return saddle_grid.ravel()


def _successors(cr: CrackEdges, saddle_flat: np.ndarray, conn: int) -> np.ndarray:
    """The edge that follows each one around its loop: the one leaving its end corner, and at a
    saddle the turn the connectivity rule picks."""
    out_of = np.full(len(saddle_flat), -1, dtype=np.int64)
    plain = ~saddle_flat[cr.start_id]
    out_of[cr.start_id[plain]] = np.flatnonzero(plain)
    succ = out_of[cr.end_id]
    saddle_end = saddle_flat[cr.end_id]
    if saddle_end.any():
        turn = 1 if conn == 2 else 3  # right turn keeps the diagonal X pixels together
        sad_out = np.flatnonzero(~plain)
        key_out = cr.start_id[sad_out] * 4 + cr.dirs[sad_out]
        order = np.argsort(key_out)
        key_sorted = key_out[order]
        e_in = np.flatnonzero(saddle_end)
        want = cr.end_id[e_in] * 4 + (cr.dirs[e_in].astype(np.int64) + turn) % 4
        pos = np.searchsorted(key_sorted, want)
        succ[e_in] = sad_out[order[pos]]
    return succ


def _loops(succ: np.ndarray):
    """The edges in loop order (each loop from its smallest edge), and the loops' offsets:
    the cycles of the permutation `succ`, ranked by pointer jumping."""
    E = len(succ)
    label = _pointer_labels(succ)
    is_start = label == np.arange(E)
    dist, length = _list_rank(succ, is_start)
    rank = length[label] - 1 - dist
    order = np.lexsort((rank, label))
    label_sorted = label[order]
    starts_pos = np.flatnonzero(np.r_[True, label_sorted[1:] != label_sorted[:-1]])
    return order, np.r_[starts_pos, E].astype(np.int64)


def _chains(border: np.ndarray, offsets: np.ndarray):
    """Split loops into interface chains (maximal runs of non-border edges)."""
    E = len(border)
    n_loops = len(offsets) - 1
    lengths = np.diff(offsets)
    loop_of = np.repeat(np.arange(n_loops), lengths)
    has_border = np.zeros(n_loops, bool)
    np.logical_or.at(has_border, loop_of, border)
    # rotate loops that touch the border so that they begin with a border edge
    pos_in_loop = np.arange(E) - offsets[loop_of]
    first_border = np.full(n_loops, 0, np.int64)
    bidx = np.flatnonzero(border)
    if len(bidx):
        # first border edge of each loop (edges are sorted by loop)
        lb = loop_of[bidx]
        firsts = np.flatnonzero(np.r_[True, lb[1:] != lb[:-1]])
        first_border[lb[firsts]] = pos_in_loop[bidx[firsts]]
    rot = offsets[loop_of] + (pos_in_loop + first_border[loop_of]) % lengths[loop_of]
    iface_rot = ~border[rot]
    prev_border = np.r_[True, ~iface_rot[:-1]] | (pos_in_loop == 0)
    run_start = iface_rot & prev_border
    # chain id: closed loops -> one chain; border loops -> one per run
    keep = iface_rot
    new_chain = run_start[keep]
    chain_id = np.cumsum(new_chain) - 1
    chain_edges = rot[keep].astype(np.int64)
    if len(chain_edges) == 0:
        return (
            np.zeros(0, np.int64),
            np.zeros(1, np.int64),
            np.zeros(0, bool),
            np.zeros(0, np.int64),
        )
    starts = np.flatnonzero(np.r_[True, chain_id[1:] != chain_id[:-1]])
    chain_offsets = np.r_[starts, len(chain_edges)].astype(np.int64)
    chain_loop = loop_of[chain_edges[starts]]
    chain_closed = ~has_border[chain_loop]
    return chain_edges, chain_offsets, chain_closed, chain_loop
