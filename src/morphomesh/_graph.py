"""Stage 4: the boundary graph of a label image, traced along the contour (article §2.5, Part 2).

The inter-pixel (crack) edges between two different labels form chains that end at *junctions*:
pixel corners where three or four labels meet, and corners where an interface meets the image
border. A chain that meets no junction is a closed loop (the binary case: one loop per outer
boundary and per hole). Each chain separates one pair of labels and is meshed once, shared by
both. Walking a chain is the article's geodesic propagation along the contour: each step moves
to the next contour edge, and the arc length is the geodesic distance from the chain's start.

The walk is done for all chains at once: every edge gets its successor (the edge of the same
pair of labels leaving its end corner) from a sorted lookup, and chains are read off by pointer
jumping, with no per-pixel Python loop.

Diagonal contacts (the rule, a function of the 2×2 block of pixels around a corner):

* a two-label saddle ``a b / b a``: the label of higher *priority* joins through the corner with
  ``connectivity=2`` (lower with ``connectivity=1``); the other is cut there. Priority orders the
  labels by value with the background 0 lowest ("objects over background", then label order), so
  a binary mask gives X 8-connected and Xᶜ 4-connected, as in Part 1.
* a three-label saddle ``a b / c a``: the label on the diagonal, ``a``, always joins (``b`` and
  ``c`` are different labels and cannot); ``b`` and ``c`` do not touch. The corner is no junction.
* any other corner with three or four labels is a junction: no pixels join through it.

Edges are directed with the label of higher priority on their left (on screen: rows down,
columns right), so in a binary image X is on the left, as in `geodesic_loops`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix

from ._labels import LabelOrder, label_order, saddle_joins
from ._light import connected_components
from ._validate import check_connectivity

__all__ = ["BoundaryGraph", "LabelOrder", "boundary_graph", "label_order", "saddle_joins"]

from ._contour import CrackEdges, _run_rank, crack_edges  # noqa: E402


@dataclass(frozen=True, eq=False)
class BoundaryGraph:
    """The interfaces between labels as chains of directed inter-pixel edges.

    Edges are unit steps between pixel corners, stored chain after chain in walking order.
    Coordinates are (row, col) with pixel centres on integers, so corners have half-integer
    coordinates. Each edge has the label of higher priority on its left (on screen).

    Attributes
    ----------
    shape : tuple of int
        (M, N), the image shape.
    connectivity : int
        1 or 2, the rule at two-label saddles.
    values : (L,) ndarray of int64
        Label values by rank (see `label_order`).
    start, end : (E, 2) ndarray of float64
        The corners each edge joins.
    direction : (E,) ndarray of int8
        0 east, 1 south, 2 west, 3 north.
    left, right : (E, 2) ndarray of int64
        The pixel on each side.
    left_rank, right_rank : (E,) ndarray of int32
        The ranks of their labels (``left_rank > right_rank``).
    saddle_end : (E,) ndarray of bool
        The edge's end corner is a saddle the chain passes (the label joined there is bridged).
    chain_offsets : (K + 1,) ndarray of int64
        Chain k holds edges ``chain_offsets[k]:chain_offsets[k + 1]``.
    chain_closed : (K,) ndarray of bool
        The chain is a closed loop (it meets no junction and not the image border).
    junctions : (J, 2) ndarray of float64
        The corners where open chains end: three or four labels meet, or an interface meets
        the image border.
    junction_border : (J,) ndarray of bool
        The junction lies on the image border.
    ranks : (M, N) ndarray of int32
        The rank of each pixel's label.
    """

    shape: tuple
    connectivity: int
    values: np.ndarray
    start: np.ndarray
    end: np.ndarray
    direction: np.ndarray
    left: np.ndarray
    right: np.ndarray
    left_rank: np.ndarray
    right_rank: np.ndarray
    saddle_end: np.ndarray
    chain_offsets: np.ndarray
    chain_closed: np.ndarray
    junctions: np.ndarray
    junction_border: np.ndarray
    ranks: np.ndarray

    @property
    def n_chains(self) -> int:
        return len(self.chain_offsets) - 1

    @property
    def n_edges(self) -> int:
        return len(self.start)

    @property
    def chain_of(self) -> np.ndarray:
        """(E,) chain index of each edge."""
        return np.repeat(np.arange(self.n_chains), np.diff(self.chain_offsets))

    @property
    def chain_ranks(self) -> np.ndarray:
        """(K, 2) ranks of the left and right labels of each chain."""
        first = self.chain_offsets[:-1]
        return np.stack([self.left_rank[first], self.right_rank[first]], 1)

    @property
    def chain_labels(self) -> np.ndarray:
        """(K, 2) label values on the left and right of each chain."""
        return self.values[self.chain_ranks]

    @property
    def saddle_start(self) -> np.ndarray:
        """(E,) the edge starts at a saddle corner (its predecessor in the chain ends there)."""
        E = self.n_edges
        if E == 0:
            return np.zeros(0, bool)
        prev = np.arange(E) - 1
        first = self.chain_offsets[:-1]
        last = self.chain_offsets[1:] - 1
        prev[first] = last
        out = self.saddle_end[prev]
        out[first[~self.chain_closed]] = False
        return out

    def chain(self, k: int) -> np.ndarray:
        """(n + 1, 2) corners of chain k in walking order (a closed chain repeats its start)."""
        a, b = self.chain_offsets[k], self.chain_offsets[k + 1]
        return np.concatenate([self.start[a:b], self.end[b - 1 : b]])

    def chains(self) -> list[np.ndarray]:
        return [self.chain(k) for k in range(self.n_chains)]

    def __repr__(self) -> str:
        return (
            f"BoundaryGraph({self.n_chains} chains ({int(self.chain_closed.sum())} closed), "
            f"{self.n_edges} edges, {len(self.junctions)} junctions, {len(self.values)} labels, "
            f"shape={self.shape})"
        )


def boundary_graph(labels, *, connectivity: int = 2, order: LabelOrder | None = None):
    """Trace the interfaces between the labels of an image as chains between junctions.

    Parameters
    ----------
    labels : (M, N) array_like of int
        Every distinct value is a region (0 included). A boolean mask is the two labels
        False (0) and True (1).
    connectivity : {1, 2}
        The rule at two-label saddles: 2 joins the label of higher priority (X in a binary
        image), 1 the other.
    order : LabelOrder, optional
        The labels' ranks, if already computed.

    Returns
    -------
    BoundaryGraph

    Examples
    --------
    >>> import numpy as np
    >>> lab = np.zeros((6, 6), int); lab[1:5, 1:3] = 1; lab[1:5, 3:5] = 2
    >>> g = boundary_graph(lab)
    >>> g.n_chains, len(g.junctions)   # 0|1, 0|2 and 1|2 meet at two triple corners
    (3, 2)
    """
    conn = check_connectivity(connectivity)
    return _boundary_graph(label_order(labels) if order is None else order, conn)


def _boundary_graph(lo: LabelOrder, conn: int) -> BoundaryGraph:
    """`boundary_graph` of a label order and a checked connectivity: the crack edges between
    two labels (the higher rank on the left), the saddles the chains pass, each edge's
    successor, the chains, and their junctions."""
    R = lo.ranks
    H, W = R.shape
    cr = crack_edges(R, offset=1)  # pixel (i, j) of the image is (i + 1, j + 1) of the lattice
    E = len(cr.sr)
    lr = R[cr.left[:, 0] - 1, cr.left[:, 1] - 1].astype(np.int32)
    rr = R[cr.right[:, 0] - 1, cr.right[:, 1] - 1].astype(np.int32)
    if E == 0:
        return _no_chains(R, lo.values, conn)
    pair, n_pair = _pair_keys(lr, rr, len(lo.values), H, W)
    saddle_grid, two_grid = _saddles(R, cr)
    succ = _successors(cr, pair, n_pair, two_grid, conn)
    order, chain_offsets, chain_closed = _chains(succ)
    start, end = cr.corners(order)
    junctions, junction_border = _junctions(start, end, chain_offsets, chain_closed, H, W)
    return BoundaryGraph(
        shape=(H, W),
        connectivity=conn,
        values=lo.values,
        start=start,
        end=end,
        direction=cr.dirs[order],
        left=cr.left[order] - 1,
        right=cr.right[order] - 1,
        left_rank=lr[order],
        right_rank=rr[order],
        saddle_end=saddle_grid.ravel()[cr.end_id][order],
        chain_offsets=chain_offsets,
        chain_closed=chain_closed,
        junctions=junctions,
        junction_border=junction_border,
        ranks=R,
    )


def _no_chains(R, values, conn: int) -> BoundaryGraph:
    """The graph of an image of one label."""
    z2, zi = np.zeros((0, 2)), np.zeros((0, 2), np.int64)
    return BoundaryGraph(
        shape=R.shape, connectivity=conn, values=values, start=z2, end=z2.copy(),
        direction=np.zeros(0, np.int8), left=zi, right=zi.copy(),
        left_rank=np.zeros(0, np.int32), right_rank=np.zeros(0, np.int32),
        saddle_end=np.zeros(0, bool), chain_offsets=np.zeros(1, np.int64),
        chain_closed=np.zeros(0, bool), junctions=z2.copy(), junction_border=np.zeros(0, bool),
        ranks=R,
    )  # fmt: skip


def _pair_keys(lr, rr, L: int, H: int, W: int):
    """Each edge's pair of labels as one key, and the number of keys (renumbered when the
    corner-and-pair keys of `_successors` would overflow)."""
    pair = lr.astype(np.int64) * L + rr
    n_pair = L * L
    if (H + 3) * (W + 3) * n_pair >= 2**62:  # too many labels for a direct key: renumber
        _, pair = np.unique(pair, return_inverse=True)
        pair = pair.ravel().astype(np.int64)
        n_pair = int(pair.max()) + 1
    return pair, n_pair


def _saddles(R, cr: CrackEdges):
    """(M + 3, N + 3) bool grids over the padded corner lattice: the saddles the chains pass
    (two- and three-label saddles), and the two-label ones. A saddle has a crack edge on all
    four sides of its corner: only those corners are tested."""
    H, W = R.shape
    hx, vx = cr.horizontal, cr.vertical
    saddle_grid = np.zeros((H + 3, W + 3), bool)
    two_grid = np.zeros((H + 3, W + 3), bool)
    ci, cj = np.nonzero(hx[:, :-1] & hx[:, 1:] & vx[:-1, :] & vx[1:, :])
    if len(ci):
        tl, tr, bl, br = R[ci, cj], R[ci, cj + 1], R[ci + 1, cj], R[ci + 1, cj + 1]
        d_main = tl == br
        d_anti = tr == bl
        saddle_grid[ci + 2, cj + 2] = d_main | d_anti  # corner (i + 1/2, j + 1/2) of the image
        two_grid[ci + 2, cj + 2] = d_main & d_anti
    return saddle_grid, two_grid


def _successors(cr: CrackEdges, pair, n_pair: int, two_grid, conn: int) -> np.ndarray:
    """(E,) the edge of the same pair of labels leaving each edge's end corner (-1: none, the
    chain ends there); at a two-label saddle, the turn the connectivity rule picks."""
    E = len(cr.sr)
    start_id, end_id, dirs = cr.start_id, cr.end_id, cr.dirs
    key_out = start_id * n_pair + pair
    order = np.argsort(key_out, kind="stable")
    ks = key_out[order]
    want = end_id * n_pair + pair
    pos = np.searchsorted(ks, want)
    pos_c = np.minimum(pos, E - 1)
    found = ks[pos_c] == want
    succ = np.where(found, order[pos_c], -1)
    # two-label saddles: two edges of the pair leave the corner; the rule picks the turn
    at_two = two_grid.ravel()[end_id] & found
    if at_two.any():
        e_in = np.flatnonzero(at_two)
        hi_joins = conn == 2  # the left label (higher rank) joins
        turn = 1 if hi_joins else 3  # right turn keeps the left label's diagonal pixels together
        kd = start_id * 4 + dirs
        od = np.argsort(kd, kind="stable")
        kds = kd[od]
        w2 = end_id[e_in] * 4 + (dirs[e_in].astype(np.int64) + turn) % 4
        p2 = np.minimum(np.searchsorted(kds, w2), E - 1)
        ok = kds[p2] == w2
        succ[e_in[ok]] = od[p2[ok]]
    return succ


def _chains(succ: np.ndarray):
    """The edges in chain order, the chains' offsets and which are closed: open lists from an
    edge with no predecessor, and closed cycles.

    Each open list's tail is linked to some head, so that `succ` is a permutation; the lists
    are then the runs between consecutive heads, ranked by pointer jumping. Cycles with no
    head start at their smallest edge.
    """
    E = len(succ)
    pred = np.full(E, -1, np.int64)
    has = succ >= 0
    pred[succ[has]] = np.flatnonzero(has)
    heads = np.flatnonzero(pred < 0)
    tails = np.flatnonzero(~has)
    perm = succ.copy()
    perm[tails] = heads  # as many tails as heads; any pairing gives runs between heads
    is_start = np.zeros(E, bool)
    is_start[heads] = True
    # the chains as connected components of the successor graph: those with a head are open
    e_from = np.flatnonzero(has)
    g = coo_matrix((np.ones(len(e_from), np.int8), (e_from, succ[e_from])), shape=(E, E))
    n_comp, comp = connected_components(g, directed=True, connection="weak")
    open_comp = np.zeros(n_comp, bool)
    open_comp[comp[heads]] = True
    on_path = open_comp[comp]
    first = np.full(n_comp, E, np.int64)
    np.minimum.at(first, comp, np.arange(E, dtype=np.int64))
    is_start[first[~open_comp]] = True  # a closed chain starts at its smallest edge
    dist, last = _run_rank(perm, is_start)
    key = last
    length = np.bincount(key, minlength=E)
    rank = length[key] - 1 - dist
    order = np.lexsort((rank, key))
    key_sorted = key[order]
    starts_pos = np.flatnonzero(np.r_[True, key_sorted[1:] != key_sorted[:-1]])
    chain_offsets = np.r_[starts_pos, E].astype(np.int64)
    chain_closed = ~on_path[order[starts_pos]]
    return order, chain_offsets, chain_closed


def _junctions(start, end, chain_offsets, chain_closed, H: int, W: int):
    """The corners where open chains end, and which of them lie on the image border."""
    first_open = chain_offsets[:-1][~chain_closed]
    last_open = chain_offsets[1:][~chain_closed] - 1
    ends = np.concatenate([start[first_open], end[last_open]])
    if len(ends):
        junctions = np.unique(ends, axis=0)
    else:
        junctions = np.zeros((0, 2))
    jb = (
        (junctions[:, 0] == -0.5)
        | (junctions[:, 0] == H - 0.5)
        | (junctions[:, 1] == -0.5)
        | (junctions[:, 1] == W - 0.5)
    )
    return junctions, jb
