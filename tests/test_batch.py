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
