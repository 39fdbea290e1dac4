"""Property tests of volumes: random small volumes (binary and labelled, noisy or blocky, either
connectivity, anisotropic or not) keep every voxel centre in a tetrahedron of its own label, the
rule's topology for every label, a conforming tiling of the box, and a report that says so.
The checks are those of tests/test_volume.py, independent of the report."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("tetgen")
pytest.importorskip("numba")

import morphomesh  # noqa: E402
from morphomesh._labels import label_order  # noqa: E402
from morphomesh._volume._rule import saddle_rule  # noqa: E402
from morphomesh._volume._topology import image_topology  # noqa: E402
from tests.test_volume import assert_conforming, centre_labels, closed_topology  # noqa: E402


@st.composite
def volumes(draw):
    shape = tuple(draw(st.integers(2, 9)) for _ in range(3))
    n_labels = draw(st.integers(2, 4))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    v = rng.integers(0, n_labels, shape)
    if draw(st.booleans()):  # blocky: random values on a coarser grid, zoomed
        from scipy import ndimage as ndi

        small = rng.integers(0, n_labels, tuple(max(1, s // 2) for s in shape))
        v = ndi.zoom(small, 2, order=0)[: shape[0], : shape[1], : shape[2]]
        v = np.pad(v, [(0, s - d) for s, d in zip(shape, v.shape, strict=True)], mode="edge")
    values = draw(st.sampled_from([(0, 1, 2, 3), (5, -2, 7, 0), (0, 3, 65535, 9)]))
    return np.asarray(values)[v]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    v=volumes(),
    connectivity=st.sampled_from([1, 2]),
    voxel_size=st.sampled_from([None, (2.0, 1.0, 1.0), (1.0, 0.5, 1.5)]),
    binary=st.booleans(),
)
def test_random_volumes_keep_their_voxels(v, connectivity, voxel_size, binary):
    if voxel_size is None and v.shape[-1] in (3, 4):
        voxel_size = (1.0, 1.0, 1.0)  # (H, W, 3 or 4) reads as colour unless told
    if binary:
        v = (v == v.flat[0]).astype(np.int64)
        r = morphomesh.mesh_image(v, connectivity=connectivity, voxel_size=voxel_size, seed=0)
    else:
        r = morphomesh.mesh_labels(v, connectivity=connectivity, voxel_size=voxel_size, seed=0)
    mesh = r.mesh
    assert (centre_labels(mesh) == v).all()
    assert_conforming(mesh)
    order = label_order(v)
    rule = saddle_rule(order.ranks, 3 if connectivity == 2 else 1)
    topo = image_topology(rule)
    values = order.values if connectivity == 2 else order.values[::-1]
    for rank, value in enumerate(values.tolist()):
        want = (int(topo["components"][rank]), int(topo["euler"][rank]))
        assert closed_topology(mesh, value) == want, (value, want)
    assert r.report.ok, r.report.summary()
