"""Periodic meshes: the image as one tile of a periodic medium (a representative volume element).

The morphology is computed on the image wrapped by a margin on every side, so that objects cut
by a side continue on the opposite side (contours, thin zones, skeletons, remarkable points and
the chains of the boundary graph see the torus). The chains are simplified in the wrapped image
with the tile's sides as *seams*: a chain meets a side line only at a kept vertex, so no segment
crosses a side, and the two copies of each side (left and right, top and bottom) are met at the
same points, which depend only on the pixels around them. The tile's PSLG is the wrapped one cut
to the tile, with the sides split at the union of the points found on either copy; the
triangulation adds the partner of every point it puts on a side and triangulates again until the
sides match vertex for vertex (`triangulate_periodic`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ._geometry import ragged_ranges
from ._labels import LabelOrder, wrap
from ._mesh import INTERFACE
from ._morphology import ThinZones
from ._pslg import PSLG
from ._pslg._intersections import segment_intersections

__all__ = [
    "periodic_margin",
    "wrap",
    "crop",
    "seams",
    "periodic_pslg",
    "triangulate_periodic",
]

#: Rounds of "add the partners of the side points, triangulate again" before giving up on
#: refinement along the sides (Triangle is then told not to split the sides).
MAX_SIDE_ROUNDS = 6
#: The same for CDT, which has no such switch: more rounds, then a ValueError.
MAX_SIDE_ROUNDS_CDT = 12


def periodic_margin(p) -> int:
    """Pixels of wrap-around on every side: more than the reach of every local operation of the
    morphology (thinned skeleton band, opening, remarkable depth) and of a chord."""
    reach = 2 * (2 * p.max_depth + 4) + 4 * p.thin_radius + p.spacing + 8
    return int(np.ceil(min(reach, 256.0)))


def crop(a: np.ndarray | None, m: int, shape) -> np.ndarray | None:
    """The tile out of a wrapped image."""
    if a is None:
        return None
    return a[m : m + shape[0], m : m + shape[1]]


def crop_thin(thin: ThinZones, m: int, shape) -> ThinZones:
    """The tile's thin zones out of those of the wrapped image."""
    return ThinZones(crop(thin.region, m, shape), crop(thin.contour, m, shape), thin.radius)


def wrapped_order(order: LabelOrder, m: int) -> LabelOrder:
    return LabelOrder(values=order.values, ranks=wrap(order.ranks, m))


def seams(m: int, shape) -> tuple:
    """The tile's side lines in the wrapped image's coordinates: (rows, cols)."""
    H, W = shape
    return (np.array([m - 0.5, m + H - 0.5]), np.array([m - 0.5, m + W - 0.5]))


def _fill(fixed: np.ndarray, lo: float, hi: float, spacing: float) -> np.ndarray:
    """Points along [lo, hi] at most `spacing` apart between the fixed ones, snapped to halves."""
    f = np.unique(np.r_[fixed, lo, hi])
    gaps = np.diff(f)
    n_fill = np.maximum(np.ceil(gaps / spacing - 1e-9).astype(np.int64) - 1, 0)
    rep, k = ragged_ranges(n_fill)
    s = np.round((f[rep] + gaps[rep] * (k + 1) / (n_fill[rep] + 1)) * 2.0) / 2.0
    return np.unique(np.r_[f, s])


@dataclass(frozen=True, eq=False)
class TileCut:
    """A tile's PSLG without its sides: the interface vertices and segments (with what the
    PSLG says of them), and the points of the sides, enough to assemble the PSLG again with
    more points on the sides (`assemble`)."""

    verts: np.ndarray  # (V, 2) interface vertices
    isegs: np.ndarray  # (S, 2) interface segments
    seg_ranks: np.ndarray  # (S, 2)
    remarkable: np.ndarray  # (V,) int8
    junction: np.ndarray  # (V,) bool
    chains: tuple  # (chain_vertices, chain_offsets, chain_closed) over verts
    values: np.ndarray
    stats: dict
    rows: np.ndarray  # the points of the left and right sides
    cols: np.ndarray  # the points of the top and bottom sides
    margin: int
    shape: tuple

    def assemble(self, rows=None, cols=None) -> PSLG:
        return _with_sides(
            self, self.rows if rows is None else rows, self.cols if cols is None else cols
        )

    @classmethod
    def from_tile(cls, pslg: PSLG) -> TileCut:
        """The cut of a tile's PSLG (as `periodic_pslg` made it, or edited): its interface
        part, and the points of each pair of opposite sides (the union of both copies')."""
        H, W = pslg.shape
        V = pslg.vertices
        ifs = np.flatnonzero(pslg.kind == INTERFACE)
        used = np.unique(pslg.segments[ifs].ravel())
        new_id = np.full(len(V), -1, np.int64)
        new_id[used] = np.arange(len(used))
        cv = new_id[np.asarray(pslg.chain_vertices, np.int64)]
        co, cc = np.asarray(pslg.chain_offsets, np.int64), np.asarray(pslg.chain_closed, bool)
        if np.any(cv < 0):  # a chain through a vertex that no interface segment uses: drop it
            ok = np.ones(len(co) - 1, bool)
            ok[np.unique(np.searchsorted(co, np.flatnonzero(cv < 0), side="right") - 1)] = False
            cv, co = _runs(cv, co[:-1][ok], np.diff(co)[ok])
            cc = cc[ok]
        lr = (V[:, 1] == -0.5) | (V[:, 1] == W - 0.5)
        tb = (V[:, 0] == -0.5) | (V[:, 0] == H - 0.5)
        return cls(
            verts=V[used],
            isegs=new_id[pslg.segments[ifs]],
            seg_ranks=np.asarray(pslg.segment_ranks)[ifs],
            remarkable=np.asarray(pslg.remarkable)[used],
            junction=np.asarray(pslg.junction)[used],
            chains=(cv, co, cc),
            values=np.asarray(pslg.values, np.int64),
            stats=dict(pslg.stats),
            rows=np.union1d(np.unique(V[lr, 0]), [-0.5, H - 0.5]),
            cols=np.union1d(np.unique(V[tb, 1]), [-0.5, W - 0.5]),
            margin=int(pslg.stats.get("periodic_margin", 0)),
            shape=(int(H), int(W)),
        )


