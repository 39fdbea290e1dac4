"""Meshes made in several threads at once: the same as made one after the other, each thread
with its own choice of kernels (`morphomesh.use_kernels`), which reaches the worker threads
the pipeline starts."""

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import morphomesh
from morphomesh import _kernels


def _jobs():
    """Four calls: small and large images (for the default rule: see the test), binary,
    labelled and periodic, with the kernels on, off and by default."""
    article = morphomesh.load_sample("article")
    large = morphomesh.synthetic_micrograph((384, 384), n_particles=70, seed=1)
    nuclei = morphomesh.load_sample("nuclei")[:160, :200]
    grains = morphomesh.load_sample("grains")[:128, :128]
    return [
        (morphomesh.mesh_image, article, dict(), None),
        (morphomesh.mesh_image, large, dict(coarsen=True), True),
        (morphomesh.mesh_labels, nuclei, dict(triangulator="cdt"), False),
        (morphomesh.mesh_labels, grains, dict(periodic=True), None),
    ]


def _run(job):
    fn, image, kw, choice = job
    with morphomesh.use_kernels(choice):
        res = fn(image, seed=0, **kw)
    m = res.mesh
    return (m.points, m.triangles, m.phase, m.edges, m.periodic_pairs), res.report.summary()


def test_meshes_made_in_four_threads_equal_those_made_in_turn(monkeypatch):
    pytest.importorskip("pythoncdt")
    # "large" images load numba under the default rule (the samples are under 2^21 pixels)
    monkeypatch.setattr(_kernels, "MIN_IMAGE_PIXELS", 100_000)
    jobs = _jobs()
    in_turn = [_run(job) for job in jobs]
    _kernels._KERNELS, _kernels._TRIED = None, False  # the threads start from a fresh process
    with ThreadPoolExecutor(max_workers=4) as pool:
        at_once = list(pool.map(_run, jobs))
    for (arrays, summary), (arrays2, summary2) in zip(in_turn, at_once, strict=True):
        assert summary == summary2
        for a, b in zip(arrays, arrays2, strict=True):
            if a is None:
                assert b is None
            else:
                assert a.dtype == b.dtype
                np.testing.assert_array_equal(a, b)


def test_the_choice_is_the_threads_own_and_reaches_its_pools():
    pytest.importorskip("numba")
    meet = threading.Barrier(2)

    def probe(choice):
        with morphomesh.use_kernels(choice):
            meet.wait()  # both threads inside their blocks at once
            here = _kernels.kernels() is not None
            with _kernels.ContextPool(max_workers=1) as pool:
                there = pool.submit(lambda: _kernels.kernels() is not None).result()
            meet.wait()
        return here, there

    with ThreadPoolExecutor(max_workers=2) as pool:
        on, off = pool.map(probe, (True, False))
    assert on == (True, True) and off == (False, False)
    with pytest.raises(TypeError, match="True, False or None"):
        with morphomesh.use_kernels("yes"):
            pass


def test_the_reports_pool_keeps_the_callers_choice():
    """The report's checks run in a `ContextPool` (report._executor): a worker thread sees the
    caller's choice, where a plain thread would take the loaded kernels by default."""
    pytest.importorskip("numba")
    from morphomesh.report._executor import executor

    with morphomesh.use_kernels(True):
        assert _kernels.kernels() is not None  # loaded
    with morphomesh.use_kernels(False), executor(100) as pool:
        assert pool.submit(_kernels.kernels).result() is None
