"""Optional compiled kernels (numba) for the loops the numpy code runs as many small steps.

- ``reach``: the PSLG's angular sleeve (`pslg._reach`);
- ``path``: the PSLG's cheapest-path search (`pslg._choose_path`);
- ``far``: the exact far-from-centres check of the chosen chords (`pslg._far_from_centres`);
- ``repulse``: the repulsion tests of one hit-and-run batch (`points._repulse`);
- ``walk_bounds``, ``walk_step``: one step of the hit-and-run walks, around numpy's draws
  (`points.hit_and_run`);
- ``smooth``: one round of guarded smoothing (`triangulate._smooth`);
- ``sample_segments``: points every h along segments (`_geometry.sample_segments`);
- ``coarsen_round``: one round of vertex removal (`_coarsen._round`);
- ``near_segments``, ``near_crack``: the fidelity report's exact distances to the mesh's phase
  boundary and to the inter-pixel boundary (`metrics._NearSegments`, `metrics._NearCrack`);
- ``near_pair_segments``, ``near_pair_centres``: the same per pair of labels, and the distance
  to a label's contour pixel centres along a neighbour (`metrics._PairSegments`,
  `_centres.near_centre_distance`);
- ``near_lists``, ``group_cells``: the (pixel, segment) pairs of `metrics._NearSegments`'
  per-pixel lists, and the lists grouped by pixel (a counting sort);
- ``sweep_rows``: the label and component along each pixel row between its crossings of the
  interfaces (`metrics._sweep_pixel_ranks`);
- ``quality``, ``edge_order``, ``edge_groups``: the report's smallest angle, radius ratio and
  area of every triangle, and the triangles' edges sorted and grouped (`metrics._quality`,
  `metrics.edge_table`);
- ``near_two_centres``: ``near_pair_centres`` for the two labels of an interface at once
  (`metrics._BinaryInterface`);
- ``components``: connected components of a graph given by its edges, numbered as scipy
  numbers them (`metrics._triangle_components`);
- ``image_components``: the components of every label of an image under the saddle rule,
  numbered as the numpy code numbers them (`metrics._image_components`).

The vectorised numpy versions are the reference; the kernels do the same arithmetic in the same
order, one item at a time, and give the same results (tested, bit for bit). They are used when
numba is installed (``pip install morphomesh[fast]``) unless ``MORPHOMESH_NO_NUMBA`` is set.
Numba is imported and the kernels compiled on first use only (cached on disk afterwards), so
``import morphomesh`` stays light.
"""

from __future__ import annotations

import math
import os
import threading
import warnings
from contextlib import contextmanager

import numpy as np

_KERNELS: dict | None = None
_TRIED = False
_LOCK = threading.Lock()


#: Below this much work (items the kernel would loop over) numba is not loaded for it: the numpy
#: code is as fast there, and importing numba and its cached kernels costs about 0.8 s once per
#: process (the first compilation, about 4 s, happens once per installation).
MIN_WORK = 20_000


#: Images smaller than this (pixels) do not load numba either: loading it costs more than the
#: numpy code loses on them (a 328×400 mask from the command line: 1.2 s instead of 1.9 s);
#: once loaded (a larger image earlier in the process) the kernels serve every size.
MIN_IMAGE_PIXELS = 1 << 21

_IMAGE_HINT: list = [None]


@contextmanager
def image_hint(n_pixels: int):
    """Inside the block, the pipeline is working on an image of `n_pixels` (a speed hint only:
    both versions give the same results)."""
    saved = _IMAGE_HINT[0]
    _IMAGE_HINT[0] = int(n_pixels)
    try:
        yield
    finally:
        _IMAGE_HINT[0] = saved


def kernels(work: int | None = None) -> dict | None:
    """The compiled kernels, or None when numba is missing or disabled.

    With `work` under `MIN_WORK`, or inside `image_hint` for an image under `MIN_IMAGE_PIXELS`,
    they are returned only if already loaded; both versions give the same results, so the
    choice only changes the time.
    """
    if _TRIED:
        return _KERNELS
    if work is not None and work < MIN_WORK:
        return None
    if _IMAGE_HINT[0] is not None and _IMAGE_HINT[0] < MIN_IMAGE_PIXELS:
        return None
    with _LOCK:  # the two phases' threads may ask at the same time
        if not _TRIED:
            _load()
    return _KERNELS


def _load() -> None:
    global _KERNELS, _TRIED
    try:
        if os.environ.get("MORPHOMESH_NO_NUMBA"):
            return
        try:
            import numba
        except ImportError:
            return
        try:
            try:
                built = _build(numba, cache=True)
            except RuntimeError:  # no writable cache location: compile in memory
                built = _build(numba, cache=False)
            _smoke(built)
        except Exception as exc:  # a numba that cannot compile them: the numpy code runs
            warnings.warn(
                f"morphomesh: numba kernels unavailable ({type(exc).__name__}: {exc}); "
                "using the numpy code (same results, slower)",
                RuntimeWarning,
                stacklevel=3,
            )
            return
        _KERNELS = built
    finally:
        _TRIED = True


