"""The fidelity report of a volume mesh, from the mesh and the image alone.

* voxel centres: every voxel centre is located in the tetrahedra; it must lie in one of its own
  label (a centre in another label, or in none, is counted);
* per interface a|b: the Hausdorff distance, both ways, between the mesh's faces between a and b
  and the exact surface of that interface (the voxel faces between a and b, with the bridges of
  the saddle rule), and between those faces and the centres of the voxels of a and b on it;
  measured on samples at `step` voxel, so each figure is within step/√2 of the true one;
* topology: per label, components and Euler characteristic, image (under the rule) against mesh;
* adjacency: the pairs of labels that touch, image (an exact interface between them) against
  mesh (faces between them);
* junction curves: the Hausdorff distance, both ways, between the mesh's junction curves and
  the image's (the edges of the exact surface where three or more labels meet, or an interface
  meets a box side), on samples every `JUNCTION_STEP` voxel (at most one voxel);
* conformity: every inner face shared by two tetrahedra, the boundary of the mesh exactly the
  box's sides, no inverted tetrahedron, volumes summing to the box;
* quality: dihedral angles and radius-edge ratios;
* per label, its mesh volume against its voxel count.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .._geometry import triangle_keys, unique_rows, unique_values
from ._rule import Rule
from ._surface import FineSurface, touched_voxels
from ._topology import image_topology, mesh_topology

__all__ = ["VolumeReport", "volume_report"]


@dataclass(frozen=True, eq=False)
class VolumeReport:
    """What a volume mesh keeps of its image (see the module docstring)."""

    n_points: int
    n_tetrahedra: int
    n_voxels: int
    voxels_in_other_label: int
    voxels_unlocated: int
    interfaces: dict  # "a|b" -> dict of the four distances
    hausdorff_surface: float
    hausdorff_centres: float
    topology: dict  # label -> ((image components, χ), (mesh components, χ))
    topology_ok: bool
    conformity: dict
    min_dihedral: float
    p5_dihedral: float
    max_radius_edge: float
    p99_radius_edge: float
    volumes: dict  # label -> (mesh volume, voxel volume)
    step: float
    checks: dict = field(default_factory=dict)
    adjacency_missing: list = field(default_factory=list)  # "a|b" touching in the image only
    adjacency_extra: list = field(default_factory=list)  # "a|b" touching in the mesh only
    junctions: dict = field(default_factory=dict)  # image_to_mesh, mesh_to_image (voxels)

    @property
    def ok(self) -> bool:
        return all(self.checks.values())

    def to_dict(self) -> dict:
        """Plain Python values (JSON-ready: label keys as strings, infinity as None)."""
        d = asdict(self)
        d["ok"] = self.ok
        return _plain(d)

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)

    def summary(self) -> str:
        lines = [
            f"volume mesh: {self.n_points} points, {self.n_tetrahedra} tetrahedra "
            f"({self.n_tetrahedra / max(self.n_voxels, 1):.3f} per voxel)",
            f"voxel centres in another label: {self.voxels_in_other_label}, "
            f"in none: {self.voxels_unlocated}",
            f"Hausdorff (max over interfaces, ±{self.step / np.sqrt(2):.2f}): to the exact "
            f"surface {self.hausdorff_surface:.3f} voxel, to the boundary centres "
            f"{self.hausdorff_centres:.3f} voxel",
            f"topology (components, χ) image = mesh for every label: {self.topology_ok}",
            f"adjacency: {len(self.adjacency_missing)} pairs of labels lost, "
            f"{len(self.adjacency_extra)} made; junction curves (Hausdorff): "
            + (
                f"image to mesh {self.junctions['image_to_mesh']:.3f}, mesh to image "
                f"{self.junctions['mesh_to_image']:.3f} voxel"
                if self.junctions
                else "none"
            ),
            f"conformity: {self.conformity}",
            f"dihedral angles: min {self.min_dihedral:.1f}°, p5 {self.p5_dihedral:.1f}°; "
            f"radius-edge: max {self.max_radius_edge:.2f}, p99 {self.p99_radius_edge:.2f}",
        ]
        worst = (
            max(
                self.volumes.items(),
                key=lambda kv: abs(kv[1][0] - kv[1][1]) / max(kv[1][1], 1e-300),
            )
            if self.volumes
            else None
        )
        if worst:
            lab, (mv, vv) = worst
            lines.append(
                f"volume per label vs voxels: worst {lab}: {mv:.1f} vs {vv:.1f} "
                f"({100 * (mv - vv) / max(vv, 1e-300):+.2f} %)"
            )
        lines.append(
            "checks: " + ", ".join(f"{k} {'ok' if v else 'FAILED'}" for k, v in self.checks.items())
        )
        return "\n".join(lines)


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def _dihedral_and_ratio(p):
    """(K,) smallest dihedral angle (degrees) and (K,) radius-edge ratio of tetrahedra p (K,4,3).

    The normal of the face opposite each vertex is turned away from that vertex (whatever the
    tetrahedron's orientation), so the dihedral angle at the edge shared by the faces opposite
    vertices i and j is 180° minus the angle between their normals.
    """
    a, b, c, d = p[:, 0], p[:, 1], p[:, 2], p[:, 3]
    verts = (a, b, c, d)
    faces = [(b, c, d), (a, c, d), (a, b, d), (a, b, c)]
    n = []
    for i, f in enumerate(faces):
        x = np.cross(f[1] - f[0], f[2] - f[0])
        away = np.einsum("ij,ij->i", x, verts[i] - f[0]) > 0
        x[away] = -x[away]
        n.append(x / np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1e-300))
    ang = []
    for i in range(4):
        for j in range(i + 1, 4):
            ang.append(180 - np.degrees(np.arccos(np.clip((n[i] * n[j]).sum(1), -1, 1))))
    dmin = np.min(ang, axis=0)
    # circumradius / shortest edge
    ba, ca, da = b - a, c - a, d - a
    det = 2 * np.einsum("ij,ij->i", ba, np.cross(ca, da))
    num = (
        np.einsum("ij,ij->i", ba, ba)[:, None] * np.cross(ca, da)
        + np.einsum("ij,ij->i", ca, ca)[:, None] * np.cross(da, ba)
        + np.einsum("ij,ij->i", da, da)[:, None] * np.cross(ba, ca)
    )
    R = np.linalg.norm(num, axis=1) / np.maximum(np.abs(det), 1e-300)
    e = np.stack([np.linalg.norm(x, axis=1) for x in (ba, ca, da, c - b, d - b, d - c)], 1)
    return dmin, R / e.min(1)


def _max_distance(qpts, P, tri, cap=4.0, g=2.0) -> float:
    """The largest distance from a point of `qpts` to the nearest triangle `tri` of `P` (0 for
    no point, inf for no triangle or a point with none within `cap`), found through a grid of
    the triangles (cells of `g`) without each point's exact distance: the search of a point
    stops once it cannot raise the maximum."""
    from ._report_kernels import grid_of_triangles, max_dist_to_triangles

    if len(qpts) == 0:
        return 0.0
    if len(tri) == 0:
        return float("inf")
    off = P.min(axis=0) - g
    dims = ((P.max(axis=0) - off) // g + 2).astype(np.int64)
    start, items = grid_of_triangles(P, tri, g, off, dims)

    def part(q):
        return float(max_dist_to_triangles(q, P, tri, start, items, g, off, dims, cap))

    if len(qpts) < _SPLIT:
        return part(qpts)
    # the kernel releases the GIL: the halves of a large set run on two cores
    from .._kernels import ContextPool

    half = len(qpts) // 2
    with ContextPool(max_workers=2) as pool:
        return max(pool.map(part, (qpts[:half], qpts[half:])))


#: Points from which `_max_distance` searches in two threads.
_SPLIT = 50_000


def _interfaces(mesh, fine: FineSurface, frank, values, inner, step: float):
    """Per pair of ranks a < b with faces in the mesh or the exact surface: the four Hausdorff
    distances between the mesh's faces, the exact surface and the boundary voxel centres
    ({"a|b": {...}}, or {"missing": ...} when one side has none), and the worst to the
    surface and to the centres."""
    from scipy.spatial import cKDTree

    from ._report_kernels import sample_triangles

    frank = np.asarray(frank, np.int64)  # pair keys a R + b in int64 (ranks may be int32)
    back, front = np.asarray(fine.back, np.int64), np.asarray(fine.front, np.int64)
    mlo, mhi = np.minimum(frank[:, 0], frank[:, 1]), np.maximum(frank[:, 0], frank[:, 1])
    flo, fhi = np.minimum(back, front), np.maximum(back, front)
    fP = fine.coords
    mP = mesh.points
    R = max(len(values), 1) + 1
    # every element grouped by its pair once (sorted by the pair's key), not masked per pair
    mesh_of = _Groups(mlo * R + mhi, mlo >= 0)
    fine_of = _Groups(flo * R + fhi, flo >= 0)
    centres_of = _pair_centres(inner, fine, flo, fhi, R)
    keys = unique_values(np.concatenate([mesh_of.keys, fine_of.keys]))
    interfaces = {}
    worst_s = 0.0
    worst_c = 0.0
    for key in keys.tolist():
        a, b = divmod(int(key), R)
        ms = mesh.faces[mesh_of.get(key)]
        fs = fine.triangles[fine_of.get(key)]
        name = f"{values[a]}|{values[b]}"
        if len(ms) == 0 or len(fs) == 0:
            interfaces[name] = {"missing": "mesh" if len(ms) == 0 else "image"}
            worst_s = np.inf
            continue
        qm, _ = sample_triangles(mP, ms, step)
        qf, _ = sample_triangles(fP, fs, step)
        d_mf = _max_distance(qm, fP, fs, g=1.0)  # small triangles: small cells
        d_fm = _max_distance(qf, mP, ms)
        # boundary centres of both labels along this interface: the voxels of a and b with a
        # face between them, and those holding a piece of the exact interface (bridges)
        cen = centres_of(key)
        d_cm = _max_distance(cen, mP, ms)
        d_mc = float(cKDTree(cen).query(qm, workers=2)[0].max()) if len(cen) else 0.0
        interfaces[name] = {
            "mesh_to_surface": d_mf,
            "surface_to_mesh": d_fm,
            "mesh_to_centres": d_mc,
            "centres_to_mesh": d_cm,
        }
        worst_s = max(worst_s, d_mf, d_fm)
        worst_c = max(worst_c, d_mc, d_cm)
    return interfaces, worst_s, worst_c


class _Groups:
    """The indices of the elements with each key (those with `use` only), by one sort."""

    def __init__(self, key, use):
        idx = np.flatnonzero(use)
        order = idx[np.argsort(key[idx], kind="stable")]
        self.sorted = key[order]
        self.order = order
        self.keys = unique_values(self.sorted)

    def get(self, key) -> np.ndarray:
        lo, hi = np.searchsorted(self.sorted, [key, key + 1])
        return self.order[lo:hi]


def volume_report(
    mesh, rule: Rule, fine: FineSurface, values: np.ndarray, *, step: float = 0.25
) -> VolumeReport:
    """The report of `mesh` against the volume behind `rule` (see the module docstring).

    `values` maps ranks to label values; `fine` is the exact surface of `rule`.
    """
    from ._report_kernels import locate_centres

    values = np.asarray(values)
    n_ranks = len(values)
    # ranks of label values (`values` is in rank order, not sorted: the background first)
    sorter = np.argsort(values, kind="stable")

    def rank_of_value(x):
        x = np.asarray(x)
        if not n_ranks:
            return np.full(x.shape, -1, np.int64)
        r = sorter[np.minimum(np.searchsorted(values, x, sorter=sorter), n_ranks - 1)]
        return np.where(values[r] == x, r, -1).astype(np.int64)

    tet_rank = rank_of_value(mesh.phase)
    inner = rule.ranks[1:-1, 1:-1, 1:-1]
    # voxel centres
    loc, _ = locate_centres(
        mesh.points,
        mesh.tetrahedra,
        tet_rank.astype(np.int64),
        np.array(inner.shape, np.int64),
        1e-9,
    )
    flat = inner.ravel()
    unlocated = int(np.sum(loc == -1))
    wrong = int(np.sum((loc >= 0) & (loc != flat)) + np.sum(loc == -2))
    # interfaces: mesh faces vs exact surface and boundary centres, per pair of ranks
    fp = mesh.face_phase
    frank = rank_of_value(fp)
    frank[np.asarray(mesh.face_kind) != 0] = -1  # box sides (the outside may be label -1)
    interfaces, worst_s, worst_c = _interfaces(mesh, fine, frank, values, inner, step)
    adjacency_missing, adjacency_extra = _adjacency(frank, fine, values)
    junctions = _junctions(mesh, fine)
    # topology
    it = image_topology(rule)
    mt = mesh_topology(mesh.tetrahedra, tet_rank, n_ranks, mesh.n_points)
    topo = {
        int(values[r]): (
            (int(it["components"][r]), int(it["euler"][r])),
            (int(mt["components"][r]), int(mt["euler"][r])),
        )
        for r in range(n_ranks)
    }
    topo_ok = all(x == y for x, y in topo.values())
    # conformity
    conf = _conformity(mesh)
    # quality (physical)
    p = mesh.points[mesh.tetrahedra] * np.asarray(mesh.voxel_size)
    dmin, ratio = _dihedral_and_ratio(p)
    vols = mesh.volumes()
    vox = float(np.prod(mesh.voxel_size))
    counts = np.bincount(flat, minlength=n_ranks)
    per = np.bincount(tet_rank, weights=vols, minlength=n_ranks)
    volumes = {int(values[r]): (float(per[r]), float(counts[r] * vox)) for r in range(n_ranks)}
    checks = {
        "voxel centres": wrong == 0 and unlocated == 0,
        "hausdorff": worst_s <= 1.0 + 1e-9 and worst_c <= 1.0 + 1e-9,
        "topology": topo_ok,
        "adjacency": not adjacency_missing and not adjacency_extra,
        "junction curves": not junctions or max(junctions.values()) <= 1.0 + 1e-9,
        "conformity": all(conf.values()),
    }
    return VolumeReport(
        n_points=mesh.n_points,
        n_tetrahedra=mesh.n_tetrahedra,
        n_voxels=int(inner.size),
        voxels_in_other_label=wrong,
        voxels_unlocated=unlocated,
        interfaces=interfaces,
        hausdorff_surface=worst_s,
        hausdorff_centres=worst_c,
        topology=topo,
        topology_ok=topo_ok,
        conformity=conf,
        min_dihedral=float(dmin.min()) if len(dmin) else 0.0,
        p5_dihedral=float(np.percentile(dmin, 5)) if len(dmin) else 0.0,
        max_radius_edge=float(ratio.max()) if len(ratio) else 0.0,
        p99_radius_edge=float(np.percentile(ratio, 99)) if len(ratio) else 0.0,
        volumes=volumes,
        step=step,
        checks=checks,
        adjacency_missing=adjacency_missing,
        adjacency_extra=adjacency_extra,
        junctions=junctions,
    )


def _pair_centres(inner, fine, flo, fhi, R):
    """A function of a pair's key (a R + b, a < b): the centres of the voxels of a and b that
    share a face with a voxel of the other, or hold a piece of the exact interface between them
    (sorted by flat index, no repeats)."""
    lab = inner.ravel()
    keys, ids = [], []
    behind, front = touched_voxels(fine, inner)
    pair = flo * R + fhi
    for flat in (behind, front):
        ok = (flat >= 0) & (flo >= 0)
        f = flat[ok]
        k = pair[ok]
        mine = (lab[f] == flo[ok]) | (lab[f] == fhi[ok])
        keys.append(k[mine])
        ids.append(f[mine])
    index = np.arange(inner.size).reshape(inner.shape)
    for ax in range(3):
        s0 = [slice(None)] * 3
        s1 = [slice(None)] * 3
        s0[ax] = slice(0, -1)
        s1[ax] = slice(1, None)
        A, B = inner[tuple(s0)], inner[tuple(s1)]
        hit = A != B
        a, b = A[hit].astype(np.int64), B[hit].astype(np.int64)
        k = np.minimum(a, b) * R + np.maximum(a, b)
        keys += [k, k]
        ids += [index[tuple(s0)][hit], index[tuple(s1)][hit]]
    n = max(inner.size, 1)
    both = unique_values(np.concatenate(keys) * n + np.concatenate(ids))  # by pair, then voxel
    starts = both // n

    def centres(key) -> np.ndarray:
        lo, hi = np.searchsorted(starts, [key, key + 1])
        return np.stack(np.unravel_index(both[lo:hi] % n, inner.shape), axis=1).astype(float)

    return centres


def _adjacency(frank, fine: FineSurface, values):
    """The pairs of labels ("a|b", by value) with an exact interface but no mesh face between
    them, and the other way round."""

    def pairs(a, b):
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        keep = lo >= 0
        return {(int(x), int(y)) for x, y in unique_rows(np.stack([lo[keep], hi[keep]], 1))}

    image = pairs(fine.back, fine.front)
    mesh = pairs(frank[:, 0], frank[:, 1])

    def names(ps):
        return [f"{values[a]}|{values[b]}" for a, b in sorted(ps)]

    return names(image - mesh), names(mesh - image)


#: Spacing of the samples of the junction curves (voxels): each distance is within half of it.
JUNCTION_STEP = 0.1


def _junctions(mesh, fine: FineSurface) -> dict:
    """Hausdorff distances both ways between the mesh's junction curves and the exact
    surface's (`junction_edges` of each), {} when neither has one; inf when only
    one has."""
    from scipy.spatial import cKDTree

    from .._mesh import junction_edges

    side = np.asarray(fine.side, np.int8)
    phase = np.stack([fine.back, fine.front], 1)
    ie = junction_edges(fine.triangles, side >= 0, phase, len(fine.points))
    me = mesh.junction_edges()
    if not len(ie) and not len(me):
        return {}
    if not len(ie) or not len(me):
        return {"image_to_mesh": float("inf"), "mesh_to_image": float("inf")}
    qi = _edge_samples(fine.coords, ie, JUNCTION_STEP)
    qm = _edge_samples(np.asarray(mesh.points, np.float64), me, JUNCTION_STEP)
    return {
        "image_to_mesh": float(cKDTree(qm).query(qi, workers=2)[0].max()),
        "mesh_to_image": float(cKDTree(qi).query(qm, workers=2)[0].max()),
    }


def _edge_samples(P, E, step: float) -> np.ndarray:
    """Points along each edge (its ends included) no farther than `step` apart."""
    a, b = P[E[:, 0]], P[E[:, 1]]
    n = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / step).astype(np.int64), 1)
    rep = np.repeat(np.arange(len(E)), n + 1)
    t = (np.arange(len(rep)) - np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)) / n[rep]
    return a[rep] + t[:, None] * (b - a)[rep]


def _conformity(mesh) -> dict:
    tets = mesh.tetrahedra
    faces = np.concatenate(
        [tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]], tets[:, [0, 1, 2]]]
    )
    key, skey = triangle_keys(faces, np.asarray(mesh.faces, np.int64)[mesh.face_kind == 1])
    uk, cnt = np.unique(key, return_counts=True)
    boundary = uk[cnt == 1]
    skey = unique_values(skey)
    vols = mesh.volumes()
    box = float(np.prod(np.asarray(mesh.shape) * np.asarray(mesh.voxel_size)))
    return {
        "faces shared by at most two": bool(cnt.max() <= 2) if len(cnt) else True,
        "boundary is the box sides": bool(np.array_equal(boundary, skey)),
        "no inverted tetrahedron": bool(np.all(vols > 0)),
        "volumes sum to the box": bool(abs(vols.sum() - box) <= 1e-9 * box),
    }
