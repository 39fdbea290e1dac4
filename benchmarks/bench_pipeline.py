"""Benchmark: per-stage times, totals and peak memory of `mesh_image` on micrograph-like masks,
against a marching-squares + Triangle baseline on the same masks.

    python benchmarks/bench_pipeline.py              # 512², 2048², 4096²
    python benchmarks/bench_pipeline.py --sizes 512 1024 --no-report

Each size runs in its own process so that the peak resident memory is that size's own. The
masks are `morphomesh.synthetic_micrograph` with 300 particles (with pores) over the same field
of view, their radius growing with the image size. The baseline is scikit-image's
`find_contours` at level 0.5 and one `triangle.triangulate(..., 'pq30')` of the contours and
the image rectangle. Both are timed `--repeat` times (default 3) and the best run is shown,
since timings on a shared 2-core machine vary by 15–40 % between identical runs. The compiled
kernels are used when numba is installed (``MORPHOMESH_NO_NUMBA=1`` times the numpy code).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np


def make_mask(size: int, seed: int = 0) -> np.ndarray:
    import morphomesh

    return morphomesh.synthetic_micrograph(
        (size, size), n_particles=300, mean_radius=9.0 * size / 512, seed=seed
    )


def baseline(mask: np.ndarray) -> dict:
    import triangle
    from skimage.measure import find_contours

    t0 = time.perf_counter()
    H, W = mask.shape
    contours = find_contours(np.pad(mask, 1).astype(np.float32), 0.5)
    verts, segs, n = [], [], 0
    for c in contours:
        closed = np.allclose(c[0], c[-1])
        c = (c[:-1] if closed else c) - 1.0
        k = len(c)
        if k < 2:
            continue
        idx = np.arange(k) + n
        nxt = np.roll(idx, -1) if closed else idx[1:]
        segs.append(np.stack([idx if closed else idx[:-1], nxt], 1))
        verts.append(np.clip(c, -0.5, [H - 0.5, W - 0.5]))
        n += k
    box = np.array([[-0.5, -0.5], [-0.5, W - 0.5], [H - 0.5, W - 0.5], [H - 0.5, -0.5]])
    V = np.concatenate(verts + [box]) if verts else box
    S = np.concatenate(segs + [np.array([[0, 1], [1, 2], [2, 3], [3, 0]]) + n])
    t1 = time.perf_counter()
    out = triangle.triangulate({"vertices": V, "segments": S}, "pq30Q")
    t2 = time.perf_counter()
    return {
        "time": t2 - t0,
        "contours": t1 - t0,
        "triangle": t2 - t1,
        "triangles": int(len(out["triangles"])),
    }


def run_one(size: int, report: bool, repeat: int = 3) -> dict:
    import morphomesh

    mask = make_mask(size)
    mesh_image = morphomesh.mesh_image
    morphomesh._kernels.kernels()  # load the compiled kernels (if numba is installed)
    mesh_image(mask[:64, :64], report=False)  # warm up imports
    total = np.inf
    for _ in range(repeat):  # the best of `repeat` runs: this machine's timings are noisy
        t0 = time.perf_counter()
        run = mesh_image(mask, report=False, seed=0)
        t = time.perf_counter() - t0
        if t < total:
            total, res = t, run
    out = {
        "size": size,
        "pixels": int(mask.size),
        "stages": {k: v for k, v in res.timings.items() if k != "total"},
        "total": total,
        "triangles": res.mesh.n_triangles,
        "pslg_vertices": int(len(res.pslg.vertices)),
        "interior_points": int(len(res.interior)),
    }
    out["background"] = res.background
    peak_pipeline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out["peak_rss_mb"] = peak_pipeline
    if report:
        default = np.inf
        for _ in range(repeat):  # the default call: the report included
            t0 = time.perf_counter()
            run = mesh_image(mask)
            t = time.perf_counter() - t0
            if t < default:
                default, best_run = t, run
        out["default_time"] = default
        # the report's image side runs in a background thread while the mesh is built: how
        # long it worked there, and how long the report stage took after the mesh
        out["default_report_after_mesh"] = best_run.timings.get("report", 0.0)
        out["default_report_during_mesh"] = best_run.background.get("report: image side", 0.0)
        out["default_mesh_stages"] = best_run.timings["total"] - out["default_report_after_mesh"]
        out["peak_rss_default_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        best, checks = np.inf, {}
        for _ in range(repeat):
            spent: dict = {}
            t0 = time.perf_counter()
            rep = morphomesh.fidelity_report(res.mesh, mask, timings=spent)
            t = time.perf_counter() - t0
            if t < best:
                best, checks = t, spent
        out["report_time"] = best
        out["report_checks"] = checks
        out["report"] = {
            "triangles_per_pixel": rep.triangles_per_pixel,
            "min_angle_p5": rep.min_angle["p5"],
            "min_angle_median": rep.min_angle["median"],
            "hausdorff_contour": rep.hausdorff_contour,
            "hausdorff_interpixel": rep.hausdorff_interpixel,
            "topology_kept": rep.topology["match"],
            "pixel_disagreement": rep.pixel_disagreement,
            "ok": rep.ok,
        }
    out["baseline"] = min((baseline(mask) for _ in range(repeat)), key=lambda b: b["time"])
    out["kernels"] = morphomesh._kernels.kernels() is not None
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 2048, 4096])
    ap.add_argument("--no-report", action="store_true", help="skip the fidelity report")
    ap.add_argument("--repeat", type=int, default=3, help="runs per size; the best is shown")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(run_one(args.one, not args.no_report, max(1, args.repeat))))
        return 0
    rows = []
    for size in args.sizes:
        cmd = [sys.executable, __file__, "--one", str(size), "--repeat", str(args.repeat)]
        if args.no_report:
            cmd.append("--no-report")
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            print(proc.stderr, file=sys.stderr)
            return 1
        rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    stages = list(rows[0]["stages"])
    kern = "numba kernels" if rows[0]["kernels"] else "numpy only (numba not installed)"
    print(f"Per-stage times (s), best of {args.repeat} runs, {kern}")
    print(
        "(the boundary graph is built in a background thread beside the skeletons: its column "
        "is the wait for it, 'graph bg' its own time)"
    )
    print(
        f"{'size':>6} " + " ".join(f"{s[:12]:>12}" for s in stages) + f" {'total':>8}"
        f" {'graph bg':>9}"
    )
    for r in rows:
        print(
            f"{r['size']:>6} "
            + " ".join(f"{r['stages'][s]:>12.3f}" for s in stages)
            + f" {r['total']:>8.3f} {r['background'].get('boundary graph', 0.0):>9.3f}"
        )
    print()
    print("Against marching squares + Triangle pq30 (same masks)")
    hdr = (
        f"{'size':>6} {'time s':>8} {'base s':>8} {'ratio':>6} {'tris':>9} {'base tris':>10} "
        f"{'tri/px':>7} {'base/px':>7} {'peak MB':>8}"
    )
    print(hdr)
    for r in rows:
        b = r["baseline"]
        print(
            f"{r['size']:>6} {r['total']:>8.3f} {b['time']:>8.3f} {r['total'] / b['time']:>6.2f} "
            f"{r['triangles']:>9} {b['triangles']:>10} {r['triangles'] / r['pixels']:>7.4f} "
            f"{b['triangles'] / r['pixels']:>7.4f} {r['peak_rss_mb']:>8.0f}"
        )
    if not args.no_report:
        print()
        print("The default call mesh_image(mask), report included, against the baseline")
        print(
            "(mesh: its stages in that call; report: the stage after the mesh; during: the "
            "report's image side, run in a background thread while the mesh was built)"
        )
        print(
            f"{'size':>6} {'default s':>10} {'base s':>8} {'ratio':>6} {'mesh s':>7} "
            f"{'report s':>9} {'during s':>9} {'peak MB':>8}"
        )
        for r in rows:
            b = r["baseline"]["time"]
            print(
                f"{r['size']:>6} {r['default_time']:>10.3f} {b:>8.3f} "
                f"{r['default_time'] / b:>6.2f} {r['default_mesh_stages']:>7.3f} "
                f"{r['default_report_after_mesh']:>9.3f} {r['default_report_during_mesh']:>9.3f} "
                f"{r['peak_rss_default_mb']:>8.0f}"
            )
        print()
        names = list(rows[0]["report_checks"])
        print(
            "Report alone, fidelity_report(mesh, mask): seconds per check (side by side in "
            "threads: they may add up to more than the wall time; ': image' marks the checks "
            "of the image alone, those the default call runs during the mesh)"
        )
        for r in rows:
            c = r["report_checks"]
            print(f"{r['size']:>6} " + ", ".join(f"{n} {c.get(n, 0.0):.3f}" for n in names))
            print(f"{'':>6} wall {r['report_time']:.3f}")
        print()
        print("Fidelity (report computed after the timing)")
        print(
            f"{'size':>6} {'HD(i)':>7} {'HD(ii)':>7} {'topology':>9} {'px off %':>9} "
            f"{'p5 deg':>7} {'med deg':>8} {'ok':>4} {'report s':>9}"
        )
        for r in rows:
            f = r["report"]
            print(
                f"{r['size']:>6} {f['hausdorff_contour']:>7.3f} {f['hausdorff_interpixel']:>7.3f} "
                f"{str(f['topology_kept']):>9} {100 * f['pixel_disagreement']:>9.4f} "
                f"{f['min_angle_p5']:>7.1f} {f['min_angle_median']:>8.1f} {str(f['ok']):>4} "
                f"{r['report_time']:>9.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
