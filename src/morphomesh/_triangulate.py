"""Stage 7: constrained Delaunay triangulation of X and Xᶜ at once (article §2.8–2.9).

One call to Shewchuk's Triangle meshes the whole image rectangle with every PSLG segment as a
constraint, so the meshes of X and of Xᶜ share their boundary vertices and edges and together
tile the image with no gap and no overlap (the article's Figure 17). Quality refinement (``q``)
may split segments at points on them: the geometry of the boundary is unchanged. Each triangle's
phase comes from the faces of the PSLG: triangles are grouped by crossing only unconstrained
edges, and each group takes the side of its interface segments (X lies on their left).
"""

from __future__ import annotations

import numpy as np
import triangle as tr
from scipy.sparse import coo_matrix

from ._coarsen import _max_cos3
from ._geometry import cross
from ._kernels import kernels
from ._light import connected_components
from ._mesh import BORDER, INTERFACE, Mesh
from ._params import TRIANGULATORS
from ._points import InteriorPoints
from ._pslg import PSLG
from ._validate import check_positive

__all__ = ["TRIANGULATORS", "triangulate_pslg"]

#: Smoothing keeps every triangle at least min(its angle before, max(min_angle, this)) degrees.
SMOOTHING_FLOOR = 10.0


def triangulate_pslg(
    pslg: PSLG,
    interior: InteriorPoints | None = None,
    *,
    min_angle: float = 30.0,
    max_area: float | None = None,
    boundary_steiner: bool = True,
    default_phase: int = 0,
    smoothing: int = 0,
    triangulator: str = "triangle",
    coarsen_edge: float | None = None,
    thin_factor: float = 1.0,
    keep_interior: bool = False,
    coarsen_border: bool = False,
) -> Mesh:
    """Constrained Delaunay triangulation of the PSLG and the interior points.

    Parameters
    ----------
    pslg : PSLG
    interior : InteriorPoints, optional
    min_angle : float
        Triangle's quality bound ``q``: no angle under this (degrees, at most 33), except
        where two input segments meet at a smaller angle. 0 turns refinement off.
    max_area : float, optional
        Largest triangle area in square pixels (Triangle's ``a``).
    boundary_steiner : bool
        Allow Triangle to split segments (``Y`` forbids it). Splitting keeps the boundary's
        geometry exact and only adds vertices on it.
    default_phase : int
        Label of the whole rectangle when there is no interface (an image of one label).
    smoothing : int
        Rounds of guarded Laplacian smoothing of the free vertices (interior points and
        Triangle's interior Steiner points), with the connectivity fixed. A vertex moves to
        the mean of its neighbours only if no triangle around it falls below
        min(its angle before, max(`min_angle`, 10°)): even with no quality bound, smoothing
        never makes a triangle flat. The boundary does not move. Three rounds raise the
        median of the smallest angles by about 4° (`mesh_image` uses 3); 0, the default here,
        keeps the point process as it is, as the article does.
    triangulator : {'triangle', 'cdt'}
        ``'triangle'``: Shewchuk's Triangle (free for non-commercial use only). ``'cdt'``: the
        CDT library through `pythoncdt` (MPL-2.0, free for commercial use; ``pip install
        morphomesh[cdt]``), refined to the same smallest angle; `max_area` and
        `boundary_steiner=False` are Triangle's only.
    coarsen_edge : float, optional
        After refinement (and smoothing), remove the free vertices that the quality bound does
        not need (`morphomesh._coarsen`): a vertex goes when its star, triangulated again
        without it, keeps every new angle at least max(`min_angle`, 10°) and has no new edge
        longer than `coarsen_edge` (px; divided by `thin_factor` within that distance of an
        interior point in a thin zone). A refiner's point on an interface
        segment may go too (its star is then one polygon on each side, and its two pieces of
        the segment merge), and with `coarsen_border` one on the image border; the PSLG's
        vertices stay, so the boundary is the same set of points and its fidelity the same.
        `mesh_image(..., coarsen=True)` passes twice the interior spacing θ (the longest edge
        its point process makes); None (the default) removes nothing.
    thin_factor : float
        f, for `coarsen_edge` in thin zones.
    keep_interior : bool
        With `coarsen_edge`: the interior points stay too, only the refiner's Steiner points
        may go (`mesh_image` does this with ``triangulator="cdt"``).
    coarsen_border : bool
        With `coarsen_edge`: the refiner's points on the image border may go too, their two
        pieces of the border merging (`mesh_image` does this unless the mesh is periodic,
        whose sides must match vertex for vertex).

    Returns
    -------
    Mesh
    """
    if triangulator not in TRIANGULATORS:
        raise ValueError(f"triangulator must be one of {TRIANGULATORS}, got {triangulator!r}")
    ma = float(min_angle)
    if not np.isfinite(ma) or ma < 0 or ma > 33:
        raise ValueError(f"min_angle must be between 0 and 33 degrees, got {min_angle}")
    if max_area is not None:
        max_area = check_positive(max_area, "max_area")
    if triangulator == "cdt" and (max_area is not None or not boundary_steiner):
        raise ValueError("max_area and boundary_steiner=False need triangulator='triangle'")
    n_smooth = int(smoothing)
    if n_smooth < 0:
        raise ValueError(f"smoothing must be >= 0, got {smoothing}")
    if coarsen_edge is not None:
        coarsen_edge = check_positive(coarsen_edge, "coarsen_edge")
    return _triangulate(
        pslg, interior, ma, max_area, boundary_steiner, default_phase, n_smooth, triangulator,
        coarsen_edge, thin_factor, keep_interior, coarsen_border,
    )  # fmt: skip


