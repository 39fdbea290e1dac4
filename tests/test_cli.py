import json
import subprocess
import sys

import pytest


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


def _env():
    """The environment of a subprocess that imports this morphomesh whatever its folder."""
    import os
    from pathlib import Path

    import morphomesh

    src = str(Path(morphomesh.__file__).resolve().parents[1])
    return dict(os.environ, PYTHONPATH=os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]))


def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "morphomesh", "--quiet", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        env=_env(),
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
        (
            (str(tmp_path / "stack.tif"), "--overlay", str(tmp_path / "o.png")),
            "--overlay draws a 2D image",
        ),
        ((str(tmp_path / "stack.tif"), "--voxel-size", "1,2"), "three numbers"),
        ((str(tmp_path / "missing.png"),), "no such image"),
        (("--sample", "article", "-o", str(tmp_path / "a.stl")), "unknown mesh format"),
        (("--sample", "article", "-o", str(tmp_path / "no" / "a.msh")), "does not exist"),
        (
            ("--sample", "article", "--pixel-size", "nan", "-o", str(tmp_path / "a.msh")),
            "--pixel-size",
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


# --- inputs that cannot be misread -----------------------------------------------------------


def _one_line_error(out, *words):
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def test_a_grey_uint8_micrograph_is_not_a_mask(tmp_path):
    from skimage import data

    _write_png(tmp_path / "coins.png", data.coins())
    line = _one_line_error(_run(str(tmp_path / "coins.png")), "--threshold", "--labels")
    assert "250 distinct values" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["coins.png"]


def test_a_stardist_label_image_points_to_labels(tmp_path):
    import numpy as np
    import tifffile

    import morphomesh

    lab = morphomesh.load_sample("nuclei").astype(np.uint16)  # instance labels, as StarDist's
    tifffile.imwrite(tmp_path / "lab.tif", lab)
    line = _one_line_error(_run(str(tmp_path / "lab.tif")), "--labels", "label image")
    assert "grey image" not in line.split(":")[1]  # not called a grey image
    _write_png(tmp_path / "lab.png", lab)
    _one_line_error(_run(str(tmp_path / "lab.png")), "--labels")


def test_colour_images_get_their_own_message(tmp_path):
    import numpy as np
    from skimage import data

    rgb = data.astronaut()[:80, :90]
    _write_png(tmp_path / "rgb.png", rgb)
    rgba = np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)])
    rgba[:5, :5, 3] = 0
    _write_png(tmp_path / "rgba.png", rgba)
    for name, kind in (("rgb.png", "RGB"), ("rgba.png", "RGBA")):
        line = _one_line_error(_run(str(tmp_path / name)), "colour image", kind, "channel")
        assert "--threshold" in line
        _one_line_error(_run(str(tmp_path / name), "--labels"), "colour image", "one channel")
    # with a threshold the luminance is meshed; a grey image stored as RGB is grey
    out = _run(str(tmp_path / "rgb.png"), "--threshold", "otsu", "--no-report")
    assert out.returncode == 0, out.stderr
    seg = np.zeros((40, 50), np.uint8)
    seg[10:30, 10:40] = 255
    _write_png(tmp_path / "grey_as_rgb.png", np.dstack([seg] * 3))
    out = _run(str(tmp_path / "grey_as_rgb.png"))
    assert out.returncode == 0, out.stderr


def test_garbage_or_empty_files_are_not_images(tmp_path):
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "garbage.png").write_bytes(b"this is not an image\n" * 20)
    (tmp_path / "garbage.tif").write_bytes(b"II*\x00" + bytes(60))
    (tmp_path / "notes.tif").write_text("a text file named .tif\n")
    for name in ("empty.png", "garbage.png", "garbage.tif", "notes.tif"):
        line = _one_line_error(_run(str(tmp_path / name)), "not an image", name)
        assert "plugin" not in line and "imageio" not in line
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".msh"]


# --- a command line that shows what it can do --------------------------------------------------


