import csv
import subprocess
import sys

import numpy as np
import pytest

import morphomesh

pytest.importorskip("dask")
tifffile = pytest.importorskip("tifffile")


@pytest.fixture
def images(tmp_path):
    from skimage import io as skio

    src = tmp_path / "in"
    src.mkdir()
    for k in range(2):
        m = morphomesh.synthetic_micrograph((64, 80), n_particles=8, mean_radius=6, seed=k)
        skio.imsave(str(src / f"img{k}.png"), (m * 255).astype(np.uint8), check_contrast=False)
    stack = np.stack(
        [
            morphomesh.synthetic_micrograph((48, 48), n_particles=5, mean_radius=5, seed=10 + k)
            for k in range(3)
        ]
    )
    tifffile.imwrite(src / "stack.tif", stack.astype(np.uint8))
    grey = (np.random.default_rng(0).random((30, 30)) * 255).astype(np.uint8)
    skio.imsave(str(src / "grey.png"), grey, check_contrast=False)
    return src


def test_expand_inputs_splits_stacks(images):
    from morphomesh.batch import expand_inputs

    items = expand_inputs([str(images)])
    names = [it.name for it in items]
    assert names == ["grey", "img0", "img1", "stack_z000", "stack_z001", "stack_z002"]
    assert [it.name for it in expand_inputs([str(images / "img*.png")])] == ["img0", "img1"]
    with pytest.raises(ValueError, match="no PNG or TIFF"):
        expand_inputs([str(images / "nothing*.png")])


def test_batch_in_local_processes(images, tmp_path):
    from morphomesh.batch import batch_mesh

    out = tmp_path / "out"
    rows = batch_mesh([str(images)], out, suffix=".vtu", workers=2, spacing=8)
    by = {r["name"]: r for r in rows}
    assert not by["grey"]["ok"] and "threshold" in by["grey"]["error"]
    for name in ("img0", "img1", "stack_z000", "stack_z001", "stack_z002"):
        assert by[name]["ok"], by[name]
        assert (out / f"{name}.vtu").exists() and (out / f"{name}.json").exists()
        assert by[name]["hausdorff_contour"] < 1
    m = morphomesh.read_mesh(out / "stack_z001.vtu")
    assert m.shape == (48, 48)
    with open(out / "summary.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 6 and {r["name"] for r in table} == set(by)


def test_batch_command_on_a_local_cluster(images, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tcp://",
        host="127.0.0.1",  # loopback only
        dashboard_address=None,
    ) as cluster:
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "morphomesh",
                "batch",
                str(images / "img*.png"),
                str(images / "stack.tif"),
                "-o",
                str(tmp_path / "o"),
                "--scheduler",
                cluster.scheduler_address,
                "--quiet",
            ],
            capture_output=True,
            text=True,
            timeout=300,
        )
    assert out.returncode == 0, out.stdout + out.stderr
    assert "5 of 5 images meshed" in out.stdout
    assert len(list((tmp_path / "o").glob("*.msh"))) == 5


def test_batch_command_bad_input(tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "morphomesh",
            "batch",
            str(tmp_path / "none*.png"),
            "-o",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2 and "no PNG or TIFF image" in out.stderr
    assert "Traceback" not in out.stderr


def _batch(*args):
    return subprocess.run(
        [sys.executable, "-m", "morphomesh", "batch", "--quiet", "--workers", "1", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_batch_checks_its_arguments_before_any_work(images, tmp_path):
    out_dir = tmp_path / "o"
    for args, words in (
        (("--pixel-size", "nan"), "--pixel-size must be a finite number > 0"),
        (("--spacing", "0"), "--spacing must be > 0"),
        (("--min-angle", "40"), "--min-angle must be at most"),
        (("--labels", "--threshold", "3"), "not both"),
        (("--workers", "0"), "--workers must be >= 1"),
        (("--abaqus-element", "C3D4"), "--abaqus-element must be one of CPS3"),
    ):
        out = _batch(str(images / "img0.png"), "-o", str(out_dir), *args)
        assert out.returncode == 2, (args, out.stdout, out.stderr)
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and words in lines[0] and "Traceback" not in out.stderr
    assert not out_dir.exists()  # nothing made, not even the folder


def test_batch_grey_images_need_a_threshold_and_no_report_is_faster(images, tmp_path):
    from morphomesh.batch import batch_mesh

    rows = batch_mesh([str(images / "grey.png"), str(images / "img0.png")], tmp_path / "o",
                      workers=1, report=False)  # fmt: skip
    by = {r["name"]: r for r in rows}
    assert not by["grey"]["ok"] and "--threshold" in by["grey"]["error"]
    assert "--labels" in by["grey"]["error"]  # 8-bit integer: a label image or a grey image
    assert by["img0"]["ok"] and by["img0"]["triangles"] > 0 and by["img0"]["report"] == ""
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["img0.msh", "summary.csv"]
    with pytest.raises(ValueError, match="pixel_size"):
        batch_mesh([str(images / "img0.png")], tmp_path / "p", pixel_size=0)
    assert not (tmp_path / "p").exists()


def test_batch_files_follow_the_umask_and_stale_temporaries_go(images, tmp_path):
    import os
    import stat

    from morphomesh.io import _atomic as mio

    out_dir = tmp_path / "o"
    out_dir.mkdir()
    stale = out_dir / f".img0.msh.morphomesh-tmp-{mio._HOST}-999999999-abcdefgh.msh"
    stale.write_text("half")
    out = subprocess.run(
        [sys.executable, "-m", "morphomesh", "batch", str(images / "img*.png"), "-o",
         str(out_dir), "--quiet", "--workers", "1"],
        capture_output=True, text=True, timeout=300, preexec_fn=lambda: os.umask(0o022),
    )  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == ["img0.json", "img0.msh", "img1.json", "img1.msh", "summary.csv"]
    assert {stat.S_IMODE(p.stat().st_mode) for p in out_dir.iterdir()} == {0o644}
