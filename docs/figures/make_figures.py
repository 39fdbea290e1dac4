"""Make every figure of the documentation (docs/pages/images/*.png) from the packaged samples.

    python docs/figures/make_figures.py            # all figures (about a minute)
    python docs/figures/make_figures.py method     # one of: method density parameters
                                                   #         benchmark staircase

Each figure is computed here, from the library, so it can be rebuilt after a change.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

import morphomesh  # noqa: E402

OUT = Path(
    os.environ.get(
        "MORPHOMESH_FIGURES_OUT", Path(__file__).resolve().parents[1] / "pages" / "images"
    )
)
PHASES = matplotlib.colors.ListedColormap(["#cfd8e3", "#f4b183"])
KINDS = np.array(["red", "green", "blue"])


def _frame(ax, shape):
    H, W = shape
    ax.set_xlim(-0.5, W - 0.5)
    ax.set_ylim(H - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _mesh(ax, mesh, lw=0.25):
    ax.tripcolor(
        mesh.points[:, 1],
        mesh.points[:, 0],
        mesh.triangles,
        facecolors=(mesh.phase > 0).astype(float),
        cmap=PHASES,
        edgecolors="k",
        linewidth=lw,
    )


def _save(fig, name):
    OUT.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT / name, dpi=150)
    plt.close(fig)
    print(f"wrote {OUT / name}")


def method():
    """Figure 1 of the article, stage by stage on the sample."""
    x = morphomesh.load_sample("article")
    r = morphomesh.mesh_image(x, seed=0)
    ext = (-0.5, x.shape[1] - 0.5, x.shape[0] - 0.5, -0.5)
    fig, axes = plt.subplots(3, 2, figsize=(9, 11.4), layout="compressed")
    axes = axes.reshape(2, 3)  # panels (a)-(c), (d)-(f), read row by row
    ax = axes[0, 0]
    ax.imshow(x, cmap="gray", extent=ext, interpolation="nearest")
    ax.set_title("(a) the binary image X")
    ax = axes[0, 1]
    # r.contour is every label's contour: split it into ∂⁻X (label 1) and ∂⁻Xᶜ (label 0)
    inside = r.labels.astype(bool)
    lab = (r.contour & inside).astype(int) + 2 * (r.contour & ~inside)
    ax.imshow(
        np.ma.masked_equal(lab, 0),
        cmap=matplotlib.colors.ListedColormap(["#d62728", "#1f77b4"]),
        extent=ext,
        interpolation="nearest",
    )
    tz = np.ma.masked_equal((r.thin.region & inside).astype(int) + 2 * (r.thin.region & ~inside), 0)
    ax.imshow(
        tz,
        cmap=matplotlib.colors.ListedColormap(["#2ca02c", "#ff7f0e"]),
        alpha=0.9,
        extent=ext,
        interpolation="nearest",
    )
    ax.set_title("(b) contours ∂⁻X (red), ∂⁻Xᶜ (blue);\nthin zones P(X) (green), P(Xᶜ) (orange)")
    ax = axes[0, 2]
    sk = np.ma.masked_equal(morphomesh.skeleton(x).astype(int) + 2 * morphomesh.skeleton(~x), 0)
    ax.imshow(x, cmap="gray", alpha=0.25, extent=ext, interpolation="nearest")
    ax.imshow(
        sk,
        cmap=matplotlib.colors.ListedColormap(["#9467bd", "#595959"]),
        extent=ext,
        interpolation="nearest",
    )
    rp = r.remarkable
    ax.scatter(
        rp.position[:, 1],
        rp.position[:, 0],
        s=22,
        c=KINDS[rp.kind],
        edgecolors="k",
        linewidths=0.5,
        zorder=3,
    )
    ax.set_title(
        "(c) skeletons S(X) (purple), S(Xᶜ) (grey);\nremarkable points: convexity (red),\n"
        "concavity (green), cusp (blue)"
    )
    ax = axes[1, 0]
    ax.imshow(x, cmap="gray", alpha=0.3, extent=ext, interpolation="nearest")
    segs = r.pslg.vertices[r.pslg.interface_segments][:, :, ::-1]
    ax.add_collection(LineCollection(segs, colors="tab:orange", lw=1.2))
    v = r.pslg.vertices
    ax.plot(v[:, 1], v[:, 0], ".", color="k", ms=2)
    ax.set_title(f"(d) PSLG: {len(segs)} interface segments (orange),\n{len(v)} vertices (black)")
    ax = axes[1, 1]
    ax.imshow(x, cmap="gray", alpha=0.3, extent=ext, interpolation="nearest")
    ip = r.interior
    ax.plot(ip.points[ip.phase == 1, 1], ip.points[ip.phase == 1, 0], ".", color="tab:red", ms=3)
    ax.plot(ip.points[ip.phase == 0, 1], ip.points[ip.phase == 0, 0], ".", color="tab:blue", ms=3)
    ax.set_title(f"(e) hit-and-run points with repulsion: {len(ip)}\n(red in X, blue in Xᶜ)")
    ax = axes[1, 2]
    _mesh(ax, r.mesh)
    rep = r.report
    ax.set_title(
        f"(f) meshes of X (orange) and Xᶜ (blue-grey):\n{r.mesh.n_triangles} triangles, "
        f"Hausdorff {rep.hausdorff_contour:.2f} px"
    )
    for a in axes.ravel():
        _frame(a, x.shape)
    _save(fig, "method_stages.png")


def density():
    """Figure 21 of the article: the interior spacing θ, 2θ, 5θ, with no quality refinement."""
    x = morphomesh.load_sample("article")
    base = morphomesh.MeshParams().interior_spacing
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.7), layout="compressed")
    for ax, f in zip(axes, (1, 2, 5), strict=True):
        r = morphomesh.mesh_image(x, interior_spacing=base * f, min_angle=0)
        _mesh(ax, r.mesh)
        _frame(ax, x.shape)
        rep = r.report
        kept = "topology kept" if rep.topology["match"] else "topology NOT kept"
        name = "θ" if f == 1 else f"{f}θ"
        ax.set_title(
            f"interior spacing {name} = {base * f:g} px\n{r.mesh.n_triangles} triangles\n"
            f"Hausdorff {rep.hausdorff_contour:.2f} px, {kept}",
            fontsize=10,
        )
    fig.suptitle(
        "min_angle = 0: no quality refinement, the triangles join the PSLG and the interior points",
        fontsize=10,
    )
    _save(fig, "density_series.png")


def parameters():
    """Element count and angle quality against λ (contour) and θ (interior)."""
    x = morphomesh.synthetic_micrograph((384, 384), n_particles=120, mean_radius=9, seed=3)
    defaults = morphomesh.MeshParams()
    sweeps = [
        ("spacing", "λ", [4, 6, 8, 10, 14, 20]),
        ("interior_spacing", "θ", [6, 8, 12, 16, 24, 32]),
    ]
    fig, axes = plt.subplots(
        2, 2, figsize=(9, 5.6), sharex="col", sharey="row", layout="constrained"
    )
    ok = True
    for col, (key, sym, xs) in enumerate(sweeps):
        reps = [morphomesh.mesh_image(x, **{key: v}).report for v in xs]
        ok &= all(r.ok for r in reps)
        top, bottom = axes[0, col], axes[1, col]
        top.plot(
            xs, [r.triangles_per_pixel for r in reps], "o-", color="k", label="triangles per pixel"
        )
        bottom.plot(
            xs,
            [r.min_angle["median"] for r in reps],
            "^--",
            color="tab:orange",
            label="smallest angle of a triangle: median",
        )
        bottom.plot(
            xs,
            [r.min_angle["p5"] for r in reps],
            "s--",
            color="tab:blue",
            label="smallest angle of a triangle: 5th percentile",
        )
        for ax in (top, bottom):
            ax.axvline(getattr(defaults, key), color="0.6", lw=1, ls=":", label="default")
            ax.grid(alpha=0.3)
        top.set_title(f"{sym} = {key} varied, the others at their defaults", fontsize=10)
        if col == 0:
            top.set_ylabel("triangles per pixel")
            bottom.set_ylabel("smallest angle (deg)")
        bottom.set_xlabel(f"{sym} (px)")
        top.set_ylim(0, 1.15 * max(top.get_ylim()[1], *[r.triangles_per_pixel for r in reps]))
        bottom.set_ylim(0, 50)
    handles, labels = axes[1, 0].get_legend_handles_labels()
    handles.insert(0, axes[0, 0].get_lines()[0])
    labels.insert(0, "triangles per pixel")
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=9, frameon=False)
    checks = "every fidelity check passes at every value" if ok else "SOME FIDELITY CHECKS FAIL"
    fig.suptitle(f"synthetic micrograph 384², 120 particles: {checks}", fontsize=10)
    _save(fig, "parameters.png")


def _marching_squares(x):
    import triangle
    from skimage.measure import find_contours

    H, W = x.shape
    cs = find_contours(np.pad(x, 1).astype(float), 0.5)
    V, S, n = [], [], 0
    for c in cs:
        closed = np.allclose(c[0], c[-1])
        c = (c[:-1] if closed else c) - 1.0
        idx = np.arange(len(c)) + n
        S.append(
            np.stack([idx, np.roll(idx, -1)], 1) if closed else np.stack([idx[:-1], idx[1:]], 1)
        )
        V.append(np.clip(c, -0.5, [H - 0.5, W - 0.5]))
        n += len(c)
    box = np.array([[-0.5, -0.5], [-0.5, W - 0.5], [H - 0.5, W - 0.5], [H - 0.5, -0.5]])
    V = np.concatenate([*V, box])
    S = np.concatenate([*S, np.array([[0, 1], [1, 2], [2, 3], [3, 0]]) + n])
    t0 = time.perf_counter()
    out = triangle.triangulate({"vertices": V, "segments": S}, "pq30Q")
    return out, time.perf_counter() - t0


def benchmark():
    """Against marching squares + Triangle pq30: elements, Hausdorff, angle, time (best of 3)."""
    from morphomesh._mesh import Mesh
    from morphomesh.report._nearest import crack_segments as _crack_segments
    from morphomesh.report._nearest import hausdorff_curves as _hausdorff_curves

    sizes = [256, 512, 1024]
    rows = []
    morphomesh._kernels.kernels()  # load the compiled kernels (if numba is installed)
    morphomesh.mesh_image(morphomesh.load_sample("article"), report=False)  # warm up

    def best_of_3(run):
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            out = run()
            times.append(time.perf_counter() - t0)
        return out, min(times)

    for s in sizes:
        x = morphomesh.synthetic_micrograph((s, s), n_particles=300, mean_radius=9 * s / 512)
        r, t_ours = best_of_3(lambda x=x: morphomesh.mesh_image(x, report=False))
        rep = morphomesh.fidelity_report(r.mesh, x)
        (out, _), t_ms = best_of_3(lambda x=x: _marching_squares(x))
        pts, tri = out["vertices"], out["triangles"]
        ms = Mesh(
            points=pts,
            triangles=tri,
            phase=np.zeros(len(tri), np.int64),
            edges=np.zeros((0, 2), np.int64),
            edge_kind=np.zeros(0, np.int8),
            edge_side=np.zeros(0, np.int8),
            edge_phase=np.zeros((0, 2), np.int64),
            shape=x.shape,
        )
        ang = ms.angles().min(1)
        crack = _crack_segments(x)
        seg = out["segments"]
        H, W = x.shape
        ends = pts[seg]  # drop the image border: only the interface is compared
        on_border = np.all(
            (
                np.isclose(ends[..., 0], -0.5)
                | np.isclose(ends[..., 0], H - 0.5)
                | np.isclose(ends[..., 1], -0.5)
                | np.isclose(ends[..., 1], W - 0.5)
            ),
            axis=1,
        )
        seg = seg[~on_border]
        hd_ms = _hausdorff_curves(crack[:, 0], crack[:, 1], pts[seg[:, 0]], pts[seg[:, 1]], 0.05)
        rows.append(
            dict(
                size=s,
                ours=r.mesh.n_triangles,
                ms=len(tri),
                t_ours=t_ours,
                t_ms=t_ms,
                hd_ours=rep.hausdorff_interpixel,
                hd_ms=hd_ms,
                p5_ours=rep.min_angle["p5"],
                p5_ms=float(np.percentile(ang, 5)),
            )
        )
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.2), layout="constrained")
    labels = [f"{r['size']}²" for r in rows]
    xs = np.arange(len(rows))
    for ax, (k_o, k_m, title) in zip(
        axes.ravel(),
        [
            ("ours", "ms", "triangles"),
            ("hd_ours", "hd_ms", "Hausdorff to inter-pixel boundary (px)"),
            ("p5_ours", "p5_ms", "smallest angle, 5th percentile (deg)"),
            ("t_ours", "t_ms", "time, best of 3 (s)"),
        ],
        strict=True,
    ):
        ax.bar(xs - 0.2, [r[k_o] for r in rows], 0.4, label="morphomesh")
        ax.bar(xs + 0.2, [r[k_m] for r in rows], 0.4, label="marching squares + pq30")
        ax.set_xticks(xs, labels)
        ax.set_title(title, fontsize=10)
    axes[0, 0].set_yscale("log")
    fig.legend(
        *axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=2, frameon=False
    )
    _save(fig, "benchmark.png")
    lines = [
        "| size | triangles (MS) | Hausdorff ii (MS) | p5 angle (MS) | time s (MS) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['size']}² | {r['ours']} ({r['ms']}) | {r['hd_ours']:.2f} "
            f"({r['hd_ms']:.2f}) | {r['p5_ours']:.1f} ({r['p5_ms']:.1f}) | "
            f"{r['t_ours']:.2f} ({r['t_ms']:.2f}) |"
        )
    (
        OUT.parent.parent / "figures" / "benchmark_table.md"
        if "MORPHOMESH_FIGURES_OUT" not in os.environ
        else OUT / "benchmark_table.md"
    ).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def staircase():
    """Figure 23 of the article: marching squares follows the pixels; morphomesh does not."""
    x = morphomesh.load_sample("article")
    r0, r1, c0, c1 = 40, 110, 140, 210
    out, _ = _marching_squares(x)
    r = morphomesh.mesh_image(x, report=False)
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.9), layout="compressed")
    ext = (-0.5, x.shape[1] - 0.5, x.shape[0] - 0.5, -0.5)
    for ax, (pts, tri, title) in zip(
        axes,
        [
            (
                out["vertices"],
                out["triangles"],
                "marching squares + Triangle pq30\n"
                f"{len(out['triangles'])} triangles in the whole image",
            ),
            (
                r.mesh.points,
                r.mesh.triangles,
                f"morphomesh, defaults\n{r.mesh.n_triangles} triangles in the whole image",
            ),
        ],
        strict=True,
    ):
        ax.imshow(x, cmap="gray", alpha=0.35, extent=ext, interpolation="nearest")
        ax.triplot(pts[:, 1], pts[:, 0], tri, lw=0.4, color="tab:blue")
        ax.set_xlim(c0, c1)
        ax.set_ylim(r1, r0)
        ax.set_aspect("equal")
        ax.set_title(title)
    _save(fig, "staircase.png")


FIGURES = {
    "method": method,
    "density": density,
    "parameters": parameters,
    "benchmark": benchmark,
    "staircase": staircase,
}


def main(argv):
    names = argv or list(FIGURES)
    for name in names:
        if name not in FIGURES:
            raise SystemExit(f"unknown figure {name!r}; choose from {sorted(FIGURES)}")
        FIGURES[name]()
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