def _smoke(K: dict) -> None:
    """Call every kernel once on tiny inputs of the types the stages pass (compiles them)."""
    pos = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]])
    valid = np.zeros((3, 4), bool)
    lim = np.array([2, 2, 2], np.int64)
    arc = np.array([0.0, 1.0, 2.0])
    K["reach"](pos, np.zeros((3, 3, 2)), np.zeros((3, 2), bool), arc, arc, lim, 1.0, 0.9, 3.0,
               0.04, valid, 0, 3)  # fmt: skip
    choice = np.zeros(3, np.int64)
    K["path"](pos, valid, lim, np.array([True, False, True]), 0.5, choice)
    out = np.zeros(1, bool)
    ras = np.zeros((3, 3), np.int32)
    ras[1:] = 1
    one = np.ones(1, np.int64)
    K["far"](pos[:1], pos[2:], ras, one, one - 1, np.array([0.25, 0.1, 0.04]), 1.0, out)
    pts = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0], [1.0, 1.0]])
    tri = np.array([[0, 1, 2], [1, 3, 2]], np.int64)
    K["smooth"](pts, tri, tri.ravel(), tri[:, [1, 2, 0]].ravel(), np.zeros(4, bool),
                np.ones(4, np.int64), np.float64(0.88), np.zeros((4, 2)))  # fmt: skip
    grid = np.full((4, 4), -1, np.int64)
    K["repulse"](np.array([[1.0, 1.0]]), np.array([1.0]), np.array([0.8]), np.zeros(10, np.int64),
                 np.zeros((0, 2)), 3, 1.0, grid, 1.0, 1, np.zeros((4, 2)), np.zeros(4), 0,
                 np.full((4, 4), -1, np.int64), np.full(1, -1, np.int64), 1.0,
                 np.zeros(1, np.int64))  # fmt: skip
    d = np.zeros(1)
    K["near_segments"](pos[:1], pos[:1], pos[1:2], np.zeros(2, np.int64), np.zeros(0, np.int64),
                       np.zeros(1, np.int64), d)  # fmt: skip
    K["near_crack"](pos[:1], np.ones((2, 3), bool), np.ones((3, 2), bool), d)
    z = np.zeros(1, np.int64)
    K["near_pair_segments"](pos[:1], z, pos[:1], pos[1:2], z, np.zeros(2, np.int64),
                            np.zeros(0, np.int64), z, d)  # fmt: skip
    K["near_pair_centres"](pos[:1], ras, z, z + 1, d)
    K["near_two_centres"](pos[:1], ras, 0, 1, d, d.copy())
    K["components"](2, z, z + 1, np.zeros(2, np.int32))
    ns = np.array([2], np.int64)
    K["sample_segments"](pos[:1], pos[1:2], ns, np.zeros((2, 2)), np.zeros(2, np.int64))
    no = np.zeros(4, bool)
    K["coarsen_round"](pts, tri, no, np.ones(4), np.ones(4), 0.88, np.inf, 12,
                       np.full((4, 2), -1, np.int64), no.copy(), no[:2].copy(),
                       np.zeros((2, 3), np.int64), no.copy())  # fmt: skip
    K["sweep_rows"](z, z, z, z, np.zeros((1, 2), np.int32), np.zeros((1, 2), bool),
                    np.zeros((1, 2), np.int32))  # fmt: skip
    tri1 = tri[:1]
    K["quality"](pts, tri1, np.zeros(1, np.int64), np.zeros((1, 2)), np.zeros(1), np.zeros(1))
    o3 = np.zeros(3, np.int64)
    K["edge_order"](tri1, 4, o3)
    K["edge_groups"](tri1, o3, np.zeros((3, 2), np.int64), np.zeros((3, 2), np.int64), o3.copy(),
                     o3.copy())  # fmt: skip
    K["group_cells"](z, z, 2, np.zeros(2, np.int32), z, np.zeros(3, np.int64), z.copy())
    K["image_components"](ras, np.zeros((2, 2), bool), np.zeros((2, 2), bool), True,
                          np.zeros((3, 3), np.int32))  # fmt: skip
    xw, uw = np.zeros((1, 2)), np.ones((1, 2))
    K["walk_bounds"](xw, uw, -0.5, -0.5, 1.5, 1.5, np.zeros(1), np.zeros(1))
    K["walk_step"](xw, uw, np.zeros((1, 2)), np.ones((2, 2), bool), np.zeros((1, 1), np.int64),
                   np.zeros(1, np.int64), False, np.zeros(1, bool), np.zeros((1, 2)))  # fmt: skip
    lo2 = np.zeros((1, 2), np.int64)
    K["near_lists"](pos[:1], pos[1:2], lo2, one, one, 4, 1.7, np.zeros(1, np.int64), z)


def _build(numba, cache: bool) -> dict:
    jit = numba.njit(cache=cache, nogil=True)
    globals()["_pseudo_angle_jit"] = jit(_pseudo_angle)
    globals()["_tri_max_cos_jit"] = jit(_tri_max_cos)
    globals()["_max_cos3_jit"] = jit(_max_cos3)
    globals()["_emit_jit"] = jit(_emit)
    globals()["_touches_jit"] = jit(_touches)
    globals()["_coarsen_dp_jit"] = jit(_coarsen_dp_kernel)
    globals()["_find_jit"] = jit(_find)
    globals()["_near_pair_segments_kernel"] = pair_segments = jit(_near_pair_segments_kernel)
    return {
        "near_pair_segments": pair_segments,
        "near_pair_centres": jit(_near_pair_centres_kernel),
        "reach": jit(_reach_kernel),
        "path": jit(_path_kernel),
        "far": jit(_far_kernel),
        "smooth": jit(_smooth_kernel),
        "repulse": jit(_repulse_kernel),
        "near_segments": jit(_near_segments_kernel),
        "near_crack": jit(_near_crack_kernel),
        "sample_segments": jit(_sample_segments_kernel),
        "coarsen_round": jit(_coarsen_round_kernel),
        "near_lists": jit(_near_lists_kernel),
        "sweep_rows": jit(_sweep_rows_kernel),
        "quality": jit(_quality_kernel),
        "edge_order": jit(_edge_order_kernel),
        "edge_groups": jit(_edge_groups_kernel),
        "near_two_centres": jit(_near_two_centres_kernel),
        "components": jit(_components_kernel),
        "group_cells": jit(_group_cells_kernel),
        "walk_bounds": jit(_walk_bounds_kernel),
        "walk_step": jit(_walk_step_kernel),
        "image_components": jit(_image_components_kernel),
    }


