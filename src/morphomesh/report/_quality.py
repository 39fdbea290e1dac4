"""The quality and conformity checks: smallest angles, radius ratios and areas of the triangles,
and whether the mesh is a conforming partition of the image rectangle."""

from __future__ import annotations

import numpy as np

from .._kernels import kernels
from .._mesh import Mesh

__all__ = [
    "DEGENERATE_ANGLE",
    "DEGENERATE_AREA",
    "check_conformity",
    "compare_areas",
    "measure_quality",
]


#: A triangle with a smaller angle (degrees) or area (px²) is degenerate: no solver inverts it.
DEGENERATE_ANGLE = 0.01


DEGENERATE_AREA = 1e-6


def measure_quality(mesh: Mesh, bound: float | None = None):
    """Smallest angles, radius ratios and signed areas of the triangles; with the requested
    quality `bound`, how many triangles are under it and why: the smallest angle between two
    constrained edges (an angle of the input, which no refinement removes), a seditious
    shortest edge (`_seditious`: Triangle's rule near small input angles), or a mesh Triangle
    made with segments it may not split (``Y`` in ``mesh.info['triangle_switches']``: the
    periodic fallback, where no bound holds); the rest are unexplained
    (``below_bound_unexplained``, the first 20 in ``unexplained_triangles``)."""
    # the smallest angle lies opposite the shortest edge: one atan2 per triangle, at that vertex
    T = mesh.n_triangles
    K = kernels(T)
    if K is not None:  # the same arithmetic, triangle by triangle
        k_min, sc, rr, area_t = (np.empty(T, np.int64), np.empty((T, 2)), np.empty(T), np.empty(T))
        K["quality"](
            np.ascontiguousarray(mesh.points, np.float64),
            np.ascontiguousarray(mesh.triangles, np.int64), k_min, sc, rr, area_t,
        )  # fmt: skip
        ang = np.degrees(np.arctan2(sc[:, 0], sc[:, 1]))
    else:
        P = mesh.points[mesh.triangles]
        e0, e1, e2 = P[:, 2] - P[:, 1], P[:, 0] - P[:, 2], P[:, 1] - P[:, 0]  # opposite 0, 1, 2
        l2 = np.stack([(e * e).sum(1) for e in (e0, e1, e2)], 1)
        k_min = np.argmin(l2, axis=1)
        rows = np.arange(len(P))
        apex = P[rows, k_min]
        u = P[rows, (k_min + 1) % 3] - apex
        w = P[rows, (k_min + 2) % 3] - apex
        cr = np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
        ang = np.degrees(np.arctan2(cr, (u * w).sum(1)))
        la_, lb_, lc_ = np.sqrt(l2).T
        area_t = mesh.areas()
        s_ = 0.5 * (la_ + lb_ + lc_)
        r_in = np.abs(area_t) / np.maximum(s_, 1e-300)
        r_out = la_ * lb_ * lc_ / np.maximum(4 * np.abs(area_t), 1e-300)
        rr = 2 * r_in / np.maximum(r_out, 1e-300)
    a = ang if len(ang) else np.zeros(1)
    min_angle = {
        "min": float(a.min()),
        "p5": float(np.percentile(a, 5)),
        "median": float(np.median(a)),
        "fraction_below_20": float(np.mean(a < 20.0)),
    }
    radius_ratio = {"min": float(rr.min(initial=1.0)), "median": float(np.median(rr))}
    if bound is not None:
        under = np.flatnonzero(ang < float(bound) - 1e-6)
        k = k_min[under]
        t = mesh.triangles[under]
        v, a, b = (
            t[np.arange(len(t)), k],
            t[np.arange(len(t)), (k + 1) % 3],
            t[np.arange(len(t)), (k + 2) % 3],
        )
        n = max(mesh.n_points, 1)
        e = np.asarray(mesh.edges, np.int64).reshape(-1, 2)
        fixed = np.sort(np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1]))

        def constrained(p, q):
            key = np.minimum(p, q) * n + np.maximum(p, q)
            pos = np.clip(np.searchsorted(fixed, key), 0, max(len(fixed) - 1, 0))
            return fixed[pos] == key if len(fixed) else np.zeros(len(key), bool)

        at_input = constrained(v, a) & constrained(v, b)
        rest = np.flatnonzero(~at_input)
        seditious = np.zeros(len(under), bool)
        seditious[rest] = _seditious(mesh, a[rest], b[rest])
        # Triangle told not to split the segments (`Y`: the periodic fallback) keeps no bound
        unsplit = np.full(len(under), "Y" in str(mesh.info.get("triangle_switches", "")))
        unsplit &= ~at_input & ~seditious
        min_angle["bound"] = float(bound)
        min_angle["below_bound"] = int(len(under))
        min_angle["below_bound_at_input_angles"] = int(np.count_nonzero(at_input))
        min_angle["below_bound_seditious"] = int(np.count_nonzero(seditious))
        min_angle["below_bound_unsplit_segments"] = int(np.count_nonzero(unsplit))
        unexplained = under[~(at_input | seditious | unsplit)]
        min_angle["below_bound_unexplained"] = int(len(unexplained))
        min_angle["unexplained_triangles"] = [int(x) for x in unexplained[:20]]
    return min_angle, radius_ratio, area_t, ang


