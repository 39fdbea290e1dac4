"""Input checks shared by every stage: clear errors that name the problem."""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

__all__ = [
    "as_labels",
    "as_mask",
    "check_connectivity",
    "check_positive",
    "not_a_mask_reason",
    "plain_number",
    "two_valued",
]


def plain_number(value) -> str:
    """`value` written as a person reads it: ``0.494``, ``255``, ``1e-06``, never
    ``np.float64(0.494...)``."""
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, Integral | np.integer):
        return str(int(value))
    return f"{float(value):.4g}"


def two_valued(arr: np.ndarray) -> bool:
    """True if the numeric array holds at most two distinct values (a mask without a threshold).

    Two passes of min/max and equality, no sort: cheap enough for every stage's input check.
    """
    if arr.dtype == bool or arr.size == 0:
        return True
    lo, hi = arr.min(), arr.max()
    return bool(lo == hi or np.all((arr == lo) | (arr == hi)))


def not_a_mask_reason(arr: np.ndarray) -> str:
    """What `arr` holds when it has more than two values: ``'an integer image with 256
    distinct values (0 to 255)'`` or ``'a grey image (float values from 0.0123 to 0.987)'``."""
    lo, hi = plain_number(arr.min()), plain_number(arr.max())
    if arr.dtype.kind in "iu":
        n = np.unique(arr).size
        return f"an integer image with {n} distinct values ({lo} to {hi})"
    return f"a grey image (float values from {lo} to {hi})"


def _threshold_value(arr: np.ndarray, threshold) -> float:
    if isinstance(threshold, str):
        if threshold.strip().lower() == "otsu":
            from skimage.filters import threshold_otsu

            return float(threshold_otsu(arr))
        try:
            threshold = float(threshold)
        except ValueError:
            raise ValueError(f"threshold must be a number or 'otsu', got {threshold!r}") from None
    if isinstance(threshold, bool) or not isinstance(threshold, Real | np.number):
        raise TypeError(f"threshold must be a number or 'otsu', got {type(threshold).__name__}")
    threshold = float(threshold)
    if not math.isfinite(threshold):
        raise ValueError(f"threshold must be a finite number, got {plain_number(threshold)}")
    return threshold


def as_mask(
    image, *, name: str = "mask", threshold: float | str | None = None, ndim: int = 2
) -> np.ndarray:
    """Return a 2D boolean mask X from a binary image, or from any image and a threshold.

    An image with more than two distinct values is not read as a mask unless told how: a grey
    image needs a `threshold`, and a label image is meshed label by label with `mesh_labels`
    (or merged, X = labels > 0, with ``threshold=0``).

    Parameters
    ----------
    image : (M, N) array_like of bool, int or float
        A binary image: bool (``True`` is the object X), or at most two distinct values (0/1,
        0/255, ...: X is the larger value; with a single value, X = image > 0). Any other image
        needs `threshold`.
    name : str
        The argument's name, used in error messages.
    threshold : float or 'otsu', optional
        X = image > threshold; ``'otsu'`` computes the threshold by Otsu's method.
    ndim : {2, 3}
        The dimension asked for (3: a volume (P, R, C)).

    Returns
    -------
    mask : (M, N) ndarray of bool

    Raises
    ------
    TypeError
        The image is not numeric (strings, objects, complex numbers), or `threshold` is neither
        a number nor ``'otsu'``.
    ValueError
        The image is not 2D, is empty, holds NaN or infinity, or has more than two distinct
        values and no threshold.
    """
    arr = np.asarray(image)
    if arr.dtype == object or arr.dtype.kind in "USVcmM":
        raise TypeError(f"{name} must be a numeric or boolean 2D array, got dtype {arr.dtype!s}")
    if ndim == 3 and arr.ndim != 3:
        raise ValueError(f"{name} must be a 3D volume (P, R, C), got an array of shape {arr.shape}")
    if ndim == 2 and arr.ndim != 2:
        hint = ""
        if arr.ndim == 3:
            hint = (
                " (a 3D stack or a colour image: pass one plane, e.g. image[0], "
                "or convert colour to grey and threshold it)"
            )
        raise ValueError(f"{name} must be a 2D image, got an array of shape {arr.shape}{hint}")
    if arr.size == 0 or min(arr.shape) < 1:
        raise ValueError(f"{name} is empty (shape {arr.shape})")
    if arr.dtype == bool:
        return arr.copy()
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} holds NaN or infinite values; clean or mask them first")
    if threshold is not None:
        return arr > _threshold_value(arr, threshold)
    lo, hi = arr.min(), arr.max()
    if lo == hi:
        return arr > 0
    if two_valued(arr):
        return arr == hi
    other = (
        "or mesh every value as its own region with mesh_labels"
        if arr.dtype.kind in "iu"
        else "or segment it first"
    )
    raise ValueError(
        f"{name} is {not_a_mask_reason(arr)}, not a mask: threshold it "
        f"(threshold=VALUE for X = image > VALUE, or threshold='otsu'), {other}"
    )


