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


def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "morphomesh", "--quiet", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def _write_png(path, arr):
    from skimage import io as skio

    skio.imsave(str(path), arr, check_contrast=False)


def test_mesh_a_png_with_report_and_overlay(tmp_path):
    import numpy as np

    import morphomesh

    seg = (morphomesh.article_shape() * 255).astype(np.uint8)
    _write_png(tmp_path / "seg.png", seg)
    out = _run(
        str(tmp_path / "seg.png"),
        "-o",
        str(tmp_path / "m.msh"),
        "--pixel-size",
        "0.5",
        "--report",
        str(tmp_path / "r.json"),
        "--overlay",
        str(tmp_path / "o.png"),
        "--phase-names",
        "matrix,particles",
    )
    assert out.returncode == 0, out.stderr
    assert "wrote" in out.stdout
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["ok"] and rep["topology"]["match"]
    m = morphomesh.read_mesh(tmp_path / "m.msh", pixel_size=0.5)
    assert m.shape == seg.shape
    assert (tmp_path / "o.png").stat().st_size > 1000
    text = (tmp_path / "m.msh").read_text()
    assert '"particles"' in text and '"left"' in text


def test_grey_images_need_a_threshold(tmp_path):
    import numpy as np

    grey = (np.random.default_rng(0).random((40, 50)) * 255).astype(np.uint8)
    _write_png(tmp_path / "grey.png", grey)
    out = _run(str(tmp_path / "grey.png"))
    assert out.returncode == 2 and "--threshold" in out.stderr and "Traceback" not in out.stderr
    out = _run(str(tmp_path / "grey.png"), "--threshold", "otsu", "-o", str(tmp_path / "g.vtu"))
    assert out.returncode == 0, out.stderr
    assert "checks: all pass" in out.stdout
    assert (tmp_path / "g.vtu").exists()


def test_bad_inputs_exit_2_with_one_line(tmp_path):
    import numpy as np
    import tifffile

    tifffile.imwrite(tmp_path / "stack.tif", np.zeros((3, 20, 20), np.uint8))
    cases = [
        ((str(tmp_path / "stack.tif"),), "2D image is needed"),
        ((str(tmp_path / "missing.png"),), "no such image"),
        (("--sample", "article", "-o", str(tmp_path / "a.stl")), "unknown mesh format"),
        (("--sample", "article", "-o", str(tmp_path / "no" / "a.msh")), "does not exist"),
        (
            ("--sample", "article", "--pixel-size", "nan", "-o", str(tmp_path / "a.msh")),
            "pixel_size",
        ),
    ]
    for args, words in cases:
        out = _run(*args)
        assert out.returncode == 2, (args, out.stderr)
        assert words in out.stderr and "Traceback" not in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stack.tif"]


def test_label_images_need_labels_and_mesh_each_label(tmp_path):
    import numpy as np
    import tifffile

    import morphomesh

    lab = morphomesh.load_sample("nuclei")[:96, :96].astype(np.uint16)
    tifffile.imwrite(tmp_path / "lab.tif", lab)
    out = _run(str(tmp_path / "lab.tif"), "-o", str(tmp_path / "a.msh"))
    assert out.returncode == 2 and "--labels" in out.stderr and "Traceback" not in out.stderr
    assert not (tmp_path / "a.msh").exists()
    out = _run(str(tmp_path / "lab.tif"), "-o", str(tmp_path / "a.msh"), "--labels")
    assert out.returncode == 0, out.stderr
    assert "checks: all pass" in out.stdout
    back = morphomesh.read_mesh(tmp_path / "a.msh")
    assert set(np.unique(back.phase)) == set(np.unique(lab))
    # the batch command too, with the number of labels in its summary
    out = subprocess.run(
        [sys.executable, "-m", "morphomesh", "batch", str(tmp_path / "lab.tif"), "-o",
         str(tmp_path / "out"), "--labels", "--quiet", "--workers", "1"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    import csv

    rows = list(csv.DictReader(open(tmp_path / "out" / "summary.csv")))
    assert rows[0]["ok"] == "True" and int(rows[0]["labels"]) == len(np.unique(lab))
