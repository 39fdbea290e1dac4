"""Stage 5: the planar straight-line graph (article §2.5–2.6).

Vertices are placed along each ordered contour chain: at every remarkable point, at the chain's
ends, and as far apart as the contour spacing λ allows (λ/f in thin zones) while the polygon
stays faithful and injective:

* every chord keeps the inter-pixel boundary it replaces within the tolerance (so the Hausdorff
  distance to the inter-pixel boundary is at most the tolerance), keeps the centre of every
  contour pixel it passes within the tolerance, and on its own side (so no pixel changes phase);
* the ratio k of geodesic (along the contour) to Euclidean length stays within [1, k_max];
* no two segments cross or touch, checked on the whole graph and repaired by inserting vertices.

Candidate vertices are the pixel corners of the inter-pixel boundary; at a saddle (two pixels of
one phase touching at a corner) the corner itself is replaced by the midpoints of its two edges,
so the phase that the connectivity rule joins gets a bridge of positive width (0.71 px) and the
other phase is cut there. Every part of either phase, even one pixel wide, keeps positive area.

The image rectangle [-0.5, M - 0.5] × [-0.5, N - 0.5] is part of the graph: its four corners,
the ends of the chains that reach it, and points spaced along its sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._accel import kernels
from ._geometry import cross
from ._validate import check_positive
from .graph import DIRECTIONS, BoundaryGraph
from .mesh import INTERFACE
from .skeleton import RemarkablePoints

__all__ = ["PSLG", "build_pslg", "segment_intersections"]


@dataclass(frozen=True, eq=False)
class PSLG:
    """Planar straight-line graph of the phase boundary and of the image rectangle.

    Attributes
    ----------
    vertices : (V, 2) ndarray of float64
        (row, col) of each vertex.
    segments : (S, 2) ndarray of int64
        Vertex pairs. An interface segment runs with X on its left (on screen).
    kind : (S,) ndarray of int8
        0 for a segment of the interface between X and Xᶜ, 1 for one on the image border.
    side : (S,) ndarray of int8
        For border segments the side of the image (0 top, 1 right, 2 bottom, 3 left), -1 else.
    chain_vertices : (T,) ndarray of int64
        The vertices of each interface chain in order, grouped by chain; a closed chain ends
        with its first vertex again.
    chain_offsets : (K + 1,) ndarray of int64
    chain_closed : (K,) ndarray of bool
    remarkable : (V,) ndarray of int8
        Kind of remarkable point at each vertex (0 convexity, 1 concavity, 2 cusp), -1 if none.
    shape : tuple of int
        (M, N), the image shape.
    stats : dict
        What the construction did: candidate points, vertices, repairs.
    segment_ranks : (S, 2) ndarray of int32
        Ranks of the labels on the left and on the right of each interface segment (-1 for
        border segments); `values` turns ranks into label values.
    values : (L,) ndarray of int64
        The label values by rank (see `label_order`).
    junction : (V,) ndarray of bool
        The vertex is a junction of the boundary graph (three or four labels, or an interface
        meeting the image border).
    """

    vertices: np.ndarray
    segments: np.ndarray
    kind: np.ndarray
    side: np.ndarray
    chain_vertices: np.ndarray
    chain_offsets: np.ndarray
    chain_closed: np.ndarray
    remarkable: np.ndarray
    shape: tuple
    stats: dict
    segment_ranks: np.ndarray
    values: np.ndarray
    junction: np.ndarray

    @property
    def segment_labels(self) -> np.ndarray:
        """(S, 2) label values on the left and right of each segment (interface segments)."""
        out = self.values[np.maximum(self.segment_ranks, 0)]
        return np.where(self.segment_ranks >= 0, out, 0)

    def __repr__(self) -> str:
        return (
            f"PSLG({len(self.vertices)} vertices, {len(self.segments)} segments, "
            f"{self.n_chains} chains, {int(self.junction.sum())} junctions, shape={self.shape})"
        )

    @property
    def n_chains(self) -> int:
        return len(self.chain_offsets) - 1

    def chain(self, k: int) -> np.ndarray:
        """(n, 2) vertex positions of chain k (a closed chain repeats its first vertex)."""
        idx = self.chain_vertices[self.chain_offsets[k] : self.chain_offsets[k + 1]]
        return self.vertices[idx]

    def chains(self) -> list[np.ndarray]:
        return [self.chain(k) for k in range(self.n_chains)]

    @property
    def interface_segments(self) -> np.ndarray:
        return self.segments[self.kind == INTERFACE]


# ---------------------------------------------------------------------------------------------
# dense candidate points along the chains
# ---------------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------------
# valid chords by angular sleeves for all candidate starts at once, then the cheapest path
# ---------------------------------------------------------------------------------------------


_CORNER_MARGIN = 0.04
_SHORT_WEIGHT = 0.5
_MAX_SECTION = 256  # candidates between mandatory points (bounds the path search's steps)


def _section_end(d) -> np.ndarray:
    """(n,) the first mandatory candidate after each one (its chain's last at the latest): no
    chord passes it."""
    idx = np.arange(len(d.mandatory))
    mand_idx = np.flatnonzero(d.mandatory)
    if len(mand_idx) == 0:
        return np.asarray(d.last).copy()
    nm = mand_idx[np.minimum(np.searchsorted(mand_idx, idx, side="right"), len(mand_idx) - 1)]
    return np.minimum(np.where(nm > idx, nm, d.last), d.last)


def _pseudo_angle(x, y):
    """A monotone stand-in for atan2(y, x) with values in (-2, 2] (no trigonometry)."""
    den = np.abs(x) + np.abs(y)
    p = y / np.where(den > 0, den, 1.0)
    return np.where(x >= 0, p, np.where(y >= 0, 2.0 - p, -2.0 - p))


def _reach(d: _Dense, spacing: float, tol: float, k_max: float) -> np.ndarray:
    """(n, T) bool: ``valid[m, t]`` when candidate m may be joined to m + t by one chord.

    Each check point q at distance ρ from m allows the chord directions within asin(tol/ρ) of
    the direction of q (the two tangents to the disc of radius tol around q); a pixel centre
    must also stay on its own side, which halves its interval (with a margin at corner pixels).
    The intersection of the intervals of all the steps the chord replaces is updated as the
    chord grows, so the whole scan costs O(n · λ). Directions are compared by a pseudo-angle
    measured from the first step, and the tangents come from rotations by sin = tol/ρ, so the
    scan needs no trigonometry. Chords are checked exactly afterwards; the sleeve only
    proposes them. With numba installed a compiled kernel does the same arithmetic.
    """
    n = len(d.pos)
    limit = _section_end(d)
    max_steps = int(np.ceil(2.0 * spacing)) + 2
    valid = np.zeros((n, max_steps + 1), bool)
    valid[:, 1] = True
    K = kernels(4 * n)
    if K is not None and n:
        args = (d.pos, d.chk, d.corner, d.arc, d.warc, limit)
        K["reach"](*args, float(spacing), float(tol), float(k_max), _CORNER_MARGIN, valid)
        return valid
    alive = np.flatnonzero(limit > np.arange(n) + 1)
    if len(alive) == 0:
        return valid
    m = alive.copy()
    p0 = d.pos[m]
    r = d.pos[m + 1] - p0
    nr = np.sqrt(r[:, 0] * r[:, 0] + r[:, 1] * r[:, 1])
    r0, r1 = r[:, 0] / nr, r[:, 1] / nr
    lo = np.full(len(m), -2.0)
    hi = np.full(len(m), 2.0)
    reach_far = np.zeros(len(m))
    lim = limit[m]
    for t in range(1, max_steps + 1):
        seg = m + t - 1  # the step (seg -> seg + 1) now covered by the chord
        for c in range(3):
            v0 = d.chk[seg, c, 0] - p0[:, 0]
            v1 = d.chk[seg, c, 1] - p0[:, 1]
            x = r0 * v0 + r1 * v1
            y = r0 * v1 - r1 * v0
            rho = np.sqrt(v0 * v0 + v1 * v1)
            far = rho > tol
            sn = tol / np.where(far, rho, 1.0)
            cs = np.sqrt(np.maximum(1.0 - sn * sn, 0.0))
            if c != 1:  # lower tangent (clockwise): X centres and crack points
                xr, yr = x * cs + y * sn, y * cs - x * sn
                use = far & ~((y < 0) & (yr >= 0))
                lo = np.where(use, np.maximum(lo, _pseudo_angle(xr, yr)), lo)
            if c != 0:  # upper tangent (counter-clockwise): Xᶜ centres and crack points
                xr, yr = x * cs - y * sn, y * cs + x * sn
                use = far & ~((y >= 0) & (yr < 0))
                hi = np.where(use, np.minimum(hi, _pseudo_angle(xr, yr)), hi)
            if c != 2:  # the centre's own side, passed with a margin at corner pixels
                bound = _pseudo_angle(x, y)
                k = np.flatnonzero(d.corner[seg, c] & (rho > 0))
                if len(k):
                    sm = np.minimum(_CORNER_MARGIN / rho[k], 1.0)
                    cm = np.sqrt(np.maximum(1.0 - sm * sm, 0.0))
                    xk, yk = x[k], y[k]
                    if c == 0:  # X centre: the chord passes to its left (clockwise of it)
                        xr, yr = xk * cm + yk * sm, yk * cm - xk * sm
                        wrap = (yk < 0) & (yr >= 0)
                    else:  # Xᶜ centre: counter-clockwise of it
                        xr, yr = xk * cm - yk * sm, yk * cm + xk * sm
                        wrap = (yk >= 0) & (yr < 0)
                    bound[k] = np.where(wrap, -np.inf if c == 0 else np.inf, _pseudo_angle(xr, yr))
                here = rho > 1e-12
                if c == 0:
                    hi = np.where(here, np.minimum(hi, bound), hi)
                else:
                    lo = np.where(here, np.maximum(lo, bound), lo)
            reach_far = np.maximum(reach_far, rho - tol)
        j = m + t
        w0 = d.pos[j, 0] - p0[:, 0]
        w1 = d.pos[j, 1] - p0[:, 1]
        L = np.sqrt(w0 * w0 + w1 * w1)
        th = _pseudo_angle(r0 * w0 + r1 * w1, r0 * w1 - r1 * w0)
        ok = (
            (th >= lo - 1e-9)
            & (th <= hi + 1e-9)
            & (L >= reach_far)
            & (L > 0)
            & (d.arc[j] - d.arc[m] <= k_max * L + 1e-9)
            & (d.warc[j] - d.warc[m] <= spacing + 1e-9)
            & (j <= lim)
        )
        valid[m[ok], t] = True
        keep = (lo <= hi + 1e-9) & (j < lim) & (d.warc[j] - d.warc[m] < spacing)
        if not keep.all():
            idx = np.flatnonzero(keep)
            m, p0, r0, r1, lo, hi = m[idx], p0[idx], r0[idx], r1[idx], lo[idx], hi[idx]
            reach_far, lim = reach_far[idx], lim[idx]
            if len(m) == 0:
                break
    return valid


def _choose_path(d: _Dense, valid: np.ndarray, short_weight: float = _SHORT_WEIGHT) -> np.ndarray:
    """For each candidate, the next vertex on the cheapest path to the next mandatory point.

    A path costs 1 per segment plus ``short_weight / L²`` for a segment of length L (clipped at
    0.3 px): the fewest vertices first, then no needlessly short segments, whose small
    triangles Triangle's quality refinement would have to grade away with Steiner points.
    Chords never pass a mandatory point, so the sections between them are independent; the
    dynamic programme runs on all of them at once, one distance-to-the-section-end at a time
    (sections are at most `_MAX_SECTION` candidates long). Ties go to the shorter chord.
    """
    n, T = valid.shape
    idx = np.arange(n)
    choice = idx.copy()
    if n == 0:
        return choice
    end = _section_end(d)
    K = kernels(n)
    if K is not None:
        K["path"](d.pos, valid, end, d.mandatory, float(short_weight), choice)
        return choice
    k = end - idx
    cost = np.zeros(n)  # cost from a candidate to its section end; 0 at mandatory points
    order = np.argsort(k, kind="stable")
    ks = k[order]
    bounds = np.flatnonzero(np.r_[True, ks[1:] != ks[:-1], True])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        kk = int(ks[a])
        if kk <= 0:
            continue
        R = order[a:b]
        tm = min(T - 1, kk)
        J = R[:, None] + np.arange(1, tm + 1)[None, :]
        dv = d.pos[J] - d.pos[R][:, None, :]
        L2 = dv[..., 0] * dv[..., 0] + dv[..., 1] * dv[..., 1]
        c = np.where(
            valid[R, 1 : tm + 1], cost[J] + (1.0 + short_weight / np.maximum(L2, 0.09)), np.inf
        )
        best = np.argmin(c, axis=1)
        choice[R] = R + 1 + best
        cost[R] = np.where(d.mandatory[R], 0.0, c[np.arange(len(R)), best])
    return choice


def _path(nxt: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Mark every index reached from `starts` by following `nxt` (pointer doubling)."""
    mark = np.zeros(len(nxt), bool)
    mark[starts] = True
    jump = nxt.copy()
    while True:
        idx = np.flatnonzero(mark)
        before = len(idx)
        mark[jump[idx]] = True
        if np.count_nonzero(mark) == before and np.array_equal(jump[jump], jump):
            return mark
        jump = jump[jump]


# ---------------------------------------------------------------------------------------------
# exact checks and repair
# ---------------------------------------------------------------------------------------------


def _point_segment(q, a, b):
    """Distance from q to segment ab, the projection parameter t, and the cross product."""
    ab = b - a
    aq = q - a
    ll = (ab * ab).sum(-1)
    t = np.where(ll > 0, (aq * ab).sum(-1) / np.where(ll > 0, ll, 1.0), 0.0)
    tc = np.clip(t, 0.0, 1.0)
    diff = aq - tc[..., None] * ab
    return np.hypot(diff[..., 0], diff[..., 1]), t, cross(ab, aq)


def _chord_badness(d: _Dense, i: np.ndarray, j: np.ndarray, tol: float):
    """Exact check of chords i -> j over the steps they replace: (C,) worst excess, > 0 fails."""
    cnt = j - i
    rep = np.repeat(np.arange(len(i)), cnt)
    start = np.repeat(np.cumsum(cnt) - cnt, cnt)
    mm = i[rep] + (np.arange(len(rep)) - start)
    a = d.pos[i[rep]]
    b = d.pos[j[rep]]
    bad = np.zeros(len(mm))
    for c, side in ((0, 1.0), (1, -1.0), (2, 0.0)):
        dist, t, cr = _point_segment(d.chk[mm, c], a, b)
        bad = np.maximum(bad, dist - tol)
        if side != 0:
            inside = (t > 0) & (t < 1)
            wrong = inside & (side * cr < 0)
            bad = np.where(wrong, np.maximum(bad, 1.0 + np.abs(cr)), bad)
    if len(i) == 0:
        return np.zeros(0)
    return np.maximum.reduceat(bad, np.r_[0, np.cumsum(cnt)[:-1]])


def segment_intersections(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Pairs of segments that cross, touch or overlap (sharing an endpoint does not count).

    Exact for coordinates that are multiples of 1/2 (all orientation tests are then exact in
    double precision); a uniform grid keeps it O(S) for segments of bounded length.

    Parameters
    ----------
    points : (V, 2) ndarray of float64
    segments : (S, 2) ndarray of int

    Returns
    -------
    pairs : (P, 2) ndarray of int64
        Indices of intersecting segments, first < second.
    """
    segments = np.asarray(segments, dtype=np.int64)
    S = len(segments)
    if S < 2:
        return np.zeros((0, 2), np.int64)
    P = points[segments[:, 0]]
    Q = points[segments[:, 1]]
    lo = np.minimum(P, Q)
    hi = np.maximum(P, Q)
    length = np.hypot(*(Q - P).T)
    cs = max(1.0, float(np.percentile(length, 90)))
    c0 = np.floor(lo / cs).astype(np.int64)
    c1 = np.floor(hi / cs).astype(np.int64)
    span = c1 - c0 + 1
    ncell = span[:, 0] * span[:, 1]
    seg_rep = np.repeat(np.arange(S), ncell)
    k = np.arange(len(seg_rep)) - np.repeat(np.cumsum(ncell) - ncell, ncell)
    cr = c0[seg_rep, 0] + k // span[seg_rep, 1]
    cc = c0[seg_rep, 1] + k % span[seg_rep, 1]
    key = (cr - cr.min()) * (cc.max() - cc.min() + 1) + (cc - cc.min())
    order = np.argsort(key, kind="stable")
    key, seg_rep = key[order], seg_rep[order]
    gstart = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    gsize = np.diff(np.r_[gstart, len(key)])
    gpos = np.arange(len(key)) - np.repeat(gstart, gsize)
    n_later = np.repeat(gsize, gsize) - gpos - 1
    first = np.repeat(np.arange(len(key)), n_later)
    off = np.arange(len(first)) - np.repeat(np.cumsum(n_later) - n_later, n_later)
    second = first + 1 + off
    sa, sb = seg_rep[first], seg_rep[second]
    sa, sb = np.minimum(sa, sb), np.maximum(sa, sb)
    keep = sa != sb
    pair_key = np.unique(sa[keep] * S + sb[keep])
    sa, sb = pair_key // S, pair_key % S
    # bounding boxes must overlap
    ov = np.all((lo[sa] <= hi[sb]) & (lo[sb] <= hi[sa]), axis=1)
    sa, sb = sa[ov], sb[ov]
    ea, eb = segments[sa], segments[sb]
    shared = ea[:, :, None] == eb[:, None, :]
    n_shared = shared.sum((1, 2))
    p1, q1, p2, q2 = P[sa], Q[sa], P[sb], Q[sb]

    def orient(a, b, c):
        return cross(b - a, c - a)

    o1, o2 = orient(p1, q1, p2), orient(p1, q1, q2)
    o3, o4 = orient(p2, q2, p1), orient(p2, q2, q1)
    general = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    collinear = (o1 == 0) & (o2 == 0)
    hit = np.where(n_shared == 0, general, False)
    # segments sharing one endpoint intersect only if they fold onto each other
    one = n_shared == 1
    if one.any():
        flat = shared[one].reshape(-1, 4)
        pos = np.argmax(flat, axis=1)
        ia, ib = pos // 2, pos % 2
        A = ea[one]
        B = eb[one]
        sv = points[A[np.arange(len(A)), ia]]
        oa = points[A[np.arange(len(A)), 1 - ia]]
        ob = points[B[np.arange(len(B)), 1 - ib]]
        fold = (cross(oa - sv, ob - sv) == 0) & (((oa - sv) * (ob - sv)).sum(1) > 0)
        hit[np.flatnonzero(one)] = fold
    hit |= (n_shared == 0) & collinear & general
    hit |= n_shared >= 2  # duplicate segment
    return np.stack([sa[hit], sb[hit]], 1)


# ---------------------------------------------------------------------------------------------
# assembly
# ---------------------------------------------------------------------------------------------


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


def build_pslg(
    graph: BoundaryGraph,
    *,
    remarkable: RemarkablePoints | None = None,
    thin_contour: np.ndarray | None = None,
    spacing: float = 10.0,
    thin_factor: float = 2.0,
    tolerance: float = 0.9,
    k_max: float = 3.0,
    border_spacing: float | None = None,
    max_repairs: int = 60,
) -> PSLG:
    """Build the PSLG of the interface between X and Xᶜ and of the image rectangle.

    The candidate vertices are the pixel corners and edge midpoints along each contour chain;
    an angular sleeve finds every chord that may replace a run of them (`tolerance`, k, λ,
    each pixel centre on its own side), a dynamic programme picks the path with the fewest
    vertices and no needlessly short segments through the remarkable points, and every chosen
    chord is then checked exactly (distances, sides, crossings) and replaced if it fails.

    Parameters
    ----------
    graph : BoundaryGraph
        The interfaces between labels (from `boundary_graph`). Junctions are fixed vertices.
    remarkable : RemarkablePoints, optional
        Fixed vertices (from `remarkable_points`).
    thin_contour : (M, N) ndarray of bool, optional
        P_g of every label (`label_thin_zones(...).contour`): where the contour is sampled
        `thin_factor` times more densely (a step is thin if the pixel on either side is).
    spacing : float
        λ, the largest geodesic length of a segment, in pixels.
    thin_factor : float
        f >= 1: λ/f in thin zones (the article's densification, f = 2).
    tolerance : float
        Largest distance, in pixels, from a segment to the inter-pixel boundary it replaces and
        to the centres of the contour pixels along it. Below 1 keeps the Hausdorff distances
        under a pixel.
    k_max : float
        Largest ratio of geodesic to Euclidean length of a segment (the article's 1 <= k <= 3).
    border_spacing : float, optional
        Spacing of the points along the image sides (default: 2λ).
    max_repairs : int
        Rounds of exact checking and re-choosing before giving up.

    Returns
    -------
    PSLG

    Raises
    ------
    RuntimeError
        If the graph could not be made valid within `max_repairs` rounds (a bug: the polygon
        through every candidate point is always valid).
    """
    lam = check_positive(spacing, "spacing")
    f = check_positive(thin_factor, "thin_factor")
    if f < 1:
        raise ValueError(f"thin_factor must be >= 1, got {f}")
    tol = check_positive(tolerance, "tolerance")
    if tol < 0.75:
        raise ValueError(f"tolerance must be >= 0.75 px (a pixel centre to its corner), got {tol}")
    k_max = check_positive(k_max, "k_max")
    if k_max < 1:
        raise ValueError(f"k_max must be >= 1, got {k_max}")
    bsp = 2.0 * lam if border_spacing is None else check_positive(border_spacing, "border_spacing")
    shape = tuple(graph.shape)
    stats: dict = {}

    d = _dense_points(graph, thin_contour, f, remarkable, lam)
    n = len(d.pos)
    stats["candidates"] = n
    if n:
        ends = np.concatenate(
            [d.pos[d.offsets[:-1]][~d.closed], d.pos[d.offsets[1:] - 1][~d.closed]]
        )
        ends = ends[_on_rectangle(ends, shape)]
        valid = _reach(d, lam, tol, k_max)
    else:
        ends = np.zeros((0, 2))
        valid = np.zeros((0, 2), bool)
    fixed, fill, param, per = _border_vertices(shape, ends, bsp)
    chain_ranks = graph.chain_ranks

    # --- choose chords, check them exactly, reject the failures and choose again ------------
    # The sleeve proposes; each chosen chord is then checked exactly (distances and sides),
    # for its distance to the contour pixel centres all along it, and against every other
    # segment for crossings. A chord that fails is removed from the valid set and the path is
    # chosen again; single steps along the contour are always valid, so this ends.
    rounds = 0
    rejected = 0
    T = valid.shape[1]
    verified = np.zeros_like(valid)
    verified[:, 1] = True  # a single step along the contour is always faithful
    per_round = stats.setdefault("rounds", [])  # (chords checked, failed, crossings)
    while True:
        keep = np.zeros(n, bool)
        if n:
            keep = _path(_choose_path(d, valid), d.offsets[:-1])
        keep |= d.mandatory
        kept = np.flatnonzero(keep)
        i, j = _consecutive(kept, d)
        bad = np.zeros(len(i), bool)
        todo = np.flatnonzero(~verified[i, j - i]) if len(i) else np.zeros(0, np.int64)
        if len(todo):
            ti, tj = i[todo], j[todo]
            worst = _chord_badness(d, ti, tj, tol)
            tbad = worst > 0
            tbad |= _far_from_centres(d, ti, tj, graph.ranks, chain_ranks) & ~tbad
            bad[todo] = tbad
            verified[ti[~tbad], (tj - ti)[~tbad]] = True
        verts, segs, kind, side, vid = _assemble(d, kept, i, j, fixed, fill, param, per, shape)
        hits = segment_intersections(verts, segs)
        if len(hits):
            hs = hits.ravel()
            hs = hs[hs < len(i)]
            if not np.any(j[hs] - i[hs] >= 2):
                raise RuntimeError(
                    "PSLG stage: segments of the dense contour intersect; the contour tracing "
                    "produced a non-simple boundary"
                )
            bad[hs] = True
        bad &= j - i >= 2
        per_round.append((int(len(todo)), int(bad.sum()), int(len(hits))))
        if not bad.any():
            break
        rounds += 1
        if rounds > max_repairs:
            raise RuntimeError(
                f"PSLG stage: could not make the graph injective in {max_repairs} rounds"
            )
        # a chord that fails seldom has a longer valid sibling from the same start: drop them
        # too, which keeps the number of rounds small
        tb = j[bad] - i[bad]
        valid[i[bad]] &= np.arange(T)[None, :] < tb[:, None]
        rejected += int(bad.sum())
    stats["repair_rounds"] = rounds
    stats["rejected_chords"] = rejected
    stats["vertices"] = int(len(verts))
    stats["interface_segments"] = int(len(i))

    # chains as vertex lists
    ch = d.chain_of[kept]
    counts = np.bincount(ch, minlength=len(d.closed))
    chain_offsets = np.r_[0, np.cumsum(counts)].astype(np.int64)
    rem = np.full(len(verts), -1, np.int8)
    is_rem = d.remarkable[kept] >= 0
    rem[vid[kept[is_rem]]] = d.remarkable[kept[is_rem]]
    seg_ranks = np.full((len(segs), 2), -1, np.int32)
    if len(i):
        seg_ranks[: len(i)] = chain_ranks[d.chain_of[i]]
    junction = np.zeros(len(verts), bool)
    if len(graph.junctions):
        key = np.rint(verts * 2).astype(np.int64)
        jk = np.rint(graph.junctions * 2).astype(np.int64)
        W2 = 2 * shape[1] + 4
        junction = np.isin((key[:, 0] + 2) * W2 + key[:, 1] + 2, (jk[:, 0] + 2) * W2 + jk[:, 1] + 2)
        junction &= np.isclose(verts * 2, np.rint(verts * 2)).all(1)
    return PSLG(
        vertices=verts,
        segments=segs,
        kind=kind,
        side=side,
        chain_vertices=vid[kept],
        chain_offsets=chain_offsets,
        chain_closed=d.closed.copy(),
        remarkable=rem,
        shape=shape,
        stats=stats,
        segment_ranks=seg_ranks,
        values=np.asarray(graph.values, np.int64),
        junction=junction,
    )


def _consecutive(kept: np.ndarray, d: _Dense):
    """Chords between consecutive kept candidates of the same chain."""
    if len(kept) < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    i, j = kept[:-1], kept[1:]
    same = d.chain_of[i] == d.chain_of[j]
    return i[same], j[same]


def _on_rectangle(p: np.ndarray, shape) -> np.ndarray:
    """(n,) the points lie on the image rectangle's sides."""
    H, W = shape
    return (p[:, 0] == -0.5) | (p[:, 0] == H - 0.5) | (p[:, 1] == -0.5) | (p[:, 1] == W - 0.5)


def _pair_contour(ranks: np.ndarray, r, c, own, other) -> np.ndarray:
    """Pixels (r, c), inside the image, of label `own` that share an edge with one of `other`:
    the contour pixels of `own` along its interface with `other`."""
    H, W = ranks.shape
    ok = (r >= 0) & (r < H) & (c >= 0) & (c < W)
    rc, cc = np.clip(r, 0, H - 1), np.clip(c, 0, W - 1)
    hit = ok & (ranks[rc, cc] == own)
    nb = np.zeros(len(r), bool)
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        r2, c2 = rc + dr, cc + dc
        inside = (r2 >= 0) & (r2 < H) & (c2 >= 0) & (c2 < W)
        nb |= inside & (ranks[np.clip(r2, 0, H - 1), np.clip(c2, 0, W - 1)] == other)
    return hit & nb


def _near_centre_distance(pts: np.ndarray, ranks: np.ndarray, own, other) -> np.ndarray:
    """Distance from each point to the nearest contour pixel centre of label `own` along its
    interface with `other` (per point), capped at 1.

    A centre closer than 1 px differs from the point by less than 1 in each coordinate, so it is
    one of the four integer points around it: four lookups replace a nearest-neighbour search.
    """
    K = kernels(len(pts))
    if K is not None:
        best = np.empty(len(pts))
        own = np.broadcast_to(np.asarray(own, np.int64), (len(pts),))
        other = np.broadcast_to(np.asarray(other, np.int64), (len(pts),))
        K["near_pair_centres"](
            pts, ranks, np.ascontiguousarray(own), np.ascontiguousarray(other), best
        )
        return best
    f = np.floor(pts).astype(np.int64)
    best = np.ones(len(pts))
    for dr in (0, 1):
        for dc in (0, 1):
            r, c = f[:, 0] + dr, f[:, 1] + dc
            hit = _pair_contour(ranks, r, c, own, other)
            er, ec = pts[:, 0] - r, pts[:, 1] - c
            dist = np.sqrt(er * er + ec * ec)
            best = np.where(hit, np.minimum(best, dist), best)
    return best


_FAR_STEPS = (0.25, 0.1, 0.04)


def _chord_samples(a: np.ndarray, b: np.ndarray, h: float):
    """Points every <= h along each chord a → b, both ends included, and their chord."""
    dr, dc = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    ns = np.ceil(np.sqrt(dr * dr + dc * dc) / h).astype(np.int64) + 1
    rep = np.repeat(np.arange(len(a)), ns)
    k = np.arange(len(rep)) - np.repeat(np.cumsum(ns) - ns, ns)
    t = k / np.repeat(np.maximum(ns - 1, 1), ns)
    pts = np.stack([a[rep, 0] + t * dr[rep], a[rep, 1] + t * dc[rep]], 1)
    return pts, rep


def _far_from_centres(d: _Dense, i, j, ranks, chain_ranks, bound: float = 1.0) -> np.ndarray:
    """Chords with a point 1 px or more from every contour pixel centre of one of its labels.

    The contour pixels of label a along chain (a, b) are the pixels of a sharing an edge with a
    pixel of b. Distance to a point set is 1-Lipschitz along the chord, so a chord sampled every
    h with all samples closer than ``1 - h/2`` is closer than 1 everywhere. A coarse pass
    (h = 1/4) clears half the chords, h = 1/10 nearly all the rest, h = 1/25 decides.
    """
    far = np.zeros(len(i), bool)
    cand = np.flatnonzero(j - i > 1)  # a single step stays within 0.8 px of its own pixels
    lab = chain_ranks[d.chain_of[i]] if len(i) else np.zeros((0, 2), np.int64)
    K = kernels(8 * len(cand))
    if K is not None:
        if len(cand):
            a, b = d.pos[i[cand]], d.pos[j[cand]]
            steps = np.asarray(_FAR_STEPS)
            out = np.zeros(len(cand), bool)
            la = np.ascontiguousarray(lab[cand, 0], dtype=np.int64)
            lb = np.ascontiguousarray(lab[cand, 1], dtype=np.int64)
            K["far"](a, b, ranks, la, lb, steps, float(bound), out)
            far[cand] = out
        return far
    for h in _FAR_STEPS:
        if len(cand) == 0:
            break
        pts, rep = _chord_samples(d.pos[i[cand]], d.pos[j[cand]], h)
        starts = np.flatnonzero(np.r_[True, rep[1:] != rep[:-1]])  # samples come per chord
        worst = np.zeros(len(cand))
        for own, other in ((0, 1), (1, 0)):
            dist = _near_centre_distance(pts, ranks, lab[cand[rep], own], lab[cand[rep], other])
            worst = np.maximum(worst, np.maximum.reduceat(dist, starts))
        unsure = worst > bound - 0.5 * h  # 1 (no centre within a pixel) is unsure too
        if h == _FAR_STEPS[-1]:
            far[cand[unsure]] = True
        cand = cand[unsure]
    return far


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
