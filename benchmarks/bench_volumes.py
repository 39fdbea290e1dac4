"""Benchmark: volumes (3D label arrays) to tetrahedral meshes, with their fidelity report.

    python benchmarks/bench_volumes.py                 # the synthetic shapes, blobs, mri, nuclei
    python benchmarks/bench_volumes.py --only torus,blobs --size 48
    python benchmarks/bench_volumes.py --compare       # also TetGen on the voxel boundary
    python benchmarks/bench_volumes.py --cgal          # also CGAL Mesh_3 (python3-pygalmesh)

Every volume is generated (``benchmarks/_volumes.py``; nothing downloaded). For each, one
``mesh_labels(volume, seed=0)`` after a warm-up that loads the compiled kernels, and prints:
voxels, tetrahedra per voxel, the time of each stage and the peak of Python's heap
(tracemalloc, the numpy arrays included), the report's verdict (voxel centres, Hausdorff,
topology, conformity), the worst Hausdorff distance, dihedral angles (min, 5th percentile),
the radius-edge ratio (99th percentile) and the worst relative volume of a label against its
voxel count; for the synthetic shapes, the known topology of each label against the mesh's.

``--compare`` adds the baseline a user without morphomesh would build: the voxel boundary
itself (two triangles per voxel face between two labels and on the box sides, every voxel
corner a vertex) meshed by TetGen with the same quality switches, each region from a voxel
centre inside it: its tetrahedra per voxel and time.

``--cgal`` adds CGAL Mesh_3 through pygalmesh (Debian's python3-pygalmesh, run by
/usr/bin/python3) at the settings users pick (facet distance 0.75 voxel, cell size 4): its
tetrahedra, its time, and its fidelity measured as ours is (voxel centres located in its
tetrahedra; CGAL meshes the labels other than 0).

Goals (from the issue): tetrahedra per voxel well under 1 (the voxel boundary gives about 5),
the report ok on every volume, minimum dihedral angle >= 5 deg and its 5th percentile >= 20 deg
(surface triangles of 27 deg and more, then gmsh's optimisation: the 5th percentile is
20.4-26.1 deg on every volume at 32³, the minimum 5.4-14 deg on nine and 1.2-2 deg on the
saddles and the blobs).
Timings on a shared 2-core machine vary by 15-40 % between identical runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import tracemalloc

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

import _volumes as V  # noqa: E402


def _volumes(size: int, only: set | None):
    out = dict(V.SYNTHETIC)
    out["blobs"] = lambda: V.blobs(size)
    out["mri"] = lambda: V.mri((size, size, size))
    out["nuclei"] = lambda: V.nuclei((size, size, size), n=max(4, size // 6))
    out["grains"] = lambda: V.grains((size, size, size), n=max(4, size // 4))
    return {k: f for k, f in out.items() if only is None or k in only}


def _closed_topology(mesh, label):
    """(components, χ) of the closed tetrahedra of `label` (as tests/test_volume.py)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t = mesh.tetrahedra[mesh.phase == label]
    used = np.unique(t)
    n = mesh.n_points
    g = coo_matrix((np.ones(3 * len(t)), (np.repeat(t[:, 0], 3), t[:, 1:].ravel())), (n, n))
    _, comp = connected_components(g, directed=False)
    e = np.unique(np.sort(np.concatenate([t[:, [i, j]] for i, j in
                                          ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))]), 1),
                  axis=0)  # fmt: skip
    f = np.unique(np.sort(np.concatenate([t[:, list(q)] for q in
                                          ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))]), 1),
                  axis=0)  # fmt: skip
    return len(np.unique(comp[used])), len(used) - len(e) + len(f) - len(t)


