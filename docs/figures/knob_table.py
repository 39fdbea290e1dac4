"""Which parameters change the element count, and by how much (docs/pages/parameters.md).

    python docs/figures/knob_table.py          # prints two markdown tables (under a minute)

Each parameter is varied alone from the defaults (seed 0, no report) on three shipped images:
the binary sample ``load_sample("article")`` and scikit-image's ``data.coins()`` thresholded by
Otsu (both through `mesh_image`), and the labelled sample ``load_sample("nuclei")`` (through
`mesh_labels`). Each cell is the triangle count and its ratio to the count at the defaults.
A second table says where the vertices come from (PSLG, interior points, the triangulator's
quality refinement) at the defaults and at the extremes of λ, θ and ``min_angle``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import morphomesh

VALUES = {
    "spacing": [5, 10, 20, 50, 100],
    "interior_spacing": [6, 12, 24, 48, 200],
    "min_angle": [0, 20, 25, 28, 30, 33],
    "thin_factor": [1, 2, 4],
    "tolerance": [0.75, 0.9, 1.2, 1.5],
    "smoothing": [0, 3],
    "triangulator": ["triangle", "cdt"],
    "coarsen": [False, True],
}


def _images():
    from skimage import data

    article = morphomesh.load_sample("article")
    coins = data.coins()
    nuclei = morphomesh.load_sample("nuclei")
    return {
        "article": lambda **kw: morphomesh.mesh_image(article, **kw),
        "coins (Otsu)": lambda **kw: morphomesh.mesh_image(coins, threshold="otsu", **kw),
        "nuclei (labels)": lambda **kw: morphomesh.mesh_labels(nuclei, **kw),
    }


def count(mesh, **params) -> int:
    return mesh(report=False, seed=0, **params).mesh.n_triangles


def table() -> str:
    images = _images()
    defaults = morphomesh.MeshParams()
    base = {name: count(mesh) for name, mesh in images.items()}
    head = "| parameter | value | " + " | ".join(images) + " |"
    lines = [head, "| --- | --- |" + " --- |" * len(images)]
    for key, values in VALUES.items():
        for v in values:
            cells = []
            for name, mesh in images.items():
                n = base[name] if v == getattr(defaults, key) else count(mesh, **{key: v})
                cells.append(f"{n} ({n / base[name]:.2f})")
            shown = f"**{v}** (default)" if v == getattr(defaults, key) else f"{v}"
            lines.append(f"| `{key}` | {shown} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


SOURCES = [{}, {"spacing": 100}, {"interior_spacing": 200}, {"min_angle": 0}]


def sources() -> str:
    lines = [
        "| image | parameters | triangles | PSLG vertices | interface segment, median length "
        "(px) | interior points | added by the triangulator |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, mesh in _images().items():
        for params in SOURCES:
            r = mesh(report=False, seed=0, **params)
            v, s = r.pslg.vertices, r.pslg.interface_segments
            length = np.median(np.linalg.norm(v[s[:, 0]] - v[s[:, 1]], axis=1))
            added = len(r.mesh.points) - len(v) - len(r.interior)
            shown = ", ".join(f"{k}={w}" for k, w in params.items()) or "defaults"
            lines.append(
                f"| {name} | {shown} | {r.mesh.n_triangles} | {len(v)} | {length:.1f} | "
                f"{len(r.interior)} | {added} |"
            )
    return "\n".join(lines)


def main() -> int:
    t0 = time.perf_counter()
    print(table())
    print()
    print(sources())
    print(f"\n({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
