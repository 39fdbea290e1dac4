"""Exact phase areas (issue 22 §3): each label's mesh area against its pixel count, with
``exact_areas`` off and on, on thin networks and small labels, with the cost.

    python benchmarks/bench_areas.py

Prints per image: the labels, the worst |mesh area − n| and how many labels exceed the goal
0.001·n + 0.5 px², the triangles and the PSLG stage's time (best of 3), off and on.
"""

from __future__ import annotations

import numpy as np
from skimage import data, filters, morphology, segmentation

import morphomesh as mm
from morphomesh import samples


def images():
    g = samples.grain_map((512, 512), n_grains=200, seed=0)
    yield "grain-boundary network 512²", segmentation.find_boundaries(g, mode="inner")
    yield "grain map 512² (200 grains)", g
    yield "touching nuclei 256²", samples.nuclei()
    grid = np.zeros((240, 320), np.int64)
    grid[::10] = 1
    grid[:, ::10] = 1
    yield "1-px grid 240×320", grid
    coins = data.coins()
    yield "skeleton of coins", morphology.skeletonize(coins > filters.threshold_otsu(coins))
    yield "horse (binary)", ~data.horse()
    yield "three phases 690×1024", samples.three_phase((690, 1024))


def row(img, on):
    best = np.inf
    for _ in range(3):
        r = mm.mesh_labels(img.astype(np.int64), seed=0, report=False, exact_areas=on)
        best = min(best, r.timings["pslg"])
    rep = mm.fidelity_report(r.mesh, img.astype(np.int64))
    err = [abs(a["mesh"] - a["pixels"]) for a in rep.area.values()]
    return rep, max(err), len(rep.areas_off), best


def main():
    mm.load_kernels()
    print(f"{'image':30s} {'labels':>6s} | {'worst px² off':>13s} {'over goal':>9s} "
          f"{'triangles':>9s} {'pslg s':>7s} | {'worst px² on':>12s} {'over goal':>9s} "
          f"{'triangles':>9s} {'pslg s':>7s}  report ok")  # fmt: skip
    for name, img in images():
        r0, e0, n0, t0 = row(img, False)
        r1, e1, n1, t1 = row(img, True)
        off = f"{e0:13.3f} {n0:9d} {r0.n_triangles:9d} {t0:7.3f}"
        on = f"{e1:12.3f} {n1:9d} {r1.n_triangles:9d} {t1:7.3f}"
        print(f"{name:30s} {r0.n_labels:6d} | {off} | {on}  {r1.ok}", flush=True)
    print("goal: every label within 0.001·n + 0.5 px² of its n pixels ('over goal' 0 with it on)")


if __name__ == "__main__":
    main()
