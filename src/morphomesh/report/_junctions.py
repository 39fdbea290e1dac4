"""The adjacency and junction checks: which labels touch which, and where three labels (or two on
the image border) meet, image against mesh."""

from __future__ import annotations

import numpy as np

from .._light import cKDTree
from .._mesh import Mesh
from ._topology import vertex_labels

__all__ = [
    "compare_adjacency",
    "compare_junctions",
    "image_junctions",
    "junction_corners",
    "mesh_junctions",
]


def compare_adjacency(values, LL, c_pair, m_pair) -> dict:
    """Which labels touch which: image vs mesh."""
    L = LL - 1
    img_adj, mesh_adj = np.unique(c_pair), np.unique(m_pair)

    def named(codes):
        return [[int(values[c // LL]), int(values[c % LL])] for c in codes if c % LL < L]

    return {
        "image_pairs": int(len(img_adj)),
        "mesh_pairs": int(len(mesh_adj)),
        "match": bool(np.array_equal(img_adj, mesh_adj)),
        "missing_in_mesh": named(np.setdiff1d(img_adj, mesh_adj)[:20]),
        "extra_in_mesh": named(np.setdiff1d(mesh_adj, img_adj)[:20]),
    }


def junction_corners(a, b, c, d) -> np.ndarray:
    """The corners (a b / c d around each) where three or four labels meet, three-label
    saddles excepted (the diagonal label bridges them)."""
    n_distinct = (
        1 + (b != a).astype(np.int8) + ((c != a) & (c != b)) + ((d != a) & (d != b) & (d != c))
    )
    saddle = ((a == d) & (a != b) & (a != c)) | ((b == c) & (b != a) & (b != d))
    return (n_distinct >= 3) & ~saddle


def image_junctions(R: np.ndarray) -> np.ndarray:
    """(J, 2) corners where three or four labels meet (three-label saddles excepted: the
    diagonal label bridges them), and where an interface meets the image border."""
    H, W = R.shape
    if R.size and int(R.max()) - int(R.min()) <= 1:  # two labels: no corner holds three
        inner = np.zeros((0, 2))
    else:
        i, j = np.nonzero(junction_corners(R[:-1, :-1], R[:-1, 1:], R[1:, :-1], R[1:, 1:]))
        inner = np.c_[i + 0.5, j + 0.5]
    top = np.flatnonzero(R[0, :-1] != R[0, 1:])
    bottom = np.flatnonzero(R[-1, :-1] != R[-1, 1:])
    left = np.flatnonzero(R[:-1, 0] != R[1:, 0])
    right = np.flatnonzero(R[:-1, -1] != R[1:, -1])
    border = np.concatenate(
        [
            np.c_[np.full(len(top), -0.5), top + 0.5],
            np.c_[np.full(len(bottom), H - 0.5), bottom + 0.5],
            np.c_[left + 0.5, np.full(len(left), -0.5)],
            np.c_[right + 0.5, np.full(len(right), W - 0.5)],
        ]
    )
    return np.concatenate([inner, border]).reshape(-1, 2)


def mesh_junctions(mesh: Mesh, rank_of_tri: np.ndarray, L: int, vl=None) -> np.ndarray:
    """(J, 2) mesh vertices where three or more labels meet, or two on the image border
    (`vl`: `vertex_labels`, if already computed)."""
    H, W = mesh.shape
    vl = vertex_labels(mesh, rank_of_tri, L) if vl is None else vl
    n_lab = np.bincount(vl // L, minlength=mesh.n_points)
    p = mesh.points
    on_rect = (
        np.isclose(p[:, 0], -0.5)
        | np.isclose(p[:, 0], H - 0.5)
        | np.isclose(p[:, 1], -0.5)
        | np.isclose(p[:, 1], W - 0.5)
    )
    return p[(n_lab >= 3) | (on_rect & (n_lab >= 2))]


def compare_junctions(R, mesh, rank_of_tri, LL, ji=None, vl=None) -> dict:
    """Image junctions against mesh vertices where three labels (or two on the border) meet
    (`ji`: `image_junctions(R)`, `vl`: `vertex_labels`, if already computed)."""
    ji = image_junctions(R) if ji is None else ji
    jm = mesh_junctions(mesh, rank_of_tri, LL, vl=vl)
    d_im = cKDTree(jm).query(ji)[0] if len(jm) and len(ji) else np.full(len(ji), np.inf)
    d_mi = cKDTree(ji).query(jm)[0] if len(jm) and len(ji) else np.full(len(jm), np.inf)
    dist = float(max(d_im.max(initial=0.0), d_mi.max(initial=0.0)))
    return {
        "image": int(len(ji)),
        "mesh": int(len(jm)),
        "max_distance": dist,
        "match": bool(len(ji) == len(jm) and dist <= 1.0),
    }
