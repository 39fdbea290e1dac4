"""The figure of the "Representative volume elements" page: a periodic mesh of an image whose
discs are cut by the sides, alone and tiled 2 x 2, so that the sides are seen to match.

python docs/figures/make_periodic_figure.py     # writes docs/pages/images/periodic.png
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

import morphomesh  # noqa: E402

OUT = Path(os.environ.get("MORPHOMESH_FIGURES_OUT", Path(__file__).parents[1] / "pages/images"))
N = 96
DISCS = [(6, 30, 15), (50, 88, 13), (74, 40, 11), (0, 0, 12), (34, 58, 8)]  # row, col, radius


def periodic_discs(n: int = N) -> np.ndarray:
    """Discs on the torus: a disc cut by a side goes on at the opposite side."""
    r, c = np.mgrid[0:n, 0:n]
    mask = np.zeros((n, n), bool)
    for r0, c0, rad in DISCS:
        dr = (r - r0 + n / 2) % n - n / 2
        dc = (c - c0 + n / 2) % n - n / 2
        mask |= np.hypot(dr, dc) < rad
    return mask


def draw(ax, mesh, offset=(0.0, 0.0), pairs=True):
    colours = np.array([(0.88, 0.9, 0.94), (0.95, 0.62, 0.38)])
    xy = mesh.points[:, ::-1] + np.asarray(offset)[::-1]  # (col, row) for matplotlib
    polys = xy[mesh.triangles]
    ax.add_collection(
        PolyCollection(polys, facecolors=colours[mesh.phase], edgecolors="0.25", linewidths=0.35)
    )
    if pairs:
        side = np.unique(mesh.periodic_pairs)
        ax.plot(*xy[side].T, "o", ms=3.2, color="crimson", zorder=3)


def main() -> Path:
    mask = periodic_discs()
    res = morphomesh.mesh_image(mask, periodic=True, seed=0)
    assert res.report.ok and res.report.periodic["match"], res.report.summary()
    mesh = res.mesh
    H, W = mesh.shape
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 4.4), dpi=100, width_ratios=[1, 1])
    draw(a, mesh)
    a.set_title(
        f"one tile: {mesh.n_triangles} triangles, {len(mesh.periodic_pairs)} side vertex pairs"
    )
    for dy in (0, H):
        for dx in (0, W):
            draw(b, mesh, offset=(dy, dx), pairs=False)
    for k in (1,):
        b.axhline(k * H - 0.5, color="royalblue", lw=1.4, ls="--")
        b.axvline(k * W - 0.5, color="royalblue", lw=1.4, ls="--")
    b.set_title("tiled 2 x 2: the meshes join at the seams (dashed)")
    for ax, (h, w) in ((a, (H, W)), (b, (2 * H, 2 * W))):
        ax.set_xlim(-0.5, w - 0.5)
        ax.set_ylim(h - 0.5, -0.5)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "periodic.png"
    fig.savefig(path)
    plt.close(fig)
    from PIL import Image  # a 64-colour palette: a third of the size, the same look

    with Image.open(path) as im:
        im.convert("RGB").quantize(64).save(path, optimize=True)
    first = res.report.summary().splitlines()[0]
    print(f"wrote {path} ({path.stat().st_size // 1024} KB); {first}")
    return path


if __name__ == "__main__":
    main()
