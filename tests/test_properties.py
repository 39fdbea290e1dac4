"""Property tests: random masks, every invariant of the report must hold."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from morphomesh import mesh_image, segment_intersections


@st.composite
def masks(draw):
    h = draw(st.integers(3, 28))
    w = draw(st.integers(3, 28))
    p = draw(st.floats(0.05, 0.95))
    seed = draw(st.integers(0, 2**32 - 1))
    x = np.random.default_rng(seed).random((h, w)) < p
    if draw(st.booleans()):
        from scipy import ndimage as ndi

        x = ndi.binary_opening(x) | ndi.binary_closing(x) & x
    return x


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(x=masks(), connectivity=st.sampled_from([1, 2]), seed=st.integers(0, 5))
def test_random_masks_keep_every_invariant(x, connectivity, seed):
    result = mesh_image(x, connectivity=connectivity, seed=seed, spacing=6, interior_spacing=5)
    rep = result.report
    assert rep.ok, rep.summary()
    g = result.pslg
    assert len(segment_intersections(g.vertices, g.segments)) == 0
