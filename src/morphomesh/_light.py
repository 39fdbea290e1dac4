"""The same functions as three heavy imports, at a fraction of their start-up cost.

The command line on a small image spends more time importing than meshing, and three of its
imports bring in far more than they are used for (on top of numpy, scipy.ndimage,
skimage.measure, triangle and meshio, about 0.15 s of the 0.3 s these take):

- ``from scipy.spatial import cKDTree`` runs all of scipy.spatial's ``__init__`` (qhull,
  distance, transform, and with them scipy.linalg, scipy.special, scipy.constants) for the one
  compiled module ``scipy.spatial._ckdtree``. `cKDTree` here is scipy's own class, loaded
  from that module alone;
- ``from skimage.morphology import skeletonize`` runs all of skimage.morphology's (which
  imports scipy.spatial too) for Zhang's thinning, a compiled function of
  ``skimage.morphology._skeletonize_various_cy``. `skeletonize` here calls that function as
  scikit-image does for a 2D image;
- ``scipy.sparse.csgraph`` imports scipy.sparse.linalg and scipy.linalg.
  `connected_components` here labels small graphs in numpy, exactly as scipy does (a
  component's label is the rank of its smallest node), and hands larger ones to scipy.

Why not the ordinary imports, made lazily: every mesh needs the KD-tree and the thinning, so a
lazy import only moves their cost, it does not remove it. Measured with
``benchmarks/bench_cli_startup.py`` (the horse, 328×400, best of 7, one run after the other):
the command takes 0.86 s with this module and 1.01 s with the three ordinary imports (b / a
1.62 instead of 1.84).

Either way the results are scipy's and scikit-image's, bit for bit (tested). A compiled module
is loaded on its own only while its package is not imported yet, and registered under its own
name, so that the package, if imported later, uses the same module; if anything about that
fails (another layout of the package, another loader), the ordinary import is used.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
import threading

import numpy as np

__all__ = ["cKDTree", "connected_components", "skeletonize"]

_LOCK = threading.Lock()


def _compiled(package: str, name: str):
    """The compiled module ``package.name``, without running ``package``'s ``__init__`` if it
    has not run yet; None if it cannot be loaded that way."""
    full = f"{package}.{name}"
    with _LOCK:
        mod = sys.modules.get(full)
        if mod is not None or package in sys.modules:
            return mod  # None: the ordinary import is as cheap now
        try:
            parent, _, child = package.rpartition(".")
            base = importlib.import_module(parent)  # scipy / skimage: light, and needed anyway
            found = importlib.machinery.PathFinder.find_spec(
                name, [f"{p}/{child}" for p in base.__path__]
            )
            if found is None or not isinstance(
                found.loader, importlib.machinery.ExtensionFileLoader
            ):
                return None
            spec = importlib.util.spec_from_file_location(full, found.origin)
            mod = importlib.util.module_from_spec(spec)
            sys.modules[full] = mod
            try:
                spec.loader.exec_module(mod)
            except BaseException:
                del sys.modules[full]
                raise
        except Exception:
            return None
        return mod


def _kdtree_class():
    mod = _compiled("scipy.spatial", "_ckdtree")
    if mod is not None and isinstance(getattr(mod, "cKDTree", None), type):
        return mod.cKDTree
    from scipy.spatial import cKDTree as cls

    return cls


#: scipy's ``scipy.spatial.cKDTree`` (the same class).
cKDTree = _kdtree_class()

_THINNING: list = []


def skeletonize(image) -> np.ndarray:
    """``skimage.morphology.skeletonize`` of a 2D image (Zhang's thinning, the same call)."""
    image = np.asarray(image)
    if image.ndim != 2:
        from skimage.morphology import skeletonize as full

        return full(image)
    if not _THINNING:
        mod = _compiled("skimage.morphology", "_skeletonize_various_cy")
        fast = getattr(mod, "_fast_skeletonize", None)
        if fast is None:
            from skimage.morphology import skeletonize as full

            _THINNING.append(full)
        else:
            _THINNING.append(fast)
    return _THINNING[0](image.astype(bool, order="C", copy=False))


#: Graphs with at least this many nodes go to scipy (whose import then costs little next to the
#: work); below it the numpy labelling is as fast as scipy's, import aside.
MIN_SCIPY_NODES = 1 << 17


def connected_components(graph, directed: bool = True, connection: str = "weak"):
    """``scipy.sparse.csgraph.connected_components(graph, directed, connection)``: the number
    of components and each node's component (int32), numbered in the order of their smallest
    node, as scipy numbers them. `graph` is a square scipy.sparse matrix; an entry is an edge.
    """
    n = graph.shape[0]
    if (
        n >= MIN_SCIPY_NODES
        or (directed and connection != "weak")
        or "scipy.sparse.csgraph" in sys.modules
        or graph.ndim != 2
        or graph.shape[1] != n
    ):
        from scipy.sparse.csgraph import connected_components as full

        return full(graph, directed=directed, connection=connection)
    coo = graph.tocoo()
    labels = _components(n, np.asarray(coo.row, np.int64), np.asarray(coo.col, np.int64))
    return int(labels.max()) + 1 if n else 0, labels


def _components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Component of each of `n` nodes joined by the edges (u, v), numbered by smallest node.

    Each node points at a smaller node of its component, and every root (a node pointing at
    itself) is the smallest node of its tree: each round hooks the larger root of every edge
    whose ends lie in two trees onto the smaller one, then points every node at its root.
    """
    parent = np.arange(n, dtype=np.int64)
    keep = u != v
    u, v = u[keep], v[keep]
    while len(u):
        pu, pv = parent[u], parent[v]
        cross = pu != pv
        if not cross.any():
            break
        pu, pv = pu[cross], pv[cross]
        u, v = u[cross], v[cross]
        np.minimum.at(parent, np.maximum(pu, pv), np.minimum(pu, pv))
        while True:  # every node at its root
            up = parent[parent]
            if np.array_equal(up, parent):
                break
            parent = up
    _, labels = np.unique(parent, return_inverse=True)
    return labels.astype(np.int32).reshape(n)
