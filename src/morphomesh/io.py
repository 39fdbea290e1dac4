"""Mesh files a solver reads as written, with phases and edge sets named, in physical units.

Coordinates are converted once, here: x = (col + 0.5)·s, y = (M − row − 0.5)·s, so the domain
is [0, N·s] × [0, M·s], upright, with triangles counter-clockwise; s is the pixel size.

Every format carries the phase of each triangle and the edge sets — each interface between two
phases, and each side of the image (``left``, ``right``, ``bottom``, ``top``) — under names a
solver can use for materials and boundary conditions:

======== ==================================================================================
``.msh`` Gmsh 2.2 (default) or 4.1: one physical surface per phase, one physical curve per
         edge set, named in ``$PhysicalNames``
``.vtu`` VTK: cell data ``tag``, ``phase`` and ``side`` (-1 on interfaces, -2 on triangles)
``.xdmf``XDMF + HDF5 (needs h5py), as dolfinx reads it: grid ``mesh`` holds the triangles
         with attributes ``cell_tags`` and ``phase``, grid ``facet_tags`` the side and
         interface lines with their tags; ``Information`` items name the tags
``.inp`` Abaqus: nodes, the triangles with one element set per phase, and per edge set a node
         set and an element-based surface (an interface's on the side of its first label,
         ``<name>_B`` on the other side); no line elements; plane stress ``CPS3`` by default
``.mesh``Medit: references = phase + 1 on triangles, edge set id on edges
======== ==================================================================================

A periodic mesh (``Mesh.periodic_pairs``) carries its vertex pairs in every format but Medit:
``$Periodic`` in Gmsh (``right`` a copy of ``left``, ``top`` of ``bottom``), field data
``periodic_pairs`` in VTU, a ``DataItem`` ``periodic_pairs`` of the XDMF domain, node sets in
partner order in Abaqus (and, on request, ``*EQUATION`` constraints); `read_mesh` gives them
back.

Writes are atomic: the file is written next to its destination under a temporary name, then
renamed, so an error midway leaves no partial file (see `atomic_output`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import secrets
import socket
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

import numpy as np

from ._mesh import BORDER, INTERFACE, SIDE_NAMES, Mesh

__all__ = [
    "FORMATS",
    "atomic_group",
    "atomic_output",
    "atomic_write_text",
    "check_destination",
    "mesh_files",
    "read_mesh",
    "remove_stale_temporaries",
    "to_meshio",
    "write_mesh",
]

#: Suffix -> meshio file format.
FORMATS = {".msh": "gmsh", ".vtu": "vtu", ".xdmf": "xdmf", ".inp": "abaqus", ".mesh": "medit"}
_ABAQUS_TRIANGLES = ("CPS3", "CPE3", "CAX3", "DC2D3", "S3", "STRI3")
_O_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


#: Temporary files are named ``.<name>.morphomesh-tmp-<host>-<pid>-<random><suffix>``, next
#: to their destination: a run that finds one whose process is gone (killed during a write)
#: removes it.
_TMP_MARK = ".morphomesh-tmp-"
_TMP_NAME = re.compile(r"^\..*\.morphomesh-tmp-(?P<host>[A-Za-z0-9]+)-(?P<pid>\d+)-[a-z0-9]{8}")
_HOST = re.sub(r"[^A-Za-z0-9]", "", socket.gethostname())[:24] or "host"
_CLEANED: set[str] = set()
_GROUP: ContextVar[list | None] = ContextVar("morphomesh_atomic_group", default=None)


def _process_started(pid: int) -> float | None:
    """When process `pid` started (seconds since the epoch), None if unknown; -1.0 if it is a
    zombie (dead, not yet reaped)."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            stat = f.read()
        with open("/proc/stat", "rb") as f:
            boot = next(int(ln.split()[1]) for ln in f if ln.startswith(b"btime"))
    except (OSError, StopIteration, ValueError, IndexError):
        return None
    fields = stat[stat.rindex(b")") + 2 :].split()  # fields 3, 4, ... of proc(5)
    if fields[0] in (b"Z", b"X"):
        return -1.0
    return boot + int(fields[19]) / os.sysconf("SC_CLK_TCK")


