"""Compiled part of `_rule`: the corner cubes the rule fills."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def find(par, i):
    while par[i] != i:
        par[i] = par[par[i]]
        i = par[i]
    return i


@njit(cache=True)
def corners(q, e0, e1, e2, rings, cell_edges):
    P1, R1, C1 = q.shape[0] - 1, q.shape[1] - 1, q.shape[2] - 1
    n_max = 1024
    out_idx = np.empty(n_max, np.int64)
    out_cells = np.empty((n_max, 8), np.int32)
    n = 0
    b = np.empty(8, np.int32)
    ev = np.empty(6, np.int32)
    par = np.empty(8, np.int64)
    labs = np.empty(8, np.int32)
    for i in range(P1):
        for j in range(R1):
            for k in range(C1):
                same = True
                for c in range(8):
                    b[c] = q[i + (c >> 2), j + ((c >> 1) & 1), k + (c & 1)]
                    if b[c] != b[0]:
                        same = False
                if same:
                    continue
                # the six edges from the corner: (axis, side)
                ev[0] = e0[i - 1, j, k] if i >= 1 else -1
                ev[1] = e0[i, j, k] if i < P1 - 1 else -1
                ev[2] = e1[i, j - 1, k] if j >= 1 else -1
                ev[3] = e1[i, j, k] if j < R1 - 1 else -1
                ev[4] = e2[i, j, k - 1] if k >= 1 else -1
                ev[5] = e2[i, j, k] if k < C1 - 1 else -1
                # groups of each label: faces, then bridged edges
                for c in range(8):
                    par[c] = c
                for c in range(8):
                    for bit in (4, 2, 1):
                        d = c ^ bit
                        if d > c and b[c] == b[d]:
                            ra, rb = find(par, c), find(par, d)
                            par[ra] = rb
                n_bridged = 0
                for t in range(6):
                    if ev[t] >= 0:
                        n_bridged += 1
                        r = rings[t]
                        for h in range(2):
                            if b[r[h]] == ev[t] and b[r[h + 2]] == ev[t]:
                                ra, rb = find(par, r[h]), find(par, r[h + 2])
                                par[ra] = rb
                # labels present (inside), split labels
                n_lab = 0
                for c in range(8):
                    if b[c] < 0:
                        continue
                    seen = False
                    for t in range(n_lab):
                        if labs[t] == b[c]:
                            seen = True
                    if not seen:
                        labs[n_lab] = b[c]
                        n_lab += 1
                best_split = -1
                for t in range(n_lab):
                    root = -1
                    split = False
                    for c in range(8):
                        if b[c] == labs[t]:
                            rc = find(par, c)
                            if root < 0:
                                root = rc
                            elif rc != root:
                                split = True
                    if split and labs[t] > best_split:
                        best_split = labs[t]
                if n_bridged == 0 and best_split < 0:
                    continue
                # the corner label
                v = -1
                if n_bridged > 0:
                    best_count = 0
                    for t in range(6):
                        if ev[t] < 0:
                            continue
                        m = 0
                        for s in range(6):
                            if ev[s] == ev[t]:
                                m += 1
                        if m > best_count or (m == best_count and ev[t] > v):
                            best_count = m
                            v = ev[t]
                elif n_lab == 2:
                    v = labs[0] if labs[0] > labs[1] else labs[1]
                else:
                    v = best_split
                # two opposite tripods: all six bridged by two labels, one per axis each
                tripod = n_bridged == 6
                if tripod:
                    other = -1
                    for t in range(6):
                        if ev[t] != v:
                            if other < 0:
                                other = ev[t]
                            elif ev[t] != other:
                                tripod = False
                    if other < 0:
                        tripod = False
                    if tripod:
                        for a in range(3):
                            if (ev[2 * a] == v) == (ev[2 * a + 1] == v):
                                tripod = False
                if n == n_max:
                    n_max *= 2
                    oi = np.empty(n_max, np.int64)
                    oc = np.empty((n_max, 8), np.int32)
                    oi[:n] = out_idx[:n]
                    oc[:n] = out_cells[:n]
                    out_idx, out_cells = oi, oc
                out_idx[n] = (i * R1 + j) * C1 + k
                for c in range(8):
                    if b[c] < 0:
                        out_cells[n, c] = b[c]
                    elif tripod:
                        ce = cell_edges[c]
                        nv = 0
                        for a in range(3):
                            if ev[ce[a]] == v:
                                nv += 1
                        out_cells[n, c] = v if nv >= 2 else other
                    else:
                        out_cells[n, c] = v
                n += 1
    return out_idx[:n], out_cells[:n]