def _triangulate(
    pslg: PSLG, interior, ma: float, max_area, boundary_steiner: bool, default_phase: int,
    n_smooth: int, triangulator: str, coarsen_edge, thin_factor: float, keep_interior: bool,
    coarsen_border: bool,
) -> Mesh:  # fmt: skip
    """`triangulate_pslg` of checked arguments: the refined triangulation, coarsened and
    smoothed as asked, then each triangle's phase from the faces of the PSLG and the
    constrained edges with the phases on each side."""
    V = pslg.vertices
    if interior is not None and len(interior):
        V = np.concatenate([V, interior.points])
    pts, tri, nbr, osegs, omark, opts = _refined(V, pslg.segments, ma, max_area,
                                                 boundary_steiner, triangulator)  # fmt: skip
    n_removed = 0
    if coarsen_edge is not None:  # passes of coarsening, smoothed between them
        # pieces of one interface segment (or border segment) may merge where a vertex
        # between them goes
        seg_kind = pslg.kind[np.clip(omark, 0, None)]
        mergeable = (omark >= 0) & (
            (seg_kind == INTERFACE) | ((seg_kind == BORDER) & bool(coarsen_border))
        )
        pts, tri, osegs, rows, n_removed = _coarsen_mesh(
            pts, tri, osegs, np.where(mergeable, omark, -1), interior,
            len(V) if keep_interior else len(pslg.vertices), coarsen_edge, thin_factor,
            max(ma, SMOOTHING_FLOOR), max_area, n_smooth,
        )  # fmt: skip
        omark = omark[rows]
        nbr = _neighbours(tri, len(pts))
    if n_smooth:  # even with no quality bound, smoothing never flattens a triangle
        pts = _smooth(pts, tri, osegs, n_smooth, max(ma, SMOOTHING_FLOOR))
    edges = _ConstrainedEdges(tri, osegs, omark, len(pts))
    phase, n_faces = _phases(pslg, pts, tri, nbr, edges, default_phase)
    kind, side, edge_phase = edges.sets(pslg, phase)
    info = {
        "triangle_switches": opts,
        "input_vertices": int(len(V)),
        "steiner_points": int(len(pts) - len(V) + n_removed),
        "coarsened_vertices": n_removed,
        "faces": int(n_faces),
        "smoothing_rounds": n_smooth,
    }
    return Mesh(
        points=pts,
        triangles=tri,
        phase=phase,
        edges=osegs,
        edge_kind=kind,
        edge_side=side,
        edge_phase=edge_phase,
        shape=tuple(pslg.shape),
        info=info,
    )


