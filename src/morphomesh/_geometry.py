"""Small geometric helpers shared by the stages."""

from __future__ import annotations

import numpy as np

from ._kernels import kernels


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """2D cross product u × v over the last axis (positive: v turns left of u on screen)."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def segment_distance(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each point q to the segment a → b of its row (rows paired)."""
    abr, abc = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    qr, qc = q[:, 0] - a[:, 0], q[:, 1] - a[:, 1]
    ll = abr * abr + abc * abc
    t = np.clip((qr * abr + qc * abc) / np.where(ll > 0, ll, 1.0), 0.0, 1.0)
    dr, dc = qr - t * abr, qc - t * abc
    return np.sqrt(dr * dr + dc * dc)


def ragged_ranges(counts: np.ndarray):
    """Expand counts into ranges: ``owner`` repeats each index i ``counts[i]`` times and ``k``
    runs 0, 1, …, counts[i] − 1 within it (the repeat/cumsum idiom, written once)."""
    counts = np.asarray(counts, np.int64)
    owner = np.repeat(np.arange(len(counts)), counts)
    k = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
    return owner, k


def sample_segments(a: np.ndarray, b: np.ndarray, h: float):
    """Points every <= h along each segment a → b, both ends included.

    Returns
    -------
    points : (P, 2) ndarray of float64
    owner : (P,) ndarray of int64
        The segment each point lies on.
    """
    L = np.hypot(*(b - a).T) if len(a) else np.zeros(0)
    ns = np.ceil(L / h).astype(np.int64) + 1
    total = int(ns.sum())
    K = kernels(total)
    if K is not None:
        out = np.empty((total, 2))
        owner = np.empty(total, np.int64)
        K["sample_segments"](np.ascontiguousarray(a, np.float64),
                             np.ascontiguousarray(b, np.float64), ns, out, owner)  # fmt: skip
        return out, owner
    rep, k = ragged_ranges(ns)
    t = (k / np.maximum(ns - 1, 1)[rep])[:, None]
    return a[rep] + t * (b[rep] - a[rep]), rep


def cell_lists(key: np.ndarray, n_cells: int):
    """Items grouped by cell: ``order`` sorts them by `key`, and the items of cell k are
    ``order[starts[k]:starts[k + 1]]`` (a CSR layout for the kernels' neighbour searches)."""
    order = np.argsort(key, kind="stable")
    starts = np.r_[0, np.cumsum(np.bincount(key, minlength=n_cells))].astype(np.int64)
    return order, starts


def triangle_pixels(P: np.ndarray, H: int, W: int, chunk: int = 4_000_000):
    """The pixel centres each triangle covers, edges included, in chunks of bounded size.

    `P` is (T, 3, 2), vertices in (row, col) with pixel centres at whole numbers. Triangles are
    scan-converted row by row between their edge crossings (an edge lying on a row covers its
    centres). Yields ``(rows, cols, triangle)`` arrays, about `chunk` candidate pixels at a time;
    a centre on an edge shared by two triangles is yielded for both.
    """
    rows = P[:, :, 0]
    r0 = np.clip(np.ceil(rows.min(1) - 1e-9), 0, H - 1).astype(np.int64)
    r1 = np.clip(np.floor(rows.max(1) + 1e-9), 0, H - 1).astype(np.int64)
    nr = np.maximum(r1 - r0 + 1, 0)
    cost = np.cumsum(nr * (np.ptp(P[:, :, 1], axis=1) + 2))
    T, start = len(P), 0
    while start < T:
        base = cost[start - 1] if start else 0
        stop = max(int(np.searchsorted(cost, base + chunk, side="right")), start + 1)
        tri, k = ragged_ranges(nr[start:stop])
        tri += start
        r = (r0[tri] + k).astype(float)
        lo = np.full(len(tri), np.inf)
        hi = np.full(len(tri), -np.inf)
        for e in range(3):  # crossings of the row with each edge a -> b
            a, b = P[tri, e], P[tri, (e + 1) % 3]
            da, db = a[:, 0] - r, b[:, 0] - r
            crosses = (da * db <= 0) & (a[:, 0] != b[:, 0])
            t = np.where(crosses, da / np.where(crosses, da - db, 1.0), 0.0)
            c = a[:, 1] + t * (b[:, 1] - a[:, 1])
            lo = np.where(crosses, np.minimum(lo, c), lo)
            hi = np.where(crosses, np.maximum(hi, c), hi)
            flat = (da == 0) & (db == 0)  # an edge lying on the row
            lo = np.where(flat, np.minimum(lo, np.minimum(a[:, 1], b[:, 1])), lo)
            hi = np.where(flat, np.maximum(hi, np.maximum(a[:, 1], b[:, 1])), hi)
        c0 = np.clip(np.ceil(lo - 1e-9), 0, W).astype(np.int64)
        c1 = np.clip(np.floor(hi + 1e-9), -1, W - 1).astype(np.int64)
        span, j = ragged_ranges(np.maximum(c1 - c0 + 1, 0))
        yield r[span].astype(np.int64), c0[span] + j, tri[span]
        start = stop