def as_labels(image, *, name: str = "labels", ndim: int = 2) -> np.ndarray:
    """Return a 2D (or, with ``ndim=3``, 3D) int64 label image: every distinct value is a
    region.

    Parameters
    ----------
    image : (M, N) array_like of int or bool
        Integer labels (any values, negative too). A boolean mask is the labels 0 and 1. Float
        arrays are accepted when every value is a whole number (labels saved as floats).
    name : str
        The argument's name, used in error messages.
    ndim : {2, 3}
        The dimension asked for (3: a volume (P, R, C)).

    Raises
    ------
    TypeError
        The image is not numeric.
    ValueError
        The image is not 2D, is empty, or holds values that are not whole numbers.
    """
    arr = np.asarray(image)
    if arr.dtype == object or arr.dtype.kind in "USVcmM":
        raise TypeError(f"{name} must be an integer 2D array, got dtype {arr.dtype!s}")
    if ndim == 3 and arr.ndim != 3:
        raise ValueError(f"{name} must be a 3D volume (P, R, C), got an array of shape {arr.shape}")
    if ndim == 2 and arr.ndim != 2:
        hint = " (a 3D stack or a colour image: pass one plane, e.g. labels[0])"
        raise ValueError(
            f"{name} must be a 2D image, got an array of shape {arr.shape}"
            + (hint if arr.ndim == 3 else "")
        )
    if arr.size == 0 or min(arr.shape) < 1:
        raise ValueError(f"{name} is empty (shape {arr.shape})")
    if arr.dtype == bool:
        return arr.astype(np.int64)
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} holds NaN or infinite values")
        if not np.all(arr == np.round(arr)) or np.abs(arr).max() > 2**53:
            raise ValueError(
                f"{name} holds values that are not whole numbers (a grey image?): labels must "
                "be integers; threshold a grey image with mesh_image(image, threshold=...)"
            )
    if arr.dtype.kind == "u" and arr.dtype.itemsize == 8 and arr.max() > np.iinfo(np.int64).max:
        raise ValueError(f"{name} holds values above 2**63 - 1")
    return arr.astype(np.int64)


def check_connectivity(connectivity) -> int:
    """Return the connectivity of X (1: 4-connected, 2: 8-connected) or raise ValueError."""
    if connectivity not in (1, 2) or isinstance(connectivity, bool):
        raise ValueError(
            "connectivity must be 1 (X 4-connected, its complement 8-connected) or 2 "
            "(X 8-connected, its complement 4-connected), got "
            + (
                plain_number(connectivity)
                if isinstance(connectivity, np.number)
                else repr(connectivity)
            )
        )
    return int(connectivity)


def check_positive(value, name: str, *, allow_zero: bool = False) -> float:
    """Return `value` as a float if it is a finite positive number, else raise."""
    if isinstance(value, bool) or not isinstance(value, Real | np.floating | np.integer):
        raise TypeError(f"{name} must be a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be {bound}, got {value}")
    return value
