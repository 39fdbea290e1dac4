"""Compiled set-up of the simplification: vertex types and the chains of the curves."""

from __future__ import annotations

import numpy as np
from numba import njit

FREE, CURVE, FIXED = 0, 1, 2


@njit(cache=True)
def _find(par, i):
    while par[i] != i:
        par[i] = par[par[i]]
        i = par[i]
    return i


@njit(cache=True)
def vertex_types(tri, pid, n, nfeat, fa, fb):
    """FREE: inside one patch, its star a disc. CURVE: on two feature edges, every patch at it a
    fan from one to the other. FIXED: the rest (curve ends, junctions, pinches)."""
    T = tri.shape[0]
    cnt = np.zeros(n + 1, np.int64)
    for t in range(T):
        for k in range(3):
            cnt[tri[t, k] + 1] += 1
    for i in range(n):
        cnt[i + 1] += cnt[i]
    inc = np.empty(3 * T, np.int64)
    fill = cnt[:-1].copy()
    for t in range(T):
        for k in range(3):
            v = tri[t, k]
            inc[fill[v]] = t
            fill[v] += 1
    # feature neighbours
    fc = np.zeros(n + 1, np.int64)
    for i in range(fa.shape[0]):
        fc[fa[i] + 1] += 1
        fc[fb[i] + 1] += 1
    for i in range(n):
        fc[i + 1] += fc[i]
    fnb = np.empty(2 * fa.shape[0], np.int64)
    ff = fc[:-1].copy()
    for i in range(fa.shape[0]):
        fnb[ff[fa[i]]] = fb[i]
        ff[fa[i]] += 1
        fnb[ff[fb[i]]] = fa[i]
        ff[fb[i]] += 1
    out = np.full(n, FIXED, np.int8)
    loc = np.empty(256, np.int64)
    par = np.empty(256, np.int64)
    deg = np.empty(256, np.int64)
    for v in range(n):
        s0, s1 = cnt[v], cnt[v + 1]
        m = s1 - s0
        if m == 0 or m > 100:
            continue
        if nfeat[v] != 0 and nfeat[v] != 2:
            continue
        x1 = -1
        x2 = -1
        if nfeat[v] == 2:
            x1 = fnb[fc[v]]
            x2 = fnb[fc[v] + 1]
        # patches at v
        good = True
        npatch = 0
        for i in range(s0, s1):
            p = pid[inc[i]]
            first = True
            for j in range(s0, i):
                if pid[inc[j]] == p:
                    first = False
                    break
            if not first:
                continue
            npatch += 1
            # link graph of patch p at v
            nl = 0
            ne = 0
            for j in range(s0, s1):
                t = inc[j]
                if pid[t] != p:
                    continue
                ne += 1
                for k in range(3):
                    x = tri[t, k]
                    if x == v:
                        continue
                    seen = False
                    for q in range(nl):
                        if loc[q] == x:
                            seen = True
                    if not seen:
                        loc[nl] = x
                        nl += 1
            for q in range(nl):
                par[q] = q
                deg[q] = 0
            for j in range(s0, s1):
                t = inc[j]
                if pid[t] != p:
                    continue
                a = -1
                b = -1
                for k in range(3):
                    x = tri[t, k]
                    if x == v:
                        continue
                    for q in range(nl):
                        if loc[q] == x:
                            if a < 0:
                                a = q
                            else:
                                b = q
                if a < 0 or b < 0:
                    good = False
                    break
                deg[a] += 1
                deg[b] += 1
                ra = _find(par, a)
                rb = _find(par, b)
                par[ra] = rb
            if not good:
                break
            root = _find(par, 0)
            for q in range(nl):
                if _find(par, q) != root:
                    good = False
            if nfeat[v] == 0:
                if nl != ne:
                    good = False
                for q in range(nl):
                    if deg[q] != 2:
                        good = False
            else:
                if nl != ne + 1:
                    good = False
                for q in range(nl):
                    end = loc[q] == x1 or loc[q] == x2
                    if (deg[q] == 1) != end or deg[q] > 2:
                        good = False
            if not good:
                break
        if not good:
            continue
        if nfeat[v] == 0 and npatch == 1:
            out[v] = FREE
        elif nfeat[v] == 2:
            out[v] = CURVE
    return out


@njit(cache=True)
def _walk(f, x, vtype, start, nb, visited, cnb, vchain, vcpos, chain_verts, nv, h):
    """Follow a chain from fixed vertex f through curve vertex x to the next fixed vertex."""
    chain_verts[nv] = f
    nv += 1
    prev = f
    cur = x
    i = 1
    while vtype[cur] == 1:
        visited[cur] = True
        chain_verts[nv] = cur
        nv += 1
        vchain[cur] = h
        vcpos[cur] = i
        cnb[cur, 0] = prev
        nxt = -1
        for e in range(start[cur], start[cur + 1]):
            if nb[e] != prev:
                nxt = nb[e]
        if nxt < 0:
            nxt = prev
        cnb[cur, 1] = nxt
        prev = cur
        cur = nxt
        i += 1
    chain_verts[nv] = cur
    nv += 1
    return nv


@njit(cache=True)
def trace_chains(vtype, start, nb, n):
    cnb = np.full((n, 2), -1, np.int64)
    vchain = np.full(n, -1, np.int64)
    vcpos = np.full(n, -1, np.int64)
    visited = np.zeros(n, np.bool_)
    # closed loops of curve vertices: three of their vertices become fixed
    for v in range(n):
        if vtype[v] != 1 or visited[v]:
            continue
        # is it on a loop? walk one way until a fixed vertex or back to v
        prev = -1
        cur = v
        length = 0
        loop = False
        while True:
            visited[cur] = True
            length += 1
            nxt = -1
            for e in range(start[cur], start[cur + 1]):
                if nb[e] != prev:
                    nxt = nb[e]
                    break
            if nxt < 0 or vtype[nxt] != 1:
                break
            if nxt == v:
                loop = True
                break
            prev = cur
            cur = nxt
        if loop:
            prev = -1
            cur = v
            for i in range(length):
                if i == 0 or i == length // 3 or i == (2 * length) // 3:
                    vtype[cur] = 2
                nxt = -1
                for e in range(start[cur], start[cur + 1]):
                    if nb[e] != prev:
                        nxt = nb[e]
                        break
                prev = cur
                cur = nxt
    visited[:] = False
    chain_start = np.empty(nb.shape[0] + 2, np.int64)
    chain_verts = np.empty(nb.shape[0] + 2 * n + 2, np.int64)
    h = 0
    nv = 0
    for f in range(n):
        if vtype[f] == 1:
            continue
        for e in range(start[f], start[f + 1]):
            x = nb[e]
            if vtype[x] != 1 or visited[x]:
                continue
            chain_start[h] = nv
            nv = _walk(f, x, vtype, start, nb, visited, cnb, vchain, vcpos, chain_verts, nv, h)
            h += 1
    chain_start[h] = nv
    return cnb, vchain, vcpos, chain_start[: h + 1], chain_verts[:nv]
