"""Abaqus (and CalculiX) input files: nodes, triangles with one element set per phase, node
sets and element-based surfaces per edge set, partner-ordered node sets and, on request,
``*EQUATION`` constraints of a periodic mesh; for a volume, ``C3D4`` tetrahedra with an
element set per label and a node set and element-based surfaces per face set; and reading them
back."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .._mesh import Mesh, VolumeMesh
from ._frame import check_pixel_size, mesh_from_sets, physical_xy
from ._names import edge_set_index, label_value, named_phases
from ._pairs import periodic_links
from ._tetra import (
    ABAQUS_FACES,
    VolumeFile,
    face_elements,
    side_codes,
    volume_file,
    volume_from_file,
)

__all__ = [
    "TETRAHEDRA",
    "TRIANGLES",
    "abaqus_float",
    "abaqus_mesh",
    "abaqus_volume",
    "read",
    "read_abaqus",
    "write_abaqus",
    "write_abaqus_volume",
    "writer",
]

#: The triangle element types written (``abaqus_element``).
TRIANGLES = ("CPS3", "CPE3", "CAX3", "DC2D3", "S3", "STRI3")

#: The tetrahedron element types written for a `VolumeMesh` (``abaqus_element``; C3D4 the
#: default, DC3D4 for heat transfer in Abaqus: CalculiX runs heat transfer on C3D4).
TETRAHEDRA = ("C3D4", "DC3D4")

#: Abaqus and CalculiX read at most 20 characters of a number (and 16 entries of a set line:
#: 8 keep lines short).
_ABAQUS_NUMBER_WIDTH = 20
_ABAQUS_PER_LINE = 8
_ABAQUS_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,79}\Z")


#: Nodes of the element types read from Abaqus files (3-node triangles, 2-node lines).
_ABAQUS_NODES = (
    {t: 3 for t in TRIANGLES}
    | {t: 3 for t in ("S3R", "S3RS", "CPS3T", "CPE3T", "CAX3T", "DS3", "M3D3", "R3D3")}
    | {t: 2 for t in ("T2D2", "T2D2H", "T3D2", "T3D2H", "B21", "B21H", "B31", "B31H")}
    | {t: 4 for t in ("C3D4", "DC3D4", "C3D4H", "C3D4T")}
)


def abaqus_float(x: float) -> str:
    """`x` in at most 20 characters, exactly whenever 20 characters can hold it.

    The shortest text that reads back to the same double (Python's repr, or the same digits in
    exponent notation, whichever is shorter), the exponent unpadded (``1.5e-5``). Only numbers
    that need 17 significant digits *and* an exponent or leading zeros (under about 0.01, or
    over 1e16) do not fit; they keep the 16 digits that do, a relative change under 1e-15
    (15 digits and 1e-14 with a minus sign or a two-digit exponent). Coordinates are >= 0.
    """
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"cannot write {x} to an Abaqus file")

    def unpadded(text):
        mant, e, exp = text.partition("e")
        return f"{mant}e{int(exp)}" if e else text

    text = min(
        unpadded(repr(x)),
        unpadded(np.format_float_scientific(x, unique=True, trim="0")),
        key=len,
    )
    digits = 16
    while len(text) > _ABAQUS_NUMBER_WIDTH:
        text = unpadded(np.format_float_scientific(x, precision=digits - 1, unique=False))
        digits -= 1
    return text


def _adjacent_faces(mesh: Mesh, edge_idx: np.ndarray, side_phase) -> tuple:
    """(triangle, face) on one side of each edge in `edge_idx`: the triangle that has the edge
    and, for an interface, the phase `side_phase`; face k is the triangle's edge from node k to
    node k + 1 (Abaqus face S(k+1) of a 3-node triangle)."""
    tri = mesh.triangles
    n = max(mesh.n_points, 1)
    a, b = tri, np.roll(tri, -1, axis=1)  # face k: nodes k -> k + 1
    keys = (np.minimum(a, b) * n + np.maximum(a, b)).ravel()
    order = np.argsort(keys, kind="stable")
    e = mesh.edges[edge_idx]
    want = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])
    lo = np.searchsorted(keys, want, side="left", sorter=order)
    hi = np.searchsorted(keys, want, side="right", sorter=order)
    if not ((hi - lo >= 1) & (hi - lo <= 2)).all():
        raise ValueError("the mesh's edge sets are not edges of its triangles")
    first = order[lo]
    second = order[np.minimum(lo + 1, len(order) - 1)]
    if side_phase is None:
        pick = first
    else:
        t1, t2 = first // 3, second // 3
        ok1 = mesh.phase[t1] == side_phase
        ok2 = (hi - lo == 2) & (mesh.phase[t2] == side_phase)
        if not (ok1 | ok2).all():
            raise ValueError(f"an interface edge has no triangle of label {side_phase}")
        pick = np.where(ok1, first, second)
    return pick // 3, pick % 3


def writer(mesh: Mesh | VolumeMesh, options):
    """The `MeshFormat` writer of ``.inp`` files (see `write_abaqus`, `write_abaqus_volume`):
    the pixel or voxel size, the names and the periodic pairs checked before any file
    exists."""
    if isinstance(mesh, VolumeMesh):
        vf = volume_file(mesh, options.voxel_size, options.phase_names)
        surfaces = _volume_surfaces(vf)
        _check_volume_names(vf, surfaces)
        element = options.element(mesh)

        def write_volume(tmp: Path, path: Path) -> None:
            write_abaqus_volume(tmp, vf, element, surfaces)

        return write_volume
    check_pixel_size(options.pixel_size)
    named_phases(mesh, options.phase_names)
    periodic_links(mesh)

    def write(tmp: Path, path: Path) -> None:
        write_abaqus(
            tmp, mesh, options.pixel_size, options.phase_names, options.element(mesh),
            options.periodic_constraints,
        )  # fmt: skip

    return write


def read(path: Path, s: float, label_of: dict, voxel_size=None) -> Mesh | VolumeMesh:
    """The mesh of an Abaqus file (see `abaqus_mesh`), a `VolumeMesh` if it holds
    tetrahedra (`voxel_size` (dz, dy, dx), default s along every axis)."""
    parsed = read_abaqus(path)
    if any(_ABAQUS_NODES[t] == 4 for t in parsed[3].values()):
        xyz, tet, phase, faces, set_names = abaqus_volume(path, label_of, parsed)
        vs = voxel_size if voxel_size is not None else (s, s, s)
        return volume_from_file(path, vs, xyz, tet, phase, faces, side_codes(set_names))
    return mesh_from_sets(path, s, *abaqus_mesh(path, label_of, parsed))


def _abaqus_lines(values, fmt=str) -> list[str]:
    v = [fmt(x) for x in values]
    return [", ".join(v[i : i + _ABAQUS_PER_LINE]) for i in range(0, len(v), _ABAQUS_PER_LINE)]


def write_abaqus(
    path: Path,
    mesh: Mesh,
    pixel_size: float,
    phase_names: dict | None,
    element: str,
    periodic_constraints: str | None = None,
) -> None:
    """Abaqus input a solver runs: nodes, the triangles (one element set per phase), and for
    every side and interface a node set and element-based surfaces (no line elements).

    A side ``left`` is ``*NSET left`` and ``*SURFACE left`` (the faces of the triangles along
    it). An interface between labels a < b (named ``interface`` or ``interface_<a>_<b>``) is
    a node set of that name, ``*SURFACE <name>`` on the side of a (the faces of a's
    triangles) and ``*SURFACE <name>_B`` on the side of b. A surface lists its faces through
    element sets ``<surface>_S1``, ``_S2``, ``_S3`` (faces 1-2, 2-3, 3-1 of the triangle).

    A periodic mesh also gets partner-ordered node sets (``UNSORTED``, so Abaqus keeps the
    order): ``periodic_left`` and ``periodic_right``, the i-th node of one at the same y as the
    i-th of the other, and ``periodic_bottom`` and ``periodic_top``, at the same x, ordered as
    ``Mesh.periodic_pairs``; the four corners are left out of them and get one-node sets
    ``bottom_left``, ``bottom_right``, ``top_right``, ``top_left``. The side sets ``left``,
    ``right``, ... stay as they are (sorted, corners included): they are the sides for
    boundary conditions, and a set may not be both (Abaqus names ignore case, so ``LEFT`` is
    ``left``). Without the corners, Abaqus's set-form ``*EQUATION`` (``periodic_right, 11, 1.,
    periodic_left, 11, -1., ref_x, 11, -1.``) ties every node at most once; the corners need
    three equations of their own (a corner in two side equations would be tied twice, which
    CalculiX and Abaqus reject).

    `periodic_constraints` ('temperature': DOF 11; 'displacement': DOFs 1 and 2) writes these
    equations node by node (CalculiX reads no set-form equations), through two reference nodes
    outside the mesh, ``ref_x`` (number n + 1) and ``ref_y`` (n + 2), which no element uses::

        u(right) - u(left) - u(ref_x) = 0          u(top) - u(bottom) - u(ref_y) = 0
        u(bottom_right) - u(bottom_left) - u(ref_x) = 0
        u(top_left) - u(bottom_left) - u(ref_y) = 0
        u(top_right) - u(bottom_left) - u(ref_x) - u(ref_y) = 0

    The first node of each equation (a right, top or corner node other than ``bottom_left``)
    is the dependent one; each is dependent once, and no dependent node appears in another
    equation. Prescribe the jumps: a macroscopic gradient G (strain E) is ``ref_x`` = W·G_x and
    ``ref_y`` = H·G_y (``ref_x`` DOFs 1, 2 = W·(E_xx, E_yx), ``ref_y`` = H·(E_xy, E_yy)), W and
    H the cell's width and height; fix ``bottom_left`` (the field is defined up to a constant,
    or a translation). The mean flux (stress) over the cell is then K G (C E): in CalculiX
    from ``*EL PRINT`` of HFL (S) and EVOL, which the tests compare with `homogenize`. (The
    reactions at ``ref_x`` and ``ref_y`` would be the fluxes through the right and top sides in
    Abaqus; CalculiX 2.20 prints 0 there, as it counts no constraint forces at a node of no
    element.)
    """
    s = check_pixel_size(pixel_size)
    names = named_phases(mesh, phase_names)
    sets = edge_set_index(mesh, names, custom=bool(phase_names))
    elem_id, surfaces = _numbered(mesh, names, sets)
    _check_abaqus_names(names, sets, surfaces)
    xy = physical_xy(mesh, s)
    out = _heading_and_nodes(mesh, element, s, xy)
    tri = mesh.triangles + 1
    for p in sorted(names):
        sel = np.flatnonzero(mesh.phase == p)
        out.append(f"*ELEMENT, TYPE={element}, ELSET={names[p]}")
        rows = np.c_[elem_id[sel], tri[sel]]
        rows = rows[np.argsort(rows[:, 0])]
        out += [f"{e}, {a}, {b}, {c}" for e, a, b, c in rows.tolist()]
    for name, idx, _ in sets:
        out.append(f"*NSET, NSET={name}")
        out += _abaqus_lines((np.unique(mesh.edges[idx]) + 1).tolist())
    links = periodic_links(mesh)
    if links is not None:
        out += _abaqus_periodic(links, xy, periodic_constraints)
    for sname, faces in surfaces:
        for k in range(3):
            if len(faces[k]):
                out.append(f"*ELSET, ELSET={sname}_S{k + 1}")
                out += _abaqus_lines(faces[k].tolist())
        out.append(f"*SURFACE, NAME={sname}, TYPE=ELEMENT")
        out += [f"{sname}_S{k + 1}, S{k + 1}" for k in range(3) if len(faces[k])]
    path.write_text("\n".join(out) + "\n")


def _numbered(mesh: Mesh, names: dict, sets: list):
    """Element numbers (the triangles phase by phase, label values in order, from 1) and the
    element-based surfaces: [(surface name, {face k: element numbers})], an interface's on the
    side of its first label, then ``<name>_B`` on the other side."""
    order = np.concatenate([np.flatnonzero(mesh.phase == p) for p in sorted(names)])
    elem_id = np.empty(len(order), np.int64)
    elem_id[order] = np.arange(1, len(order) + 1)
    surfaces = []
    for name, idx, pair in sets:
        sides = [(name, None)] if pair is None else [(name, pair[0]), (f"{name}_B", pair[1])]
        for sname, ph in sides:
            t, f = _adjacent_faces(mesh, idx, ph)
            surfaces.append((sname, {k: np.sort(elem_id[t[f == k]]) for k in range(3)}))
    return elem_id, surfaces


def check_abaqus_phase_names(phase_names: dict | None) -> None:
    """Raise ValueError unless every name in `phase_names` (label -> name) is an Abaqus name
    and they differ whatever their case: what `write_abaqus` checks of them, without a mesh
    (the command line checks it before it meshes)."""
    names = [str(nm) for nm in (phase_names or {}).values()]
    _check_identifiers(names, names)


def _check_abaqus_names(names: dict, sets: list, surfaces: list) -> None:
    """Raise ValueError unless every set and surface name is an Abaqus name, and the element
    sets differ whatever their case."""
    elsets = [names[p] for p in sorted(names)]
    elsets += [f"{sn}_S{k + 1}" for sn, faces in surfaces for k in range(3) if len(faces[k])]
    every = elsets + [nm for nm, _, _ in sets] + [sn for sn, _ in surfaces]
    _check_identifiers(every, elsets)


def _check_identifiers(every: list, elsets: list) -> None:
    bad = [nm for nm in every if not _ABAQUS_NAME.match(nm)]
    if bad:
        raise ValueError(
            f"Abaqus names must start with a letter and hold up to 80 letters, digits or "
            f"underscores; {bad[0]!r} does not (choose other phase_names)"
        )
    folded = [nm.upper() for nm in elsets]  # Abaqus names ignore case
    if len(set(folded)) != len(folded):
        dup = sorted({nm for nm in elsets if folded.count(nm.upper()) > 1})
        raise ValueError(f"Abaqus names ignore case: element sets {dup} would be the same")


def _heading_and_nodes(mesh: Mesh, element: str, s: float, xy: np.ndarray) -> list[str]:
    """The file's first lines: its heading, then every node in physical units."""
    from .._version import __version__

    out = [
        "*HEADING",
        f"morphomesh {__version__}: {mesh.n_points} nodes, {mesh.n_triangles} {element} "
        f"triangles, pixel size {s!r}",
        "** Phases: one element set each (give each a *SOLID SECTION).",
        "** Sides and interfaces: a node set and an element-based surface each; the surface",
        "** of an interface lies on its first label's side, <name>_B on the other side.",
        "*NODE",
    ]
    out += [f"{i}, {abaqus_float(x)}, {abaqus_float(y)}" for i, (x, y) in enumerate(xy.tolist(), 1)]
    return out


