"""Compiled pieces of `_surface`: the refined-cell label, the faces touched by a filled zone,
and the faces of the zones themselves (few: they exist only at saddles)."""

from __future__ import annotations

import numpy as np
from numba import njit

# face-local grid positions (quarter voxels from the face's low corner) of the 4 x 4 grid
_GRID = np.array([0, 1, 3, 4], np.int64)


@njit(cache=True, inline="always")
def perm(a, u, v, w):
    """(u along axis a, v along (a + 1) % 3, w along (a + 2) % 3) -> (x, y, z)."""
    if a == 0:
        return u, v, w
    if a == 1:
        return w, u, v
    return v, w, u


@njit(cache=True)
def rlabel(q, e0, e1, e2, cidx, ccells, X, Y, Z, mx, my, mz):
    """Rank of the refined cell of padded voxel (X, Y, Z) with roles (mx, my, mz) (0: the
    half-slab at the voxel's low face, 1: the core, 2: the half-slab at its high face)."""
    lab = q[X, Y, Z]
    if lab < 0:
        return lab
    h = (mx != 1) + (my != 1) + (mz != 1)
    if h < 2:
        return lab
    ci = X - 1 if mx == 0 else X
    cj = Y - 1 if my == 0 else Y
    ck = Z - 1 if mz == 0 else Z
    if h == 3:
        kk = cidx[ci, cj, ck]
        if kk >= 0:
            bx = 1 if mx == 0 else 0
            by = 1 if my == 0 else 0
            bz = 1 if mz == 0 else 0
            return ccells[kk, bx * 4 + by * 2 + bz]
        return lab
    if mx == 1:
        e = e0[X - 1, cj, ck]
    elif my == 1:
        e = e1[ci, Y - 1, ck]
    else:
        e = e2[ci, cj, Z - 1]
    return e if e >= 0 else lab


@njit(cache=True)
def is_filled(q, e0, e1, e2, cidx, X, Y, Z, mx, my, mz):
    """The refined cell lies in a zone the rule fills (its label may differ from its voxel's)."""
    if q[X, Y, Z] < 0:
        return False
    h = (mx != 1) + (my != 1) + (mz != 1)
    if h < 2:
        return False
    ci = X - 1 if mx == 0 else X
    cj = Y - 1 if my == 0 else Y
    ck = Z - 1 if mz == 0 else Z
    if h == 3:
        return cidx[ci, cj, ck] >= 0
    if mx == 1:
        return e0[X - 1, cj, ck] >= 0
    if my == 1:
        return e1[ci, Y - 1, ck] >= 0
    return e2[ci, cj, Z - 1] >= 0


@njit(cache=True)
def _put(pts, lab, n, p0, p1, p2, back, front, side):
    for s in range(3):
        pts[3 * n, s] = p0[s]
        pts[3 * n + 1, s] = p1[s]
        pts[3 * n + 2, s] = p2[s]
    lab[n, 0] = back
    lab[n, 1] = front
    lab[n, 2] = side


@njit(cache=True)
def _face_point(a, pa, pb0, pc0, gb, gc):
    x, y, z = perm(a, pa, pb0 + gb, pc0 + gc)
    return np.array([x, y, z], np.int64)