def _refined(V, S, ma: float, max_area, boundary_steiner: bool, triangulator: str):
    """The quality triangulation of the vertices `V` with the segments `S` as constraints, by
    Triangle or CDT: points, counter-clockwise triangles, their neighbours, the constrained
    edges with the PSLG segment of each (-1: none), and the switches used."""
    opts = "pnQ"
    if ma > 0:
        opts += f"q{ma:g}"
    if max_area is not None:
        opts += f"a{max_area:g}"
    if not boundary_steiner:
        opts += "Y"
    if triangulator == "cdt":
        pts, tri, osegs, omark = _cdt(V, S, ma)
        nbr = _neighbours(tri, len(pts))
        opts = f"pythoncdt smallest angle {ma:g}" if ma > 0 else "pythoncdt"
        return pts, tri, nbr, osegs, omark, opts
    markers = (np.arange(len(S)) + 2).astype(np.int32)
    out = tr.triangulate({"vertices": V, "segments": S, "segment_markers": markers[:, None]}, opts)
    pts = np.asarray(out["vertices"], dtype=np.float64)
    tri = np.asarray(out["triangles"], dtype=np.int64)
    nbr = np.asarray(out["neighbors"], dtype=np.int64)
    osegs = np.asarray(out.get("segments", np.zeros((0, 2))), dtype=np.int64).reshape(-1, 2)
    omark = np.asarray(out.get("segment_markers", np.zeros(0)), dtype=np.int64).ravel() - 2
    return pts, tri, nbr, osegs, omark, opts


class _ConstrainedEdges:
    """Which edge of each triangle is constrained, and the PSLG segment it lies on.

    Local edge k of a triangle is opposite vertex k: (t[k+1], t[k+2]); it is constrained when
    it is one of the triangulation's constrained edges `osegs` (their PSLG segments: `omark`).
    """

    def __init__(self, tri, osegs, omark, N: int):
        self.tri, self.osegs, self.omark = tri, osegs, omark
        self.ea = tri[:, [1, 2, 0]]
        eb = tri[:, [2, 0, 1]]
        key_t = np.minimum(self.ea, eb) * N + np.maximum(self.ea, eb)  # (T, 3)
        key_s = np.minimum(osegs[:, 0], osegs[:, 1]) * N + np.maximum(osegs[:, 0], osegs[:, 1])
        self.order = np.argsort(key_s)
        ks = key_s[self.order]
        self.pos = np.clip(np.searchsorted(ks, key_t), 0, max(len(ks) - 1, 0))
        self.constrained = (ks[self.pos] == key_t) if len(ks) else np.zeros_like(key_t, bool)
        # the PSLG segment of each triangle's edge
        self.seg_of = np.where(self.constrained, omark[self.order[self.pos]] if len(ks) else -1, -1)

    def sets(self, pslg: PSLG, phase):
        """The constrained edges' kind and image side (from their PSLG segments; an edge of
        no segment is border), and the phase on each side of each."""
        omark, osegs = self.omark, self.osegs
        kind = np.where(omark >= 0, pslg.kind[np.clip(omark, 0, None)], BORDER).astype(np.int8)
        side = np.where(omark >= 0, pslg.side[np.clip(omark, 0, None)], -1).astype(np.int8)
        edge_phase = np.full((len(osegs), 2), -1, np.int64)
        tk, lk = np.nonzero(self.constrained)
        sidx = self.order[self.pos[tk, lk]]
        forward = self.ea[tk, lk] == osegs[sidx, 0]
        edge_phase[sidx[forward], 0] = phase[tk[forward]]
        edge_phase[sidx[~forward], 1] = phase[tk[~forward]]
        return kind, side, edge_phase


