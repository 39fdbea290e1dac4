"""Effective properties (homogenize): exact laminates, bounds, an FFT reference, errors.

Most periodic test meshes are structured triangulations of the pixel grid built here
(`pixel_mesh`: each pixel cut into sub × sub squares, two triangles each, phase from the
image): their error against the FFT scheme on the same grid is known. The tests at the end run
on real periodic meshes (``mesh_image(..., periodic=True)``); a plain `mesh_image` mesh does not
have matching sides and is refused for periodic conditions.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import types

import numpy as np
import pytest

import morphomesh
from morphomesh import Mesh, homogenize, periodic_pairs_of

pytest.importorskip("skfem")

K1, K2 = 1.0, 10.0  # the two conductivities of the two-phase tests
MATERIALS = {0: (1.0, 0.3), 1: (10.0, 0.2), 2: (3.0, 0.45)}  # (E, nu)


def pixel_mesh(image, sub: int = 1) -> Mesh:
    """A periodic triangulation of the image's pixel grid: sub × sub squares per pixel."""
    image = np.asarray(image)
    h, w = image.shape
    r = np.linspace(-0.5, h - 0.5, h * sub + 1)
    c = np.linspace(-0.5, w - 0.5, w * sub + 1)
    rr, cc = np.meshgrid(r, c, indexing="ij")
    points = np.stack([rr.ravel(), cc.ravel()], axis=1)
    idx = np.arange(points.shape[0]).reshape(len(r), len(c))
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c_, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    triangles = np.concatenate([np.stack([a, b, c_], 1), np.stack([a, c_, d], 1)])
    phase = np.repeat(np.repeat(image, sub, axis=0), sub, axis=1).ravel()
    none = np.empty((0, 2), dtype=np.int64)
    return Mesh(
        points,
        triangles.astype(np.int64),
        np.concatenate([phase, phase]).astype(np.int64),
        none,
        np.empty(0, np.int8),
        np.empty(0, np.int8),
        none,
        (h, w),
    )


def layers(shape=(16, 12), bands=((0, 4, 0), (4, 10, 1), (10, 13, 2), (13, 16, 0))):
    """Label image of layers across the rows: (first row, end row, label)."""
    img = np.zeros(shape, dtype=np.int64)
    for r0, r1, label in bands:
        img[r0:r1] = label
    return img


def fractions(img):
    return {int(v): float(np.mean(img == v)) for v in np.unique(img)}


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max()


def lame(young, nu):
    lam = young * nu / ((1 + nu) * (1 - 2 * nu))
    return lam, young / (2 * (1 + nu))


def laminate_stiffness(frac: dict, materials: dict) -> np.ndarray:
    """Exact plane-strain Voigt stiffness of isotropic layers normal to axis 1 (the rows).

    Across the layers σ11, σ12 and ε22 are uniform; the averages of the others give the
    effective moduli.
    """
    avg = lambda g: sum(f * g(*lame(*materials[k])) for k, f in frac.items())  # noqa: E731
    c11 = 1.0 / avg(lambda lam, mu: 1.0 / (lam + 2 * mu))
    c12 = c11 * avg(lambda lam, mu: lam / (lam + 2 * mu))
    c22 = avg(lambda lam, mu: lam + 2 * mu - lam**2 / (lam + 2 * mu)) + c12**2 / c11
    c66 = 1.0 / avg(lambda lam, mu: 1.0 / mu)
    return np.array([[c11, c12, 0.0], [c12, c22, 0.0], [0.0, 0.0, c66]])


def hashin_shtrikman(f2, k1=K1, k2=K2):
    """2D bounds of a two-phase isotropic medium, k1 < k2, f2 the fraction of k2."""
    f1 = 1.0 - f2
    lower = k1 + f2 / (1.0 / (k2 - k1) + f1 / (2.0 * k1))
    upper = k2 + f1 / (1.0 / (k1 - k2) + f2 / (2.0 * k2))
    return lower, upper


