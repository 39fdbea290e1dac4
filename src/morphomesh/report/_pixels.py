"""The pixel check: which pixel centres lie in a triangle of their own label, and in which mesh
component (by a sweep across the interfaces, or by scan-converting every triangle)."""

from __future__ import annotations

import numpy as np

from .._geometry import ragged_ranges, triangle_pixels
from .._kernels import kernels
from .._mesh import Mesh
from ._topology import triangle_components

__all__ = ["pixel_check", "pixel_phase", "sweep_pixel_ranks"]


def sweep_pixel_ranks(mesh: Mesh, rank_of_tri, comp, table, R):
    """Label rank and mesh component under every pixel centre, by sweeping each pixel row
    across the interfaces only; None when the mesh is not a partition of its rectangle.

    In a conforming mesh (every interior edge shared by two triangles in opposite directions,
    positive areas, the boundary on the rectangle) the label along a row changes only where the
    row crosses an edge between two labels, and starts with the triangle on the left side. A
    crossing counts half-open (lowest end included), so a row through a vertex meets each of
    its edges at most once; crossings at one point are taken in the order of their columns just
    below the row. Centres lying on an interface (within 1e-9 px) are in both labels.

    Returns (own, component, alternatives): whether each centre lies in its label in `R` (the
    image's ranks), the mesh component there (-1 where not), and the (row, col, rank,
    component) of the other side at centres on an interface.
    """
    H, W = mesh.shape
    pts, tris = mesh.points, mesh.triangles
    edges, etri, count = table
    both = etri[:, 1] >= 0
    r0 = rank_of_tri[etri[:, 0]]
    r1 = np.where(both, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
    inter = both & (r0 != r1)
    bnd = count == 1
    left = bnd & np.isclose(pts[edges[:, 0], 1], -0.5) & np.isclose(pts[edges[:, 1], 1], -0.5)
    sel = np.flatnonzero(inter | left)
    a, b = pts[edges[sel, 0]], pts[edges[sel, 1]]
    t0, t1 = etri[sel, 0], etri[sel, 1]
    # which of the two triangles lies on the +column side of each edge
    third = tris[t0].sum(1) - edges[sel, 0] - edges[sel, 1]
    d = b - a
    s0 = d[:, 0] * (pts[third, 1] - a[:, 1]) - d[:, 1] * (pts[third, 0] - a[:, 0])
    t0_right = (s0 > 0) == (d[:, 0] > 0)
    right = np.where(t0_right | (t1 < 0), t0, t1)
    # rows crossed, half-open: min(y) <= r < max(y)
    ylo, yhi = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    rlo = np.maximum(np.ceil(ylo), 0).astype(np.int64)
    rhi = np.minimum(np.ceil(yhi) - 1, H - 1).astype(np.int64)
    n = np.where(d[:, 0] != 0, np.maximum(rhi - rlo + 1, 0), 0)
    e, k = ragged_ranges(n)
    r = rlo[e] + k
    slope = d[e, 1] / d[e, 0]
    x = a[e, 1] + (r - a[e, 0]) * slope
    order = np.lexsort((slope, x, r))
    e, r, x = e[order], r[order], x[order]
    if not np.array_equal(np.bincount(r[left[sel][e]], minlength=H), np.ones(H, np.int64)):
        return None  # a row not entered exactly once from the left side: not a partition
    ranks = rank_of_tri[right[e]]
    comps = comp[right[e]]
    first = np.r_[True, r[1:] != r[:-1]]
    c_first = np.clip(np.floor(x + 1e-9).astype(np.int64) + 1, 0, W)
    dr = np.diff(np.r_[0, ranks])
    dc = np.diff(np.r_[0, comps])
    dr[first], dc[first] = ranks[first], comps[first]
    # the label changes placed at their columns and summed along each row, in bands of rows
    # so that the temporaries stay small (the outputs are int32: ranks and components fit)
    # only whether each centre is in its own label, and the component there, are kept
    own_px = np.empty((H, W), bool)
    compo = np.empty((H, W), np.int32)
    K = kernels(H * W)
    if K is not None:  # one pass over the pixels: the same values, no temporaries
        K["sweep_rows"](
            r, c_first, ranks.astype(np.int64), comps.astype(np.int64),
            np.ascontiguousarray(R), own_px, compo,
        )  # fmt: skip
    band = max(1, (1 << 22) // (W + 1))
    bounds = np.searchsorted(r, np.arange(0, H + band, band))
    for k, r0 in enumerate(range(0, H if K is None else 0, band)):
        r1 = min(r0 + band, H)
        i, j = bounds[k], bounds[k + 1]
        flat = (r[i:j] - r0) * (W + 1) + c_first[i:j]
        n = (r1 - r0) * (W + 1)
        got = []
        for delta in (dr, dc):
            row = np.bincount(flat, weights=delta[i:j], minlength=n).reshape(r1 - r0, W + 1)
            got.append(np.cumsum(row, 1)[:, :W])
        own = got[0] == R[r0:r1]
        own_px[r0:r1] = own
        compo[r0:r1] = np.where(own, got[1], -1)
    # centres on an interface: on a crossing, or on an interface edge lying on the row
    xr = np.rint(x)
    on = (np.abs(x - xr) <= 1e-9) & (xr >= 0) & (xr < W) & ~left[sel][e]
    alt = [np.stack([r[on], xr[on].astype(np.int64), ranks[on], comps[on]], 1)]
    flat_e = inter & (pts[edges[:, 0], 0] == pts[edges[:, 1], 0])
    if flat_e.any():
        fe = np.flatnonzero(flat_e)
        y = pts[edges[fe, 0], 0]
        on_row = (np.abs(y - np.rint(y)) <= 1e-9) & (np.rint(y) >= 0) & (np.rint(y) < H)
        fe, y = fe[on_row], np.rint(y[on_row]).astype(np.int64)
        xa, xb = pts[edges[fe, 0], 1], pts[edges[fe, 1], 1]
        c0 = np.clip(np.ceil(np.minimum(xa, xb) - 1e-9), 0, W).astype(np.int64)
        c1 = np.clip(np.floor(np.maximum(xa, xb) + 1e-9), -1, W - 1).astype(np.int64)
        f, k = ragged_ranges(np.maximum(c1 - c0 + 1, 0))
        for t in (etri[fe, 0], etri[fe, 1]):
            alt.append(np.stack([y[f], c0[f] + k, rank_of_tri[t[f]], comp[t[f]]], 1))
    return own_px, compo, np.concatenate(alt)


def pixel_phase(mesh: Mesh, labels=None, *, chunk: int = 4_000_000, components=None):
    """Which triangles cover each pixel centre.

    Triangles are scan-converted row by row: on each pixel row a triangle covers the pixel
    centres between its two edge crossings (edges included, so a centre on a shared edge is
    covered by both triangles).

    Parameters
    ----------
    mesh : Mesh
    labels : (M, N) array_like of int, optional
        The label image; without it, a binary image is assumed from the mesh's phases 0/1.

    Returns
    -------
    own : (M, N) ndarray of bool
        The pixel centre lies in (or on the boundary of) a triangle of its own label.
    component : (M, N) ndarray of int64
        The component (same-label triangles joined by shared edges) of such a triangle, -1 if
        none.
    n_components : int
    """
    H, W = mesh.shape
    lab = np.asarray(labels, np.int64) if labels is not None else None
    comp, n_comp = components if components is not None else triangle_components(mesh)
    own = np.zeros((H, W), bool)
    component = np.full((H, W), -1, np.int64)
    for pr, pc, t_of in triangle_pixels(mesh.points[mesh.triangles], H, W, chunk):
        ph = mesh.phase[t_of]
        img = lab[pr, pc] if lab is not None else ph
        sel = ph == img
        own[pr[sel], pc[sel]] = True
        component[pr[sel], pc[sel]] = comp[t_of[sel]]
    return own, component, int(n_comp)


def pixel_check(mesh: Mesh, labels, R, rank_of_tri, comp, n_comp, table, partition: bool):
    """Whether each pixel centre lies in a triangle of its own label, and the mesh component
    there (-1 where not): by a sweep across the interfaces when the mesh partitions the
    rectangle (`partition`: it passed the conformity check), else by scan-converting every
    triangle. `R` are the image's label ranks, `rank_of_tri` the triangles'."""
    swept = None
    if partition:
        swept = sweep_pixel_ranks(mesh, rank_of_tri, comp, table, R)
    if swept is None:
        return pixel_phase(mesh, labels, components=(comp, n_comp))[:2]
    own, component, alt = swept
    if len(alt):
        rr, cc, ar, ac = alt.T
        hit = ar == R[rr, cc]
        own[rr[hit], cc[hit]] = True
        component[rr[hit], cc[hit]] = ac[hit]
    return own, component
