"""The report's figures of the image alone, computed once (and possibly beside the meshing)."""

from __future__ import annotations

import time

import numpy as np

from .._validate import check_connectivity
from ._distances import BinaryImageSide, PairImageSide, crack_pairs
from ._executor import Timer
from ._junctions import image_junctions
from ._topology import image_topology

__all__ = ["ImageSide"]


class ImageSide:
    """The fidelity report's figures of the image alone, before any mesh is seen.

    Everything here is computed from the label ranks (``order.ranks``) and the saddle rule,
    never from a mesh or from how one was made: the pixel count of every label, the cracks
    (unit inter-pixel edges between two labels) with their pairs and pixels, the components
    and Euler characteristic of every label, the junctions, and what the interface distances
    measure against (contour pixel centres, crack lookups). `mesh_labels` computes it in a
    background thread while it builds the mesh and hands it to `fidelity_report`, which
    computes it itself otherwise.

    `timings` is filled with the seconds each part took (its keys end in ': image'), and
    `seconds` with the whole.
    """

    def __init__(self, order, connectivity: int = 2, *, periodic: bool = False):
        t_start = time.perf_counter()
        self.order = order
        self.connectivity = conn = check_connectivity(connectivity)
        self.periodic = bool(periodic)
        self.timings: dict = {}
        timed = Timer(self.timings)
        R, L = order.ranks, order.n_labels
        LL = L + 1
        self.pixels = np.bincount(R.ravel(), minlength=LL)
        self._binary = self._pairs = None
        if not periodic:  # a periodic mesh's image figures are found on the torus
            crack, c_pair, c_pix = timed("cracks: image", crack_pairs, R)
            self.crack, self.c_pix = crack, c_pix
            self.c_pair = (c_pair // L) * LL + c_pair % L  # same pair code as the mesh's
            # the interface side the report will most likely need (the other one on demand)
            timed("hausdorff: image", self.binary if L == 2 else self.pairs)
            self.components, self.n_components, self.topology = timed(
                "topology: image", image_topology, R, order.values, conn
            )
            self.junctions = timed("junctions: image", image_junctions, R)
        self.seconds = time.perf_counter() - t_start

    def matches(self, order, connectivity: int, periodic: bool) -> bool:
        """Computed for these ranks (the same array) and this rule."""
        return (
            self.order.ranks is order.ranks
            and self.connectivity == connectivity
            and self.periodic == bool(periodic)
        )

    def binary(self) -> BinaryImageSide:
        if self._binary is None:
            self._binary = BinaryImageSide(self.order.ranks)
        return self._binary

    def pairs(self) -> PairImageSide:
        if self._pairs is None:
            self._pairs = PairImageSide(
                self.order.ranks, self.order.n_labels + 1, self.crack, self.c_pair, self.c_pix
            )
        return self._pairs
