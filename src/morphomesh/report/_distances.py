"""The Hausdorff check: per interface (pair of labels), the distances between the mesh's edges
between the two labels and the image's boundary between them, both ways.

Two sets of the image stand for its boundary: the inter-pixel boundary (the crack edges
between the two labels) and the centres of the contour pixels of each label along the other
(the article's definition). `binary_interface` measures the one interface of a two-label image
(both labels' centres at once), `interface_distances` every pair of a label image.
"""

from __future__ import annotations

import numpy as np

from .._centres import near_centre_distance
from .._labels import label_contour
from ._nearest import (
    NearCentres,
    NearCrack,
    NearSegments,
    PairPoints,
    PairSegments,
    per_segment_sup,
    sup_along,
    two_centres,
)

__all__ = [
    "BinaryImageSide",
    "BinaryInterface",
    "PairImageSide",
    "binary_interface",
    "crack_pairs",
    "interface_distances",
]


def crack_pairs(R: np.ndarray):
    """Unit crack segments between two labels, their pair id (lo * L + hi of the ranks) and
    the two pixels."""
    L = int(R.max()) + 1
    i, j = np.nonzero(R[:-1, :] != R[1:, :])
    hs = np.stack([np.c_[i + 0.5, j - 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    hp = np.stack([np.c_[i, j], np.c_[i + 1, j]], 1)
    i, j = np.nonzero(R[:, :-1] != R[:, 1:])
    vs = np.stack([np.c_[i - 0.5, j + 0.5], np.c_[i + 0.5, j + 0.5]], 1)
    vp = np.stack([np.c_[i, j], np.c_[i, j + 1]], 1)
    seg = np.concatenate([hs, vs]).reshape(-1, 2, 2).astype(np.float64)
    pix = np.concatenate([hp, vp]).reshape(-1, 2, 2)
    ra = R[pix[:, 0, 0], pix[:, 0, 1]].astype(np.int64)
    rb = R[pix[:, 1, 0], pix[:, 1, 1]].astype(np.int64)
    pair = np.minimum(ra, rb) * L + np.maximum(ra, rb)
    return seg, pair, pix


class BinaryImageSide:
    """What `binary_interface` measures the mesh against, from the image alone: X, the contour
    pixels of both labels and their centres, the crack lookups."""

    def __init__(self, R: np.ndarray):
        self.x = x = R == 1
        # ∂⁻X and ∂⁻(Xᶜ) (cross element, the border not a contour): the pixels of each label
        # with a 4-neighbour of the other, one pass for both
        self.contour = label_contour(R)
        self.centres = np.argwhere(self.contour).astype(np.float64)
        self.to_crack = NearCrack(x)
        self._rasters = None

    def rasters(self):
        """∂⁻X and ∂⁻(Xᶜ) (only the far fallbacks of the distances read them)."""
        if self._rasters is None:
            self._rasters = self.contour & self.x, self.contour & ~self.x
        return self._rasters


class BinaryInterface:
    """The two Hausdorff distances of a binary image's one interface (both labels' contour
    centres at once: one sampling of the mesh's boundary serves both). `query` as for
    `interface_distances`; `image`: the `BinaryImageSide` of `R`, if already computed.

    Made, it starts the distances from the mesh's boundary to the image's sets in `pool`;
    `result` then lists the mesh's segments per pixel and measures the image's sets against
    them in the calling thread, and returns the figures."""

    def __init__(self, R, values, ma, mb, crack, h, pool, query=None, image=None):
        H, W = R.shape
        self.empty = len(ma) == 0 and len(crack) == 0
        if self.empty:
            return
        img = BinaryImageSide(R) if image is None else image
        near_x = NearCentres(lambda: img.rasters()[0], R, 1, 0)
        near_c = NearCentres(lambda: img.rasters()[1], R, 0, 1)
        if query is None:
            centres = img.centres
            qa, qb, qcrack = ma, mb, crack
        else:
            qm, qc, (r0, r1, c0, c1) = query
            box = np.zeros((H, W), bool)
            box[r0:r1, c0:c1] = True
            centres = np.argwhere(img.contour & box).astype(np.float64)
            qa, qb, qcrack = ma[qm], mb[qm], crack[qc]
        # mesh -> contour centres of both labels, mesh -> inter-pixel boundary
        self.f_mc = self.f_mk = None
        if len(qa) and len(centres):
            to_centres = lambda q: two_centres(q, R, near_x, near_c)  # noqa: E731
            self.f_mc = pool.submit(sup_along, qa, qb, to_centres, h)
        if len(qa) and len(qcrack):
            self.f_mk = pool.submit(sup_along, qa, qb, img.to_crack, h)
        self.args = R.shape, values, ma, mb, centres, qa, qcrack, h

    def result(self) -> dict:
        if self.empty:
            return {}
        shape, values, ma, mb, centres, qa, qcrack, h = self.args
        to_mesh = NearSegments(ma, mb, shape)
        n_m = len(qa)

        # the image's sets -> mesh here, while the pool measures mesh -> image
        both = n_m > 0 and len(centres) > 0, n_m > 0 and len(qcrack) > 0
        c_to_m = to_mesh(centres).max() if both[0] else None
        k_to_m = sup_along(qcrack[:, 0], qcrack[:, 1], to_mesh, h) if both[1] else None

        def both_ways(n_other, other_to_mesh, f_mesh_to_other):
            """As `hausdorff_to_curve` and `hausdorff_curves`: 0 when both sets are empty,
            inf when one is."""
            if n_other == 0 and n_m == 0:
                return 0.0
            if n_other == 0 or n_m == 0:
                return float("inf")
            return float(max(other_to_mesh, f_mesh_to_other.result()))

        hd_c = both_ways(len(centres), c_to_m, self.f_mc)
        hd_i = both_ways(len(qcrack), k_to_m, self.f_mk)
        return {
            f"{values[0]}|{values[1]}": {
                "hausdorff_interpixel": hd_i,
                "hausdorff_contour": hd_c,
            }
        }


def binary_interface(R, values, ma, mb, crack, h, pool, query=None, image=None) -> dict:
    """`BinaryInterface`'s figures."""
    return BinaryInterface(R, values, ma, mb, crack, h, pool, query, image).result()


class PairImageSide:
    """What `interface_distances` measures the mesh against, from the image alone: the
    distance to each pair's cracks, and the contour centres along each pair (the two pixels of
    every crack edge) with the pair and the rank of each."""

    def __init__(self, R, LL, crack, c_pair, c_pix):
        H, W = R.shape
        self.to_crack = PairSegments(crack[:, 0], crack[:, 1], c_pair, (H, W))
        cp = np.concatenate([c_pix[:, 0], c_pix[:, 1]])
        cpair = np.concatenate([c_pair, c_pair])
        key = np.unique((cp[:, 0] * W + cp[:, 1]) * (LL * LL) + cpair)
        self.cpair = key % (LL * LL)
        pix = key // (LL * LL)
        self.centres = np.stack([pix // W, pix % W], 1).astype(np.float64)
        self.crank = R[pix // W, pix % W].astype(np.int64)
        self.LL = LL
        self._slow = None

    def slow(self):
        """Distance to the centres of a pair and label (``pair * LL + rank``), any distance."""
        if self._slow is None:
            self._slow = PairPoints(self.centres, self.cpair * self.LL + self.crank)
        return self._slow


def interface_distances(
    R, values, LL, ma, mb, m_pair, crack, c_pair, c_pix, h, query=None, image=None
) -> dict:
    """Per pair of labels: the two Hausdorff distances (upper bounds) of the mesh's interface.

    `query`, if given, is ``(mesh_sel, crack_sel, (r0, r1, c0, c1))``: only the mesh segments
    and cracks selected and the contour centres in rows r0:r1, columns c0:c1 are measured; all
    of them are targets (a periodic tile in its wrapped window, `_torus`). `image`: the
    `PairImageSide` of `R` and the cracks, if already computed."""
    H, W = R.shape
    if query is None:
        qm = np.ones(len(ma), bool)
        qc = np.ones(len(crack), bool)
        box = (0, H, 0, W)
    else:
        qm, qc, box = query
    L = LL - 1
    img = PairImageSide(R, LL, crack, c_pair, c_pix) if image is None else image
    to_mesh = PairSegments(ma, mb, m_pair, (H, W))
    crack_a, crack_b = crack[:, 0], crack[:, 1]
    to_crack, centres, cpair = img.to_crack, img.centres, img.cpair
    pairs = np.unique(np.r_[m_pair, c_pair])
    idx = {int(p): k for k, p in enumerate(pairs)}
    n_p = len(pairs)
    worst_i = np.zeros(n_p)
    worst_c = np.zeros(n_p)

    def slot(codes):
        return np.searchsorted(pairs, codes)

    def acc(w, codes, vals):
        if len(vals):
            np.maximum.at(w, slot(codes), vals)

    # crack -> mesh and mesh -> crack
    qca, qcb, qcp = crack_a[qc], crack_b[qc], c_pair[qc]
    acc(worst_i, qcp, per_segment_sup(qca, qcb, lambda q, s: to_mesh(q, qcp[s]), h))
    qma, qmb, qmp = ma[qm], mb[qm], m_pair[qm]
    acc(worst_i, qmp, per_segment_sup(qma, qmb, lambda q, s: to_crack(q, qmp[s]), h))
    # centres -> mesh
    inbox = (
        (centres[:, 0] >= box[0]) & (centres[:, 0] < box[1])
        & (centres[:, 1] >= box[2]) & (centres[:, 1] < box[3])
    )  # fmt: skip
    if inbox.any():
        acc(worst_c, cpair[inbox], to_mesh(centres[inbox], cpair[inbox]))
    # mesh -> centres of both labels of the pair
    lo_r, hi_r = qmp // LL, qmp % LL

    def to_centres(q, s, own_r, other_r):
        d = near_centre_distance(q, R, own_r[s], other_r[s])
        far = d >= 1.0
        if far.any() and len(centres):
            code = qmp[s[far]] * LL + own_r[s[far]]
            d[far] = img.slow()(q[far], code)
        return d

    for own_r, other_r in ((lo_r, hi_r), (hi_r, lo_r)):
        acc(worst_c, qmp, per_segment_sup(
            qma, qmb, lambda q, s, o=own_r, t=other_r: to_centres(q, s, o, t), h))  # fmt: skip
    # a pair present on one side only has no match at all
    only_mesh = np.setdiff1d(qmp, c_pair)
    only_img = np.setdiff1d(qcp, m_pair)
    for p in np.r_[only_mesh, only_img]:
        worst_i[idx[int(p)]] = np.inf
        worst_c[idx[int(p)]] = np.inf
    out = {}
    for k, p in enumerate(pairs):
        a, b = int(p // LL), int(p % LL)
        name = f"{values[a] if a < L else '?'}|{values[b] if b < L else '?'}"
        out[name] = {
            "hausdorff_interpixel": float(worst_i[k]),
            "hausdorff_contour": float(worst_c[k]),
        }
    return out
