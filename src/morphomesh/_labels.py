"""The label image, as the stages and the report read it: its labels in priority order, the
saddle rule of a 2×2 block of pixels, the contour of every label, and the image wrapped around
its sides (a periodic tile).

Nothing here depends on how a mesh is made, so the stages and the fidelity report share it;
`label_order`, `label_contour` and `wrap` take images of any number of dimensions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._kernels import kernels
from ._validate import check_connectivity

__all__ = ["LabelOrder", "label_contour", "label_order", "saddle_joins", "wrap"]


@dataclass(frozen=True, eq=False)
class LabelOrder:
    """The labels of an image in priority order, and the image as ranks in that order.

    Attributes
    ----------
    values : (L,) ndarray of int64
        The label values; ``values[k]`` has rank k. The background 0, if present, comes first,
        then the others by increasing value.
    ranks : (M, N) ndarray of int32
        The rank of each pixel's label.
    """

    values: np.ndarray
    ranks: np.ndarray

    @property
    def n_labels(self) -> int:
        return len(self.values)

    def __repr__(self) -> str:
        return f"LabelOrder({self.n_labels} labels, shape={self.ranks.shape})"


def label_order(labels) -> LabelOrder:
    """Rank the labels of an integer image: background 0 lowest, then by value."""
    lab = np.asarray(labels)
    if lab.dtype == bool:
        lab = lab.view(np.uint8)
    # the kernels take a contiguous 2D int64 image (what as_labels gives)
    K = (
        kernels(lab.size)
        if lab.dtype == np.int64 and lab.ndim == 2 and lab.flags.c_contiguous
        else None
    )
    if K is not None and lab.size:
        lo_v, hi_v = (int(v) for v in K["value_range"](lab))
    else:
        lo_v, hi_v = (int(lab.min()), int(lab.max())) if lab.size else (0, 0)
    if hi_v - lo_v <= max(4 * lab.size, 1 << 16) and K is not None and lab.size:
        ranks = np.empty(lab.shape, np.int32)  # the same table, in one compiled pass
        values = K["ranks_by_table"](lab, lo_v, hi_v, ranks)
    elif hi_v - lo_v <= max(4 * lab.size, 1 << 16):  # a lookup table: O(N), no sort
        present = np.bincount((lab.ravel() - lo_v).astype(np.int64), minlength=hi_v - lo_v + 1)
        values = np.flatnonzero(present).astype(np.int64) + lo_v
        lut = np.zeros(hi_v - lo_v + 1, np.int32)
        lut[values - lo_v] = np.arange(len(values), dtype=np.int32)
        ranks = lut[lab - lo_v] if lo_v else lut[lab]
    else:
        values, inverse = np.unique(lab, return_inverse=True)
        values = values.astype(np.int64)
        ranks = inverse.reshape(lab.shape).astype(np.int32)
    zero = np.flatnonzero(values == 0)
    if len(zero) and zero[0] != 0:  # negative labels exist: move 0 to the front
        z = int(zero[0])
        perm = np.r_[z, np.arange(z), np.arange(z + 1, len(values))]
        new_rank = np.empty(len(values), np.int32)
        new_rank[perm] = np.arange(len(values), dtype=np.int32)
        ranks = new_rank[ranks]
        values = values[perm]
    return LabelOrder(values=values, ranks=ranks)


def saddle_joins(ranks: np.ndarray, connectivity: int = 2):
    """Which diagonal pairs of pixels are joined through their common corner: the saddle rule
    of a 2×2 block of pixels (see `boundary_graph`).

    Parameters
    ----------
    ranks : (M, N) ndarray of int
        Label ranks (see `label_order`): a higher rank has priority.
    connectivity : {1, 2}

    Returns
    -------
    main, anti : (M - 1, N - 1) ndarrays of bool
        ``main[i, j]``: pixels (i, j) and (i + 1, j + 1) have the same label and join through
        the corner between them; ``anti[i, j]``: pixels (i, j + 1) and (i + 1, j) do.
    """
    conn = check_connectivity(connectivity)
    tl, tr = ranks[:-1, :-1], ranks[:-1, 1:]
    bl, br = ranks[1:, :-1], ranks[1:, 1:]
    d_main = (tl == br) & (tl != tr) & (tl != bl)
    d_anti = (tr == bl) & (tr != tl) & (tr != br)
    two = d_main & d_anti  # a b / b a: priority decides
    if conn == 2:
        main_wins = tl > tr
    else:
        main_wins = tl < tr
    main = d_main & (~two | main_wins)
    anti = d_anti & (~two | ~main_wins)
    return main, anti


def label_contour(ranks) -> np.ndarray:
    """∂⁻ℓ for every label ℓ at once: the pixels sharing an edge with a pixel of another label.

    The image border belongs to the domain, not to any contour. In a binary image this is
    ∂⁻X ∪ ∂⁻(Xᶜ).

    Parameters
    ----------
    ranks : (M, N) array_like of int
        A label image (any integer values; any number of dimensions: neighbours share a
        face).

    Returns
    -------
    contour : (M, N) ndarray of bool
    """
    R = np.asarray(ranks)
    out = np.zeros(R.shape, bool)
    for axis in range(R.ndim):  # the two pixels of every pair of neighbours along the axis
        lo, hi = _shifted(R.ndim, axis)
        d = R[lo] != R[hi]
        out[lo] |= d
        out[hi] |= d
    return out


def _shifted(ndim: int, axis: int):
    """Index tuples of the two members of each pair of neighbours along `axis`."""
    lo, hi = [slice(None)] * ndim, [slice(None)] * ndim
    lo[axis], hi[axis] = slice(None, -1), slice(1, None)
    return tuple(lo), tuple(hi)


def wrap(a: np.ndarray, m: int) -> np.ndarray:
    """The image wrapped by `m` pixels on every side (the tile repeated periodically)."""
    return np.pad(a, m, mode="wrap")
