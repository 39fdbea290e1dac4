"""Never a partial or wrong file: atomic writes, file modes, symbolic links, killed writes."""

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

import morphomesh
from morphomesh.io import _atomic as mio
from morphomesh.io import (
    atomic_group,
    atomic_output,
    atomic_write_text,
    check_destination,
    remove_stale_temporaries,
    write_mesh,
)

try:
    import h5py  # noqa: F401

    SUFFIXES = [".msh", ".vtu", ".inp", ".mesh", ".xdmf"]
except ImportError:
    SUFFIXES = [".msh", ".vtu", ".inp", ".mesh"]


@pytest.fixture(scope="module")
def mesh():
    return morphomesh.mesh_image(morphomesh.article_shape(), report=False).mesh


@pytest.fixture
def umask():
    """Set the umask for one test, restored afterwards."""
    old = os.umask(0o022)
    yield os.umask
    os.umask(old)


def _mode(p) -> int:
    return stat.S_IMODE(os.stat(p).st_mode)


def _temporaries(folder):
    return [p.name for p in Path(folder).iterdir() if ".morphomesh-tmp-" in p.name]


@pytest.mark.parametrize("mask, expect", [(0o022, 0o644), (0o027, 0o640), (0o077, 0o600)])
def test_new_files_follow_the_umask_sidecars_included(tmp_path, mesh, umask, mask, expect):
    umask(mask)
    for suffix in SUFFIXES:
        write_mesh(tmp_path / f"m{suffix}", mesh)
    atomic_write_text(tmp_path / "r.json", "{}")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert ("m.h5" in names) == (".xdmf" in SUFFIXES)
    for name in names:
        assert _mode(tmp_path / name) == expect, name


def test_an_existing_file_keeps_its_mode(tmp_path, mesh, umask):
    for name, mode in (("a.msh", 0o640), ("b.json", 0o664), ("c.xdmf", 0o600)):
        (tmp_path / name).write_text("old")
        os.chmod(tmp_path / name, mode)
    umask(0o077)
    write_mesh(tmp_path / "a.msh", mesh)
    atomic_write_text(tmp_path / "b.json", "new")
    assert _mode(tmp_path / "a.msh") == 0o640 and _mode(tmp_path / "b.json") == 0o664
    assert (tmp_path / "b.json").read_text() == "new"
    if ".xdmf" in SUFFIXES:
        write_mesh(tmp_path / "c.xdmf", mesh)
        assert _mode(tmp_path / "c.xdmf") == 0o600 and _mode(tmp_path / "c.h5") == 0o600


def test_a_symbolic_link_is_written_through(tmp_path, mesh):
    real = tmp_path / "real"
    real.mkdir()
    (real / "t.msh").write_text("old")
    (tmp_path / "link.msh").symlink_to(real / "t.msh")
    (tmp_path / "dangling.json").symlink_to(real / "new.json")
    write_mesh(tmp_path / "link.msh", mesh)
    atomic_write_text(tmp_path / "dangling.json", "{}")
    assert (tmp_path / "link.msh").is_symlink() and (tmp_path / "dangling.json").is_symlink()
    assert "$MeshFormat" in (real / "t.msh").read_text()
    assert (real / "new.json").read_text() == "{}"
    assert morphomesh.read_mesh(tmp_path / "link.msh").n_triangles == mesh.n_triangles
    if ".xdmf" in SUFFIXES:  # the .h5 goes beside the target the .xdmf names it from
        (tmp_path / "l.xdmf").symlink_to(real / "t.xdmf")
        write_mesh(tmp_path / "l.xdmf", mesh)
        assert (real / "t.h5").exists() and not (tmp_path / "l.h5").exists()
        assert morphomesh.read_mesh(tmp_path / "l.xdmf").n_triangles == mesh.n_triangles
    assert not _temporaries(tmp_path) and not _temporaries(real)


@pytest.mark.parametrize("target", ["/proc/morphomesh-test.msh", "/sys/morphomesh-test.msh"])
def test_errors_name_the_destination_not_the_temporary_file(mesh, target):
    if not Path(target).parent.is_dir():
        pytest.skip(f"no {Path(target).parent} here")
    for call in (
        lambda: write_mesh(target, mesh),
        lambda: atomic_write_text(target, "x"),
        lambda: check_destination(target),
    ):
        with pytest.raises(OSError) as err:
            call()
        assert target in str(err.value) and "morphomesh-tmp" not in str(err.value)


