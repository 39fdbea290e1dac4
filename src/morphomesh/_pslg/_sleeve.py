"""Valid chords by angular sleeves for all candidate starts at once, then the cheapest path
(§2.5–2.6)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._kernels import kernels

_CORNER_MARGIN = 0.04

if TYPE_CHECKING:
    from ._candidates import _Dense


_SHORT_WEIGHT = 0.5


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


#: From this many candidates on, the compiled sleeve scan runs in two threads.
PARALLEL_CANDIDATES = 1 << 16


def _reach(d: _Dense, spacing: float, tol: float, k_max: float,
           limit: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """(n, T) bool: ``valid[m, t]`` when candidate m may be joined to m + t by one chord.

    Each check point q at distance ρ from m allows the chord directions within asin(tol/ρ) of
    the direction of q (the two tangents to the disc of radius tol around q); a pixel centre
    must also stay on its own side, which halves its interval (with a margin at corner pixels).
    The intersection of the intervals of all the steps the chord replaces is updated as the
    chord grows, so the whole scan costs O(n · λ). Directions are compared by a pseudo-angle
    measured from the first step, and the tangents come from rotations by sin = tol/ρ, so the
    scan needs no trigonometry. Chords are checked exactly afterwards; the sleeve only
    proposes them. With numba installed a compiled kernel does the same arithmetic. `limit` is
    `_section_end(d)`, if the caller has it.
    """
    n = len(d.pos)
    if limit is None:
        limit = _section_end(d)
    max_steps = int(np.ceil(2.0 * spacing)) + 2
    valid = np.zeros((n, max_steps + 1), bool)
    valid[:, 1] = True
    K = kernels(4 * n)
    if K is not None and n:
        args = (d.pos, d.chk, d.corner, d.arc, d.warc, limit, float(spacing), float(tol),
                float(k_max), _CORNER_MARGIN, valid)  # fmt: skip
        _reach_compiled(K["reach"], args, n)
    else:
        _reach_numpy(d, limit, spacing, tol, k_max, valid)
    return valid


def _reach_compiled(reach, args, n: int) -> None:
    """The compiled scan (``reach``, see `_sleeve_kernels`) of the `n` candidates: each
    candidate's row on its own, so from `PARALLEL_CANDIDATES` on two halves side by side (the
    kernel releases the GIL)."""
    if n < PARALLEL_CANDIDATES:
        reach(*args, 0, n)
        return
    from .._kernels import ContextPool

    half = n // 2
    with ContextPool(max_workers=1) as pool:
        other = pool.submit(reach, *args, half, n)
        reach(*args, 0, half)
        other.result()


def _reach_numpy(d: _Dense, limit, spacing: float, tol: float, k_max: float, valid) -> None:
    """The scan in numpy, into `valid`: every candidate at once, one chord length t at a time,
    dropping the candidates whose sleeve has closed."""
    n = len(d.pos)
    max_steps = valid.shape[1] - 1
    alive = np.flatnonzero(limit > np.arange(n) + 1)
    if len(alive) == 0:
        return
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
            lo, hi, reach_far = _narrowed(d, seg, c, p0, r0, r1, lo, hi, reach_far, tol)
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


def _narrowed(d: _Dense, seg, c: int, p0, r0, r1, lo, hi, reach_far, tol: float):
    """The sleeves [lo, hi] (pseudo-angles from the first step r) narrowed by check point c of
    step `seg` (0: the X centre, 1: the Xᶜ centre, 2: the crack point), and the farthest reach
    of the check points so far."""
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
    return lo, hi, np.maximum(reach_far, rho - tol)


def _choose_path(d: _Dense, valid: np.ndarray, short_weight: float = _SHORT_WEIGHT,
                 end: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """For each candidate, the next vertex on the cheapest path to the next mandatory point.

    A path costs 1 per segment plus ``short_weight / L²`` for a segment of length L (clipped at
    0.3 px): the fewest vertices first, then no needlessly short segments, whose small
    triangles Triangle's quality refinement would have to grade away with Steiner points.
    Chords never pass a mandatory point, so the sections between them are independent; the
    dynamic programme runs on all of them at once, one distance-to-the-section-end at a time
    (sections are at most `_candidates._MAX_SECTION` candidates long). Ties go to the shorter chord.
    `end` is `_section_end(d)`, if the caller has it.
    """
    n, T = valid.shape
    idx = np.arange(n)
    choice = idx.copy()
    if n == 0:
        return choice
    if end is None:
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


def _kept_on_paths(d: _Dense, valid: np.ndarray, paths: dict) -> np.ndarray:
    """(n,) bool: the candidates on the cheapest paths (`_choose_path`, `_path`).

    `paths` keeps what the last call found (each candidate's next vertex and the kept
    candidates) and, under ``'changed'``, the rows of `valid` changed since: the sections
    between mandatory points are independent, so only those holding a changed row are chosen
    again (compiled; the numpy code chooses every section again), which gives the same paths.
    """
    n = len(d.pos)
    if "end" not in paths:
        paths["end"] = _section_end(d)
    if "mandatory" not in paths:
        paths["mandatory"] = np.flatnonzero(d.mandatory)
    end = paths["end"]
    changed = paths.pop("changed", None)
    K = kernels(n)
    if "choice" in paths and changed is not None and K is not None:
        rows = np.unique(np.concatenate(changed)) if changed else np.zeros(0, np.int64)
        mand = paths["mandatory"]
        starts = np.unique(mand[np.searchsorted(mand, rows, side="right") - 1])
        choice, keep = paths["choice"], paths["keep"]
        if len(starts):
            K["path_sections"](d.pos, valid, end, d.mandatory, float(_SHORT_WEIGHT), starts,
                               choice, keep)  # fmt: skip
    else:
        choice = _choose_path(d, valid, end=end)
        if K is not None:
            keep = np.zeros(n, bool)
            K["walk"](choice, d.offsets[:-1], keep)
        else:
            keep = _path(choice, d.offsets[:-1])
    paths["choice"], paths["keep"], paths["changed"] = choice, keep, []
    return keep.copy()