def _abaqus_periodic(links, xy: np.ndarray, constraints: str | None) -> list[str]:
    """The partner-ordered node sets of a periodic mesh and, with `constraints`, the reference
    nodes and the ``*EQUATION`` constraints (see `write_abaqus`)."""
    lr, bt, corners = links
    corner_nodes = set(corners.values())
    lr = lr[~np.isin(lr, list(corner_nodes)).any(axis=1)] + 1
    bt = bt[~np.isin(bt, list(corner_nodes)).any(axis=1)] + 1
    c = {k: v + 1 for k, v in corners.items()}
    out = [
        "** Periodic mesh: node sets in partner order (corners excluded, UNSORTED keeps the",
        "** order): the i-th node of periodic_left (periodic_bottom) is the partner of the",
        "** i-th node of periodic_right (periodic_top); the corners are one-node sets.",
    ]
    named = [
        ("periodic_left", lr[:, 0]),
        ("periodic_right", lr[:, 1]),
        ("periodic_bottom", bt[:, 0]),
        ("periodic_top", bt[:, 1]),
    ]
    for name, nodes in named:
        out.append(f"*NSET, NSET={name}, UNSORTED")
        out += _abaqus_lines(nodes.tolist())
    for name, node in c.items():
        out += [f"*NSET, NSET={name}", str(node)]
    if constraints is None:
        return out
    n = len(xy)
    width, height = xy[:, 0].max(), xy[:, 1].max()
    ref_x, ref_y = n + 1, n + 2
    out += [
        "** Periodic constraints: u(right) - u(left) = u(ref_x), u(top) - u(bottom) = u(ref_y);",
        "** prescribe ref_x = W G_x and ref_y = H G_y, fix bottom_left (see the docs).",
        "*NODE",
        f"{ref_x}, {abaqus_float(1.25 * width)}, {abaqus_float(0.5 * height)}",
        f"{ref_y}, {abaqus_float(0.5 * width)}, {abaqus_float(1.25 * height)}",
        "*NSET, NSET=ref_x",
        str(ref_x),
        "*NSET, NSET=ref_y",
        str(ref_y),
    ]
    bl = c["bottom_left"]
    terms = (
        [(r, [(l_, -1.0), (ref_x, -1.0)]) for l_, r in lr.tolist()]
        + [(t, [(b, -1.0), (ref_y, -1.0)]) for b, t in bt.tolist()]
        + [
            (c["bottom_right"], [(bl, -1.0), (ref_x, -1.0)]),
            (c["top_left"], [(bl, -1.0), (ref_y, -1.0)]),
            (c["top_right"], [(bl, -1.0), (ref_x, -1.0), (ref_y, -1.0)]),
        ]
    )
    dofs = (11,) if constraints == "temperature" else (1, 2)
    out.append("*EQUATION")
    for dof in dofs:
        for dependent, others in terms:
            out.append(str(1 + len(others)))
            out.append(
                ", ".join(
                    [f"{dependent}, {dof}, 1."] + [f"{node}, {dof}, {a:.1f}" for node, a in others]
                )
            )
    return out


