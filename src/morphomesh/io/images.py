"""Segmented images read from files: a mask (binary, or grey thresholded) or a label image,
with every error a `UserError` in the command line's words (the command line and the batch
runner read images through here)."""

from __future__ import annotations

import logging
from pathlib import Path

from ..errors import UserError

__all__ = ["image_to_mask", "read_image", "read_pixels", "read_voxel_size", "volume_to_mask"]


_TIFF_MAGIC = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")


def read_voxel_size(path) -> tuple[tuple[float, float, float], str, str] | None:
    """The voxel size a TIFF stack's metadata gives: ``((dz, dy, dx), unit, source)``, or None
    when the file is not a TIFF or says nothing (then the caller's default, 1, 1, 1, holds).

    Read from the OME-XML ``Pixels`` element (``PhysicalSizeZ/Y/X`` and ``PhysicalSizeXUnit``)
    when there is one, else from ImageJ's metadata (``spacing`` for dz, the ``XResolution`` and
    ``YResolution`` tags, pixels per unit, for dx and dy, and ``unit``). A size that is missing
    is 1; one that is not a positive finite number makes the whole answer None (a damaged
    header is not a voxel size).
    """
    import math

    p = Path(path)
    try:
        with open(p, "rb") as f:
            if f.read(4) not in _TIFF_MAGIC:
                return None
    except OSError:
        return None
    import tifffile

    log = logging.getLogger("tifffile")
    quiet, log.disabled = log.disabled, True
    try:
        with tifffile.TiffFile(p) as tf:
            found = _ome_size(tf.ome_metadata) if tf.is_ome else None
            if found is None and tf.is_imagej:
                found = _imagej_size(tf.imagej_metadata or {}, tf.pages[0])
    except Exception:
        return None
    finally:
        log.disabled = quiet
    if found is None:
        return None
    size, unit, source = found
    if not all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in size):
        return None
    return size, unit, source


def _ome_size(xml: str | None):
    """(dz, dy, dx), unit, 'OME' from an OME-XML header, or None if it gives no size."""
    import xml.etree.ElementTree as ET

    if not xml:
        return None
    try:
        root = ET.fromstring(xml)
    except ET.ParseError:
        return None
    pixels = next((e for e in root.iter() if e.tag.rsplit("}", 1)[-1] == "Pixels"), None)
    if pixels is None:
        return None
    keys = ("PhysicalSizeZ", "PhysicalSizeY", "PhysicalSizeX")
    if not any(k in pixels.attrib for k in keys):
        return None
    try:
        size = tuple(float(pixels.attrib.get(k, 1.0)) for k in keys)
    except ValueError:
        return None
    return size, pixels.attrib.get("PhysicalSizeXUnit", "µm"), "OME"


def _imagej_size(meta: dict, page):
    """(dz, dy, dx), unit, 'ImageJ' from ImageJ's metadata and resolution tags, or None."""

    def per_unit(tag):
        t = page.tags.get(tag)
        if t is None:
            return None
        num, den = t.value if isinstance(t.value, tuple) else (t.value, 1)
        return float(den) / float(num) if num else float("nan")

    dx, dy = per_unit("XResolution"), per_unit("YResolution")
    dz = meta.get("spacing")
    if dz is None and dx in (None, 1.0) and dy in (None, 1.0):
        return None
    try:
        size = (float(dz if dz is not None else 1.0), float(dy or 1.0), float(dx or 1.0))
    except (TypeError, ValueError):
        return None
    unit = str(meta.get("unit", "pixel")).replace("\\u00B5", "µ").replace("micron", "µm")
    return size, unit, "ImageJ"


def read_pixels(path):
    """The pixels of an image file, and whether they are colour: a 2D array, an (M, N, C) array
    of colour samples, or a stack.

    TIFF files go through tifffile, every other format through Pillow; the format is told from
    the file's first bytes, not its name.

    Raises
    ------
    UserError
        No such file, a folder, an empty file, or a file that is not an image (one line).
    """
    import numpy as np

    p = Path(path)
    if not p.exists():
        raise UserError(f"no such image: {path}")
    if p.is_dir():
        raise UserError(f"{path} is a folder: 'morphomesh batch {path}' meshes its images")
    try:
        with open(p, "rb") as f:
            head = f.read(16)
    except OSError as exc:
        raise UserError(f"cannot read {path}: {exc.strerror or exc}") from None
    if not head:
        raise UserError(f"{path} is empty: not an image")
    if head[:4] in _TIFF_MAGIC:
        import tifffile

        log = logging.getLogger("tifffile")
        quiet, log.disabled = log.disabled, True  # one line from us, not tifffile's log
        try:
            with tifffile.TiffFile(p) as tf:
                series = tf.series[0]
                img = series.asarray()
                axes = series.axes
        except Exception:
            raise UserError(f"{path} is not an image (a damaged TIFF file)") from None
        finally:
            log.disabled = quiet
        # colour when the samples of a pixel are stored together; planar samples (SYX) are
        # read as planes (the channels of a microscope, or a stack)
        return img, img.ndim == 3 and axes.endswith("S") and img.shape[-1] in (2, 3, 4)
    try:
        from PIL import Image, UnidentifiedImageError
    except ImportError:  # pragma: no cover - Pillow comes with scikit-image
        raise UserError("reading PNG or JPEG images needs Pillow: pip install pillow") from None
    try:
        with Image.open(p) as im:
            if getattr(im, "n_frames", 1) > 1:
                raise UserError(
                    f"{path} holds {im.n_frames} frames: save one plane, or a TIFF stack for "
                    "'morphomesh batch'"
                )
            if im.mode == "P" or im.mode == "PA":
                im = im.convert("RGBA" if "transparency" in im.info or im.mode == "PA" else "RGB")
            elif im.mode in ("CMYK", "YCbCr", "LAB", "HSV"):
                im = im.convert("RGB")
            img = np.asarray(im)
    except UserError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError):
        raise UserError(f"{path} is not an image (PNG, TIFF, JPEG, BMP, ... expected)") from None
    except Exception:
        raise UserError(f"{path} is not an image (it cannot be decoded)") from None
    return img, img.ndim == 3