def _seditious(mesh: Mesh, a, b) -> np.ndarray:
    """(n,) the edge a–b is *seditious*: both ends are points inside boundary segments (a
    vertex with two collinear constrained edges), of two segments that meet at a vertex, at
    the same distance from it (within 0.1 % in squared distance).

    Triangle leaves a bad triangle whose shortest edge is seditious (the rule of Miller, Pav and
    Walkington that makes refinement end near small input angles: the concentric shells split
    both segments at the same distances, and splitting the triangle would split them again
    without end); this tells such triangles from the bound's real misses."""
    out = np.zeros(len(a), bool)
    if not len(a):
        return out
    P = mesh.points
    e = np.asarray(mesh.edges, np.int64).reshape(-1, 2)
    ends = np.concatenate([e, e[:, ::-1]])
    order = np.argsort(ends[:, 0], kind="stable")
    nbr = ends[order, 1]
    start = np.r_[0, np.cumsum(np.bincount(ends[:, 0], minlength=len(P)))]

    def through(x) -> bool:  # a point inside a segment: two collinear constrained edges
        if start[x + 1] - start[x] != 2:
            return False
        u, w = P[nbr[start[x]]] - P[x], P[nbr[start[x] + 1]] - P[x]
        cr = u[0] * w[1] - u[1] * w[0]
        return abs(cr) <= 1e-9 * np.hypot(*u) * np.hypot(*w) and float(u @ w) < 0

    def segment_ends(x) -> set:
        found = set()
        for first in nbr[start[x] : start[x + 1]]:
            prev, cur, steps = x, int(first), 0
            while through(cur) and steps < len(P):
                two = nbr[start[cur] : start[cur] + 2]
                prev, cur, steps = cur, int(two[0] if two[1] == prev else two[1]), steps + 1
            found.add(cur)
        return found

    for k, (p, q) in enumerate(zip(a.tolist(), b.tolist(), strict=True)):
        if not (through(p) and through(q)):
            continue
        ep, eq = segment_ends(p), segment_ends(q)
        if ep == eq:  # one segment: Triangle splits it
            continue
        for j in ep & eq:
            d1 = float(((P[p] - P[j]) ** 2).sum())
            d2 = float(((P[q] - P[j]) ** 2).sum())
            if 0.999 * d2 < d1 < 1.001 * d2:
                out[k] = True
                break
    return out


def check_conformity(mesh: Mesh, area_t, ang, table, forward, known) -> dict:
    """Areas add up to the rectangle, every edge is used once or twice (twice in opposite
    directions), the boundary lies on the rectangle, no triangle is degenerate."""
    H, W = mesh.shape
    pts = mesh.points
    edges, _, count = table
    bp = pts[edges[count == 1]]
    on_rect = (
        (np.all(np.isclose(bp[:, :, 0], -0.5), 1))
        | (np.all(np.isclose(bp[:, :, 0], H - 0.5), 1))
        | (np.all(np.isclose(bp[:, :, 1], -0.5), 1))
        | (np.all(np.isclose(bp[:, :, 1], W - 0.5), 1))
    )
    used = np.zeros(len(pts), bool)
    used[mesh.triangles.ravel()] = True
    c = {
        "total_area": float(area_t.sum()),
        "image_area": float(H * W),
        "area_error": float(abs(area_t.sum() - H * W)),
        "inverted_or_degenerate": int(np.count_nonzero(area_t <= 0)),
        "degenerate_triangles": int(
            np.count_nonzero((ang < DEGENERATE_ANGLE) | (np.abs(area_t) < DEGENERATE_AREA))
        ),
        "edges_in_more_than_two_triangles": int(np.count_nonzero(count > 2)),
        "edges_run_twice_one_way": int(np.count_nonzero((count == 2) & (forward != 1))),
        "boundary_edges_off_the_rectangle": int(np.count_nonzero(~on_rect)),
        "unused_points": int(np.count_nonzero(~used)),
        "labels_not_in_image": int(np.count_nonzero(~known)),
    }
    c["ok"] = bool(
        c["area_error"] <= 1e-6 * H * W
        and c["inverted_or_degenerate"] == 0
        and c["degenerate_triangles"] == 0
        and c["edges_in_more_than_two_triangles"] == 0
        and c["edges_run_twice_one_way"] == 0
        and c["boundary_edges_off_the_rectangle"] == 0
        and c["labels_not_in_image"] == 0
    )
    return c


def compare_areas(npx, values, rank_of_tri, area_t) -> dict:
    """Mesh area against pixel count (`npx`, per rank), per label."""
    L = len(values)
    amesh = np.bincount(rank_of_tri, weights=area_t, minlength=L + 1)
    return {
        int(values[k]): {
            "mesh": float(amesh[k]),
            "pixels": int(npx[k]),
            "relative_error": float((amesh[k] - npx[k]) / max(npx[k], 1)),
        }
        for k in range(L)
    }