def _in_use(pid: int, mtime: float) -> bool:
    """True if process `pid` of this host may still be writing a file last modified at
    `mtime`: it is alive and started before that (a pid reused later does not count)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        pass
    except OSError:
        return True
    started = _process_started(pid)
    if started is None:
        return True
    return 0 <= started <= mtime + 2.0  # /proc/stat's boot time is whole seconds


def remove_stale_temporaries(folder) -> list[Path]:
    """Remove the temporary files of writes that were killed (by SIGKILL, a power cut…).

    A temporary file of `atomic_output` names the host and the process that made it; it is
    stale when that process (on this host) no longer runs, or started after the file was last
    written (its pid was reused). Files of other hosts (shared storage) are left alone.

    Returns
    -------
    list of Path
        The files removed.
    """
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(".") or _TMP_MARK not in entry.name:
            continue
        m = _TMP_NAME.match(entry.name)
        if m is None or m["host"] != _HOST:
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            if _in_use(int(m["pid"]), entry.stat(follow_symlinks=False).st_mtime):
                continue
            os.unlink(entry.path)
            removed.append(Path(entry.path))
        except OSError:  # gone meanwhile, or not ours to remove
            continue
    return removed


def _destination(path) -> tuple[Path, Path, int | None]:
    """(path, target, mode): the file `path` names after symbolic links, and the permission
    bits of an existing target (kept, like a plain open() does), else None.

    Raises OSError naming `path` when it cannot be a destination.
    """
    path = Path(path)
    target = Path(os.path.realpath(path))
    folder = target.parent
    shown = path.parent if target == path.absolute() else folder
    if not folder.is_dir():
        raise OSError(f"cannot write {path}: folder {shown} does not exist")
    if not os.access(folder, os.W_OK):
        raise OSError(f"cannot write {path}: folder {shown} is not writable")
    try:
        st = target.stat()
    except FileNotFoundError:
        return path, target, None
    except OSError as exc:
        raise OSError(f"cannot write {path}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise OSError(f"cannot write {path}: it is a folder")
    if not stat.S_ISREG(st.st_mode):
        raise OSError(f"cannot write {path}: it exists and is not a regular file")
    return path, target, stat.S_IMODE(st.st_mode)


def _create_temporary(path: Path, target: Path, suffix: str) -> tuple[Path, int]:
    """A new empty temporary file beside `target` and the mode a plain open() would give."""
    folder = target.parent
    key = str(folder)
    if key not in _CLEANED:
        remove_stale_temporaries(folder)
        _CLEANED.add(key)
    stem = target.name[:120]
    for _ in range(100):
        rand = "".join(secrets.choice("abcdefghijklmnopqrstuvwxyz0123456789") for _ in range(8))
        tmp = folder / f".{stem}{_TMP_MARK}{_HOST}-{os.getpid()}-{rand}{suffix}"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _O_CLOEXEC, 0o666)
        except FileExistsError:
            continue
        except OSError as exc:  # /proc, /sys, read-only or full file systems
            raise _named(exc, path, f"cannot create a file in {folder}") from None
        try:
            mode = stat.S_IMODE(os.fstat(fd).st_mode)  # 0o666 less the umask
        finally:
            os.close(fd)
        return tmp, mode
    raise FileExistsError(f"cannot write {path}: no free temporary name in {folder}")


def _named(exc: OSError, path, what: str = "") -> OSError:
    """`exc` re-raised about the destination `path`, not the temporary file."""
    reason = exc.strerror or str(exc)
    msg = f"cannot write {path}: " + (f"{what} ({reason})" if what else reason)
    try:
        return type(exc)(msg)
    except TypeError:
        return OSError(msg)


def _commit(tmp: Path, target: Path, mode: int, path) -> None:
    try:
        os.chmod(tmp, mode)  # the writer may have replaced the file (the .h5 of .xdmf)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except OSError as exc:
        raise _named(exc, path) from None


def _discard(tmp: Path) -> None:
    for p in (tmp, tmp.with_suffix(".h5")) if tmp.suffix == ".xdmf" else (tmp,):
        try:
            p.unlink()
        except FileNotFoundError:
            pass
        except OSError:
            pass


@contextmanager
def atomic_output(path, suffix: str = "") -> Iterator[Path]:
    """A temporary file next to `path`, renamed to `path` only if the block succeeds.

    On any error the temporary file is removed, so no partial output is ever left; a process
    killed during the write leaves a hidden ``.<name>.morphomesh-tmp-...`` file that the next
    write into that folder removes (see `remove_stale_temporaries`). The file gets the mode a
    plain ``open()`` gives (0o666 less the umask; an existing file keeps its mode), and a
    symbolic link is written through: the link stays, its target gets the content. Inside
    `atomic_group` the rename waits for the end of the group.

    Raises
    ------
    OSError
        The folder does not exist or is not writable, or the destination is a folder; the
        message names `path`, never the temporary file.
    """
    path, target, kept = _destination(path)
    tmp, mode = _create_temporary(path, target, suffix or target.suffix)
    try:
        yield tmp
    except BaseException:
        _discard(tmp)
        raise
    group = _GROUP.get()
    if group is not None:
        group.append((tmp, target, kept if kept is not None else mode, path))
        return
    try:
        _commit(tmp, target, kept if kept is not None else mode, path)
    finally:
        _discard(tmp)


@contextmanager
def atomic_group() -> Iterator[list[Path]]:
    """Files written in the block (through `atomic_output`, `write_mesh`, …) all appear at
    its end, or none does if it raises.

    Yields the list of the files written, filled when the block ends (a mesh's sidecar files,
    such as the ``.h5`` of an ``.xdmf``, included).
    """
    if _GROUP.get() is not None:  # nested: the outer group commits
        yield []
        return
    pending: list = []
    written: list[Path] = []
    token = _GROUP.set(pending)
    try:
        yield written
    except BaseException:
        for tmp, *_ in pending:
            _discard(tmp)
        raise
    finally:
        _GROUP.reset(token)
    try:
        for tmp, target, mode, path in pending:
            _commit(tmp, target, mode, path)
            written.append(Path(path))
    finally:
        for tmp, *_ in pending:
            _discard(tmp)


def check_destination(path) -> Path:
    """Raise OSError (naming `path`) unless a file can be written there now: the folder exists
    and takes a new file. Nothing is left behind. Returns the target after symbolic links."""
    path, target, _ = _destination(path)
    tmp, _ = _create_temporary(path, target, "")
    _discard(tmp)
    return target


def atomic_write_text(path, text: str) -> Path:
    """Write `text` to `path` atomically (see `atomic_output`)."""
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def mesh_files(path) -> list[Path]:
    """The files `write_mesh` writes for `path`: the file itself and its sidecars (the HDF5
    ``.h5`` of an ``.xdmf``)."""
    path = Path(path)
    if path.suffix.lower() != ".xdmf":
        return [path]
    if os.path.islink(path):  # the .xdmf names its .h5 relative to itself: beside the target
        return [path, Path(os.path.realpath(path)).with_suffix(".h5")]
    return [path, path.with_suffix(".h5")]


def _check_pixel_size(pixel_size) -> float:
    try:
        s = float(pixel_size)
    except (TypeError, ValueError):
        raise TypeError(f"pixel_size must be a number, got {pixel_size!r}") from None
    if not math.isfinite(s) or s <= 0:
        raise ValueError(f"pixel_size must be a finite number > 0, got {pixel_size}")
    return s


def _label_name(p: int) -> str:
    """Default name of label p: ``label_7``, ``label_m3`` for -3 (a word every format takes)."""
    return f"label_{p}" if p >= 0 else f"label_m{-p}"


def _label_value(name: str):
    """The label value a default name stands for, or None."""
    if not name.startswith("label_"):
        return None
    v = name[6:]
    neg = v.startswith("m")
    v = v[1:] if neg else v
    return (-int(v) if neg else int(v)) if v.isdigit() else None


def _names(mesh: Mesh, phase_names: dict | None) -> dict[int, str]:
    phases = [int(p) for p in np.unique(mesh.phase)]
    binary = set(phases) <= {0, 1}
    default = {0: "complement", 1: "object"} if binary else {}
    names = {p: default.get(p, _label_name(p)) for p in phases}
    if phase_names:
        for k, v in phase_names.items():
            if not str(v).strip() or any(c.isspace() for c in str(v)):
                raise ValueError(f"phase name {v!r} must be a non-empty word with no spaces")
            names[int(k)] = str(v)
    if len(set(names.values())) != len(names):
        raise ValueError(f"phase names must differ, got {names}")
    return names


def _edge_sets(mesh: Mesh, names: dict[int, str], custom: bool = False):
    """(name, edges) for every interface between two labels and every side of the image.

    One interface is ``interface``; several are ``interface_<a>_<b>`` after the label values
    (or after the names given for them).
    """
    return [(name, mesh.edges[idx]) for name, idx, _ in _edge_set_index(mesh, names, custom)]


def _edge_set_index(mesh: Mesh, names: dict[int, str], custom: bool = False):
    """(name, edge indices, (a, b)) of every edge set, in the order of `_edge_sets`; (a, b)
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


