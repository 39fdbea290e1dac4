"""The topology check: components and holes (Euler characteristic) of every label, in the image
under the saddle rule and in the mesh, and whether their components map one to one."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix

from .._kernels import kernels
from .._labels import label_order, saddle_joins
from .._light import connected_components
from .._mesh import Mesh, edge_table
from .._validate import as_labels, check_connectivity

__all__ = [
    "as_label_image",
    "corner_labels",
    "count_by_label",
    "image_components",
    "image_euler",
    "image_topology",
    "merge_components",
    "mesh_euler",
    "one_to_one",
    "per_label",
    "split_diagonals",
    "topology",
    "triangle_components",
    "vertex_labels",
]


def topology(labels, *, connectivity: int = 2) -> dict:
    """Components and holes of every label in the image, under the saddle rule.

    A binary mask is the labels 0 (Xᶜ) and 1 (X); X uses `connectivity` and Xᶜ the dual one.
    In a label image, pixels join by shared edges and through the corners the rule of
    `boundary_graph` joins; a hole of a label is a bounded component of the rest of the image.

    Returns
    -------
    dict
        ``{label value: {"components": c, "holes": h}}``.
    """
    conn = check_connectivity(connectivity)
    lab = as_label_image(labels)
    order = label_order(lab)
    R, L = order.ranks, order.n_labels
    comp, n = image_components(R, conn)
    return per_label(order.values, count_by_label(comp, n, R, L), image_euler(R, L, conn))


def image_topology(R: np.ndarray, values, connectivity: int):
    """Components of every label under the saddle rule (per pixel, and how many), and
    ``{label: {"components", "holes"}}``."""
    LL = len(values) + 1
    comp, n = image_components(R, connectivity)
    n_by_label = count_by_label(comp, n, R, LL)
    return comp, n, per_label(values, n_by_label, image_euler(R, LL, connectivity))


def image_components(R: np.ndarray, connectivity: int):
    """Components of every label under the saddle rule: (component per pixel, count)."""
    from scipy import ndimage as ndi
    from skimage.measure import label as cc_label

    K = kernels(R.size)
    if K is not None and R.size:  # union-find in one pass, the same numbering
        main, anti = saddle_joins(R, connectivity)
        comp = np.empty(R.shape, np.int32)
        binary = bool(R.max() <= 1 and R.min() >= 0)
        n = K["image_components"](np.ascontiguousarray(R), main, anti, binary, comp)
        return comp, int(n)
    if R.max(initial=0) <= 1:  # two labels: each labelled alone, in int32 (half the memory)
        cross = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], bool)
        x = R == 1
        comp, n1 = ndi.label(x, structure=cross, output=np.int32)
        bg, _ = ndi.label(~x, structure=cross, output=np.int32)
        del x
        comp -= 1
        np.add(bg, n1 - 1, out=comp, where=bg > 0)
        del bg
    else:
        comp = cc_label(R, background=-1, connectivity=1)
        comp = comp.astype(np.int32) - np.int32(1)  # components fit in int32
    n = int(comp.max()) + 1 if comp.size else 0
    main, anti = saddle_joins(R, connectivity)
    i, j = np.nonzero(main)
    k, m = np.nonzero(anti)
    u = np.r_[comp[i, j], comp[k, m + 1]]
    v = np.r_[comp[i + 1, j + 1], comp[k + 1, m]]
    return merge_components(comp, n, u, v)


def merge_components(comp: np.ndarray, n: int, u: np.ndarray, v: np.ndarray):
    """The `n` components `comp` with each pair (u[k], v[k]) made one: (component per item,
    count), numbered as scipy numbers the components of the graph of the pairs."""
    if len(u):
        g = coo_matrix((np.ones(len(u)), (u, v)), shape=(n, n))
        n, merged = connected_components(g, directed=False)
        comp = merged.astype(np.int32)[comp]
    return comp, int(n)


def image_euler(R: np.ndarray, L: int, connectivity: int) -> np.ndarray:
    """(L,) Euler characteristic V - E + F of each label's pixels as closed squares, the corner
    of two diagonal pixels that the rule does not join counted once for each."""
    H, W = R.shape
    if int(R.max()) <= 1 and L >= 2:  # two labels: the same counts on boolean arrays
        out = np.zeros(L, np.int64)
        x = R == 1
        for k, m in ((1, x), (0, ~x)):
            F = int(np.count_nonzero(m))
            E = (
                4 * F
                - int(np.count_nonzero(m[:-1] & m[1:]))
                - int(np.count_nonzero(m[:, :-1] & m[:, 1:]))
            )
            P = np.pad(m, 1)
            V = int(np.count_nonzero(P[:-1, :-1] | P[:-1, 1:] | P[1:, :-1] | P[1:, 1:]))
            # a diagonal pair of m that the rule does not join: that corner counts twice
            diag = (m[:-1, :-1] & m[1:, 1:] & ~m[:-1, 1:] & ~m[1:, :-1]) | (
                m[:-1, 1:] & m[1:, :-1] & ~m[:-1, :-1] & ~m[1:, 1:]
            )
            joins = (k == 1) == (connectivity == 2)
            out[k] = V + (0 if joins else int(np.count_nonzero(diag))) - E + F
        return out
    F = np.bincount(R.ravel(), minlength=L)
    shared = np.bincount(R[:-1, :][R[:-1, :] == R[1:, :]], minlength=L) + np.bincount(
        R[:, :-1][R[:, :-1] == R[:, 1:]], minlength=L
    )
    E = 4 * F - shared
    P = np.pad(R, 1, constant_values=-1)
    V = corner_labels(P[:-1, :-1], P[:-1, 1:], P[1:, :-1], P[1:, 1:], L)
    tl, tr, bl, br = R[:-1, :-1], R[:-1, 1:], R[1:, :-1], R[1:, 1:]
    V += split_diagonals(tl, tr, bl, br, *saddle_joins(R, connectivity), L)
    return V - E + F


def corner_labels(a, b, c, d, L: int) -> np.ndarray:
    """(L,) how many pixel corners each label touches, from the four pixels around every
    corner (a b / c d; -1 outside the image): each label present counts once, at its first
    place among a, b, c, d."""
    return (
        np.bincount(a[a >= 0], minlength=L)
        + np.bincount(b[(b >= 0) & (b != a)], minlength=L)
        + np.bincount(c[(c >= 0) & (c != a) & (c != b)], minlength=L)
        + np.bincount(d[(d >= 0) & (d != a) & (d != b) & (d != c)], minlength=L)
    )


def split_diagonals(tl, tr, bl, br, main, anti, L: int) -> np.ndarray:
    """(L,) per label, the corners where two of its diagonal pixels meet and the saddle rule
    (`main`, `anti`: `saddle_joins`) does not join them: each such corner is two vertices."""
    d_main = (tl == br) & (tl != tr) & (tl != bl)
    d_anti = (tr == bl) & (tr != tl) & (tr != br)
    return np.bincount(tl[d_main & ~main], minlength=L) + np.bincount(
        tr[d_anti & ~anti], minlength=L
    )


def count_by_label(comp: np.ndarray, n: int, ranks: np.ndarray, minlength: int) -> np.ndarray:
    """Components per label rank, from the component and the rank of every item."""
    first = np.zeros(n, np.int64)
    first[comp.ravel()] = ranks.ravel()
    return np.bincount(first, minlength=minlength)


def per_label(values, n_comp: np.ndarray, chi: np.ndarray) -> dict:
    """``{label: {"components", "holes"}}``: holes = components − Euler characteristic."""
    return {
        int(values[k]): {"components": int(n_comp[k]), "holes": int(n_comp[k] - chi[k])}
        for k in range(len(values))
    }


def one_to_one(img_comp, n_img, component, n_comp) -> bool:
    """Every image component meets exactly one mesh component (at the pixel centres covered by
    its own label) and every mesh component exactly one image component."""
    # the answer depends on the set of (image, mesh) component pairs only: a pixel whose pair
    # is that of the pixel before it (in raster order) adds nothing, so only the pixels where
    # the pair changes are read (a few per row instead of every pixel)
    ic_all, mc_all = np.ravel(img_comp), np.ravel(component)
    sel = mc_all >= 0
    sel[1:] &= (ic_all[1:] != ic_all[:-1]) | (mc_all[1:] != mc_all[:-1])
    ic, mc = ic_all[sel], mc_all[sel]
    m_of_i = np.full(n_img, -1, np.int64)
    m_of_i[ic] = mc
    i_of_m = np.full(n_comp, -1, np.int64)
    i_of_m[mc] = ic
    return bool(
        n_img == n_comp
        and np.all(m_of_i >= 0)
        and np.all(i_of_m >= 0)
        and np.array_equal(m_of_i[ic], mc)
        and np.array_equal(i_of_m[mc], ic)
    )


def triangle_components(mesh: Mesh, table=None):
    """Components of same-phase triangles joined by a shared edge: (component per triangle,
    number of components)."""
    _, tri, _ = table if table is not None else edge_table(mesh.triangles, mesh.n_points)
    both = tri[:, 1] >= 0
    t0, t1 = tri[both, 0], tri[both, 1]
    same = mesh.phase[t0] == mesh.phase[t1]
    T = mesh.n_triangles
    K = kernels(T)
    if K is not None:  # union-find, the same numbering
        comp = np.empty(T, np.int32)
        n = K["components"](T, t0[same], t1[same], comp)
        return comp, int(n)
    g = coo_matrix((np.ones(same.sum()), (t0[same], t1[same])), shape=(T, T))
    return connected_components(g, directed=False)[::-1]


def mesh_euler(mesh: Mesh, rank_of_tri: np.ndarray, L: int, table, vl=None) -> np.ndarray:
    """(L,) Euler characteristic of each label's closed triangles (`vl`: `vertex_labels`, if
    already computed)."""
    edges, etri, _ = table
    F = np.bincount(rank_of_tri, minlength=L)
    both = etri[:, 1] >= 0
    r0 = rank_of_tri[etri[:, 0]]
    r1 = np.where(both, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
    E = np.bincount(r0, minlength=L) + np.bincount(r1[both & (r1 != r0)], minlength=L)
    vl = vertex_labels(mesh, rank_of_tri, L) if vl is None else vl
    V = np.bincount(vl % L, minlength=L)
    return V - E + F


def vertex_labels(mesh: Mesh, rank_of_tri: np.ndarray, L: int) -> np.ndarray:
    """The sorted distinct codes vertex * L + rank over the corners of the triangles (which
    labels meet at each vertex): `np.unique` of them, by a table of flags when it is small."""
    codes = mesh.triangles.ravel().astype(np.int64) * L + np.repeat(rank_of_tri, 3)
    n = int(mesh.n_points) * L
    if n > max(8 * len(codes), 1 << 20):
        return np.unique(codes)
    flags = np.zeros(n, bool)
    flags[codes] = True
    return np.flatnonzero(flags)


def as_label_image(labels) -> np.ndarray:
    arr = np.asarray(labels)
    if arr.dtype == bool:  # the labels 0/1, kept as bool (label_order reads it as such)
        if arr.ndim != 2:
            raise ValueError(f"expected a 2D image, got shape {arr.shape}")
        return arr
    return as_labels(arr)
