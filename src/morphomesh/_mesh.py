"""The mesh value: points, triangles, the phase of each triangle, its edge sets, and what
every user of a mesh reads off it: its edge table and the pairing of its opposite sides."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ._geometry import unique_rows, unique_values
from ._kernels import kernels

__all__ = [
    "BORDER",
    "INTERFACE",
    "SIDE_NAMES",
    "Mesh",
    "area_bound",
    "check_pairs",
    "edge_table",
    "junction_edges",
    "pair_graph",
    "periodic_pairs_of",
    "side_pairs",
]

INTERFACE, BORDER = 0, 1
#: Names of the image sides, indexed by side code of border edges.
SIDE_NAMES = ("top", "right", "bottom", "left")


def area_bound(pixels):
    """The largest error, in px², on the mesh area of a label of `pixels` pixels that
    ``exact_areas`` allows and the report accepts: 0.001·n + 0.5."""
    return 0.001 * np.asarray(pixels, np.float64) + 0.5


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


# --- the edge table --------------------------------------------------------------------------


def edge_table(triangles: np.ndarray, n_points: int, *, directions: bool = False):
    """Unique edges of a triangulation and the triangles on each side.

    With ``directions=True`` a fourth array is returned: how many triangles run along each
    edge from its lower to its higher vertex (1 for an interior edge of a consistently
    oriented mesh).

    Returns
    -------
    edges : (F, 2) ndarray of int64
        Sorted vertex pairs.
    tri : (F, 2) ndarray of int64
        The triangles sharing each edge (-1 where only one does).
    count : (F,) ndarray of int64
        How many triangles use each edge.
    """
    tris = np.asarray(triangles, dtype=np.int64)
    K = kernels(3 * len(tris))
    if K is not None and len(tris) and 0 <= tris.min() and tris.max() < n_points:
        # the same tables: a counting sort by the lower vertex, one pass over the sorted edges
        tris = np.ascontiguousarray(tris)
        m = 3 * len(tris)
        order = np.empty(m, np.int64)
        K["edge_order"](tris, int(n_points), order)
        edges, tri = np.empty((m, 2), np.int64), np.empty((m, 2), np.int64)
        count, forward = np.empty(m, np.int64), np.empty(m, np.int64)
        F = K["edge_groups"](tris, order, edges, tri, count, forward)
        edges, tri, count, forward = (x[:F].copy() for x in (edges, tri, count, forward))
        return (edges, tri, count, forward) if directions else (edges, tri, count)
    a = tris[:, [0, 1, 2]].ravel()
    b = tris[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * n_points + hi
    owner = np.repeat(np.arange(len(tris)), 3)
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    first = np.r_[True, key[1:] != key[:-1]]
    uid = np.cumsum(first) - 1
    count = np.bincount(uid)
    ukey = key[first]
    edges = np.stack([ukey // n_points, ukey % n_points], 1)
    tri = np.full((len(ukey), 2), -1, np.int64)
    tri[uid[first], 0] = owner[first]
    second = ~first
    tri[uid[second], 1] = owner[second]
    if directions:
        forward = np.bincount(uid, weights=(a < b)[order], minlength=len(ukey)).astype(np.int64)
        return edges, tri, count, forward
    return edges, tri, count


# --- the pairing of opposite sides -----------------------------------------------------------


def periodic_pairs_of(mesh, tol: float = 1e-9) -> np.ndarray:
    """The vertex pairs on opposite sides of a mesh whose sides match.

    Every vertex on the left side (column -0.5) is paired with the vertex on the right side
    (column W - 0.5) at the same row, and every vertex on the bottom side (row H - 0.5) with the
    vertex on the top side (row -0.5) at the same column; a corner is on two sides, so the
    four corners end up tied together.

    Parameters
    ----------
    mesh : Mesh
    tol : float
        Largest coordinate difference of a pair, in pixels.

    Returns
    -------
    pairs : (K, 2) ndarray of int64
        The left/bottom vertex, then its right/top partner: first the left-right pairs by
        increasing row, then the bottom-top pairs by increasing column.

    Raises
    ------
    ValueError
        Some side vertices have no partner at the same row (column) on the opposite side (the
        message counts them).
    """
    pts = np.asarray(mesh.points, dtype=float)
    pairs, unmatched = side_pairs(pts, mesh.shape, tol)
    if unmatched[0] or unmatched[1]:
        raise ValueError(
            f"the mesh is not periodic: {unmatched[0]} vertices on the left/right sides and "
            f"{unmatched[1]} on the bottom/top sides have no partner at the same row (column) "
            f"on the opposite side (tol={tol:g} px); mesh with periodic=True or homogenize "
            "with boundary='dirichlet'"
        )
    return pairs


def check_pairs(mesh, periodic_pairs) -> None:
    """The given pairs tie the same vertices together as the geometric matching."""
    from scipy.sparse.csgraph import connected_components

    given = np.asarray(periodic_pairs)
    n = len(mesh.points)
    if given.ndim != 2 or given.shape[1] != 2 or given.dtype.kind not in "iu":
        raise ValueError(
            f"periodic_pairs must be a (K, 2) array of vertex indices, got {given.dtype} "
            f"array of shape {given.shape}"
        )
    if given.size and (given.min() < 0 or given.max() >= n):
        raise ValueError(f"periodic_pairs holds vertex indices outside 0..{n - 1}")
    found = periodic_pairs_of(mesh, tol=1e-9 * max(mesh.shape))
    _, by_geometry = connected_components(pair_graph(found, n), directed=False)
    _, by_pairs = connected_components(pair_graph(given, n), directed=False)
    n_both = len(np.unique(by_geometry * np.int64(n) + by_pairs))
    if not (n_both == by_geometry.max() + 1 == by_pairs.max() + 1):
        raise ValueError(
            "periodic_pairs do not match the mesh's sides: they must tie each vertex of the "
            "left (bottom) side to the vertex at the same row (column) on the right (top) side, "
            "as periodic_pairs_of(mesh) does"
        )


def _match(ka: np.ndarray, kb: np.ndarray, tol: float):
    """Indices (ia, ib) of equal keys within tol, each used once, and the unmatched count."""
    if len(ka) == 0 or len(kb) == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64), len(ka) + len(kb)
    order = np.argsort(kb, kind="stable")
    s = kb[order]
    pos = np.searchsorted(s, ka)
    lo = np.clip(pos - 1, 0, len(s) - 1)
    hi = np.clip(pos, 0, len(s) - 1)
    pick = np.where(np.abs(s[lo] - ka) <= np.abs(s[hi] - ka), lo, hi)
    ok = np.abs(s[pick] - ka) <= tol
    ia = np.flatnonzero(ok)
    ib = order[pick[ok]]
    used, first, counts = np.unique(ib, return_index=True, return_counts=True)
    keep = first[counts == 1]
    ia, ib = ia[keep], ib[keep]
    n_pairs = len(ia)
    return ia, ib, (len(ka) - n_pairs) + (len(kb) - n_pairs)


def side_pairs(x: np.ndarray, shape, tol: float):
    """Left-right then bottom-top pairs of the points x (pixel coordinates), by coordinates."""
    h, w = shape
    left = np.flatnonzero(np.abs(x[:, 1] + 0.5) <= tol)
    right = np.flatnonzero(np.abs(x[:, 1] - (w - 0.5)) <= tol)
    bottom = np.flatnonzero(np.abs(x[:, 0] - (h - 0.5)) <= tol)
    top = np.flatnonzero(np.abs(x[:, 0] + 0.5) <= tol)
    out, unmatched = [], []
    for a, b, axis in ((left, right, 0), (bottom, top, 1)):
        ia, ib, bad = _match(x[a, axis], x[b, axis], tol)
        order = np.argsort(x[a[ia], axis], kind="stable")
        out.append(np.stack([a[ia][order], b[ib][order]], axis=1))
        unmatched.append(bad)
    return np.concatenate(out).astype(np.int64), unmatched


def pair_graph(pairs: np.ndarray, n: int):
    """The (n, n) sparse graph (CSR) whose edges are the vertex pairs."""
    from scipy.sparse import coo_matrix

    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    ones = np.ones(len(pairs), dtype=np.int8)
    return coo_matrix((ones, (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()


#: Names of the box sides, indexed by side code of side faces (plane, row, col; low, high).
BOX_SIDE_NAMES = ("plane_low", "plane_high", "row_low", "row_high", "col_low", "col_high")


@dataclass(frozen=True, eq=False)
class VolumeMesh:
    """A conforming tetrahedral mesh of the whole box, every label.

    Coordinates are (plane, row, col) in voxels: voxel (i, j, k) is the cube
    [i ± 0.5] × [j ± 0.5] × [k ± 0.5]; `voxel_size` (dz, dy, dx) gives the physical size.

    Attributes
    ----------
    points : (N, 3) ndarray of float64
    tetrahedra : (M, 4) ndarray of int64
    phase : (M,) ndarray of int64
        The input's label value under each tetrahedron.
    faces : (F, 3) ndarray of int64
        The surface triangles: interfaces between labels and the six box sides, oriented from
        ``face_phase[:, 0]`` to ``face_phase[:, 1]``.
    face_kind : (F,) ndarray of int8
        0 interface, 1 box side.
    face_side : (F,) ndarray of int8
        Box side (0, 1: plane low, high; 2, 3: row; 4, 5: col) of a side face, -1 else.
    face_phase : (F, 2) ndarray of int64
        Label behind and in front of each face (on a box side: the label inside; the outside is
        -1 where -1 is not a label).
    shape : tuple
    voxel_size : tuple
    info : dict
    """

    points: np.ndarray
    tetrahedra: np.ndarray
    phase: np.ndarray
    faces: np.ndarray
    face_kind: np.ndarray
    face_side: np.ndarray
    face_phase: np.ndarray
    shape: tuple
    voxel_size: tuple = (1.0, 1.0, 1.0)
    info: dict = field(default_factory=dict)

    @property
    def n_points(self) -> int:
        return len(self.points)

    @property
    def n_tetrahedra(self) -> int:
        return len(self.tetrahedra)

    def volumes(self) -> np.ndarray:
        """(M,) signed volume of each tetrahedron, in physical units."""
        p = self.points[self.tetrahedra] * np.asarray(self.voxel_size)
        return (
            np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))
            / 6.0
        )

    def junction_edges(self) -> np.ndarray:
        """(J, 2) the surface edges on a junction curve: where three or more labels meet, or
        where an interface meets a box side (vertex pairs, smaller first, sorted)."""
        return junction_edges(self.faces, self.face_kind, self.face_phase, self.n_points)

    def __repr__(self) -> str:
        return (
            f"VolumeMesh({self.n_points} points, {self.n_tetrahedra} tetrahedra, "
            f"{len(np.unique(self.phase))} labels, {len(self.faces)} faces, "
            f"shape={self.shape})"
        )


def junction_edges(faces, face_kind, face_phase, n_points: int) -> np.ndarray:
    """(J, 2) the edges of triangles `faces` on a junction curve: where three or more labels
    meet (`face_phase`, the labels on the two sides of each face), or where an interface
    (`face_kind` 0) meets a box side (1); vertex pairs, smaller first, sorted."""
    F = np.asarray(faces, np.int64)
    if not len(F):
        return np.zeros((0, 2), np.int64)
    n = max(int(n_points), 1)
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    key = e[:, 0] * n + e[:, 1]
    face = np.tile(np.arange(len(F)), 3)
    inner = np.asarray(face_kind)[face] == 0
    lab = np.asarray(face_phase)[face]
    # the labels around each edge of an interface: three or more make a junction
    k2 = np.concatenate([key[inner], key[inner]])
    l2 = np.concatenate([lab[inner, 0], lab[inner, 1]])
    pairs = unique_rows(np.stack([k2, l2], 1))
    keys, counts = np.unique(pairs[:, 0], return_counts=True)
    triple = keys[counts >= 3]
    # an interface edge on a box side
    on_side = np.intersect1d(
        unique_values(key[inner]), unique_values(key[~inner]), assume_unique=True
    )
    junction = unique_values(np.concatenate([triple, on_side]))
    return np.stack([junction // n, junction % n], 1).astype(np.int64)
