"""Compiled twins (numba) of `_areas._chord_room` and `_areas._centres_within`; registered in
`_kernels`."""

from __future__ import annotations

import math

import numpy as np

from . import _checks_kernels as _ck

_point_segment_jit = _ck._point_segment  # replaced by its compiled version in `build`
_worst_jit = _ck._worst


def room(pos, chk, i, j, tol, levels, ranks, la, lb, steps, out):
    """Fill ``out`` like `_areas._chord_room`: the room of each chord i -> j, the largest of
    `levels` (decreasing) under its distance bound at which the chord stays within ``1 - r``
    of the contour pixel centres of both its labels (`_checks._far_from_centres`), 0 if none.

    The far check's sample passes do not depend on the bound: each runs once per chord and
    serves every level (the numpy code runs them again for each)."""
    n_steps = steps.shape[0]
    worst = np.empty(n_steps)
    for q in range(i.shape[0]):
        a0 = pos[i[q], 0]
        a1 = pos[i[q], 1]
        b0 = pos[j[q], 0]
        b1 = pos[j[q], 1]
        haus = 0.0
        near = math.inf
        for m in range(i[q], j[q]):
            for c in range(3):
                dist, _, _ = _point_segment_jit(chk[m, c, 0], chk[m, c, 1], a0, a1, b0, b1)
                haus = max(haus, dist)
                if c < 2:
                    near = min(near, dist)
        rm = min(min(tol - haus, near), levels[0])
        dr = b0 - a0
        dc = b1 - a1
        length = math.sqrt(dr * dr + dc * dc)
        done = 0  # the sample passes computed so far
        level = 0.0
        for v in range(levels.shape[0]):
            r = levels[v]
            if not rm >= r:
                continue
            far = False
            if j[q] - i[q] > 1:  # a single step stays near its own pixels
                bound = 1.0 - r
                for s in range(n_steps):
                    if s >= done:
                        worst[s] = _worst_jit(a0, a1, dr, dc, length, steps[s], ranks, la[q], lb[q])
                        done = s + 1
                    if not worst[s] > bound - 0.5 * steps[s]:
                        break
                    if s == n_steps - 1:
                        far = True
            if not far:
                level = r
                break
        out[q] = level


def centres_within(verts, segs, reach, out):
    """Fill ``out`` like `_areas._centres_within`: a pixel centre lies within `reach` of the
    segment (its samples every 1/2 px, rounded)."""
    for s in range(segs.shape[0]):
        a0 = verts[segs[s, 0], 0]
        a1 = verts[segs[s, 0], 1]
        b0 = verts[segs[s, 1], 0]
        b1 = verts[segs[s, 1], 1]
        d0 = b0 - a0
        d1 = b1 - a1
        ns = int(math.ceil(math.hypot(d0, d1) / 0.5)) + 1
        den = max(ns - 1, 1)
        for k in range(ns):
            t = k / den
            q0 = np.rint(a0 + t * d0)
            q1 = np.rint(a1 + t * d1)
            dist, _, _ = _point_segment_jit(q0, q1, a0, a1, b0, b1)
            if dist <= reach[s] + 1e-9:
                out[s] = True
                break


def jacobian_structure(rows, cols, n_rows):
    """The CSR structure of the sparse matrix of the entries (rows, cols) with their duplicates
    summed, like scipy's ``coo_matrix(...).tocsr()``: the order that sorts the entries by row
    then column (stably), where each group of duplicates begins in that order, and the
    matrix's column indices and row pointers."""
    n = rows.shape[0]
    n_cols = 0
    for e in range(n):
        n_cols = max(n_cols, cols[e] + 1)
    # a stable counting sort by column, then by row: sorted by row, then column, then entry
    by_col = np.empty(n, np.int64)
    cc = np.zeros(n_cols + 1, np.int64)
    for e in range(n):
        cc[cols[e] + 1] += 1
    for k in range(n_cols):
        cc[k + 1] += cc[k]
    for e in range(n):
        by_col[cc[cols[e]]] = e
        cc[cols[e]] += 1
    count = np.zeros(n_rows + 1, np.int64)
    for e in range(n):
        count[rows[e] + 1] += 1
    for a in range(n_rows):
        count[a + 1] += count[a]
    at = count[:-1].copy()
    order = np.empty(n, np.int64)
    for x in range(n):
        e = by_col[x]
        order[at[rows[e]]] = e
        at[rows[e]] += 1
    first = np.empty(n, np.int64)
    indices = np.empty(n, np.int64)
    indptr = np.zeros(n_rows + 1, np.int64)
    g = 0
    for a in range(n_rows):
        for x in range(count[a], count[a + 1]):
            c = cols[order[x]]
            if x == count[a] or c != cols[order[x - 1]]:
                first[g] = x
                indices[g] = c
                g += 1
        indptr[a + 1] = g
    return order, first[:g], indices[:g], indptr


