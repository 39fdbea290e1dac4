"""Compiled twins (numba) of `_sleeve._reach` and `_sleeve._choose_path`; registered in
`_kernels`."""

from __future__ import annotations

import math

import numpy as np


def _pseudo_angle(x, y):
    den = abs(x) + abs(y)
    p = y / (den if den > 0 else 1.0)
    if x >= 0:
        return p
    return 2.0 - p if y >= 0 else -2.0 - p


_pseudo_angle_jit = _pseudo_angle  # replaced by its compiled version in `build`


def _best_step(pos, valid, cost, base, m, tm, short_weight):
    """The cheapest valid chord m -> m + t (1 <= t <= tm) of the path DP: (its cost, t), with
    ``cost[k - base]`` the cost from candidate k on (t = 1 and inf when none is valid)."""
    best = math.inf
    arg = 1
    for t in range(1, tm + 1):
        if valid[m, t]:
            d0 = pos[m + t, 0] - pos[m, 0]
            d1 = pos[m + t, 1] - pos[m, 1]
            L2 = d0 * d0 + d1 * d1
            c = cost[m + t - base] + (1.0 + short_weight / max(L2, 0.09))
            if c < best:
                best = c
                arg = t
    return best, arg


_best_step_jit = _best_step  # replaced by its compiled version in `build`


def reach(pos, chk, corner, arc, warc, limit, spacing, tol, k_max, margin_c, valid, m0,
                  m1):  # fmt: skip
    """Fill ``valid[m, t]`` like `pslg._reach` (angular sleeve), candidate by candidate, for
    the candidates m0 <= m < m1 (each row on its own: two threads may fill two ranges).

    A check point that the previous step had too (the two half-steps along one pixel edge
    share their pixel centres) narrows the sleeve by the same bounds again, which changes
    nothing: it is skipped. The crack point of a step is mostly the chord's end: its distance
    and pseudo-angle are then the end's."""
    pa = _pseudo_angle_jit
    max_steps = valid.shape[1] - 1
    for m in range(m0, m1):
        valid[m, 1] = True
        lim = limit[m]
        if lim <= m + 1:
            continue
        p00 = pos[m, 0]
        p01 = pos[m, 1]
        r0 = pos[m + 1, 0] - p00
        r1 = pos[m + 1, 1] - p01
        nr = math.sqrt(r0 * r0 + r1 * r1)
        r0 = r0 / nr
        r1 = r1 / nr
        lo = -2.0
        hi = 2.0
        reach_far = 0.0
        for t in range(1, max_steps + 1):
            seg = m + t - 1
            j = m + t
            end_x = 0.0
            end_y = 0.0
            end_rho = -1.0  # the chord end's x, y and distance, when the crack point is it
            for c in range(3):
                if (
                    c < 2
                    and t > 1
                    and chk[seg, c, 0] == chk[seg - 1, c, 0]
                    and chk[seg, c, 1] == chk[seg - 1, c, 1]
                    and corner[seg, c] == corner[seg - 1, c]
                ):
                    continue  # the same pixel centre as the previous step: the same bounds
                v0 = chk[seg, c, 0] - p00
                v1 = chk[seg, c, 1] - p01
                x = r0 * v0 + r1 * v1
                y = r0 * v1 - r1 * v0
                rho = math.sqrt(v0 * v0 + v1 * v1)
                if c == 2 and chk[seg, 2, 0] == pos[j, 0] and chk[seg, 2, 1] == pos[j, 1]:
                    end_x = x
                    end_y = y
                    end_rho = rho
                far = rho > tol
                if far:
                    sn = tol / rho
                    cs = math.sqrt(max(1.0 - sn * sn, 0.0))
                    if c != 1:
                        xr = x * cs + y * sn
                        yr = y * cs - x * sn
                        if not (y < 0 and yr >= 0):
                            lo = max(lo, pa(xr, yr))
                    if c != 0:
                        xr = x * cs - y * sn
                        yr = y * cs + x * sn
                        if not (y >= 0 and yr < 0):
                            hi = min(hi, pa(xr, yr))
                if c != 2 and rho > 1e-12:
                    sm = min(margin_c / (rho if rho > 0 else 1.0), 1.0) if corner[seg, c] else 0.0
                    if sm == 0.0:  # no margin: the centre's own direction (±0 aside)
                        if c == 0:
                            hi = min(hi, pa(x, y))
                        else:
                            lo = max(lo, pa(x, y))
                    else:
                        cm = math.sqrt(max(1.0 - sm * sm, 0.0))
                        if c == 0:
                            xr = x * cm + y * sm
                            yr = y * cm - x * sm
                            if y < 0 and yr >= 0:
                                hi = -math.inf
                            else:
                                hi = min(hi, pa(xr, yr))
                        else:
                            xr = x * cm - y * sm
                            yr = y * cm + x * sm
                            if y >= 0 and yr < 0:
                                lo = math.inf
                            else:
                                lo = max(lo, pa(xr, yr))
                reach_far = max(reach_far, rho - tol)
            if end_rho >= 0:
                L = end_rho
                th = pa(end_x, end_y)
            else:
                w0 = pos[j, 0] - p00
                w1 = pos[j, 1] - p01
                L = math.sqrt(w0 * w0 + w1 * w1)
                th = pa(r0 * w0 + r1 * w1, r0 * w1 - r1 * w0)
            if (
                th >= lo - 1e-9
                and th <= hi + 1e-9
                and L >= reach_far
                and L > 0
                and arc[j] - arc[m] <= k_max * L + 1e-9
                and warc[j] - warc[m] <= spacing + 1e-9
                and j <= lim
            ):
                valid[m, t] = True
            if not (lo <= hi + 1e-9 and j < lim and warc[j] - warc[m] < spacing):
                break


