import json
import subprocess
import sys


def test_python_m_morphomesh_meshes_the_sample():
    out = subprocess.run(
        [sys.executable, "-m", "morphomesh", "--quiet"], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert "Hausdorff" in out.stdout and "checks: all pass" in out.stdout


def test_json_report():
    out = subprocess.run(
        [sys.executable, "-m", "morphomesh", "--quiet", "--json", "--sample", "article"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    rep = json.loads(out.stdout)
    assert rep["ok"] is True and rep["hausdorff_contour"] < 1


def test_bad_argument_exits_2_without_traceback():
    out = subprocess.run(
        [sys.executable, "-m", "morphomesh", "--spacing", "-3"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2
    assert "Traceback" not in out.stderr and "spacing must be > 0" in out.stderr