def _volume_surfaces(vf: VolumeFile) -> list:
    """The element-based surfaces of a volume: [(surface name, face set name, (K,) element
    numbers, (K,) face numbers 1..4)], each interface on the side of its first label, then
    ``<name>_B`` on the side of the second, each box side on the inside; faces in the mesh's
    order."""
    t, k = face_elements(vf.tetrahedra, vf.faces, len(vf.xyz))
    out = []
    for name, _, idx, pair in vf.sets:
        tt, kk = t[idx], k[idx]
        if pair is None:
            if (tt[:, 1] >= 0).any():
                raise ValueError(f"a face of the box side {name} lies between two tetrahedra")
            out.append((name, name, tt[:, 0] + 1, kk[:, 0] + 1))
            continue
        ph = np.where(tt >= 0, vf.phase[np.maximum(tt, 0)], np.iinfo(np.int64).min)
        for sname, label in ((name, pair[0]), (f"{name}_B", pair[1])):
            on = ph == label
            if not on.any(axis=1).all():
                raise ValueError(f"a face of {name} has no tetrahedron of label {label}")
            col = np.argmax(on, axis=1)
            rows = np.arange(len(idx))
            out.append((sname, name, tt[rows, col] + 1, kk[rows, col] + 1))
    return out


def _check_volume_names(vf: VolumeFile, surfaces: list) -> None:
    """Raise ValueError unless every set and surface name of a volume is an Abaqus name, each
    kind distinct whatever the case."""
    elsets = [name for _, name in vf.labels.values()]
    nsets = [name for name, *_ in vf.sets]
    snames = [sname for sname, *_ in surfaces]
    bad = [nm for nm in elsets + nsets + snames if not _ABAQUS_NAME.match(nm)]
    if bad:
        raise ValueError(
            f"Abaqus names must start with a letter and hold up to 80 letters, digits or "
            f"underscores; {bad[0]!r} does not (choose other phase_names)"
        )
    for what, group in (("element sets", elsets), ("surfaces", snames)):
        folded = [nm.upper() for nm in group]
        if len(set(folded)) != len(folded):
            dup = sorted({nm for nm in group if folded.count(nm.upper()) > 1})
            raise ValueError(f"Abaqus names ignore case: {what} {dup} would be the same")