@njit(cache=True)
def touched_faces(q, e0, e1, e2, cidx, ccells, faces, act):
    """Triangles of the voxel faces a filled zone touches.

    faces : (F, 4) int64 rows (axis a, u, v, w): the face between padded voxels (u, v, w) and
        (u + 1, v, w) in the axis-a frame (`perm`); act : (F, 4) bool, the activity of its
        sides (left, right, bottom, top in the face's (b, c) frame): an active side keeps the
        grid points at 1/4 from its ends (every face along that voxel edge has them).
    Returns points (3T, 3) and rows (T, 3) of (back, front, side).
    """
    nf = faces.shape[0]
    pts = np.empty((3 * 32 * nf, 3), np.int64)
    lab = np.empty((32 * nf, 3), np.int32)
    n = 0
    ing = np.zeros((3, 3), np.bool_)
    pb_ = np.zeros((3, 3), np.int32)
    pf_ = np.zeros((3, 3), np.int32)
    nxt = np.full(16, -1, np.int64)
    loop = np.empty(17, np.int64)
    keep = np.empty(17, np.bool_)
    for r in range(nf):
        a, u, v, w = faces[r, 0], faces[r, 1], faces[r, 2], faces[r, 3]
        X0, Y0, Z0 = perm(a, u, v, w)
        X1, Y1, Z1 = perm(a, u + 1, v, w)
        lb = q[X0, Y0, Z0]
        lf = q[X1, Y1, Z1]
        side = -1
        if lb < 0:
            side = 2 * a
        elif lf < 0:
            side = 2 * a + 1
        pa = 4 * u - 2
        pb0 = 4 * v - 6
        pc0 = 4 * w - 6
        for sb in range(3):
            for sc in range(3):
                mx, my, mz = perm(a, 2, sb, sc)
                pb_[sb, sc] = rlabel(q, e0, e1, e2, cidx, ccells, X0, Y0, Z0, mx, my, mz)
                mx, my, mz = perm(a, 0, sb, sc)
                pf_[sb, sc] = rlabel(q, e0, e1, e2, cidx, ccells, X1, Y1, Z1, mx, my, mz)
                ing[sb, sc] = pb_[sb, sc] == lb and pf_[sb, sc] == lf
        # G1 is the 4-connected part of the sub-squares with the voxels' own pair that holds
        # the core; a corner cell of a filled corner may keep the pair while its strips do
        # not, and is then a square of its own
        core = np.zeros((3, 3), np.bool_)
        if lb != lf and ing[1, 1]:
            core[1, 1] = True
            for sb, sc in ((0, 1), (2, 1), (1, 0), (1, 2)):
                core[sb, sc] = ing[sb, sc]
            for sb, sc in ((0, 0), (2, 0), (0, 2), (2, 2)):
                core[sb, sc] = ing[sb, sc] and (core[sb, 1] or core[1, sc])
        alone = np.zeros((3, 3), np.bool_)
        for sb in range(3):
            for sc in range(3):
                alone[sb, sc] = (ing[sb, sc] and not core[sb, sc]) or (
                    not ing[sb, sc] and pb_[sb, sc] != pf_[sb, sc]
                )
        # outline of the union of G1 sub-squares (counter-clockwise), on the 4 x 4 grid
        for t in range(16):
            nxt[t] = -1
        for sb in range(3):
            for sc in range(3):
                if not core[sb, sc]:
                    continue
                if sc == 0 or not core[sb, sc - 1]:  # bottom
                    nxt[sb * 4 + sc] = (sb + 1) * 4 + sc
                if sb == 2 or not core[sb + 1, sc]:  # right
                    nxt[(sb + 1) * 4 + sc] = (sb + 1) * 4 + sc + 1
                if sc == 2 or not core[sb, sc + 1]:  # top
                    nxt[(sb + 1) * 4 + sc + 1] = sb * 4 + sc + 1
                if sb == 0 or not core[sb - 1, sc]:  # left
                    nxt[sb * 4 + sc + 1] = sb * 4 + sc
        start = -1
        for t in range(16):
            if nxt[t] >= 0:
                start = t
                break
        m = 0
        t = start
        while start >= 0:
            loop[m] = t
            m += 1
            t = nxt[t]
            if t == start or m > 16:
                break
        # drop the points at 1/4 from the ends of inactive sides (on the face's border)
        mk = 0
        for i in range(m):
            gb = loop[i] // 4
            gc = loop[i] % 4
            drop = False
            if gb == 0 and (gc == 1 or gc == 2) and not act[r, 0]:
                drop = True
            if gb == 3 and (gc == 1 or gc == 2) and not act[r, 1]:
                drop = True
            if gc == 0 and (gb == 1 or gb == 2) and not act[r, 2]:
                drop = True
            if gc == 3 and (gb == 1 or gb == 2) and not act[r, 3]:
                drop = True
            keep[i] = not drop
            if not drop:
                mk += 1
        centre = _face_point(a, pa, pb0, pc0, 2, 2)
        # kept outline points as face-local positions, with the midpoint of every border
        # side the outline runs along (every face along that voxel edge has it)
        kb = np.empty(24, np.int64)
        kc = np.empty(24, np.int64)
        nk = 0
        for i in range(m):
            if keep[i]:
                kb[nk] = _GRID[loop[i] // 4]
                kc[nk] = _GRID[loop[i] % 4]
                nk += 1
        rb = np.empty(32, np.int64)
        rc = np.empty(32, np.int64)
        nr = 0
        for i in range(nk):
            b1, c1 = kb[i], kc[i]
            b2, c2 = kb[(i + 1) % nk], kc[(i + 1) % nk]
            rb[nr] = b1
            rc[nr] = c1
            nr += 1
            # the midpoint of a crease side (act[r, 4:8]: left, right, bottom, top)
            if (
                b1 == b2
                and (b1 == 0 or b1 == 4)
                and min(c1, c2) < 2 < max(c1, c2)
                and (act[r, 4] if b1 == 0 else act[r, 5])
            ):
                rb[nr] = b1
                rc[nr] = 2
                nr += 1
            elif (
                c1 == c2
                and (c1 == 0 or c1 == 4)
                and min(b1, b2) < 2 < max(b1, b2)
                and (act[r, 6] if c1 == 0 else act[r, 7])
            ):
                rb[nr] = 2
                rc[nr] = c1
                nr += 1
        for i in range(nr):
            p1 = _face_point(a, pa, pb0, pc0, rb[i], rc[i])
            p2 = _face_point(a, pa, pb0, pc0, rb[(i + 1) % nr], rc[(i + 1) % nr])
            _put(pts, lab, n, centre, p1, p2, lb, lf, side)
            n += 1
        # sub-squares with a pair of their own (cells of a split corner)
        for sb in range(3):
            for sc in range(3):
                if not alone[sb, sc]:
                    continue
                g = (_GRID[sb], _GRID[sb + 1], _GRID[sc], _GRID[sc + 1])
                q00 = _face_point(a, pa, pb0, pc0, g[0], g[2])
                q10 = _face_point(a, pa, pb0, pc0, g[1], g[2])
                q11 = _face_point(a, pa, pb0, pc0, g[1], g[3])
                q01 = _face_point(a, pa, pb0, pc0, g[0], g[3])
                _put(pts, lab, n, q00, q10, q11, pb_[sb, sc], pf_[sb, sc], side)
                n += 1
                _put(pts, lab, n, q00, q11, q01, pb_[sb, sc], pf_[sb, sc], side)
                n += 1
    return pts[: 3 * n], lab[:n]


@njit(cache=True)
def _cell_bounds(X, m):
    """Quarter-voxel interval of role m of padded voxel X along one axis."""
    lo = 4 * X - 6
    if m == 0:
        return lo, lo + 1
    if m == 1:
        return lo + 1, lo + 3
    return lo + 3, lo + 4


@njit(cache=True)
def zone_faces(q, e0, e1, e2, cidx, ccells, cells):
    """Faces between refined cells of one voxel where one of them is filled by the rule.

    cells : (K, 6) int64 rows (X, Y, Z, mx, my, mz) of the filled cells.
    """
    K = cells.shape[0]
    pts = np.empty((3 * 12 * K, 3), np.int64)
    lab = np.empty((12 * K, 3), np.int32)
    n = 0
    c0 = np.empty(3, np.int64)
    m0 = np.empty(3, np.int64)
    for r in range(K):
        for s in range(3):
            c0[s] = cells[r, s]
            m0[s] = cells[r, 3 + s]
        L0 = rlabel(q, e0, e1, e2, cidx, ccells, c0[0], c0[1], c0[2], m0[0], m0[1], m0[2])
        for d in range(3):
            for sgn in (-1, 1):
                m1 = m0[d] + sgn
                if m1 < 0 or m1 > 2:
                    continue  # across the voxel's face: a voxel-face sub-square
                mm = m0.copy()
                mm[d] = m1
                L1 = rlabel(q, e0, e1, e2, cidx, ccells, c0[0], c0[1], c0[2], mm[0], mm[1], mm[2])
                if L1 == L0:
                    continue
                if is_filled(q, e0, e1, e2, cidx, c0[0], c0[1], c0[2], mm[0], mm[1], mm[2]):
                    # both filled: emit once, from the cell with the lower role along d
                    if sgn < 0:
                        continue
                # the plane between the two cells along d
                lo0, hi0 = _cell_bounds(c0[d], m0[d])
                plane = hi0 if sgn > 0 else lo0
                b = (d + 1) % 3
                c = (d + 2) % 3
                b_lo, b_hi = _cell_bounds(c0[b], m0[b])
                c_lo, c_hi = _cell_bounds(c0[c], m0[c])
                back, front = (L0, L1) if sgn > 0 else (L1, L0)
                p00 = np.empty(3, np.int64)
                p10 = np.empty(3, np.int64)
                p11 = np.empty(3, np.int64)
                p01 = np.empty(3, np.int64)
                for pt, (yb, yc) in (
                    (p00, (b_lo, c_lo)),
                    (p10, (b_hi, c_lo)),
                    (p11, (b_hi, c_hi)),
                    (p01, (b_lo, c_hi)),
                ):
                    x, y, z = perm(d, plane, yb, yc)
                    pt[0] = x
                    pt[1] = y
                    pt[2] = z
                _put(pts, lab, n, p00, p10, p11, back, front, -1)
                n += 1
                _put(pts, lab, n, p00, p11, p01, back, front, -1)
                n += 1
    return pts[: 3 * n], lab[:n]
