"""Steady heat conduction through a meshed micrograph with scikit-fem: effective conductivity.

    python docs/examples/heat_conduction.py

The micrograph-like sample is meshed, exported to Gmsh (physical groups: matrix, particles,
left, right, ...), read back with meshio, and solved for -div(k grad T) = 0 with T = 1 on the
left side and T = 0 on the right, insulated top and bottom. The particles conduct 10 times
better than the matrix. The heat flowing through the left side gives the effective
conductivity, which must lie between the harmonic (series) and arithmetic (parallel) means.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import meshio
import numpy as np
from skfem import Basis, BilinearForm, ElementTriP0, ElementTriP1, MeshTri, condense, solve
from skfem.helpers import dot, grad

import morphomesh

K_MATRIX, K_PARTICLES = 1.0, 10.0
PIXEL = 0.5  # µm per pixel


def main() -> float:
    mask = morphomesh.load_sample("micrograph")
    result = morphomesh.mesh_image(mask, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "micrograph.msh"
        morphomesh.write_mesh(
            path, result.mesh, pixel_size=PIXEL, phase_names={0: "matrix", 1: "particles"}
        )
        m = meshio.read(path)
    # triangles and their physical tag (1 + phase), line cells of the image sides
    tris, tags = [], []
    sides = {}
    names = {int(v[0]): k for k, v in m.field_data.items()}
    for block, tag in zip(m.cells, m.cell_data["gmsh:physical"], strict=True):
        if block.type == "triangle":
            tris.append(block.data)
            tags.append(tag)
        else:  # meshio merges the line cells of all groups into one block: split by tag
            for value in np.unique(tag):
                sides.setdefault(names[int(value)], []).append(block.data[tag == value])
    t = np.concatenate(tris)
    phase = np.concatenate(tags) - 1
    mesh = MeshTri(m.points[:, :2].T.copy(), t.T.copy())
    basis = Basis(mesh, ElementTriP1())
    k = Basis(mesh, ElementTriP0()).interpolate(np.where(phase == 1, K_PARTICLES, K_MATRIX))

    @BilinearForm
    def conduction(u, v, w):
        return w["k"] * dot(grad(u), grad(v))

    A = conduction.assemble(basis, k=k)
    left = np.unique(np.concatenate(sides["left"]))
    right = np.unique(np.concatenate(sides["right"]))
    T = np.zeros(basis.N)
    T[left] = 1.0
    fixed = np.r_[left, right]
    T = solve(*condense(A, np.zeros(basis.N), x=T, D=fixed))
    flux = (A @ T)[left].sum()  # heat entering through the left side (per unit depth)
    width = m.points[:, 0].max() - m.points[:, 0].min()
    height = m.points[:, 1].max() - m.points[:, 1].min()
    k_eff = flux * width / (1.0 * height)
    f = mask.mean()
    k_series = 1.0 / (f / K_PARTICLES + (1 - f) / K_MATRIX)
    k_parallel = f * K_PARTICLES + (1 - f) * K_MATRIX
    print(f"{result.mesh.n_triangles} triangles; particle fraction {f:.3f}")
    print(
        f"effective conductivity {k_eff:.4f} (bounds: series {k_series:.4f}, "
        f"parallel {k_parallel:.4f})"
    )
    assert k_series <= k_eff <= k_parallel
    return k_eff


if __name__ == "__main__":
    main()