def test_help_shows_defaults_batch_and_every_parameter():
    out = subprocess.run(
        [sys.executable, "-m", "morphomesh", "--help"], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0
    text = " ".join(out.stdout.split())
    from morphomesh import MeshParams

    p = MeshParams()
    for opt, field in (
        ("--spacing", "spacing"), ("--interior-spacing", "interior_spacing"),
        ("--min-angle", "min_angle"), ("--tolerance", "tolerance"),
        ("--thin-radius", "thin_radius"), ("--k-max", "k_max"), ("--smoothing", "smoothing"),
        ("--connectivity", "connectivity"), ("--seed", "seed"),
    ):  # fmt: skip
        assert opt in text and f"default {getattr(p, field)}" in text, opt
    for words in ("morphomesh batch", "--version", "--abaqus-element", "CPE3",
                  "--no-report", "--overlay-scale", ".svg", "--labels", "default 1.0",
                  "-v, --verbose"):  # fmt: skip
        assert words in text, words
    version = subprocess.run(
        [sys.executable, "-m", "morphomesh", "--version"], capture_output=True, text=True
    )
    import morphomesh

    assert (
        version.returncode == 0 and version.stdout.strip() == f"morphomesh {morphomesh.__version__}"
    )


def test_parameters_reach_the_mesh_and_are_checked_first(tmp_path):
    import numpy as np

    seg = np.zeros((60, 70), np.uint8)
    seg[10:50, 12:58] = 255
    _write_png(tmp_path / "seg.png", seg)
    out = _run(str(tmp_path / "seg.png"), "-o", str(tmp_path / "a.inp"), "--abaqus-element",
               "CPE3", "--min-angle", "20", "--smoothing", "0", "--k-max", "2",
               "--thin-radius", "1.5", "--tolerance", "0.8", "--connectivity", "1",
               "--json")  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "*ELEMENT, TYPE=CPE3" in (tmp_path / "a.inp").read_text().upper().replace("  ", " ")
    assert "wrote" in out.stderr and json.loads(out.stdout)["ok"]  # --json: stdout is JSON only
    for args, words in (
        (("--min-angle", "40"), "--min-angle must be at most"),
        (("--tolerance", "3"), "--tolerance must be between"),
        (("--k-max", "0.5"), "--k-max must be >= 1"),
        (("--thin-radius", "0"), "--thin-radius must be > 0"),
        (("--smoothing", "-1"), "--smoothing must be between 0 and 100"),
        (("--connectivity", "3"), "invalid choice"),
        (("--abaqus-element", "C3D8"), "--abaqus-element must be one of CPS3"),
        (("--abaqus-element", "C3D4"), "--abaqus-element C3D4 is a tetrahedron"),
        (("--no-report", "--report", "r.json"), "--no-report"),
        (("--labels", "--threshold", "3"), "not both"),
        (("--overlay-scale", "0"), "--overlay-scale"),
        (("--phase-names", "a,a"), "must differ"),
    ):
        _one_line_error(_run(str(tmp_path / "seg.png"), *args), words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.inp", "seg.png"]


def test_without_output_the_mesh_goes_beside_the_image(tmp_path):
    import numpy as np

    seg = np.zeros((50, 60), np.uint8)
    seg[10:40, 10:50] = 1
    _write_png(tmp_path / "seg.png", seg)
    out = _run("seg.png", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "wrote seg.msh" in out.stdout and (tmp_path / "seg.msh").exists()
    sub = tmp_path / "sub"
    sub.mkdir()
    _write_png(sub / "b.png", seg)
    out = _run(str(sub / "b.png"), "--no-report")
    assert out.returncode == 0 and f"wrote {sub / 'b.msh'}" in out.stdout
    assert "report skipped" in out.stdout
    out = _run("--sample", "article", "--no-report", cwd=tmp_path)  # a sample: says so
    assert "the mesh was not written" in out.stdout


def test_verbose_prints_the_time_of_every_step(tmp_path):
    out = _run("--sample", "article", "-o", str(tmp_path / "a.msh"), "-v")
    assert out.returncode == 0, out.stderr
    steps = out.stderr.strip().splitlines()[-1]
    for step in ("imports", "read", "contour", "pslg", "triangulation", "report", "write",
                 "total wall"):  # fmt: skip
        assert f"{step} " in steps and " s" in steps, step


def test_xdmf_says_it_wrote_the_h5(tmp_path):
    pytest.importorskip("h5py")
    out = _run("--sample", "article", "-o", str(tmp_path / "m.xdmf"), "--no-report")
    assert out.returncode == 0, out.stderr
    assert f"wrote {tmp_path / 'm.h5'}" in out.stdout and "HDF5" in out.stdout
    assert f"wrote {tmp_path / 'm.xdmf'}" in out.stdout
    for name in ("m_facets.xdmf", "m_facets.h5"):
        assert f"wrote {tmp_path / name} (the " in out.stdout and "facets" in out.stdout


# --- start-up ----------------------------------------------------------------------------------

_PROBE = """
import sys
from morphomesh.cli import main
rc = main(sys.argv[1:])
heavy = sorted({m.split(".")[0] for m in sys.modules} & {"matplotlib", "napari", "dask",
               "distributed", "numba", "imageio", "qtpy", "PyQt5", "pandas"})
# what the command needs of these is loaded without them (see morphomesh._light), and .msh
# files are written without meshio
heavy += sorted(set(sys.modules) & {"scipy.spatial", "scipy.sparse.csgraph", "scipy.linalg",
                "scipy.sparse.linalg", "skimage.morphology", "meshio"})
print("HEAVY", ",".join(heavy), file=sys.stderr)
raise SystemExit(rc)
"""


def test_the_command_imports_only_what_it_uses(tmp_path):
    import numpy as np

    seg = np.zeros((60, 80), np.uint8)
    seg[15:45, 20:60] = 255
    _write_png(tmp_path / "seg.png", seg)
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, "-q", str(tmp_path / "seg.png"), "--overlay",
         str(tmp_path / "o.png"), "--report", str(tmp_path / "r.json")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    heavy = out.stderr.strip().splitlines()[-1]
    # no matplotlib for the overlay, no numba for a small image, no scipy.spatial, csgraph or
    # linalg, no skimage.morphology, no meshio for a .msh file
    assert heavy == "HEAVY", heavy
    out = subprocess.run(
        [sys.executable, "-c", "import sys, morphomesh; morphomesh.__version__; "
         "print(sorted(m for m in ('numpy', 'scipy', 'skimage', 'meshio') if m in sys.modules))"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.stdout.strip() == "[]", out.stdout  # import morphomesh is lazy


def test_every_public_name_is_importable():
    out = subprocess.run(
        [sys.executable, "-c", "import morphomesh as m, morphomesh._skeleton; "
         "assert callable(m.skeleton) and m.skeleton.__name__ == 'skeleton'; "
         "assert all(getattr(m, n) is not None for n in m.__all__); "
         "from morphomesh import *; print(len(m.__all__), m.io.write_mesh is m.write_mesh)"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[1] == "True"


# --- never a partial or wrong file -----------------------------------------------------------


def test_every_destination_is_checked_before_meshing(tmp_path):
    import os

    img = tmp_path / "seg.png"
    import numpy as np

    seg = np.zeros((50, 60), np.uint8)
    seg[10:40, 10:50] = 255
    _write_png(img, seg)
    ok = str(tmp_path / "m.msh")
    cases = [
        (("-o", ok, "--report", str(tmp_path / "no" / "r.json")), "--report", "does not exist"),
        (("-o", ok, "--overlay", str(tmp_path / "no" / "o.png")), "--overlay", "does not exist"),
        (("-o", ok, "--overlay", str(tmp_path / "o.jpg")), "--overlay", ".png"),
        (("-o", ok, "--pixel-size", "nan"), "--pixel-size", "finite"),
        (("-o", ok, "--pixel-size", "-1"), "--pixel-size", "> 0"),
        (("-o", ok, "--report", ok), "same file", "-o"),
        (("--overlay", str(img)), "same file", "input image"),
        (("-o", str(tmp_path)), "is a folder", ""),
        (("-o", "/proc/morphomesh-test.msh"), "/proc/morphomesh-test.msh", "-o"),
        (("-o", ok, "--report", "/proc/morphomesh-test.json"), "/proc/morphomesh-test.json", ""),
        (("-o", "/sys/morphomesh-test.msh"), "/sys/morphomesh-test.msh", ""),
    ]
    for args, *words in cases:
        if "/proc" in " ".join(args) and not os.path.isdir("/proc"):
            continue
        out = subprocess.run(
            [sys.executable, "-m", "morphomesh", str(img), *args],  # progress bar on
            capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        line = _one_line_error(out, *[w for w in words if w])
        assert "morphomesh-tmp" not in line
        assert "contour" not in out.stderr, args  # failed before the first stage
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seg.png"]


def test_nothing_is_written_unless_everything_is(tmp_path, monkeypatch, capsys):
    import morphomesh._overlay as ov
    from morphomesh.cli import main

    def fail(*a, **k):
        raise OSError("no space left on device")

    monkeypatch.setattr(ov, "write_overlay", fail)
    rc = main(["-q", "--sample", "article", "-o", str(tmp_path / "m.xdmf"), "--report",
               str(tmp_path / "r.json"), "--overlay", str(tmp_path / "o.png")])  # fmt: skip
    assert rc == 2 and "no space left" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # neither the mesh, its .h5, nor the report


@pytest.mark.parametrize(
    "command, names, out, words",
    [
        ([], "0=x,0=y", "m.msh", "label 0 is named twice ('x' and 'y')"),
        ([], "0=x, 00=y", "m.msh", "label 0 is named twice"),
        ([], "1a,2b", "m.inp", "for .inp: Abaqus names must start with a letter; '1a'"),
        ([], "0=Mat,1=mat", "m.inp", "Abaqus names ignore case"),
        (["batch"], "0=x,0=y", "outdir", "label 0 is named twice"),
        (["batch", "--format", ".inp"], "1a,2b", "outdir", "'1a' does not"),
    ],
)
def test_phase_names_are_checked_before_any_work(
    tmp_path, monkeypatch, capsys, command, names, out, words
):
    """A label named twice, or names the output format cannot hold, exit 2 before the image
    is read or meshed."""
    import morphomesh._pipeline as pipeline
    import morphomesh.batch as batch
    from morphomesh.cli import main

    def meshed(*a, **k):
        raise AssertionError("meshed before the arguments were checked")

    for module, name in ((pipeline, "mesh_image"), (pipeline, "mesh_labels"),
                         (batch, "batch_mesh")):  # fmt: skip
        monkeypatch.setattr(module, name, meshed)
    where = ["-o", str(tmp_path / out)]
    source = [str(tmp_path / "none.png")] if command else ["--sample", "article"]
    rc = main([*command, "-q", *source, *where, "--phase-names", names])
    err = capsys.readouterr().err
    assert rc == 2, err
    for w in words.split("; "):
        assert w in err
    assert not list(tmp_path.iterdir())


def test_files_follow_the_umask_through_the_command(tmp_path):
    import os
    import stat

    pytest.importorskip("h5py")
    for mask, mode in ((0o022, 0o644), (0o027, 0o640)):
        d = tmp_path / f"u{mask:o}"
        d.mkdir()
        out = subprocess.run(
            [sys.executable, "-m", "morphomesh", "-q", "--sample", "article", "-o",
             str(d / "m.xdmf"), "--report", str(d / "r.json"), "--overlay", str(d / "o.svg")],
            capture_output=True, text=True, timeout=300,
            preexec_fn=lambda mask=mask: os.umask(mask),
        )  # fmt: skip
        assert out.returncode == 0, out.stderr
        modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in d.iterdir()}
        names = ["m.xdmf", "m.h5", "m_facets.xdmf", "m_facets.h5", "r.json", "o.svg"]
        assert modes == dict.fromkeys(names, mode), modes


def test_an_output_symlink_stays_a_link(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "real" / "t.msh").write_text("old")
    (tmp_path / "m.msh").symlink_to(tmp_path / "real" / "t.msh")
    out = _run("--sample", "article", "-o", str(tmp_path / "m.msh"), "--no-report")
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "m.msh").is_symlink()
    assert (tmp_path / "real" / "t.msh").read_text().startswith("$MeshFormat")


# --- the overlay -------------------------------------------------------------------------------


def test_overlay_draws_the_image_at_its_resolution_png_and_svg(tmp_path):
    import xml.etree.ElementTree as ET

    import numpy as np
    from PIL import Image
    from skimage import data

    grey = data.coins()[:100, :120]
    _write_png(tmp_path / "coins.png", grey)
    args = [str(tmp_path / "coins.png"), "--threshold", "110", "-o", str(tmp_path / "c.msh")]
    out = _run(*args, "--overlay", str(tmp_path / "o.png"))
    assert out.returncode == 0, out.stderr
    im = np.asarray(Image.open(tmp_path / "o.png").convert("RGB"))
    assert im.shape[1] == 1200 and im.shape[0] > 1000  # 10 px per image pixel, legend below
    # the micrograph is under the mesh, not the 2-valued mask: many grey levels survive
    assert len(np.unique(im[:1000].reshape(-1, 3), axis=0)) > 200
    out = _run(*args, "--overlay", str(tmp_path / "o2.png"), "--overlay-scale", "2")
    assert np.asarray(Image.open(tmp_path / "o2.png")).shape[1] == 240
    out = _run(*args, "--overlay", str(tmp_path / "o.svg"), "--phase-names", "matrix,coin")
    assert out.returncode == 0, out.stderr
    svg = ET.parse(tmp_path / "o.svg").getroot()
    ns = "{http://www.w3.org/2000/svg}"
    assert len(svg.findall(f".//{ns}path")) == 4  # two phases, the edges, the interfaces
    assert len(svg.findall(f".//{ns}image")) == 1  # the micrograph
    texts = [t.text for t in svg.iter(f"{ns}text")]
    assert texts[:2] == ["matrix", "coin"] and "pixel in the wrong phase: 0" in texts


def test_overlay_marks_the_pixels_in_the_wrong_phase(tmp_path):
    import numpy as np
    from PIL import Image

    import morphomesh
    from morphomesh._overlay import write_overlay

    x = np.zeros((40, 50), bool)
    x[10:30, 10:40] = True
    m = morphomesh.mesh_image(x, report=False).mesh
    wrong = x.copy()
    wrong[20, 25] = False  # one pixel the mesh puts in the other phase
    write_overlay(tmp_path / "w.png", x, m, labels=wrong.astype(int), scale=4)
    im = np.asarray(Image.open(tmp_path / "w.png").convert("RGB"))
    red = np.all(im == (230, 0, 0), axis=2)
    assert red[:160].sum() == 16 and red[80:84, 100:104].all()  # the pixel, 4 x 4
    write_overlay(tmp_path / "w.svg", x, m, labels=wrong.astype(int))
    assert "pixel in the wrong phase: 1" in (tmp_path / "w.svg").read_text()


def test_homogenize_prints_the_effective_tensor(tmp_path):
    """`morphomesh homogenize IMAGE --k ...`: by default a periodic mesh and periodic
    fluctuations, so a laminate of stripes along the rows gives the arithmetic mean along them
    and the harmonic mean across (exact); --dirichlet gives the kinematic tensor (exact along the
    layers, above the harmonic mean across); --json says which; one line on error."""
    import numpy as np
    from PIL import Image

    m = np.zeros((40, 60), np.uint8)
    m[:, 20:40] = 255
    Image.fromarray(m).save(tmp_path / "lam.png")

    def run(*args):
        return subprocess.run([sys.executable, "-m", "morphomesh", "homogenize", *args],
                              capture_output=True, text=True, timeout=300, env=_env())  # fmt: skip

    arithmetic, harmonic = 2 / 3 * 1 + 1 / 3 * 10, 1 / (2 / 3 / 1 + 1 / 3 / 10)
    out = run(str(tmp_path / "lam.png"), "--k", "1,10", "--json", "-q")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    K = np.array(res["tensor"])
    assert res["quantity"] == "conductivity" and res["boundary"] == "periodic"
    assert res["periodic_mesh"] and res["side_pairs"] > 0
    np.testing.assert_allclose(np.diag(K), [arithmetic, harmonic], rtol=1e-8)
    assert abs(K[0, 1]) < 1e-8 * arithmetic
    text = run(str(tmp_path / "lam.png"), "--k", "1,10", "-q", "--element", "P2")
    assert text.returncode == 0, text.stderr
    assert "periodic fluctuations (periodic mesh, " in text.stdout and ", P2," in text.stdout

    for flag in (["--dirichlet"], ["--boundary", "dirichlet"]):
        out = run(str(tmp_path / "lam.png"), "--k", "1,10", "--json", "-q", *flag)
        assert out.returncode == 0, out.stderr
        res = json.loads(out.stdout)
        Kd = np.array(res["tensor"])
        assert res["boundary"] == "dirichlet" and not res["periodic_mesh"]
        assert abs(Kd[0, 0] - arithmetic) < 1e-9  # along the layers: arithmetic
        assert harmonic * (1 + 1e-3) < Kd[1, 1] < 4.0  # across: above the periodic value
    text = run(str(tmp_path / "lam.png"), "--k", "1,10", "-q", "--dirichlet")
    assert "kinematic (Dirichlet) sides" in text.stdout
    bad = run(str(tmp_path / "lam.png"), "--k", "1", "-q")
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "morphomesh homogenize: error: --k needs 2 values (one per phase or label), got 1"
    ]
    help_text = " ".join(run("--help").stdout.split())
    assert "--dirichlet" in help_text and "--boundary {periodic,dirichlet}" in help_text
    assert "--periodic " not in help_text  # homogenize picks the mesh from --boundary


def test_periodic_flag_gives_a_mesh_whose_sides_match(tmp_path):
    """`morphomesh IMAGE --periodic`: objects cut by the sides continue across them, the
    summary says the sides match and how many vertex pairs; the written mesh's opposite sides
    match vertex for vertex (read back, paired by coordinates)."""
    import numpy as np

    import morphomesh

    seg = np.zeros((48, 64), np.uint8)
    seg[:, 40:60] = 255  # a layer
    seg[30:44, :12] = 255  # cut by the left side: it goes on at the right side
    seg[30:44, 58:] = 255
    _write_png(tmp_path / "seg.png", seg)
    out = _run(str(tmp_path / "seg.png"), "-o", str(tmp_path / "p.msh"), "--periodic")
    assert out.returncode == 0, out.stderr
    line = [x for x in out.stdout.splitlines() if x.startswith("periodic:")]
    assert len(line) == 1 and line[0].startswith("periodic: sides match (")
    assert "topology on the torus kept" in out.stdout
    back = morphomesh.read_mesh(tmp_path / "p.msh")
    pairs = morphomesh.periodic_pairs_of(back)  # raises if a side vertex has no partner
    assert f"({len(pairs)} side vertex pairs)" in line[0]
    H, W = back.shape
    left = np.isclose(back.points[:, 1], -0.5).sum()
    bottom = np.isclose(back.points[:, 0], H - 0.5).sum()
    assert len(pairs) == left + bottom and left >= 3 and bottom >= 3
    # without --periodic the mesh of this image has unmatched sides
    out = _run(str(tmp_path / "seg.png"), "-o", str(tmp_path / "w.msh"))
    assert out.returncode == 0, out.stderr
    assert "periodic:" not in out.stdout
    with pytest.raises(ValueError, match="not periodic"):
        morphomesh.periodic_pairs_of(morphomesh.read_mesh(tmp_path / "w.msh"))
    # --no-report still says it
    out = _run(str(tmp_path / "seg.png"), "-o", str(tmp_path / "q.msh"), "--periodic",
               "--no-report")  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "side vertex pairs (not checked)" in out.stdout
    help_text = " ".join(_run("--help").stdout.split())
    assert "--periodic" in help_text and "one tile of a periodic medium" in help_text
