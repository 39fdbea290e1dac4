"""Benchmark: `mesh_labels` on label images against a pixel-boundary + Triangle baseline.

    python benchmarks/bench_labels.py
    python benchmarks/bench_labels.py --repeat 1 --no-binary

Two label images, generated deterministically:

* a 690 x 1024 three-phase image: three-class multi-Otsu of a smoothed synthetic grey image
  (Gaussian-filtered noise plus bright and dark blobs);
* a 2048 x 2048 grain map: the Voronoi tessellation of 1000 random seeds, no background.

Ours is ``mesh_labels(labels, report=False)``, best of `--repeat` runs after one warm-up call
that loads the compiled kernels; its per-stage times are ``result.timings``. The baseline is
the pixel boundary itself: every crack edge between two different labels, collinear runs merged
into one segment (split where another crack meets them), plus the image border split where the
cracks end on it, meshed by one ``triangle.triangulate(..., 'pq30AQ')`` with a region seed in
every 4-connected component (so each triangle knows its label, like ours). The baseline's time
includes building its segments (vectorised numpy) and is the best of `--repeat` runs too.

Then ``mesh_labels(labels, report=True)`` is timed once (its total and its report stage) and
the report's verdict and worst Hausdorff distances printed. Last, for comparison, the binary
benchmark: `mesh_image` (report=False) against the marching-squares baseline of
``bench_pipeline.py`` on ``synthetic_micrograph((2048, 2048), seed=0)`` (300 particles of
radius 9 px, small for that size) and on bench_pipeline's own 2048² mask (radius 36 px).

Goals: triangles ours/baseline <= 0.25, smallest-angle p5 >= 28 deg, time ours/baseline <= 1.5.
Timings on a shared 2-core machine vary by 15-40 % between identical runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
from scipy import ndimage as ndi

# ---------------------------------------------------------------------------------------------
# the images
# ---------------------------------------------------------------------------------------------


def three_phase(shape=(690, 1024), seed: int = 0) -> np.ndarray:
    """Three-class multi-Otsu of a smooth synthetic grey image (labels 0, 1, 2)."""
    from skimage.filters import threshold_multiotsu

    rng = np.random.default_rng(seed)
    H, W = shape
    grey = ndi.gaussian_filter(rng.standard_normal(shape), 12.0)
    grey /= grey.std()
    r, c = np.mgrid[0:H, 0:W]
    for sign, n in ((1.0, 60), (-1.0, 40)):  # bright and dark blobs
        cy, cx = rng.uniform(0, H, n), rng.uniform(0, W, n)
        rad = rng.uniform(8, 30, n)
        for y, x, s in zip(cy, cx, rad, strict=True):
            y0, y1 = int(max(y - 3 * s, 0)), int(min(y + 3 * s + 1, H))
            x0, x1 = int(max(x - 3 * s, 0)), int(min(x + 3 * s + 1, W))
            d2 = (r[y0:y1, x0:x1] - y) ** 2 + (c[y0:y1, x0:x1] - x) ** 2
            grey[y0:y1, x0:x1] += sign * 2.0 * np.exp(-d2 / (2 * s * s))
    grey = ndi.gaussian_filter(grey, 1.5)
    return np.digitize(grey, threshold_multiotsu(grey, classes=3)).astype(np.int64)


def grain_map(shape=(2048, 2048), n: int = 1000, seed: int = 0) -> np.ndarray:
    """Voronoi tessellation of `n` random seeds (labels 1..n, no background)."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    H, W = shape
    seeds = np.c_[rng.uniform(0, H, n), rng.uniform(0, W, n)]
    tree = cKDTree(seeds)
    out = np.empty(shape, np.int64)
    cols = np.arange(W, dtype=np.float64)
    step = 256
    for r0 in range(0, H, step):  # in bands, to keep memory low
        rows = np.arange(r0, min(r0 + step, H), dtype=np.float64)
        q = np.stack(np.meshgrid(rows, cols, indexing="ij"), -1).reshape(-1, 2)
        out[r0 : r0 + len(rows)] = tree.query(q, workers=-1)[1].reshape(len(rows), W) + 1
    return out


# ---------------------------------------------------------------------------------------------
# the baseline: the pixel boundary, merged into straight segments, meshed by Triangle
# ---------------------------------------------------------------------------------------------


