"""Input checks shared by every stage: clear errors that name the problem."""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

__all__ = ["as_labels", "as_mask", "check_connectivity", "check_positive"]


def as_mask(image, *, name: str = "mask", threshold: float | str | None = None) -> np.ndarray:
    """Return a 2D boolean mask X from a binary, label or thresholded grey image.

    Parameters
    ----------
    image : (M, N) array_like of bool, int or float
        A binary image (``True``/1 is the object X), an integer label image (X = label > 0), or,
        with `threshold`, a grey image (X = image > threshold).
    name : str
        The argument's name, used in error messages.
    threshold : float or 'otsu', optional
        Threshold for a grey image (``'otsu'``: Otsu's method). Without it, a float image must
        hold only 0 and 1.

    Returns
    -------
    mask : (M, N) ndarray of bool

    Raises
    ------
    TypeError
        The image is not numeric (strings, objects, complex numbers).
    ValueError
        The image is not 2D, is empty, holds NaN or infinity, or is grey with no threshold.
    """
    arr = np.asarray(image)
    if arr.dtype == object or arr.dtype.kind in "USVcmM":
        raise TypeError(f"{name} must be a numeric or boolean 2D array, got dtype {arr.dtype!s}")
    if arr.ndim != 2:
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
    if isinstance(threshold, str):
        if threshold != "otsu":
            try:
                threshold = float(threshold)
            except ValueError:
                raise ValueError(
                    f"threshold must be a number or 'otsu', got {threshold!r}"
                ) from None
        else:
            from skimage.filters import threshold_otsu

            threshold = float(threshold_otsu(arr))
    if threshold is not None:
        threshold = float(threshold)
        if not math.isfinite(threshold):
            raise ValueError(f"threshold must be a finite number, got {threshold}")
        return arr > threshold
    if arr.dtype.kind in "iu":
        return arr > 0
    # float without threshold: only 0/1 allowed
    values = np.unique(arr)
    if values.size <= 2 and np.all(np.isin(values, (0.0, 1.0))):
        return arr > 0.5
    raise ValueError(
        f"{name} is a grey image (float values such as {values[len(values) // 2]!r}, not only 0 "
        "and 1): segment it first or give a threshold (e.g. threshold=0.5, or 'otsu' on the "
        "command line)"
    )


def as_labels(image, *, name: str = "labels") -> np.ndarray:
    """Return a 2D int64 label image: every distinct value is a region.

    Parameters
    ----------
    image : (M, N) array_like of int or bool
        Integer labels (any values, negative too). A boolean mask is the labels 0 and 1. Float
        arrays are accepted when every value is a whole number (labels saved as floats).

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
    if arr.ndim != 2:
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
            f"(X 8-connected, its complement 4-connected), got {connectivity!r}"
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
