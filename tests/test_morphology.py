import numpy as np
import pytest
from skimage import morphology

from morphomesh import inner_gradient, opening_disk, outer_gradient, thin_zones
from morphomesh._morphology import disk


def test_inner_gradient_of_a_rectangle_is_its_one_pixel_rim():
    x = np.zeros((10, 12), bool)
    x[2:8, 3:10] = True
    g = inner_gradient(x)
    expected = x.copy()
    expected[3:7, 4:9] = False
    assert np.array_equal(g, expected)
    assert not (g & ~x).any()


def test_outer_gradient_is_the_complements_rim():
    x = np.zeros((9, 9), bool)
    x[4, 4] = True
    og = outer_gradient(x)
    assert og.sum() == 4 and not og[4, 4]
    assert outer_gradient(x, footprint="square").sum() == 8


def test_image_border_is_not_contour():
    x = np.ones((6, 6), bool)
    assert not inner_gradient(x).any()
    x[:, 3:] = False
    g = inner_gradient(x)
    assert np.array_equal(np.flatnonzero(g.any(0)), [2])


def test_square_footprint_adds_corner_touching_pixels():
    x = np.ones((7, 7), bool)
    x[3, 3] = False
    assert inner_gradient(x).sum() == 4
    assert inner_gradient(x, footprint="square").sum() == 8
    with pytest.raises(ValueError, match="footprint"):
        inner_gradient(x, footprint="hex")


@pytest.mark.parametrize("r", [1, 2, 2.5, 4, 9, 12])
def test_opening_matches_skimage_away_from_the_border(r):
    rng = np.random.default_rng(3)
    x = np.zeros((90, 90), bool)
    from skimage.data import binary_blobs

    x[15:75, 15:75] = binary_blobs(60, blob_size_fraction=0.2, rng=int(rng.integers(100)))
    assert np.array_equal(opening_disk(x, r), morphology.opening(x, disk(r)))


def test_thin_zones_find_a_neck_not_a_disc():
    x = np.zeros((40, 80), bool)
    r, c = np.mgrid[0:40, 0:80]
    x |= np.hypot(r - 20, c - 15) < 10
    x |= np.hypot(r - 20, c - 65) < 10
    x[20, 25:56] = True  # a one-pixel neck
    tz = thin_zones(x, 2)
    assert tz.region[20, 30:50].all()
    assert not tz.region[15:25, 10:20].any()
    assert np.array_equal(tz.contour, tz.region & inner_gradient(x))
    # narrow gaps of the complement
    gap = np.ones((20, 20), bool)
    gap[:, 10] = False
    assert thin_zones(~gap, 2).region[:, 10].all()


def test_thin_zones_ignore_the_image_border():
    x = np.zeros((20, 20), bool)
    x[:, :3] = True  # a 3-px band along the side, cut by the border: not thin there
    assert not thin_zones(x, 2).region.any()
    # the same band away from the border is thin all along
    inner = np.zeros((20, 20), bool)
    inner[:, 5:8] = True
    assert thin_zones(inner, 2).region[:, 5:8].all()
    big = np.zeros((20, 20), bool)
    big[:, :12] = True
    assert not thin_zones(big, 2).region.any()
    # the labelled form agrees
    from morphomesh import label_thin_zones

    tz = label_thin_zones(x.astype(int), 2)
    assert not tz.region[:, :3].any()


def test_square_and_diamond_erosions_are_the_distance_transforms():
    """The slice-AND erosions used for depths (skeleton bands, walked regions) against scipy's
    chamfer distance transforms, borders either way, radii past the image too."""
    from scipy import ndimage as ndi

    from morphomesh._morphology import diamond_erosion, square_erosion

    rng = np.random.default_rng(0)
    for _ in range(200):
        H, W = rng.integers(1, 30, 2)
        x = rng.random((H, W)) < rng.uniform(0.3, 0.97)
        k = int(rng.integers(0, 35))
        for metric, erode in (("chessboard", square_erosion), ("taxicab", diamond_erosion)):
            d = ndi.distance_transform_cdt(np.pad(x, 1), metric=metric)[1:-1, 1:-1]
            assert np.array_equal(erode(x, k, border=False), x & (d > k))
            if (~x).any():
                d = ndi.distance_transform_cdt(x, metric=metric)
                assert np.array_equal(erode(x, k, border=True), x & (d > k))


def test_sliced_binary_morphology_is_scipys():
    from scipy import ndimage as ndi

    from morphomesh._morphology import binary_dilation, binary_erosion, disk

    rng = np.random.default_rng(1)
    for _ in range(60):
        H, W = rng.integers(1, 40, 2)
        x = rng.random((H, W)) < rng.uniform(0.2, 0.9)
        for r in (0.5, 1.0, 1.5, 2.0, 2.5, 2.9):
            fp = disk(r)
            for border in (True, False):
                want = ndi.binary_erosion(x, fp, border_value=int(border))
                assert np.array_equal(binary_erosion(x, fp, border), want)
            assert np.array_equal(binary_dilation(x, fp), ndi.binary_dilation(x, fp))