def write_abaqus_volume(path: Path, vf: VolumeFile, element: str, surfaces: list) -> None:
    """Abaqus input of a volume that CalculiX runs as written (plus materials, sections and a
    step): the nodes (x, y, z), the tetrahedra (``C3D4``, numbered 1..M in the mesh's order,
    each positively oriented), an element set per label, and per face set (each interface
    between labels a < b, each box side) a node set and an element-based surface of the
    tetrahedron faces on it (``S1`` = nodes 1-2-3, ``S2`` = 1-4-2, ``S3`` = 2-4-3,
    ``S4`` = 3-4-1): an interface's on the side of a, ``<name>_B`` on the side of b."""
    from .._version import __version__

    dz, dy, dx = vf.voxel_size
    out = [
        "*HEADING",
        f"morphomesh {__version__}: {len(vf.xyz)} nodes, {len(vf.tetrahedra)} {element} "
        f"tetrahedra, voxel size (dz, dy, dx) = ({dz!r}, {dy!r}, {dx!r})",
        "** Labels: one element set each (give each a *SOLID SECTION).",
        "** Box sides and interfaces: a node set and an element-based surface each; the",
        "** surface of an interface lies on its first label's side, <name>_B on the other.",
        "*NODE",
    ]
    out += [
        f"{i}, {abaqus_float(x)}, {abaqus_float(y)}, {abaqus_float(z)}"
        for i, (x, y, z) in enumerate(vf.xyz.tolist(), 1)
    ]
    out.append(f"*ELEMENT, TYPE={element}")
    rows = np.c_[np.arange(1, len(vf.tetrahedra) + 1), vf.tetrahedra + 1]
    out += [", ".join(map(str, r)) for r in rows.tolist()]
    for p, (_, name) in vf.labels.items():
        out.append(f"*ELSET, ELSET={name}")
        out += _abaqus_lines((np.flatnonzero(vf.phase == p) + 1).tolist())
    for name, _, idx, _ in vf.sets:
        out.append(f"*NSET, NSET={name}")
        out += _abaqus_lines((np.unique(vf.faces[idx]) + 1).tolist())
    for sname, _, elems, faces in surfaces:
        out.append(f"*SURFACE, NAME={sname}, TYPE=ELEMENT")
        out += [f"{e}, S{k}" for e, k in zip(elems.tolist(), faces.tolist(), strict=True)]
    path.write_text("\n".join(out) + "\n")