def _voxel_boundary_baseline(vol: np.ndarray):
    """TetGen on the voxel boundary: (tetrahedra, seconds)."""
    import tetgen

    t0 = time.perf_counter()
    P, R, C = vol.shape
    idx = np.arange((P + 1) * (R + 1) * (C + 1)).reshape(P + 1, R + 1, C + 1)
    pad = np.pad(vol, 1, constant_values=-(2**40))
    quads = []
    for axis in range(3):
        a = np.take(pad, range(0, pad.shape[axis] - 1), axis)
        b = np.take(pad, range(1, pad.shape[axis]), axis)
        sl = [slice(None)] * 3
        for k in range(3):
            if k != axis:
                sl[k] = slice(1, -1)
        face = a[tuple(sl)] != b[tuple(sl)]
        i, j, k = np.nonzero(face)
        corner = [i, j, k]
        o = [d for d in range(3) if d != axis]
        q = []
        for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
            c = [x.copy() for x in corner]
            c[o[0]] += du
            c[o[1]] += dv
            q.append(idx[c[0], c[1], c[2]])
        quads.append(np.stack(q, 1))
    quads = np.concatenate(quads)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    used, inv = np.unique(tris, return_inverse=True)
    pts = np.stack(np.unravel_index(used, idx.shape), 1).astype(float) - 0.5
    tg = tetgen.TetGen(pts, inv.reshape(-1, 3).astype(np.int32))
    _, tets, _, _ = tg.tetrahedralize(
        plc=True, quality=True, nobisect=True, minratio=2.0, mindihedral=10.0,
        opt_max_flip_level=9, opt_scheme=7, quiet=True,
    )  # fmt: skip
    return len(tets), time.perf_counter() - t0


_CGAL_SCRIPT = """
import os, sys, time
import numpy as np
import pygalmesh
vol = np.load(sys.argv[1])
out = os.dup(1)
os.dup2(os.open(os.devnull, os.O_WRONLY), 1)  # CGAL prints its progress on C stdout
t = time.perf_counter()
m = pygalmesh.generate_from_array(
    np.ascontiguousarray(vol.astype(np.uint16)), (1.0, 1.0, 1.0),
    max_facet_distance=float(sys.argv[3]), max_cell_circumradius=float(sys.argv[4]),
    verbose=False, seed=0,
)
secs = time.perf_counter() - t
os.dup2(out, 1)
k = [i for i, c in enumerate(m.cells) if c.type == "tetra"][0]
np.savez(sys.argv[2], points=m.points, tets=m.cells[k].data,
         labels=np.asarray(m.cell_data["medit:ref"][k]), secs=secs)
"""


