"""Exact phase areas: the chosen chords moved, each by a fraction of a pixel, so that every
label's polygon area equals its pixel count.

A chord that cuts the corners of a staircase leaves its label a little short (or long) of its
pixels: on a network of 1-px lines the phase loses about 1 % of its area, a small label up to a
few per cent. FE users read volume fractions off the mesh, so the area is restored here, before
the triangulation (whose Steiner points lie on the segments, so the mesh areas are the polygon
areas).

The move of the free vertices (on an interface; not a junction, a remarkable point or on the
image rectangle) is the smallest, in the norm weighted by each vertex's room, that makes the
linearised areas exact (a sparse least-norm problem: one row per label, two columns per free
vertex). Each vertex's room is what its chords leave before any guarantee of `build_pslg`
could break, so none does:

* the junctions, the remarkable points and the image rectangle stay where they are;
* the distance to the inter-pixel boundary stays within the tolerance (the chord's check
  points are at least the move inside it);
* every point of the chord stays within 1 px of a contour pixel centre of both its labels
  (the 1-px check re-run with the bound lowered by the move);
* no pixel centre changes side (no centre lies within the move of the chord, which contains
  the region the chord sweeps);
* no two segments cross (checked on the moved graph; the vertices of a crossing are put back).

A vertex that would move more than its room is held at its room, and the rest solve for what
is left; four rounds of this absorb the quadratic term. For a label still off by more than
0.001·n + 0.5 px² (its chords tight), `build_pslg` shortens the chords that cut it most and
moves again (`_chords_to_split`); the report states every label's area against its pixels.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._kernels import kernels
from .._mesh import area_bound
from ._border import _junction_mask, _on_rectangle
from ._checks import _FAR_STEPS, _far_from_centres, _int64, _point_segment, _replaced_steps
from ._intersections import segment_intersections

if TYPE_CHECKING:
    from ._candidates import _Dense

#: The largest move of a vertex, in pixels, and the levels its room is rounded down to.
_ROOM_LEVELS = (0.25, 0.15, 0.08, 0.04, 0.015)


def label_areas(verts, segs, kind, seg_ranks, shape, n_labels: int) -> np.ndarray:
    """(L,) the area of each label's polygons (Green's theorem over the PSLG's segments;
    `seg_ranks` as `_full_ranks` gives them)."""
    K = kernels(len(segs))
    if K is not None:
        area = np.zeros(n_labels)
        bord = np.flatnonzero(kind != 0)
        sign = np.zeros(len(bord))
        if len(bord):
            _, sign = _border_sides(verts[segs[bord, 0]], verts[segs[bord, 1]], shape)
        K["label_areas"](verts, _int64(segs), np.asarray(kind), _int64(seg_ranks), bord,
                         np.asarray(sign, np.float64), area)  # fmt: skip
        return area
    a, b = verts[segs[:, 0]], verts[segs[:, 1]]
    cr = 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    area = np.zeros(n_labels)
    inter = kind == 0
    np.add.at(area, seg_ranks[inter, 0], cr[inter])
    np.add.at(area, seg_ranks[inter, 1], -cr[inter])
    bord = np.flatnonzero(~inter)
    if len(bord):
        _, sign = _border_sides(a[bord], b[bord], shape)
        np.add.at(area, seg_ranks[bord, 0], sign * cr[bord])
    return area


def _border_sides(a, b, shape):
    """The pixel inside each border segment (its label's rank comes from the caller's image) and
    the sign that orients the segment with the image on its left."""
    H, W = shape
    m = 0.5 * (a + b)
    inward = np.zeros_like(m)
    inward[m[:, 0] <= -0.5, 0] = 1.0
    inward[m[:, 0] >= H - 0.5, 0] = -1.0
    inward[m[:, 1] <= -0.5, 1] = 1.0
    inward[m[:, 1] >= W - 0.5, 1] = -1.0
    t = b - a
    sign = np.sign(t[:, 0] * inward[:, 1] - t[:, 1] * inward[:, 0])
    px = np.rint(m + 0.5 * inward).astype(np.int64)
    px[:, 0] = np.clip(px[:, 0], 0, H - 1)
    px[:, 1] = np.clip(px[:, 1], 0, W - 1)
    return (px,), sign


def _chord_room(d: _Dense, i, j, tol: float, graph) -> np.ndarray:
    """(C,) how far the ends of each chord i -> j may move (see the module docstring)."""
    C = len(i)
    if C == 0:
        return np.zeros(0)
    K = kernels(int(np.sum(j - i)))
    if K is not None:
        lab = graph.chain_ranks[d.chain_of[i]]
        out = np.zeros(C)
        K["room"](d.pos, d.chk, _int64(i), _int64(j), float(tol), np.asarray(_ROOM_LEVELS),
                  graph.ranks, _int64(lab[:, 0]), _int64(lab[:, 1]), np.asarray(_FAR_STEPS),
                  out)  # fmt: skip
        return out
    rep, mm, starts = _replaced_steps(i, j)
    a, b = d.pos[i[rep]], d.pos[j[rep]]
    haus = np.zeros(len(mm))  # the farthest check point from the chord
    near = np.full(len(mm), np.inf)  # the nearest pixel centre to the chord
    for c in range(3):
        dist, _, _ = _point_segment(d.chk[mm, c], a, b)
        haus = np.maximum(haus, dist)
        if c < 2:
            near = np.minimum(near, dist)
    room = np.minimum(tol - np.maximum.reduceat(haus, starts), np.minimum.reduceat(near, starts))
    room = np.minimum(room, _ROOM_LEVELS[0])
    level = np.zeros(C)
    undecided = np.ones(C, bool)
    for r in _ROOM_LEVELS:
        k = np.flatnonzero(undecided & (room >= r))
        if len(k):
            far = _far_from_centres(d, i[k], j[k], graph.ranks, graph.chain_ranks, 1.0 - r)
            ok = k[~far]
            level[ok] = r
            undecided[ok] = False
    return level


def _cached_rooms(d: _Dense, i, j, tol: float, graph, rooms: dict) -> np.ndarray:
    """`_chord_room` of the chords i -> j, computed only for those not in `rooms` (the sorted
    chord keys i·n + j under ``'keys'``, their rooms under ``'values'``), which it then holds
    too."""
    n = max(len(d.pos), 1)
    key = i * n + j
    keys = rooms.get("keys", np.zeros(0, np.int64))
    vals = rooms.get("values", np.zeros(0))
    out = np.full(len(i), -1.0)
    if len(keys):
        at = np.minimum(np.searchsorted(keys, key), len(keys) - 1)
        hit = keys[at] == key
        out[hit] = vals[at[hit]]
    todo = np.flatnonzero(out < 0)
    if len(todo):
        out[todo] = _chord_room(d, i[todo], j[todo], tol, graph)
        new_keys, first = np.unique(key[todo], return_index=True)
        keys = np.concatenate([keys, new_keys])
        order = np.argsort(keys, kind="stable")
        rooms["keys"] = keys[order]
        rooms["values"] = np.concatenate([vals, out[todo][first]])[order]
    return out


def _centres_within(verts, segs, reach) -> np.ndarray:
    """(S,) a pixel centre lies within `reach` (at most 1/4 px) of the segment.

    The segment is sampled every 1/2 px: a centre within 1/4 px of it is within
    √2/4 < 1/2 px of a sample in each coordinate, so it is the sample rounded."""
    K = kernels(len(segs))
    if K is not None:
        hit = np.zeros(len(segs), bool)
        K["centres_within"](verts, _int64(segs), np.asarray(reach, np.float64), hit)
        return hit
    a, b = verts[segs[:, 0]], verts[segs[:, 1]]
    ln = np.hypot(*(b - a).T)
    ns = np.ceil(ln / 0.5).astype(np.int64) + 1
    rep = np.repeat(np.arange(len(segs)), ns)
    t = (np.arange(len(rep)) - np.repeat(np.cumsum(ns) - ns, ns)) / np.maximum(ns[rep] - 1, 1)
    q = np.rint(a[rep] + t[:, None] * (b - a)[rep])
    dist, _, _ = _point_segment(q, a[rep], b[rep])
    hit = np.zeros(len(segs), bool)
    np.logical_or.at(hit, rep, dist <= reach[rep] + 1e-9)
    return hit


def restore_areas(d: _Dense, i, j, assembled, graph, tol: float, stats: dict, rooms=None):
    """The assembled graph with its free vertices moved so that each label's polygon area is its
    pixel count (see the module docstring), and which chords (i -> j) bound a label still off
    by more than `area_bound`; `stats['areas']` says what it did. `rooms` (a dict, filled
    here) keeps each chord's room for the next call, whose chords are mostly the same, and
    the labels' pixel counts."""
    verts, segs, kind, side, vid = assembled
    seg_ranks = graph.chain_ranks[d.chain_of[i]]
    L = len(graph.values)
    S = len(i)
    rooms = {} if rooms is None else rooms
    if "pixels" not in rooms:
        rooms["pixels"] = np.bincount(graph.ranks.ravel(), minlength=L).astype(np.float64)
    npx = rooms["pixels"]

    full = _full_ranks(seg_ranks, segs, kind, verts, graph)  # the rectangle's points stay

    def areas(v):
        return label_areas(v, segs, kind, full, graph.shape, L)

    before = areas(verts)
    info = {"largest_error_before": float(np.max(np.abs(before - npx))) if L else 0.0}
    stats["areas"] = info
    if S == 0 or not np.any(np.abs(before - npx) > 1e-9):
        info.update(moved=0, largest_error_after=info["largest_error_before"], labels_off=0)
        return assembled, np.zeros(S, bool)
    isegs = segs[:S]
    V = len(verts)
    free = np.zeros(V, bool)
    free[isegs.ravel()] = True
    free &= ~_on_rectangle(verts, graph.shape)
    free &= ~_junction_mask(verts, graph.junctions, graph.shape)
    rem = i[d.remarkable[i] >= 0]  # a remarkable point stays where the skeleton put it
    free[vid[rem]] = False
    room = np.full(V, np.inf)
    croom = _cached_rooms(d, i, j, tol, graph, rooms)
    np.minimum.at(room, isegs[:, 0], croom)
    np.minimum.at(room, isegs[:, 1], croom)
    room[~free] = 0.0
    room[~np.isfinite(room)] = 0.0

    new = verts.copy()
    structure = _jacobian_structure(isegs, seg_ranks[:S], L) if kernels(8 * S) else None
    for _ in range(4):
        resid = npx - areas(new)
        if float(np.abs(resid).max()) <= 0.005:  # exact: nothing left to move for
            break
        left = room - np.hypot(*(new - verts).T)
        step = _least_move(new, isegs, seg_ranks[:S], np.maximum(left, 0.0), resid, L, structure)
        if step is None:
            break
        new = new + step
    # the moved graph: no crossing, no pixel centre swept
    moved = np.flatnonzero(np.hypot(*(new - verts).T) > 0)
    for _ in range(3):
        delta = np.hypot(*(new - verts).T)
        reach = np.maximum(delta[isegs[:, 0]], delta[isegs[:, 1]])
        cand = np.flatnonzero(reach > 0)
        bad_v = np.zeros(V, bool)
        if len(cand):
            swept = _centres_within(verts, isegs[cand], reach[cand])
            bad_v[isegs[cand[swept]].ravel()] = True
        hits = segment_intersections(new, segs)
        if len(hits):
            bad_v[segs[hits.ravel()].ravel()] = True
        bad_v &= delta > 0
        if not bad_v.any():
            break
        new[bad_v] = verts[bad_v]
    else:
        new = verts  # give up: keep the chords as chosen
    after = areas(new)
    bound = area_bound(npx)
    off = _chords_to_split(d, i, j, seg_ranks, after - npx, bound)
    off_label = np.abs(after - npx) > bound
    info.update(
        labels_off=int(off_label.sum()),
        moved=int(np.count_nonzero(np.hypot(*(new - verts).T) > 0)),
        candidates=int(len(moved)),
        largest_move=float(np.max(np.hypot(*(new - verts).T))) if V else 0.0,
        largest_error_after=float(np.max(np.abs(after - npx))),
    )
    return (new, segs, kind, side, vid), off


