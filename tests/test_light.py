"""`morphomesh._light`: scipy's and scikit-image's functions at a smaller import cost, with the
same results."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components as scipy_components
from skimage import data
from skimage.morphology import skeletonize as skimage_skeletonize

from morphomesh import _light


def _graphs():
    rng = np.random.default_rng(0)
    yield 0, np.zeros(0, np.int64), np.zeros(0, np.int64)
    yield 1, np.zeros(1, np.int64), np.zeros(1, np.int64)  # a self-loop
    for _ in range(400):
        n = int(rng.integers(1, 300))
        m = int(rng.integers(0, 3 * n))
        yield n, rng.integers(0, n, m), rng.integers(0, n, m)
        p = rng.permutation(n)  # a path and a cycle, in a random order of the nodes
        yield n, p[:-1], p[1:]
        yield n, p, np.roll(p, 1)


@pytest.mark.parametrize("directed", [False, True])
def test_connected_components_are_scipys(directed, monkeypatch):
    """`connected_components` as the command line runs it: scipy.sparse.csgraph not imported
    (hidden here, where the test imported it), small graphs labelled in numpy."""
    monkeypatch.delitem(sys.modules, "scipy.sparse.csgraph")
    calls = []
    numpy_labelling = _light._components
    monkeypatch.setattr(_light, "_components", lambda *a: calls.append(a) or numpy_labelling(*a))
    n_graphs = 0
    for n, u, v in _graphs():
        g = coo_matrix((np.ones(len(u), np.int8), (u, v)), shape=(n, n))
        want = scipy_components(g, directed=directed, connection="weak")
        got = _light.connected_components(g, directed=directed, connection="weak")
        assert got[0] == want[0]
        assert got[1].dtype == want[1].dtype
        np.testing.assert_array_equal(got[1], want[1])
        n_graphs += 1
    assert len(calls) == n_graphs  # every graph went through the numpy labelling


def test_connected_components_numpy_path_is_scipys(monkeypatch):
    """The numpy labelling itself (scipy.sparse.csgraph is imported in this process)."""
    for n, u, v in _graphs():
        g = coo_matrix((np.ones(len(u)), (u, v)), shape=(n, n))
        want = scipy_components(g, directed=False)[1]
        np.testing.assert_array_equal(_light._components(n, u, v), want)


def test_skeletonize_is_skimages():
    rng = np.random.default_rng(1)
    images = [~data.horse().astype(bool), data.coins() > 100, np.zeros((5, 7), bool)]
    images += [rng.random((40, 50)) < p for p in (0.3, 0.6, 0.9)]
    for img in images:
        np.testing.assert_array_equal(_light.skeletonize(img), skimage_skeletonize(img))


def test_ckdtree_is_scipys():
    from scipy.spatial import cKDTree

    assert _light.cKDTree is cKDTree


def test_fresh_process_loads_the_compiled_modules_alone():
    """In a fresh process the compiled modules come without their packages, and the packages,
    imported afterwards, use the same modules."""
    code = (
        "import sys\n"
        "from morphomesh import _light\n"
        "import numpy as np\n"
        "t = _light.cKDTree(np.random.default_rng(0).random((50, 2)))\n"
        "s = _light.skeletonize(np.ones((9, 9), bool))\n"
        "heavy = [m for m in ('scipy.spatial', 'skimage.morphology', 'scipy.sparse.csgraph',"
        " 'scipy.linalg') if m in sys.modules]\n"
        "from scipy.spatial import cKDTree\n"
        "from skimage.morphology import skeletonize\n"
        "assert cKDTree is _light.cKDTree\n"
        "assert (skeletonize(np.ones((9, 9), bool)) == s).all()\n"
        "print(heavy, bool(s.any()))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["[]", "True"], out.stdout