def abaqus_volume(path: Path, label_of: dict, parsed=None):
    """(xyz, tetrahedra, phase, faces, face set name of each face) of an Abaqus file of
    tetrahedra: the labels from the element sets named after them, the faces from the
    element-based surfaces (an interface's ``<name>_B`` is the same faces, passed over), each
    triangle in the node order of its element face."""
    node_id, xyz, elements, etype, elsets, surfaces, spelled, _ = parsed or read_abaqus(path)
    tet_ids = sorted(e for e, t in etype.items() if _ABAQUS_NODES[t] == 4)
    used = {n for e in tet_ids for n in elements[e]}
    keep = [k for k, n in enumerate(node_id) if n in used]
    node_id, xyz = [node_id[k] for k in keep], xyz[keep]
    index = {n: i for i, n in enumerate(node_id)}
    upper_label = {str(k).upper(): v for k, v in label_of.items()}
    phase_of = {}
    for name, ids in elsets.items():
        v = upper_label.get(name, label_value(spelled[name]))
        if v is not None:
            phase_of.update((e, int(v)) for e in ids if e in etype and _ABAQUS_NODES[etype[e]] == 4)
    if len(phase_of) != len(tet_ids):
        raise ValueError(
            f"{path}: {len(tet_ids) - len(phase_of)} tetrahedra are in no label element set; "
            "pass the phase_names it was written with"
        )
    tet = np.array([[index[n] for n in elements[e]] for e in tet_ids], np.int64).reshape(-1, 4)
    phase = np.array([phase_of[e] for e in tet_ids], np.int64)
    row = {e: i for i, e in enumerate(tet_ids)}
    faces, set_names = [], []
    for name, members in surfaces.items():
        if name.endswith("_B") and name[:-2] in surfaces:
            continue  # the other side of an interface: the same faces
        for e, k in members:
            if e not in row:
                raise ValueError(f"{path}: surface {spelled[name]} names element {e}, no C3D4")
            faces.append(tet[row[e], ABAQUS_FACES[k - 1]])
            set_names.append(spelled[name])
    faces = np.array(faces, np.int64).reshape(-1, 3)
    return xyz, tet, phase, faces, set_names