def fft_conductivity(k, tol=1e-8, maxiter=2000):
    """Moulinec–Suquet basic scheme on the pixel grid: the 2×2 effective conductivity.

    Reference medium k0 = (kmin + kmax)/2; e = E - Γ0 * ((k - k0) e) with Γ0 = ξξᵀ/(k0|ξ|²) at
    every frequency ξ ≠ 0 (so a laminate is exact); stops when the equilibrium error
    sqrt(<|ξ·q̂|²>)/|q̂(0)| is under tol, over the frequencies but the Nyquist ones of an even
    size (a real field's derivative there is not on the grid, and the scheme does not bring
    them to zero).
    """
    k = np.asarray(k, dtype=float)
    n0, n1 = k.shape
    k0 = 0.5 * (k.min() + k.max())
    x0 = np.fft.fftfreq(n0)[:, None]
    x1 = np.fft.fftfreq(n1)[None, :]
    x2 = x0**2 + x1**2
    x2[0, 0] = 1.0
    nyquist = np.zeros((n0, n1), dtype=bool)
    if n0 % 2 == 0:
        nyquist[n0 // 2] = True
    if n1 % 2 == 0:
        nyquist[:, n1 // 2] = True
    out = np.zeros((2, 2))
    for j in range(2):
        E = np.eye(2)[j]
        e = E[:, None, None] * np.ones((2, n0, n1))
        for _ in range(maxiter):
            q = k * e
            qh = np.fft.fft2(q)
            div = x0 * qh[0] + x1 * qh[1]
            err = np.sqrt(np.mean(np.abs(div[~nyquist]) ** 2)) * n0 * n1
            if err < tol * np.linalg.norm(qh[:, 0, 0]):
                break
            th = np.fft.fft2((k - k0) * e)
            proj = (x0 * th[0] + x1 * th[1]) / (k0 * x2)
            eh = np.stack([-x0 * proj, -x1 * proj])
            eh[:, 0, 0] = E * n0 * n1
            e = np.fft.ifft2(eh).real
        else:
            raise RuntimeError("the FFT scheme did not converge")
        out[:, j] = q.mean(axis=(1, 2))
    return out


def square_inclusion(n):
    img = np.zeros((n, n), dtype=np.int64)
    img[n // 4 : n // 4 + n // 2, n // 4 : n // 4 + n // 2] = 1
    return img


def random_image(n=32, seed=0):
    """A smooth random two-phase image (a thresholded Gaussian field, periodic), half-half."""
    from scipy import ndimage

    g = ndimage.gaussian_filter(
        np.random.default_rng(seed).standard_normal((n, n)), 1.5, mode="wrap"
    )
    return (g > np.median(g)).astype(np.int64)


# --- periodic pairs --------------------------------------------------------------------------


def test_periodic_pairs_of_a_pixel_mesh_ties_opposite_sides():
    mesh = pixel_mesh(np.zeros((5, 7), dtype=int), sub=2)
    pairs = periodic_pairs_of(mesh)
    assert pairs.shape == ((5 * 2 + 1) + (7 * 2 + 1), 2)
    p, q = mesh.points[pairs[:, 0]], mesh.points[pairs[:, 1]]
    lr, bt = slice(0, 11), slice(11, None)
    assert np.all(p[lr, 1] == -0.5) and np.all(q[lr, 1] == 6.5)
    np.testing.assert_array_equal(p[lr, 0], q[lr, 0])
    np.testing.assert_array_equal(p[lr, 0], np.sort(p[lr, 0]))
    assert np.all(p[bt, 0] == 4.5) and np.all(q[bt, 0] == -0.5)
    np.testing.assert_array_equal(p[bt, 1], q[bt, 1])
    corners = {0, 14, len(mesh.points) - 15, len(mesh.points) - 1}
    assert corners <= set(pairs.ravel().tolist())


def test_periodic_pairs_of_counts_the_unmatched_vertices():
    mesh = pixel_mesh(np.zeros((4, 4), dtype=int))
    points = mesh.points.copy()
    points[5, 0] += 0.25  # a left-side vertex (row 0.5, col -0.5) moves along its side
    bad = dataclasses.replace(mesh, points=points)
    with pytest.raises(ValueError, match=r"not periodic: 2 vertices on the left/right sides and 0"):
        periodic_pairs_of(bad)


# --- laminates: exact to solver precision ----------------------------------------------------


@pytest.mark.parametrize("element", ["P1", "P2"])
@pytest.mark.parametrize("across", ["rows", "columns"])
def test_periodic_laminate_gives_the_arithmetic_and_harmonic_means(element, across):
    img = layers()
    k = {0: 1.0, 1: 10.0, 2: 3.0}
    if across == "columns":
        img = img.T.copy()
    mesh = pixel_mesh(img)
    res = homogenize(mesh, conductivity=k, periodic_pairs=periodic_pairs_of(mesh), element=element)
    frac = fractions(img)
    arithmetic = sum(f * k[v] for v, f in frac.items())
    harmonic = 1.0 / sum(f / k[v] for v, f in frac.items())
    expected = np.diag([harmonic, arithmetic] if across == "rows" else [arithmetic, harmonic])
    assert rel(res.tensor, expected) < 1e-10
    assert res.volume_fractions == pytest.approx(frac, abs=1e-14)


def test_dirichlet_laminate_on_a_mesh_image_mesh():
    """Kinematic conditions: the arithmetic mean along the layers is exact; across, u = E·x on
    the left and right sides over-constrains the layers, so the value lies strictly between the
    harmonic and arithmetic means."""
    mask = np.zeros((32, 48), dtype=bool)
    mask[8:20] = True
    mesh = morphomesh.mesh_image(mask, seed=0).mesh
    f = mask.mean()
    arithmetic, harmonic = f * K2 + (1 - f) * K1, 1.0 / (f / K2 + (1 - f) / K1)
    for element in ("P1", "P2"):
        res = homogenize(mesh, conductivity={0: K1, 1: K2}, boundary="dirichlet", element=element)
        assert abs(res.tensor[1, 1] / arithmetic - 1) < 1e-10
        assert abs(res.tensor[0, 1]) < 1e-10 * arithmetic
        assert harmonic * 1.05 < res.tensor[0, 0] < arithmetic


@pytest.mark.parametrize("element", ["P1", "P2"])
def test_periodic_laminate_stiffness_is_the_exact_plane_strain_laminate(element):
    img = layers()
    mesh = pixel_mesh(img)
    res = homogenize(
        mesh, stiffness=MATERIALS, periodic_pairs=periodic_pairs_of(mesh), element=element
    )
    assert rel(res.tensor, laminate_stiffness(fractions(img), MATERIALS)) < 1e-10
    assert res.fluctuations.shape == (3, len(mesh.points), 2)


def test_stiffness_as_voigt_matrices_gives_the_same_tensor():
    img = layers()
    mesh = pixel_mesh(img)
    pairs = periodic_pairs_of(mesh)
    voigt = {}
    for label, (young, nu) in MATERIALS.items():
        lam, mu = lame(young, nu)
        voigt[label] = [[lam + 2 * mu, lam, 0], [lam, lam + 2 * mu, 0], [0, 0, mu]]
    a = homogenize(mesh, stiffness=MATERIALS, periodic_pairs=pairs).tensor
    b = homogenize(mesh, stiffness=voigt, periodic_pairs=pairs).tensor
    np.testing.assert_allclose(b, a, rtol=1e-13, atol=1e-13 * np.abs(a).max())


def test_homogeneous_anisotropic_tensor_is_returned_unchanged():
    k = np.array([[2.0, 0.7], [0.7, 1.0]])
    img = random_image(8)
    mesh = pixel_mesh(img)
    for boundary in ("periodic", "dirichlet"):
        pairs = periodic_pairs_of(mesh)
        res = homogenize(mesh, conductivity={0: k, 1: k}, periodic_pairs=pairs, boundary=boundary)
        assert rel(res.tensor, k) < 1e-12
        assert np.abs(res.fluctuations).max() < 1e-10


# --- bounds, symmetry, periodic vs kinematic ---------------------------------------------------


def test_random_image_within_the_hashin_shtrikman_bounds():
    img = random_image()
    mesh = pixel_mesh(img, sub=2)
    res = homogenize(mesh, conductivity={0: K1, 1: K2}, periodic_pairs=periodic_pairs_of(mesh))
    K = res.tensor
    assert np.abs(K - K.T).max() < 1e-10 * np.abs(K).max()
    lam = np.linalg.eigvalsh(K)
    assert lam.min() > 0
    f2 = res.volume_fractions[1]
    assert f2 == pytest.approx(img.mean(), abs=1e-12)
    lower, upper = hashin_shtrikman(f2)
    assert lower < lam.min() and lam.max() < upper  # the isotropic form, on each eigenvalue
    # the anisotropic (trace) form of the bounds, which holds for any microstructure
    f1 = 1 - f2
    assert np.sum(1 / (lam - K1)) <= 2 / (f2 * (K2 - K1)) + f1 / (f2 * K1)
    assert np.sum(1 / (K2 - lam)) <= 2 / (f1 * (K2 - K1)) - f2 / (f1 * K2)


@pytest.mark.parametrize("kind", ["conductivity", "stiffness"])
def test_kinematic_tensor_is_above_the_periodic_one(kind):
    img = random_image(16, seed=3)
    mesh = pixel_mesh(img)
    props = {kind: {0: K1, 1: K2} if kind == "conductivity" else MATERIALS}
    pairs = periodic_pairs_of(mesh)
    per = homogenize(mesh, periodic_pairs=pairs, **props).tensor
    kin = homogenize(mesh, boundary="dirichlet", **props).tensor
    gap = np.linalg.eigvalsh(0.5 * (kin - per + (kin - per).T))
    assert gap.min() > -1e-10 * np.abs(per).max()
    assert gap.max() > 1e-3 * np.abs(per).max()  # and the two differ on this small window


# --- the square inclusion array against an FFT reference -------------------------------------


def test_fft_reference_is_exact_on_a_laminate():
    img = layers()
    k = np.choose(img, [1.0, 10.0, 3.0])
    frac = fractions(img)
    vals = {0: 1.0, 1: 10.0, 2: 3.0}
    harmonic = 1.0 / sum(f / vals[v] for v, f in frac.items())
    arithmetic = sum(f * vals[v] for v, f in frac.items())
    assert rel(fft_conductivity(k), np.diag([harmonic, arithmetic])) < 1e-7


def test_square_inclusion_converges_to_the_fft_reference():
    """A square of side L/2 in a square cell, contrast 10. P1 on the pixel mesh and the FFT
    scheme on the same pixel grid, at n = 16, 32, 64: their difference shrinks (both converge
    to the same continuum value), and both approach the FFT value at n = 256."""
    reference = fft_conductivity(np.where(square_inclusion(256) == 1, K2, K1))[0, 0]
    fe_err, fft_err, diff = [], [], []
    for n in (16, 32, 64):
        img = square_inclusion(n)
        mesh = pixel_mesh(img)
        fe = homogenize(mesh, conductivity={0: K1, 1: K2}, periodic_pairs=periodic_pairs_of(mesh))
        assert abs(fe.tensor[0, 0] - fe.tensor[1, 1]) < 1e-10  # the square's symmetry
        ff = fft_conductivity(np.where(img == 1, K2, K1))[0, 0]
        fe_err.append(abs(fe.tensor[0, 0] / reference - 1))
        fft_err.append(abs(ff / reference - 1))
        diff.append(abs(fe.tensor[0, 0] / ff - 1))
    assert diff[0] > 1.8 * diff[1] > 1.8**2 * diff[2]
    assert fe_err[0] > 1.8 * fe_err[1] > 1.8**2 * fe_err[2]
    assert fft_err[0] > fft_err[1] > fft_err[2]
    assert diff[-1] < 2e-3 and fe_err[-1] < 2e-3  # a few 0.1 % at 64 px per cell


# --- P1 against P2 ---------------------------------------------------------------------------


def test_p1_and_p2_agree_on_a_disc_and_p2_is_below():
    """On the same mesh the P2 space holds the P1 one, so its energy, hence the kinematic
    tensor, is lower (Loewner order); the two agree within 1 % on a fine disc mesh."""
    r, c = np.mgrid[0:48, 0:48]
    mask = np.hypot(r - 23.5, c - 23.5) < 14
    mesh = morphomesh.mesh_image(mask, seed=0, spacing=2, interior_spacing=2).mesh
    for props in ({"conductivity": {0: K1, 1: K2}}, {"stiffness": MATERIALS}):
        p1 = homogenize(mesh, boundary="dirichlet", element="P1", **props).tensor
        p2 = homogenize(mesh, boundary="dirichlet", element="P2", **props).tensor
        assert rel(p1, p2) < 1e-2
        assert np.linalg.eigvalsh(0.5 * (p1 - p2 + (p1 - p2).T)).min() > 0


def test_p1_and_p2_agree_on_the_periodic_square_inclusion():
    img = square_inclusion(32)
    mesh = pixel_mesh(img)
    pairs = periodic_pairs_of(mesh)
    p1 = homogenize(mesh, conductivity={0: K1, 1: K2}, periodic_pairs=pairs).tensor
    p2 = homogenize(mesh, conductivity={0: K1, 1: K2}, periodic_pairs=pairs, element="P2").tensor
    assert 0 < p1[0, 0] / p2[0, 0] - 1 < 5e-3


# --- the result -----------------------------------------------------------------------------


def test_fluctuations_are_periodic_with_zero_mean_and_scale_with_the_pixel():
    img = random_image(12, seed=1)
    mesh = pixel_mesh(img)
    pairs = periodic_pairs_of(mesh)
    res = homogenize(mesh, conductivity={0: K1, 1: K2}, periodic_pairs=pairs)
    u = res.fluctuations
    assert u.shape == (2, len(mesh.points))
    np.testing.assert_allclose(u[:, pairs[:, 0]], u[:, pairs[:, 1]], atol=1e-12)
    area = np.abs(mesh.areas())
    nodal_mean = (u[:, mesh.triangles].mean(axis=2) * area).sum(axis=1) / area.sum()
    np.testing.assert_allclose(nodal_mean, 0, atol=1e-12)
    scaled = homogenize(mesh, conductivity={0: K1, 1: K2}, periodic_pairs=pairs, pixel_size=0.5)
    np.testing.assert_allclose(scaled.tensor, res.tensor, rtol=1e-12)
    np.testing.assert_allclose(scaled.fluctuations, 0.5 * u, atol=1e-12)
    assert res.boundary == "periodic" and res.kind == "conductivity"
    text = repr(res)
    assert text.startswith("EffectiveProperties(conductivity, periodic, P1, [") and "\n" not in text


def test_the_mesh_periodic_pairs_are_used_by_default():
    mesh = pixel_mesh(layers())
    pairs = periodic_pairs_of(mesh)
    fields = ("points", "triangles", "phase", "shape")
    tagged = types.SimpleNamespace(**{f: getattr(mesh, f) for f in fields}, periodic_pairs=pairs)
    k = {0: 1.0, 1: 10.0, 2: 3.0}
    a = homogenize(tagged, conductivity=k).tensor
    np.testing.assert_array_equal(a, homogenize(mesh, conductivity=k, periodic_pairs=pairs).tensor)


def test_import_does_not_load_scikit_fem():
    code = "import sys, morphomesh; morphomesh.homogenize; assert 'skfem' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# --- errors ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small():
    mesh = pixel_mesh(np.array([[0, 1], [1, 2]]))
    return mesh, periodic_pairs_of(mesh)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"conductivity": {0: 1.0, 1: 2.0}}, r"conductivity has no value for label 2"),
        ({"conductivity": {0: 1.0, 1: 0.0, 2: 1.0}}, r"conductivity of label 1 must be positive"),
        ({"conductivity": {0: 1.0, 1: -3.0, 2: 1.0}}, r"label 1 must be positive, got -3"),
        ({"conductivity": {0: 1, 1: [[1, 2], [0, 1]], 2: 1}}, r"label 1 must be a symmetric 2×2"),
        (
            {"conductivity": {0: 1, 1: [[1, 0], [0, -1]], 2: 1}},
            r"label 1 must be positive definite",
        ),
        ({"conductivity": {0: 1, 1: [1, 2, 3], 2: 1}}, r"a number or a 2×2 tensor"),
        ({"stiffness": {0: (1, 0.3), 2: (1, 0.3)}}, r"stiffness has no value for label 1"),
        ({"stiffness": {0: (1, 0.5), 1: (1, 0.3), 2: (1, 0.3)}}, r"Poisson's ratio of label 0"),
        ({"stiffness": {0: (1, -1.0), 1: (1, 0.3), 2: (1, 0.3)}}, r"in \(-1, 0.5\), got -1"),
        ({"stiffness": {0: (0, 0.3), 1: (1, 0.3), 2: (1, 0.3)}}, r"Young's modulus of label 0"),
        ({}, r"exactly one of conductivity"),
        ({"conductivity": {0: 1, 1: 1, 2: 1}, "stiffness": MATERIALS}, r"exactly one of"),
        ({"conductivity": {0: 1, 1: 1, 2: 1}, "boundary": "free"}, r"'periodic' or 'dirichlet'"),
        ({"conductivity": {0: 1, 1: 1, 2: 1}, "element": "P3"}, r"'P1' or 'P2'"),
        (
            {"conductivity": {0: 1, 1: 1, 2: 1}, "pixel_size": 0},
            r"pixel_size must be a positive number",
        ),
    ],
)
def test_errors_name_the_problem(small, kwargs, message):
    mesh, pairs = small
    with pytest.raises(ValueError, match=message):
        homogenize(mesh, periodic_pairs=pairs, **kwargs)