def periodic_pslg(wrapped: PSLG, m: int, shape, border_spacing: float) -> tuple[PSLG, TileCut]:
    """The PSLG of the tile cut out of the PSLG of its wrapped image (built with `seams`).

    Interface segments inside the tile (closed) are kept, those lying on a side line dropped
    (the side segments take their place); each pair of opposite sides is split at the same
    points: every chain vertex met on either copy, the corners, and points `border_spacing`
    apart.
    """
    H, W = shape
    r0, r1, c0, c1 = -0.5, H - 0.5, -0.5, W - 0.5
    V = wrapped.vertices - m
    inside = (V[:, 0] >= r0) & (V[:, 0] <= r1) & (V[:, 1] >= c0) & (V[:, 1] <= c1)
    on_lr = inside & ((V[:, 1] == c0) | (V[:, 1] == c1))
    on_tb = inside & ((V[:, 0] == r0) | (V[:, 0] == r1))

    # interface segments: both ends in the tile, not along a side
    is_if = wrapped.kind == INTERFACE
    S = wrapped.segments
    a, b = S[:, 0], S[:, 1]
    keep = is_if & inside[a] & inside[b]
    along = ((V[a, 1] == V[b, 1]) & on_lr[a]) | ((V[a, 0] == V[b, 0]) & on_tb[a])
    keep &= ~along
    kept = np.flatnonzero(keep)

    # the sides: the same points on both copies
    lr_rows = V[on_lr, 0]
    tb_cols = V[on_tb, 1]
    rows = _fill(lr_rows, r0, r1, border_spacing)
    cols = _fill(tb_cols, c0, c1, border_spacing)

    # vertices: those of the kept segments, then the side points not already among them
    used = np.unique(S[kept].ravel())
    new_id = np.full(len(V), -1, np.int64)
    new_id[used] = np.arange(len(used))
    verts = V[used]
    isegs = new_id[S[kept]]
    cut = TileCut(
        verts=verts,
        isegs=isegs,
        seg_ranks=wrapped.segment_ranks[kept],
        remarkable=wrapped.remarkable[used],
        junction=wrapped.junction[used],
        chains=_chain_pieces(wrapped, used, kept),
        values=np.asarray(wrapped.values, np.int64),
        stats=dict(wrapped.stats),
        rows=rows,
        cols=cols,
        margin=int(m),
        shape=(int(H), int(W)),
    )
    pslg = cut.assemble()
    check_tile(pslg)
    return pslg, cut


