"""Compiled part of `_points`: the hit-and-run walks."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def walk(
    rng,
    inside,
    dist,
    thin_mask,
    theta,
    beta,
    factor,
    vs,
    n_walkers,
    max_fail,
    grid_cell,
    out,
    out_thin,
    n_out,
    cell_pts,
    gdims,
):
    """Hit-and-run walks in the voxels where inside is True (one label); see `_points`."""
    P, R, C = inside.shape
    # starting points: random voxels of the label
    idx = np.flatnonzero(inside.ravel())
    if idx.shape[0] == 0:
        return n_out
    step = 0.5 * min(vs[0], min(vs[1], vs[2]))
    for _ in range(n_walkers):
        v = idx[rng.integers(0, idx.shape[0])]
        x0 = (v // (R * C)) * vs[0]
        x1 = ((v // C) % R) * vs[1]
        x2 = (v % C) * vs[2]
        fails = 0
        while fails < max_fail:
            # direction uniform on the sphere
            d0 = rng.normal()
            d1 = rng.normal()
            d2 = rng.normal()
            nd = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            if nd == 0:
                continue
            d0 /= nd
            d1 /= nd
            d2 /= nd
            # the chord through x: march both ways while inside
            t_hi = 0.0
            while True:
                t = t_hi + step
                i = int(round((x0 + t * d0) / vs[0]))
                j = int(round((x1 + t * d1) / vs[1]))
                k = int(round((x2 + t * d2) / vs[2]))
                if i < 0 or j < 0 or k < 0 or i >= P or j >= R or k >= C or not inside[i, j, k]:
                    break
                t_hi = t
            t_lo = 0.0
            while True:
                t = t_lo - step
                i = int(round((x0 + t * d0) / vs[0]))
                j = int(round((x1 + t * d1) / vs[1]))
                k = int(round((x2 + t * d2) / vs[2]))
                if i < 0 or j < 0 or k < 0 or i >= P or j >= R or k >= C or not inside[i, j, k]:
                    break
                t_lo = t
            t = t_lo + (t_hi - t_lo) * rng.random()
            x0 += t * d0
            x1 += t * d1
            x2 += t * d2
            i = int(round(x0 / vs[0]))
            j = int(round(x1 / vs[1]))
            k = int(round(x2 / vs[2]))
            if i < 0 or j < 0 or k < 0 or i >= P or j >= R or k >= C or not inside[i, j, k]:
                fails += 1
                continue
            th = thin_mask[i, j, k]
            sp = theta / factor if th else theta
            if dist[i, j, k] < beta * sp:
                fails += 1
                continue
            # repulsion against every kept point (the grid is shared by all labels)
            g0 = int((x0 + 0.5 * vs[0]) // grid_cell)
            g1 = int((x1 + 0.5 * vs[1]) // grid_cell)
            g2 = int((x2 + 0.5 * vs[2]) // grid_cell)
            reach = int(math.ceil(theta / grid_cell))
            ok = True
            for a in range(max(g0 - reach, 0), min(g0 + reach, gdims[0] - 1) + 1):
                for b in range(max(g1 - reach, 0), min(g1 + reach, gdims[1] - 1) + 1):
                    for c in range(max(g2 - reach, 0), min(g2 + reach, gdims[2] - 1) + 1):
                        q = cell_pts[(a * gdims[1] + b) * gdims[2] + c]
                        if q < 0:
                            continue
                        e0 = out[q, 0] - x0
                        e1 = out[q, 1] - x1
                        e2 = out[q, 2] - x2
                        lim = theta / factor if (out_thin[q] or th) else theta
                        if e0 * e0 + e1 * e1 + e2 * e2 < lim * lim:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            cell = (g0 * gdims[1] + g1) * gdims[2] + g2
            if not ok or cell_pts[cell] >= 0 or n_out >= out.shape[0]:
                fails += 1
                continue
            out[n_out, 0] = x0
            out[n_out, 1] = x1
            out[n_out, 2] = x2
            out_thin[n_out] = th
            cell_pts[cell] = n_out
            n_out += 1
            fails = 0
    return n_out
