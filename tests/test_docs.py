"""The documentation's scripts run: the worked example and the figure scripts."""

import os
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_heat_conduction_example_gives_a_bounded_conductivity(capsys):
    pytest.importorskip("skfem")
    ns = runpy.run_path(str(DOCS / "examples" / "heat_conduction.py"))
    k = ns["main"]()
    assert 1.0 < k < 10.0
    assert "effective conductivity" in capsys.readouterr().out


@pytest.mark.parametrize("figure", ["method", "density", "staircase"])
def test_figure_scripts_run(tmp_path, figure):
    pytest.importorskip("matplotlib")
    env = dict(os.environ, MORPHOMESH_FIGURES_OUT=str(tmp_path))
    out = subprocess.run(
        [sys.executable, str(DOCS / "figures" / "make_figures.py"), figure],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert len(list(tmp_path.glob("*.png"))) == 1


def test_labels_example_gives_a_bounded_conductivity(capsys):
    pytest.importorskip("skfem")
    ns = runpy.run_path(str(DOCS / "examples" / "labels_conduction.py"))
    k = ns["main"]()
    assert 1.0 < k < 20.0
    assert "effective conductivity" in capsys.readouterr().out


def test_periodic_figure_script_runs(tmp_path):
    pytest.importorskip("matplotlib")
    env = dict(os.environ, MORPHOMESH_FIGURES_OUT=str(tmp_path))
    script = DOCS / "figures" / "make_periodic_figure.py"
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=300
    )
    assert out.returncode == 0, out.stderr
    png = tmp_path / "periodic.png"
    assert png.exists() and png.stat().st_size < 300_000
    assert "502 triangles" in out.stdout  # the figure's numbers, quoted on its page


def test_volume_figure_script_runs(tmp_path):
    pytest.importorskip("matplotlib")
    pytest.importorskip("tetgen")
    env = dict(os.environ, MORPHOMESH_FIGURES_OUT=str(tmp_path))
    script = DOCS / "figures" / "make_volume_figure.py"
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=600
    )
    assert out.returncode == 0, out.stderr
    png = tmp_path / "volume.png"
    assert png.exists() and png.stat().st_size < 300_000
    assert "report ok: True" in out.stdout
