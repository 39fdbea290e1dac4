"""Benchmark: the two triangulators, and the point process against the PSLG refined alone.

    python benchmarks/bench_triangulators.py
    python benchmarks/bench_triangulators.py --repeat 5

For each image the pipeline runs once up to the interior points; then, on that same PSLG and
those same points, the triangulation stage runs with Triangle and with CDT (pythoncdt) at the
same smallest-angle bound (28°, three rounds of smoothing as `mesh_image` does), timed best of
`--repeat`. CDT's stage takes back the Steiner points the bound does not need (every interior
point stays); "CDT raw" is the count of its refinement alone. The second table triangulates
the PSLG alone (no interior point) with Triangle `q28`:
the issue's yardstick for the point process ("default / PSLG-only" should be at most 0.95;
"coarsened /" is the same with `coarsen=True`), with
the Steiner points each refinement adds (vertices beyond the PSLG's and the interior points).
Both run as refined (the default) and coarsened (`coarsen=True`: the vertices the bound does
not need removed); a last table coarsens with no cap on the new edges (``max_edge=inf``). The
images: the packaged samples and scikit-image's real photographs
(coins, cell: Otsu), the horse silhouette and binary blobs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def images():
    from skimage import data
    from skimage.filters import threshold_otsu

    import morphomesh

    yield "article", morphomesh.load_sample("article"), False
    yield "horse", ~data.horse().astype(bool), False
    yield "blobs", data.binary_blobs(512, rng=0), False
    for name in ("coins", "cell"):
        img = getattr(data, name)()
        yield name, img > threshold_otsu(img), False
    yield "micrograph", morphomesh.synthetic_micrograph((1024, 1024), n_particles=300), False
    for name in morphomesh.samples.LABEL_SAMPLES:
        yield name, morphomesh.load_sample(name), True


def _best(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    import morphomesh
    from morphomesh._stages import triangulation_stage
    from morphomesh._triangulate import triangulate_pslg

    morphomesh._kernels.kernels()
    rows = []
    for name, img, labelled in images():
        fn = morphomesh.mesh_labels if labelled else morphomesh.mesh_image
        res = fn(img, report=False, seed=0)
        p, lo = res.params, int(res.labels.min())
        n_fixed = len(res.pslg.vertices) + len(res.interior)
        row = {"name": name, "shape": img.shape}
        runs = (("triangle", False), ("cdt", False), ("triangle", True), ("cdt", True))
        for tri, coarsen in runs:
            q = morphomesh.MeshParams(**{**p.to_dict(), "triangulator": tri, "coarsen": coarsen})
            t, mesh = _best(
                lambda q=q, r=res, lo=lo: triangulation_stage(r.pslg, r.interior, q, lo),
                args.repeat,
            )
            ang = mesh.angles().min(1)
            rep = morphomesh.fidelity_report(mesh, res.labels if labelled else img)
            row[tri + ("+c" if coarsen else "")] = {
                "time": t,
                "triangles": mesh.n_triangles,
                "steiner": mesh.n_points - n_fixed,
                "p5": float(np.percentile(ang, 5)),
                "min": float(ang.min()),
                "ok": rep.ok,
            }
        # coarsened with no cap on the new edges (max_edge=inf)
        q = morphomesh.MeshParams(
            **{**p.to_dict(), "triangulator": "triangle", "coarsen": True, "max_edge": np.inf}
        )
        mesh = triangulation_stage(res.pslg, res.interior, q, lo)
        rep = morphomesh.fidelity_report(mesh, res.labels if labelled else img)
        row["triangle+c_inf"] = {
            "triangles": mesh.n_triangles,
            "p5": float(np.percentile(mesh.angles().min(1), 5)),
            "ok": rep.ok,
        }
        # CDT's own refinement, before its Steiner points are taken back (the default does that)
        raw = triangulate_pslg(
            res.pslg, res.interior, min_angle=p.min_angle, default_phase=lo,
            smoothing=p.smoothing, triangulator="cdt",
        )  # fmt: skip
        row["cdt_raw"] = raw.n_triangles
        alone = triangulate_pslg(res.pslg, None, min_angle=p.min_angle, default_phase=lo)
        row["pslg_only"] = {
            "triangles": alone.n_triangles,
            "steiner": alone.n_points - len(res.pslg.vertices),
        }
        row["interior"] = len(res.interior)
        row["pslg_vertices"] = len(res.pslg.vertices)
        rows.append(row)

    print(f"Triangle vs CDT on the same PSLG and interior points (28 deg, best of {args.repeat})")
    for suffix, title in (("", "as refined (the default)"), ("+c", "coarsened (coarsen=True)")):
        print(f"-- {title}")
        print(
            f"{'image':>11} {'size':>10} {'Triangle':>9} {'CDT':>7} {'ratio':>6} {'T s':>7} "
            f"{'CDT s':>7} {'ratio':>6} {'p5 T':>5} {'p5 CDT':>6} {'ok T/CDT':>9}"
            + (f" {'CDT raw':>8}" if not suffix else "")
        )
        for r in rows:
            a, b = r["triangle" + suffix], r["cdt" + suffix]
            print(
                f"{r['name']:>11} {r['shape'][0]:>4}x{r['shape'][1]:<5} {a['triangles']:>9} "
                f"{b['triangles']:>7} {b['triangles'] / a['triangles']:>6.2f} "
                f"{a['time']:>7.3f} {b['time']:>7.3f} {b['time'] / a['time']:>6.2f} "
                f"{a['p5']:>5.1f} {b['p5']:>6.1f} {str(a['ok'])[0]}/{str(b['ok'])[0]:>7}"
                + (f" {r['cdt_raw']:>8}" if not suffix else "")
            )
    print()
    print("CDT coarsened against Triangle as refined (the default)")
    print(f"{'image':>11} {'Triangle':>9} {'CDT+c':>7} {'ratio':>6} {'min CDT+c':>10}")
    for r in rows:
        a, b = r["triangle"], r["cdt+c"]
        print(
            f"{r['name']:>11} {a['triangles']:>9} {b['triangles']:>7} "
            f"{b['triangles'] / a['triangles']:>6.2f} {b['min']:>10.1f}"
        )
    print()
    print("The point process against Triangle q28 on the PSLG alone")
    print(
        f"{'image':>11} {'PSLG v':>7} {'interior':>8} {'default':>8} {'Steiner':>8} "
        f"{'coarsened':>9} {'PSLG-only':>9} {'Steiner':>8} {'default/':>9} {'coarsened/':>11}"
    )
    for r in rows:
        a, c, s = r["triangle"], r["triangle+c"], r["pslg_only"]
        print(
            f"{r['name']:>11} {r['pslg_vertices']:>7} {r['interior']:>8} {a['triangles']:>8} "
            f"{a['steiner']:>8} {c['triangles']:>9} {s['triangles']:>9} {s['steiner']:>8} "
            f"{a['triangles'] / s['triangles']:>9.3f} {c['triangles'] / s['triangles']:>11.3f}"
        )
    print()
    print("Coarsened with no cap on the new edges (max_edge=inf) against the PSLG alone")
    print(
        f"{'image':>11} {'coarsened':>9} {'no cap':>8} {'p5':>5} {'ok':>3} {'no cap/PSLG-only':>17}"
    )
    for r in rows:
        c, u, s = r["triangle+c"], r["triangle+c_inf"], r["pslg_only"]
        print(
            f"{r['name']:>11} {c['triangles']:>9} {u['triangles']:>8} {u['p5']:>5.1f} "
            f"{str(u['ok'])[0]:>3} {u['triangles'] / s['triangles']:>17.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
