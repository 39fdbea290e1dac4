"""The checks of a mesh that is not periodic: everything measured in the image rectangle."""

from __future__ import annotations

import numpy as np

from ._distances import BinaryInterface, interface_distances
from ._junctions import compare_adjacency, compare_junctions
from ._labels import interface_segments
from ._mesh_side import MeshSide
from ._topology import count_by_label, mesh_euler, one_to_one, per_label, vertex_labels

__all__ = ["FlatChecks"]


class FlatChecks:
    """The checks of a mesh of the image rectangle, as `fidelity_report` runs them.

    Made (once the image side is known), it finds the mesh's edges between two labels, starts
    the distances of a binary image's one interface in the report's pool and finds which labels
    meet at each vertex. `pixels` (run in the pool) checks the pixels and the one-to-one map of
    the components; `beside_pixels` (meanwhile, in the calling thread) counts the mesh's
    topology in the pool and measures the interfaces; `result` gathers the figures.
    """

    def __init__(self, m: MeshSide, image, labels: np.ndarray, connectivity: int, h: float):
        self.m, self.image, self.labels, self.h = m, image, labels, h
        self.ma, self.mb, self.m_pair = interface_segments(m.mesh, m.rank_of_tri, m.LL, m.table)
        self.binary = m.L == 2 and bool(np.all(m.known))
        if self.binary:  # its distances from the mesh start in the pool now
            self.hd = m.timed(
                "hausdorff", BinaryInterface, m.ranks, m.values, self.ma, self.mb, image.crack,
                h, m.pool, image=image.binary(),
            )  # fmt: skip
        self.vl = m.timed("vertex labels", vertex_labels, m.mesh, m.rank_of_tri, m.LL)

    def pixels(self):
        """Pixel centres in a triangle of their own label, the mesh component there, and
        whether the image's and the mesh's components map one to one."""
        m, img = self.m, self.image
        own, component = m.timed("pixels", m.pixel_check, self.labels)
        one = m.timed("topology", one_to_one, img.components, img.n_components, component, m.n_comp)
        return own, component, one

    def beside_pixels(self) -> None:
        """The mesh's components and holes per label (in the pool), and the interfaces' distances
        (here)."""
        m, img = self.m, self.image
        self.f_topo = m.pool.submit(m.timed, "topology", self._mesh_topology)
        if self.binary:
            self.interfaces = m.timed("hausdorff", self.hd.result)
        else:
            self.interfaces = m.timed(
                "hausdorff", interface_distances, m.ranks, m.values, m.LL, self.ma, self.mb,
                self.m_pair, img.crack, img.c_pair, img.c_pix, self.h, image=img.pairs(),
            )  # fmt: skip

    def _mesh_topology(self) -> dict:
        """Components and holes per label in the mesh."""
        m = self.m
        mesh_n = count_by_label(m.comp, m.n_comp, m.rank_of_tri, m.LL)
        chi = mesh_euler(m.mesh, m.rank_of_tri, m.LL, m.table, vl=self.vl)
        return per_label(m.values, mesh_n, chi)

    def result(self, pixels) -> dict:
        """The figures: every image component maps to one mesh component of its label, and
        back; adjacency and junctions."""
        m, img = self.m, self.image
        _, _, one = pixels
        mesh_topo = self.f_topo.result()
        img_topo = img.topology
        differs = [v for v in img_topo if img_topo[v] != mesh_topo[v]]
        topo = {
            "image": img_topo,
            "mesh": mesh_topo,
            "match": bool(not differs and one and np.all(m.known)),
            "labels_differing": differs[:20],
            "one_to_one": one,
        }
        junctions = m.timed(
            "junctions", compare_junctions, m.ranks, m.mesh, m.rank_of_tri, m.LL,
            ji=img.junctions, vl=self.vl,
        )  # fmt: skip
        return {
            "interfaces": self.interfaces,
            "topology": topo,
            "adjacency": compare_adjacency(m.values, m.LL, img.c_pair, self.m_pair),
            "junctions": junctions,
            "periodic": None,
        }