def _chords_to_split(d: _Dense, i, j, seg_ranks, err, bound) -> np.ndarray:
    """(C,) the chords to make shorter for the labels still off by more than `bound`: of each
    such label's chords that cut its area the way it is off, the fewest, largest first, whose
    cuts add up to its error."""
    split = np.zeros(len(i), bool)
    bad = np.flatnonzero(np.abs(err) > bound)
    if not len(bad):
        return split
    p = d.pos
    cr = 0.5 * (p[:-1, 0] * p[1:, 1] - p[:-1, 1] * p[1:, 0])
    csum = np.r_[0.0, np.cumsum(cr)]
    # the closed polygon crack i..j then back: the left label gains -S with the chord
    S = csum[j] - csum[i] + 0.5 * (p[j, 0] * p[i, 1] - p[j, 1] * p[i, 0])
    for k in bad:
        on = np.flatnonzero((seg_ranks[:, 0] == k) | (seg_ranks[:, 1] == k))
        g = np.where(seg_ranks[on, 0] == k, -S[on], S[on])
        same = on[np.sign(g) == np.sign(err[k])]
        gs = np.abs(np.where(seg_ranks[same, 0] == k, -S[same], S[same]))
        order = np.argsort(-gs, kind="stable")
        need = np.abs(err[k])  # all of it: one round of shorter chords mostly does
        take = np.searchsorted(np.cumsum(gs[order]), need) + 1
        split[same[order[:take]]] = True
    return split


