"""The names and tags in the files: of each phase (label) and of each edge set (every
interface between two labels, every side of the image) or, for a volume, of each face set
(every interface, every side of the box)."""

from __future__ import annotations

import numpy as np

from .._mesh import BORDER, INTERFACE, SIDE_NAMES, Mesh, VolumeMesh

__all__ = [
    "VOLUME_SIDE_NAMES",
    "check_sidecar_name",
    "edge_set_index",
    "edge_sets",
    "face_set_index",
    "label_name",
    "label_value",
    "named_phases",
    "set_base",
    "sidecar_reference",
    "tag_of_set",
]


def label_name(p: int) -> str:
    """Default name of label p: ``label_7``, ``label_m3`` for -3 (a word every format takes)."""
    return f"label_{p}" if p >= 0 else f"label_m{-p}"


def label_value(name: str):
    """The label value a default name stands for, or None."""
    if not name.startswith("label_"):
        return None
    v = name[6:]
    neg = v.startswith("m")
    v = v[1:] if neg else v
    return (-int(v) if neg else int(v)) if v.isdigit() else None


def named_phases(mesh: Mesh, phase_names: dict | None) -> dict[int, str]:
    phases = [int(p) for p in np.unique(mesh.phase)]
    binary = set(phases) <= {0, 1}
    default = {0: "complement", 1: "object"} if binary else {}
    names = {p: default.get(p, label_name(p)) for p in phases}
    if phase_names:
        for k, v in phase_names.items():
            if not str(v).strip() or any(c.isspace() for c in str(v)):
                raise ValueError(f"phase name {v!r} must be a non-empty word with no spaces")
            names[int(k)] = str(v)
    if len(set(names.values())) != len(names):
        raise ValueError(f"phase names must differ, got {names}")
    return names


def edge_sets(mesh: Mesh, names: dict[int, str], custom: bool = False):
    """(name, edges) for every interface between two labels and every side of the image.

    One interface is ``interface``; several are ``interface_<a>_<b>`` after the label values
    (or after the names given for them).
    """
    return [(name, mesh.edges[idx]) for name, idx, _ in edge_set_index(mesh, names, custom)]


#: The names of the six sides of a volume's box in the files, by side code of
#: ``VolumeMesh.face_side`` (``BOX_SIDE_NAMES``: plane low, plane high, row low, row high, col
#: low, col high), after the files' frame x = col, y = R − row, z = plane: ``bottom`` z = 0
#: (plane 0), ``top`` the last plane, ``back`` y = R·dy (row 0), ``front`` y = 0 (the last
#: row), ``left`` x = 0 (column 0), ``right`` the last column: x to the right, z up, y away
#: from the viewer.
VOLUME_SIDE_NAMES = ("bottom", "top", "back", "front", "left", "right")


def edge_set_index(mesh: Mesh, names: dict[int, str], custom: bool = False):
    """(name, edge indices, (a, b)) of every edge set, in the order of `edge_sets`; (a, b)
    are the two labels of an interface (a < b), None for a side of the image."""
    out = _interfaces(mesh.edge_kind, mesh.edge_phase, names, custom)
    for code in (3, 1, 2, 0):  # left, right, bottom, top
        sel = np.flatnonzero((mesh.edge_kind == BORDER) & (mesh.edge_side == code))
        if len(sel):
            out.append((SIDE_NAMES[code], sel, None))
    return out


def face_set_index(mesh: VolumeMesh, names: dict[int, str], custom: bool = False):
    """(name, face indices, (a, b)) of every face set of a volume mesh: each interface between
    labels a < b (named as `edge_set_index` names them), then each side of the box in the
    order of `VOLUME_SIDE_NAMES` (pair None); face indices in increasing order."""
    out = _interfaces(mesh.face_kind, mesh.face_phase, names, custom)
    for code, name in enumerate(VOLUME_SIDE_NAMES):
        sel = np.flatnonzero((mesh.face_kind == BORDER) & (mesh.face_side == code))
        if len(sel):
            out.append((name, sel, None))
    return out


def _interfaces(kind, pair_phase, names: dict[int, str], custom: bool):
    """(name, indices, (a, b)) of each interface: the elements of `kind` INTERFACE grouped by
    their two labels (`pair_phase`, sorted), pairs in increasing order."""
    out = []
    iface = kind == INTERFACE
    if iface.any():
        pp = np.sort(pair_phase[iface], axis=1)
        keys, inv = np.unique(pp, axis=0, return_inverse=True)
        inv = inv.ravel()
        order = np.argsort(inv, kind="stable")
        bounds = np.searchsorted(inv[order], np.arange(len(keys) + 1))
        idx = np.flatnonzero(iface)
        binary = set(names) <= {0, 1}
        for k, (a, b) in enumerate(keys):
            sel = idx[order[bounds[k] : bounds[k + 1]]]
            if len(keys) == 1:
                label = "interface"
            elif custom or binary:
                label = f"interface_{names.get(int(a), a)}_{names.get(int(b), b)}"
            else:
                label = "interface_" + "_".join(
                    (str(v) if v >= 0 else f"m{-v}") for v in (int(a), int(b))
                )
            out.append((label, sel, (int(a), int(b))))
    return out


def set_base(n_labels: int) -> int:
    """Tags of the edge sets start here: 100 (sides 100-103, interfaces 200 + k), or the next
    power of ten above the label tags when there are 100 labels or more."""
    return 100 if n_labels < 100 else 10 ** (len(str(n_labels)) + 1)


def tag_of_set(name: str, k: int, base: int = 100, sides=SIDE_NAMES) -> int:
    """Physical tag (and Medit reference) of an edge set: base + side, or 2·base + k (`sides`:
    `VOLUME_SIDE_NAMES` for the face sets of a volume)."""
    return base + sides.index(name) if name in sides else 2 * base + k


def sidecar_reference(name: str) -> str:
    """How a file names the sidecar `name` beside it (the ``.h5`` of an ``.xdmf``): `name`
    itself, or ``./name`` when it begins or ends with white space, which the readers of an
    XDMF ``DataItem`` (morphomesh's, meshio's, dolfinx's) strip from its text."""
    return f"./{name}" if name != name.strip() else name


def check_sidecar_name(path) -> None:
    """Raise ValueError if the sidecar file `path` cannot be named from its file: a ``:``
    separates the file from the dataset in an XDMF ``DataItem`` (``a.h5:/mesh/geometry``),
    and no reader takes one in the file's name."""
    from pathlib import Path

    name = Path(path).name
    if ":" in name:
        raise ValueError(
            f"{name}: an XDMF file names its HDF5 data as FILE:/DATASET, so the name of {path} "
            "cannot hold a ':' (choose another name)"
        )