def _abaqus_params(line: str) -> tuple[str, dict]:
    head, *rest = line[1:].split(",")
    params = {}
    for r in rest:
        k, _, v = r.partition("=")
        params[k.strip().upper()] = v.strip()
    return head.strip().upper(), params


def read_abaqus(path: Path):
    """Nodes, elements, element sets and element-based surfaces of an Abaqus input file.

    Returns (node numbers, (n, 3) coordinates (z = 0 for 2D nodes), elements {number: node
    numbers}, element type {number: type},
    element sets {NAME: [numbers]}, surfaces {NAME: [(element, face 1-3)]}, the names as
    written {NAME: name}, node sets {NAME: [node numbers in the file's order]}). Names are
    compared upper-case, as Abaqus does.
    """
    node_id, xy = [], []
    elements, etype = {}, {}
    elsets: dict[str, list[int]] = {}
    nsets: dict[str, list[int]] = {}
    surfaces: dict[str, list[tuple]] = {}
    spelled = {}
    mode, params, current, generate = None, {}, None, False
    with open(path) as f:
        for lineno, raw in enumerate(f, 1):
            line = raw.strip()
            if not line or line.startswith("**"):
                continue
            if line.startswith("*"):
                mode, params = _abaqus_params(line)
                generate = "GENERATE" in params
                if mode == "ELEMENT":
                    current = params.get("TYPE", "").upper()
                    if current not in _ABAQUS_NODES:
                        raise ValueError(f"{path}:{lineno}: element type {current} not read")
                    name = params.get("ELSET")
                    if name:
                        spelled.setdefault(name.upper(), name)
                        elsets.setdefault(name.upper(), [])
                elif mode == "ELSET":
                    name = params["ELSET"]
                    spelled.setdefault(name.upper(), name)
                    elsets.setdefault(name.upper(), [])
                elif mode == "NSET":
                    nsets.setdefault(params["NSET"].upper(), [])
                elif mode == "SURFACE":
                    if params.get("TYPE", "ELEMENT").upper() != "ELEMENT":
                        mode = None  # node-based surfaces: the node sets say the same
                    else:
                        name = params["NAME"]
                        spelled.setdefault(name.upper(), name)
                        surfaces.setdefault(name.upper(), [])
                continue
            fields = [v.strip() for v in line.split(",") if v.strip()]
            if mode == "NODE":
                node_id.append(int(fields[0]))
                c = [float(v) for v in fields[1:4]]
                xy.append(c + [0.0] * (3 - len(c)))
            elif mode == "ELEMENT":
                v = [int(x) for x in fields]
                n = _ABAQUS_NODES[current]
                if len(v) != n + 1:
                    raise ValueError(f"{path}:{lineno}: {current} needs {n} nodes")
                elements[v[0]], etype[v[0]] = v[1:], current
                if params.get("ELSET"):
                    elsets[params["ELSET"].upper()].append(v[0])
            elif mode in ("ELSET", "NSET"):  # members, ranges, or the members of other sets
                sets = elsets if mode == "ELSET" else nsets
                target = sets[params[mode].upper()]
                if generate:
                    a, b, *step = (int(x) for x in fields)
                    target.extend(range(a, b + 1, step[0] if step else 1))
                else:
                    for x in fields:
                        if x.lstrip("-").isdigit():
                            target.append(int(x))
                        else:
                            target.extend(sets.get(x.upper(), []))
            elif mode == "SURFACE":
                ref, face = fields[0], fields[1].upper() if len(fields) > 1 else ""
                k = int(face[1:]) if face[:1] == "S" and face[1:].isdigit() else 0
                if not 1 <= k <= 4:
                    raise ValueError(f"{path}:{lineno}: face {face!r} of an element not read")
                ids = [int(ref)] if ref.isdigit() else elsets.get(ref.upper())
                if ids is None:
                    raise ValueError(f"{path}:{lineno}: unknown element set {ref}")
                surfaces[params["NAME"].upper()].extend((e, k) for e in ids)
    if not node_id:
        raise ValueError(f"{path}: no *NODE")
    xy = np.asarray(xy, np.float64)
    return node_id, xy, elements, etype, elsets, surfaces, spelled, nsets