def _least_move(v, isegs, ranks, room, resid, L, structure=None):
    """The smallest room-weighted move of the vertices that makes the linearised label areas
    change by `resid`, each vertex held within its room (None: nothing to move).

    With the compiled kernels the Jacobian's sparse structure (`_jacobian_structure`, which
    the caller may pass: it depends on the segments alone) and the normal matrix are built by
    kernels that follow scipy's arithmetic and order, for the same moves bit for bit."""
    from scipy.sparse import coo_matrix, csr_matrix, diags

    u, w = isegs[:, 0], isegs[:, 1]
    V = len(v)
    fixed = np.zeros(2 * V)
    weight = np.repeat(room, 2)
    active = weight > 0
    K = kernels(8 * len(isegs))
    if K is not None:
        if structure is None:
            structure = _jacobian_structure(isegs, ranks, L)
        order, first, indices, indptr = structure
        data = np.zeros(len(first))
        K["jacobian_values"](v, _int64(isegs), order, first, data)
        Jf = csr_matrix((data, indices, indptr), shape=(L, 2 * V))
    else:
        pu, pw = v[u], v[w]
        # d(½ (u_r w_c - u_c w_r)) / du = ½ (w_c, -w_r); / dw = ½ (-u_c, u_r)
        g = np.stack([0.5 * pw[:, 1], -0.5 * pw[:, 0], -0.5 * pu[:, 1], 0.5 * pu[:, 0]], 1)
        values = np.concatenate([g.ravel(), -g.ravel()])
        cols = np.stack([2 * u, 2 * u + 1, 2 * w, 2 * w + 1], 1)
        Jf = coo_matrix(
            (values,
             (np.concatenate([np.repeat(ranks[:, 0], 4), np.repeat(ranks[:, 1], 4)]),
              np.concatenate([cols.ravel(), cols.ravel()]))),
            shape=(L, 2 * V),
        ).tocsr()  # fmt: skip
    for _ in range(6):
        if not active.any():
            break
        wa = np.where(active, weight, 0.0)
        r = resid - Jf @ fixed
        if K is not None:
            Mp, Mi, Mx, Jp, Jj, Jx = K["normal"](indptr, indices, data, wa, 2 * V)
            y = _solve_normal(None, r, _csc(Mx, Mi, Mp, L))
            x = K["transposed_times"](Jp, Jj, Jx, y, 2 * V) * weight
        else:
            J = (Jf @ diags(wa)).tocsr()
            x = (J.T @ _solve_normal(J, r)) * weight
        x[~active] = 0.0
        d = np.hypot(x[0::2], x[1::2])
        over = (d > room * (1 + 1e-9)) & (d > 0)
        if not over.any():
            return (fixed + x).reshape(V, 2)
        # hold the vertices that would go too far at their room, solve again for the rest
        s = np.where(over, room / np.maximum(d, 1e-300), 1.0)
        both = np.repeat(over, 2)
        fixed[both] = (x * np.repeat(s, 2))[both]
        active &= ~both
    out = fixed.reshape(V, 2)
    return out if np.any(out) else None


