"""The stages as named functions of checked inputs, and the domain the morphology runs on.

Each stage function takes what the stages before it made and the parameters (a `MeshParams`,
checked when it was made), and calls its stage module's core on them: nothing is checked
twice, and the label order is passed down (`mesh_image` and `mesh_labels` check the image and
the parameters once, at the entry). The pipeline (`_pipeline`) and the napari stage chain
(`_napari._chain`) wire the same functions.

Where the morphology runs is the one difference between a plain image and a periodic tile:
`Plane` is the image itself; `Torus` is the image wrapped around its sides by a margin, whose
PSLG is cut to the tile and whose sides are meshed vertex for vertex (see `_periodic`). The
stages are written once, on `domain(p, shape)`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._graph import BoundaryGraph, _boundary_graph
from ._labels import LabelOrder, label_contour
from ._mesh import Mesh
from ._morphology import ThinZones, _label_thin_zones
from ._params import MeshParams
from ._points import InteriorPoints, _label_interior_points
from ._pslg import PSLG, _build_pslg
from ._skeleton import (
    RemarkablePoints,
    _label_remarkable_points,
    _label_skeletons,
    clamped_depth,
)
from ._triangulate import _triangulate

__all__ = [
    "Plane",
    "Torus",
    "contour_stage",
    "domain",
    "graph_stage",
    "interior_stage",
    "pslg_stage",
    "remarkable_stage",
    "skeletons_stage",
    "thin_stage",
    "triangulation_stage",
]

#: `label_remarkable_points`' default: a complement end point whose wedge opens by less is a
#: cusp.
CUSP_ANGLE = 60.0


def contour_stage(order: LabelOrder) -> np.ndarray:
    """Stage 'contour': ∂⁻ℓ of every label (article §2.2)."""
    return label_contour(order.ranks)


def thin_stage(order: LabelOrder, contour, p: MeshParams) -> ThinZones:
    """Stage 'thin zones': P(ℓ) and P_g of every label (article §2.5)."""
    return _label_thin_zones(order.ranks, float(p.thin_radius), contour)


def skeletons_stage(order: LabelOrder, p: MeshParams):
    """Stage 'skeletons': the band skeletons of every label and their end points (article
    §2.4; see `label_skeletons`)."""
    return _label_skeletons(order, clamped_depth(float(p.max_depth), order.ranks.shape))


def graph_stage(order: LabelOrder, p: MeshParams) -> BoundaryGraph:
    """Stage 'boundary graph': the interfaces as chains between junctions (article Part 2)."""
    return _boundary_graph(order, int(p.connectivity))


def remarkable_stage(graph: BoundaryGraph, p: MeshParams, found=None) -> RemarkablePoints:
    """Stage 'remarkable points': the skeletons' end points carried to the chains (article
    §2.4); `found` is `skeletons_stage`'s output, if computed."""
    depth = clamped_depth(float(p.max_depth), graph.shape)
    return _label_remarkable_points(graph, depth, CUSP_ANGLE, found)


def pslg_stage(graph, remarkable, thin: ThinZones, p: MeshParams, seams=None) -> PSLG:
    """Stage 'pslg': the chains simplified, remarkable points fixed (article §2.6)."""
    return _build_pslg(
        graph, remarkable, thin.contour, float(p.spacing), float(p.thin_factor),
        float(p.tolerance), float(p.k_max), None, 60, seams, bool(p.exact_areas),
    )  # fmt: skip


def interior_stage(order: LabelOrder, pslg: PSLG, thin: ThinZones, p: MeshParams) -> InteriorPoints:
    """Stage 'interior points': hit-and-run with repulsion in every region (article §2.7)."""
    return _label_interior_points(
        order.ranks, pslg.vertices, pslg.segments, order.values, float(p.interior_spacing),
        thin.region, float(p.thin_factor), float(p.avoid_factor), p.thin_radius, p.seed,
    )  # fmt: skip


def triangulation_stage(pslg: PSLG, interior, p: MeshParams, default_phase: int) -> Mesh:
    """Stage 'triangulation': one constrained Delaunay triangulation (article §2.8–2.9)."""
    kw = dict(coarsen_edge=None, thin_factor=1.0, keep_interior=False, coarsen_border=False)
    kw.update(coarsening(p))
    return _triangulate(
        pslg, interior, float(p.min_angle), None, True, default_phase, int(p.smoothing),
        p.triangulator, kw["coarsen_edge"], kw["thin_factor"], kw["keep_interior"],
        kw["coarsen_border"],
    )  # fmt: skip


