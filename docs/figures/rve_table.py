"""The table of the "Representative volume elements" page: the effective conductivity of a
periodic array of square inclusions, from periodic morphomesh meshes, against an FFT reference
and the Hashin-Shtrikman bounds.

The FFT solver (Moulinec-Suquet) and the bounds are the test suite's
(tests/test_homogenize.py), imported from there. Run from the repository root:

    python docs/figures/rve_table.py

It prints the table in Markdown (about 20 s: 2 s of meshes and solves, the rest the FFT).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from tests.test_homogenize import (  # noqa: E402
    fft_conductivity,
    hashin_shtrikman,
    square_inclusion,
)

import morphomesh  # noqa: E402

K1, K2 = 1.0, 10.0  # matrix, inclusion
N = 64  # pixels per cell side; the square is N/2 x N/2 (area fraction 1/4)


def row(name, image, boundary="periodic", element="P1", **params):
    t = time.perf_counter()
    res = morphomesh.mesh_image(image.astype(bool), periodic=boundary == "periodic", **params)
    assert res.report.ok, res.report.summary()
    eff = morphomesh.homogenize(
        res.mesh, conductivity={0: K1, 1: K2}, boundary=boundary, element=element
    )
    K = eff.tensor
    return name, boundary, element, res.mesh.n_triangles, K[0, 0], K[1, 1], time.perf_counter() - t


def main():
    img = square_inclusion(N)
    # the same medium, its square cut by the four sides
    cut = np.roll(img, (N // 2, N // 2), axis=(0, 1))
    k_img = np.where(img == 1, K2, K1)
    fft_pixels = fft_conductivity(k_img)[0, 0]  # the same pixels
    fft_fine = fft_conductivity(np.where(square_inclusion(512) == 1, K2, K1))[0, 0]  # the square
    lower, upper = hashin_shtrikman(0.25)
    fine = dict(spacing=4.0, interior_spacing=4.0)
    rows = [
        row("centred square, default parameters", img),
        row("centred square, default parameters", img, element="P2"),
        row("centred square, spacing 4 px", img, **fine),
        row("centred square, spacing 4 px", img, element="P2", **fine),
        row("cut square, default parameters", cut),
        row("cut square, default parameters", cut, element="P2"),
        row("cut square, spacing 4 px", cut, element="P2", **fine),
        row("centred square, default parameters", img, boundary="dirichlet"),
        row("cut square, default parameters", cut, boundary="dirichlet"),
    ]
    print(f"square inclusions, {N} x {N} px cell, area fraction 1/4, k = {K1:g} / {K2:g}\n")
    print("| mesh | boundary | element | triangles | K_11 | K_22 | K_11 vs FFT |")
    print("|---|---|---|---:|---:|---:|---:|")
    for name, b, el, n, k11, k22, _ in rows:
        print(f"| {name} | {b} | {el} | {n} | {k11:.4f} | {k22:.4f} | "
              f"{100 * (k11 / fft_pixels - 1):+.2f} % |")  # fmt: skip
    print(f"\nFFT (Moulinec-Suquet) on the same {N} x {N} pixels: {fft_pixels:.4f}")
    print(f"FFT on 512 x 512 pixels (the square itself): {fft_fine:.4f}")
    print(f"Hashin-Shtrikman bounds (f = 0.25): {lower:.4f} <= K <= {upper:.4f}")
    print(f"time: {sum(r[-1] for r in rows):.1f} s for the meshes and the solves")


if __name__ == "__main__":
    main()