def _jacobian_structure(isegs, ranks, L):
    """The CSR structure of the area Jacobian of `_least_move` (a row per label, two columns
    per vertex; kernel ``jacobian_structure``): the order of its entries, where each group of
    duplicates begins, the column indices and the row pointers."""
    u, w = isegs[:, 0], isegs[:, 1]
    cols = np.stack([2 * u, 2 * u + 1, 2 * w, 2 * w + 1], 1).ravel()
    rows = np.concatenate([np.repeat(ranks[:, 0], 4), np.repeat(ranks[:, 1], 4)])
    K = kernels(len(rows))
    return K["jacobian_structure"](_int64(rows), _int64(np.r_[cols, cols]), int(L))


def _csc(data, indices, indptr, n):
    """The n × n CSC matrix of the arrays (taken as they are)."""
    from scipy.sparse import csc_matrix

    return csc_matrix((data, indices, indptr), shape=(n, n))


def _solve_normal(J, r, M=None) -> np.ndarray:
    """y with J Jᵀ y = r projected on J's range: Jᵀ y is the least-norm least-squares move.

    The rows of one connected group of labels sum to zero (a free vertex moves area from one of
    its two labels to the other), so each group's mean residual is what no move can give: it is
    taken out, and a tiny ridge makes the singular system solvable. Up to `_DENSE_LABELS`
    labels it is solved dense with numpy (the command line's fast start loads no sparse
    solver), beyond with scipy's sparse LU. `M` is J Jᵀ (CSC), if the caller has it."""
    if M is None:
        M = (J @ J.T).tocsc()
    diag = M.diagonal()
    live = diag > 0
    y = np.zeros(len(r))
    if not live.any():
        return y
    idx = np.flatnonzero(live)
    Ml = M if len(idx) == len(r) else M[idx][:, idx]
    rl = np.asarray(r, np.float64)[idx]
    eps = 1e-12 * float(diag[idx].max())
    if len(idx) <= _DENSE_LABELS:
        D = Ml.toarray()
        rl = _centred(rl, _components_dense(D != 0))
        y[idx] = np.linalg.solve(D + eps * np.eye(len(idx)), rl)
        return y
    from scipy.sparse import identity
    from scipy.sparse.csgraph import connected_components
    from scipy.sparse.linalg import spsolve

    rl = _centred(rl, connected_components(Ml, directed=False)[1])
    y[idx] = spsolve((Ml + eps * identity(len(idx), format="csc")).tocsc(), rl)
    return y