def _pseudo_angle(x, y):
    den = abs(x) + abs(y)
    p = y / (den if den > 0 else 1.0)
    if x >= 0:
        return p
    return 2.0 - p if y >= 0 else -2.0 - p


_pseudo_angle_jit = _pseudo_angle  # replaced by its compiled version in `_build`


def _reach_kernel(pos, chk, corner, arc, warc, limit, spacing, tol, k_max, margin_c, valid, m0,
                  m1):  # fmt: skip
    """Fill ``valid[m, t]`` like `pslg._reach` (angular sleeve), candidate by candidate, for
    the candidates m0 <= m < m1 (each row on its own: two threads may fill two ranges)."""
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
            for c in range(3):
                v0 = chk[seg, c, 0] - p00
                v1 = chk[seg, c, 1] - p01
                x = r0 * v0 + r1 * v1
                y = r0 * v1 - r1 * v0
                rho = math.sqrt(v0 * v0 + v1 * v1)
                far = rho > tol
                sn = tol / (rho if far else 1.0)
                cs = math.sqrt(max(1.0 - sn * sn, 0.0))
                if c != 1:
                    xr = x * cs + y * sn
                    yr = y * cs - x * sn
                    if far and not (y < 0 and yr >= 0):
                        lo = max(lo, pa(xr, yr))
                if c != 0:
                    xr = x * cs - y * sn
                    yr = y * cs + x * sn
                    if far and not (y >= 0 and yr < 0):
                        hi = min(hi, pa(xr, yr))
                if c != 2:
                    sm = margin_c / (rho if rho > 0 else 1.0) if corner[seg, c] else 0.0
                    sm = min(sm, 1.0)
                    cm = math.sqrt(max(1.0 - sm * sm, 0.0))
                    if rho > 1e-12:
                        if c == 0:
                            xr = x * cm + y * sm
                            yr = y * cm - x * sm
                            if y < 0 and yr >= 0 and sm > 0:
                                hi = -math.inf
                            else:
                                hi = min(hi, pa(xr, yr))
                        else:
                            xr = x * cm - y * sm
                            yr = y * cm + x * sm
                            if y >= 0 and yr < 0 and sm > 0:
                                lo = math.inf
                            else:
                                lo = max(lo, pa(xr, yr))
                reach_far = max(reach_far, rho - tol)
            j = m + t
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


def _path_kernel(pos, valid, end, mandatory, short_weight, choice):
    """Fill ``choice`` like `pslg._choose_path`, from the last candidate back to the first."""
    n, T = valid.shape
    cost = np.zeros(n)
    for m in range(n - 1, -1, -1):
        choice[m] = m
        kk = end[m] - m
        if kk <= 0:
            continue
        tm = min(T - 1, kk)
        best = math.inf
        arg = 1
        for t in range(1, tm + 1):
            if valid[m, t]:
                d0 = pos[m + t, 0] - pos[m, 0]
                d1 = pos[m + t, 1] - pos[m, 1]
                L2 = d0 * d0 + d1 * d1
                c = cost[m + t] + (1.0 + short_weight / max(L2, 0.09))
                if c < best:
                    best = c
                    arg = t
        choice[m] = m + arg
        cost[m] = 0.0 if mandatory[m] else best


def _far_kernel(a, b, ranks, la, lb, steps, bound, out):
    """Fill ``out`` like `pslg._far_from_centres`, chord by chord."""
    H, W = ranks.shape
    for q in range(a.shape[0]):
        dr = b[q, 0] - a[q, 0]
        dc = b[q, 1] - a[q, 1]
        length = math.sqrt(dr * dr + dc * dc)
        for s in range(steps.shape[0]):
            h = steps[s]
            ns = int(math.ceil(length / h)) + 1
            den = max(ns - 1, 1)
            worst = 0.0
            for k in range(ns):
                t = k / den
                p0 = a[q, 0] + t * dr
                p1 = a[q, 1] + t * dc
                f0 = int(math.floor(p0))
                f1 = int(math.floor(p1))
                for which in range(2):
                    own = la[q] if which == 0 else lb[q]
                    other = lb[q] if which == 0 else la[q]
                    best = 1.0
                    for dd in range(4):
                        r = f0 + dd // 2
                        c = f1 + dd % 2
                        if r < 0 or r >= H or c < 0 or c >= W:
                            continue
                        if ranks[r, c] != own:
                            continue
                        hit = (
                            (r > 0 and ranks[r - 1, c] == other)
                            or (r < H - 1 and ranks[r + 1, c] == other)
                            or (c > 0 and ranks[r, c - 1] == other)
                            or (c < W - 1 and ranks[r, c + 1] == other)
                        )
                        if hit:
                            er = p0 - r
                            ec = p1 - c
                            best = min(best, math.sqrt(er * er + ec * ec))
                    worst = max(worst, best)
            if not worst > bound - 0.5 * h:
                break
            if s == steps.shape[0] - 1:
                out[q] = True


def _tri_max_cos(P, i0, i1, i2):
    """`triangulate._max_cos` of one triangle."""
    return _max_cos3_jit(P[i0, 0], P[i0, 1], P[i1, 0], P[i1, 1], P[i2, 0], P[i2, 1])


_tri_max_cos_jit = _tri_max_cos  # replaced by its compiled version in `_build`


