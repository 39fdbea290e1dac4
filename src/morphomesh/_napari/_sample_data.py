"""Sample data for napari: plain layer-data tuples, so this module imports no napari."""

from __future__ import annotations

from ..samples import article_shape, synthetic_micrograph


def article_sample():
    """The article-like shape as a Labels layer (1 = X)."""
    return [(article_shape().astype("uint8"), {"name": "article shape"}, "labels")]


def micrograph_sample():
    """A micrograph-like segmentation (particles with pores) as a Labels layer."""
    return [(synthetic_micrograph().astype("uint8"), {"name": "micrograph"}, "labels")]