def jacobian_values(v, isegs, order, first, data):
    """Fill ``data`` with the Jacobian's values in its CSR layout (`jacobian_structure`): each
    segment's four derivatives ½ (w_c, -w_r, -u_c, u_r), for its left label then negated for
    its right one (the entries of `_areas._least_move`), each group of duplicates summed in
    order, like ``np.add.reduceat``."""
    S = isegs.shape[0]
    n = order.shape[0]
    G = first.shape[0]
    for g in range(G):
        x1 = first[g + 1] if g + 1 < G else n
        acc = 0.0
        for x in range(first[g], x1):
            e = order[x]
            sign = 1.0
            if e >= 4 * S:
                e -= 4 * S
                sign = -1.0
            s = e // 4
            c = e % 4
            if c == 0:
                val = 0.5 * v[isegs[s, 1], 1]
            elif c == 1:
                val = -0.5 * v[isegs[s, 1], 0]
            elif c == 2:
                val = -0.5 * v[isegs[s, 0], 1]
            else:
                val = 0.5 * v[isegs[s, 0], 0]
            if sign < 0:
                val = -val
            acc = val if x == first[g] else acc + val
        data[g] = acc


def normal(indptr, indices, data, w, n_cols):
    """J = Jf·diag(w) and M = J Jᵀ for the CSR matrix Jf (sorted indices), with the arithmetic,
    the order of the sums and the layout of scipy's ``(Jf @ diags(w)) @ (Jf @ diags(w)).T``
    (zeros dropped, each row of J in decreasing columns); M's arrays are those of its
    canonical CSC form (M is symmetric, bit for bit: every entry sums the same products in the
    same order). Returns (Mp, Mi, Mx, Jp, Jj, Jx)."""
    L = indptr.shape[0] - 1
    Jp = np.zeros(L + 1, np.int64)
    Jj = np.empty(indices.shape[0], np.int64)
    Jx = np.empty(indices.shape[0])
    nz = 0
    for a in range(L):
        for jj in range(indptr[a + 1] - 1, indptr[a] - 1, -1):
            k = indices[jj]
            if w[k] != 0:
                val = 0.0 + data[jj] * w[k]
                if val != 0:
                    Jj[nz] = k
                    Jx[nz] = val
                    nz += 1
        Jp[a + 1] = nz
    # Jᵀ in CSR: the rows of each column of J, increasing
    Bp = np.zeros(n_cols + 1, np.int64)
    for e in range(nz):
        Bp[Jj[e] + 1] += 1
    for k in range(n_cols):
        Bp[k + 1] += Bp[k]
    Bj = np.empty(nz, np.int64)
    Bx = np.empty(nz)
    at = Bp[:-1].copy()
    for a in range(L):
        for e in range(Jp[a], Jp[a + 1]):
            k = Jj[e]
            Bj[at[k]] = a
            Bx[at[k]] = Jx[e]
            at[k] += 1
    sums = np.zeros(L)
    seen = np.zeros(L, np.bool_)
    touched = np.empty(L, np.int64)
    Mp = np.zeros(L + 1, np.int64)
    cap = 4 * L + 16
    Mi = np.empty(cap, np.int64)
    Mx = np.empty(cap)
    mz = 0
    for a in range(L):
        nt = 0
        for e in range(Jp[a], Jp[a + 1]):
            k = Jj[e]
            v = Jx[e]
            for kk in range(Bp[k], Bp[k + 1]):
                b = Bj[kk]
                sums[b] += v * Bx[kk]
                if not seen[b]:
                    seen[b] = True
                    touched[nt] = b
                    nt += 1
        for q in range(1, nt):  # insertion sort: a label has a few neighbours
            b = touched[q]
            x = q - 1
            while x >= 0 and touched[x] > b:
                touched[x + 1] = touched[x]
                x -= 1
            touched[x + 1] = b
        if mz + nt > cap:
            cap = 2 * (mz + nt)
            Mi2 = np.empty(cap, np.int64)
            Mx2 = np.empty(cap)
            Mi2[:mz] = Mi[:mz]
            Mx2[:mz] = Mx[:mz]
            Mi, Mx = Mi2, Mx2
        for q in range(nt):
            b = touched[q]
            if sums[b] != 0:
                Mi[mz] = b
                Mx[mz] = sums[b]
                mz += 1
            sums[b] = 0.0
            seen[b] = False
        Mp[a + 1] = mz
    return Mp, Mi[:mz].copy(), Mx[:mz].copy(), Jp, Jj[:nz].copy(), Jx[:nz].copy()


