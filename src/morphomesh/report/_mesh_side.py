"""What every check of the report reads off the mesh, computed once."""

from __future__ import annotations

from .._mesh import Mesh, edge_table
from ._labels import ranks_of_triangles
from ._pixels import pixel_check
from ._quality import check_conformity, compare_areas, measure_quality
from ._topology import triangle_components

__all__ = ["MeshSide"]


class MeshSide:
    """The mesh's side of the report: the rank of each triangle's label in the image's label
    order (`order`), the edge table, the components of same-label triangles, the quality,
    conformity and area figures.

    Made, it starts the quality figures in `pool` and builds the ranks and the edge table;
    `measure` then finds the components and, with the quality, the conformity and the areas
    (against the pixel counts of `image`, an `ImageSide`). `timed` is the report's `Timer`.
    """

    def __init__(self, mesh: Mesh, order, pool, timed, min_angle_bound: float | None):
        self.mesh, self.pool, self.timed = mesh, pool, timed
        self.ranks, self.values, self.L = order.ranks, order.values, order.n_labels
        self.LL = self.L + 1
        self._quality = pool.submit(timed, "quality", measure_quality, mesh, min_angle_bound)
        self.rank_of_tri, self.known = ranks_of_triangles(mesh, self.values)
        edges, etri, count, self.forward = timed(
            "edges", edge_table, mesh.triangles, mesh.n_points, directions=True
        )
        self.table = edges, etri, count

    def measure(self, image) -> None:
        """The components, then the quality, conformity and area figures."""
        mesh, timed = self.mesh, self.timed
        self.comp, self.n_comp = timed("mesh components", triangle_components, mesh, self.table)
        self.min_angle, self.radius_ratio, area_t, ang = self._quality.result()
        self.conformity = timed(
            "conformity", check_conformity, mesh, area_t, ang, self.table, self.forward, self.known
        )
        self.area = compare_areas(image.pixels, self.values, self.rank_of_tri, area_t)

    def pixel_check(self, labels):
        """`pixel_check` of this mesh against `labels` (the image the ranks are of)."""
        return pixel_check(
            self.mesh, labels, self.ranks, self.rank_of_tri, self.comp, self.n_comp, self.table,
            self.conformity["ok"],
        )  # fmt: skip
