"""Stage 5: the planar straight-line graph (article §2.5–2.6).

Vertices are placed along each ordered contour chain: at every remarkable point, at the chain's
ends, and as far apart as the contour spacing λ allows (λ/f in thin zones) while the polygon
stays faithful and injective:

* every chord keeps the inter-pixel boundary it replaces within the tolerance (so the Hausdorff
  distance to the inter-pixel boundary is at most the tolerance), keeps the centre of every
  contour pixel it passes within the tolerance, and on its own side (so no pixel changes phase);
* the ratio k of geodesic (along the contour) to Euclidean length stays within [1, k_max];
* no two segments cross or touch, checked on the whole graph and repaired by inserting vertices.

Candidate vertices are the pixel corners of the inter-pixel boundary; at a saddle (two pixels of
one phase touching at a corner) the corner itself is replaced by the midpoints of its two edges,
so the phase that the connectivity rule joins gets a bridge of positive width (0.71 px) and the
other phase is cut there. Every part of either phase, even one pixel wide, keeps positive area.

The image rectangle [-0.5, M - 0.5] × [-0.5, N - 0.5] is part of the graph: its four corners,
the ends of the chains that reach it, and points spaced along its sides.

One module per job: `_candidates` (the dense candidate points along the chains), `_sleeve`
(the valid chords and the cheapest path), `_checks` (the exact checks of the chosen chords),
`_intersections` (crossings) and `_border` (the image rectangle and the assembly); this module
chains them in `build_pslg`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._graph import BoundaryGraph
from .._mesh import INTERFACE
from .._skeleton import RemarkablePoints
from .._validate import check_positive
from ._areas import restore_areas
from ._border import _assemble, _border_vertices, _junction_mask, _on_rectangle
from ._candidates import _MAX_SECTION, _dense_points  # noqa: F401  (_MAX_SECTION: the tests)
from ._checks import (
    _chord_badness,
    _far_from_centres,
)
from ._intersections import segment_intersections
from ._sleeve import _choose_path, _kept_on_paths, _reach, _section_end  # noqa: F401 (_choose_path: tests)

__all__ = ["PSLG", "build_pslg", "segment_intersections"]

if TYPE_CHECKING:
    from ._candidates import _Dense


@dataclass(frozen=True, eq=False)
class PSLG:
    """Planar straight-line graph of the phase boundary and of the image rectangle.

    Attributes
    ----------
    vertices : (V, 2) ndarray of float64
        (row, col) of each vertex.
    segments : (S, 2) ndarray of int64
        Vertex pairs. An interface segment runs with X on its left (on screen).
    kind : (S,) ndarray of int8
        0 for a segment of the interface between X and Xᶜ, 1 for one on the image border.
    side : (S,) ndarray of int8
        For border segments the side of the image (0 top, 1 right, 2 bottom, 3 left), -1 else.
    chain_vertices : (T,) ndarray of int64
        The vertices of each interface chain in order, grouped by chain; a closed chain ends
        with its first vertex again.
    chain_offsets : (K + 1,) ndarray of int64
    chain_closed : (K,) ndarray of bool
    remarkable : (V,) ndarray of int8
        Kind of remarkable point at each vertex (0 convexity, 1 concavity, 2 cusp), -1 if none.
    shape : tuple of int
        (M, N), the image shape.
    stats : dict
        What the construction did: candidate points, vertices, repairs.
    segment_ranks : (S, 2) ndarray of int32
        Ranks of the labels on the left and on the right of each interface segment (-1 for
        border segments); `values` turns ranks into label values.
    values : (L,) ndarray of int64
        The label values by rank (see `label_order`).
    junction : (V,) ndarray of bool
        The vertex is a junction of the boundary graph (three or four labels, or an interface
        meeting the image border).
    """

    vertices: np.ndarray
    segments: np.ndarray
    kind: np.ndarray
    side: np.ndarray
    chain_vertices: np.ndarray
    chain_offsets: np.ndarray
    chain_closed: np.ndarray
    remarkable: np.ndarray
    shape: tuple
    stats: dict
    segment_ranks: np.ndarray
    values: np.ndarray
    junction: np.ndarray

    @property
    def segment_labels(self) -> np.ndarray:
        """(S, 2) label values on the left and right of each segment (interface segments)."""
        out = self.values[np.maximum(self.segment_ranks, 0)]
        return np.where(self.segment_ranks >= 0, out, 0)

    def __repr__(self) -> str:
        return (
            f"PSLG({len(self.vertices)} vertices, {len(self.segments)} segments, "
            f"{self.n_chains} chains, {int(self.junction.sum())} junctions, shape={self.shape})"
        )

    @property
    def n_chains(self) -> int:
        return len(self.chain_offsets) - 1

    def chain(self, k: int) -> np.ndarray:
        """(n, 2) vertex positions of chain k (a closed chain repeats its first vertex)."""
        idx = self.chain_vertices[self.chain_offsets[k] : self.chain_offsets[k + 1]]
        return self.vertices[idx]

    def chains(self) -> list[np.ndarray]:
        return [self.chain(k) for k in range(self.n_chains)]

    @property
    def interface_segments(self) -> np.ndarray:
        return self.segments[self.kind == INTERFACE]


def build_pslg(
    graph: BoundaryGraph,
    *,
    remarkable: RemarkablePoints | None = None,
    thin_contour: np.ndarray | None = None,
    spacing: float = 10.0,
    thin_factor: float = 2.0,
    tolerance: float = 0.9,
    k_max: float = 3.0,
    border_spacing: float | None = None,
    max_repairs: int = 60,
    seams: tuple | None = None,
    exact_areas: bool = True,
) -> PSLG:
    """Build the PSLG of the interface between X and Xᶜ and of the image rectangle.

    The candidate vertices are the pixel corners and edge midpoints along each contour chain;
    an angular sleeve finds every chord that may replace a run of them (`tolerance`, k, λ,
    each pixel centre on its own side), a dynamic programme picks the path with the fewest
    vertices and no needlessly short segments through the remarkable points, and every chosen
    chord is then checked exactly (distances, sides, crossings) and replaced if it fails.

    Parameters
    ----------
    graph : BoundaryGraph
        The interfaces between labels (from `boundary_graph`). Junctions are fixed vertices.
    remarkable : RemarkablePoints, optional
        Fixed vertices (from `remarkable_points`).
    thin_contour : (M, N) ndarray of bool, optional
        P_g of every label (`label_thin_zones(...).contour`): where the contour is sampled
        `thin_factor` times more densely (a step is thin if the pixel on either side is).
    spacing : float
        λ, the largest geodesic length of a segment, in pixels.
    thin_factor : float
        f >= 1: λ/f in thin zones (the article's densification, f = 2).
    tolerance : float
        Largest distance, in pixels, from a segment to the inter-pixel boundary it replaces and
        to the centres of the contour pixels along it. Below 1 keeps the Hausdorff distances
        under a pixel.
    k_max : float
        Largest ratio of geodesic to Euclidean length of a segment (the article's 1 <= k <= 3).
    border_spacing : float, optional
        Spacing of the points along the image sides (default: 2λ).
    max_repairs : int
        Rounds of exact checking and re-choosing before giving up.
    seams : (rows, cols), optional
        Lines (row and column coordinates of pixel corners) that no segment may cross: the
        chains meet them only at vertices. `periodic_pslg` uses it to cut a periodic tile out
        of the graph of its wrapped image.
    exact_areas : bool
        Move the free interface vertices (not junctions, remarkable points or points on the
        rectangle) by at most 1/4 px, within every bound above, and shorten chords where that
        is not enough, so that each label's polygon area is its pixel count n within
        0.001·n + 0.5 px² (see `_areas`; not with `seams`). ``stats['areas']`` says what it
        did.

    Returns
    -------
    PSLG

    Raises
    ------
    RuntimeError
        If the graph could not be made valid within `max_repairs` rounds (a bug: the polygon
        through every candidate point is always valid).
    """
    lam, f, tol, k_max = _checked(spacing, thin_factor, tolerance, k_max)
    bsp = None if border_spacing is None else check_positive(border_spacing, "border_spacing")
    return _build_pslg(
        graph, remarkable, thin_contour, lam, f, tol, k_max, bsp, max_repairs, seams, exact_areas
    )


def _checked(spacing, thin_factor, tolerance, k_max) -> tuple[float, float, float, float]:
    """`build_pslg`'s λ, f, tolerance and k_max, checked, as floats."""
    lam = check_positive(spacing, "spacing")
    f = check_positive(thin_factor, "thin_factor")
    if f < 1:
        raise ValueError(f"thin_factor must be >= 1, got {f}")
    tol = check_positive(tolerance, "tolerance")
    if tol < 0.75:
        raise ValueError(f"tolerance must be >= 0.75 px (a pixel centre to its corner), got {tol}")
    k_max = check_positive(k_max, "k_max")
    if k_max < 1:
        raise ValueError(f"k_max must be >= 1, got {k_max}")
    return lam, f, tol, k_max


def _build_pslg(graph, remarkable, thin_contour, lam: float, f: float, tol: float, k_max: float,
                border_spacing: float | None, max_repairs: int, seams,
                exact_areas: bool = True) -> PSLG:  # fmt: skip
    """`build_pslg` on checked arguments (floats; the pipeline checks them once, in
    `MeshParams`): the candidates, their valid chords, the border's points, then the chords
    chosen and checked (`_chosen_chords`)."""
    shape = tuple(graph.shape)
    # no segment is longer than its chain, nor a border piece than a side: a larger spacing
    # gives the same graph (and must not size arrays by itself)
    lam = min(lam, float(graph.n_edges + 2 * (shape[0] + shape[1]) + 2))
    bsp = 2.0 * lam if border_spacing is None else border_spacing
    bsp = min(bsp, float(2 * (shape[0] + shape[1]) + 2))
    stats: dict = {}

    d = _dense_points(graph, thin_contour, f, remarkable, lam, seams)
    n = len(d.pos)
    stats["candidates"] = n
    if n:
        ends = np.concatenate(
            [d.pos[d.offsets[:-1]][~d.closed], d.pos[d.offsets[1:] - 1][~d.closed]]
        )
        ends = ends[_on_rectangle(ends, shape)]
        end = _section_end(d)
        valid = _reach(d, lam, tol, k_max, end)
    else:
        ends = np.zeros((0, 2))
        valid = np.zeros((0, 2), bool)
    border = _border_vertices(shape, ends, bsp)
    verified = np.zeros_like(valid)
    paths: dict = {"end": end} if n else {}  # the paths chosen last, the rows changed since
    kept, i, j, assembled = _chosen_chords(
        d, valid, graph, tol, border, shape, max_repairs, stats, verified, paths
    )
    if exact_areas and seams is None and len(i):
        T = valid.shape[1]
        rooms: dict = {}  # the room of each chord (i, j) and the pixel counts, across rounds
        for _ in range(_AREA_ROUNDS):
            moved, off = restore_areas(d, i, j, assembled, graph, tol, stats, rooms)
            # a label the moves could not bring to its pixel count gets shorter chords (more
            # vertices, each with more room), chosen and checked as before
            split = off & (j - i >= 2)
            if not split.any():
                break
            cnt = j[split] - i[split]
            first = np.repeat(np.cumsum(cnt) - cnt, cnt)
            rows = np.repeat(i[split], cnt) + np.arange(cnt.sum()) - first
            half = np.repeat(np.maximum(cnt // 2, 1), cnt)
            valid[rows] &= np.arange(T)[None, :] <= half[:, None]
            paths["changed"].append(rows)
            kept, i, j, assembled = _chosen_chords(  # the chords checked before stay checked
                d, valid, graph, tol, border, shape, max_repairs, stats, verified, paths
            )
        else:
            moved, off = restore_areas(d, i, j, assembled, graph, tol, stats, rooms)
        assembled = moved
    return _pslg_of(graph, d, kept, i, assembled, shape, stats)


#: Rounds of shorter chords for the labels whose area the moves alone cannot make exact.
_AREA_ROUNDS = 4


def _chosen_chords(d: _Dense, valid, graph, tol, border, shape, max_repairs, stats,
                   verified=None, paths=None):  # fmt: skip
    """Choose chords, check them exactly, reject the failures and choose again.

    The sleeve proposes (`valid`, changed in place); each chosen chord is then checked exactly
    (distances and sides), for its distance to the contour pixel centres all along it, and
    against every other segment for crossings. A chord that fails is removed from the valid set
    and the path is chosen again; single steps along the contour are always valid, so this
    ends. Returns the kept candidates, the chords (i -> j) and the assembled graph
    (`_assemble`). `paths` (a dict, see `_kept_on_paths`) keeps the paths for the next call,
    which then chooses again only the sections whose rows of `valid` it lists as changed.
    """
    n = len(d.pos)
    fixed, fill, param, per = border
    chain_ranks = graph.chain_ranks
    rounds = 0
    rejected = 0
    T = valid.shape[1]
    if verified is None:  # which chords passed the exact checks (a caller may keep it)
        verified = np.zeros_like(valid)
    verified[:, 1] = True  # a single step along the contour is always faithful
    per_round = stats.setdefault("rounds", [])  # (chords checked, failed, crossings)
    if paths is None:
        paths = {}
    while True:
        keep = np.zeros(n, bool)
        if n:
            keep = _kept_on_paths(d, valid, paths)
        keep |= d.mandatory
        kept = np.flatnonzero(keep)
        i, j = _consecutive(kept, d)
        bad = np.zeros(len(i), bool)
        todo = np.flatnonzero(~verified[i, j - i]) if len(i) else np.zeros(0, np.int64)
        if len(todo):
            ti, tj = i[todo], j[todo]
            worst = _chord_badness(d, ti, tj, tol)
            tbad = worst > 0
            tbad |= _far_from_centres(d, ti, tj, graph.ranks, chain_ranks) & ~tbad
            bad[todo] = tbad
            verified[ti[~tbad], (tj - ti)[~tbad]] = True
        assembled = _assemble(d, kept, i, j, fixed, fill, param, per, shape)
        hits = segment_intersections(assembled[0], assembled[1])
        if len(hits):
            hs = hits.ravel()
            hs = hs[hs < len(i)]
            if not np.any(j[hs] - i[hs] >= 2):
                raise RuntimeError(
                    "PSLG stage: segments of the dense contour intersect; the contour tracing "
                    "produced a non-simple boundary"
                )
            bad[hs] = True
        bad &= j - i >= 2
        per_round.append((int(len(todo)), int(bad.sum()), int(len(hits))))
        if not bad.any():
            break
        rounds += 1
        if rounds > max_repairs:
            raise RuntimeError(
                f"PSLG stage: could not make the graph injective in {max_repairs} rounds"
            )
        # a chord that fails seldom has a longer valid sibling from the same start: drop them
        # too, which keeps the number of rounds small
        tb = j[bad] - i[bad]
        valid[i[bad]] &= np.arange(T)[None, :] < tb[:, None]
        paths["changed"].append(i[bad])
        rejected += int(bad.sum())
    stats["repair_rounds"] = rounds
    stats["rejected_chords"] = rejected
    stats["vertices"] = int(len(assembled[0]))
    stats["interface_segments"] = int(len(i))
    return kept, i, j, assembled


def _pslg_of(graph, d: _Dense, kept, i, assembled, shape, stats) -> PSLG:
    """The PSLG of the chosen chords: the chains as vertex lists, the remarkable points, the
    labels on each side of each segment, and the junctions."""
    verts, segs, kind, side, vid = assembled
    ch = d.chain_of[kept]
    counts = np.bincount(ch, minlength=len(d.closed))
    chain_offsets = np.r_[0, np.cumsum(counts)].astype(np.int64)
    rem = np.full(len(verts), -1, np.int8)
    is_rem = d.remarkable[kept] >= 0
    rem[vid[kept[is_rem]]] = d.remarkable[kept[is_rem]]
    seg_ranks = np.full((len(segs), 2), -1, np.int32)
    if len(i):
        seg_ranks[: len(i)] = graph.chain_ranks[d.chain_of[i]]
    junction = _junction_mask(verts, graph.junctions, shape)
    return PSLG(
        vertices=verts,
        segments=segs,
        kind=kind,
        side=side,
        chain_vertices=vid[kept],
        chain_offsets=chain_offsets,
        chain_closed=d.closed.copy(),
        remarkable=rem,
        shape=shape,
        stats=stats,
        segment_ranks=seg_ranks,
        values=np.asarray(graph.values, np.int64),
        junction=junction,
    )


def _consecutive(kept: np.ndarray, d: _Dense):
    """Chords between consecutive kept candidates of the same chain."""
    if len(kept) < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    i, j = kept[:-1], kept[1:]
    same = d.chain_of[i] == d.chain_of[j]
    return i[same], j[same]