def _coarsen_dp_kernel(P, poly, max_edge, max_area, best_out, tris_out):
    """`_coarsen._best_triangulations` of polygons of one size, into the out arrays."""
    m, k = poly.shape
    inf = 3.0
    best = np.empty((k, k))
    choice = np.zeros((k, k), np.int64)
    stack_i = np.empty(k, np.int64)
    stack_j = np.empty(k, np.int64)
    for p in range(m):
        cap2 = max_edge[p] * max_edge[p]
        for i in range(k):
            for j in range(k):
                best[i, j] = inf
        for i in range(k - 1):
            best[i, i + 1] = -inf
        for g in range(2, k):
            for i in range(k - g):
                j = i + g
                vi, vj = poly[p, i], poly[p, j]
                xi, yi, xj, yj = P[vi, 0], P[vi, 1], P[vj, 0], P[vj, 1]
                dx, dy = xi - xj, yi - yj
                diag = (i == 0 and j == k - 1) or dx * dx + dy * dy <= cap2
                bv = inf
                bm = i + 1
                for mm in range(i + 1, j):
                    vm = poly[p, mm]
                    xm, ym = P[vm, 0], P[vm, 1]
                    c = _max_cos3_jit(xi, yi, xm, ym, xj, yj)
                    area = 0.5 * ((xm - xi) * (yj - yi) - (ym - yi) * (xj - xi))
                    if area > max_area or not diag:
                        c = inf
                    val = max(max(best[i, mm], best[mm, j]), c)
                    if val < bv:
                        bv = val
                        bm = mm
                best[i, j] = bv
                choice[i, j] = bm
        best_out[p] = best[0, k - 1]
        stack_i[0] = 0
        stack_j[0] = k - 1
        top = 1
        for t in range(k - 2):
            top -= 1
            i, j = stack_i[top], stack_j[top]
            mm = choice[i, j]
            tris_out[p, t, 0] = poly[p, i]
            tris_out[p, t, 1] = poly[p, mm]
            tris_out[p, t, 2] = poly[p, j]
            if mm - i >= 2:
                stack_i[top], stack_j[top] = i, mm
                top += 1
            if j - mm >= 2:
                stack_i[top], stack_j[top] = mm, j
                top += 1


def _coarsen_round_kernel(pts, tri, free, h, max_edge, cos_q, max_area, max_ring, seg_nb, gone,
                          dead, new, tried):  # fmt: skip
    """One round of `_coarsen._round`: fills `gone` (vertices), `dead` (triangles), the first
    rows of `new` and `tried` (the vertices picked and tested); returns how many new
    triangles."""
    n = pts.shape[0]
    T = tri.shape[0]
    deg = np.zeros(n, np.int64)
    for t in range(T):
        for q in range(3):
            deg[tri[t, q]] += 1
    pri = np.empty(n)
    for v in range(n):
        pri[v] = h[v] if (free[v] and deg[v] <= max_ring) else -1.0
    lose = np.zeros(n, np.bool_)
    for v in range(n):
        lose[v] = pri[v] < 0
    for t in range(T):
        for q in range(3):
            v, a, b = tri[t, q], tri[t, (q + 1) % 3], tri[t, (q + 2) % 3]
            if pri[a] >= pri[v] or pri[b] >= pri[v]:
                lose[v] = True
    # the corners of the picked vertices, grouped by vertex, in triangle order
    start = np.zeros(n + 1, np.int64)
    for t in range(T):
        for q in range(3):
            v = tri[t, q]
            if not lose[v]:
                start[v + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:n].copy()
    ca = np.empty(start[n], np.int64)
    cb = np.empty(start[n], np.int64)
    ct = np.empty(start[n], np.int64)
    for t in range(T):
        for q in range(3):
            v = tri[t, q]
            if not lose[v]:
                ca[fill[v]] = tri[t, (q + 1) % 3]
                cb[fill[v]] = tri[t, (q + 2) % 3]
                ct[fill[v]] = t
                fill[v] += 1
    poly = np.empty((1, max_ring + 1), np.int64)
    half = np.empty((2, max_ring), np.int64)
    cap = np.empty(1)
    best = np.empty(1)
    best2 = np.empty(1)
    tris = np.empty((1, max_ring - 1, 3), np.int64)
    tris2 = np.empty((1, max_ring - 2, 3), np.int64)
    n_new = 0
    for v in range(n):
        s0, k = start[v], start[v + 1] - start[v]
        if lose[v] or k == 0:
            continue
        tried[v] = True
        worst = -1.0
        ref = ca[s0]
        opening = -1
        for c in range(s0, s0 + k):
            t = ct[c]
            i0, i1, i2 = tri[t, 0], tri[t, 1], tri[t, 2]
            w = _max_cos3_jit(pts[i0, 0], pts[i0, 1], pts[i1, 0], pts[i1, 1], pts[i2, 0],
                              pts[i2, 1])  # fmt: skip
            worst = max(worst, w)
            ref = min(ref, ca[c])
            follows = False
            for c2 in range(s0, s0 + k):
                if cb[c2] == ca[c]:
                    follows = True
            if not follows:
                opening = c
        # the ring from its smallest neighbour (an open ring from its start), each corner
        # followed by the one whose a is its b
        cur = ca[opening] if opening >= 0 else ref
        for step in range(k):
            poly[0, step] = cur
            for c in range(s0, s0 + k):
                if ca[c] == cur:
                    cur = cb[c]
                    break
        cap[0] = max_edge[v]
        m = k
        if opening >= 0:  # on the border: the open ring, if it ends at both neighbours
            poly[0, k] = cur
            m = k + 1
            e0, e1 = poly[0, 0], poly[0, k]
            if seg_nb[v, 0] < 0 or not (
                (e0 == seg_nb[v, 0] and e1 == seg_nb[v, 1])
                or (e0 == seg_nb[v, 1] and e1 == seg_nb[v, 0])
            ):
                continue
        if opening >= 0 or seg_nb[v, 0] < 0:  # one polygon: the open ring or the whole one
            if m < 3:  # an open star of one triangle: nothing to triangulate again
                continue
            _coarsen_dp_jit(pts, poly[:, :m], cap, max_area, best, tris[:, : m - 2])
            if best[0] <= max(cos_q, worst):
                gone[v] = True
                n_new = _emit_jit(new, n_new, tris, m - 2)
            continue
        # inside a segment: the ring from each neighbour along it to the other, each closed
        # by the merged subsegment
        pa = pb = -1
        for step in range(k):
            if poly[0, step] == seg_nb[v, 0]:
                pa = step
            if poly[0, step] == seg_nb[v, 1]:
                pb = step
        if pa < 0 or pb < 0:
            continue
        la = (pb - pa + k) % k + 1
        lb = (pa - pb + k) % k + 1
        if la < 3 or lb < 3:
            continue
        for step in range(la):
            half[0, step] = poly[0, (pa + step) % k]
        for step in range(lb):
            half[1, step] = poly[0, (pb + step) % k]
        _coarsen_dp_jit(pts, half[0:1, :la], cap, max_area, best, tris[:, : la - 2])
        _coarsen_dp_jit(pts, half[1:2, :lb], cap, max_area, best2, tris2[:, : lb - 2])
        if max(best[0], best2[0]) <= max(cos_q, worst):
            gone[v] = True
            n_new = _emit_jit(new, n_new, tris, la - 2)
            n_new = _emit_jit(new, n_new, tris2, lb - 2)
    for t in range(T):
        dead[t] = gone[tri[t, 0]] or gone[tri[t, 1]] or gone[tri[t, 2]]
    return n_new


