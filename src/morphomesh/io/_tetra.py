"""Volume meshes as the files hold them: points in physical units, positively oriented
tetrahedra, a tag and a name per label and per face set (each interface between two labels,
each side of the box), and the `VolumeMesh` of arrays read back from a file.

Tags, as in 2D: k + 1 for the k-th label by value (physical volumes in Gmsh, cell tags in
XDMF), 100 + side for the box sides (``bottom`` 100, ``top`` 101, ``back`` 102, ``front`` 103,
``left`` 104, ``right`` 105; see `VOLUME_SIDE_NAMES`) and 200 + k for the k-th interface
(1000 + side and 2000 + k from 100 labels on).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._geometry import triangle_keys
from .._mesh import BORDER, INTERFACE, VolumeMesh
from ._frame import check_voxel_size, physical_xyz, positive_tetrahedra, voxel_points
from ._names import VOLUME_SIDE_NAMES, face_set_index, named_phases, set_base, tag_of_set

__all__ = [
    "ABAQUS_FACES",
    "VolumeFile",
    "face_elements",
    "side_codes",
    "volume_file",
    "volume_from_file",
    "volume_voxel_size",
]

#: The nodes (0-based) of the faces S1..S4 of a 4-node tetrahedron (Abaqus C3D4): S1 = 1-2-3,
#: S2 = 1-4-2, S3 = 2-4-3, S4 = 3-4-1.
ABAQUS_FACES = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]], np.int64)


@dataclass(frozen=True, eq=False)
class VolumeFile:
    """A volume mesh as every format writes it.

    Attributes
    ----------
    xyz : (N, 3) ndarray of float64
        The points in the files' frame (see `_frame`).
    tetrahedra : (M, 4) ndarray of int64
        The mesh's tetrahedra in their order, each positively oriented in (x, y, z).
    phase : (M,) ndarray of int64
    faces : (F, 3) ndarray of int64
        The surface triangles in the mesh's order and orientation.
    labels : dict
        Label value -> (tag, name), by increasing value.
    sets : list of (name, tag, face indices, (a, b) or None)
        Each interface between labels a < b, then each box side (pair None).
    cell_tag : (M,) ndarray of int64
        The tag of each tetrahedron's label.
    face_tag : (F,) ndarray of int64
        The tag of each face's set.
    face_code : (F,) ndarray of int64
        The box side of each face (0..5), -1 on interfaces.
    voxel_size : tuple
        (dz, dy, dx), as written.
    """

    xyz: np.ndarray
    tetrahedra: np.ndarray
    phase: np.ndarray
    faces: np.ndarray
    labels: dict
    sets: list
    cell_tag: np.ndarray
    face_tag: np.ndarray
    face_code: np.ndarray
    voxel_size: tuple

    def field_data(self) -> dict:
        """Name -> (tag, dimension) of every label (3) and face set (2), as meshio's."""
        out = {name: np.array([tag, 3]) for tag, name in self.labels.values()}
        out.update({name: np.array([tag, 2]) for name, tag, _, _ in self.sets})
        return out


def volume_voxel_size(mesh: VolumeMesh, voxel_size=None) -> tuple[float, float, float]:
    """The voxel size a volume is written with: `voxel_size` if given, else the mesh's own;
    checked (a ValueError or TypeError naming ``voxel_size``)."""
    if voxel_size is None:
        try:
            return check_voxel_size(mesh.voxel_size, "mesh.voxel_size")
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{exc}; pass voxel_size=(dz, dy, dx)") from None
    return check_voxel_size(voxel_size)


def _check_arrays(mesh: VolumeMesh) -> None:
    """Raise ValueError unless the mesh's arrays have the shapes and values a file needs."""
    n, m, f = len(mesh.points), len(mesh.tetrahedra), len(mesh.faces)
    checks = [
        (np.ndim(mesh.points) == 2 and np.shape(mesh.points)[1] == 3, "points must be (N, 3)"),
        (np.shape(mesh.tetrahedra) == (m, 4), "tetrahedra must be (M, 4)"),
        (np.shape(mesh.phase) == (m,), "phase must hold one label per tetrahedron"),
        (np.shape(mesh.faces) == (f, 3), "faces must be (F, 3)"),
        (
            np.shape(mesh.face_kind) == (f,)
            and np.shape(mesh.face_side) == (f,)
            and np.shape(mesh.face_phase) == (f, 2),
            "face_kind, face_side and face_phase must hold one entry per face",
        ),
        (len(tuple(mesh.shape)) == 3, "shape must be (P, R, C)"),
        (m > 0, "the mesh has no tetrahedra"),
    ]
    for ok, what in checks:
        if not ok:
            raise ValueError(f"cannot write this VolumeMesh: {what}")
    for name, idx in (("tetrahedra", mesh.tetrahedra), ("faces", mesh.faces)):
        if len(idx) and (np.min(idx) < 0 or np.max(idx) >= n):
            raise ValueError(
                f"cannot write this VolumeMesh: {name} index points outside 0..{n - 1}"
            )
    kind = np.asarray(mesh.face_kind)
    side = np.asarray(mesh.face_side)
    if not np.isin(kind, (INTERFACE, BORDER)).all():
        raise ValueError("cannot write this VolumeMesh: face_kind must be 0 or 1")
    if not ((side[kind == BORDER] >= 0) & (side[kind == BORDER] <= 5)).all():
        raise ValueError("cannot write this VolumeMesh: a box side face needs face_side 0..5")
    if not np.isfinite(mesh.points).all():
        raise ValueError("cannot write this VolumeMesh: points must be finite")


