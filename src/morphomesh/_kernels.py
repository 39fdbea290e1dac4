"""The choice between the numpy code and its compiled twins (numba), and their loader.

Each loop that the numpy code runs as many small vectorised steps has a compiled twin, written
beside its numpy reference in a ``*_kernels`` module (listed in `MODULES`): the PSLG's sleeve,
path, exact checks, crossings and chord rooms, the hit-and-run walks and the repulsion,
smoothing, coarsening, segment sampling, the distance to contour pixel centres, the mesh's edge
table and the fidelity report's loops. A twin does the same arithmetic in the same order, one
item at a time, and gives the same results (tested, bit for bit): the choice changes the time
only.

The choice belongs to a context (`use_kernels`): a thread or an asyncio task, and the worker
threads the library starts from it (`ContextPool` runs each task in a copy of the submitting
context). By default the kernels run when numba is installed (``pip install morphomesh[fast]``)
unless the environment variable ``MORPHOMESH_NO_NUMBA`` is set. Numba is imported and the
kernels compiled on first use only (cached on disk afterwards), and not for small work
(`MIN_WORK`, `MIN_IMAGE_PIXELS`), where loading them costs more than they save; so
``import morphomesh`` stays light.

A kernel module registers its kernels through two functions: ``build(jit)`` returns them by
name, compiled by `jit` (after compiling the helpers they call, which it puts in the module's
globals), and ``smoke(K)`` calls each once on tiny inputs of the types the stages pass, which
compiles them (a numba that cannot compile one fails there, at load time, and the numpy code
runs instead). Call sites read ``K = kernels(work)`` and ``K["name"](...)`` when K is not None.
"""

from __future__ import annotations

import contextvars
import importlib
import os
import threading
import warnings
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

__all__ = ["MODULES", "ContextPool", "image_hint", "kernels", "load_kernels", "use_kernels"]

#: The kernel modules, each beside the numpy code it replaces (see the module docstring).
MODULES = (
    "morphomesh._geometry_kernels",
    "morphomesh._labels_kernels",
    "morphomesh._mesh_kernels",
    "morphomesh._centres_kernels",
    "morphomesh._contour_kernels",
    "morphomesh._skeleton_kernels",
    "morphomesh._pslg._candidates_kernels",
    "morphomesh._pslg._sleeve_kernels",
    "morphomesh._pslg._checks_kernels",
    "morphomesh._pslg._areas_kernels",
    "morphomesh._pslg._intersections_kernels",
    "morphomesh._points_kernels",
    "morphomesh._coarsen_kernels",
    "morphomesh._triangulate_kernels",
    "morphomesh.report._nearest_kernels",
    "morphomesh.report._pixels_kernels",
    "morphomesh.report._quality_kernels",
    "morphomesh.report._topology_kernels",
)

#: Below this much work (items the kernel would loop over) numba is not loaded for it: the numpy
#: code is as fast there, and importing numba and its cached kernels costs about 0.8 s once per
#: process (the first compilation, about 4 s, happens once per installation).
MIN_WORK = 20_000

#: Images smaller than this (pixels) do not load numba either: loading it costs more than the
#: numpy code loses on them (a 328×400 mask from the command line: 1.2 s instead of 1.9 s);
#: once loaded (a larger image earlier in the process) the kernels serve every size.
MIN_IMAGE_PIXELS = 1 << 21

#: The context's choice: True (the kernels, whatever the size), False (the numpy code), None
#: (the default rule).
_CHOICE: contextvars.ContextVar[bool | None] = contextvars.ContextVar(
    "morphomesh_kernels", default=None
)
#: The number of pixels of the image the pipeline is meshing in this context (a speed hint).
_IMAGE: contextvars.ContextVar[int | None] = contextvars.ContextVar(
    "morphomesh_image_pixels", default=None
)

# The compiled kernels, once loaded: one per process, shared by every context.
_KERNELS: dict | None = None
_TRIED = False
_LOCK = threading.Lock()


@contextmanager
def use_kernels(enabled: bool | None = True) -> Iterator[None]:
    """Choose the compiled kernels (numba) or the numpy code inside a ``with`` block.

    Both give the same meshes and reports, bit for bit; only the time differs. The choice
    holds in the current thread (or asyncio task) and in the worker threads the pipeline starts
    from it; other threads keep their own. Outside any block the default applies: the kernels
    when numba is installed and the work is large enough to repay loading it, unless the
    environment variable ``MORPHOMESH_NO_NUMBA`` is set.

    Parameters
    ----------
    enabled : bool or None
        True: the kernels for every size (numba loaded now if needed; the numpy code when
        numba is not installed). False: the numpy code. None: the default.

    Examples
    --------
    >>> import morphomesh
    >>> with morphomesh.use_kernels(False):  # the numpy reference
    ...     result = morphomesh.mesh_image(morphomesh.load_sample("article"), report=False)
    """
    if enabled is not None and not isinstance(enabled, bool):
        raise TypeError(f"enabled must be True, False or None, got {enabled!r}")
    token = _CHOICE.set(enabled)
    try:
        yield
    finally:
        _CHOICE.reset(token)


