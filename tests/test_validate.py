import numpy as np
import pytest
from skimage import data

import morphomesh
from morphomesh._validate import as_mask


def test_binary_images_are_masks():
    lab = np.zeros((5, 6), np.int32)
    lab[1:3, 1:3] = 7
    x = as_mask(lab)
    assert x.dtype == bool and x.sum() == 4
    assert as_mask(lab.astype(bool)).sum() == 4
    assert as_mask((lab > 0).astype(np.uint8)).sum() == 4  # 0/1
    assert as_mask(np.where(lab > 0, 255, 0).astype(np.uint8)).sum() == 4  # 0/255
    assert as_mask(np.where(lab > 0, 200, 100)).sum() == 4  # two values: X is the larger
    assert as_mask(np.full((3, 3), 5)).all() and not as_mask(np.zeros((3, 3), int)).any()


def test_integer_images_with_more_values_are_not_masks_unless_told():
    coins = data.coins()
    with pytest.raises(ValueError, match="threshold=") as err:
        as_mask(coins, name="coins")
    msg = str(err.value)
    assert "mesh_labels" in msg and "distinct values" in msg and "coins" in msg
    with pytest.raises(ValueError, match="mesh_labels"):
        morphomesh.mesh_image(coins)
    lab = np.zeros((6, 6), np.uint16)
    lab[1:3, 1:3], lab[4:, 4:] = 3, 12
    with pytest.raises(ValueError, match="mesh_labels"):
        morphomesh.mesh_image(lab)
    assert as_mask(lab, threshold=0).sum() == 8  # told: X = labels > 0
    assert as_mask(coins, threshold="otsu").any() and as_mask(coins, threshold="Otsu").any()


def test_threshold_must_be_a_number_or_otsu():
    g = np.linspace(0, 1, 16).reshape(4, 4)
    with pytest.raises(ValueError, match="threshold must be a number or 'otsu'"):
        as_mask(g, threshold="half")
    with pytest.raises(TypeError, match="threshold must be a number or 'otsu', got list"):
        as_mask(g, threshold=[0.5])
    with pytest.raises(TypeError, match="threshold"):
        as_mask(g, threshold=True)
    with pytest.raises(ValueError, match="threshold must be a finite number, got nan"):
        as_mask(g, threshold=np.float64("nan"))


def test_grey_float_message_is_for_python():
    g = np.random.default_rng(0).random((20, 20))
    with pytest.raises(ValueError) as err:
        morphomesh.mesh_image(g)
    msg = str(err.value)
    assert "grey image" in msg and "threshold=" in msg and "'otsu'" in msg
    assert "command line" not in msg and "np." not in msg and "float64" not in msg
    assert "mesh_labels" not in msg  # floats are not labels
    with pytest.raises(ValueError) as err:
        morphomesh.mesh_image(np.ones((8, 8), bool), connectivity=np.int64(3))
    assert "np." not in str(err.value) and "got 3" in str(err.value)


def test_float_zero_one_accepted_grey_rejected():
    f = np.zeros((4, 4))
    f[1, 1] = 1.0
    assert as_mask(f).sum() == 1
    g = np.linspace(0, 1, 16).reshape(4, 4)
    with pytest.raises(ValueError, match="grey image.*threshold"):
        as_mask(g)
    assert as_mask(g, threshold=0.5).sum() == 8


@pytest.mark.parametrize(
    "bad, exc, words",
    [
        (np.zeros((2, 3, 4, 5), bool), ValueError, r"2D image.*\(2, 3, 4, 5\)"),
        (np.zeros((6, 5, 3), np.uint8), ValueError, "colour image.*voxel_size"),
        (np.zeros(5, bool), ValueError, "2D image"),
        (np.zeros((0, 4), bool), ValueError, "empty"),
        (np.array([[0.0, np.nan]]), ValueError, "NaN"),
        (np.array([["a", "b"]]), TypeError, "numeric"),
        (np.array([[1 + 1j, 0]]), TypeError, "numeric"),
    ],
)
def test_bad_images(bad, exc, words):
    with pytest.raises(exc, match=words):
        morphomesh.mesh_image(bad)


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"spacing": 0}, "spacing must be > 0"),
        ({"spacing": -2.0}, "spacing must be > 0"),
        ({"interior_spacing": float("nan")}, "interior_spacing must be finite"),
        ({"thin_radius": 0}, "thin_radius must be > 0"),
        ({"thin_factor": 0.5}, "thin_factor must be >= 1"),
        ({"connectivity": 3}, "connectivity must be 1"),
        ({"tolerance": 2.0}, "tolerance must be between"),
        ({"min_angle": 40}, "min_angle must be at most 33"),
    ],
)
def test_bad_parameters(kw, words):
    with pytest.raises(ValueError, match=words):
        morphomesh.mesh_image(np.ones((8, 8), bool), **kw)


def test_unknown_parameter_and_bad_seed():
    with pytest.raises(TypeError, match="unexpected keyword argument 'lambda_'"):
        morphomesh.mesh_image(np.ones((8, 8), bool), lambda_=3)
    with pytest.raises(ValueError, match="seed must be >= 0, got -1"):
        morphomesh.mesh_image(np.ones((8, 8), bool), seed=-1)
    with pytest.raises(TypeError, match="seed must be an integer"):
        morphomesh.mesh_image(np.ones((8, 8), bool), seed=1.5)
    with pytest.raises(TypeError, match="spacing must be a number"):
        morphomesh.mesh_image(np.ones((8, 8), bool), spacing="3")
