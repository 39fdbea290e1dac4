"""The exact boundary surface of the resolved partition (the 3D crack surface with its bridges).

Every voxel face between two labels (the box's outside counts as a label) is part of the
surface; where the saddle rule (`_rule`) fills an edge prism or a corner cube, the faces around
it are cut by the refined grid (δ = 1/4 voxel) and the zone's own faces are added, so that the
surface is exactly the boundary of the construction: closed and oriented per label, conforming
(no T-junction), every voxel centre at 1/4 voxel or more from it.

Coordinates are integers in quarter voxels: voxel (i, j, k) is the cube
[4i - 2, 4i + 2] × [4j - 2, 4j + 2] × [4k - 2, 4k + 2]. Each triangle carries the rank on each
side (``back``: the side its normal points away from; ``front``: the side it points to) and the
side of the box it lies on, for the faces against the outside. A voxel face no zone touches is
two triangles; a touched one is a fan around its centre over the outline of the part its two
voxels' labels keep, plus the cells of a split corner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._geometry import unique_rows
from ._rule import Rule

__all__ = ["FineSurface", "closed_per_label", "fine_surface", "touched_voxels"]


@dataclass(frozen=True, eq=False)
class FineSurface:
    """The exact surface.

    Attributes
    ----------
    points : (N, 3) ndarray of int64
        Vertices in quarter voxels (see the module docstring).
    triangles : (T, 3) ndarray of int64
        Counter-clockwise seen from `front`.
    back, front : (T,) ndarray of int32
        Rank on each side; -1 (`OUT`) for the outside of the box.
    side : (T,) ndarray of int8
        Box side (0, 1: axis 0 low and high; 2, 3: axis 1; 4, 5: axis 2) for the faces against
        the outside, -1 elsewhere.
    shape : tuple
        (P, R, C) of the volume.
    """

    points: np.ndarray
    triangles: np.ndarray
    back: np.ndarray
    front: np.ndarray
    side: np.ndarray
    shape: tuple

    @property
    def coords(self) -> np.ndarray:
        """(N, 3) float64 vertex coordinates in voxels."""
        return self.points * 0.25

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)


def _frame(arr: np.ndarray, a: int) -> np.ndarray:
    """View of `arr` with axis `a` first, then (a + 1) % 3, then (a + 2) % 3."""
    return np.transpose(arr, (a, (a + 1) % 3, (a + 2) % 3))


def _active_edges(rule: Rule, filled: np.ndarray) -> list:
    """Per axis: the voxel edges whose quarter points every face along them keeps (the edge is
    bridged, or a corner at one of its ends is filled)."""
    out = []
    for d in range(3):
        e = rule.edges[d] >= 0
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[d] = slice(0, -1)
        hi[d] = slice(1, None)
        out.append(e | filled[tuple(lo)] | filled[tuple(hi)])
    return out


# The ring of a face's outline, counter-clockwise in its (b, c) frame, quarter voxels: corners
# and the midpoints of the left (b = 0), bottom (c = 0), right and top sides.
_CORNERS = ((0, 0), (4, 0), (4, 4), (0, 4))
_MIDS = {"bottom": (2, 0), "right": (4, 2), "top": (2, 4), "left": (0, 2)}


def _face_template(mask: int):
    """Triangles (as (k, 3, 2) face-local points) of a face whose crease sides are the bits of
    `mask` (1 left, 2 right, 4 bottom, 8 top): two triangles when it has none, else a fan from
    its centre over its corners and the midpoints of its crease sides. A midpoint lets the
    simplification cross a step of the staircase half-way."""
    if mask == 0:
        c = _CORNERS
        return np.array([(c[0], c[1], c[2]), (c[0], c[2], c[3])])
    ring = [_CORNERS[0]]
    if mask & 4:
        ring.append(_MIDS["bottom"])
    ring.append(_CORNERS[1])
    if mask & 2:
        ring.append(_MIDS["right"])
    ring.append(_CORNERS[2])
    if mask & 8:
        ring.append(_MIDS["top"])
    ring.append(_CORNERS[3])
    if mask & 1:
        ring.append(_MIDS["left"])
    n = len(ring)
    return np.array([((2, 2), ring[k], ring[(k + 1) % n]) for k in range(n)])


_TEMPLATES = [_face_template(m) for m in range(16)]


def _untouched_triangles(a, u, v, w, mask):
    """The triangles of plain faces (counter-clockwise for normal +a) as (T, 3, 3) quarter
    points, and the face each comes from."""
    pa = 4 * u - 2
    pb = 4 * v - 6
    pc = 4 * w - 6
    out = []
    owner = []
    for m in range(16):
        sel = np.flatnonzero(mask == m)
        if len(sel) == 0:
            continue
        tpl = _TEMPLATES[m]  # (k, 3, 2)
        gb = pb[sel, None, None] + tpl[None, :, :, 0]
        gc = pc[sel, None, None] + tpl[None, :, :, 1]
        ga = np.broadcast_to(pa[sel, None, None], gb.shape)
        xyz = [None, None, None]
        xyz[a], xyz[(a + 1) % 3], xyz[(a + 2) % 3] = ga, gb, gc
        out.append(np.stack(xyz, axis=-1).reshape(-1, 3, 3))
        owner.append(np.repeat(sel, len(tpl)))
    if not out:
        return np.zeros((0, 3, 3), np.int64), np.zeros(0, np.int64)
    return np.concatenate(out), np.concatenate(owner)


def fine_surface(rule: Rule) -> FineSurface:
    """The exact surface of the construction of `rule` (see the module docstring)."""
    from . import _surface_kernels as K

    q = rule.ranks
    dims = rule.shape
    cshape = rule.corner_shape
    cidx = np.full(cshape, -1, np.int32)
    cidx.reshape(-1)[rule.corners] = np.arange(len(rule.corners), dtype=np.int32)
    filled = cidx >= 0
    # a split corner's cells may differ across a face between two voxels of one label
    split = np.zeros(cshape, bool)
    cc = rule.corner_cells
    inside = cc >= 0
    first = np.where(inside, cc, -2).max(axis=1)
    split.reshape(-1)[rule.corners] = np.any(inside & (cc != first[:, None]), axis=1)
    act = _active_edges(rule, filled)
    e0, e1, e2 = rule.edges
    ccells = np.ascontiguousarray(rule.corner_cells, dtype=np.int32)
    if ccells.size == 0:
        ccells = np.zeros((1, 8), np.int32)

    tri_pts, tri_lab = [], []
    touched_rows, touched_act = [], []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        na, nb, nc = dims[a], dims[b], dims[c]
        qa = _frame(q, a)
        lb = qa[0 : na + 1, 1 : nb + 1, 1 : nc + 1]
        lf = qa[1 : na + 2, 1 : nb + 1, 1 : nc + 1]
        diff = lb != lf
        fa = _frame(filled, a)
        corner_hit = (
            fa[:, :-1, :-1] | fa[:, 1:, :-1] | fa[:, :-1, 1:] | fa[:, 1:, 1:]
        )  # (na + 1, nb, nc)
        ac = _frame(act[c], a)  # (na + 1, nb + 1, nc): edges along c
        ab = _frame(act[b], a)  # (na + 1, nb, nc + 1): edges along b
        left, right = ac[:, :-1, :], ac[:, 1:, :]
        bottom, top = ab[:, :, :-1], ab[:, :, 1:]
        touched = diff & (corner_hit | left | right | bottom | top)
        # crease sides: the face does not go on flat across that side (same two labels on
        # the neighbouring voxels in the face's plane)
        lo_n = qa[0 : na + 1]
        hi_n = qa[1 : na + 2]
        crease = np.zeros(diff.shape, np.int64)
        for bit, (dv, dw) in ((1, (-1, 0)), (2, (1, 0)), (4, (0, -1)), (8, (0, 1))):
            sv = slice(1 + dv, nb + 1 + dv)
            sw = slice(1 + dw, nc + 1 + dw)
            flat = (lo_n[:, sv, sw] == lb) & (hi_n[:, sv, sw] == lf)
            crease |= np.where(flat, 0, bit)
        sa = _frame(split, a)
        touched |= ~diff & (sa[:, :-1, :-1] | sa[:, 1:, :-1] | sa[:, :-1, 1:] | sa[:, 1:, 1:])
        plain = diff & ~touched
        u, v, w = np.nonzero(plain)
        pts, owner = _untouched_triangles(a, u, v + 1, w + 1, crease[u, v, w])
        back = lb[u, v, w][owner]
        front = lf[u, v, w][owner]
        side = np.where(back < 0, 2 * a, np.where(front < 0, 2 * a + 1, -1))
        tri_pts.append(pts.reshape(-1, 3))
        tri_lab.append(np.stack([back, front, side], axis=1).astype(np.int32))
        u, v, w = np.nonzero(touched)
        touched_rows.append(np.stack([np.full_like(u, a), u, v + 1, w + 1], axis=1))
        cr = crease[u, v, w]
        touched_act.append(
            np.stack(
                [
                    left[u, v, w],
                    right[u, v, w],
                    bottom[u, v, w],
                    top[u, v, w],
                    (cr & 1) > 0,
                    (cr & 2) > 0,
                    (cr & 4) > 0,
                    (cr & 8) > 0,
                ],
                axis=1,
            )
        )
    rows = np.concatenate(touched_rows).astype(np.int64)
    if len(rows):
        p, lab = K.touched_faces(q, e0, e1, e2, cidx, ccells, rows, np.concatenate(touched_act))
        tri_pts.append(p)
        tri_lab.append(lab)
    cells = _filled_cells(rule, q)
    if len(cells):
        p, lab = K.zone_faces(q, e0, e1, e2, cidx, ccells, cells)
        tri_pts.append(p)
        tri_lab.append(lab)
    pts = np.concatenate(tri_pts)
    lab = np.concatenate(tri_lab)
    off = pts.min(axis=0)
    span = pts.max(axis=0) - off + 1
    key = ((pts[:, 0] - off[0]) * span[1] + (pts[:, 1] - off[1])) * span[2] + (pts[:, 2] - off[2])
    ukey, inverse = np.unique(key, return_inverse=True)
    points = (
        np.stack([ukey // (span[1] * span[2]), (ukey // span[2]) % span[1], ukey % span[2]], axis=1)
        + off
    )
    return FineSurface(
        points=points.astype(np.int64),
        triangles=inverse.reshape(-1, 3).astype(np.int64),
        back=lab[:, 0].copy(),
        front=lab[:, 1].copy(),
        side=lab[:, 2].astype(np.int8),
        shape=dims,
    )


def _filled_cells(rule: Rule, q: np.ndarray) -> np.ndarray:
    """(K, 6) rows (X, Y, Z, mx, my, mz) of the refined cells inside the box in filled zones."""
    out = []
    cshape = rule.corner_shape
    if len(rule.corners):
        ci, cj, ck = np.unravel_index(rule.corners, cshape)
        for bx in range(2):
            for by in range(2):
                for bz in range(2):
                    X, Y, Z = ci + bx, cj + by, ck + bz
                    m = np.stack(
                        [
                            np.full_like(X, 2 - 2 * bx),
                            np.full_like(X, 2 - 2 * by),
                            np.full_like(X, 2 - 2 * bz),
                        ],
                        axis=1,
                    )
                    rows = np.concatenate([np.stack([X, Y, Z], axis=1), m], axis=1)
                    out.append(rows[q[X, Y, Z] >= 0])
    for d in range(3):
        idx = np.nonzero(rule.edges[d] >= 0)
        if len(idx[0]) == 0:
            continue
        for s1 in range(2):
            for s2 in range(2):
                X = [None, None, None]
                mm = [None, None, None]
                X[d] = idx[d] + 1
                mm[d] = np.ones_like(idx[d])
                o = [t for t in range(3) if t != d]
                for t, s in zip(o, (s1, s2), strict=True):
                    X[t] = idx[t] + s
                    mm[t] = np.full_like(idx[t], 2 - 2 * s)
                out.append(np.stack(X + mm, axis=1))
    if not out:
        return np.zeros((0, 6), np.int64)
    return np.concatenate(out).astype(np.int64)


def touched_voxels(surf: FineSurface, ranks: np.ndarray):
    """For every triangle of the exact surface, the voxels on each side of it whose cube holds
    it: (T,) flat voxel indices (into the (P, R, C) volume) behind and in front, -1 outside.

    A triangle on a voxel face lies in the two voxels of that face; one inside a voxel (the faces
    of the rule's zones) in that voxel on both sides."""
    p = surf.points[surf.triangles].astype(np.float64)
    c = p.mean(axis=1)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    shape = np.array(ranks.shape)
    out = []
    for sgn in (-1.0, 1.0):
        q = c + sgn * 0.01 * n  # a hundredth of a quarter voxel off the triangle
        ijk = np.floor((q + 2.0) / 4.0).astype(np.int64)  # voxel i spans [4i - 2, 4i + 2]
        inside = np.all((ijk >= 0) & (ijk < shape), axis=1)
        flat = np.where(
            inside, np.ravel_multi_index(tuple(np.clip(ijk, 0, shape - 1).T), ranks.shape), -1
        )
        out.append(flat)
    return out[0], out[1]


def closed_per_label(surf: FineSurface) -> bool:
    """Every label's boundary (triangles with it on one side, oriented away from it) is a
    closed oriented surface: each edge used once in each direction."""
    tri = surf.triangles
    rows = []
    for lab_side, flip in ((surf.back, False), (surf.front, True)):
        t = tri[:, ::-1] if flip else tri
        for k in range(3):
            a, b = t[:, k], t[:, (k + 1) % 3]
            rows.append(
                np.stack(
                    [lab_side, np.minimum(a, b), np.maximum(a, b), np.where(a < b, 1, -1)], axis=1
                )
            )
    r = np.concatenate(rows)
    r = r[r[:, 0] >= 0]
    key = unique_rows(r[:, :3], return_inverse=True)[1]
    s = np.bincount(key, weights=r[:, 3])
    return bool(np.all(s == 0))
