"""Periodic meshing and homogenisation of a micrograph-like 1024² mask: times, counts, checks.

Prints, for a periodic Gaussian-field two-phase mask (the usual stand-in for a micrograph of a
particulate material, 40 % particles):

* the time of each stage of ``mesh_image(mask, periodic=True)``, its report, and of
  ``homogenize`` with P1 and P2 (conductivities 1 and 10);
* the triangle count against the plain (non-periodic) mesh of the same mask;
* the periodicity (partners equal to 1e-12 of the side, side edges matched) and the torus
  topology from the report;
* the convergence of the effective conductivity: P2 on the mesh and on its uniform
  refinements (each triangle split in four; the geometry is the mesh's), and the relative
  difference of each to the finest.

Run: ``python benchmarks/bench_periodic.py [size]`` (default 1024).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import numpy as np
from scipy import ndimage as ndi

import morphomesh
from morphomesh import periodic_pairs_of


def micrograph_like(n: int, seed: int = 2) -> np.ndarray:
    g = ndi.gaussian_filter(np.random.default_rng(seed).random((n, n)), n / 60, mode="wrap")
    return g > np.quantile(g, 0.6)


def refined(mesh):
    """Each triangle split in four at its edge midpoints (phases kept, periodic pairs redone)."""
    from morphomesh._metrics import edge_table

    tri = mesh.triangles
    edges, _, _ = edge_table(tri, mesh.n_points)
    n = mesh.n_points
    mid = 0.5 * (mesh.points[edges[:, 0]] + mesh.points[edges[:, 1]])
    key = edges[:, 0] * n + edges[:, 1]
    order = np.argsort(key)

    def m(a, b):
        k = np.minimum(a, b) * n + np.maximum(a, b)
        return n + order[np.searchsorted(key[order], k)]

    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, bc, ca = m(a, b), m(b, c), m(c, a)
    new = np.concatenate(
        [np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]]
    )
    out = replace(
        mesh,
        points=np.concatenate([mesh.points, mid]),
        triangles=new,
        phase=np.tile(mesh.phase, 4),
        periodic_pairs=None,
    )
    return replace(out, periodic_pairs=periodic_pairs_of(out, tol=0.0))


def main(n: int = 1024) -> None:
    mask = micrograph_like(n)
    k = {0: 1.0, 1: 10.0}
    print(f"periodic Gaussian-field mask {n}x{n}, {mask.mean():.0%} particles, k = {k}")

    t0 = time.perf_counter()
    res = morphomesh.mesh_image(mask, periodic=True, seed=0)
    t_all = time.perf_counter() - t0
    mesh = res.mesh
    for stage, t in res.timings.items():
        print(f"  {stage:<18} {t:7.2f} s")
    plain = morphomesh.mesh_image(mask, seed=0, report=False)
    rep = res.report
    print(
        f"triangles: periodic {mesh.n_triangles}, plain {plain.mesh.n_triangles} "
        f"(ratio {mesh.n_triangles / plain.mesh.n_triangles:.3f}); "
        f"{len(mesh.periodic_pairs)} side pairs, {mesh.info['periodic_side_rounds']} extra "
        "triangulation rounds"
    )
    print(
        f"report ok {rep.ok}; sides match {rep.periodic['match']} (largest partner offset "
        f"{rep.periodic['max_offset']:.1e} px, unmatched side edges "
        f"{rep.periodic['unmatched_side_edges']}); torus topology kept "
        f"{rep.topology['match']}: image {rep.topology['image']}, mesh {rep.topology['mesh']}"
    )
    print(
        f"Hausdorff interpixel {rep.hausdorff_interpixel:.3f} px, contour "
        f"{rep.hausdorff_contour:.3f} px, pixels in the other label {rep.pixels_in_other_label}"
    )

    times = {}
    tensors = {}
    for el in ("P1", "P2"):
        t0 = time.perf_counter()
        tensors[el] = morphomesh.homogenize(mesh, conductivity=k, element=el).tensor
        times[el] = time.perf_counter() - t0
        print(f"homogenize {el}: {times[el]:.2f} s, K = {np.array2string(tensors[el], precision=5)}")
    t_mesh_nr = sum(v for s, v in res.timings.items() if s not in ("report", "total"))
    print(
        f"mesh (no report) + homogenize P2: {t_mesh_nr + times['P2']:.2f} s "
        f"(with the report {t_all + times['P2']:.2f} s)"
    )

    # convergence on the mesh's geometry: P2 on uniform refinements
    print("convergence of P2 (uniform refinement of the same mesh):")
    meshes = [mesh]
    for _ in range(2):
        meshes.append(refined(meshes[-1]))
    vals = []
    for level, m_ in enumerate(meshes):
        t0 = time.perf_counter()
        K = morphomesh.homogenize(m_, conductivity=k, element="P2").tensor
        vals.append(K)
        print(
            f"  level {level}: {m_.n_triangles:>8} triangles, K_00 {K[0, 0]:.6f} K_11 "
            f"{K[1, 1]:.6f} K_01 {K[0, 1]:+.6f} ({time.perf_counter() - t0:.1f} s)"
        )
    ref = vals[-1]
    for level, K in enumerate(vals[:-1]):
        rel = np.abs(K - ref).max() / np.abs(ref).max()
        print(f"  level {level} vs finest: {rel:.3%} (largest entry difference / largest entry)")
    rel1 = np.abs(tensors["P1"] - ref).max() / np.abs(ref).max()
    print(f"  P1 on level 0 vs finest P2: {rel1:.3%}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1024)