def _phases(pslg: PSLG, pts, tri, nbr, edges: _ConstrainedEdges, default_phase: int):
    """Each triangle's phase, and the number of faces: triangles are grouped by crossing only
    unconstrained edges, and each group takes the label on the side of its interface segments
    (their left label lies on the left of a -> b, on screen); every segment of a face must
    agree."""
    T = len(tri)
    constrained, seg_of = edges.constrained, edges.seg_of
    tk, lk = np.nonzero((nbr >= 0) & ~constrained)
    graph = coo_matrix((np.ones(len(tk)), (tk, nbr[tk, lk])), shape=(T, T))
    n_faces, face = connected_components(graph, directed=False)
    is_if = constrained & (seg_of >= 0)
    is_if[is_if] = pslg.kind[seg_of[is_if]] == INTERFACE
    ti, li = np.nonzero(is_if)
    s_idx = seg_of[ti, li]
    a = pslg.vertices[pslg.segments[s_idx, 0]]
    b = pslg.vertices[pslg.segments[s_idx, 1]]
    c = pts[tri[ti, li]]
    left = cross(b - a, c - a) > 0
    vote = np.where(left, pslg.segment_ranks[s_idx, 0], pslg.segment_ranks[s_idx, 1]).astype(
        np.int64
    )
    n_ranks = len(pslg.values)
    face_rank = np.full(n_faces, -1, np.int64)
    if len(ti):
        fx = face[ti]
        lo = np.full(n_faces, n_ranks, np.int64)
        hi = np.full(n_faces, -1, np.int64)
        np.minimum.at(lo, fx, vote)
        np.maximum.at(hi, fx, vote)
        seen = hi >= 0
        if np.any(seen & (lo != hi)):
            raise RuntimeError(
                "triangulation stage: a face of the PSLG lies on both sides of the interface "
                "(the PSLG is not a set of simple disjoint curves)"
            )
        face_rank[seen] = hi[seen]
    values = np.asarray(pslg.values, np.int64)
    face_phase = np.where(face_rank >= 0, values[np.maximum(face_rank, 0)], int(default_phase))
    return face_phase[face], n_faces


#: Passes of coarsening, smoothed between them (each removes fewer than the one before:
#: measured at 2048², 2.0 %, then 3.4 %, then 1.7 % of the triangles, the first on the mesh
#: before any smoothing).
COARSEN_PASSES = 3
#: After those, another pass follows one that removed at least this fraction of the triangles,
#: up to `COARSEN_MAX_PASSES`. Triangle's third pass removes 1.3-2.9 % on the samples, so its
#: meshes get three; CDT's refinement leaves more to remove (its third pass 4-6 %), and it
#: gets four to six: on the article's sample 2435 triangles after three, 2189 after six.
COARSEN_MORE = 0.03
COARSEN_MAX_PASSES = 6


def _coarsen_mesh(pts, tri, segs, marks, interior, n_locked, edge, thin_factor, min_angle,
                  max_area, n_smooth):  # fmt: skip
    """`coarsen` the refined mesh in passes, smoothed between them (not after the last: the
    caller smooths the result as it would have smoothed the refined mesh); `marks` as
    `coarsen`'s `seg_marks`; the first `n_locked` vertices stay (the PSLG's, and the interior
    points if they must). Returns the points, triangles, constrained edges (renumbered), the
    row of `segs` each comes from, and how many vertices went."""
    from ._coarsen import coarsen

    n = len(pts)
    locked = np.zeros(n, bool)
    locked[:n_locked] = True
    cap = np.full(n, float(edge))
    if interior is not None and len(interior) and interior.thin.any() and thin_factor > 1:
        from ._light import cKDTree

        thin_pts = interior.points[interior.thin]
        d, _ = cKDTree(thin_pts).query(pts, distance_upper_bound=edge)
        cap[d <= edge] = edge / float(thin_factor)
    before = n
    rows = np.arange(len(segs))
    for k in range(COARSEN_MAX_PASSES):
        if k and n_smooth:  # the last pass is smoothed by the caller
            pts = _smooth(pts, tri, segs, n_smooth, min_angle)
        n_tri = len(tri)
        pts, tri, segs, alive, kept = coarsen(
            pts, tri, segs, locked, min_angle, max_edge=cap, max_area=max_area, seg_marks=marks
        )
        locked, cap, marks, rows = locked[alive], cap[alive], marks[kept], rows[kept]
        if alive.all() or (k + 1 >= COARSEN_PASSES and n_tri - len(tri) < COARSEN_MORE * n_tri):
            break
    return pts, tri, segs, rows, before - len(pts)