def abaqus_mesh(path: Path, label_of: dict, parsed=None):
    """(xy, triangles, phase, edges, edge set name of each edge, periodic pairs or None) of an
    Abaqus file: the phases from the element sets named after them, the edge sets from the
    surfaces (and from line elements, which files written before 0.2 have), the periodic pairs
    from the partner-ordered node sets. Nodes of no element (the reference nodes of periodic
    constraints) are left out."""
    node_id, xy, elements, etype, elsets, surfaces, spelled, nsets = parsed or read_abaqus(path)
    xy = xy[:, :2]
    used = {n for nodes in elements.values() for n in nodes}
    if len(used) < len(node_id):  # the reference nodes of periodic constraints, say
        keep = [k for k, n in enumerate(node_id) if n in used]
        node_id, xy = [node_id[k] for k in keep], xy[keep]
    index = {n: i for i, n in enumerate(node_id)}
    upper_label = {str(k).upper(): v for k, v in label_of.items()}
    tri_ids = sorted(e for e, t in etype.items() if _ABAQUS_NODES[t] == 3)
    phase_of = {}
    for name, ids in elsets.items():
        v = upper_label.get(name, label_value(spelled[name]))
        if v is None:
            continue
        for e in ids:
            if _ABAQUS_NODES[etype[e]] == 3:
                phase_of[e] = int(v)
    if len(phase_of) != len(tri_ids):
        raise ValueError(
            f"{path}: {len(tri_ids) - len(phase_of)} triangles are in no phase element set; "
            "pass the phase_names it was written with"
        )
    tri = np.array([[index[n] for n in elements[e]] for e in tri_ids], np.int64).reshape(-1, 3)
    phase = np.array([phase_of[e] for e in tri_ids], np.int64)
    edges, set_names = [], []
    for name, faces in surfaces.items():
        if name.endswith("_B") and name[:-2] in surfaces:
            continue  # the other side of an interface: the same edges
        for e, k in faces:
            nodes = elements[e]
            if k > 3:
                raise ValueError(f"{path}: surface {spelled[name]} has face S{k} of a triangle")
            edges.append((index[nodes[k - 1]], index[nodes[k % 3]]))
            set_names.append(spelled[name])
    for name, ids in elsets.items():  # line elements (files of morphomesh 0.1)
        for e in ids:
            if _ABAQUS_NODES[etype[e]] == 2:
                edges.append(tuple(index[n] for n in elements[e]))
                set_names.append(spelled[name])
    pairs = _abaqus_pairs(nsets, index)
    return xy, tri, phase, np.array(edges, np.int64).reshape(-1, 2), set_names, pairs


