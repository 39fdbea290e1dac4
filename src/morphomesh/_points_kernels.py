"""Compiled twins (numba) of the steps of `_points.hit_and_run`: the walks and the repulsion;
registered in `_kernels`."""

from __future__ import annotations

import math

import numpy as np


def walk_bounds(x, u, lo0, lo1, hi0, hi1, tmin, tmax):
    """`points.hit_and_run`: the stretch [tmin, tmax] of each walker's line x + t·u inside the
    image rectangle [lo, hi] (a direction component under 1e-12 does not bound it)."""
    for i in range(x.shape[0]):
        t_lo = -math.inf
        t_hi = math.inf
        for d in range(2):
            ud = u[i, d]
            if abs(ud) < 1e-12:
                continue
            ta = ((lo0 if d == 0 else lo1) - x[i, d]) / ud
            tb = ((hi0 if d == 0 else hi1) - x[i, d]) / ud
            t_lo = max(t_lo, min(ta, tb))
            t_hi = min(t_hi, max(ta, tb))
        tmin[i] = t_lo
        tmax[i] = t_hi


def walk_step(x, u, t, region, lab, w_lab, use_lab, moved, cand):
    """`points.hit_and_run`: each walker moves to its first try x + t·u (of t's row) whose
    pixel lies in `region` (and in its own label with `use_lab`), else stays; `moved` says
    which moved and `cand` gets their new places, in walker order. Returns how many."""
    H, W = region.shape
    n = 0
    for i in range(x.shape[0]):
        moved[i] = False
        for k in range(t.shape[1]):
            y0 = x[i, 0] + t[i, k] * u[i, 0]
            y1 = x[i, 1] + t[i, k] * u[i, 1]
            yi = min(max(int(np.rint(y0)), 0), H - 1)
            yj = min(max(int(np.rint(y1)), 0), W - 1)
            if region[yi, yj] and (not use_lab or lab[yi, yj] == w_lab[i]):
                x[i, 0] = y0
                x[i, 1] = y1
                moved[i] = True
                cand[n, 0] = y0
                cand[n, 1] = y1
                n += 1
                break
    return n


def repulse(
    cand, r, ad, a_starts, a_pts, a_gw, a_cell, grid, cell, kk, kept_pts, kept_r, n_kept,
    b_head, b_next, theta, acc,
):  # fmt: skip
    """One batch of `points._repulse`; the kept candidates are appended to the kept points.

    Returns the number kept; their indices are ``acc[:n]``.
    """
    C = cand.shape[0]
    gh, gw = grid.shape
    a_gh = (a_starts.shape[0] - 1) // a_gw
    bh, bw = b_head.shape
    surv = np.empty(C, np.int64)
    n_surv = 0
    for c in range(C):
        x0 = cand[c, 0]
        x1 = cand[c, 1]
        rc = r[c]
        bad = False
        ai = int(math.floor((x0 + 0.5) / a_cell))
        aj = int(math.floor((x1 + 0.5) / a_cell))
        for di in range(-1, 2):
            for dj in range(-1, 2):
                ii = ai + di
                jj = aj + dj
                if bad or ii < 0 or ii >= a_gh or jj < 0 or jj >= a_gw:
                    continue
                cid = ii * a_gw + jj
                for q in range(a_starts[cid], a_starts[cid + 1]):
                    er = a_pts[q, 0] - x0
                    ec = a_pts[q, 1] - x1
                    if math.sqrt(er * er + ec * ec) < ad[c]:
                        bad = True
                        break
        if bad:
            continue
        if n_kept > 0:
            gi = int(math.floor((x0 + 0.5) / cell))
            gj = int(math.floor((x1 + 0.5) / cell))
            for di in range(-kk, kk + 1):
                for dj in range(-kk, kk + 1):
                    ii = min(max(gi + di, 0), gh - 1)
                    jj = min(max(gj + dj, 0), gw - 1)
                    p = grid[ii, jj]
                    if p >= 0:
                        er = kept_pts[p, 0] - x0
                        ec = kept_pts[p, 1] - x1
                        if math.sqrt(er * er + ec * ec) < min(rc, kept_r[p]):
                            bad = True
        if bad:
            continue
        surv[n_surv] = c
        n_surv += 1
    n_acc = 0
    for s in range(n_surv):
        c = surv[s]
        x0 = cand[c, 0]
        x1 = cand[c, 1]
        bi = int(math.floor((x0 + 0.5) / theta))
        bj = int(math.floor((x1 + 0.5) / theta))
        drop = False
        for di in range(-1, 2):
            for dj in range(-1, 2):
                ii = bi + di
                jj = bj + dj
                if ii < 0 or ii >= bh or jj < 0 or jj >= bw:
                    continue
                e = b_head[ii, jj]
                while e >= 0:
                    ce = surv[e]
                    er = cand[ce, 0] - x0
                    ec = cand[ce, 1] - x1
                    if math.sqrt(er * er + ec * ec) < min(r[ce], r[c]):
                        drop = True
                    e = b_next[e]
        b_next[s] = b_head[bi, bj]
        b_head[bi, bj] = s
        if not drop:
            acc[n_acc] = c
            n_acc += 1
    for s in range(n_surv):
        c = surv[s]
        b_head[
            int(math.floor((cand[c, 0] + 0.5) / theta)), int(math.floor((cand[c, 1] + 0.5) / theta))
        ] = -1
    for q in range(n_acc):
        c = acc[q]
        p = n_kept + q
        kept_pts[p, 0] = cand[c, 0]
        kept_pts[p, 1] = cand[c, 1]
        kept_r[p] = r[c]
        grid[
            int(math.floor((cand[c, 0] + 0.5) / cell)), int(math.floor((cand[c, 1] + 0.5) / cell))
        ] = p
    return n_acc


def build(jit) -> dict:
    """This module's kernels, compiled by `jit`."""
    return {"walk_bounds": jit(walk_bounds), "walk_step": jit(walk_step),
            "repulse": jit(repulse)}  # fmt: skip


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    grid = np.full((4, 4), -1, np.int64)
    K["repulse"](np.array([[1.0, 1.0]]), np.array([1.0]), np.array([0.8]), np.zeros(10, np.int64),
                 np.zeros((0, 2)), 3, 1.0, grid, 1.0, 1, np.zeros((4, 2)), np.zeros(4), 0,
                 np.full((4, 4), -1, np.int64), np.full(1, -1, np.int64), 1.0,
                 np.zeros(1, np.int64))  # fmt: skip
    xw, uw = np.zeros((1, 2)), np.ones((1, 2))
    K["walk_bounds"](xw, uw, -0.5, -0.5, 1.5, 1.5, np.zeros(1), np.zeros(1))
    K["walk_step"](xw, uw, np.zeros((1, 2)), np.ones((2, 2), bool), np.zeros((1, 1), np.int64),
                   np.zeros(1, np.int64), False, np.zeros(1, bool), np.zeros((1, 2)))  # fmt: skip