def unique_rows(a: np.ndarray, return_inverse: bool = False):
    """`np.unique(a, axis=0)` for a 2D integer array (rows sorted lexicographically, and the
    inverse as a flat array if asked), by one mixed-radix int64 key per row where the columns'
    ranges allow it: ``np.unique`` on rows sorts them as opaque bytes, 10-50x slower."""
    a = np.asarray(a)
    keyed = a.ndim == 2 and a.dtype.kind in "iub" and a.shape[0] > 0 and a.shape[1] > 0
    if keyed:
        lo = a.min(axis=0).astype(np.int64)
        span = a.max(axis=0).astype(np.int64) - lo + 1
        keyed = float(np.prod(span.astype(np.float64))) < 2.0**62
    if not keyed:
        out = np.unique(a, axis=0, return_inverse=return_inverse)
        return (out[0], np.asarray(out[1]).ravel()) if return_inverse else out
    key = np.zeros(a.shape[0], np.int64)
    for c in range(a.shape[1]):  # the first column most significant: lexicographic order
        key = key * span[c] + (a[:, c].astype(np.int64) - lo[c])
    if return_inverse:
        uk, inv = np.unique(key, return_inverse=True)
    else:
        uk = unique_values(key)
    rows = np.empty((len(uk), a.shape[1]), np.int64)
    rest = uk
    for c in range(a.shape[1] - 1, -1, -1):
        rest, rows[:, c] = np.divmod(rest, span[c])
        rows[:, c] += lo[c]
    rows = rows.astype(a.dtype)
    return (rows, inv.ravel()) if return_inverse else rows


def unique_values(a: np.ndarray) -> np.ndarray:
    """`np.unique(a)` of a flattened array, by a sort: numpy 2.3+ takes a hash table for plain
    `np.unique`, measured 10-25x slower than sorting on 10^6 int64 keys."""
    s = np.sort(np.asarray(a).ravel())
    if len(s) < 2:
        return s
    keep = np.empty(len(s), bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    if s.dtype.kind == "f":  # NaNs compare unequal: keep one, as np.unique does
        nan = np.isnan(s)
        if nan.any():
            keep &= ~nan
            keep[np.argmax(nan)] = True
    return s[keep]


def triangle_keys(*blocks):
    """One int64 key per triangle of each block (rows of vertex ids, any order), equal for the
    same three vertices and ordered as their sorted triples: no product of ids, which passes
    2^63 beyond two million nodes."""
    rows = np.sort(np.concatenate(blocks), axis=1)
    ids = unique_rows(rows, return_inverse=True)[1].astype(np.int64)
    ends = np.cumsum([len(b) for b in blocks])
    return np.split(ids, ends[:-1])