def _max_cos3(ax, ay, bx, by, cx, cy):
    """`_coarsen._max_cos3` (= `triangulate._max_cos`) of one triangle."""
    e0x, e0y = cx - bx, cy - by
    e1x, e1y = ax - cx, ay - cy
    e2x, e2y = bx - ax, by - ay
    l0 = e0x * e0x + e0y * e0y
    l1 = e1x * e1x + e1y * e1y
    l2 = e2x * e2x + e2y * e2y
    c0 = -(e1x * e2x + e1y * e2y) / math.sqrt(max(l1 * l2, 1e-300))
    c1 = -(e2x * e0x + e2y * e0y) / math.sqrt(max(l2 * l0, 1e-300))
    c2 = -(e0x * e1x + e0y * e1y) / math.sqrt(max(l0 * l1, 1e-300))
    c = max(max(c0, c1), c2)
    if not (e2x * (-e1y) - e2y * (-e1x) > 0):
        c = 2.0
    return c


def _emit(new, n_new, tris, count):
    """Copy the first `count` triangles of ``tris[0]`` to ``new`` from row `n_new`; returns
    the next free row."""
    for q in range(count):
        for z in range(3):
            new[n_new, z] = tris[0, q, z]
        n_new += 1
    return n_new


_max_cos3_jit = _max_cos3  # replaced by its compiled version in `_build`
_emit_jit = _emit  # replaced by its compiled version in `_build`
_coarsen_dp_jit = _coarsen_dp_kernel  # replaced by its compiled version in `_build`


def _smooth_kernel(pts, tri, a, b, fixed, deg, cos_q, out):
    """One round of `triangulate._smooth` (guarded Laplacian smoothing) into ``out``."""
    n = pts.shape[0]
    s1 = np.zeros((n, 2))
    s2 = np.zeros((n, 2))
    for k in range(2):
        for i in range(a.shape[0]):
            s1[a[i], k] += pts[b[i], k]
        for i in range(a.shape[0]):
            s2[b[i], k] += pts[a[i], k]
    target = np.empty_like(pts)
    for v in range(n):
        for k in range(2):
            target[v, k] = pts[v, k] if fixed[v] else (s1[v, k] + s2[v, k]) / deg[v]
    mc = _tri_max_cos_jit
    T = tri.shape[0]
    before = np.full(n, -1.0)
    after = np.full(n, -1.0)
    c_before = np.empty(T)
    for t in range(T):
        c = mc(pts, tri[t, 0], tri[t, 1], tri[t, 2])
        c_before[t] = c
        for v in (tri[t, 0], tri[t, 1], tri[t, 2]):
            before[v] = max(before[v], c)
        c = mc(target, tri[t, 0], tri[t, 1], tri[t, 2])
        for v in (tri[t, 0], tri[t, 1], tri[t, 2]):
            after[v] = max(after[v], c)
    move = np.zeros(n, np.bool_)
    for v in range(n):
        move[v] = not fixed[v] and after[v] <= max(before[v], cos_q)
        for k in range(2):
            out[v, k] = target[v, k] if move[v] else pts[v, k]
    bad = np.zeros(T, np.bool_)
    while True:
        any_bad = False
        for t in range(T):
            bad[t] = mc(out, tri[t, 0], tri[t, 1], tri[t, 2]) > max(c_before[t], cos_q)
            any_bad = any_bad or bad[t]
        if not any_bad:
            break
        for t in range(T):
            if bad[t]:
                for v in (tri[t, 0], tri[t, 1], tri[t, 2]):
                    if move[v]:
                        move[v] = False
                        out[v, 0] = pts[v, 0]
                        out[v, 1] = pts[v, 1]


