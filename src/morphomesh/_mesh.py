"""The mesh value: points, triangles, the phase of each triangle, and its edge sets."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["Mesh", "BORDER", "INTERFACE", "SIDE_NAMES"]

INTERFACE, BORDER = 0, 1
#: Names of the image sides, indexed by side code of border edges.
SIDE_NAMES = ("top", "right", "bottom", "left")


@dataclass(frozen=True, eq=False)
class Mesh:
    """A conforming triangle mesh of the whole image rectangle, every phase or label.

    Coordinates are (row, col) in pixels: pixel (i, j) is the square
    [i - 0.5, i + 0.5] × [j - 0.5, j + 0.5] and the mesh covers [-0.5, M - 0.5] × [-0.5, N - 0.5].
    Triangles are counter-clockwise in the exported frame (x = col, y = M - row), which is the
    same as positive orientation when (row, col) is read as (x, y).

    Attributes
    ----------
    points : (N, 2) ndarray of float64
    triangles : (T, 3) ndarray of int64
    phase : (T,) ndarray of int64
        The label under each triangle: the input's own label value (1 for X, 0 for Xᶜ in a
        binary image).
    edges : (F, 2) ndarray of int64
        The constrained edges: the interfaces between phases and the image border.
    edge_kind : (F,) ndarray of int8
        0 interface, 1 border.
    edge_side : (F,) ndarray of int8
        Side of the image for border edges (0 top, 1 right, 2 bottom, 3 left), -1 else.
    edge_phase : (F, 2) ndarray of int64
        Phase of the triangle on each side of the edge: first the triangle that runs through
        the edge as ``edges[k, 0] -> edges[k, 1]``, then the other one (-1 outside the image;
        where -1 is also a label, tell the two apart by ``edge_kind``).
    shape : tuple of int
        (M, N), the image shape.
    info : dict
        How the mesh was made (Triangle switches, counts).
    periodic_pairs : (K, 2) ndarray of int64 or None
        For a periodic mesh (``mesh_image(..., periodic=True)``): each vertex on the left side
        (column -0.5) with its partner on the right side (column N - 0.5) at the same row, by
        increasing row, then each vertex on the bottom side (row M - 0.5) with its partner on
        the top side (row -0.5) at the same column, by increasing column (the left/bottom
        vertex first). The four corners are tied together. None for a mesh that is not
        periodic.
    """

    points: np.ndarray
    triangles: np.ndarray
    phase: np.ndarray
    edges: np.ndarray
    edge_kind: np.ndarray
    edge_side: np.ndarray
    edge_phase: np.ndarray
    shape: tuple
    info: dict = field(default_factory=dict)
    periodic_pairs: np.ndarray | None = None

    @property
    def periodic(self) -> bool:
        """The mesh is periodic: its opposite sides match vertex for vertex."""
        return self.periodic_pairs is not None

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)

    def areas(self) -> np.ndarray:
        """(T,) signed area of each triangle, in square pixels (positive: counter-clockwise)."""
        p = self.points[self.triangles]
        a = p[:, 1] - p[:, 0]
        b = p[:, 2] - p[:, 0]
        return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])

    def angles(self) -> np.ndarray:
        """(T, 3) interior angles of each triangle, in degrees."""
        p = self.points[self.triangles]
        out = np.empty((len(p), 3))
        for k in range(3):
            u = p[:, (k + 1) % 3] - p[:, k]
            v = p[:, (k + 2) % 3] - p[:, k]
            cos = (u * v).sum(1) / np.maximum(
                np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1), 1e-300
            )
            out[:, k] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        return out

    def refined(self) -> Mesh:
        """The mesh with every triangle split in four at its edge midpoints (for convergence
        studies: the geometry, phases, edge sets and periodicity stay; a periodic mesh stays
        periodic, its midpoints on opposite sides matching)."""
        from ._metrics import edge_table

        n = self.n_points
        tri = self.triangles
        edges, _, _ = edge_table(tri, n)
        key = edges[:, 0] * n + edges[:, 1]  # sorted: edge_table returns them in key order

        def mid(a, b):
            return n + np.searchsorted(key, np.minimum(a, b) * n + np.maximum(a, b))

        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        triangles = np.concatenate(
            [np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]]
        )
        points = np.concatenate(
            [self.points, 0.5 * (self.points[edges[:, 0]] + self.points[edges[:, 1]])]
        )
        e = self.edges
        m = mid(e[:, 0], e[:, 1]) if len(e) else np.zeros(0, np.int64)
        out = Mesh(
            points=points,
            triangles=triangles,
            phase=np.tile(self.phase, 4),
            edges=np.concatenate([np.c_[e[:, 0], m], np.c_[m, e[:, 1]]]).astype(np.int64),
            edge_kind=np.tile(self.edge_kind, 2),
            edge_side=np.tile(self.edge_side, 2),
            edge_phase=np.tile(self.edge_phase, (2, 1)),
            shape=self.shape,
            info=dict(self.info, refined=int(self.info.get("refined", 0)) + 1),
        )
        if self.periodic_pairs is None:
            return out
        from ._homogenize import periodic_pairs_of

        return replace(out, periodic_pairs=periodic_pairs_of(out, tol=0.0))

    @property
    def interface_edges(self) -> np.ndarray:
        """(F_i, 2) edges between two phases."""
        return self.edges[self.edge_kind == INTERFACE]

    def border_edges(self, side: str | int | None = None) -> np.ndarray:
        """Edges on the image border, all of them or those of one side ('top', 'right', …)."""
        sel = self.edge_kind == BORDER
        if side is not None:
            code = SIDE_NAMES.index(side) if isinstance(side, str) else int(side)
            sel &= self.edge_side == code
        return self.edges[sel]

    @property
    def phases(self) -> np.ndarray:
        """The phase labels present, sorted."""
        return np.unique(self.phase)

    def __repr__(self) -> str:
        return (
            f"Mesh({self.n_points} points, {self.n_triangles} triangles, "
            f"{len(np.unique(self.phase))} phases, {len(self.edges)} constrained edges, "
            f"shape={self.shape}{', periodic' if self.periodic_pairs is not None else ''})"
        )
