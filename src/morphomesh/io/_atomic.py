"""Atomic writes: a file appears complete under its name, or not at all.

A file is written next to its destination under a temporary name, then renamed, so an error
midway leaves no partial file; inside `atomic_group` several files appear together at its end.
"""

from __future__ import annotations

import os
import re
import secrets
import socket
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

__all__ = [
    "atomic_group",
    "atomic_output",
    "atomic_write_text",
    "check_destination",
    "remove_stale_temporaries",
]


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
