"""Viewer tests: a real napari viewer, headless (Xvfb through pytest-xvfb, Qt on xcb).

On a machine that cannot show a viewer (no X display, or Qt's xcb platform or OpenGL missing)
they are skipped with Qt's own words for what is missing, and the other tests run: without
this, pytest-qt's QApplication aborts the whole run ("Fatal Python error: Aborted").
"""

import ctypes.util
import os
import subprocess
import sys

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
pytest.importorskip("napari")
pytest.importorskip("pytestqt")

#: Starts a Qt application as the viewer tests will (in a child process: Qt aborts the process
#: it cannot start in).
_PROBE = "from qtpy.QtWidgets import QApplication; QApplication([])"


def _no_viewer() -> str | None:
    """What keeps a napari viewer from starting here, or None."""
    if ctypes.util.find_library("GL") is None:
        return "OpenGL (libGL) is not installed"
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=120
    )
    if out.returncode == 0:
        return None
    said = [line.strip() for line in out.stderr.splitlines() if line.startswith("qt.")]
    why = "; ".join(said) or (out.stderr.strip().splitlines() or ["Qt failed to start"])[0]
    display = os.environ.get("DISPLAY")
    where = f"DISPLAY={display}" if display else "no X display (Xvfb, started by pytest-xvfb)"
    return f"Qt cannot start a viewer here ({where}): {why}"


def pytest_collection_modifyitems(items):
    viewer = [i for i in items if "tests/napari" in str(i.fspath).replace("\\", "/")]
    why = _no_viewer() if viewer else None
    for item in viewer:
        item.add_marker(pytest.mark.napari)
        if why is not None:
            item.add_marker(pytest.mark.skip(reason=why))