def _set_base(n_labels: int) -> int:
    """Tags of the edge sets start here: 100 (sides 100-103, interfaces 200 + k), or the next
    power of ten above the label tags when there are 100 labels or more."""
    return 100 if n_labels < 100 else 10 ** (len(str(n_labels)) + 1)


def _tag_of_set(name: str, k: int, base: int = 100) -> int:
    """Physical tag (and Medit reference) of an edge set: base + side, or 2·base + k."""
    return base + SIDE_NAMES.index(name) if name in SIDE_NAMES else 2 * base + k


def _orient_pairs(points: np.ndarray, shape, raw, tol: float = 1e-6):
    """Vertex pairs `raw` of opposite sides, sorted as ``Mesh.periodic_pairs`` sorts them.

    Each pair, in either order, must tie a left vertex to the right vertex at the same row, or a
    bottom vertex to the top vertex at the same column (`points` and `tol` in pixels). Returns
    (left-right pairs as (left, right) by increasing row, bottom-top pairs as (bottom, top) by
    increasing column), each pair once: ``np.concatenate`` of the two is the
    ``Mesh.periodic_pairs`` order.

    Raises ValueError for a pair that ties no such vertices.
    """
    h, w = shape
    pts = np.asarray(points, dtype=float)
    raw = np.asarray(raw, dtype=np.int64).reshape(-1, 2)
    if raw.size and (raw.min() < 0 or raw.max() >= len(pts)):
        raise ValueError(f"periodic pairs hold vertex indices outside 0..{len(pts) - 1}")

    def ties(a, b):
        pa, pb = pts[a], pts[b]
        lr = (
            (np.abs(pa[:, 1] + 0.5) <= tol)
            & (np.abs(pb[:, 1] - (w - 0.5)) <= tol)
            & (np.abs(pa[:, 0] - pb[:, 0]) <= tol)
        )
        bt = (
            (np.abs(pa[:, 0] - (h - 0.5)) <= tol)
            & (np.abs(pb[:, 0] + 0.5) <= tol)
            & (np.abs(pa[:, 1] - pb[:, 1]) <= tol)
        )
        return lr, bt

    a, b = raw[:, 0], raw[:, 1]
    lr, bt = ties(a, b)
    lr_r, bt_r = ties(b, a)
    bad = ~(lr | bt | lr_r | bt_r)
    if bad.any():
        i, j = raw[np.flatnonzero(bad)[0]]
        raise ValueError(
            f"{int(bad.sum())} periodic pairs do not tie a left (bottom) vertex to the right "
            f"(top) vertex at the same row (column), e.g. vertices {i} and {j}"
        )
    forward = lr | bt
    first, second = np.where(forward, a, b), np.where(forward, b, a)
    is_lr = lr | lr_r
    out = []
    for sel, axis in ((is_lr, 0), (~is_lr, 1)):
        pairs = np.unique(np.stack([first[sel], second[sel]], axis=1).reshape(-1, 2), axis=0)
        out.append(pairs[np.argsort(pts[pairs[:, 0], axis], kind="stable")].astype(np.int64))
    return out[0], out[1]


def _periodic_links(mesh: Mesh):
    """The mesh's periodic pairs, checked and split: (left-right pairs by row, bottom-top
    pairs by column, the corner vertices {'bottom_left': i, ...}), or None for a mesh that is
    not periodic.

    Raises ValueError when the pairs do not tie each side vertex to its partner."""
    if mesh.periodic_pairs is None:
        return None
    from ._mesh import check_pairs as _check_pairs

    try:  # every side vertex to its partner at the same row (column), nothing else
        _check_pairs(mesh, mesh.periodic_pairs)
    except ValueError as exc:
        raise ValueError(f"mesh.periodic_pairs: {exc}") from None
    lr, bt = _orient_pairs(mesh.points, mesh.shape, mesh.periodic_pairs)
    corners = {  # bottom-top pairs by column: the first at column -0.5, the last at N - 0.5
        "bottom_left": int(bt[0, 0]),
        "bottom_right": int(bt[-1, 0]),
        "top_right": int(bt[-1, 1]),
        "top_left": int(bt[0, 1]),
    }
    return lr, bt, corners


def to_meshio(
    mesh: Mesh,
    *,
    pixel_size: float = 1.0,
    phase_names: dict | None = None,
    gmsh_version: str = "2.2",
    file_format: str = "vtu",
):
    """The mesh as a `meshio.Mesh` in physical coordinates, with phases and edge sets named.

    Triangles come in one block per label, then one line block per edge set. Tags (Gmsh
    physical tags, Medit references) are k + 1 for the k-th label by value (phase + 1 for a
    binary mesh), 100 + side for the image sides (0 top, 1 right, 2 bottom, 3 left) and
    200 + k for the k-th interface (1000 + side and 2000 + k from 100 labels on, and so on);
    cell data ``phase`` (the label value) and ``side`` say the same for formats without
    names. Labels are named from `phase_names` (a mapping label -> name), else
    ``complement``/``object`` for a binary mesh and ``label_<value>`` otherwise.

    A periodic mesh (``mesh.periodic_pairs``) gets ``gmsh_periodic`` for Gmsh (the ``right``
    curve a periodic copy of ``left``, translated by W·s along x; ``top`` of ``bottom``, by
    H·s along y; the node pairs, corners included, as slave-master) and, for VTU, field data
    ``periodic_pairs`` (the (K, 2) vertex pairs, in the order of ``Mesh.periodic_pairs``).
    """
    import meshio

    return meshio.Mesh(
        **_meshio_parts(
            mesh,
            pixel_size=pixel_size,
            phase_names=phase_names,
            gmsh_version=gmsh_version,
            file_format=file_format,
        )
    )