def _one_channel(img, path: str, *, labels: bool, threshold):
    """A 2D array from an (M, N, C) image: grey stored as colour gives its one channel; true
    colour needs a threshold (on its luminance)."""
    import numpy as np

    C = img.shape[2]
    colour = img[..., :3] if C >= 3 else img[..., :1]
    alpha = img[..., C - 1] if C in (2, 4) else None
    opaque = alpha is None or bool(np.all(alpha == alpha.flat[0]))
    grey = C == 2 or bool(np.all(colour == colour[..., :1]))
    if grey and opaque:
        return colour[..., 0]
    kind = {2: "grey with transparency", 3: "RGB", 4: "RGBA"}[C]
    if labels:
        raise UserError(
            f"{path} is a colour image ({kind}): a label image has one channel; save the labels "
            "as a grey uint8/uint16 PNG or TIFF"
        )
    if threshold is None:
        raise UserError(
            f"{path} is a colour image ({kind}): convert it to grey or pick one channel first, "
            "or give --threshold VALUE|otsu to threshold its luminance"
        )
    weights = np.array([0.2125, 0.7154, 0.0721])  # as skimage.color.rgb2gray, in the image's units
    return colour.astype(np.float64) @ weights if C >= 3 else colour[..., 0].astype(np.float64)


def read_image(
    path: str, threshold: str | None, labels: bool = False, *, keep_pixels=False, volume=False
):
    """A 2D mask from a PNG or TIFF file (binary, or grey thresholded), or with `labels` the
    label image itself. With `keep_pixels`, returns ``(array, grey)``: also the 2D image as
    read (for drawing). With `volume`, a 3D TIFF stack (P, R, C) is read as a volume (a 2D
    image stays 2D)."""
    img, colour = read_pixels(path)
    if colour:
        img = _one_channel(img, path, labels=labels, threshold=threshold)
    if volume and img.ndim == 3:
        out = volume_to_mask(img, threshold, path, labels=labels)
        return (out, img) if keep_pixels else out
    if img.ndim != 2:
        raise UserError(
            f"{path} has shape {img.shape}: a 2D image is needed (a 3D stack: mesh its planes "
            "with 'morphomesh batch')"
        )
    out = image_to_mask(img, threshold, path, labels=labels)
    return (out, img) if keep_pixels else out


def image_to_mask(img, threshold: str | None, label: str, *, labels: bool = False):
    """X from a 2D array (binary, or grey values thresholded), or with `labels` the label
    image; a UserError in the command line's words otherwise."""
    import numpy as np

    from .._validate import as_labels, as_mask, not_a_mask_reason, two_valued

    img = np.asarray(img)
    if img.ndim != 2:
        raise UserError(f"{label} has shape {img.shape}: a 2D image is needed")
    if labels:
        if threshold is not None:
            raise UserError("give --labels or --threshold, not both")
        try:
            return as_labels(img, name=label)
        except (ValueError, TypeError) as exc:
            raise UserError(str(exc)) from None
    if threshold is None and img.dtype != bool and img.size and not two_valued(img):
        if img.dtype.kind == "f" and not np.all(np.isfinite(img)):
            raise UserError(f"{label} holds NaN or infinite values")
        reason = not_a_mask_reason(img)
        if img.dtype.kind in "iu":
            raise UserError(
                f"{label} is {reason}, not a mask: for a label image (StarDist, Cellpose, ...) "
                "use --labels to mesh every label as its own region; for a grey image give "
                "--threshold VALUE (X = image > VALUE) or --threshold otsu"
            )
        raise UserError(
            f"{label} is {reason}, not a mask: give --threshold VALUE (X = image > VALUE) or "
            "--threshold otsu"
        )
    try:
        return as_mask(img, name=label, threshold=threshold)
    except (ValueError, TypeError) as exc:
        raise UserError(str(exc).replace("threshold must", "--threshold must")) from None


def volume_to_mask(img, threshold: str | None, label: str, *, labels: bool = False):
    """X (or, with `labels`, the labels) of a 3D stack, as `image_to_mask` does for a plane."""
    import numpy as np

    from .._validate import as_labels, as_mask, not_a_mask_reason, two_valued

    img = np.asarray(img)
    if labels:
        if threshold is not None:
            raise UserError("give --labels or --threshold, not both")
        try:
            return as_labels(img, name=label, ndim=3)
        except (ValueError, TypeError) as exc:
            raise UserError(str(exc)) from None
    if threshold is None and img.dtype != bool and img.size and not two_valued(img):
        if img.dtype.kind == "f" and not np.all(np.isfinite(img)):
            raise UserError(f"{label} holds NaN or infinite values")
        raise UserError(
            f"{label} is a stack of {not_a_mask_reason(img)}, not a mask: use --labels to mesh "
            "every label as its own region, or --threshold VALUE|otsu"
        )
    try:
        return as_mask(img, name=label, threshold=threshold, ndim=3)
    except (ValueError, TypeError) as exc:
        raise UserError(str(exc).replace("threshold must", "--threshold must")) from None