@contextmanager
def image_hint(n_pixels: int) -> Iterator[None]:
    """Inside the block, the pipeline is working on an image of `n_pixels` (a speed hint only:
    both versions give the same results)."""
    token = _IMAGE.set(int(n_pixels))
    try:
        yield
    finally:
        _IMAGE.reset(token)


def kernels(work: int | None = None) -> dict | None:
    """The compiled kernels by name, or None for the numpy code (see `use_kernels`).

    Under the default rule, with `work` under `MIN_WORK` or inside `image_hint` for an image
    under `MIN_IMAGE_PIXELS`, they are returned only if already loaded; both versions give the
    same results, so the rule only changes the time. Without `work` (and outside a small image)
    they are loaded now.
    """
    choice = _CHOICE.get()
    if choice is None:  # the default rule
        if os.environ.get("MORPHOMESH_NO_NUMBA"):
            return None
        if not _TRIED and _small(work):
            return None
    elif not choice:
        return None
    return _KERNELS if _TRIED else _load()


def load_kernels(background: bool = False) -> threading.Thread | None:
    """Load the compiled kernels now, for a long-lived process (a napari session, a script
    meshing many small images): once loaded they serve every size, where the default rule
    would keep images under `MIN_IMAGE_PIXELS` on the numpy code. The meshes are the same
    either way, bit for bit; only the time differs.

    Nothing happens without numba, under ``MORPHOMESH_NO_NUMBA``, or when they are loaded
    already. With `background`, a daemon thread loads them and is returned (None if there is
    nothing to do): calls made meanwhile run the numpy code, or wait for the load if they ask
    for the kernels.
    """
    if _TRIED or os.environ.get("MORPHOMESH_NO_NUMBA"):
        return None
    import importlib.util

    if importlib.util.find_spec("numba") is None:
        return None
    if not background:
        _load()
        return None
    thread = threading.Thread(target=_load, name="morphomesh-kernels", daemon=True)
    thread.start()
    return thread


def _small(work: int | None) -> bool:
    """Too little work, or too small an image, to load numba for (see `MIN_WORK`)."""
    if work is not None and work < MIN_WORK:
        return True
    hint = _IMAGE.get()
    return hint is not None and hint < MIN_IMAGE_PIXELS


class ContextPool(ThreadPoolExecutor):
    """A thread pool whose tasks run in a copy of the context that submits them, so that the
    kernel choice (`use_kernels`) and the image hint hold in its threads too. Every pool of
    the library is one."""

    def submit(self, fn, /, *args, **kwargs):
        return super().submit(contextvars.copy_context().run, fn, *args, **kwargs)


def _load() -> dict | None:
    global _KERNELS, _TRIED
    with _LOCK:  # two threads may ask at the same time
        if _TRIED:
            return _KERNELS
        try:
            import numba
        except ImportError:
            _TRIED = True
            return None
        try:
            try:
                built = _build(numba, cache=True)
            except RuntimeError:  # no writable cache location: compile in memory
                built = _build(numba, cache=False)
            _smoke(built)
        except Exception as exc:  # a numba that cannot compile them: the numpy code runs
            warnings.warn(
                f"morphomesh: numba kernels unavailable ({type(exc).__name__}: {exc}); "
                "using the numpy code (same results, slower)",
                RuntimeWarning,
                stacklevel=4,
            )
            built = None
        _KERNELS, _TRIED = built, True
        return built


def _build(numba, cache: bool) -> dict:
    """Every kernel module's kernels, compiled (a function shared by two modules once)."""
    compiled: dict = {}

    def jit(fn):
        if fn not in compiled:
            compiled[fn] = numba.njit(cache=cache, nogil=True)(fn)
        return compiled[fn]

    out: dict = {}
    for name in MODULES:
        out.update(importlib.import_module(name).build(jit))
    return out


def _smoke(K: dict) -> None:
    """Call every kernel once on tiny inputs (compiles them, or reads them from the cache)."""
    for name in MODULES:
        importlib.import_module(name).smoke(K)