def test_periodic_without_pairs_says_what_to_do(small):
    mesh, _ = small
    with pytest.raises(ValueError) as info:
        homogenize(mesh, conductivity={0: 1, 1: 2, 2: 3})
    text = str(info.value)
    assert "periodic_pairs needed (mesh_image(..., periodic=True) gives them" in text
    assert "periodic_pairs_of(mesh)" in text and "boundary='dirichlet'" in text


def test_wrong_pairs_are_refused(small):
    mesh, pairs = small
    k = {0: 1, 1: 2, 2: 3}
    assert np.array_equal(mesh.points[pairs[1]], [[0.5, -0.5], [0.5, 1.5]])  # mid left side
    with pytest.raises(ValueError, match="do not match the mesh's sides"):
        homogenize(mesh, conductivity=k, periodic_pairs=np.delete(pairs, 1, axis=0))
    rolled = pairs.copy()
    rolled[:3, 1] = np.roll(rolled[:3, 1], 1)  # left vertices tied to other rows
    with pytest.raises(ValueError, match="do not match the mesh's sides"):
        homogenize(mesh, conductivity=k, periodic_pairs=rolled)
    swapped = homogenize(mesh, conductivity=k, periodic_pairs=pairs[:, ::-1])  # either order
    plain = homogenize(mesh, conductivity=k, periodic_pairs=pairs)
    np.testing.assert_array_equal(swapped.tensor, plain.tensor)
    with pytest.raises(ValueError, match=r"\(K, 2\) array of vertex indices"):
        homogenize(mesh, conductivity=k, periodic_pairs=np.zeros((3, 3), dtype=int))
    with pytest.raises(ValueError, match="outside 0..8"):
        homogenize(mesh, conductivity=k, periodic_pairs=[[0, 9]])