def _meshio_parts(mesh: Mesh, *, pixel_size, phase_names, gmsh_version, file_format) -> dict:
    """The arguments of `meshio.Mesh` for `to_meshio` (see there), without importing meshio."""
    s = _check_pixel_size(pixel_size)
    H, _ = mesh.shape
    xy = np.c_[(mesh.points[:, 1] + 0.5) * s, (H - mesh.points[:, 0] - 0.5) * s]
    names = _names(mesh, phase_names)
    sets = _edge_sets(mesh, names, custom=bool(phase_names))
    base = _set_base(len(names))
    blocks, tags, phase_cd, side_cd = [], [], [], []
    field_data = {}
    for k, (p, name) in enumerate(sorted(names.items())):
        tri = mesh.triangles[mesh.phase == p]
        blocks.append(("triangle", tri))
        tags.append(k + 1)  # the k-th label (by value) gets tag k + 1: 0/1 -> 1/2
        phase_cd.append(np.full(len(tri), p))
        side_cd.append(np.full(len(tri), -2))
        field_data[name] = np.array([k + 1, 2])
    n_iface = 0
    for name, edges in sets:
        tag = _tag_of_set(name, n_iface, base)
        n_iface += name not in SIDE_NAMES
        blocks.append(("line", edges))
        tags.append(tag)
        phase_cd.append(np.full(len(edges), -1))
        side_cd.append(np.full(len(edges), SIDE_NAMES.index(name) if name in SIDE_NAMES else -1))
        field_data[name] = np.array([tag, 1])
    periodic = _periodic_links(mesh)
    gmsh_periodic = None
    if periodic is not None:
        lr, bt, _ = periodic
        if file_format == "gmsh":
            W, H = mesh.shape[1] * s, mesh.shape[0] * s
            tag = {name: _tag_of_set(name, 0, base) for name in SIDE_NAMES}
            gmsh_periodic = [
                [1, (tag["right"], tag["left"]), _translation(W, 0.0), lr[:, ::-1]],
                [1, (tag["top"], tag["bottom"]), _translation(0.0, H), bt[:, ::-1]],
            ]
        elif file_format == "vtu":
            field_data["periodic_pairs"] = np.concatenate([lr, bt])
    n_blocks = len(blocks)
    all_names = [names[p] for p in sorted(names)] + [nm for nm, _ in sets]
    cell_sets = {
        nm: [np.arange(len(blocks[k][1])) if k == j else np.zeros(0, int) for k in range(n_blocks)]
        for j, nm in enumerate(all_names)
    }
    point_sets = {nm: np.unique(e) for nm, e in sets}
    if file_format != "abaqus":
        cell_sets, point_sets = {}, {}
    per_cell = [np.full(len(b[1]), t) for b, t in zip(blocks, tags, strict=True)]
    if file_format == "gmsh":
        cell_data = {"gmsh:physical": per_cell, "gmsh:geometrical": [c.copy() for c in per_cell]}
    elif file_format == "medit":
        cell_data = {"medit:ref": per_cell}
    elif file_format == "abaqus":
        cell_data = {}
    else:
        cell_data = {"tag": per_cell, "phase": phase_cd, "side": side_cd}
    if file_format in ("gmsh", "vtu", "xdmf"):
        xy = np.c_[xy, np.zeros(len(xy))]
    point_data = {}
    if gmsh_version == "4.1":
        # one entity per block; a node belongs to the entity of the lowest dimension that holds
        # it, so every curve entity has nodes (meshio drops the tags otherwise)
        dim_tags = np.zeros((len(xy), 2), dtype=int)
        for (kind, data), t in zip(blocks, tags, strict=True):
            if kind == "triangle":
                dim_tags[data.ravel()] = (2, t)
        for (kind, data), t in zip(blocks, tags, strict=True):
            if kind == "line":
                dim_tags[data.ravel()] = (1, t)
        point_data["gmsh:dim_tags"] = dim_tags
    return dict(
        points=xy,
        cells=blocks,
        point_data=point_data,
        cell_data=cell_data,
        field_data=field_data,
        cell_sets=cell_sets,
        point_sets=point_sets,
        gmsh_periodic=gmsh_periodic,
    )


def _translation(dx: float, dy: float) -> list[float]:
    """The 4×4 affine matrix of a translation, row by row, as Gmsh's ``$Periodic`` holds it."""
    return [1.0, 0.0, 0.0, dx, 0.0, 1.0, 0.0, dy, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]