def _max_cos(P: np.ndarray) -> np.ndarray:
    """(T,) cosine of the smallest angle of each triangle (2 for an inverted or flat one)."""
    return _max_cos3(P[:, 0, 0], P[:, 0, 1], P[:, 1, 0], P[:, 1, 1], P[:, 2, 0], P[:, 2, 1])


def _smooth(pts, tri, segs, rounds, min_angle):
    """Guarded Laplacian smoothing of the free vertices, connectivity fixed.

    A vertex moves to the mean of its neighbours only if the smallest angle around it stays at
    least min(its value before, `min_angle`) with its neighbours' proposed moves; then any
    triangle that the moves actually made worse than both its own angle before and
    `min_angle` has its vertices put back, until there is none. So no triangle inverts or falls
    under the bound, and the mesh keeps Triangle's connectivity (a Delaunay pass afterwards was
    measured to change the angles by less than 0.05°).
    """
    fixed = np.zeros(len(pts), bool)
    fixed[segs.ravel()] = True
    n = len(pts)
    a, b = tri.ravel(), tri[:, [1, 2, 0]].ravel()
    deg = np.maximum(np.bincount(a, minlength=n) + np.bincount(b, minlength=n), 1)
    cos_q = np.cos(np.radians(min_angle))
    K = kernels(len(tri) * rounds)
    if K is not None:  # the same rounds, compiled
        for _ in range(rounds):
            new = np.empty_like(pts)
            K["smooth"](pts, tri, a, b, fixed, deg, cos_q, new)
            pts = new
        return pts
    order = np.argsort(a, kind="stable")
    va = a[order]
    starts = np.flatnonzero(np.r_[True, va[1:] != va[:-1]])
    owner = va[starts]
    tri_of = order // 3

    def vertex_worst(c):  # the largest "smallest-angle cosine" around each vertex
        out = np.full(n, -1.0)
        out[owner] = np.maximum.reduceat(c[tri_of], starts)
        return out

    c_before = _max_cos(pts[tri]) if rounds else None
    for _ in range(rounds):
        # each interior edge appears in two triangles: the doubled sums average the same
        acc = np.stack(
            [
                np.bincount(a, weights=pts[b, k], minlength=n)
                + np.bincount(b, weights=pts[a, k], minlength=n)
                for k in (0, 1)
            ],
            1,
        )
        target = np.where(fixed[:, None], pts, acc / deg[:, None])
        before = vertex_worst(c_before)
        after = vertex_worst(_max_cos(target[tri]))
        move = ~fixed & (after <= np.maximum(before, cos_q))
        new = np.where(move[:, None], target, pts)
        # only triangles with a moved vertex can have changed
        touched = np.flatnonzero(move[tri].any(axis=1))
        limit = np.maximum(c_before[touched], cos_q)
        t_tri = tri[touched]
        c_touched = _max_cos(new[t_tri])
        while True:
            bad = c_touched > limit
            if not bad.any():
                break
            back = t_tri[bad].ravel()
            back = back[move[back]]
            move[back] = False
            new[back] = pts[back]
            hit = np.zeros(n, bool)
            hit[back] = True
            redo = np.flatnonzero(hit[t_tri].any(axis=1))  # only these changed
            c_touched[redo] = _max_cos(new[t_tri[redo]])
        pts = new
        c_before = c_before.copy()
        c_before[touched] = c_touched  # the others did not change
    return pts