def _repulse_kernel(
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


def _near_segments_kernel(q, a, b, starts, seg, cells, out):
    """`metrics._NearSegments` before its fallback: the nearest segment listed in q's pixel."""
    _near_pair_segments_kernel(q, q[:0, 0].astype(np.int64), a, b, seg[:0], starts, seg, cells,
                               out)  # fmt: skip


def _near_pair_segments_kernel(q, qpair, a, b, spair, starts, seg, cells, out):
    """The same for segments of the query's own pair only (`metrics._PairSegments`); with no
    pairs given (empty `qpair`), every listed segment counts."""
    paired = qpair.shape[0] > 0
    for i in range(q.shape[0]):  # the smallest square, one root: the same as the smallest root
        cell = cells[i]
        best = math.inf
        for p in range(starts[cell], starts[cell + 1]):
            s = seg[p]
            if paired and spair[s] != qpair[i]:
                continue
            abr = b[s, 0] - a[s, 0]
            abc = b[s, 1] - a[s, 1]
            qr = q[i, 0] - a[s, 0]
            qc = q[i, 1] - a[s, 1]
            ll = abr * abr + abc * abc
            t = (qr * abr + qc * abc) / (ll if ll > 0 else 1.0)
            t = min(max(t, 0.0), 1.0)
            dr = qr - t * abr
            dc = qc - t * abc
            best = min(best, dr * dr + dc * dc)
        out[i] = math.sqrt(best)


def _near_pair_centres_kernel(pts, ranks, own, other, out):
    """`_centres.near_centre_distance`: distance to the nearest pixel centre of label `own` that
    shares an edge with one of `other` (per point), capped at 1."""
    H, W = ranks.shape
    for i in range(pts.shape[0]):
        f0 = int(math.floor(pts[i, 0]))
        f1 = int(math.floor(pts[i, 1]))
        best = 1.0
        for dd in range(4):
            r = f0 + dd // 2
            c = f1 + dd % 2
            if r < 0 or r >= H or c < 0 or c >= W or ranks[r, c] != own[i]:
                continue
            o = other[i]
            if _touches_jit(ranks, r, c, o):
                er = pts[i, 0] - r
                ec = pts[i, 1] - c
                best = min(best, er * er + ec * ec)  # squares: 1 is its own root
        out[i] = math.sqrt(best)


def _touches(ranks, r, c, o):
    """Pixel (r, c) shares an edge with a pixel of rank `o`."""
    H, W = ranks.shape
    return (
        (r > 0 and ranks[r - 1, c] == o)
        or (r < H - 1 and ranks[r + 1, c] == o)
        or (c > 0 and ranks[r, c - 1] == o)
        or (c < W - 1 and ranks[r, c + 1] == o)
    )


_touches_jit = _touches  # replaced by its compiled version in `_build`


def _near_two_centres_kernel(pts, ranks, a, b, out_a, out_b):
    """`_near_pair_centres_kernel` for own = a, other = b (`out_a`) and own = b, other = a
    (`out_b`), the four pixels around each point looked up once for both."""
    H, W = ranks.shape
    for i in range(pts.shape[0]):
        f0 = int(math.floor(pts[i, 0]))
        f1 = int(math.floor(pts[i, 1]))
        best_a = 1.0
        best_b = 1.0
        for dd in range(4):
            r = f0 + dd // 2
            c = f1 + dd % 2
            if r < 0 or r >= H or c < 0 or c >= W:
                continue
            own = ranks[r, c]
            if own != a and own != b:
                continue
            o = b if own == a else a
            if _touches_jit(ranks, r, c, o):
                er = pts[i, 0] - r
                ec = pts[i, 1] - c
                if own == a:
                    best_a = min(best_a, er * er + ec * ec)
                else:
                    best_b = min(best_b, er * er + ec * ec)
        out_a[i] = math.sqrt(best_a)
        out_b[i] = math.sqrt(best_b)


def _group_cells_kernel(keys, segs, n_cells, slot, cells, starts, seg_out):
    """`metrics._NearSegments`' lists from its (cell key, segment) pairs: the stable sort by
    key, as a counting sort. Fills `slot` (n_cells,) with each cell's place among the listed
    ones (their number where a cell is not listed), `cells` with the listed cells in order,
    `starts` with where each one's segments begin (then the total, twice) and `seg_out` with
    the segments, pair order kept within a cell. Returns the number of listed cells."""
    for c in range(n_cells):
        slot[c] = 0
    for i in range(keys.shape[0]):
        slot[keys[i]] += 1
    n_listed = 0
    for c in range(n_cells):
        if slot[c] > 0:
            n_listed += 1
    j = 0
    pos = 0
    for c in range(n_cells):
        cnt = slot[c]
        if cnt > 0:
            cells[j] = c
            starts[j] = pos
            pos += cnt
            slot[c] = j
            j += 1
        else:
            slot[c] = n_listed
    starts[n_listed] = pos
    starts[n_listed + 1] = pos
    fill = starts[:n_listed].copy()
    for i in range(keys.shape[0]):
        k = slot[keys[i]]
        seg_out[fill[k]] = segs[i]
        fill[k] += 1
    return n_listed


def _walk_bounds_kernel(x, u, lo0, lo1, hi0, hi1, tmin, tmax):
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


def _walk_step_kernel(x, u, t, region, lab, w_lab, use_lab, moved, cand):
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


def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


_find_jit = _find  # replaced by its compiled version in `_build`


def _image_components_kernel(R, main, anti, binary, comp):
    """`metrics._image_components`: pixels joined by a shared edge within a label, and across
    the corners the saddle rule joins (`main`: (i, j)-(i + 1, j + 1), `anti`: (i, j + 1)-
    (i + 1, j)), by union-find in raster order (a root is its set's first pixel). Numbered by
    the first pixel of each component in raster order (with `binary`, the label 1's
    components first, then the label 0's), as the numpy code's labellings and merge number
    them. Fills `comp` (int32) and returns the count."""
    find = _find_jit
    H, W = R.shape
    parent = np.empty(H * W, np.int64)
    for i in range(H):
        for j in range(W):
            p = i * W + j
            v = R[i, j]
            r = p
            for c in range(4):  # the earlier neighbours this pixel joins
                if c == 0:
                    q = p - 1 if j > 0 and R[i, j - 1] == v else -1
                elif c == 1:
                    q = p - W if i > 0 and R[i - 1, j] == v else -1
                elif c == 2:
                    q = p - W - 1 if i > 0 and j > 0 and main[i - 1, j - 1] else -1
                else:
                    q = p - W + 1 if i > 0 and j < W - 1 and anti[i - 1, j] else -1
                if q < 0:
                    continue
                b = find(parent, q)
                if r == p:
                    r = b
                elif b != r:
                    if b < r:
                        parent[r] = b
                        r = b
                    else:
                        parent[b] = r
            parent[p] = r
    for p in range(H * W):  # parents come earlier: one forward pass flattens every chain
        parent[p] = parent[parent[p]]
    label = np.full(H * W, -1, np.int64)
    n = 0
    for phase in range(2 if binary else 1):
        first = 1 - phase if binary else -1
        for i in range(H):
            for j in range(W):
                if first >= 0 and R[i, j] != first:
                    continue
                r = parent[i * W + j]
                if label[r] < 0:
                    label[r] = n
                    n += 1
                comp[i, j] = label[r]
    return n


def _components_kernel(n, u, v, out):
    """Components of the graph on nodes 0..n-1 with edges u[k] - v[k] (union-find), numbered
    in the order of their smallest node, as `scipy.sparse.csgraph.connected_components`
    numbers them; fills `out` (n,) and returns how many."""
    parent = np.arange(n)
    for k in range(u.shape[0]):
        a = u[k]
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        b = v[k]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:
            if a < b:
                parent[b] = a
            else:
                parent[a] = b
    count = 0
    for i in range(n):  # roots are the smallest nodes: a root comes before its component
        r = i
        while parent[r] != r:
            r = parent[r]
        if r == i:
            out[i] = count
            count += 1
        else:
            out[i] = out[r]
    return count


def _near_crack_kernel(q, h, v, out):
    """`metrics._NearCrack` before its fallback: the 12 unit crack edges around each point."""
    H1, W = h.shape
    H, W1 = v.shape
    for k in range(q.shape[0]):
        y = q[k, 0]
        x = q[k, 1]
        fy = int(math.floor(y - 0.5))
        fx = int(math.floor(x - 0.5))
        ry = int(math.floor(y + 0.5))
        rx = int(math.floor(x + 0.5))
        best = math.inf
        for vertical in range(2):  # horizontal crack edges (rows i | i + 1), then vertical
            across, along = (x, y) if vertical else (y, x)
            f, r = (fx, ry) if vertical else (fy, rx)
            for di in range(2):
                i = f + di  # the crack line across, at i + 1/2
                for dj in range(-1, 2):
                    j = r + dj  # the pixel along
                    if vertical:
                        ok = 0 <= j < H and 0 <= i < W1 and v[j, i]
                    else:
                        ok = 0 <= i < H1 and 0 <= j < W and h[i, j]
                    if ok:
                        d_across = across - (i + 0.5)
                        d_along = max(abs(along - j) - 0.5, 0.0)
                        best = min(best, d_across * d_across + d_along * d_along)
        out[k] = math.sqrt(best)  # the smallest square's root: the smallest root


def _near_lists_kernel(a, b, lo, nr, nc, gw, reach, keys, segs):
    """`metrics._NearSegments`' (cell, segment) pairs: for each segment, the pixel centres of
    its box (`lo`, `nr` rows by `nc` columns, row by row) within `reach` of it, as cell keys
    ``(r + 1) * gw + c + 1``, segment after segment, in `keys` and `segs` (only counted when
    `keys` is empty); returns how many."""
    n = 0
    fill = keys.shape[0] > 0
    for s in range(a.shape[0]):
        abr = b[s, 0] - a[s, 0]
        abc = b[s, 1] - a[s, 1]
        ll = abr * abr + abc * abc
        den = ll if ll > 0 else 1.0
        for k in range(nr[s] * nc[s]):
            r = lo[s, 0] + k // nc[s]
            c = lo[s, 1] + k % nc[s]
            qr = float(r) - a[s, 0]
            qc = float(c) - a[s, 1]
            t = (qr * abr + qc * abc) / den
            t = min(max(t, 0.0), 1.0)
            dr = qr - t * abr
            dc = qc - t * abc
            if math.sqrt(dr * dr + dc * dc) <= reach:
                if fill:
                    keys[n] = (r + 1) * gw + (c + 1)
                    segs[n] = s
                n += 1
    return n


def _sweep_rows_kernel(r, c_first, ranks, comps, R, own, compo):
    """`metrics._sweep_pixel_ranks`' rows: the crossings sorted by row then column, each
    setting the rank and component from its column `c_first` on (0 before a row's first);
    `own` says where that rank is the image's (`R`), `compo` holds the component there (-1
    elsewhere)."""
    H, W = R.shape
    n = r.shape[0]
    k = 0
    for row in range(H):
        cur_r = 0
        cur_c = 0
        col = 0
        while True:
            stop = W
            if k < n and r[k] == row:
                stop = min(max(c_first[k], col), W)
            for j in range(col, stop):
                o = cur_r == R[row, j]
                own[row, j] = o
                compo[row, j] = cur_c if o else -1
            col = stop
            if k < n and r[k] == row:
                cur_r = ranks[k]
                cur_c = comps[k]
                k += 1
            else:
                break


def _quality_kernel(pts, tri, k_min, sin_cos, rr, area):
    """`metrics._quality` per triangle: the vertex opposite the shortest edge (`k_min`), the
    |cross| and dot products of the two edges there (the smallest angle is their atan2, left
    to numpy, whose atan2 is not libm's to the last bit), the radius ratio and the signed
    area."""
    for t in range(tri.shape[0]):
        a, b, c = tri[t, 0], tri[t, 1], tri[t, 2]
        # edges opposite vertices 0, 1, 2 and their squared lengths
        e00 = pts[c, 0] - pts[b, 0]
        e01 = pts[c, 1] - pts[b, 1]
        e10 = pts[a, 0] - pts[c, 0]
        e11 = pts[a, 1] - pts[c, 1]
        e20 = pts[b, 0] - pts[a, 0]
        e21 = pts[b, 1] - pts[a, 1]
        l0 = e00 * e00 + e01 * e01
        l1 = e10 * e10 + e11 * e11
        l2 = e20 * e20 + e21 * e21
        k = 0
        if l1 < l0:
            k = 1
        if l2 < (l1 if k == 1 else l0):
            k = 2
        k_min[t] = k
        v = tri[t, k]
        p = tri[t, (k + 1) % 3]
        q = tri[t, (k + 2) % 3]
        u0 = pts[p, 0] - pts[v, 0]
        u1 = pts[p, 1] - pts[v, 1]
        w0 = pts[q, 0] - pts[v, 0]
        w1 = pts[q, 1] - pts[v, 1]
        sin_cos[t, 0] = abs(u0 * w1 - u1 * w0)
        sin_cos[t, 1] = u0 * w0 + u1 * w1
        s0 = pts[b, 0] - pts[a, 0]
        s1 = pts[b, 1] - pts[a, 1]
        d0 = pts[c, 0] - pts[a, 0]
        d1 = pts[c, 1] - pts[a, 1]
        ar = 0.5 * (s0 * d1 - s1 * d0)
        area[t] = ar
        la = math.sqrt(l0)
        lb = math.sqrt(l1)
        lc = math.sqrt(l2)
        half = 0.5 * (la + lb + lc)
        r_in = abs(ar) / max(half, 1e-300)
        r_out = la * lb * lc / max(4 * abs(ar), 1e-300)
        rr[t] = 2 * r_in / max(r_out, 1e-300)


def _edge_order_kernel(tri, n_points, order):
    """`metrics.edge_table`'s ``argsort(lo * n + hi, kind='stable')`` of the triangles' edges
    (edge 3t + e from corner e to e + 1): a counting sort by the lower vertex, then each
    vertex's few edges by the higher one, ties kept in edge order."""
    m = tri.shape[0] * 3
    starts = np.zeros(n_points + 1, np.int64)
    for i in range(m):
        a = tri[i // 3, i % 3]
        b = tri[i // 3, (i % 3 + 1) % 3]
        starts[min(a, b) + 1] += 1
    for v in range(n_points):
        starts[v + 1] += starts[v]
    fill = starts[:-1].copy()
    his = np.empty(m, np.int64)
    for i in range(m):
        a = tri[i // 3, i % 3]
        b = tri[i // 3, (i % 3 + 1) % 3]
        lo = min(a, b)
        order[fill[lo]] = i
        his[fill[lo]] = max(a, b)
        fill[lo] += 1
    for v in range(n_points):  # insertion sort by the higher vertex, stable
        for j in range(starts[v] + 1, starts[v + 1]):
            h, o = his[j], order[j]
            k = j - 1
            while k >= starts[v] and his[k] > h:
                his[k + 1] = his[k]
                order[k + 1] = order[k]
                k -= 1
            his[k + 1] = h
            order[k + 1] = o


def _edge_groups_kernel(tri, order, edges, etri, count, forward):
    """`metrics.edge_table` from the sorted edges (`order`): per distinct edge its vertices,
    the first and the last triangle along it, how many triangles and how many run from the
    lower vertex to the higher. Returns the number of distinct edges."""
    f = -1
    plo = -1
    phi = -1
    for i in range(order.shape[0]):
        e = order[i]
        t = e // 3
        a = tri[t, e % 3]
        b = tri[t, (e % 3 + 1) % 3]
        lo = min(a, b)
        hi = max(a, b)
        fw = 1 if a < b else 0
        if lo != plo or hi != phi:
            f += 1
            edges[f, 0] = lo
            edges[f, 1] = hi
            etri[f, 0] = t
            etri[f, 1] = -1
            count[f] = 1
            forward[f] = fw
            plo = lo
            phi = hi
        else:
            etri[f, 1] = t
            count[f] += 1
            forward[f] += fw
    return f + 1


@contextmanager
def numpy_only():
    """Run the numpy versions inside the block (the kernels are compared against them)."""
    global _KERNELS, _TRIED
    saved = (_KERNELS, _TRIED)
    _KERNELS, _TRIED = None, True
    try:
        yield
    finally:
        _KERNELS, _TRIED = saved


def _sample_segments_kernel(a, b, ns, out, owner):
    """`_geometry.sample_segments`: ns[s] points from a[s] to b[s], ends included."""
    q = 0
    for s in range(a.shape[0]):
        n = ns[s]
        den = max(n - 1, 1)
        dr = b[s, 0] - a[s, 0]
        dc = b[s, 1] - a[s, 1]
        for k in range(n):
            t = k / den
            out[q, 0] = a[s, 0] + t * dr
            out[q, 1] = a[s, 1] + t * dc
            owner[q] = s
            q += 1