def test_a_folder_is_not_a_destination(tmp_path):
    (tmp_path / "d.msh").mkdir()
    with pytest.raises(OSError, match="is a folder"):
        atomic_write_text(tmp_path / "d.msh", "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.msh"]


def test_a_group_writes_all_or_nothing(tmp_path, mesh):
    with pytest.raises(RuntimeError, match="late"):
        with atomic_group():
            write_mesh(tmp_path / "a.msh", mesh)
            atomic_write_text(tmp_path / "a.json", "{}")
            assert not (tmp_path / "a.msh").exists()  # not before the end of the group
            raise RuntimeError("late failure")
    assert not list(tmp_path.iterdir())
    with atomic_group() as written:
        write_mesh(tmp_path / "a.msh", mesh)
        atomic_write_text(tmp_path / "a.json", "{}")
    assert [p.name for p in written] == ["a.msh", "a.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "a.msh"]


def test_stale_temporaries_are_removed_live_ones_kept(tmp_path):
    host, pid = mio._HOST, os.getpid()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()  # fmt: skip
    names = {
        "dead": f".a.msh.morphomesh-tmp-{host}-{dead}-abcdefgh.msh",
        "live": f".b.msh.morphomesh-tmp-{host}-{pid}-abcdefgh.msh",
        "reused": f".c.msh.morphomesh-tmp-{host}-{pid}-bcdefghi.msh",  # older than this process
        "other_host": f".d.msh.morphomesh-tmp-{host}x-{dead}-abcdefgh.msh",
        "h5": f".e.xdmf.morphomesh-tmp-{host}-{dead}-abcdefgh.h5",
        "user": ".f.msh.tmp",
    }
    for n in names.values():
        (tmp_path / n).write_text("x")
    os.utime(tmp_path / names["reused"], (946684800, 946684800))  # 2000-01-01
    removed = sorted(p.name for p in remove_stale_temporaries(tmp_path))
    assert removed == sorted([names["dead"], names["reused"], names["h5"]])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [names["live"], names["other_host"], names["user"]]
    )


def test_the_temporary_name_is_recognisable(tmp_path):
    with atomic_output(tmp_path / "mesh.msh") as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".mesh.msh.morphomesh-tmp-")
        assert f"-{os.getpid()}-" in tmp.name and tmp.suffix == ".msh"
        assert mio._TMP_NAME.match(tmp.name)
        tmp.write_text("x")
    assert (tmp_path / "mesh.msh").read_text() == "x" and not _temporaries(tmp_path)


BIG_WRITE = """
import sys
import numpy as np
from morphomesh.io import write_mesh
from morphomesh._mesh import Mesh

n = int(sys.argv[2])  # a grid mesh of 2 (n - 1)^2 triangles, written for real
r, c = np.mgrid[0:n, 0:n]
pts = np.c_[r.ravel(), c.ravel()].astype(float) - 0.5
i = (r[:-1, :-1] * n + c[:-1, :-1]).ravel()
tri = np.r_[np.c_[i, i + n, i + 1], np.c_[i + 1, i + n, i + n + 1]]
z = np.zeros((0, 2), np.int64)
m = Mesh(points=pts, triangles=tri, phase=np.zeros(len(tri), np.int64), edges=z,
         edge_kind=np.zeros(0, np.int8), edge_side=np.zeros(0, np.int8), edge_phase=z,
         shape=(n - 1, n - 1), info={})
# Gmsh 4.1 goes through meshio, which writes as it goes (2.2 is written in one call, too fast
# to be caught mid-write)
write_mesh(sys.argv[1], m, gmsh_version="4.1")
"""


def test_a_write_killed_by_sigkill_is_cleaned_by_the_next_run(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    script = tmp_path / "big_write.py"
    script.write_text(BIG_WRITE)
    proc = subprocess.Popen([sys.executable, str(script), str(out / "big.msh"), "600"])
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            tmps = [p for p in out.iterdir() if ".morphomesh-tmp-" in p.name]
            if tmps and tmps[0].stat().st_size > 2_000_000:  # mid-write
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the write ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.kill()
        proc.wait()
    left = _temporaries(out)
    assert len(left) == 1 and f"-{proc.pid}-" in left[0]  # the kill left it, the name says whose
    assert not (out / "big.msh").exists()
    run = subprocess.run(
        [sys.executable, "-m", "morphomesh", "--quiet", "--no-report", "--sample", "article",
         "-o", str(out / "article.msh")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in out.iterdir()) == ["article.msh"]