def path(pos, valid, end, mandatory, short_weight, choice):
    """Fill ``choice`` like `pslg._choose_path`, from the last candidate back to the first."""
    step = _best_step_jit
    n, T = valid.shape
    cost = np.zeros(n)
    for m in range(n - 1, -1, -1):
        choice[m] = m
        kk = end[m] - m
        if kk <= 0:
            continue
        best, arg = step(pos, valid, cost, 0, m, min(T - 1, kk), short_weight)
        choice[m] = m + arg
        cost[m] = 0.0 if mandatory[m] else best


def path_sections(pos, valid, end, mandatory, short_weight, starts, choice, keep):
    """`path` again on the sections that begin at the mandatory candidates `starts` alone (the
    others keep their ``choice``), then ``keep`` along them: the candidates the path from each
    start reaches before the section's end."""
    step = _best_step_jit
    T = valid.shape[1]
    for q in range(starts.shape[0]):
        s = starts[q]
        e = end[s]
        cost = np.zeros(e - s + 1)  # cost[e] is 0: a mandatory point (or the chain's last)
        for m in range(e - 1, s - 1, -1):
            best, arg = step(pos, valid, cost, s, m, min(T - 1, e - m), short_weight)
            choice[m] = m + arg
            cost[m - s] = 0.0 if mandatory[m] else best
        for m in range(s + 1, e):
            keep[m] = False
        m = s
        while m < e:
            m = choice[m]
            keep[m] = True


def walk(nxt, starts, mark):
    """Mark every index reached from `starts` by following `nxt` (`_sleeve._path`), each path
    walked to its end (an index that is its own next)."""
    for q in range(starts.shape[0]):
        m = starts[q]
        mark[m] = True
        while nxt[m] != m:
            m = nxt[m]
            mark[m] = True


def build(jit) -> dict:
    """This module's kernels, compiled by `jit` (the helper they call first)."""
    global _pseudo_angle_jit, _best_step_jit
    _pseudo_angle_jit = jit(_pseudo_angle)
    _best_step_jit = jit(_best_step)
    return {
        "reach": jit(reach),
        "path": jit(path),
        "path_sections": jit(path_sections),
        "walk": jit(walk),
    }


def smoke(K: dict) -> None:
    """Call the kernels once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    valid = np.zeros((3, 4), bool)
    lim = np.array([2, 2, 2], np.int64)
    arc = np.array([0.0, 1.0, 2.0])
    K["reach"](pos, np.zeros((3, 3, 2)), np.zeros((3, 2), bool), arc, arc, lim, 1.0, 0.9, 3.0,
               0.04, valid, 0, 3)  # fmt: skip
    choice = np.zeros(3, np.int64)
    mand = np.array([True, False, True])
    K["path"](pos, valid, lim, mand, 0.5, choice)
    K["path_sections"](pos, valid, lim, mand, 0.5, np.zeros(1, np.int64), choice,
                       np.ones(3, bool))  # fmt: skip
    K["walk"](choice, np.zeros(1, np.int64), np.zeros(3, bool))
