"""Stage 6: interior points by a hit-and-run walk with repulsion (article §2.7, §2.10).

From the current point x a random line L through x is drawn and the walk moves to a uniform
point of L ∩ X; the walk is uniform in X, whatever its shape. A point is kept only if it lies at
least the repulsion distance θ from every kept point (θ/f in the thin zones P(X)) and at least
β·θ from the PSLG, which gives near-equilateral triangles without a later optimisation. Many
walks run side by side so each step is one vectorised batch; a background grid of cell θ/(f√2)
holds at most one kept point per cell, so each repulsion test is O(1) (as in Bridson's Poisson
disc sampling). The process stops when a batch adds almost nothing (saturation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._accel import kernels
from ._geometry import cell_lists
from ._geometry import sample_segments as _sample
from ._light import cKDTree
from ._morphology import diamond_erosion
from ._validate import as_mask, check_positive

__all__ = [
    "InteriorPoints",
    "hit_and_run",
    "interior_points",
    "label_interior_points",
    "sample_segments",
]


@dataclass(frozen=True, eq=False)
class InteriorPoints:
    """Points spread inside each phase.

    Attributes
    ----------
    points : (P, 2) ndarray of float64
        (row, col) of each point.
    phase : (P,) ndarray of int
        The label of the region each point lies in (1 for X, 0 for Xᶜ in a binary image).
    thin : (P,) ndarray of bool
        The point lies in a thin zone (and was placed at the denser spacing).
    stats : dict
        Per phase: candidates drawn, batches, points kept.
    """

    points: np.ndarray
    phase: np.ndarray
    thin: np.ndarray
    stats: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.points)


def sample_segments(vertices: np.ndarray, segments: np.ndarray, step: float) -> np.ndarray:
    """Points along every segment of a graph, no farther than `step` apart, vertices included."""
    pts, _ = _sample(vertices[segments[:, 0]], vertices[segments[:, 1]], step)
    return np.concatenate([pts, vertices])


#: Up to this many erosions by the cross find the walked part of a region (slice ANDs that
#: release the GIL, for the two threads); beyond, a distance transform.
MAX_MARGIN_EROSIONS = 16


def hit_and_run(
    region,
    *,
    spacing: float,
    seed=0,
    thin=None,
    thin_factor: float = 2.0,
    avoid: np.ndarray | None = None,
    avoid_factor: float = 0.8,
    walkers: int | None = None,
    stop_fraction: float = 0.01,
    max_batches: int = 400,
    max_tries: int = 4,
    margin: float = 0.0,
    labels=None,
    thin_avoid=None,
):
    """Repulsive points in `region` drawn by hit-and-run walks.

    Parameters
    ----------
    region : (M, N) array_like of bool
        The set to fill (a pixel counts as in it at its whole square).
    spacing : float
        θ, the repulsion distance between kept points, in pixels.
    seed : int or numpy.random.Generator
        Seed of the walk; the same seed gives the same points.
    thin : (M, N) array_like of bool, optional
        Thin zones, filled at spacing θ / `thin_factor`.
    thin_factor : float
        f >= 1.
    avoid : (K, 2) ndarray, optional
        Points (the PSLG, sampled) to keep at least ``avoid_factor`` × the local spacing away.
    avoid_factor : float
        β, distance to `avoid` in units of the local spacing.
    walkers : int, optional
        Walks run side by side (one batch = one step of each); default: one per 8 pixels of
        the region, between 256 and 8192.
    stop_fraction : float
        Stop after two batches in a row that keep fewer than this fraction of the walkers.
    max_batches : int
        Hard limit on the number of batches.
    max_tries : int
        Tries per step to land in `region` on the random line before the walk stays put.
    margin : float
        Walk only where the taxicab distance to the outside of `region` (the image border
        included) is at least this, in pixels. Points closer to the boundary would be refused
        by the repulsion from `avoid` anyway; leaving them out of the walk saves the draws.
    labels : (M, N) array_like of int, optional
        A label image: each walk stays in the label it starts in (hit-and-run in each region
        of `region` with that label), so one process fills several regions at once.
    thin_avoid : float, (M, N) array_like of float, or (indices, values), optional
        Distance to `avoid` of the points in thin zones, at most ``avoid_factor`` × θ/f (px,
        one value, one per pixel, or the values at the flat pixel indices `indices` (sorted) of
        the thin pixels only; default ``avoid_factor`` × θ/f). A thin zone is at most
        about 2r wide, so β·θ/f (4.8 px by default) leaves no room in it: the article's denser
        interior there needs a keep-away of the zone's own scale. Thin zones are walked
        whatever the `margin`.

    Returns
    -------
    points : (P, 2) ndarray of float64
    thin_flag : (P,) ndarray of bool
    stats : dict
    """
    X = as_mask(region, name="region")
    theta = check_positive(spacing, "spacing")
    f = check_positive(thin_factor, "thin_factor")
    if f < 1:
        raise ValueError(f"thin_factor must be >= 1, got {f}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    H, W = X.shape
    T = as_mask(thin, name="thin") & X if thin is not None else None
    if thin_avoid is None:
        thin_avoid = avoid_factor * theta / f
    elif isinstance(thin_avoid, tuple):  # (sorted flat indices of thin pixels, their values)
        idx, val = thin_avoid
        thin_avoid = (np.asarray(idx, np.int64), np.minimum(val, avoid_factor * theta / f))
    elif np.ndim(thin_avoid) == 2:
        thin_avoid = np.minimum(np.asarray(thin_avoid, np.float64), avoid_factor * theta / f)
    else:
        thin_avoid = min(float(thin_avoid), avoid_factor * theta / f)
    stats = {"candidates": 0, "batches": 0}
    if margin > 0:
        # taxicab depth (the image border outside) >= margin: ceil(margin) - 1 erosions by the
        # cross; a distance transform for a wide margin
        k = math.ceil(margin) - 1
        if k <= MAX_MARGIN_EROSIONS:
            deep = diamond_erosion(X, k, border=False)
        else:
            from scipy import ndimage as ndi

            deep = ndi.distance_transform_cdt(np.pad(X, 1), metric="taxicab")[1:-1, 1:-1] >= margin
        X = X & (deep | T) if T is not None else X & deep
    flat = np.flatnonzero(X)
    if len(flat) == 0:
        return np.zeros((0, 2)), np.zeros(0, bool), stats
    if walkers is None:
        walkers = int(np.clip(len(flat) // 8, 256, 8192))
    r_min = theta / f if T is not None and T.any() else theta
    cell = r_min / math.sqrt(2.0)
    gh, gw = int(math.ceil(H / cell)) + 1, int(math.ceil(W / cell)) + 1
    grid = np.full((gh, gw), -1, np.int64)
    kk = int(math.ceil(theta / cell))
    off = np.arange(-kk, kk + 1)
    dr, dc = np.meshgrid(off, off, indexing="ij")
    dr, dc = dr.ravel(), dc.ravel()
    # the numpy code looks only at the cells that may hold a point nearer than θ (the rest of
    # the square of side 2·kk + 1 is farther: a third fewer lookups, the same points)
    gap = np.maximum(np.abs(dr) - 1, 0) ** 2 + np.maximum(np.abs(dc) - 1, 0) ** 2
    near_cells = gap * cell * cell < (theta * (1.0 + 1e-6)) ** 2
    dr_near, dc_near = dr[near_cells], dc[near_cells]
    K = kernels(len(flat) // 4)
    tree = bound = None
    if K is not None:
        # the avoided points bucketed in cells of the largest avoidance distance (CSR layout)
        a_cell = avoid_factor * theta
        a_csr = _buckets(avoid if avoid is not None else np.zeros((0, 2)), a_cell, H, W)
        b_cell = theta
        b_head = np.full((int(math.ceil(H / b_cell)) + 2, int(math.ceil(W / b_cell)) + 2), -1)
        b_next = np.full(walkers, -1, np.int64)
        buf_pts = np.zeros((1024, 2))
        buf_r = np.zeros(1024)
    elif avoid is not None and len(avoid):
        tree = cKDTree(avoid)
        if H * W <= _MAX_BOUND_PIXELS:
            bound = _distance_bound(avoid, H, W)

    kept_pts = np.zeros((0, 2))
    kept_r = np.zeros(0)
    kept_thin = np.zeros(0, bool)

    def inside(p):
        i = np.clip(np.rint(p[:, 0]).astype(np.int64), 0, H - 1)
        j = np.clip(np.rint(p[:, 1]).astype(np.int64), 0, W - 1)
        return X[i, j], i, j

    start = flat[rng.integers(0, len(flat), size=walkers)]
    lab = None if labels is None else np.asarray(labels)
    w_lab = None if lab is None else lab.ravel()[start][:, None]
    x = np.stack([start // W, start % W], 1).astype(np.float64)
    x += rng.uniform(-0.5, 0.5, size=x.shape)
    lo = np.array([-0.5, -0.5])
    hi = np.array([H - 0.5, W - 0.5])
    if K is not None:  # the compiled steps' buffers (x is moved in place)
        x = np.ascontiguousarray(x)
        X = np.ascontiguousarray(X)
        lab_k = np.zeros((1, 1), np.int64) if lab is None else np.ascontiguousarray(lab)
        w_lab_k = np.zeros(1, np.int64) if lab is None else np.ascontiguousarray(w_lab[:, 0])
        moved_k = np.empty(walkers, bool)
        cand_k = np.empty((walkers, 2))
    quiet = 0
    for _ in range(max_batches):
        stats["batches"] += 1
        # --- one hit-and-run step of every walk: a uniform point of L ∩ X -------------------
        ang = rng.uniform(0.0, np.pi, size=walkers)
        u = np.stack([np.sin(ang), np.cos(ang)], 1)
        if K is not None:  # the same steps compiled, around the same draws
            tmin, tmax = np.empty(walkers), np.empty(walkers)
            K["walk_bounds"](x, u, lo[0], lo[1], hi[0], hi[1], tmin, tmax)
            t = rng.uniform(tmin[:, None], tmax[:, None], size=(walkers, max_tries))
            n_moved = K["walk_step"](x, u, t, X, lab_k, w_lab_k, lab is not None, moved_k, cand_k)
            cand = cand_k[:n_moved].copy()
        else:
            flat_u = np.abs(u) < 1e-12
            safe_u = np.where(flat_u, 1.0, u)
            ta = (lo - x) / safe_u
            tb = (hi - x) / safe_u
            t_lo = np.where(flat_u, -np.inf, np.minimum(ta, tb))
            t_hi = np.where(flat_u, np.inf, np.maximum(ta, tb))
            tmin = t_lo.max(axis=1)
            tmax = t_hi.min(axis=1)
            # rejection on the line, all tries at once: the first try that lands in X wins
            t = rng.uniform(tmin[:, None], tmax[:, None], size=(walkers, max_tries))
            y = x[:, None, :] + t[..., None] * u[:, None, :]
            yi = np.clip(np.rint(y[..., 0]).astype(np.int64), 0, H - 1)
            yj = np.clip(np.rint(y[..., 1]).astype(np.int64), 0, W - 1)
            hit = X[yi, yj]
            if lab is not None:
                hit &= lab[yi, yj] == w_lab
            moved = hit.any(axis=1)
            first = np.argmax(hit, axis=1)
            x = np.where(moved[:, None], y[np.arange(walkers), first], x)
            cand = x[moved]
        stats["candidates"] += len(cand)
        if len(cand) == 0:
            continue
        _, ci, cj = inside(cand)
        is_thin = T[ci, cj] if T is not None else np.zeros(len(cand), bool)
        r = np.where(is_thin, theta / f, theta)
        if isinstance(thin_avoid, tuple):
            idx, val = thin_avoid
            pos = np.clip(np.searchsorted(idx, ci * W + cj), 0, max(len(idx) - 1, 0))
            local = val[pos] if len(idx) else avoid_factor * theta / f  # read where thin only
        else:
            local = thin_avoid[ci, cj] if np.ndim(thin_avoid) == 2 else thin_avoid
        ad = np.where(is_thin, local, avoid_factor * theta)
        if K is not None:
            if len(kept_pts) + len(cand) > len(buf_pts):
                grow = max(2 * len(buf_pts), len(kept_pts) + len(cand))
                buf_pts = np.concatenate([buf_pts, np.zeros((grow - len(buf_pts), 2))])
                buf_r = np.concatenate([buf_r, np.zeros(grow - len(buf_r))])
            acc = np.zeros(len(cand), np.int64)
            n_acc = K["repulse"](
                cand, r, ad, a_csr[0], a_csr[1], a_csr[2], a_cell,
                grid, cell, kk, buf_pts, buf_r, len(kept_pts),
                b_head, b_next, theta, acc,
            )  # fmt: skip
            idx = acc[:n_acc]
            kept_pts = buf_pts[: len(kept_pts) + n_acc]
            kept_r = buf_r[: len(kept_pts)]
            kept_thin = np.concatenate([kept_thin, is_thin[idx]])
        else:
            idx = _repulse(
                cand, r, ad, tree, theta, grid, cell, dr_near, dc_near, kept_pts, kept_r, bound
            )
            if len(idx):
                base = len(kept_pts)
                kept_pts = np.concatenate([kept_pts, cand[idx]])
                kept_r = np.concatenate([kept_r, r[idx]])
                kept_thin = np.concatenate([kept_thin, is_thin[idx]])
                gi = np.floor((cand[idx, 0] + 0.5) / cell).astype(np.int64)
                gj = np.floor((cand[idx, 1] + 0.5) / cell).astype(np.int64)
                grid[gi, gj] = base + np.arange(len(idx))
        if len(idx) < stop_fraction * walkers:
            quiet += 1
            if quiet >= 2:
                break
        else:
            quiet = 0
    stats["points"] = len(kept_pts)
    return np.array(kept_pts), kept_thin, stats


def _buckets(pts: np.ndarray, cell: float, H: int, W: int):
    """Points sorted by the cell (of side `cell`) they fall in: (cell starts, points, columns)."""
    gh, gw = int(math.ceil(H / cell)) + 2, int(math.ceil(W / cell)) + 2
    gi = np.clip(np.floor((pts[:, 0] + 0.5) / cell).astype(np.int64), 0, gh - 1)
    gj = np.clip(np.floor((pts[:, 1] + 0.5) / cell).astype(np.int64), 0, gw - 1)
    order, starts = cell_lists(gi * gw + gj, gh * gw)
    return starts, np.ascontiguousarray(pts[order]), gw


#: The numpy code bounds the distance to the avoided points by a distance map up to this image
#: size (pixels; a float per pixel), and asks the KD-tree only where the bounds do not decide.
_MAX_BOUND_PIXELS = 1 << 22


def _distance_bound(avoid: np.ndarray, H: int, W: int):
    """The distance from each pixel centre to the nearest pixel holding an avoided point, and
    the farthest an avoided point lies from its pixel's centre. A point p in pixel c is then
    between ``D[c] - |p - c| - slack`` and ``D[c] + |p - c| + slack`` from the avoided points
    (the triangle inequality, twice)."""
    from scipy import ndimage as ndi

    ai = np.clip(np.rint(avoid[:, 0]), 0, H - 1)
    aj = np.clip(np.rint(avoid[:, 1]), 0, W - 1)
    er, ec = avoid[:, 0] - ai, avoid[:, 1] - aj
    slack = float(np.sqrt(er * er + ec * ec).max())
    free = np.ones((H, W), bool)
    free[ai.astype(np.int64), aj.astype(np.int64)] = False
    return ndi.distance_transform_edt(free), slack


def _repulse(cand, r, ad, tree, theta, grid, cell, dr, dc, kept_pts, kept_r, bound=None):
    """Indices of the candidates kept: far enough from the PSLG, the kept points and each other.

    Numpy version of the ``repulse`` kernel: the earlier candidate of a close pair in the batch
    wins, whether or not it is kept itself. The two tests of a candidate alone (the PSLG, the
    kept points) are independent, so they run cheapest first: the distance map's bounds
    (`bound`, see `_distance_bound`) decide most candidates, the kept points the next, and the
    KD-tree of the PSLG's points sees only the candidates still undecided; the result is the
    same as with the KD-tree alone.
    """
    gh, gw = grid.shape
    H, W = bound[0].shape if bound is not None else (0, 0)
    ok = np.ones(len(cand), bool)
    unsure = np.full(len(cand), tree is not None)
    # --- repulsion from the PSLG: lower and upper bounds of the distance --------------------
    if tree is not None and bound is not None:
        D, slack = bound
        pi = np.clip(np.rint(cand[:, 0]), 0, H - 1)
        pj = np.clip(np.rint(cand[:, 1]), 0, W - 1)
        er, ec = cand[:, 0] - pi, cand[:, 1] - pj
        d0 = D[pi.astype(np.int64), pj.astype(np.int64)]
        s = np.sqrt(er * er + ec * ec) + slack + 1e-6 * (1.0 + d0)  # a margin for rounding
        ok = d0 + s >= ad  # d0 + s < ad: nearer than ad for sure
        unsure = ok & (d0 - s < ad)  # d0 - s >= ad: far enough for sure
    # --- repulsion from kept points (grid), for the candidates still in the running ------------
    idx = np.flatnonzero(ok)
    if len(idx) and len(kept_pts):
        gi = np.floor((cand[idx, 0] + 0.5) / cell).astype(np.int64)
        gj = np.floor((cand[idx, 1] + 0.5) / cell).astype(np.int64)
        ni = np.clip(gi[:, None] + dr[None, :], 0, gh - 1)
        nj = np.clip(gj[:, None] + dc[None, :], 0, gw - 1)
        nb = grid[ni, nj]  # a clipped index only adds an exact distance test
        rows, cols = np.nonzero(nb >= 0)
        if len(rows):
            p_idx = nb[rows, cols]
            q = kept_pts[p_idx]
            c = cand[idx[rows]]
            er, ec = q[:, 0] - c[:, 0], q[:, 1] - c[:, 1]
            close = np.sqrt(er * er + ec * ec) < np.minimum(r[idx[rows]], kept_r[p_idx])
            taken = np.zeros(len(idx), bool)
            taken[rows[close]] = True
            idx = idx[~taken]
    # --- repulsion from the PSLG: the KD-tree, where the bounds did not decide ----------------
    ask = idx[unsure[idx]]
    if len(ask):
        _, near = tree.query(cand[ask], distance_upper_bound=float(ad.max()))
        found = near < tree.n
        q = tree.data[np.minimum(near, tree.n - 1)]
        er, ec = q[:, 0] - cand[ask, 0], q[:, 1] - cand[ask, 1]
        bad = found & (np.sqrt(er * er + ec * ec) < ad[ask])
        if bad.any():
            idx = np.setdiff1d(idx, ask[bad], assume_unique=True)
    # --- conflicts inside the batch: the earlier candidate wins --------------------------------
    if len(idx) > 1:
        idx = idx[~_earlier_conflict(cand[idx], r[idx], theta)]
    return idx


def _close(c, r, a, b):
    """Which pairs (a, b) of points `c` are nearer than the smaller of their radii `r`."""
    er = c[a, 0] - c[b, 0]
    ec = c[a, 1] - c[b, 1]
    return np.sqrt(er * er + ec * ec) < np.minimum(r[a], r[b])


def _earlier_conflict(c: np.ndarray, r: np.ndarray, theta: float) -> np.ndarray:
    """For each point, whether an earlier point lies nearer than the smaller of their radii
    (all at most `theta`).

    The same as testing every pair within θ (``query_pairs``), with far fewer pairs: late
    points nearly all have such a neighbour among the first ones. The first ``m`` points are
    tested pair by pair; a later point is settled by the nearest of the first ``m`` if that one
    conflicts with it; the few others are tested against every earlier point.
    """
    n = len(c)
    drop = np.zeros(n, bool)
    m = n if n <= 1024 else max(1024, n // 8)
    head = cKDTree(c[:m])
    pairs = head.query_pairs(theta, output_type="ndarray")
    if len(pairs):
        a, b = pairs[:, 0], pairs[:, 1]
        drop[np.maximum(a, b)[_close(c, r, a, b)]] = True
    if m == n:
        return drop
    _, near = head.query(c[m:], distance_upper_bound=theta)
    later = np.flatnonzero(near < m)
    a, b = near[later], m + later
    drop[b[_close(c, r, a, b)]] = True
    rest = m + np.flatnonzero(~drop[m:])
    if len(rest):
        found = cKDTree(c[rest]).sparse_distance_matrix(
            cKDTree(c[: rest[-1]]), theta, output_type="ndarray"
        )
        b, a = rest[found["i"]], found["j"].astype(np.int64)
        earlier = a < b
        a, b = a[earlier], b[earlier]
        drop[b[_close(c, r, a, b)]] = True
    return drop


def _thin_clearance(R, thin, vertices, segments, radius, beta, spacing):
    """Keep-away from the PSLG of the points in thin zones: β × the zone's local half-width.

    The half-width at a thin pixel is the largest distance to the PSLG of the thin pixels of
    its label within `radius` (the zone's cross-section): a candidate on the zone's middle
    line is about that far from both sides, one near a side is refused. Returns the keep-away
    at the thin pixels (their sorted flat indices, the values) and the PSLG sampled finely
    enough for it.
    """
    from ._geometry import sample_segments as samples_of

    H, W = R.shape
    px = np.argwhere(thin)
    a, b = vertices[segments[:, 0]], vertices[segments[:, 1]]
    # distance of each thin pixel to the PSLG, from samples every px (within 1/2 px)
    pts, owner = samples_of(a, b, 1.0)
    dist = cKDTree(pts).query(px.astype(np.float64), workers=-1)[0]
    half = dist.copy()
    thin_tree = cKDTree(px)
    pairs = thin_tree.query_pairs(radius, output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        same = R[px[i, 0], px[i, 1]] == R[px[j, 0], px[j, 1]]
        i, j = i[same], j[same]
        np.maximum.at(half, i, dist[j])
        np.maximum.at(half, j, dist[i])
    # at least 1 px (never more than β·θ/f); the segments within reach of a thin pixel
    # sampled at half the smallest keep-away, so that no accepted point lies nearer a segment
    # than half its keep-away (all of them as usual every β·θ/(2f))
    keep = np.minimum(np.maximum(beta * np.minimum(half, spacing), 1.0), beta * spacing)
    flat = px[:, 0] * W + px[:, 1]  # argwhere's order: sorted
    k = int(np.ceil(float(keep.max()) + 1.5))  # a square around each thin pixel holds its reach
    i = np.clip(np.rint(pts[:, 0]).astype(np.int64), 0, H - 1)
    j = np.clip(np.rint(pts[:, 1]).astype(np.int64), 0, W - 1)
    # the samples whose pixel has a thin pixel in the (2k + 1)² square around it (the square's
    # maximum filter of `thin`, read at the samples only): Chebyshev distance at most k
    cheb = thin_tree.query(np.c_[i, j], p=np.inf, distance_upper_bound=k + 0.5, workers=-1)[0]
    near = np.unique(owner[np.isfinite(cheb)])
    coarse = sample_segments(vertices, segments, 0.5 * beta * spacing)
    close, _ = samples_of(a[near], b[near], 0.5 * float(keep.min()))
    return (flat, keep), np.concatenate([coarse, close])


def label_interior_points(
    ranks,
    vertices: np.ndarray,
    segments: np.ndarray,
    *,
    values=None,
    spacing: float = 12.0,
    thin=None,
    thin_factor: float = 2.0,
    avoid_factor: float = 0.8,
    thin_radius: float | None = None,
    seed=0,
) -> InteriorPoints:
    """Interior points of every label region, kept away from the PSLG.

    Each walk stays in the label it starts in, so the process is hit-and-run in each region.
    The labels are split in two groups (by the parity of their rank; in a binary image X and
    Xᶜ) walked side by side in two threads, each group with its own repulsion grid and seed.
    A point never needs to see the points of another region: both keep β·θ from the interface
    between them, which puts them farther apart than θ (in thin zones, points at θ/f keep
    β × the zone's half-width from the PSLG, so that the zones get their denser points).

    Parameters
    ----------
    ranks : (M, N) array_like of int
        The label ranks (see `label_order`).
    vertices, segments : ndarray
        The PSLG, which the points keep away from.
    values : (L,) array_like of int, optional
        Label value of each rank, for `InteriorPoints.phase` (default: the ranks).
    spacing : float
        θ, in pixels.
    thin : (M, N) array_like of bool, optional
        Thin zones of every label, filled at θ / `thin_factor`.
    thin_factor : float
        f >= 1.
    avoid_factor : float
        β: points stay β × the local spacing away from the PSLG.
    thin_radius : float, optional
        r: with f > 1, points in thin zones keep β × min(θ/f, the zone's local half-width,
        measured across r) from the PSLG, so that they get the denser points (default, and
        with f = 1: β·θ/f, which leaves thin zones empty).
    seed : int
        The same seed gives the same points, bit for bit.

    Returns
    -------
    InteriorPoints
    """
    from concurrent.futures import ThreadPoolExecutor

    from scipy import ndimage as ndi

    from ._morphology import label_contour

    R = np.asarray(ranks)
    theta = check_positive(spacing, "spacing")
    beta = check_positive(avoid_factor, "avoid_factor")
    f = check_positive(thin_factor, "thin_factor")
    vals = np.arange(int(R.max()) + 1) if values is None else np.asarray(values, np.int64)
    rng = np.random.default_rng(seed)
    seeds = rng.integers(0, 2**63 - 1, size=2)
    thin_avoid = beta * theta / f
    avoid = sample_segments(vertices, segments, 0.5 * beta * theta / f) if len(segments) else None
    if (
        thin_radius is not None
        and f > 1
        and thin is not None
        and avoid is not None
        and np.any(thin)
    ):
        thin_avoid, avoid = _thin_clearance(R, np.asarray(thin, bool), vertices, segments,
                                            thin_radius, beta, theta / f)  # fmt: skip
    margin = beta * theta / f - 1.5
    n_labels = len(vals)

    def run(k):
        group = (R % 2) == (1 - k)
        if n_labels <= 2:  # one label in the group: its region, the margin as in Part 1
            return hit_and_run(
                group, spacing=theta, seed=np.random.default_rng(seeds[k]), thin=thin,
                thin_factor=f, avoid=avoid, avoid_factor=beta, margin=margin,
                thin_avoid=thin_avoid,
            )  # fmt: skip
        return hit_and_run(
            group & allowed,
            spacing=theta,
            seed=np.random.default_rng(seeds[k]),
            thin=thin,
            thin_factor=f,
            avoid=avoid,
            avoid_factor=beta,
            labels=R,
            thin_avoid=thin_avoid,
        )

    if n_labels > 2:
        # taxicab distance to the nearest pixel of another label or outside the image: a pixel
        # of ℓ is as far from the others as 1 + its distance to ℓ's contour (or the border)
        edge = label_contour(R)
        edge[[0, -1], :] = True
        edge[:, [0, -1]] = True
        # taxicab distance to the edge + 1 >= margin: ceil(margin - 1) - 1 cross erosions
        k = math.ceil(margin - 1) - 1
        if k < 0:
            allowed = np.ones(R.shape, bool)
        elif k <= MAX_MARGIN_EROSIONS:
            allowed = diamond_erosion(~edge, k, border=True)
        else:
            allowed = ndi.distance_transform_cdt(~edge, metric="taxicab") + 1 >= margin
        if thin is not None:
            allowed |= np.asarray(thin, bool)
    with ThreadPoolExecutor(max_workers=2) as pool:
        outs = list(pool.map(run, (0, 1)))
    pts, phases, thins, stats = [], [], [], {}
    for k, (p, tf, st) in enumerate(outs):
        pts.append(p)
        if len(p):
            i = np.clip(np.rint(p[:, 0]).astype(np.int64), 0, R.shape[0] - 1)
            j = np.clip(np.rint(p[:, 1]).astype(np.int64), 0, R.shape[1] - 1)
            phases.append(vals[R[i, j]])
        else:
            phases.append(np.zeros(0, np.int64))
        thins.append(tf)
        stats["odd ranks" if k == 0 else "even ranks"] = st
    return InteriorPoints(
        points=np.concatenate(pts),
        phase=np.concatenate(phases).astype(np.int64),
        thin=np.concatenate(thins),
        stats=stats,
    )


def interior_points(
    mask,
    vertices: np.ndarray,
    segments: np.ndarray,
    *,
    spacing: float = 12.0,
    thin=None,
    thin_complement=None,
    thin_factor: float = 2.0,
    avoid_factor: float = 0.8,
    seed=0,
) -> InteriorPoints:
    """Interior points of X and of Xᶜ, kept away from the PSLG: `label_interior_points` on the
    labels 0 (Xᶜ) and 1 (X).

    Parameters
    ----------
    mask : (M, N) array_like of bool
        X.
    vertices, segments : ndarray
        The PSLG (see `build_pslg`), which the points keep away from.
    spacing : float
        θ, in pixels.
    thin, thin_complement : (M, N) array_like of bool, optional
        P(X) and P(Xᶜ), filled at θ / `thin_factor`.
    thin_factor : float
        f >= 1.
    avoid_factor : float
        β: points stay β × the local spacing away from the PSLG.
    seed : int
        The same seed gives the same points, bit for bit.

    Returns
    -------
    InteriorPoints
        ``phase`` is 1 in X, 0 in Xᶜ.
    """
    X = as_mask(mask)
    thin_all = None
    for t in (thin, thin_complement):
        if t is not None:
            thin_all = as_mask(t, name="thin") if thin_all is None else thin_all | as_mask(t)
    return label_interior_points(
        X.astype(np.int32),
        vertices,
        segments,
        spacing=spacing,
        thin=thin_all,
        thin_factor=thin_factor,
        avoid_factor=avoid_factor,
        seed=seed,
    )
