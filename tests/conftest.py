"""Shared fixtures: masks with known answers."""

from __future__ import annotations

import numpy as np
import pytest


def disc(shape=(64, 64), centre=(31.3, 32.6), radius=20.0):
    r, c = np.mgrid[0 : shape[0], 0 : shape[1]]
    return np.hypot(r - centre[0], c - centre[1]) < radius


def ring(shape=(64, 64), centre=(32, 32), r_out=22.0, r_in=9.0):
    r, c = np.mgrid[0 : shape[0], 0 : shape[1]]
    d = np.hypot(r - centre[0], c - centre[1])
    return (d < r_out) & (d >= r_in)


@pytest.fixture(autouse=True)
def _kernels_not_loaded():
    """Each test leaves the compiled kernels as it found them (not loaded, as in a fresh
    process): under the default rule a small input takes the numpy code unless a larger one
    loaded numba earlier in the process, so otherwise the path a test exercises would depend
    on the tests run before it. Loading them again costs about 0.1 s."""
    from morphomesh import _kernels

    saved = (_kernels._KERNELS, _kernels._TRIED)
    yield
    _kernels._KERNELS, _kernels._TRIED = saved


@pytest.fixture
def disc_mask():
    return disc()


@pytest.fixture
def ring_mask():
    return ring()