def coarsening(p: MeshParams) -> dict:
    """`triangulate_pslg`'s coarsening keywords for `p`: with ``coarsen=True`` every vertex
    the bound does not need may go; with CDT and ``coarsen=False``, the refiner's Steiner
    points only (CDT refines by circumcentres and adds a third more than Triangle: this takes
    those the bound does not need back, and every interior point stays a vertex)."""
    kw = {
        "coarsen_edge": p.max_edge * p.interior_spacing,
        "thin_factor": p.thin_factor,
        "coarsen_border": not p.periodic,  # a periodic mesh's sides must match
    }
    if p.coarsen:
        return kw
    if p.triangulator == "cdt":
        return {**kw, "keep_interior": True}
    return {}


@dataclass(frozen=True)
class Plane:
    """The image as it is: the morphology runs on it, and its PSLG and mesh are its own.

    `Torus` runs the same stages on the image wrapped around its sides; the methods say where
    the two differ: `wrapped` (the label order the morphology sees), `tile` and `tile_thin`
    (a stage's output back on the image), `pslg` (the image's PSLG, and what its triangulation
    needs) and `triangulation`.
    """

    shape: tuple

    #: Pixels of wrap-around on every side (none: the image itself).
    margin = 0

    def wrapped(self, order: LabelOrder) -> LabelOrder:
        return order

    def tile(self, a):
        return a

    def tile_thin(self, thin: ThinZones) -> ThinZones:
        return thin

    def pslg(self, graph, remarkable, thin: ThinZones, p: MeshParams):
        """The image's PSLG from the chains of the image the morphology ran on, and what
        `triangulation` takes (here the PSLG itself)."""
        pslg = pslg_stage(graph, remarkable, thin, p)
        return pslg, pslg

    def triangulation(self, cut, interior, p: MeshParams, default_phase: int) -> Mesh:
        return triangulation_stage(cut, interior, p, default_phase)


@dataclass(frozen=True)
class Torus(Plane):
    """The image as one tile of a periodic medium: the morphology runs on the image wrapped by
    `margin` pixels on every side; the PSLG is simplified there with the tile's sides as seams
    and cut to the tile, and the mesh's sides match vertex for vertex (see `_periodic`)."""

    margin: int = 0

    def wrapped(self, order: LabelOrder) -> LabelOrder:
        from ._periodic import wrapped_order

        return wrapped_order(order, self.margin)

    def tile(self, a):
        from ._periodic import crop

        return crop(a, self.margin, self.shape)

    def tile_thin(self, thin: ThinZones) -> ThinZones:
        from ._periodic import crop_thin

        return crop_thin(thin, self.margin, self.shape)

    def pslg(self, graph, remarkable, thin: ThinZones, p: MeshParams):
        """The tile's PSLG: the chains of the wrapped image (`graph`, with its remarkable
        points and thin zones) simplified with the tile's sides as seams, then cut to the
        tile; and its `TileCut`, for `triangulation`."""
        from . import _periodic as per

        m, shape = self.margin, self.shape
        lam = min(p.spacing, float(graph.n_edges + 2 * (shape[0] + shape[1]) + 2))
        wrapped = pslg_stage(graph, remarkable, thin, p, seams=per.seams(m, shape))
        return per.periodic_pslg(wrapped, m, shape, border_spacing=2.0 * lam)

    def triangulation(self, cut, interior, p: MeshParams, default_phase: int) -> Mesh:
        """`triangulation_stage` with the sides matched vertex for vertex (`cut`: the
        `TileCut` or the tile's PSLG; see `triangulate_periodic`)."""
        from ._periodic import triangulate_periodic
        from ._triangulate import triangulate_pslg

        return triangulate_periodic(
            cut,
            interior,
            triangulate_pslg,
            min_angle=p.min_angle,
            default_phase=default_phase,
            smoothing=p.smoothing,
            triangulator=p.triangulator,
            **coarsening(p),
        )


def domain(p: MeshParams, shape) -> Plane:
    """Where the stages of an image of `shape` run: a `Torus` for ``p.periodic``, else the
    `Plane`."""
    shape = (int(shape[0]), int(shape[1]))
    if p.periodic:
        from ._periodic import periodic_margin

        return Torus(shape, periodic_margin(p))
    return Plane(shape)
