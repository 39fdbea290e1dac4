"""Viewer tests: a real napari viewer, headless (Xvfb through pytest-xvfb, Qt on xcb).

On a machine without what a viewer needs (an X display, Qt's xcb platform and its libraries,
OpenGL), Qt aborts the whole process when pytest-qt creates its application. So before a test
module of this folder is imported, a child process tries (once, after pytest-xvfb has started
its display); without them the modules are not imported, their tests are skipped by name (read
from the modules' source) with a reason that names what is missing, and the rest of the suite
runs.
"""

import ast
import functools
import importlib.util
import os
import re
import shutil
import subprocess
import sys

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")

#: What the child process runs: the GL libraries the Qt and vispy canvases load, the imports of
#: the test modules, then a Qt application on the platform the tests use (where Qt aborts when
#: it cannot start).
_PROBE = """
import ctypes, sys
for lib in ("libGL.so.1", "libEGL.so.1"):
    try:
        ctypes.CDLL(lib)
    except OSError as exc:
        sys.exit(f"MISSING {lib}: {exc}")
import morphomesh._napari._widgets
from qtpy.QtWidgets import QApplication
app = QApplication([])
print(app.platformName())
"""

#: apt packages of the libraries a viewer loads (others: "the package that ships" them).
_PACKAGES = {
    "libGL.so.1": "libgl1",
    "libEGL.so.1": "libegl1",
    "libxcb-cursor.so.0": "libxcb-cursor0",
    "libxkbcommon-x11.so.0": "libxkbcommon-x11-0",
    "libxkbcommon.so.0": "libxkbcommon0",
    "libxcb-icccm.so.4": "libxcb-icccm4",
    "libxcb-keysyms.so.1": "libxcb-keysyms1",
    "libxcb-shape.so.0": "libxcb-shape0",
    "libfontconfig.so.1": "libfontconfig1",
    "libdbus-1.so.3": "libdbus-1-3",
    "libglib-2.0.so.0": "libglib2.0-0",
}


def _missing(returncode: int, output: str) -> str:
    """What the failed probe's `output` says is missing, in a sentence."""
    libs = re.findall(r"MISSING (\S+):", output)
    libs += re.findall(r"(lib[\w.+-]+\.so[\w.]*): cannot open shared object file", output)
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if libs:
        names = sorted(set(libs))
        pkgs = sorted({_PACKAGES.get(n, f"the package that ships {n}") for n in names})
        return f"missing {', '.join(names)} (apt-get install {' '.join(pkgs)})"
    if "could not connect to display" in output or not display:
        where = f"DISPLAY={display}" if display else "no DISPLAY set"
        xvfb = "installed" if shutil.which("Xvfb") else "not installed (apt-get install xvfb)"
        return f"no X display ({where}; Xvfb, which pytest-xvfb starts, is {xvfb})"
    if "xcb-cursor0 or libxcb-cursor0 is needed" in output:
        return "missing libxcb-cursor.so.0 (apt-get install libxcb-cursor0)"
    lines = [ln for ln in output.strip().splitlines() if ln.strip()]
    last = lines[-1] if lines else f"exit status {returncode}"
    return f"Qt cannot start on {os.environ['QT_QPA_PLATFORM']!r}: {last}"


@functools.cache
def viewer_unavailable() -> str | None:
    """None if napari, pytest-qt and a Qt application work here, else what is missing."""
    for module, package in (("napari", "napari"), ("pytestqt", "pytest-qt")):
        if importlib.util.find_spec(module) is None:
            return f"{package} is not installed (pip install 'morphomesh[napari-testing]')"
    out = _probe()
    if out is None or out.returncode == 0:
        return None if out is not None else "a Qt application did not start within 300 s"
    # again, with Qt saying which library it could not load (it then crashes at exit: only
    # its messages are read)
    debug = _probe(QT_DEBUG_PLUGINS="1") or out
    return _missing(out.returncode, out.stderr + out.stdout + debug.stderr + debug.stdout)


def _probe(**env):
    try:
        return subprocess.run(
            [sys.executable, "-c", _PROBE],
            env=dict(os.environ, **env),
            capture_output=True,
            text=True,
            timeout=300,
        )
    except subprocess.TimeoutExpired:
        return None


class _SkippedModule(pytest.File):
    """A test module not imported (Qt could abort the process): its test functions, found by
    name in its source, each skipped with the reason."""

    def collect(self):
        reason = f"napari viewer tests: {viewer_unavailable()}"
        tree = ast.parse(self.path.read_text(encoding="utf-8"), filename=str(self.path))
        for node in tree.body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name.startswith(
                "test"
            ):
                yield _SkippedTest.from_parent(
                    self, name=node.name, reason=reason, line=node.lineno - 1
                )


class _SkippedTest(pytest.Item):
    """A viewer test of a module not imported, skipped (by its mark, at set-up)."""

    def __init__(self, *, reason: str, line: int, **kwargs):
        super().__init__(**kwargs)
        self.line = line
        self.add_marker(pytest.mark.skip(reason=reason))

    def runtest(self):  # never reached: the skip mark stops it at set-up
        raise AssertionError("a skipped viewer test ran")

    def reportinfo(self):
        return self.path, self.line, self.name


def pytest_pycollect_makemodule(module_path, parent):
    if viewer_unavailable() is not None:
        return _SkippedModule.from_parent(parent, path=module_path)
    return None


def pytest_collection_modifyitems(items):
    for item in items:
        if "tests/napari" in str(item.fspath).replace("\\", "/"):
            item.add_marker(pytest.mark.napari)
