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


@pytest.fixture
def disc_mask():
    return disc()


@pytest.fixture
def ring_mask():
    return ring()