def _runs(edge: np.ndarray, brk: np.ndarray):
    """Maximal runs of consecutive True along the rows of `edge` (n, m), split at the corners
    where `brk` (n, m + 1) is True (corner k lies between edges k - 1 and k).

    Returns (row, first, last) of each run."""
    n, m = edge.shape
    prev = np.zeros_like(edge)
    prev[:, 1:] = edge[:, :-1]
    nxt = np.zeros_like(edge)
    nxt[:, :-1] = edge[:, 1:]
    start = edge & (~prev | brk[:, :-1])
    stop = edge & (~nxt | brk[:, 1:])
    i0, j0 = np.nonzero(start)
    _, j1 = np.nonzero(stop)  # row-major order: the k-th stop ends the k-th run
    return i0, j0, j1


def baseline_segments(labels: np.ndarray):
    """Vertices (V, 2) and segments (S, 2) of the crack edges between different labels (merged
    collinear runs) and of the image border, split where the cracks meet it."""
    lab = np.asarray(labels)
    H, W = lab.shape
    h = lab[:-1, :] != lab[1:, :]  # (H-1, W): edge on row line i + 1/2, column j
    v = lab[:, :-1] != lab[:, 1:]  # (H, W-1): edge on column line j + 1/2, row i
    # a horizontal run breaks at corner (i + 1/2, k - 1/2) where a vertical crack meets it
    brk_h = np.zeros((H - 1, W + 1), bool)
    brk_h[:, 1:W] = v[:-1, :] | v[1:, :]
    brk_v = np.zeros((W - 1, H + 1), bool)
    brk_v[:, 1:H] = h[:, :-1].T | h[:, 1:].T
    i, j0, j1 = _runs(h, brk_h)
    hs = np.stack([np.c_[i + 0.5, j0 - 0.5], np.c_[i + 0.5, j1 + 0.5]], 1)
    j, i0, i1 = _runs(v.T, brk_v)
    vs = np.stack([np.c_[i0 - 0.5, j + 0.5], np.c_[i1 + 0.5, j + 0.5]], 1)
    # the border, corner to corner through every crack end on it
    top = np.r_[-0.5, np.flatnonzero(v[0]) + 0.5, W - 0.5]
    bottom = np.r_[-0.5, np.flatnonzero(v[-1]) + 0.5, W - 0.5]
    left = np.r_[-0.5, np.flatnonzero(h[:, 0]) + 0.5, H - 0.5]
    right = np.r_[-0.5, np.flatnonzero(h[:, -1]) + 0.5, H - 0.5]

    def chain(fixed, along, row_fixed):
        a, b = along[:-1], along[1:]
        f = np.full(len(a), fixed)
        if row_fixed:
            return np.stack([np.c_[f, a], np.c_[f, b]], 1)
        return np.stack([np.c_[a, f], np.c_[b, f]], 1)

    border = [
        chain(-0.5, top, True),
        chain(H - 0.5, bottom, True),
        chain(-0.5, left, False),
        chain(W - 0.5, right, False),
    ]
    seg = np.concatenate([hs, vs, *border]).reshape(-1, 2)
    # corners as integers (2r + 1, 2c + 1) to merge the shared ends exactly
    key = np.rint(2 * seg[:, 0] + 1).astype(np.int64) * (2 * W + 2) + np.rint(2 * seg[:, 1] + 1)
    uniq, inv = np.unique(key.astype(np.int64), return_inverse=True)
    verts = np.c_[(uniq // (2 * W + 2) - 1) / 2.0, (uniq % (2 * W + 2) - 1) / 2.0]
    return verts, inv.reshape(-1, 2)


def baseline_regions(labels: np.ndarray) -> np.ndarray:
    """One region seed (row, col, label, 0) at a pixel centre of every 4-connected component."""
    from skimage.measure import label as cc_label

    lab = np.asarray(labels)
    comp = cc_label(lab, background=lab.min() - 1, connectivity=1)
    _, first = np.unique(comp.ravel(), return_index=True)
    r, c = np.divmod(first, lab.shape[1])
    return np.c_[r, c, lab.ravel()[first], np.zeros(len(first))].astype(np.float64)


def baseline(labels: np.ndarray) -> dict:
    import triangle

    t0 = time.perf_counter()
    V, S = baseline_segments(labels)
    regions = baseline_regions(labels)
    t1 = time.perf_counter()
    out = triangle.triangulate({"vertices": V, "segments": S, "regions": regions}, "pq30AQ")
    t2 = time.perf_counter()
    return {
        "time": t2 - t0,
        "segments_time": t1 - t0,
        "triangle_time": t2 - t1,
        "segments": int(len(S)),
        "triangles": int(len(out["triangles"])),
        "min_angle_p5": _min_angle_p5(out["vertices"], out["triangles"]),
        "labels": np.unique(out["triangle_attributes"]).size,
    }


def _min_angle_p5(points: np.ndarray, triangles: np.ndarray) -> float:
    P = points[triangles]
    ang = np.empty((len(P), 3))
    for k in range(3):
        u = P[:, (k + 1) % 3] - P[:, k]
        w = P[:, (k + 2) % 3] - P[:, k]
        cos = (u * w).sum(1) / np.maximum(
            np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1), 1e-300
        )
        ang[:, k] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return float(np.percentile(ang.min(1), 5))


# ---------------------------------------------------------------------------------------------
# the runs
# ---------------------------------------------------------------------------------------------


def _best(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        t = time.perf_counter() - t0
        if t < best:
            best, out = t, res
    return best, out


def run_labels(name: str, labels: np.ndarray, repeat: int) -> dict:
    from morphomesh._pipeline import mesh_labels

    total, res = _best(lambda: mesh_labels(labels, seed=0, report=False), repeat)
    base = min((baseline(labels) for _ in range(repeat)), key=lambda b: b["time"])
    t0 = time.perf_counter()
    with_report = mesh_labels(labels, seed=0, report=True)
    run_time = time.perf_counter() - t0
    rep = with_report.report
    worst_i = max(rep.interfaces, key=lambda k: rep.interfaces[k]["hausdorff_interpixel"])
    worst_c = max(rep.interfaces, key=lambda k: rep.interfaces[k]["hausdorff_contour"])
    return {
        "name": name,
        "shape": labels.shape,
        "labels": int(len(np.unique(labels))),
        "stages": {k: v for k, v in res.timings.items() if k != "total"},
        "total": total,
        "triangles": res.mesh.n_triangles,
        "min_angle_p5": _min_angle_p5(res.mesh.points, res.mesh.triangles),
        "base": base,
        "run_time": run_time,
        "report_time": with_report.timings["report"],
        "ok": rep.ok,
        "failed": [k for k, v in rep.checks.items() if not v],
        "hd_contour": rep.hausdorff_contour,
        "hd_interpixel": rep.hausdorff_interpixel,
        "worst_contour": worst_c,
        "worst_interpixel": worst_i,
    }


def run_binary(name: str, mask: np.ndarray, repeat: int) -> dict:
    import morphomesh

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_pipeline import baseline as mc_baseline

    total, res = _best(lambda: morphomesh.mesh_image(mask, seed=0, report=False), repeat)
    base = min((mc_baseline(mask) for _ in range(repeat)), key=lambda b: b["time"])
    return {
        "name": name,
        "total": total,
        "triangles": res.mesh.n_triangles,
        "min_angle_p5": _min_angle_p5(res.mesh.points, res.mesh.triangles),
        "base_time": base["time"],
        "base_triangles": base["triangles"],
    }


def _cold_three_phase() -> float | None:
    """The three-phase image meshed once in a new process under the default rule (no
    `load_kernels`): the second call's time, after a first that pays the imports."""
    import subprocess

    code = (
        "import sys, time; sys.path.insert(0, sys.argv[1])\n"
        "import morphomesh; from bench_labels import three_phase\n"
        "lab = three_phase(); morphomesh.mesh_labels(lab[:64, :64], report=False)\n"
        "t = time.perf_counter(); morphomesh.mesh_labels(lab, report=False)\n"
        "print(time.perf_counter() - t)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, os.path.dirname(os.path.abspath(__file__))],
        capture_output=True, text=True,
    )  # fmt: skip
    try:
        return float(out.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per image; the best is shown")
    ap.add_argument("--no-binary", action="store_true", help="skip the binary comparison")
    args = ap.parse_args(argv)
    repeat = max(1, args.repeat)

    import morphomesh
    from morphomesh._pipeline import mesh_labels

    kern = morphomesh._kernels.kernels() is not None  # load the compiled kernels
    warm = grain_map((96, 96), n=12, seed=1)
    mesh_labels(warm, seed=0, report=True)  # warm up imports and kernels
    morphomesh.mesh_image(warm > 6, seed=0, report=True)

    images = [
        ("three-phase 690x1024", three_phase()),
        ("grains 2048x2048", grain_map()),
    ]
    rows = [run_labels(name, lab, repeat) for name, lab in images]

    kern = "numba kernels" if kern else "numpy only (numba not installed)"
    print(f"mesh_labels(report=False): per-stage times (s), best of {repeat} runs, {kern}")
    stages = list(rows[0]["stages"])
    short = {s: s.replace(" points", "") for s in stages}
    w = max(len(r["name"]) for r in rows)
    print(f"{'image':<{w}} " + " ".join(f"{short[s][:11]:>11}" for s in stages) + f" {'total':>8}")
    for r in rows:
        print(
            f"{r['name']:<{w}} "
            + " ".join(f"{r['stages'][s]:>11.3f}" for s in stages)
            + f" {r['total']:>8.3f}"
        )
    print()
    print("Against the pixel boundary (merged crack runs + border) meshed by Triangle pq30")
    print(
        f"{'image':<{w}} {'labels':>6} {'tris':>8} {'base tris':>10} {'ratio':>6} "
        f"{'p5 deg':>7} {'base p5':>7} {'time s':>7} {'base s':>7} {'ratio':>6}"
    )
    for r in rows:
        b = r["base"]
        print(
            f"{r['name']:<{w}} {r['labels']:>6} {r['triangles']:>8} {b['triangles']:>10} "
            f"{r['triangles'] / b['triangles']:>6.3f} {r['min_angle_p5']:>7.1f} "
            f"{b['min_angle_p5']:>7.1f} {r['total']:>7.2f} {b['time']:>7.2f} "
            f"{r['total'] / b['time']:>6.2f}"
        )
    print("goals: triangle ratio <= 0.25, p5 >= 28 deg, time ratio <= 1.5")
    cold = _cold_three_phase()
    if cold is not None:
        r = rows[0]
        print(
            f"cold (a new process, the default rule: numpy for an image under 2^21 px, no "
            f"preload) {cold:.2f} s against in session (load_kernels) {r['total']:.2f} s: "
            f"{cold / r['base']['time']:.2f}x and {r['total'] / r['base']['time']:.2f}x the "
            "baseline"
        )
    print(
        "baseline split: "
        + "; ".join(
            f"{r['name']}: {r['base']['segments']} segments, build {r['base']['segments_time']:.2f}"
            f" s + triangle {r['base']['triangle_time']:.2f} s"
            for r in rows
        )
    )
    print()
    print("Fidelity report: mesh_labels(report=True), one run: its total and its report stage")
    print(
        f"{'image':<{w}} {'total s':>7} {'report s':>8} {'ok':>5} {'HD(i)':>6} {'worst at':>10} "
        f"{'HD(ii)':>6} {'worst at':>10}  failed"
    )
    for r in rows:
        print(
            f"{r['name']:<{w}} {r['run_time']:>7.2f} {r['report_time']:>8.2f} {str(r['ok']):>5} "
            f"{r['hd_contour']:>6.3f} {r['worst_contour']:>10} {r['hd_interpixel']:>6.3f} "
            f"{r['worst_interpixel']:>10}  {', '.join(r['failed']) or '-'}"
        )
    print("HD(i): to the contour pixel centres (< 1); HD(ii): to the inter-pixel boundary (<= 1)")
    if not args.no_binary:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from bench_pipeline import make_mask

        micrograph = morphomesh.synthetic_micrograph((2048, 2048), seed=0)
        masks = [
            ("synthetic_micrograph(2048², seed=0)", micrograph),
            ("bench_pipeline.make_mask(2048)", make_mask(2048)),
        ]
        brows = [run_binary(name, m, repeat) for name, m in masks]
        wb = max(len(b["name"]) for b in brows)
        print()
        print("Binary, for comparison: mesh_image(report=False) against marching squares +")
        print(f"Triangle pq30 (bench_pipeline.baseline), best of {repeat} runs")
        print(
            f"{'mask':<{wb}} {'tris':>8} {'base tris':>10} {'ratio':>6} {'p5 deg':>7} "
            f"{'time s':>7} {'base s':>7} {'ratio':>6}"
        )
        for b in brows:
            print(
                f"{b['name']:<{wb}} {b['triangles']:>8} {b['base_triangles']:>10} "
                f"{b['triangles'] / b['base_triangles']:>6.3f} {b['min_angle_p5']:>7.1f} "
                f"{b['total']:>7.2f} {b['base_time']:>7.2f} {b['total'] / b['base_time']:>6.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
