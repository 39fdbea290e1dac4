"""Stage 1 and 2: the morphological contour and the thin zones (article §2.2, §2.6, §2.10).

Notation of the article: X is the object, Xᶜ its complement, B the unit structuring element, B(r)
the disc of radius r, ε, δ and γ erosion, dilation and opening.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage as ndi

from ._labels import label_contour
from ._validate import as_mask, check_positive

__all__ = [
    "ThinZones",
    "disk",
    "inner_gradient",
    "label_contour",
    "label_erosion",
    "label_thin_zones",
    "opening_disk",
    "outer_gradient",
    "thin_zones",
]

_CROSS = ndi.generate_binary_structure(2, 1)
_SQUARE = ndi.generate_binary_structure(2, 2)


def _footprint(footprint: str) -> np.ndarray:
    if footprint == "cross":
        return _CROSS
    if footprint == "square":
        return _SQUARE
    raise ValueError(f"footprint must be 'cross' or 'square', got {footprint!r}")


def inner_gradient(mask, *, footprint: str = "cross") -> np.ndarray:
    """Inner morphological gradient ∂⁻X = X \\ ε_B(X): the contour pixels of X.

    The image border belongs to the domain, not to ∂X: outside the image counts as X, so an
    object is not given a contour where the image cuts it.

    Parameters
    ----------
    mask : (M, N) array_like of bool
        The object X (an integer label image is read as X = label > 0).
    footprint : {'cross', 'square'}
        The unit element B. With ``'cross'`` (the default) a contour pixel shares an edge with
        Xᶜ: these are exactly the pixels along the inter-pixel boundary where the mesh puts the
        phase boundary, and the set against which the Hausdorff distance (i) is measured. With
        ``'square'`` pixels touching Xᶜ only at a corner are contour too (Beucher's 8-neighbour
        gradient); such a pixel lies 0.71 px from the inter-pixel boundary's corner.

    Returns
    -------
    contour : (M, N) ndarray of bool
    """
    x = as_mask(mask)
    return x & ~ndi.binary_erosion(x, structure=_footprint(footprint), border_value=1)


def outer_gradient(mask, *, footprint: str = "cross") -> np.ndarray:
    """Contour of the complement, ∂⁻(Xᶜ) = Xᶜ \\ ε_B(Xᶜ): the pixels of Xᶜ that touch X."""
    return inner_gradient(~as_mask(mask), footprint=footprint)


def disk(radius: float) -> np.ndarray:
    """The digital disc B(r) = {(i, j) : i² + j² <= r²} as a boolean footprint."""
    return _disk(check_positive(radius, "radius"))


def _disk(r: float) -> np.ndarray:
    """`disk` of a checked radius."""
    k = math.floor(r)
    i, j = np.mgrid[-k : k + 1, -k : k + 1]
    return i * i + j * j <= r * r


def opening_disk(mask, radius: float) -> np.ndarray:
    """Opening X ∘ B(r) = δ_B(r)(ε_B(r)(X)) of X by the disc of radius r.

    Outside the image X is continued by replicating the border pixels, so an object cut by the
    image border is not thin because of the cut. Small radii use the disc footprint directly;
    from r = 8 on, two Euclidean distance transforms make the cost independent of r (the
    erosion keeps the pixels farther than r from Xᶜ, the dilation takes every pixel within r of
    what is left).

    Parameters
    ----------
    mask : (M, N) array_like of bool
    radius : float
        r > 0, in pixels.

    Returns
    -------
    opened : (M, N) ndarray of bool
        Equal to ``skimage.morphology.opening(mask, disk(r))`` away from the image border.
    """
    x = as_mask(mask)
    r = check_positive(radius, "radius")
    pad = 2 * math.ceil(r) + 2
    xp = np.pad(x, pad, mode="edge")
    if not xp.any() or xp.all():
        return x.copy()
    if r < 8:
        fp = _disk(r)
        opened = ndi.binary_dilation(ndi.binary_erosion(xp, fp, border_value=1), fp)
    else:
        eroded = ndi.distance_transform_edt(xp) > r
        if not eroded.any():
            return np.zeros_like(x)
        opened = ndi.distance_transform_edt(~eroded) <= r
    return opened[pad:-pad, pad:-pad] & x


@dataclass(frozen=True, eq=False)
class ThinZones:
    """The thin parts of a set and of its contour (article eqs. 12, 14, 15).

    Attributes
    ----------
    region : (M, N) ndarray of bool
        P(X) = X \\ (X ∘ B(r)): what the opening by the disc of radius r removes.
    contour : (M, N) ndarray of bool
        P_g = P(X) ∩ ∂⁻X: the contour pixels in thin zones, sampled λ/f there.
    radius : float
        The radius r of the opening.
    """

    region: np.ndarray
    contour: np.ndarray
    radius: float

    def __repr__(self) -> str:
        return (
            f"ThinZones(r={self.radius:g}, {int(self.region.sum())} thin pixels, "
            f"{int(self.contour.sum())} on the contour, shape={self.region.shape})"
        )


def thin_zones(mask, radius: float = 2.0, *, contour=None) -> ThinZones:
    """Thin zones P(X) = X \\ (X ∘ B(r)) and their contour part P_g = P(X) ∩ ∂⁻X.

    Call it on ``~mask`` for the narrow gaps of the complement.

    Parameters
    ----------
    mask : (M, N) array_like of bool
    radius : float
        r > 0: parts of X narrower than about 2r are thin.
    contour : (M, N) ndarray of bool, optional
        ∂⁻X, if already computed.

    Returns
    -------
    ThinZones
    """
    x = as_mask(mask)
    r = check_positive(radius, "radius")
    region = x & ~opening_disk(x, r)
    g = inner_gradient(x) if contour is None else np.asarray(contour, bool)
    return ThinZones(region=region, contour=region & g, radius=r)


# ---------------------------------------------------------------------------------------------
# labelled images: every label at once
# ---------------------------------------------------------------------------------------------


def _erode_line(x: np.ndarray, k: int, axis: int, border: bool) -> np.ndarray:
    """AND of `x` over the 2k + 1 pixels centred on each one along `axis` (`border` beyond
    the array): window ANDs of doubling lengths, then two overlapping windows per pixel."""
    n = x.shape[axis]
    k = min(int(k), n)  # a window past both ends of the line sees the whole line anyway
    if k <= 0:
        return x.copy()
    pad = [(0, 0), (0, 0)]
    pad[axis] = (k, k)
    a = np.pad(x, pad, constant_values=border)
    length, span = 2 * k + 1, 1
    idx = [slice(None), slice(None)]

    def cut(start, stop):
        idx[axis] = slice(start, stop)
        return tuple(idx)

    while 2 * span <= length:  # a[i] = AND over [i, i + span) of the padded line
        a = a[cut(None, -span)] & a[cut(span, None)]
        span *= 2
    return a[cut(0, n)] & a[cut(length - span, length - span + n)]


def square_erosion(x: np.ndarray, radius: int, *, border: bool) -> np.ndarray:
    """Erosion of a boolean image by the (2·radius + 1)² square, `border` beyond the image:
    the pixels whose chessboard distance to the nearest False pixel is above `radius` (a
    chessboard distance transform's ``depth > radius``, by separable slice ANDs, which release
    the GIL where scipy's transform does not)."""
    x = np.asarray(x, bool)
    return _erode_line(_erode_line(x, radius, 0, border), radius, 1, border)


def diamond_erosion(x: np.ndarray, radius: int, *, border: bool) -> np.ndarray:
    """Erosion of a boolean image by the taxicab ball of `radius` (that many erosions by the
    cross), `border` beyond the image: the pixels whose taxicab distance to the nearest False
    pixel is above `radius`."""
    e = np.array(x, bool)
    for _ in range(max(int(radius), 0)):
        p = e
        e = p.copy()
        e[1:] &= p[:-1]
        e[:-1] &= p[1:]
        e[:, 1:] &= p[:, :-1]
        e[:, :-1] &= p[:, 1:]
        if not border:
            e[[0, -1], :] = False
            e[:, [0, -1]] = False
    return e


#: Footprints of up to this many pixels are applied by slice ANDs / ORs (numpy releases the
#: GIL there, scipy's binary morphology does not); larger ones by scipy.
MAX_SLICED_FOOTPRINT = 25


def _sliced(x: np.ndarray, fp: np.ndarray, border: bool, erode: bool) -> np.ndarray:
    """Erosion (AND) or dilation (OR) of `x` by the centred, symmetric footprint `fp`, with
    `border` beyond the image: one shifted slice per footprint pixel."""
    H, W = x.shape
    kr, kc = fp.shape[0] // 2, fp.shape[1] // 2
    xp = np.pad(x, ((kr, kr), (kc, kc)), constant_values=border)
    out = None
    for di, dj in np.argwhere(fp):
        win = xp[di : di + H, dj : dj + W]
        if out is None:
            out = win.copy()
        elif erode:
            out &= win
        else:
            out |= win
    return out if out is not None else np.full((H, W), erode)


def binary_erosion(x: np.ndarray, fp: np.ndarray, border: bool = True) -> np.ndarray:
    """``scipy.ndimage.binary_erosion(x, fp, border_value=border)`` for a centred, symmetric
    footprint of odd sides (slice ANDs when it is small)."""
    if np.count_nonzero(fp) > MAX_SLICED_FOOTPRINT:
        return ndi.binary_erosion(x, fp, border_value=int(border))
    return _sliced(np.asarray(x, bool), fp, border, True)


def binary_dilation(x: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """``scipy.ndimage.binary_dilation(x, fp)`` for a centred, symmetric footprint of odd
    sides (slice ORs when it is small)."""
    if np.count_nonzero(fp) > MAX_SLICED_FOOTPRINT:
        return ndi.binary_dilation(x, fp)
    return _sliced(np.asarray(x, bool), fp, False, False)


def label_erosion(ranks, radius: float) -> np.ndarray:
    """ε_B(r)(ℓ) for every label at once: the pixels whose disc of radius r holds only their
    own label.

    Small radii compare the minimum and maximum label over the disc; from r = 8 on, a
    Euclidean distance transform per label, on the label's bounding box padded by r, makes the
    cost proportional to the labels' sizes, not to r².
    """
    return _label_erosion(np.asarray(ranks), check_positive(radius, "radius"))


def _label_erosion(R: np.ndarray, r: float) -> np.ndarray:
    """`label_erosion` of a checked radius."""
    if r < 8:
        fp = _disk(r)
        if R.size and R.max() - R.min() <= 1:  # two labels: two binary erosions, side by side
            from ._kernels import ContextPool

            x = R > R.min()
            with ContextPool(max_workers=2) as pool:
                a, b = pool.map(lambda m: binary_erosion(m, fp, True), (x, ~x))
            return a | b
        return ~_differs_within(R, fp)
    pad = int(math.ceil(r)) + 1
    out = np.zeros(R.shape, bool)
    lab1 = R.astype(np.int64) + 1
    H, W = R.shape
    for k, sl in enumerate(ndi.find_objects(lab1)):
        if sl is None:
            continue
        s0 = slice(max(sl[0].start - pad, 0), min(sl[0].stop + pad, H))
        s1 = slice(max(sl[1].start - pad, 0), min(sl[1].stop + pad, W))
        own = lab1[s0, s1] == k + 1
        # beyond a crop side that is the image border the label continues (the border pixels
        # are replicated); beyond any other side lies no pixel of the label within r
        edge = (s0.start == 0, s0.stop == H, s1.start == 0, s1.stop == W)
        o = np.pad(own, pad, mode="edge")
        if not edge[0]:
            o[:pad] = False
        if not edge[1]:
            o[-pad:] = False
        if not edge[2]:
            o[:, :pad] = False
        if not edge[3]:
            o[:, -pad:] = False
        inner = ndi.distance_transform_edt(o)[pad:-pad, pad:-pad]
        out[s0, s1] |= own & (inner > r)
    return out


def _differs_within(R: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """(M, N) bool: some pixel within the footprint (centred) has another label; beyond the
    image the border pixels are replicated. One comparison per pair of opposite offsets."""
    k = fp.shape[0] // 2
    H, W = R.shape
    out = np.zeros((H, W), bool)
    for dr, dc in zip(*np.nonzero(fp), strict=True):
        dr, dc = int(dr) - k, int(dc) - k
        if (dr, dc) <= (0, 0):  # each pair once: (dr, dc) and (-dr, -dc)
            continue
        # p = (i, j) against q = (i + dr, j + dc), q clamped into the image
        if dr >= H or abs(dc) >= W:
            continue
        a = R[: H - dr, max(0, -dc) : W - max(0, dc)]
        b = R[dr:, max(0, dc) : W - max(0, -dc) if dc < 0 else W]
        d = a != b
        out[: H - dr, max(0, -dc) : W - max(0, dc)] |= d
        out[dr:, max(0, dc) : W - max(0, -dc) if dc < 0 else W] |= d
    # offsets reaching beyond the border compare with the replicated border pixel, which is a
    # nearer pixel of the image: already counted by a shorter offset of the disc
    return out


def label_thin_zones(ranks, radius: float = 2.0, *, contour=None) -> ThinZones:
    """P(ℓ) = ℓ \\ (ℓ ∘ B(r)) for every label at once, and P_g = P ∩ ∂⁻ℓ.

    The opening of label ℓ is the union of the discs B(r) centred on its eroded pixels. Such a
    disc lies inside ℓ, so a pixel of ℓ within r of an eroded pixel of *any* label is within r
    of one of ℓ: one dilation of the eroded set of all labels gives every label's opening. In a
    binary image this is P(X) ∪ P(Xᶜ), the same as `thin_zones` on X and on Xᶜ.

    Parameters
    ----------
    ranks : (M, N) array_like of int
    radius : float
        r > 0, in pixels.
    contour : (M, N) ndarray of bool, optional
        `label_contour`, if already computed.

    Returns
    -------
    ThinZones
    """
    return _label_thin_zones(np.asarray(ranks), check_positive(radius, "radius"), contour)


def _label_thin_zones(R: np.ndarray, r: float, contour=None) -> ThinZones:
    """`label_thin_zones` of a checked radius (the pipeline checks it once, in `MeshParams`)."""
    pad = 2 * math.ceil(r) + 2
    Rp = np.pad(R, pad, mode="edge")  # the image border is not a cut (as in `opening_disk`)
    eroded = _label_erosion(Rp, r)
    if not eroded.any():
        opened = np.zeros(R.shape, bool)
    elif r < 8:
        opened = binary_dilation(eroded, _disk(r))[pad:-pad, pad:-pad]
    else:
        opened = (ndi.distance_transform_edt(~eroded) <= r)[pad:-pad, pad:-pad]
    region = ~opened
    g = label_contour(R) if contour is None else np.asarray(contour, bool)
    return ThinZones(region=region, contour=region & g, radius=r)