def test_a_mesh_whose_sides_do_not_match_is_refused_for_periodic_conditions():
    mask = np.zeros((32, 48), dtype=bool)
    mask[8:20] = True
    mesh = morphomesh.mesh_image(mask, seed=0).mesh
    with pytest.raises(ValueError, match="not periodic"):
        homogenize(mesh, conductivity={0: 1, 1: 2}, periodic_pairs=[[0, 1]])


# --- real periodic meshes (mesh_image(..., periodic=True)) -----------------------------------


def test_periodic_mesh_of_a_random_image_is_within_the_bounds():
    img = random_image(64, seed=4).astype(bool)
    mesh = morphomesh.mesh_image(img, periodic=True, seed=0).mesh
    res = homogenize(mesh, conductivity={0: K1, 1: K2}, element="P2")  # its own pairs
    K = res.tensor
    assert np.abs(K - K.T).max() < 1e-10 * np.abs(K).max()
    lam = np.linalg.eigvalsh(K)
    lower, upper = hashin_shtrikman(res.volume_fractions[1])
    assert lower < lam.min() and lam.max() < upper
    kin = homogenize(mesh, conductivity={0: K1, 1: K2}, element="P2", boundary="dirichlet")
    assert np.linalg.eigvalsh(kin.tensor - K).min() > -1e-10  # kinematic above periodic