def write_mesh(
    path,
    mesh: Mesh,
    *,
    pixel_size: float = 1.0,
    phase_names: dict | None = None,
    gmsh_version: str = "2.2",
    abaqus_element: str = "CPS3",
    periodic_constraints: str | None = None,
) -> Path:
    """Write the mesh to `path`, in the format its suffix names (see `FORMATS`).

    Parameters
    ----------
    path : str or Path
    mesh : Mesh
    pixel_size : float
        s > 0, the size of a pixel in the solver's unit.
    phase_names : dict, optional
        Name of each phase label, e.g. ``{0: "matrix", 1: "particles"}`` (default
        ``complement``/``object``). Interfaces and image sides are named after them.
    gmsh_version : {'2.2', '4.1'}
        For ``.msh`` files.
    abaqus_element : str
        Triangle element type for ``.inp`` files: CPS3 (plane stress, default), CPE3 (plane
        strain), CAX3 (axisymmetric), DC2D3 (Abaqus heat transfer; CalculiX runs heat
        transfer on CPS3 and has no DC2D3), S3, STRI3.
    periodic_constraints : {None, 'temperature', 'displacement'}
        For ``.inp`` files of a periodic mesh: ``*EQUATION`` constraints that tie each
        right (top) node to its left (bottom) partner through two reference nodes, node sets
        ``ref_x`` and ``ref_y``, whose degrees of freedom are the jumps across the cell
        (temperature, DOF 11; or in-plane displacement, DOFs 1 and 2); see the Formats page
        of the docs, "Periodic meshes".

    A periodic mesh (``mesh.periodic_pairs``) carries its vertex pairs in every format but
    Medit: ``$Periodic`` in Gmsh 2.2 and 4.1, field data ``periodic_pairs`` in VTU, the dataset
    ``periodic_pairs`` of the .h5 file of XDMF, partner-ordered node sets in Abaqus;
    `read_mesh` gives them back.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ValueError
        Unknown suffix, bad pixel size or names, unknown version or element type;
        periodic_constraints for a mesh that is not periodic or a file that is not ``.inp``;
        periodic pairs that do not tie the mesh's sides.
    OSError
        The folder does not exist or is not writable (nothing is left behind).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(
            f"unknown mesh format '{suffix}' for {path}; use one of {', '.join(FORMATS)}"
        )
    if gmsh_version not in ("2.2", "4.1"):
        raise ValueError(f"gmsh_version must be '2.2' or '4.1', got {gmsh_version!r}")
    if abaqus_element not in _ABAQUS_TRIANGLES:
        raise ValueError(
            f"abaqus_element must be one of {_ABAQUS_TRIANGLES}, got {abaqus_element!r}"
        )
    if periodic_constraints not in (None, "temperature", "displacement"):
        raise ValueError(
            "periodic_constraints must be None, 'temperature' or 'displacement', "
            f"got {periodic_constraints!r}"
        )
    if periodic_constraints is not None and suffix != ".inp":
        raise ValueError(
            f"periodic_constraints writes Abaqus *EQUATION constraints: it needs an .inp file, "
            f"not {suffix}"
        )
    if periodic_constraints is not None and mesh.periodic_pairs is None:
        raise ValueError(
            "periodic_constraints needs a periodic mesh (mesh.periodic_pairs is None: mesh with "
            "periodic=True, or set them with periodic_pairs_of for a mesh whose sides match)"
        )
    fmt = FORMATS[suffix]
    parts = _meshio_parts(
        mesh,
        pixel_size=pixel_size,
        phase_names=phase_names,
        gmsh_version=gmsh_version,
        file_format=fmt,
    )
    if fmt == "gmsh":
        fmt = "gmsh22" if gmsh_version == "2.2" else "gmsh"
    if fmt == "xdmf":
        try:
            import h5py  # noqa: F401
        except ImportError:
            raise ValueError("writing .xdmf needs h5py: pip install h5py") from None
    with atomic_output(path) as tmp:
        if fmt == "abaqus":
            _write_abaqus(tmp, mesh, pixel_size, phase_names, abaqus_element, periodic_constraints)
        elif fmt == "gmsh22" and _fast_gmsh22(tmp, parts):
            pass  # without importing meshio
        else:
            import meshio

            m = meshio.Mesh(**parts)
            if fmt == "xdmf":  # the heavy data goes to a .h5 file beside it, atomic as well
                h5 = mesh_files(path)[1]
                with atomic_output(h5) as h5tmp:
                    _write_xdmf(tmp, h5tmp, h5.name, m, _periodic_pairs(mesh))
            elif fmt in ("gmsh22", "gmsh"):
                m.write(tmp, file_format=fmt, binary=False)
            else:
                m.write(tmp, file_format=fmt)
                if fmt == "vtu" and "periodic_pairs" in m.field_data:
                    _add_vtu_field_data(tmp, "periodic_pairs", m.field_data["periodic_pairs"])
    return path


def _periodic_pairs(mesh: Mesh):
    """The mesh's periodic pairs, checked, in the order of ``Mesh.periodic_pairs``, or None."""
    links = _periodic_links(mesh)
    return None if links is None else np.concatenate(links[:2])


def _add_vtu_field_data(path: Path, name: str, values: np.ndarray) -> None:
    """Add an integer (K, n) array to a VTU file as ``FieldData`` (meshio writes none)."""
    values = np.asarray(values, dtype=np.int64).reshape(len(values), -1)
    text = path.read_text()
    grid = "<UnstructuredGrid>"
    if text.count(grid) != 1:
        raise RuntimeError(f"{path}: unexpected VTU layout, cannot add field data {name}")
    array = (
        f'<FieldData>\n<DataArray type="Int64" Name="{name}" '
        f'NumberOfComponents="{values.shape[1]}" NumberOfTuples="{len(values)}" format="ascii">\n'
        + "\n".join(" ".join(str(v) for v in row) for row in values.tolist())
        + "\n</DataArray>\n</FieldData>"
    )
    path.write_text(text.replace(grid, f"{grid}\n{array}", 1))


_GMSH_TYPES = {"triangle": 2, "line": 1}
_GMSH22_PARTS = {"points", "cells", "point_data", "cell_data", "field_data", "cell_sets",
                 "point_sets"}  # fmt: skip


def _fast_gmsh22(path, parts: dict) -> bool:
    """Write the mesh of `parts` (the arguments of `meshio.Mesh`, see `_meshio_parts`) as
    meshio writes ASCII Gmsh 2.2 (the same bytes), a block at a time instead of a line at a
    time and without importing meshio (3300 triangles: 7 ms instead of 36 ms, and meshio's
    import, 0.05 s). Only for triangle and line blocks with physical and geometrical tags and
    physical names; False, and nothing written, for anything else (meshio writes it)."""
    tags = parts.get("cell_data") or {}
    pts = np.asarray(parts["points"])
    cells = [(kind, np.asarray(data)) for kind, data in parts["cells"]]
    if parts.get("gmsh_periodic") is not None:
        return False  # $Periodic: meshio writes it
    if (
        not set(parts) - {"gmsh_periodic"} <= _GMSH22_PARTS  # a field meshio would write
        or set(tags) != {"gmsh:physical", "gmsh:geometrical"}
        or parts.get("point_data")
        or any(kind not in _GMSH_TYPES for kind, _ in cells)
        or pts.ndim != 2
        or pts.shape[1] not in (2, 3)
        or pts.dtype.kind != "f"
    ):
        return False
    try:
        field_data = parts.get("field_data") or {}
        names = sorted((int(dim), int(num), name) for name, (num, dim) in field_data.items())
    except (TypeError, ValueError):
        return False
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros_like(pts[:, 0])])
    n = len(pts)
    out = ["$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"]
    if names:
        out.append(f"$PhysicalNames\n{len(names)}\n")
        out += ['{} {} "{}"\n'.format(*e) for e in names]
        out.append("$EndPhysicalNames\n")
    rows = np.empty((n, 4), object)
    rows[:, 0] = range(1, n + 1)
    rows[:, 1:] = pts.tolist()
    out.append(f"$Nodes\n{n}\n")
    out.append(("%d %.16e %.16e %.16e\n" * n) % tuple(rows.ravel().tolist()))
    out.append("$EndNodes\n")
    out.append(f"$Elements\n{sum(len(data) for _, data in cells)}\n")
    first = 1
    for k, (kind, data) in enumerate(cells):
        if data.dtype.kind not in "iu":
            return False
        ids = np.arange(first, first + len(data), dtype=np.int64)[:, None]
        phys = np.asarray(tags["gmsh:physical"][k]).astype(np.int32)[:, None]
        geom = np.asarray(tags["gmsh:geometrical"][k]).astype(np.int32)[:, None]
        table = np.hstack([ids, phys, geom, data.astype(np.int64) + 1])
        line = f"%d {_GMSH_TYPES[kind]} 2" + " %d" * (table.shape[1] - 1) + "\n"
        out.append((line * len(table)) % tuple(table.ravel().tolist()))
        first += len(data)
    out.append("$EndElements\n")
    with open(path, "wb") as fh:
        fh.write("".join(out).encode())
    return True