def volume_file(mesh: VolumeMesh, voxel_size=None, phase_names: dict | None = None) -> VolumeFile:
    """The `VolumeFile` of `mesh`: everything checked (ValueError) before any file exists."""
    vs = volume_voxel_size(mesh, voxel_size)
    _check_arrays(mesh)
    names = named_phases(mesh, phase_names)
    xyz = physical_xyz(mesh.points, tuple(mesh.shape), vs)
    tet = positive_tetrahedra(xyz, mesh.tetrahedra)
    phase = np.asarray(mesh.phase, np.int64)
    labels = {p: (k + 1, names[p]) for k, p in enumerate(sorted(names))}
    base = set_base(len(names))
    f = len(mesh.faces)
    face_tag = np.zeros(f, np.int64)
    face_code = np.full(f, -1, np.int64)
    sets = []
    n_iface = 0
    for name, idx, pair in face_set_index(mesh, names, custom=bool(phase_names)):
        tag = tag_of_set(name, n_iface, base, VOLUME_SIDE_NAMES)
        n_iface += pair is not None
        face_tag[idx] = tag
        if pair is None:
            face_code[idx] = VOLUME_SIDE_NAMES.index(name)
        sets.append((name, tag, idx, pair))
    values = np.array(sorted(labels), np.int64)
    tags = np.array([labels[p][0] for p in values.tolist()], np.int64)
    cell_tag = tags[np.searchsorted(values, phase)]
    return VolumeFile(
        xyz=xyz,
        tetrahedra=tet,
        phase=phase,
        faces=np.asarray(mesh.faces, np.int64),
        labels=labels,
        sets=sets,
        cell_tag=cell_tag,
        face_tag=face_tag,
        face_code=face_code,
        voxel_size=vs,
    )


def face_elements(tetrahedra: np.ndarray, faces: np.ndarray, n_points: int):
    """The tetrahedra on either side of each face: ((F, 2) tetrahedron index, -1 for none;
    (F, 2) its face 0..3 of `ABAQUS_FACES`, -1 for none).

    Raises ValueError for a face that is no face of a tetrahedron."""
    tet = np.asarray(tetrahedra, np.int64)
    faces = np.asarray(faces, np.int64)
    all_faces = tet[:, ABAQUS_FACES].reshape(-1, 3)  # tetrahedron t, face k at 4 t + k
    keys, want = triangle_keys(all_faces, faces)
    order = np.argsort(keys, kind="stable")
    lo = np.searchsorted(keys, want, side="left", sorter=order)
    hi = np.searchsorted(keys, want, side="right", sorter=order)
    count = hi - lo
    if not ((count >= 1) & (count <= 2)).all():
        bad = int(np.flatnonzero((count < 1) | (count > 2))[0])
        raise ValueError(
            f"face {bad} (vertices {faces[bad].tolist()}) is not a face of one or two tetrahedra"
        )
    first = order[lo]
    second = np.where(count == 2, order[np.minimum(lo + 1, len(order) - 1)], -1)
    both = np.stack([first, second], axis=1)
    return np.where(both >= 0, both // 4, -1), np.where(both >= 0, both % 4, -1)


def volume_from_file(
    path, voxel_size, xyz, tetrahedra, phase, faces, face_code, info=None
) -> VolumeMesh:
    """The `VolumeMesh` of arrays read from a file: points back in voxel coordinates, the
    box's shape from the points, each face's kind and side from `face_code` (0..5 a box side,
    -1 an interface) and its two labels from the tetrahedra beside it (behind and in front of
    the triangle as its vertices turn, -1 outside the box)."""
    vs = check_voxel_size(voxel_size)
    xyz = np.asarray(xyz, np.float64).reshape(-1, 3)
    tet = np.asarray(tetrahedra, np.int64).reshape(-1, 4)
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    phase = np.asarray(phase, np.int64).ravel()
    code = np.asarray(face_code, np.int64).ravel()
    pts, shape = voxel_points(xyz, vs)
    t, _ = face_elements(tet, faces, len(pts))
    a, b, c = (xyz[faces[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    face_phase = np.full((len(faces), 2), -1, np.int64)
    for j in range(2):
        has = t[:, j] >= 0
        tt = tet[t[has, j]]
        # the vertex of the tetrahedron off the face: in front if on the normal's side
        off = xyz[tt].sum(axis=1) - (a[has] + b[has] + c[has])
        front = np.einsum("ij,ij->i", off, normal[has]) > 0
        rows = np.flatnonzero(has)
        face_phase[rows, np.where(front, 1, 0)] = phase[t[has, j]]
    return VolumeMesh(
        points=pts,
        tetrahedra=tet,
        phase=phase,
        faces=faces,
        face_kind=np.where(code >= 0, BORDER, INTERFACE).astype(np.int8),
        face_side=np.where(code >= 0, code, -1).astype(np.int8),
        face_phase=face_phase,
        shape=shape,
        voxel_size=vs,
        info={"read_from": str(Path(path)), **(info or {})},
    )


def side_codes(set_names) -> np.ndarray:
    """The box side code (0..5) of each face set name, -1 for an interface."""
    return np.array(
        [VOLUME_SIDE_NAMES.index(n.lower()) if n.lower() in VOLUME_SIDE_NAMES else -1
         for n in set_names],
        np.int64,
    )  # fmt: skip