def _cdt(V: np.ndarray, S: np.ndarray, min_angle: float):
    """The same triangulation by the CDT library: constraints inserted, refined to the smallest
    angle (the triangles outside the image are not refined, then removed). Returns points,
    counter-clockwise triangles, the constrained edges and the PSLG segment of each."""
    try:
        import pythoncdt as cdt
    except ImportError:
        raise ValueError(
            "triangulator='cdt' needs pythoncdt: pip install morphomesh[cdt] (or pythoncdt)"
        ) from None
    t = cdt.Triangulation(
        cdt.VertexInsertionOrder.AUTO, cdt.IntersectingConstraintEdges.NOT_ALLOWED, 0.0
    )
    t.insert_vertices(np.ascontiguousarray(V, np.float64))
    t.insert_edges(np.ascontiguousarray(S, np.uint32))
    outer = t.collect_outer_triangles()
    if min_angle > 0:
        # a budget of new vertices: refinement usually adds about as many as the input has;
        # CDT has no special care for small input angles, near which it may not stop
        budget = 20 * len(V) + 10_000
        before = len(t.vertices_array())
        t.refine_triangles(
            budget,
            cdt.RefinementCriterion.SMALLEST_ANGLE,
            cdt.deg_to_rad(min_angle),
            to_erase=outer,
        )
        if len(t.vertices_array()) - before >= budget:
            raise ValueError(
                f"triangulator='cdt' could not refine to min_angle={min_angle:g} here: near "
                f"small angles between boundary segments its refinement does not stop (it added "
                f"{budget} vertices to {len(V)}); use triangulator='triangle' or a lower "
                "min_angle"
            )
    t.finalize_triangulation(outer)
    va = t.vertices_array()
    pts = np.stack([va["x"], va["y"]], 1).astype(np.float64)
    tri = np.asarray(t.triangles_array()["vertices"], dtype=np.int64)
    P = pts[tri]
    area2 = cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    flip = area2 < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    if min_angle > 0 and len(tri):
        # CDT's refinement near small input angles can leave slivers: refuse them here rather
        # than hand a solver a degenerate triangle (the report would fail it)
        l2 = np.stack([((P[:, (k + 1) % 3] - P[:, (k + 2) % 3]) ** 2).sum(1) for k in range(3)], 1)
        sin_min = np.abs(area2) / np.sqrt(np.partition(l2, 1, axis=1)[:, 1:].prod(1))
        if np.any(np.abs(area2) < 2e-6) or np.any(sin_min < np.sin(np.radians(0.01))):
            raise ValueError(
                f"triangulator='cdt' left degenerate triangles refining to min_angle="
                f"{min_angle:g} (near small angles between boundary segments); use "
                "triangulator='triangle' or a lower min_angle"
            )
    # the constrained edges and the PSLG segment each comes from (a split piece: its original)
    n = len(pts)

    def key(e):
        return np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])

    def lookup(table_keys, values, k):
        if len(table_keys) == 0:  # nothing to look up in (e.g. no constrained edge was split)
            return np.full(len(k), -1, np.int64), np.zeros(len(k), bool)
        order = np.argsort(table_keys)
        pos = np.clip(np.searchsorted(table_keys[order], k), 0, len(order) - 1)
        hit = table_keys[order][pos] == k
        return np.where(hit, values[order][pos], -1), hit

    edges = np.array([(e.v1, e.v2) for e in t.fixed_edges_iter()], np.int64).reshape(-1, 2)
    pieces = list(t.piece_to_originals_iter())
    piece = np.array([(p.v1, p.v2) for p, _ in pieces], np.int64).reshape(-1, 2)
    orig = np.array([(o[0].v1, o[0].v2) for _, o in pieces], np.int64).reshape(-1, 2)
    src_key, split = lookup(key(piece), key(orig), key(edges))
    src_key = np.where(split, src_key, key(edges))
    omark, _ = lookup(key(S.astype(np.int64)), np.arange(len(S)), src_key)
    return pts, tri, edges, omark


def _neighbours(tri: np.ndarray, n_points: int) -> np.ndarray:
    """(T, 3) the triangle across the edge opposite each vertex (-1 on the boundary)."""
    T = len(tri)
    ea = tri[:, [1, 2, 0]].ravel()
    eb = tri[:, [2, 0, 1]].ravel()
    key = np.minimum(ea, eb) * n_points + np.maximum(ea, eb)
    order = np.argsort(key, kind="stable")
    ks = key[order]
    nbr = np.full(3 * T, -1, np.int64)
    same = np.flatnonzero(ks[1:] == ks[:-1])
    a, b = order[same], order[same + 1]
    nbr[a] = b // 3
    nbr[b] = a // 3
    return nbr.reshape(T, 3)