#: Abaqus and CalculiX read at most 20 characters of a number (and 16 entries of a set line:
#: 8 keep lines short).
_ABAQUS_NUMBER_WIDTH = 20
_ABAQUS_PER_LINE = 8
_ABAQUS_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,79}\Z")


def _abaqus_float(x: float) -> str:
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


def _abaqus_lines(values, fmt=str) -> list[str]:
    v = [fmt(x) for x in values]
    return [", ".join(v[i : i + _ABAQUS_PER_LINE]) for i in range(0, len(v), _ABAQUS_PER_LINE)]


def _write_abaqus(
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
    from . import __version__

    s = _check_pixel_size(pixel_size)
    H, _ = mesh.shape
    names = _names(mesh, phase_names)
    sets = _edge_set_index(mesh, names, custom=bool(phase_names))
    # element numbers: the triangles phase by phase (label values in order), from 1
    order = np.concatenate([np.flatnonzero(mesh.phase == p) for p in sorted(names)])
    elem_id = np.empty(len(order), np.int64)
    elem_id[order] = np.arange(1, len(order) + 1)
    surfaces = []  # (surface name, {face k: element numbers})
    for name, idx, pair in sets:
        sides = [(name, None)] if pair is None else [(name, pair[0]), (f"{name}_B", pair[1])]
        for sname, ph in sides:
            t, f = _adjacent_faces(mesh, idx, ph)
            surfaces.append((sname, {k: np.sort(elem_id[t[f == k]]) for k in range(3)}))
    elsets = [names[p] for p in sorted(names)]
    elsets += [f"{sn}_S{k + 1}" for sn, faces in surfaces for k in range(3) if len(faces[k])]
    every = elsets + [nm for nm, _, _ in sets] + [sn for sn, _ in surfaces]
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

    xy = np.c_[(mesh.points[:, 1] + 0.5) * s, (H - mesh.points[:, 0] - 0.5) * s]
    out = [
        "*HEADING",
        f"morphomesh {__version__}: {mesh.n_points} nodes, {mesh.n_triangles} {element} "
        f"triangles, pixel size {s!r}",
        "** Phases: one element set each (give each a *SOLID SECTION).",
        "** Sides and interfaces: a node set and an element-based surface each; the surface",
        "** of an interface lies on its first label's side, <name>_B on the other side.",
        "*NODE",
    ]
    out += [
        f"{i}, {_abaqus_float(x)}, {_abaqus_float(y)}" for i, (x, y) in enumerate(xy.tolist(), 1)
    ]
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
    links = _periodic_links(mesh)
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


def _abaqus_periodic(links, xy: np.ndarray, constraints: str | None) -> list[str]:
    """The partner-ordered node sets of a periodic mesh and, with `constraints`, the reference
    nodes and the ``*EQUATION`` constraints (see `_write_abaqus`)."""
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
        f"{ref_x}, {_abaqus_float(1.25 * width)}, {_abaqus_float(0.5 * height)}",
        f"{ref_y}, {_abaqus_float(0.5 * width)}, {_abaqus_float(1.25 * height)}",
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


def _write_xdmf(path: Path, h5_path: Path, h5_name: str, m, periodic_pairs=None) -> None:
    """XDMF that dolfinx reads: grid ``mesh`` holds the triangles with the cell tags (and the
    label values, ``phase``), grid ``facet_tags`` the side and interface lines with their tags;
    both use one geometry. `m` is `to_meshio`'s mesh; the heavy data goes to `h5_path`, which
    the XML names `h5_name`.

    `periodic_pairs` ((K, 2) vertex indices, 0-based, as ``Mesh.periodic_pairs``) go into the
    XML itself, a ``DataItem`` of the domain named ``periodic_pairs`` (Format="XML"; a few
    numbers per side vertex), so that reading them needs no HDF5 library; dolfinx reads the
    grids by name and passes over it."""
    import xml.etree.ElementTree as ET

    import h5py

    xy = np.ascontiguousarray(m.points[:, :2], dtype=np.float64)
    tri_k = [k for k, b in enumerate(m.cells) if b.type == "triangle"]
    line_k = [k for k, b in enumerate(m.cells) if b.type == "line"]
    tri = np.concatenate([m.cells[k].data for k in tri_k]).astype(np.int64)
    ctag = np.concatenate([m.cell_data["tag"][k] for k in tri_k]).astype(np.int32)
    phase = np.concatenate([m.cell_data["phase"][k] for k in tri_k]).astype(np.int64)
    if line_k:
        lines = np.concatenate([m.cells[k].data for k in line_k]).astype(np.int64)
        ftag = np.concatenate([m.cell_data["tag"][k] for k in line_k]).astype(np.int32)
    else:
        lines, ftag = np.zeros((0, 2), np.int64), np.zeros(0, np.int32)
    with h5py.File(h5_path, "w") as f:
        f["mesh/geometry"] = xy
        f["mesh/topology"] = tri
        f["mesh/cell_tags"] = ctag
        f["mesh/phase"] = phase
        f["facet_tags/topology"] = lines
        f["facet_tags/values"] = ftag

    def item(parent, dataset, shape, number, precision):
        d = ET.SubElement(
            parent,
            "DataItem",
            Dimensions=" ".join(str(n) for n in shape),
            NumberType=number,
            Precision=str(precision),
            Format="HDF",
        )
        d.text = f"{h5_name}:/{dataset}"

    def grid(name, kind, topology, dim, attributes):
        g = ET.SubElement(domain, "Grid", Name=name, GridType="Uniform")
        for tag_name, (tag, d) in m.field_data.items():  # the names of the tags
            if int(d) == dim:
                ET.SubElement(g, "Information", Name=tag_name, Value=str(int(tag)))
        n, per_cell = topology.shape
        t = ET.SubElement(
            g, "Topology", TopologyType=kind, NumberOfElements=str(n), NodesPerElement=str(per_cell)
        )
        item(t, f"{name}/topology", topology.shape, "Int", 8)
        item(ET.SubElement(g, "Geometry", GeometryType="XY"), "mesh/geometry", xy.shape, "Float", 8)
        for att, dataset, values in attributes:
            a = ET.SubElement(g, "Attribute", Name=att, AttributeType="Scalar", Center="Cell")
            item(a, dataset, values.shape, "Int", values.dtype.itemsize)

    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    if periodic_pairs is not None:  # left-right, then bottom-top vertex pairs, 0-based
        pairs = np.asarray(periodic_pairs, np.int64).reshape(-1, 2)
        d = ET.SubElement(
            domain,
            "DataItem",
            Name="periodic_pairs",
            Dimensions=f"{len(pairs)} 2",
            NumberType="Int",
            Precision="8",
            Format="XML",
        )
        d.text = "\n".join(f"{a} {b}" for a, b in pairs.tolist())
    # read_meshtags reads a grid's first attribute: the tags come first
    cell_attributes = [("cell_tags", "mesh/cell_tags", ctag), ("phase", "mesh/phase", phase)]
    grid("mesh", "Triangle", tri, 2, cell_attributes)
    grid("facet_tags", "PolyLine", lines, 1, [("facet_tags", "facet_tags/values", ftag)])
    ET.indent(root)
    path.write_text('<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n")


def _read_xdmf_grids(path: Path):
    """(xy, triangles, phase, edges, edge set name of each edge, periodic pairs or None) of an
    XDMF file that `_write_xdmf` wrote, or None for any other XDMF file."""
    import xml.etree.ElementTree as ET

    path = Path(os.path.realpath(path))  # its .h5 is named relative to the real file
    try:
        domain = ET.parse(path).getroot().find("Domain")
    except ET.ParseError:
        return None
    grids = {g.get("Name"): g for g in (domain.findall("Grid") if domain is not None else [])}
    if set(grids) != {"mesh", "facet_tags"}:
        return None

    def data(node):
        return _hdf_item(node.find("DataItem"), path)

    def attribute(g, name):
        for att in g.findall("Attribute"):
            if att.get("Name") == name:
                return data(att)
        raise ValueError(f"{path}: grid {g.get('Name')} has no attribute {name}")

    mesh_g, facet_g = grids["mesh"], grids["facet_tags"]
    xy = np.asarray(data(mesh_g.find("Geometry")), dtype=np.float64)
    tri = np.asarray(data(mesh_g.find("Topology")), dtype=np.int64).reshape(-1, 3)
    phase = np.asarray(attribute(mesh_g, "phase"), dtype=np.int64).ravel()
    edges = np.asarray(data(facet_g.find("Topology")), dtype=np.int64).reshape(-1, 2)
    ftag = np.asarray(attribute(facet_g, "facet_tags"), dtype=np.int64).ravel()
    name_of = {int(i.get("Value")): i.get("Name") for i in facet_g.findall("Information")}
    pairs = None
    for item in domain.findall("DataItem"):
        if item.get("Name") == "periodic_pairs":
            pairs = np.array((item.text or "").split(), dtype=np.int64).reshape(-1, 2)
    return xy, tri, phase, edges, [name_of.get(int(t), "") for t in ftag], pairs


def _hdf_item(item, path: Path):
    """The array an XDMF ``DataItem`` (Format="HDF", ``file.h5:/dataset``) points to."""
    import h5py

    file, _, dataset = item.text.strip().partition(":")
    with h5py.File(path.parent / file, "r") as f:
        return f[dataset][()]


#: Nodes of the element types read from Abaqus files (3-node triangles, 2-node lines).
_ABAQUS_NODES = (
    {t: 3 for t in _ABAQUS_TRIANGLES}
    | {t: 3 for t in ("S3R", "S3RS", "CPS3T", "CPE3T", "CAX3T", "DS3", "M3D3", "R3D3")}
    | {t: 2 for t in ("T2D2", "T2D2H", "T3D2", "T3D2H", "B21", "B21H", "B31", "B31H")}
)


def _abaqus_params(line: str) -> tuple[str, dict]:
    head, *rest = line[1:].split(",")
    params = {}
    for r in rest:
        k, _, v = r.partition("=")
        params[k.strip().upper()] = v.strip()
    return head.strip().upper(), params


def _read_abaqus(path: Path):
    """Nodes, elements, element sets and element-based surfaces of an Abaqus input file.

    Returns (node numbers, xy, elements {number: node numbers}, element type {number: type},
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
                xy.append([float(v) for v in fields[1:3]])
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
                if not 1 <= k <= 3:
                    raise ValueError(f"{path}:{lineno}: face {face!r} of a triangle not read")
                ids = [int(ref)] if ref.isdigit() else elsets.get(ref.upper())
                if ids is None:
                    raise ValueError(f"{path}:{lineno}: unknown element set {ref}")
                surfaces[params["NAME"].upper()].extend((e, k) for e in ids)
    if not node_id:
        raise ValueError(f"{path}: no *NODE")
    xy = np.asarray(xy, np.float64)
    return node_id, xy, elements, etype, elsets, surfaces, spelled, nsets


def _abaqus_mesh(path: Path, label_of: dict):
    """(xy, triangles, phase, edges, edge set name of each edge, periodic pairs or None) of an
    Abaqus file: the phases from the element sets named after them, the edge sets from the
    surfaces (and from line elements, which files written before 0.2 have), the periodic pairs
    from the partner-ordered node sets. Nodes of no element (the reference nodes of periodic
    constraints) are left out."""
    node_id, xy, elements, etype, elsets, surfaces, spelled, nsets = _read_abaqus(path)
    used = {n for nodes in elements.values() for n in nodes}
    if len(used) < len(node_id):  # the reference nodes of periodic constraints, say
        keep = [k for k, n in enumerate(node_id) if n in used]
        node_id, xy = [node_id[k] for k in keep], xy[keep]
    index = {n: i for i, n in enumerate(node_id)}
    upper_label = {str(k).upper(): v for k, v in label_of.items()}
    tri_ids = sorted(e for e, t in etype.items() if _ABAQUS_NODES[t] == 3)
    phase_of = {}
    for name, ids in elsets.items():
        v = upper_label.get(name, _label_value(spelled[name]))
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
    """The periodic vertex pairs the partner-ordered node sets of `_write_abaqus` hold (in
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


def read_mesh(path, *, pixel_size: float = 1.0, phase_names: dict | None = None) -> Mesh:
    """Read a mesh written by `write_mesh` back into a `Mesh` in pixel coordinates.

    Parameters
    ----------
    path : str or Path
    pixel_size : float
        s, the pixel size it was written with.
    phase_names : dict, optional
        The phase names it was written with (Abaqus files keep phases only as named sets).

    Returns
    -------
    Mesh
        Points, triangles, phases and the edge sets (interfaces and image sides).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"unknown mesh format '{path.suffix}' for {path}")
    if not path.exists():
        raise FileNotFoundError(f"no such mesh file: {path}")
    s = _check_pixel_size(pixel_size)
    label_of = {v: k for k, v in {0: "complement", 1: "object", **(phase_names or {})}.items()}
    read = None
    if suffix == ".inp":
        read = _abaqus_mesh(path, label_of)
    elif suffix == ".xdmf":
        read = _read_xdmf_grids(path)
    if read is not None:
        xy, tri, phase, e, set_names, pairs = read
        side = np.array(
            [SIDE_NAMES.index(n.lower()) if n.lower() in SIDE_NAMES else -1 for n in set_names],
            np.int8,
        )
        return _mesh_from_physical(path, s, xy, tri, phase, e, side, pairs)
    return _read_meshio(path, s, label_of)


def _mesh_from_physical(path, s, xy, tri, phase, e, side, pairs=None) -> Mesh:
    """The Mesh of arrays read from a file (`xy` physical, `pairs` periodic vertex pairs in
    any order and orientation, None for none)."""
    W = int(round(xy[:, 0].max() / s))
    H = int(round(xy[:, 1].max() / s))
    pts = np.c_[H - xy[:, 1] / s - 0.5, xy[:, 0] / s - 0.5]
    mesh = Mesh(
        points=pts,
        triangles=np.asarray(tri, np.int64),
        phase=np.asarray(phase, np.int64),
        edges=np.asarray(e, np.int64).reshape(-1, 2),
        edge_kind=np.where(side >= 0, BORDER, INTERFACE).astype(np.int8),
        edge_side=np.asarray(side, np.int8),
        edge_phase=np.full((len(e), 2), -1, np.int64),
        shape=(H, W),
        info={"read_from": str(path), "pixel_size": s},
    )
    if pairs is None:
        return mesh
    from ._mesh import check_pairs as _check_pairs

    try:
        pairs = np.concatenate(_orient_pairs(pts, (H, W), pairs))
        _check_pairs(mesh, pairs)
    except ValueError as exc:
        raise ValueError(f"{path}: its periodic node pairs are not the mesh's: {exc}") from None
    return dataclasses.replace(mesh, periodic_pairs=pairs)


def _msh_node_tags(path: Path):
    """The node tags of an ASCII Gmsh 2.2 or 4.1 file in the order of its nodes (the order of
    meshio's points), or None for a binary file."""
    with open(path, "rb") as f:
        lines = iter(f)
        for line in lines:
            if line.startswith(b"$MeshFormat"):
                version, binary = next(lines).split()[:2]
                if binary != b"0":
                    return None
            elif line.startswith(b"$Nodes"):
                break
        else:
            return None
        head = next(lines).split()
        if version.startswith(b"2"):
            return np.array([int(next(lines).split()[0]) for _ in range(int(head[0]))])
        tags = []
        for _ in range(int(head[0])):
            n = int(next(lines).split()[3])
            tags += [int(next(lines)) for _ in range(n)]
            for _ in range(n):
                next(lines)
        return np.array(tags, np.int64)


def _read_meshio(path: Path, s: float, label_of: dict) -> Mesh:
    """Gmsh, VTU, Medit and XDMF files of morphomesh 0.1, through meshio."""
    import meshio

    m = meshio.read(path)
    xy = m.points[:, :2]
    tags = (
        m.cell_data.get("gmsh:physical") or m.cell_data.get("medit:ref") or m.cell_data.get("tag")
    )
    # tag -> label value, from the names the file carries (Gmsh, XDMF/VTU field data)
    value_of_tag = {}
    for name, data in (m.field_data or {}).items():
        if name == "periodic_pairs":
            continue
        data = np.asarray(data).ravel()
        if len(data) >= 2 and int(data[1]) == 2:
            v = label_of.get(name, _label_value(name))
            if v is not None:
                value_of_tag[int(data[0])] = int(v)
    phase_cd = m.cell_data.get("phase")
    n_named = len([1 for b in m.cells if b.type == "triangle"])
    base = _set_base(n_named)
    tris, phase, edges, sides = [], [], [], []
    for k, block in enumerate(m.cells):
        tag = np.asarray(tags[k]).ravel().astype(np.int64)  # readers may merge blocks
        if block.type == "triangle":
            tris.append(block.data)
            if phase_cd is not None:
                phase.append(np.asarray(phase_cd[k]).ravel().astype(np.int64))
            elif value_of_tag:
                phase.append(np.vectorize(lambda t: value_of_tag.get(int(t), int(t) - 1))(tag))
            else:
                phase.append(tag - 1)
        elif block.type == "line":
            edges.append(block.data)
            sides.append(np.where((tag >= base) & (tag < base + 4), tag - base, -1))
    e = np.concatenate(edges).astype(np.int64) if edges else np.zeros((0, 2), np.int64)
    side = np.concatenate(sides).astype(np.int8) if sides else np.zeros(0, np.int8)
    tri, phase = np.concatenate(tris), np.concatenate(phase)
    pairs = (m.field_data or {}).get("periodic_pairs")  # VTU
    if m.gmsh_periodic:  # Gmsh: (dim, (tag, master tag), affine, node tag - 1 pairs) per link
        raw = [np.asarray(link[3], np.int64).reshape(-1, 2) for link in m.gmsh_periodic]
        raw = np.concatenate(
            [r for r, link in zip(raw, m.gmsh_periodic, strict=True) if link[0] <= 1]
        )
        tags = _msh_node_tags(path)
        if tags is None:  # binary: meshio does not say which point a node tag is
            from ._mesh import periodic_pairs_of

            mesh = _mesh_from_physical(path, s, xy, tri, phase, e, side)
            pairs = periodic_pairs_of(mesh, tol=1e-9 * max(mesh.shape))
            return dataclasses.replace(mesh, periodic_pairs=pairs)
        index = np.full(max(int(tags.max()), int(raw.max()) + 1) + 1, -1, np.int64)
        index[tags] = np.arange(len(tags))
        pairs = index[raw + 1]
        if (pairs < 0).any():
            raise ValueError(f"{path}: $Periodic names nodes that are not in $Nodes")
    return _mesh_from_physical(path, s, xy, tri, phase, e, side, pairs)
