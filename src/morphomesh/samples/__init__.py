"""Sample images that ship with the package (generated, deterministic)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage as ndi

from .._validate import check_positive

__all__ = [
    "LABEL_SAMPLES",
    "SAMPLES",
    "article_shape",
    "grain_map",
    "load_sample",
    "nuclei",
    "synthetic_micrograph",
    "three_phase",
]


def article_shape() -> np.ndarray:
    """A shape like the article's Figure 2 (200 × 240 px).

    One object X with peaks (A), cusps and strong concavities (B), a thin neck one pixel wide,
    holes (C, D), one of them a single pixel from the outer contour, a one-pixel hole, and a
    detached small component; it touches the image's left side.

    Returns
    -------
    mask : (200, 240) ndarray of bool
    """
    H, W = 200, 240
    r, c = np.mgrid[0:H, 0:W].astype(np.float64)
    # a lobed body: radius modulated in angle gives peaks and concavities
    cy, cx = 100.0, 110.0
    ang = np.arctan2(r - cy, c - cx)
    rad = np.hypot(r - cy, c - cx)
    lobes = 62 + 14 * np.cos(5 * ang) + 6 * np.cos(11 * ang + 0.7)
    X = rad < lobes
    # sharp cusps: thin wedges cut into the body
    for a0, depth in ((0.35, 30.0), (2.2, 24.0), (-1.9, 20.0)):
        d_ang = np.angle(np.exp(1j * (ang - a0)))
        wedge = (np.abs(d_ang) < 0.06 * (1 - (lobes - rad) / depth).clip(0)) & (rad > lobes - depth)
        X &= ~wedge
    # peaks: two narrow spikes out of the body
    for a0, length in ((1.25, 26.0), (-0.95, 22.0)):
        d_ang = np.angle(np.exp(1j * (ang - a0)))
        spike = (rad < lobes + length) & (np.abs(d_ang) * rad < 4.0 * (1 - (rad - lobes) / length))
        X |= spike & (rad >= lobes - 2)
    # hole C: a round hole; hole D: an elongated hole one pixel from the outer contour
    X &= np.hypot(r - 95, c - 95) >= 12
    inner = np.hypot(r - cy, c - cx) < lobes - 1.0
    edge_band = inner & ~(np.hypot(r - cy, c - cx) < lobes - 5.0)
    hole_d = edge_band & (np.abs(np.angle(np.exp(1j * (ang - 2.75)))) < 0.18)
    hole_d &= np.hypot(r - cy, c - cx) < lobes - 2.0
    X &= ~hole_d
    X[118, 132] = False  # a one-pixel hole
    # a thin neck (one pixel wide) to a satellite blob touching the left side
    X[96:99, 0:24] = False
    X |= np.hypot(r - 100, c - 8) < 9
    X[100, 12:52] = True
    X &= ~((c < 52) & (c > 17) & (r != 100) & (np.hypot(r - 100, c - 8) >= 9))
    # a small detached component and a diagonal-only chain
    X |= np.hypot(r - 180, c - 215) < 5
    for k in range(12):
        X[20 + k, 190 + k] = True
    return X


def synthetic_micrograph(
    shape: tuple[int, int] = (512, 512),
    *,
    n_particles: int = 300,
    mean_radius: float = 9.0,
    porosity: float = 0.15,
    roughness: float = 0.06,
    seed: int = 0,
) -> np.ndarray:
    """A micrograph-like segmentation: hundreds of particles, some agglomerated, with pores.

    Particles are ellipses with log-normal sizes and random orientations, with a rough edge (a
    smooth random field perturbs the boundary by about a pixel, as a thresholded micrograph
    does); a fraction of them carry internal pores.

    Parameters
    ----------
    shape : tuple of int
    n_particles : int
    mean_radius : float
        Mean particle radius, in pixels.
    porosity : float
        Fraction of particles with a pore.
    roughness : float
        Amplitude of the boundary perturbation, relative to the particle radius (0: smooth
        ellipses, digitised).
    seed : int

    Returns
    -------
    mask : ndarray of bool
    """
    from scipy import ndimage as ndi

    H, W = int(shape[0]), int(shape[1])
    if H < 8 or W < 8:
        raise ValueError(f"shape must be at least 8 × 8, got {shape}")
    check_positive(mean_radius, "mean_radius")
    rng = np.random.default_rng(seed)
    field = np.full((H, W), np.inf)
    cy = rng.uniform(0, H, n_particles)
    cx = rng.uniform(0, W, n_particles)
    a = mean_radius * rng.lognormal(0.0, 0.35, n_particles)
    b = a * rng.uniform(0.55, 1.0, n_particles)
    th = rng.uniform(0, np.pi, n_particles)
    pores = []
    for k in range(n_particles):
        ext = int(np.ceil(a[k])) + 3
        r0, r1 = max(0, int(cy[k]) - ext), min(H, int(cy[k]) + ext + 1)
        c0, c1 = max(0, int(cx[k]) - ext), min(W, int(cx[k]) + ext + 1)
        if r0 >= r1 or c0 >= c1:
            continue
        rr, cc = np.mgrid[r0:r1, c0:c1]
        u = (cc - cx[k]) * np.cos(th[k]) + (rr - cy[k]) * np.sin(th[k])
        v = -(cc - cx[k]) * np.sin(th[k]) + (rr - cy[k]) * np.cos(th[k])
        e = np.hypot(u / a[k], v / b[k])
        field[r0:r1, c0:c1] = np.minimum(field[r0:r1, c0:c1], e)
        if rng.uniform() < porosity and b[k] > 5:
            pores.append(
                (
                    cy[k] + rng.normal(0, 0.2 * b[k]),
                    cx[k] + rng.normal(0, 0.2 * b[k]),
                    rng.uniform(1.0, 0.35 * b[k]),
                )
            )
    noise = ndi.gaussian_filter(rng.standard_normal((H, W)), 2.0)
    noise /= noise.std() + 1e-12
    X = field + roughness * noise < 1.0
    rr, cc = np.mgrid[0:H, 0:W]
    for py, px, pr in pores:
        X &= np.hypot(rr - py, cc - px) >= pr
    return X


def grain_map(shape=(256, 256), *, n_grains: int = 120, seed: int = 0) -> np.ndarray:
    """A grain map: a Voronoi tessellation of `n_grains` random seeds with slightly rough
    boundaries, labels 1..n (no background), like an EBSD or watershed segmentation."""
    H, W = shape
    rng = np.random.default_rng(seed)
    seeds = np.zeros((H, W), np.int32)
    pts = rng.integers(0, [H, W], size=(n_grains, 2))
    seeds[pts[:, 0], pts[:, 1]] = np.arange(1, n_grains + 1)
    rough = ndi.gaussian_filter(rng.standard_normal((H, W)), 1.5)
    _, (ir, ic) = ndi.distance_transform_edt(seeds == 0, return_indices=True)
    lab = seeds[ir, ic]
    # a rough boundary: each pixel near a grain boundary may take a neighbour's label
    shift = np.clip(np.rint(rough * 2), -1, 1).astype(int)
    r2 = np.clip(np.arange(H)[:, None] + shift, 0, H - 1)
    c2 = np.clip(np.arange(W)[None, :] + shift, 0, W - 1)
    return lab[r2, c2].astype(np.int32)


def nuclei(shape=(256, 256), *, seed: int = 2) -> np.ndarray:
    """An instance segmentation of touching nuclei: blobs split by a distance-transform
    watershed, background 0, objects 1..n, many of them touching."""
    from skimage.data import binary_blobs
    from skimage.segmentation import watershed

    H, W = shape
    blobs = binary_blobs(length=max(H, W), blob_size_fraction=0.08, volume_fraction=0.35,
                         rng=seed)[:H, :W]  # fmt: skip
    dist = ndi.distance_transform_edt(blobs)
    peaks = (dist == ndi.maximum_filter(dist, size=9)) & (dist > 3)
    markers, _ = ndi.label(peaks)
    return watershed(-dist, markers, mask=blobs).astype(np.int32)


def three_phase(shape=(240, 320), *, seed: int = 1) -> np.ndarray:
    """A three-phase material (labels 0, 1, 2): a smooth random grey field segmented into
    three classes by multi-Otsu thresholds, as from a grey micrograph."""
    from skimage.filters import threshold_multiotsu

    rng = np.random.default_rng(seed)
    grey = ndi.gaussian_filter(rng.standard_normal(shape), 6.0)
    grey += 0.02 * ndi.gaussian_filter(rng.standard_normal(shape), 1.0)
    t = threshold_multiotsu(grey, classes=3)
    return np.digitize(grey, t).astype(np.int32)


SAMPLES = {
    "article": article_shape,
    "micrograph": synthetic_micrograph,
    "grains": grain_map,
    "nuclei": nuclei,
    "phases": three_phase,
}

#: The samples that are label images (the others are binary masks).
LABEL_SAMPLES = ("grains", "nuclei", "phases")


def load_sample(name: str) -> np.ndarray:
    """Return a sample by name: one of `SAMPLES`. 'article' and 'micrograph' are binary masks;
    'grains' (a grain map), 'nuclei' (touching instance labels) and 'phases' (a three-phase
    material) are label images for `mesh_labels`."""
    try:
        return SAMPLES[name]()
    except KeyError:
        raise ValueError(f"unknown sample {name!r}; choose one of {sorted(SAMPLES)}") from None