def _abaqus_pairs(nsets: dict, index: dict):
    """The periodic vertex pairs the partner-ordered node sets of `write_abaqus` hold (in
    vertex indices), None if the file has none of them."""
    sides = ("PERIODIC_LEFT", "PERIODIC_RIGHT", "PERIODIC_BOTTOM", "PERIODIC_TOP")
    corners = ("BOTTOM_LEFT", "BOTTOM_RIGHT", "TOP_RIGHT", "TOP_LEFT")
    present = [n in nsets for n in sides + corners]
    if not any(present[:4]):
        return None
    if not all(present):
        missing = [n.lower() for n, ok in zip(sides + corners, present, strict=True) if not ok]
        raise ValueError(f"periodic node sets incomplete: no {', '.join(missing)}")
    left, right, bottom, top = (nsets[n] for n in sides)
    if len(left) != len(right) or len(bottom) != len(top):
        raise ValueError(
            f"periodic node sets of different sizes: periodic_left {len(left)}, "
            f"periodic_right {len(right)}, periodic_bottom {len(bottom)}, periodic_top {len(top)}"
        )
    bl, br, tr, tl = (nsets[n][0] for n in corners)
    pairs = list(zip(left, right, strict=True)) + list(zip(bottom, top, strict=True))
    pairs += [(tl, tr), (bl, br), (bl, tl), (br, tr)]
    try:
        return np.array([[index[a], index[b]] for a, b in pairs], np.int64)
    except KeyError as exc:
        raise ValueError(f"periodic node sets name node {exc.args[0]}, of no element") from None
