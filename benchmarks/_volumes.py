"""Test volumes for the volume benchmark (and tests): generated, deterministic, nothing downloaded.

Every function returns a C-contiguous int64 array (P, R, C). The synthetic shapes come with the
answer the image must give under the binary saddle rule (object 26-connected, background
6-connected): ``EXPECTED[name]`` maps a label to its (components, Euler characteristic).

* ``torus``: a solid torus (χ = 0);
* ``hollow_sphere``: a spherical shell around a cavity (the shell χ = 2; the background in two
  components);
* ``linked_rings``: two solid tori through each other, not touching (2 components, χ = 0);
* ``sheet``: a square sheet one voxel thick, inside the box (a disc: χ = 1);
* ``rod``: a rod one voxel thick, inside the box (χ = 1);
* ``three_cubes``: cubes of labels 1, 2, 3 touching by faces and an edge, in a background 0;
* ``saddles``: chains of voxels touching only by an edge or a corner (diagonal saddles), one
  26-connected object each;
* ``blobs(n)``: ``skimage.data.binary_blobs(n, n_dim=3, volume_fraction=0.5)``;
* ``grains``: a Voronoi grain map (every voxel to its nearest seed, no background);
* ``nuclei``: touching ellipsoids (radii 6-10 voxels, random orientation) in a background 0,
  their union split between them by a watershed of its distance map from the centres;
* ``mri``: a three-label block: a folded "white matter" (2) inside a "grey matter" shell (1)
  2-3 voxels thick, in a background 0.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage as ndi

__all__ = [
    "EXPECTED",
    "SYNTHETIC",
    "blobs",
    "grains",
    "hollow_sphere",
    "linked_rings",
    "mri",
    "nuclei",
    "rod",
    "saddles",
    "sheet",
    "three_cubes",
    "torus",
]


def _grid(shape):
    return np.indices(shape, dtype=np.float64)


def _solid_torus(shape, centre, axis, R, r):
    """A solid torus: the circle of radius R around `axis` (0, 1, 2) through `centre`, thickened
    to radius r."""
    g = _grid(shape)
    d = [g[a] - centre[a] for a in range(3)]
    h = d[axis]
    u, v = (d[a] for a in range(3) if a != axis)
    rho = np.sqrt(u * u + v * v)
    return (rho - R) ** 2 + h * h <= r * r


def torus(shape=(20, 40, 40)) -> np.ndarray:
    """A solid torus (major radius 12, minor 4.5) around the plane axis: χ = 0."""
    c = [(s - 1) / 2 for s in shape]
    return _solid_torus(shape, c, 0, 12.0, 4.5).astype(np.int64)


def hollow_sphere(shape=(32, 32, 32)) -> np.ndarray:
    """A spherical shell (radii 6 and 12): the shell χ = 2, a cavity inside."""
    g = _grid(shape)
    c = [(s - 1) / 2 for s in shape]
    r = np.sqrt(sum((g[a] - c[a]) ** 2 for a in range(3)))
    return ((r <= 12.0) & (r > 6.0)).astype(np.int64)


def linked_rings(shape=(36, 48, 36)) -> np.ndarray:
    """Two solid tori through each other (major radius 10, minor 2.5), 2.5 voxels apart at
    least: two components, each χ = 0."""
    c = np.array([(s - 1) / 2 for s in shape])
    a = _solid_torus(shape, c + (0, -5, 0), 0, 10.0, 2.5)  # in the (row, col) plane
    b = _solid_torus(shape, c + (0, 5, 0), 2, 10.0, 2.5)  # in the (plane, row) plane
    if np.any(a & b):  # pragma: no cover - a fixed construction
        raise AssertionError("the rings touch")
    return (a | b).astype(np.int64)


def sheet(shape=(16, 24, 24)) -> np.ndarray:
    """A 16 x 16 sheet one voxel thick in the middle plane (a disc: χ = 1)."""
    v = np.zeros(shape, np.int64)
    v[shape[0] // 2, 4:20, 4:20] = 1
    return v


def rod(shape=(24, 16, 16)) -> np.ndarray:
    """A rod one voxel thick along the planes, 16 voxels long (χ = 1)."""
    v = np.zeros(shape, np.int64)
    v[4:20, shape[1] // 2, shape[2] // 2] = 1
    return v


def three_cubes(shape=(20, 24, 24)) -> np.ndarray:
    """Cubes of labels 1, 2, 3 (8 voxels a side): 1 and 2 share a face, 3 shares a face with
    both; background 0 around them."""
    v = np.zeros(shape, np.int64)
    v[2:10, 4:12, 4:12] = 1
    v[2:10, 12:20, 4:12] = 2
    v[10:18, 4:20, 8:16] = 3
    return v


def saddles(shape=(20, 24, 24)) -> np.ndarray:
    """Voxels touching only by an edge or a corner: a corner-to-corner diagonal chain, an
    edge-to-edge diagonal staircase and a checkerboard 2 x 2 x 2 cell (object 26-connected:
    three components)."""
    v = np.zeros(shape, np.int64)
    i = np.arange(3, 15)
    v[i, i, i + 6] = 1  # corner to corner
    v[i, 20, i + 2] = 1  # edge to edge (plane and col)
    v[16:18, 3:5, 3:5] = np.indices((2, 2, 2)).sum(0) % 2 == 0  # 4 voxels, edge-connected
    return v


SYNTHETIC = {
    "torus": torus,
    "hollow_sphere": hollow_sphere,
    "linked_rings": linked_rings,
    "sheet": sheet,
    "rod": rod,
    "three_cubes": three_cubes,
    "saddles": saddles,
}

#: label -> (components, χ) the image gives under the rule (the known answers; the background
#: around k enclosed objects, each a ball, is a box with k cavities: χ = 1 + k)
EXPECTED = {
    "torus": {1: (1, 0)},
    "hollow_sphere": {1: (1, 2), 0: (2, 3)},
    "linked_rings": {1: (2, 0)},
    "sheet": {1: (1, 1), 0: (1, 2)},
    "rod": {1: (1, 1), 0: (1, 2)},
    "three_cubes": {1: (1, 1), 2: (1, 1), 3: (1, 1), 0: (1, 2)},
    "saddles": {1: (3, 3), 0: (1, 4)},
}


def blobs(n: int = 64, *, seed: int = 0) -> np.ndarray:
    """``skimage.data.binary_blobs(n, n_dim=3, volume_fraction=0.5)`` as labels 0, 1."""
    from skimage.data import binary_blobs

    return np.ascontiguousarray(
        binary_blobs(n, n_dim=3, volume_fraction=0.5, rng=seed).astype(np.int64)
    )


def grains(shape=(96, 96, 96), n: int = 60, *, seed: int = 0) -> np.ndarray:
    """A Voronoi grain map: each voxel labelled 1..n by its nearest of n random seeds."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    seeds = rng.uniform(0, 1, (n, 3)) * np.asarray(shape)
    q = np.indices(shape, dtype=np.float64).reshape(3, -1).T
    return (cKDTree(seeds).query(q)[1].reshape(shape) + 1).astype(np.int64)


