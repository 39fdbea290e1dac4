"""The figure of the "Volumes" page and the README: touching nuclei in a 3D stack meshed as one
volume; the interfaces of every nucleus (left) and the tetrahedra cut open (right: those whose
centre lies behind a plane through the stack).

python docs/figures/make_volume_figure.py     # writes docs/pages/images/volume.png
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

import morphomesh  # noqa: E402

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
import _volumes  # noqa: E402

OUT = Path(os.environ.get("MORPHOMESH_FIGURES_OUT", Path(__file__).parents[1] / "pages/images"))


def colours(values):
    rng = np.random.default_rng(3)
    table = {int(v): np.r_[rng.uniform(0.3, 0.95, 3), 1.0] for v in np.unique(values)}
    table[0] = np.array([0.85, 0.88, 0.93, 1.0])
    return np.array([table[int(v)] for v in values])


def main():
    vol = _volumes.nuclei((36, 36, 36), n=8, seed=1)
    result = morphomesh.mesh_labels(vol, seed=0)
    mesh, rep = result.mesh, result.report
    xyz = mesh.points[:, ::-1]  # (col, row, plane) as (x, y, z)
    fig = plt.figure(figsize=(11, 5.2), dpi=110)
    # left: the interfaces, each triangle in the colour of its nucleus
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    inner = mesh.face_kind == 0
    tri = mesh.faces[inner]
    lab = mesh.face_phase[inner].max(axis=1)
    ax.add_collection3d(
        Poly3DCollection(xyz[tri], facecolors=colours(lab), edgecolors=(0, 0, 0, 0.25),
                         linewidths=0.2)
    )  # fmt: skip
    ax.set_title(f"{len(np.unique(vol)) - 1} nuclei: {int(inner.sum())} interface triangles")
    # right: the tetrahedra behind the plane x = half the box, each face in its label's colour
    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    centre = xyz[mesh.tetrahedra].mean(axis=1)
    keep = centre[:, 0] < vol.shape[2] / 2
    t = mesh.tetrahedra[keep]
    faces = np.concatenate([t[:, [0, 1, 2]], t[:, [0, 1, 3]], t[:, [0, 2, 3]], t[:, [1, 2, 3]]])
    phase = np.tile(mesh.phase[keep], 4)
    # the faces seen from the cut: those near the plane
    near = xyz[faces][:, :, 0].max(axis=1) > vol.shape[2] / 2 - 2.5
    ax2.add_collection3d(
        Poly3DCollection(xyz[faces[near]], facecolors=colours(phase[near]),
                         edgecolors=(0, 0, 0, 0.45), linewidths=0.25)
    )  # fmt: skip
    ax2.set_title(
        f"{mesh.n_tetrahedra} tetrahedra ({mesh.n_tetrahedra / vol.size:.2f} per voxel), cut"
    )
    for a in (ax, ax2):
        a.set_xlim(0, vol.shape[2])
        a.set_ylim(0, vol.shape[1])
        a.set_zlim(0, vol.shape[0])
        a.set_box_aspect((1, 1, 1))
        a.view_init(elev=22, azim=-60)
        a.set_axis_off()
    ok = "all checks pass" if rep.ok else "a check FAILED"
    fig.suptitle(
        f"{'x'.join(map(str, vol.shape))} voxels; Hausdorff {rep.hausdorff_surface:.2f} voxel, "
        f"no voxel centre in another label, topology kept: {ok}",
        fontsize=10,
    )
    fig.tight_layout()
    OUT.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT / "volume.png")
    print(f"{mesh.n_tetrahedra} tetrahedra; report ok: {rep.ok}")


if __name__ == "__main__":
    main()