def _with_sides(cut: TileCut, rows, cols) -> PSLG:
    """Assemble the tile PSLG: interface vertices and segments, then the four sides split at
    `rows` (left and right) and `cols` (top and bottom)."""
    verts, isegs, shape, m = cut.verts, cut.isegs, cut.shape, cut.margin
    H, W = shape
    r0, r1, c0, c1 = -0.5, H - 0.5, -0.5, W - 0.5
    # side points, going round clockwise on screen from the top-left corner
    top = np.c_[np.full(len(cols), r0), cols]
    right = np.c_[rows, np.full(len(rows), c1)]
    bottom = np.c_[np.full(len(cols), r1), cols[::-1]]
    left = np.c_[rows[::-1], np.full(len(rows), c0)]
    ring = np.concatenate([top[:-1], right[:-1], bottom[:-1], left[:-1]])
    side_of_seg = np.repeat(np.arange(4, dtype=np.int8), [len(cols) - 1, len(rows) - 1] * 2)
    # one vertex per position: reuse interface vertices that lie on a side
    key_v = np.rint(verts * 4).astype(np.int64)
    key_r = np.rint(ring * 4).astype(np.int64)
    exact = np.all(key_r == ring * 4, axis=1)  # Steiner points of earlier rounds are not
    span = 4 * (W + 2) + 8
    kv = (key_v[:, 0] + 8) * span + key_v[:, 1] + 8
    kr = (key_r[:, 0] + 8) * span + key_r[:, 1] + 8
    order = np.argsort(kv, kind="stable")
    pos = np.clip(np.searchsorted(kv[order], kr), 0, max(len(kv) - 1, 0))
    hit = exact & (kv[order][pos] == kr) if len(kv) else np.zeros(len(kr), bool)
    if len(kv):
        hit &= np.all(verts[order[pos]] == ring, axis=1)
    ring_id = np.empty(len(ring), np.int64)
    ring_id[hit] = order[pos[hit]]
    n_new = int((~hit).sum())
    ring_id[~hit] = len(verts) + np.arange(n_new)
    all_verts = np.concatenate([verts, ring[~hit]])
    bsegs = np.stack([ring_id, np.roll(ring_id, -1)], 1)
    segs = np.concatenate([isegs, bsegs]).astype(np.int64)
    kind = np.r_[np.zeros(len(isegs), np.int8), np.ones(len(bsegs), np.int8)]
    side = np.r_[np.full(len(isegs), -1, np.int8), side_of_seg]
    seg_ranks = np.full((len(segs), 2), -1, np.int32)
    seg_ranks[: len(isegs)] = cut.seg_ranks
    n_all = len(all_verts)
    rem = np.full(n_all, -1, np.int8)
    rem[: len(verts)] = cut.remarkable
    junction = np.zeros(n_all, bool)
    junction[: len(verts)] = cut.junction
    cv, co, cc = cut.chains
    stats = dict(cut.stats)
    stats.update(
        periodic_margin=int(m),
        vertices=int(n_all),
        interface_segments=int(len(isegs)),
        side_points=(int(len(rows)), int(len(cols))),
    )
    return PSLG(
        vertices=all_verts,
        segments=segs,
        kind=kind,
        side=side,
        chain_vertices=cv,
        chain_offsets=co,
        chain_closed=cc,
        remarkable=rem,
        shape=(int(H), int(W)),
        stats=stats,
        segment_ranks=seg_ranks,
        values=cut.values,
        junction=junction,
    )


def _runs(values: np.ndarray, starts: np.ndarray, lens: np.ndarray):
    """``values[starts[i] : starts[i] + lens[i]]`` one after the other, and their offsets."""
    owner, k = ragged_ranges(lens)
    return values[starts[owner] + k], np.r_[0, np.cumsum(lens)].astype(np.int64)


def _chain_pieces(wrapped: PSLG, used, kept):
    """The wrapped chains cut to the tile: maximal runs of kept segments, as vertex lists."""
    new_id = np.full(len(wrapped.vertices), -1, np.int64)
    new_id[used] = np.arange(len(used))
    cv_w, off = wrapped.chain_vertices, wrapped.chain_offsets
    K = len(off) - 1
    if len(cv_w) < 2 or K == 0:
        return np.zeros(0, np.int64), np.zeros(1, np.int64), np.zeros(0, bool)
    # segment t of the flat list joins cv_w[t] and cv_w[t + 1] within a chain
    seg_chain = np.repeat(np.arange(K), np.diff(off))
    same = np.r_[seg_chain[1:] == seg_chain[:-1], False]
    n = len(wrapped.vertices)
    a, b = cv_w, np.r_[cv_w[1:], cv_w[-1]]
    keyset = np.zeros(0, np.int64)
    if len(kept):
        S = wrapped.segments[kept]
        keyset = np.sort(S[:, 0] * n + S[:, 1])
    k = a * n + b
    pos = np.clip(np.searchsorted(keyset, k), 0, max(len(keyset) - 1, 0))
    ok = same & (keyset[pos] == k) if len(keyset) else np.zeros(len(k), bool)
    # runs of ok segments
    starts = np.flatnonzero(ok & ~np.r_[False, ok[:-1]])
    ends = np.flatnonzero(ok & ~np.r_[ok[1:], False])  # last ok segment of each run
    lens = ends - starts + 2  # vertices per piece
    cv, co = _runs(new_id[cv_w], starts, lens)
    whole = np.diff(off)[seg_chain[starts]] == lens
    cc = wrapped.chain_closed[seg_chain[starts]] & whole
    return cv, co, cc


