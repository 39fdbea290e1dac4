"""The names and tags in the files: of each phase (label) and of each edge set (every
interface between two labels, every side of the image)."""

from __future__ import annotations

import numpy as np

from .._mesh import BORDER, INTERFACE, SIDE_NAMES, Mesh

__all__ = [
    "edge_set_index",
    "edge_sets",
    "label_name",
    "label_value",
    "named_phases",
    "set_base",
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


def edge_set_index(mesh: Mesh, names: dict[int, str], custom: bool = False):
    """(name, edge indices, (a, b)) of every edge set, in the order of `edge_sets`; (a, b)
    are the two labels of an interface (a < b), None for a side of the image."""
    out = []
    iface = mesh.edge_kind == INTERFACE
    if iface.any():
        pp = np.sort(mesh.edge_phase[iface], axis=1)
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
    for code in (3, 1, 2, 0):  # left, right, bottom, top
        sel = np.flatnonzero((mesh.edge_kind == BORDER) & (mesh.edge_side == code))
        if len(sel):
            out.append((SIDE_NAMES[code], sel, None))
    return out


def set_base(n_labels: int) -> int:
    """Tags of the edge sets start here: 100 (sides 100-103, interfaces 200 + k), or the next
    power of ten above the label tags when there are 100 labels or more."""
    return 100 if n_labels < 100 else 10 ** (len(str(n_labels)) + 1)


def tag_of_set(name: str, k: int, base: int = 100) -> int:
    """Physical tag (and Medit reference) of an edge set: base + side, or 2·base + k."""
    return base + SIDE_NAMES.index(name) if name in SIDE_NAMES else 2 * base + k