#: Labels (with room to move) up to which the normal equations are solved dense.
_DENSE_LABELS = 400


def _centred(r, comp) -> np.ndarray:
    """`r` less the mean of its component, in each component."""
    n = int(comp.max()) + 1
    return r - (np.bincount(comp, weights=r, minlength=n) / np.bincount(comp, minlength=n))[comp]


def _components_dense(adj: np.ndarray) -> np.ndarray:
    """(n,) the connected component of each node of a symmetric boolean adjacency matrix,
    numbered 0, 1, … (the smallest node index of each, propagated until it settles)."""
    lab = np.arange(len(adj))
    big = len(adj)
    while True:
        new = np.minimum(lab, np.where(adj, lab[None, :], big).min(1))
        if np.array_equal(new, lab):
            break
        lab = new
    return np.unique(lab, return_inverse=True)[1].ravel()


def _full_ranks(seg_ranks, segs, kind, verts, graph):
    """(S, 2) ranks on both sides of every segment: the interface's, and for a border segment
    the rank of the pixel inside it (left column; the right column unused)."""
    out = np.zeros((len(segs), 2), np.int64)
    out[: len(seg_ranks)] = seg_ranks
    bord = np.flatnonzero(kind != 0)
    if len(bord):
        (px,), _ = _border_sides(verts[segs[bord, 0]], verts[segs[bord, 1]], graph.shape)
        out[bord, 0] = graph.ranks[px[:, 0], px[:, 1]]
        out[bord, 1] = 0
    return out