def _side_splits(current: np.ndarray, new_a: np.ndarray, new_b: np.ndarray) -> np.ndarray:
    """Points to add on a pair of sides whose current points are `current` (sorted), where
    the triangulator split copy a at `new_a` and copy b at `new_b`: each piece between two
    current points takes the splits of the copy that split it more (copy a on a tie). Taking
    both would leave needlessly short pieces where the copies split one piece at nearby
    points; taking one copy's keeps the triangulator's own placement (near small angles it
    splits at distances in powers of two from the apex, which a second round accepts)."""
    n_seg = len(current) - 1
    sa = np.searchsorted(current, new_a) - 1
    sb = np.searchsorted(current, new_b) - 1
    ka = np.bincount(sa, minlength=n_seg)[:n_seg]
    kb = np.bincount(sb, minlength=n_seg)[:n_seg]
    use_a = ka >= kb
    return np.sort(np.r_[new_a[use_a[sa]], new_b[~use_a[sb]]])


#: `triangulate_pslg`'s coarsening keywords, which `triangulate_periodic` holds back until the
#: sides match.
COARSEN_KEYWORDS = ("coarsen_edge", "thin_factor", "keep_interior", "coarsen_border")


def triangulate_periodic(cut: TileCut | PSLG, interior, triangulate, **kw):
    """Triangulate the tile so that opposite sides match vertex for vertex.

    Quality refinement may split side segments: each piece split on either copy of a side gets
    the splits of one copy on both (`_side_splits`), and the tile is triangulated again, until
    no side point lacks its partner (usually one or two more rounds). After
    `MAX_SIDE_ROUNDS` Triangle meshes the tile once more without splitting the sides (CDT,
    which cannot be told so, gives up with a ValueError after `MAX_SIDE_ROUNDS_CDT`).
    `cut` is a `TileCut`, or a tile's PSLG (`TileCut.from_tile` cuts it); `triangulate` is
    `triangulate_pslg`, `kw` its keywords. Returns the mesh with `periodic_pairs` set.

    Coarsening (`kw`'s ``coarsen_edge``) runs on the last triangulation only: it never moves
    or removes a vertex on the border (``coarsen_border`` must be false here), so the side
    rounds see the same side points without it.
    """
    if kw.get("coarsen_border"):
        raise ValueError("a periodic mesh's sides must match: coarsen_border must be False")
    coarsen_kw = {k: kw.pop(k) for k in COARSEN_KEYWORDS if k in kw}
    if isinstance(cut, PSLG):  # a tile's PSLG (e.g. edited in napari): its cut
        cut = TileCut.from_tile(cut)
    H, W = cut.shape
    rows, cols = cut.rows, cut.cols
    current = cut.assemble()
    rounds = 0
    while True:
        mesh = triangulate(current, interior, **kw)
        p = mesh.points
        left, right = p[p[:, 1] == -0.5, 0], p[p[:, 1] == W - 0.5, 0]
        top, bottom = p[p[:, 0] == -0.5, 1], p[p[:, 0] == H - 0.5, 1]
        if np.array_equal(np.unique(left), np.unique(right)) and np.array_equal(
            np.unique(top), np.unique(bottom)
        ):
            break
        rounds += 1
        cdt = kw.get("triangulator", "triangle") != "triangle"
        if rounds > (MAX_SIDE_ROUNDS_CDT if cdt else MAX_SIDE_ROUNDS):
            if cdt:
                raise ValueError(
                    "periodic meshing: the triangulation kept adding points on the sides; use "
                    "triangulator='triangle' or a lower min_angle"
                )
            # the sides as they are: Triangle's Y keeps it from splitting them
            kw = dict(kw, boundary_steiner=False)
            mesh = triangulate(current, interior, **kw)
            break
        add_r = _side_splits(rows, np.setdiff1d(left, rows), np.setdiff1d(right, rows))
        add_c = _side_splits(cols, np.setdiff1d(top, cols), np.setdiff1d(bottom, cols))
        rows, cols = np.union1d(rows, add_r), np.union1d(cols, add_c)
        current = cut.assemble(rows, cols)
    if coarsen_kw.get("coarsen_edge") is not None:  # the same sides, coarsened inside
        mesh = triangulate(current, interior, **kw, **coarsen_kw)
    from ._mesh import periodic_pairs_of

    pairs = periodic_pairs_of(mesh, tol=0.0)
    info = dict(mesh.info, periodic_side_rounds=rounds, periodic_pairs=int(len(pairs)))
    return replace(mesh, periodic_pairs=pairs, info=info)


def check_tile(pslg: PSLG) -> None:
    """No two segments of the tile's PSLG cross (they were checked in the wrapped image; this
    guards the cut)."""
    hits = segment_intersections(pslg.vertices, pslg.segments)
    if len(hits):
        raise RuntimeError(
            f"periodic PSLG: {len(hits)} pairs of segments cross after cutting the tile"
        )