def test_periodic_mesh_of_the_square_inclusion_matches_the_fft_reference():
    """The square's sides lie on pixel edges, so the periodic mesh is exact there: P2 on it and
    on its uniform refinements converges to the continuum value for the square, which the FFT
    scheme approaches as its grid is refined (within 0.1 % at 256 px per cell)."""
    reference = fft_conductivity(np.where(square_inclusion(256) == 1, K2, K1))[0, 0]
    img = square_inclusion(64).astype(bool)
    mesh = morphomesh.mesh_image(img, periodic=True, seed=0).mesh
    errors = []
    for _ in range(3):
        fe = homogenize(mesh, conductivity={0: K1, 1: K2}, element="P2").tensor
        assert abs(fe[0, 0] - fe[1, 1]) < 1e-3 * fe[0, 0] and abs(fe[0, 1]) < 1e-3 * fe[0, 0]
        errors.append(abs(fe[0, 0] / reference - 1))
        mesh = mesh.refined()
        assert mesh.periodic_pairs is not None
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] < 1e-2 and errors[2] < 1e-3


@pytest.mark.parametrize("shape, across", [((32, 48), 0), ((32, 32), 1), ((40, 60), 1)])
def test_periodic_mesh_image_laminates_give_the_means_and_bracket(shape, across):
    """`mesh_image(..., periodic=True)` on small laminates (sides split at one or two points):
    the report passes on the torus, homogenize takes the mesh's pairs by itself and gives the
    harmonic mean across the layers and the arithmetic mean along them; the kinematic tensor
    of the same mesh is above it in the Loewner order."""
    mask = np.zeros(shape, dtype=bool)
    n = shape[across]
    sl = slice(n // 4, n // 4 + 3 * n // 8)
    if across == 0:
        mask[sl] = True
    else:
        mask[:, sl] = True
    res = morphomesh.mesh_image(mask, periodic=True, seed=0)
    assert res.report.ok, res.report.summary()
    assert res.report.periodic["match"] and res.report.topology["on"] == "torus"
    assert res.report.topology["mesh"][1] == {"components": 1, "euler": 0}  # an annulus
    f = mask.mean()
    arithmetic, harmonic = (1 - f) * K1 + f * K2, 1 / ((1 - f) / K1 + f / K2)
    want = [harmonic, arithmetic] if across == 0 else [arithmetic, harmonic]
    for element in ("P2", "P1"):
        K = homogenize(res.mesh, conductivity={0: K1, 1: K2}, element=element).tensor
        np.testing.assert_allclose(np.diag(K), want, rtol=1e-9)
    kin = homogenize(res.mesh, conductivity={0: K1, 1: K2}, boundary="dirichlet").tensor  # P1
    gap = np.linalg.eigvalsh(0.5 * (kin - K + (kin - K).T))
    assert gap.min() > -1e-10 * arithmetic and gap.max() > 1e-3


# --- volumes: tetrahedra, kinematic conditions -------------------------------------------------


def _voxel_fe(labels, k, voxel=(1.0, 1.0, 1.0)):
    """The kinematic (Dirichlet) conductivity of a voxel image by trilinear hexahedra, one per
    voxel: the reference the tetrahedral mesh is checked against (an independent code path)."""
    import skfem
    from scipy.sparse.linalg import spsolve

    P, R, C = labels.shape
    axes = [(np.arange(n + 1) - 0.5) * d for n, d in zip((P, R, C), voxel, strict=True)]
    m = skfem.MeshHex.init_tensor(*axes)
    idx = np.rint(m.p[:, m.t].mean(1) / np.asarray(voxel)[:, None]).astype(int)
    kk = np.vectorize(k.get)(labels[idx[0], idx[1], idx[2]]).astype(float)
    basis = skfem.Basis(m, skfem.ElementHex1())

    @skfem.BilinearForm
    def form(u, v, w):
        return w["k"] * sum(u.grad[i] * v.grad[i] for i in range(3))

    A = form.assemble(basis, k=np.repeat(kk[:, None], basis.X.shape[1], 1)).tocsr()
    x = basis.doflocs
    inner = np.setdiff1d(np.arange(basis.N), basis.get_dofs().flatten())
    U = []
    for j in range(3):
        f = np.zeros(basis.N)
        f[inner] = spsolve(A[inner][:, inner].tocsc(), -(A @ x[j])[inner])
        U.append(x[j] + f)
    return np.stack(list(x), 1).T @ (A @ np.stack(U, 1)) / (P * R * C * np.prod(voxel))


def _ball(n=16, r=5.2):
    zz, yy, xx = np.mgrid[:n, :n, :n]
    return (((zz - 7.5) ** 2 + (yy - 7.3) ** 2 + (xx - 7.6) ** 2) < r**2).astype(np.int64)


@pytest.mark.parametrize("voxel", [(1.0, 1.0, 1.0), (2.0, 1.0, 1.0)])
def test_volume_conductivity_matches_a_voxel_fe_reference(voxel):
    pytest.importorskip("tetgen")
    ball = _ball()
    k = {0: 1.0, 1: 10.0}
    mesh = morphomesh.mesh_labels(ball, seed=0, report=False, voxel_size=voxel).mesh
    res = homogenize(mesh, conductivity=k, boundary="dirichlet", element="P2")
    ref = _voxel_fe(ball, k, voxel)
    K = res.tensor
    assert K.shape == (3, 3) and res.info["asymmetry"] < 1e-9
    # within 3 % of the voxel FE (the mesh's ball is 1.4 % smaller than its voxels)
    assert np.allclose(np.diag(K), np.diag(ref), rtol=0.03), (np.diag(K), np.diag(ref))
    frac = res.volume_fractions[1]
    assert abs(frac - ball.mean()) < 0.02 * ball.mean()
    voigt, reuss = 1 + 9 * frac, 1 / (1 - frac + frac / 10)
    assert reuss < np.linalg.eigvalsh(K).min() and np.linalg.eigvalsh(K).max() < voigt
    if voxel[0] != voxel[1]:  # the long z-voxels: the tensor in physical space differs along z
        assert K[0, 0] > K[1, 1] * 1.1 and ref[0, 0] > ref[1, 1] * 1.1


def test_volume_laminate_along_the_layers_is_the_arithmetic_mean():
    pytest.importorskip("tetgen")
    v = np.zeros((10, 12, 12), np.int64)
    v[:, :, 5:] = 1  # layers across the columns
    mesh = morphomesh.mesh_labels(v, seed=0, report=False).mesh
    K = homogenize(mesh, conductivity={0: 1.0, 1: 10.0}, boundary="dirichlet").tensor
    mean = (5 * 1.0 + 7 * 10.0) / 12
    assert np.isclose(K[0, 0], mean, rtol=1e-9) and np.isclose(K[1, 1], mean, rtol=1e-9)
    harmonic = 1 / (5 / 12 + 7 / 120)
    assert harmonic < K[2, 2] < mean
    # a homogeneous box: the material's own isotropic stiffness, exactly
    S = homogenize(mesh, stiffness={0: (2.0, 0.3), 1: (2.0, 0.3)}, boundary="dirichlet")
    assert S.tensor.shape == (6, 6)
    assert np.allclose(S.tensor, morphomesh._homogenize.isotropic_voigt(2.0, 0.3), atol=1e-9)
    with pytest.raises(ValueError, match="boundary='dirichlet'"):
        homogenize(mesh, conductivity={0: 1.0, 1: 2.0})
    with pytest.raises(ValueError, match="3×3 tensor"):
        homogenize(mesh, conductivity={0: np.eye(2), 1: 1.0}, boundary="dirichlet")