def _cgal_baseline(vol: np.ndarray, distance: float = 0.75, size: float = 4.0):
    """CGAL Mesh_3 (pygalmesh, for /usr/bin/python3) on the same labels, at the settings users
    pick (facet distance 0.75 voxel, cell size 4): (tetrahedra, seconds, voxel centres in
    another label or in none, worst label volume off, min dihedral), or None without it.
    CGAL meshes the labels other than 0; a background voxel centre in a tetrahedron counts as
    wrong, as does a label's centre outside every tetrahedron of its label."""
    import subprocess
    import tempfile

    from morphomesh._volume._report import _dihedral_and_ratio
    from morphomesh._volume._report_kernels import locate_centres

    with tempfile.TemporaryDirectory() as d:
        np.save(f"{d}/v.npy", vol)
        run = subprocess.run(
            ["/usr/bin/python3", "-c", _CGAL_SCRIPT, f"{d}/v.npy", f"{d}/m.npz",
             str(distance), str(size)],
            capture_output=True, text=True,
        )  # fmt: skip
        if run.returncode != 0:
            return None
        z = np.load(f"{d}/m.npz")
        pts, tets, lab, secs = (
            z["points"],
            z["tets"].astype(np.int64),
            z["labels"],
            float(z["secs"]),
        )
    loc, _ = locate_centres(pts, tets, lab.astype(np.int64), np.array(vol.shape, np.int64), 1e-9)
    v = vol.ravel()
    wrong = int(np.sum(np.where(v == 0, loc > 0, loc != v)))
    p = pts[tets]
    vols = np.abs(np.einsum("ij,ij->i", p[:, 1] - p[:, 0],
                            np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))) / 6  # fmt: skip
    per = np.bincount(lab.astype(np.int64), weights=vols, minlength=int(vol.max()) + 1)
    counts = np.bincount(v, minlength=len(per))
    off = max(abs(per[k] - counts[k]) / counts[k] for k in range(1, len(per)) if counts[k])
    dmin = float(_dihedral_and_ratio(p)[0].min()) if len(p) else float("nan")
    return len(tets), secs, wrong, off, dmin


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=40, help="edge of blobs, mri, nuclei, grains")
    ap.add_argument("--only", default=None, help="comma-separated names")
    ap.add_argument("--compare", action="store_true", help="TetGen on the voxel boundary too")
    ap.add_argument(
        "--cgal", action="store_true", help="CGAL Mesh_3 too (apt-get install python3-pygalmesh)"
    )
    args = ap.parse_args(argv)
    import morphomesh

    only = set(args.only.split(",")) if args.only else None
    warm = np.zeros((6, 7, 8), np.int64)
    warm[2:4, 2:5, 3:6] = 1
    morphomesh.mesh_labels(warm, seed=0)  # load the compiled kernels
    failed = 0
    for name, make in _volumes(args.size, only).items():
        vol = make()
        tracemalloc.start()
        t0 = time.perf_counter()
        r = morphomesh.mesh_labels(vol, seed=0)
        wall = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        m, rep = r.mesh, r.report
        worst = max((abs(a - b) / b, lab) for lab, (a, b) in rep.volumes.items() if b > 0)
        stages = ", ".join(f"{k} {v:.2f}" for k, v in r.timings.items() if k != "total")
        print(f"== {name} {'x'.join(map(str, vol.shape))} ({vol.size} voxels, "
              f"{len(np.unique(vol))} labels)")  # fmt: skip
        print(f"   {m.n_tetrahedra} tetrahedra ({m.n_tetrahedra / vol.size:.3f} per voxel), "
              f"{m.n_points} points; {wall:.2f} s ({stages}); "
              f"heap peak {peak / 2**20:.0f} MiB")  # fmt: skip
        print(f"   report {'ok' if rep.ok else 'FAILED ' + str(rep.checks)}: wrong voxel "
              f"centres {rep.voxels_in_other_label + rep.voxels_unlocated}, Hausdorff "
              f"{rep.hausdorff_surface:.3f} (surface) "
              f"{rep.hausdorff_centres:.3f} (centres)")  # fmt: skip
        print(f"   dihedral min {rep.min_dihedral:.1f} p5 {rep.p5_dihedral:.1f} deg; "
              f"radius-edge p99 {rep.p99_radius_edge:.2f}; worst label volume "
              f"{worst[1]}: {100 * worst[0]:.1f} % off")  # fmt: skip
        failed += not rep.ok
        if name in V.EXPECTED:
            got = {lab: _closed_topology(m, lab) for lab in V.EXPECTED[name]}
            same = got == V.EXPECTED[name]
            failed += not same
            print(
                f"   known topology {V.EXPECTED[name]}, mesh {got}: {'ok' if same else 'DIFFERS'}"
            )
        if args.compare:
            n, secs = _voxel_boundary_baseline(vol)
            print(f"   baseline (TetGen on the voxel boundary): {n} tetrahedra "
                  f"({n / vol.size:.3f} per voxel), {secs:.2f} s; ours/baseline "
                  f"{m.n_tetrahedra / n:.3f}")  # fmt: skip
        if args.cgal:
            got = _cgal_baseline(vol)
            if got is None:
                print("   CGAL: not available (apt-get install python3-pygalmesh)")
            else:
                n, secs, wrong, off, dmin = got
                mesh_only = wall - r.timings.get("report", 0.0)
                print(f"   CGAL Mesh_3 (facet distance 0.75, cell size 4): {n} tetrahedra "
                      f"({n / vol.size:.3f} per voxel), {secs:.2f} s (ours without the "
                      f"report / CGAL {mesh_only / secs:.1f}); voxel centres in another label "
                      f"or none {wrong}, worst label volume {100 * off:.1f} % off, "
                      f"min dihedral {dmin:.1f}")  # fmt: skip
    print(f"{failed} volume(s) failed a check")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
