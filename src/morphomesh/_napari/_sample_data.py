"""Sample data for napari: plain layer-data tuples, so this module imports no napari."""

from __future__ import annotations

import numpy as np

from ..samples import article_shape, grain_map, nuclei, synthetic_micrograph, three_phase


def article_sample():
    """The article-like shape as a Labels layer (1 = X)."""
    return [(article_shape().astype(np.uint8), {"name": "article shape"}, "labels")]


def micrograph_sample():
    """A micrograph-like segmentation (particles with pores) as a Labels layer."""
    return [(synthetic_micrograph().astype(np.uint8), {"name": "micrograph"}, "labels")]


def coins_sample():
    """scikit-image's coins image and its segmentation (Otsu threshold, small specks removed).

    A real photograph of touching, textured particles on a background, the kind of image a
    microscopist segments; both layers are added so the mesh can be drawn over the image.
    """
    from skimage import data, filters, morphology

    img = data.coins()
    seg = img > filters.threshold_otsu(img)
    seg = morphology.remove_small_objects(seg, max_size=30)
    seg = ~morphology.remove_small_objects(~seg, max_size=30)
    return [
        (img, {"name": "coins"}, "image"),
        (seg.astype(np.uint8), {"name": "coins segmentation"}, "labels"),
    ]


def nuclei_sample():
    """Touching nuclei as an instance segmentation (Labels: 0 background, 1..n nuclei)."""
    return [(nuclei(), {"name": "nuclei"}, "labels")]


def grains_sample():
    """A grain map of 120 grains, no background (Labels)."""
    return [(grain_map(), {"name": "grains"}, "labels")]


def phases_sample():
    """A three-phase material, labels 0, 1, 2 (a multi-Otsu segmentation)."""
    return [(three_phase(), {"name": "three phases"}, "labels")]
