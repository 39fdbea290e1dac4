"""The 3D saddle rule against the digital topology it must reproduce.

With two labels, the rule joins the object through every edge and corner where its voxels only
touch (object 26-connected, background 6-connected; ``connectivity=1`` the reverse). Every one
of the 256 configurations of a 2 x 2 x 2 block, in a box of background, must then give each
label the components and Euler characteristic that scikit-image's digital topology gives the
voxels with those connectivities. Then random label volumes of up to four labels, meshed: the
mesh's topology (of the closed tetrahedra of each label) equals the rule's.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy import ndimage

pytest.importorskip("numba")

from morphomesh._volume._rule import saddle_rule  # noqa: E402
from morphomesh._volume._topology import image_topology  # noqa: E402


def _digital(x: np.ndarray, connectivity: int) -> tuple[int, int]:
    from skimage.measure import euler_number

    structure = ndimage.generate_binary_structure(3, connectivity)
    return int(ndimage.label(x, structure)[1]), int(euler_number(x, connectivity=connectivity))


def _blocks():
    for bits in itertools.product((0, 1), repeat=8):
        v = np.zeros((4, 4, 4), np.int64)
        v[1:3, 1:3, 1:3] = np.array(bits).reshape(2, 2, 2)
        yield bits, v


@pytest.mark.parametrize("connectivity", [3, 1])
def test_every_2x2x2_block_has_the_digital_topology(connectivity):
    obj, bg = (3, 1) if connectivity == 3 else (1, 3)  # skimage: 3 = 26-, 1 = 6-connected
    wrong = []
    for bits, v in _blocks():
        if not v.any():
            continue
        topo = image_topology(saddle_rule(v, connectivity))
        # the rule's ranks: reversed for connectivity 1 (the object first)
        ranks = (0, 1) if connectivity == 3 else (1, 0)
        got = [(int(topo["components"][r]), int(topo["euler"][r])) for r in ranks]
        want = [_digital(v == 0, bg), _digital(v == 1, obj)]
        if got != want:
            wrong.append((bits, got, want))
    assert not wrong, f"{len(wrong)} of 255 blocks differ, e.g. {wrong[:3]}"


def test_the_check_fails_for_the_wrong_connectivity():
    """The digital answer depends on the connectivity: a rule that ignored it would fail."""
    v = np.zeros((4, 4, 4), np.int64)
    v[1, 1, 1] = v[2, 2, 2] = 1  # two voxels touching at a corner
    topo = image_topology(saddle_rule(v, 3))
    assert int(topo["components"][1]) == 1 == _digital(v == 1, 3)[0]
    topo = image_topology(saddle_rule(v, 1))  # the object is rank 0 of the reversed rule
    assert int(topo["components"][0]) == 2 == _digital(v == 1, 1)[0]


@pytest.mark.parametrize("seed", range(4))
def test_random_labels_mesh_with_the_rules_topology(seed):
    pytest.importorskip("tetgen")
    import morphomesh
    from morphomesh._labels import label_order

    rng = np.random.default_rng(seed)
    v = rng.integers(0, 2 + seed % 3, (5, 6, 6))
    v = ndimage.zoom(v, 2, order=0)  # blocks of 2 voxels: saddles, junctions, thin parts
    r = morphomesh.mesh_labels(v, seed=seed)
    assert r.report.ok, r.report.summary()
    order = label_order(v)
    topo = image_topology(saddle_rule(order.ranks, 3))
    from tests.test_volume import closed_topology

    for rank, value in enumerate(order.values.tolist()):
        want = (int(topo["components"][rank]), int(topo["euler"][rank]))
        assert closed_topology(r.mesh, value) == want, (value, want)
