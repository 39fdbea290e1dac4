"""Heat conduction through a three-phase material: one conductivity per label (scikit-fem).

    python docs/examples/labels_conduction.py

The three-phase sample (labels 0, 1, 2, as from a multi-Otsu segmentation) is meshed with
`mesh_labels`, exported to Gmsh (physical surfaces ``label_0``, ``label_1``, ``label_2``; curves
``left``, ``right``, ... and ``interface_0_1``, ...), read back with meshio and solved for
-div(k grad T) = 0 with T = 1 on the left side and T = 0 on the right. The effective
conductivity lies between the series and parallel means of the three phases.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import meshio
import numpy as np
from skfem import Basis, BilinearForm, ElementTriP0, ElementTriP1, MeshTri, condense, solve
from skfem.helpers import dot, grad

import morphomesh

CONDUCTIVITY = {0: 1.0, 1: 5.0, 2: 20.0}  # one value per label


def main() -> float:
    labels = morphomesh.load_sample("phases")
    result = morphomesh.mesh_labels(labels, seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "phases.msh"
        morphomesh.write_mesh(path, result.mesh)
        m = meshio.read(path)
    names = {int(v[0]): k for k, v in m.field_data.items()}
    tris, label, sides = [], [], {}
    for block, tag in zip(m.cells, m.cell_data["gmsh:physical"], strict=True):
        if block.type == "triangle":
            tris.append(block.data)
            label.append([int(names[int(t)].split("_")[1]) for t in tag])
        else:
            for value in np.unique(tag):
                sides.setdefault(names[int(value)], []).append(block.data[tag == value])
    t = np.concatenate(tris)
    lab = np.concatenate(label)
    mesh = MeshTri(m.points[:, :2].T.copy(), t.T.copy())
    basis = Basis(mesh, ElementTriP1())
    k = Basis(mesh, ElementTriP0()).interpolate(np.vectorize(CONDUCTIVITY.get)(lab))

    @BilinearForm
    def conduction(u, v, w):
        return w["k"] * dot(grad(u), grad(v))

    A = conduction.assemble(basis, k=k)
    left = np.unique(np.concatenate(sides["left"]))
    right = np.unique(np.concatenate(sides["right"]))
    T = np.zeros(basis.N)
    T[left] = 1.0
    T = solve(*condense(A, np.zeros(basis.N), x=T, D=np.r_[left, right]))
    flux = (A @ T)[left].sum()
    width = np.ptp(m.points[:, 0])
    height = np.ptp(m.points[:, 1])
    k_eff = flux * width / height
    f = {v: float(np.mean(labels == v)) for v in CONDUCTIVITY}
    k_series = 1.0 / sum(f[v] / CONDUCTIVITY[v] for v in f)
    k_parallel = sum(f[v] * CONDUCTIVITY[v] for v in f)
    print(f"{result.mesh.n_triangles} triangles; fractions " + ", ".join(
        f"{v}: {f[v]:.3f}" for v in f))  # fmt: skip
    print(
        f"effective conductivity {k_eff:.4f} (bounds: series {k_series:.4f}, "
        f"parallel {k_parallel:.4f})"
    )
    assert k_series <= k_eff <= k_parallel
    return k_eff


if __name__ == "__main__":
    main()