def _random_rotations(rng, n):
    q = rng.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        1,
    )


def nuclei(shape=(100, 100, 100), n: int = 50, *, seed: int = 0) -> np.ndarray:
    """About `n` touching ellipsoid nuclei (labels 1..n) in a background 0.

    Centres drawn at random at least 11 voxels apart and 8 from the box sides; each ellipsoid
    has radii 6-10 and a random orientation; their union is split between the centres by a
    watershed of its distance map (so neighbours touch along a face), and labels are renumbered
    1..n in order of the centres.
    """
    from skimage.segmentation import watershed

    rng = np.random.default_rng(seed)
    lo, hi = 8.0, np.asarray(shape, np.float64) - 9.0
    centres = []
    for _ in range(200 * n):
        c = rng.uniform(lo, hi)
        if all(np.linalg.norm(c - d) >= 11.0 for d in centres):
            centres.append(c)
            if len(centres) == n:
                break
    centres = np.asarray(centres)
    radii = rng.uniform(6.0, 10.0, (len(centres), 3))
    rot = _random_rotations(rng, len(centres))
    union = np.zeros(shape, bool)
    g = np.indices(shape, dtype=np.float64)
    for c, r, m in zip(centres, radii, rot, strict=True):
        sl = tuple(slice(max(int(c[a] - 11), 0), min(int(c[a] + 12), shape[a])) for a in range(3))
        d = np.stack([g[a][sl] - c[a] for a in range(3)], -1) @ m  # in the ellipsoid's axes
        union[sl] |= ((d / r) ** 2).sum(-1) <= 1.0
    markers = np.zeros(shape, np.int64)
    idx = np.round(centres).astype(np.int64)
    markers[idx[:, 0], idx[:, 1], idx[:, 2]] = np.arange(1, len(centres) + 1)
    dist = ndi.distance_transform_edt(union)
    lab = watershed(-dist, markers, mask=union)
    # keep, per nucleus, its largest piece (the watershed can leave a stray voxel)
    out = np.zeros(shape, np.int64)
    for k, sl in enumerate(ndi.find_objects(lab), start=1):
        if sl is None:
            continue
        comp, m = ndi.label(lab[sl] == k)
        if m > 1:
            keep = 1 + int(np.argmax(np.bincount(comp.ravel())[1:]))
            out[sl][comp == keep] = k
        else:
            out[sl][comp == 1] = k
    present = np.unique(out)
    present = present[present > 0]
    remap = np.zeros(out.max() + 1, np.int64)
    remap[present] = np.arange(1, len(present) + 1)
    return remap[out]


def mri(shape=(64, 64, 64), *, seed: int = 0) -> np.ndarray:
    """A three-label MRI-like block: white matter 2 (a folded blob), grey matter 1 (the shell of
    voxels 0-2.5 voxels outside it, so 2-3 voxels thick, following the folds), background 0."""
    rng = np.random.default_rng(seed)
    g = np.indices(shape, dtype=np.float64)
    c = [(s - 1) / 2 for s in shape]
    d = [g[a] - c[a] for a in range(3)]
    r = np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2) + 1e-9
    theta = np.arccos(np.clip(d[0] / r, -1, 1))
    phi = np.arctan2(d[1], d[2])
    R = 20.0 * np.ones(shape)
    for _ in range(4):  # folds: a few spherical harmonics-like ripples
        m, k = rng.integers(3, 7, 2)
        R += (
            rng.uniform(1.0, 2.5)
            * np.sin(m * theta + rng.uniform(0, 6.3))
            * np.cos(k * phi + rng.uniform(0, 6.3))
        )
    white = r <= R
    white = ndi.binary_opening(white, iterations=1)
    out_dist = ndi.distance_transform_edt(~white)
    v = np.zeros(shape, np.int64)
    v[(out_dist > 0) & (out_dist <= 2.5)] = 1
    v[white] = 2
    return v
