"""Viewer tests: a real napari viewer, headless (Xvfb through pytest-xvfb, Qt on xcb)."""

import os

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
pytest.importorskip("napari")
pytest.importorskip("pytestqt")


def pytest_collection_modifyitems(items):
    for item in items:
        if "tests/napari" in str(item.fspath).replace("\\", "/"):
            item.add_marker(pytest.mark.napari)
