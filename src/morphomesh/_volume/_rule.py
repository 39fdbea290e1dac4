"""The saddle rule in 3D: which labels join through a voxel edge or corner they only touch at.

A label image is read as a partition of the box into regions, one per label, built from the
voxels and resolved at the places where the voxels alone are ambiguous: an edge whose four
voxels alternate (a b a b, or a b a c) and a corner whose eight voxels leave a label touching
itself only there. The partition is defined on a refined grid with three cells per voxel and
axis: a core and, on each side, a half-slab of width δ = 1/4 next to the voxel's face. A cell
with two half-slab coordinates lies in the *edge zone* of a voxel edge (a square prism of side
2δ around it), a cell with three in the *corner zone* of a voxel corner (a cube of side 2δ).
Every cell takes its voxel's label, except in the zones the rule fills:

* **Edge** (four voxels around it, in cyclic order): a two-label saddle ``a b a b`` is bridged by
  the label of higher priority, a three-label saddle ``a b a c`` by its diagonal label ``a``
  (the 2D rule, extruded); the four cells of the edge zone take that label, which joins the two
  diagonal voxels through a prism of width 2δ (0.71 voxel across the diagonal, as in 2D). Any
  other edge is left as the voxels make it (a junction where three or four labels meet).
* **Corner** (the 2×2×2 block around it): when an edge from it is bridged, or a label's voxels
  in the block are split (after joins by faces and bridged edges), the corner cube goes to one
  label *V*: the label of the most bridged edges at the corner (ties: higher priority); with no
  bridged edge, the higher priority of two labels, or among three or more, the highest-priority
  split label. The one configuration where one label cannot take the corner without pinching
  another — all six edges bridged, as two opposite tripods of two labels — splits the cube:
  each of its eight cells takes the label of the majority of its three edges.

Priority is the label order of `label_order` (background 0 lowest, then by value; connectivity
3 as in 2D's 2, "objects over background"): with two labels, the object is 26-connected and the
background 6-connected. ``connectivity=1`` reverses the order (object 6-, background
26-connected). The box's outside is a label of its own that never joins and is never filled.

The construction was checked exhaustively on every 2×2×2 configuration of up to four labels and
on random ones of up to eight (``tests/test_volume_rule.py`` re-checks it): no label is left
pinched (no critical configuration in the refined grid, so every region's boundary is a
manifold away from junctions), every filled cell is attached to a voxel of its label, and the
joins are exactly those listed above. The surface (`_surface`) and the topology check
(`report`) are both computed from this one construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["OUT", "Rule", "saddle_rule"]

#: The rank of the box's outside in the padded rank volume.
OUT = -1

# The six edges from a corner: (axis, side); side 1 goes towards the higher corner.
_EDGES = [(a, s) for a in range(3) for s in range(2)]
# Ring of four block cells around each corner edge, in cyclic order (matches `edge_fill`).
_CYC = [(0, 0), (1, 0), (1, 1), (0, 1)]


def _ring(a: int, s: int):
    o = [ax for ax in range(3) if ax != a]
    out = []
    for u, v in _CYC:
        idx = [0, 0, 0]
        idx[a], idx[o[0]], idx[o[1]] = s, u, v
        out.append(idx[0] * 4 + idx[1] * 2 + idx[2])
    return out


#: (6, 4) block cells (x*4 + y*2 + z) around each corner edge, edges in `_EDGES` order.
RINGS = np.array([_ring(a, s) for a, s in _EDGES], np.int64)
#: (8, 3) the edge (index into `_EDGES`) along each axis at each block cell.
CELL_EDGES = np.array(
    [[2 * a + ((c >> (2 - a)) & 1) for a in range(3)] for c in range(8)], np.int64
)


@dataclass(frozen=True, eq=False)
class Rule:
    """The resolved saddles of a label volume.

    Attributes
    ----------
    ranks : (P + 2, R + 2, C + 2) ndarray of int32
        Label ranks (priority: higher joins), padded by one cell of `OUT` on every side; voxel
        (i, j, k) is ``ranks[i + 1, j + 1, k + 1]``.
    edges : tuple of three ndarrays of int32
        ``edges[a][i, j, k]``: the rank bridging the voxel edge along axis `a` from corner
        (i, j, k) (corner (i, j, k) sits at (i - 0.5, j - 0.5, k - 0.5)), -1 if none.
        Shapes (P, R + 1, C + 1), (P + 1, R, C + 1), (P + 1, R + 1, C).
    corners : (K,) ndarray of int64
        Flat indices (into the (P + 1, R + 1, C + 1) corner grid) of the corners the rule fills.
    corner_cells : (K, 8) ndarray of int32
        The rank of each of the filled corner cube's eight cells (block order x*4 + y*2 + z);
        `OUT` cells stay `OUT`.
    connectivity : int
    """

    ranks: np.ndarray
    edges: tuple
    corners: np.ndarray
    corner_cells: np.ndarray
    connectivity: int

    @property
    def shape(self) -> tuple:
        return tuple(s - 2 for s in self.ranks.shape)

    @property
    def corner_shape(self) -> tuple:
        return tuple(s + 1 for s in self.shape)

    def corner_fill(self) -> dict:
        """{flat corner index: (8,) cell ranks} (for tests and small volumes)."""
        return {int(c): self.corner_cells[i] for i, c in enumerate(self.corners)}


def edge_fill(q: np.ndarray, axis: int) -> np.ndarray:
    """Bridging rank of every voxel edge along `axis` of the padded rank volume `q`, -1 if none."""
    qa = np.moveaxis(q, axis, 0)[1:-1]
    c0, c1, c2, c3 = qa[:, :-1, :-1], qa[:, 1:, :-1], qa[:, 1:, 1:], qa[:, :-1, 1:]
    inside = (c0 >= 0) & (c1 >= 0) & (c2 >= 0) & (c3 >= 0)
    d1 = inside & (c0 == c2) & (c1 != c0) & (c3 != c0)
    d2 = inside & (c1 == c3) & (c0 != c1) & (c2 != c1)
    e = np.where(d1 & d2, np.maximum(c0, c1), np.where(d1, c0, np.where(d2, c1, -1)))
    e = e.astype(np.int32)
    # back to (axis first) layout: the edge arrays are indexed like the corner grid, minus one
    # along `axis`
    return np.moveaxis(e, 0, axis)


def saddle_rule(ranks: np.ndarray, connectivity: int = 3) -> Rule:
    """Resolve the saddles of a 3D rank volume (see the module docstring).

    Parameters
    ----------
    ranks : (P, R, C) ndarray of int
        Label ranks, higher has priority (`label_order`), before any reversal.
    connectivity : {1, 3}
        3: labels of higher rank join at saddles (two labels: object 26-, background
        6-connected); 1: the reverse order.
    """
    if connectivity not in (1, 3):
        raise ValueError(f"connectivity must be 1 or 3 for a volume, got {connectivity}")
    r = np.asarray(ranks).astype(np.int32)
    if connectivity == 1:
        r = (r.max() if r.size else 0) - r
    q = np.pad(r, 1, constant_values=OUT)
    edges = tuple(edge_fill(q, a) for a in range(3))
    from ._rule_kernels import corners as corner_kernel

    corners, cells = corner_kernel(q, *edges, RINGS, CELL_EDGES)
    return Rule(
        ranks=q, edges=edges, corners=corners, corner_cells=cells, connectivity=connectivity
    )