def transposed_times(Jp, Jj, Jx, y, n_cols):
    """Jᵀ y for J in CSR, summed in scipy's order (``J.T @ y``: row after row of J)."""
    out = np.zeros(n_cols)
    for a in range(Jp.shape[0] - 1):
        for e in range(Jp[a], Jp[a + 1]):
            out[Jj[e]] += Jx[e] * y[a]
    return out


def label_areas(verts, segs, kind, ranks, bord, sign, area):
    """Add to ``area`` like `_areas.label_areas` (the same sums in the same order): each
    interface segment's cross product to its left label, its opposite to its right label, then
    each border segment's, signed, to the label inside."""
    S = segs.shape[0]
    cr = np.empty(S)
    for s in range(S):
        a0 = verts[segs[s, 0], 0]
        a1 = verts[segs[s, 0], 1]
        b0 = verts[segs[s, 1], 0]
        b1 = verts[segs[s, 1], 1]
        cr[s] = 0.5 * (a0 * b1 - a1 * b0)
    for s in range(S):
        if kind[s] == 0:
            area[ranks[s, 0]] += cr[s]
    for s in range(S):
        if kind[s] == 0:
            area[ranks[s, 1]] += -cr[s]
    for q in range(bord.shape[0]):
        s = bord[q]
        area[ranks[s, 0]] += sign[q] * cr[s]


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helpers they call first, shared with
    `_checks_kernels`)."""
    global _point_segment_jit, _worst_jit
    _point_segment_jit = jit(_ck._point_segment)
    _worst_jit = jit(_ck._worst)
    return {
        "room": jit(room),
        "centres_within": jit(centres_within),
        "jacobian_structure": jit(jacobian_structure),
        "normal": jit(normal),
        "transposed_times": jit(transposed_times),
        "label_areas": jit(label_areas),
        "jacobian_values": jit(jacobian_values),
    }


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    one = np.ones(1, np.int64)
    levels = np.array([0.25, 0.15, 0.08, 0.04, 0.015])
    K["room"](pos, np.zeros((3, 3, 2)), one - 1, one + 1, 0.9, levels, ras, one, one - 1,
              np.array([0.25, 0.1, 0.04]), np.zeros(1))  # fmt: skip
    segs = np.array([[0, 2]], np.int64)
    K["centres_within"](pos, segs, np.array([0.1]), np.zeros(1, bool))
    rows = np.array([0, 1, 0, 1], np.int64)
    cols = np.array([1, 1, 0, 1], np.int64)
    order, first, indices, indptr = K["jacobian_structure"](rows, cols, 2)
    data = np.add.reduceat(np.array([1.0, 2.0, 3.0, 4.0])[order], first)
    segs = np.array([[0, 1]], np.int64)
    K["jacobian_values"](pos, segs, np.arange(8), np.array([0, 2, 4, 6]), np.zeros(4))
    Mp, Mi, Mx, Jp, Jj, Jx = K["normal"](indptr, indices, data, np.ones(2), 2)
    K["transposed_times"](Jp, Jj, Jx, np.ones(2), 2)
    kind = np.array([0, 1], np.int8)
    K["label_areas"](pos, np.array([[0, 1], [1, 2]], np.int64), kind, np.zeros((2, 2), np.int64),
                     np.ones(1, np.int64), np.ones(1), np.zeros(1))  # fmt: skip
