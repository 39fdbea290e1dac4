"""The periodic vertex pairs as the files hold them: left-right and bottom-top, oriented and
sorted, with the four corners."""

from __future__ import annotations

import numpy as np

from .._mesh import Mesh, check_pairs

__all__ = ["checked_pairs", "orient_pairs", "periodic_links"]


def orient_pairs(points: np.ndarray, shape, raw, tol: float = 1e-6):
    """Vertex pairs `raw` of opposite sides, sorted as ``Mesh.periodic_pairs`` sorts them.

    Each pair, in either order, must tie a left vertex to the right vertex at the same row, or a
    bottom vertex to the top vertex at the same column (`points` and `tol` in pixels). Returns
    (left-right pairs as (left, right) by increasing row, bottom-top pairs as (bottom, top) by
    increasing column), each pair once: ``np.concatenate`` of the two is the
    ``Mesh.periodic_pairs`` order.

    Raises ValueError for a pair that ties no such vertices.
    """
    h, w = shape
    pts = np.asarray(points, dtype=float)
    raw = np.asarray(raw, dtype=np.int64).reshape(-1, 2)
    if raw.size and (raw.min() < 0 or raw.max() >= len(pts)):
        raise ValueError(f"periodic pairs hold vertex indices outside 0..{len(pts) - 1}")

    def ties(a, b):
        pa, pb = pts[a], pts[b]
        lr = (
            (np.abs(pa[:, 1] + 0.5) <= tol)
            & (np.abs(pb[:, 1] - (w - 0.5)) <= tol)
            & (np.abs(pa[:, 0] - pb[:, 0]) <= tol)
        )
        bt = (
            (np.abs(pa[:, 0] - (h - 0.5)) <= tol)
            & (np.abs(pb[:, 0] + 0.5) <= tol)
            & (np.abs(pa[:, 1] - pb[:, 1]) <= tol)
        )
        return lr, bt

    a, b = raw[:, 0], raw[:, 1]
    lr, bt = ties(a, b)
    lr_r, bt_r = ties(b, a)
    bad = ~(lr | bt | lr_r | bt_r)
    if bad.any():
        i, j = raw[np.flatnonzero(bad)[0]]
        raise ValueError(
            f"{int(bad.sum())} periodic pairs do not tie a left (bottom) vertex to the right "
            f"(top) vertex at the same row (column), e.g. vertices {i} and {j}"
        )
    forward = lr | bt
    first, second = np.where(forward, a, b), np.where(forward, b, a)
    is_lr = lr | lr_r
    out = []
    for sel, axis in ((is_lr, 0), (~is_lr, 1)):
        pairs = np.unique(np.stack([first[sel], second[sel]], axis=1).reshape(-1, 2), axis=0)
        out.append(pairs[np.argsort(pts[pairs[:, 0], axis], kind="stable")].astype(np.int64))
    return out[0], out[1]


def periodic_links(mesh: Mesh):
    """The mesh's periodic pairs, checked and split: (left-right pairs by row, bottom-top
    pairs by column, the corner vertices {'bottom_left': i, ...}), or None for a mesh that is
    not periodic.

    Raises ValueError when the pairs do not tie each side vertex to its partner."""
    if mesh.periodic_pairs is None:
        return None
    try:  # every side vertex to its partner at the same row (column), nothing else
        check_pairs(mesh, mesh.periodic_pairs)
    except ValueError as exc:
        raise ValueError(f"mesh.periodic_pairs: {exc}") from None
    lr, bt = orient_pairs(mesh.points, mesh.shape, mesh.periodic_pairs)
    corners = {  # bottom-top pairs by column: the first at column -0.5, the last at N - 0.5
        "bottom_left": int(bt[0, 0]),
        "bottom_right": int(bt[-1, 0]),
        "top_right": int(bt[-1, 1]),
        "top_left": int(bt[0, 1]),
    }
    return lr, bt, corners


def checked_pairs(mesh: Mesh):
    """The mesh's periodic pairs, checked, in the order of ``Mesh.periodic_pairs``, or None."""
    links = periodic_links(mesh)
    return None if links is None else np.concatenate(links[:2])
