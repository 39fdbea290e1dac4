"""The mesh's labels against the image's: the rank of each triangle's label in the image's label
order, and the mesh's edges between two labels."""

from __future__ import annotations

import numpy as np

from .._mesh import Mesh, edge_table

__all__ = ["interface_segments", "phase_boundary", "ranks_of_triangles"]


def ranks_of_triangles(mesh: Mesh, values: np.ndarray):
    """The rank of each triangle's label (rank L for a label absent from the image) and
    whether the label is in the image."""
    L = len(values)
    sorted_vals = np.sort(values)
    pos = np.clip(np.searchsorted(sorted_vals, mesh.phase), 0, L - 1)
    known = sorted_vals[pos] == mesh.phase
    rank_of_tri = np.where(known, np.argsort(values)[pos], L).astype(np.int64)
    return rank_of_tri, known


def phase_boundary(mesh: Mesh, *, table=None) -> np.ndarray:
    """(F, 2) edges of L(X): the edges between triangles of different phases."""
    edges, tri, _ = table if table is not None else edge_table(mesh.triangles, mesh.n_points)
    both = tri[:, 1] >= 0
    differ = np.zeros(len(edges), bool)
    differ[both] = mesh.phase[tri[both, 0]] != mesh.phase[tri[both, 1]]
    return edges[differ]


def interface_segments(mesh: Mesh, rank_of_tri: np.ndarray, LL: int, table):
    """The mesh's edges between two labels: their ends (a, b) and the pair code of the two
    labels (``lo * LL + hi`` of their ranks). A periodic mesh's are found on the torus."""
    edges, etri, _ = table
    both = etri[:, 1] >= 0
    ra = rank_of_tri[etri[:, 0]]
    rb = np.where(both, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
    differ = both & (ra != rb)
    m_pair = (np.minimum(ra, rb) * LL + np.maximum(ra, rb))[differ]
    return mesh.points[edges[differ, 0]], mesh.points[edges[differ, 1]], m_pair
