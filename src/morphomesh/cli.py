"""The ``morphomesh`` command: mesh a segmented image (or a packaged sample) and export it.

    morphomesh IMAGE [-o OUT.msh] [--pixel-size S] [--threshold VALUE|otsu | --labels]
               [--report report.json] [--overlay overlay.png|.svg] [mesh parameters]
    morphomesh --sample article -o OUT.vtu
    morphomesh batch IMAGES... -o OUTDIR        (see ``morphomesh batch --help``)
    morphomesh homogenize IMAGE --k 1,10        (see ``morphomesh homogenize --help``)

Every argument and every destination is checked before the meshing starts, and nothing is
written unless everything can be: the files appear together at the end (see
`morphomesh.io.atomic_group`).

Exit status: 0 on success, 1 if the files were written but a fidelity check failed, 2 on bad
input (with a one-line message, never a traceback).

Only what a command uses is imported: dask for ``batch`` alone, numba for large images only,
matplotlib and napari never (the overlay is drawn with numpy and Pillow), meshio for formats
other than .msh, and neither scipy.spatial, scipy.sparse.csgraph, scipy.linalg nor
skimage.morphology (`morphomesh._light`). ``-v`` prints the time of every step.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import time
from pathlib import Path

_T0 = time.perf_counter()

#: The `MeshParams` fields the command line sets, with their option and help text.
PARAM_HELP = {
    "spacing": "contour spacing λ, the longest contour segment (px)",
    "interior_spacing": "interior spacing θ, the repulsion distance of interior points (px)",
    "thin_radius": "radius of the opening that finds thin zones (px)",
    "thin_factor": "thin zones are this many times denser (>= 1)",
    "tolerance": "largest distance of a boundary segment to the pixel boundary (0.75 to 1.5 px)",
    "k_max": "largest geodesic / Euclidean length ratio of a contour segment (>= 1)",
    "min_angle": "smallest triangle angle asked of the triangulator (degrees, 0 for none)",
    "max_depth": "skeleton end points deeper than this are not remarkable (px)",
    "avoid_factor": "interior points keep this times their spacing from the boundary",
    "connectivity": "2: X 8-connected and its complement 4-connected; 1: the opposite",
    "smoothing": "rounds of guarded smoothing of the free vertices (0 for none)",
    "seed": "seed of the point process",
    "triangulator": "triangle (free for non-commercial use only) or cdt (MPL-2.0, slower; "
    "its extra Steiner points are taken back)",
}
PARAM_TYPES = {"connectivity": int, "smoothing": int, "seed": int, "triangulator": str}
PARAM_CHOICES = {"connectivity": [1, 2], "triangulator": ["triangle", "cdt"]}
OVERLAY_SUFFIXES = (".png", ".svg")


class UserError(Exception):
    """Bad input from the command line: reported in one line, exit status 2."""


def _opt(field: str) -> str:
    return "--" + field.replace("_", "-")


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        """One line, like every other error of the command."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Help(argparse.RawDescriptionHelpFormatter):
    """Shows every default; the mesh parameters' defaults are read from `MeshParams` only when
    the help is printed (so that parsing stays light)."""

    def __init__(self, prog):
        super().__init__(prog, max_help_position=32, width=100)

    def _get_help_string(self, action):
        text = action.help or ""
        if action.dest in PARAM_HELP:
            from ._pipeline import MeshParams

            default = getattr(MeshParams(), action.dest)
            if text.endswith(")"):
                return f"{text[:-1]}; default {default})"
            return f"{text} (default {default})"
        if action.dest == "sample":
            from .samples import SAMPLES

            return f"{text}: {', '.join(sorted(SAMPLES))}"
        if action.dest in ("output", "format"):
            from .io import FORMATS

            return f"{text} ({', '.join(FORMATS)})"
        if action.dest == "abaqus_element":  # the types write_mesh knows
            from .io import _ABAQUS_TRIANGLES

            return f"{text}; one of {', '.join(_ABAQUS_TRIANGLES)} (default %(default)s)"
        default = action.default
        if default not in (None, False, argparse.SUPPRESS) and "default" not in text:
            text += " (default %(default)s)"
        return text


def _progress_bar(stream):
    width = 30

    def show(stage: str, fraction: float) -> None:
        filled = int(round(width * fraction))
        label = "done" if stage == "done" else stage
        stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {label:<20}")
        if stage == "done":
            stream.write("\n")
        stream.flush()

    return show


# --- reading images ------------------------------------------------------------------------

_TIFF_MAGIC = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")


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


def read_image(path: str, threshold: str | None, labels: bool = False, *, keep_pixels=False):
    """A 2D mask from a PNG or TIFF file (binary, or grey thresholded), or with `labels` the
    label image itself. With `keep_pixels`, returns ``(array, grey)``: also the 2D image as
    read (for drawing)."""
    img, colour = read_pixels(path)
    if colour:
        img = _one_channel(img, path, labels=labels, threshold=threshold)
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

    from ._validate import as_labels, as_mask, not_a_mask_reason, two_valued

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


# --- the parsers ----------------------------------------------------------------------------


def _version() -> str:
    from . import __version__

    return f"morphomesh {__version__}"


class _Version(argparse.Action):
    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kw):
        super().__init__(option_strings, dest, nargs=0, help="print the version and exit", **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(_version())
        parser.exit()


def _common_options(ap: argparse.ArgumentParser, periodic: bool = True) -> None:
    """Options shared by the single-image command and `morphomesh batch` (and, but for
    ``--periodic``, `morphomesh homogenize`)."""
    inp = ap.add_argument_group("input")
    inp.add_argument(
        "--threshold",
        metavar="VALUE|otsu",
        help="for a grey (or colour) image: X = image > VALUE, or Otsu's threshold",
    )
    inp.add_argument(
        "--labels",
        action="store_true",
        help="the image is a label image (StarDist, Cellpose...; uint8/uint16/int32 PNG or "
        "TIFF): mesh every label as its own region",
    )
    out = ap.add_argument_group("files written")
    out.add_argument(
        "--pixel-size", type=float, default=1.0, metavar="S", help="pixel size in your unit"
    )
    out.add_argument(
        "--phase-names",
        default=None,
        metavar="NAMES",
        help="names in the file: 'A,B' for phases 0 and 1 of a binary image (default "
        "complement,object), or VALUE=NAME,... for labels (default label_VALUE)",
    )
    out.add_argument("--gmsh-version", default="2.2", choices=["2.2", "4.1"], help="for .msh")
    out.add_argument(
        "--abaqus-element",
        default="CPS3",
        metavar="TYPE",
        help="triangle element type of .inp files: CPS3 plane stress, CPE3 plane strain, CAX3 "
        "axisymmetric, S3/STRI3 shells",
    )
    out.add_argument(
        "--no-report",
        action="store_true",
        help="skip the fidelity report (faster on large images; no check, exit status 0)",
    )
    par = ap.add_argument_group("mesh parameters (pixels; see the parameters page of the docs)")
    for name, text in PARAM_HELP.items():
        kw = {"type": PARAM_TYPES.get(name, float), "help": text, "metavar": "N"}
        if name in PARAM_CHOICES:
            kw.update(choices=PARAM_CHOICES[name], metavar=None)
        par.add_argument(_opt(name), **kw)
    if periodic:
        par.add_argument(
            "--periodic",
            action="store_true",
            help="the image is one tile of a periodic medium (a representative volume element): "
            "objects cut by a side continue on the opposite side, and the mesh's opposite sides "
            "match vertex for vertex",
        )
    par.add_argument(
        "--coarsen",
        action="store_true",
        help="remove the vertices the quality bound does not need after refinement (8-14 %% "
        "fewer triangles with Triangle, 1-6 %% with CDT; the boundary the same set of points; "
        "slower)",
    )
    other = ap.add_argument_group("other")
    other.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    other.add_argument("-v", "--verbose", action="store_true", help="print the time of every step")
    other.add_argument("--version", action=_Version)


def _mesh_params(args) -> dict:
    """The mesh parameters given, checked now (a UserError naming the option)."""
    params = {n: getattr(args, n) for n in PARAM_HELP if getattr(args, n, None) is not None}
    if getattr(args, "periodic", False):
        params["periodic"] = True
    if getattr(args, "coarsen", False):
        params["coarsen"] = True
    from ._pipeline import MeshParams

    try:
        MeshParams(**params)
    except (ValueError, TypeError) as exc:
        msg = str(exc)
        for name in sorted(PARAM_HELP, key=len, reverse=True):
            if msg.startswith(name + " "):
                msg = _opt(name) + msg[len(name) :]
                break
        raise UserError(msg) from None
    return params


def _check_writer_options(args) -> None:
    from .io import _ABAQUS_TRIANGLES

    if args.abaqus_element not in _ABAQUS_TRIANGLES:
        raise UserError(
            f"--abaqus-element must be one of {', '.join(_ABAQUS_TRIANGLES)}, got "
            f"{args.abaqus_element!r}"
        )


def _check_pixel_size(value) -> float:
    if not (math.isfinite(value) and value > 0):
        raise UserError(f"--pixel-size must be a finite number > 0, got {value}")
    return value


def _phase_names(args) -> dict | None:
    """``--phase-names a,b`` (binary: Xᶜ, X) or ``VALUE=NAME,...`` (labels)."""
    if args.phase_names is None:
        return None
    items = [n.strip() for n in args.phase_names.split(",")]
    if all("=" in n for n in items):
        out = {}
        for n in items:
            k, v = n.split("=", 1)
            try:
                out[int(k)] = v.strip()
            except ValueError:
                raise UserError(f"--phase-names: {k!r} is not a label value") from None
    elif len(items) != 2:
        raise UserError(
            f"--phase-names takes two names (binary) or VALUE=NAME pairs, got {args.phase_names!r}"
        )
    else:
        out = {0: items[0], 1: items[1]}
    for v in out.values():
        if not v or any(c.isspace() for c in v):
            raise UserError(f"--phase-names: {v!r} must be a non-empty word with no spaces")
    if len(set(out.values())) != len(out):
        raise UserError(f"--phase-names: the names must differ, got {args.phase_names!r}")
    return out


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="morphomesh",
        formatter_class=_Help,
        description="Mesh a segmented 2D image by morphological constrained Delaunay "
        "triangulation,\nexport it for a finite-element solver and report its fidelity.\n\n"
        "  morphomesh IMAGE [-o OUT] [options]   one image (default OUT: IMAGE with .msh)\n"
        "  morphomesh batch IMAGES... -o OUTDIR  many images, or the planes of a stack, in\n"
        "                                        parallel (see 'morphomesh batch --help')\n"
        "  morphomesh homogenize IMAGE --k 1,10  the effective conductivity (or stiffness)\n"
        "                                        of the meshed image (see --help)",
        epilog="Exit status: 0 success, 1 files written but a fidelity check failed, 2 bad\n"
        "input (one line on stderr). Every argument and destination is checked before\n"
        "meshing; nothing is written unless everything can be.",
    )
    ap.add_argument(
        "image",
        nargs="?",
        help="PNG or TIFF segmentation: binary (two values), grey with --threshold, or labels "
        "with --labels",
    )
    ap.add_argument(
        "-o",
        "--output",
        help="mesh file to write; default IMAGE's folder and stem with .msh (with --sample: none)",
    )
    ap.add_argument(
        "--sample",
        help="mesh a sample that ships with the package instead of IMAGE (default article)",
    )
    ap.add_argument("--report", metavar="FILE", help="write the fidelity report as JSON")
    ap.add_argument(
        "--overlay",
        metavar="FILE",
        help="draw the mesh over the image, phases and wrong-phase pixels marked "
        "(.png, or .svg to zoom)",
    )
    ap.add_argument(
        "--overlay-scale",
        type=float,
        metavar="K",
        help="overlay pixels per image pixel (default: a whole number giving at least 1200 px, "
        "at most 16; 1 from 1200 px, less above 4096 px)",
    )
    ap.add_argument(
        "--json", action="store_true", help="print the report as JSON (other lines on stderr)"
    )
    _common_options(ap)
    return ap


def _batch_parser() -> argparse.ArgumentParser:
    from .io import FORMATS

    ap = _Parser(
        prog="morphomesh batch",
        formatter_class=_Help,
        description="Mesh many images in parallel with dask: files, folders, globs, or every "
        "plane of a 3D TIFF stack. One mesh and one JSON report per image, and summary.csv.",
    )
    ap.add_argument("inputs", nargs="+", help="images, folders or glob patterns")
    ap.add_argument("-o", "--outdir", required=True, help="output folder (created if missing)")
    ap.add_argument("--format", default=".msh", choices=sorted(FORMATS), help="mesh format")
    ap.add_argument("--scheduler", help="address of a dask.distributed scheduler")
    ap.add_argument("--workers", type=int, help="local processes (default: the cores)")
    _common_options(ap)
    return ap


# --- running -------------------------------------------------------------------------------


def _run_batch(argv) -> int:
    args = _batch_parser().parse_args(argv)
    phase_names = _phase_names(args)
    params = _mesh_params(args)
    _check_pixel_size(args.pixel_size)
    _check_writer_options(args)
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers must be >= 1, got {args.workers}")
    if args.labels and args.threshold is not None:
        raise UserError("give --labels or --threshold, not both")
    from .batch import batch_mesh

    def show(done, total):
        if not args.quiet:
            sys.stderr.write(f"\r{done}/{total} images")
            if done == total:
                sys.stderr.write("\n")
            sys.stderr.flush()

    rows = batch_mesh(
        args.inputs,
        args.outdir,
        suffix=args.format,
        scheduler=args.scheduler,
        workers=args.workers,
        threshold=args.threshold,
        labels=args.labels,
        pixel_size=args.pixel_size,
        phase_names=phase_names,
        gmsh_version=args.gmsh_version,
        abaqus_element=args.abaqus_element,
        report=not args.no_report,
        progress=show,
        **params,
    )
    bad = [r for r in rows if not r["ok"]]
    print(
        f"{len(rows) - len(bad)} of {len(rows)} images meshed; summary in "
        f"{Path(args.outdir) / 'summary.csv'}"
    )
    for r in bad:
        print(f"  {r['name']}: {r['error']}")
    return 0 if not bad else 1


def _homogenize_parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="morphomesh homogenize",
        formatter_class=_Help,
        description="Mesh an image and print its effective conductivity (2x2) or plane-strain "
        "stiffness (3x3, Voigt) from unit macroscopic loads. By default the image is taken as "
        "one tile of a periodic medium: it is meshed periodically and the fluctuations are "
        "periodic (the effective tensor of the periodic medium); with --dirichlet the image "
        "is meshed as a window and the fluctuations vanish on its sides (kinematic "
        "conditions: the apparent tensor, an upper bound of the periodic one). Values are per "
        "phase or label, in increasing label order.",
    )
    ap.add_argument("image", help="PNG or TIFF segmentation")
    ap.add_argument("--k", metavar="K0,K1,...", help="conductivity of each phase or label")
    ap.add_argument("--E", metavar="E0,E1,...", help="Young's modulus of each phase or label")
    ap.add_argument("--nu", metavar="NU0,NU1,...", help="Poisson's ratio of each (with --E)")
    ap.add_argument("--element", default="P1", choices=["P1", "P2"], help="finite element")
    ap.add_argument(
        "--boundary",
        default="periodic",
        choices=["periodic", "dirichlet"],
        help="periodic: periodic mesh and periodic fluctuations; dirichlet: the image meshed "
        "as a window, zero fluctuation on its sides (kinematic conditions)",
    )
    ap.add_argument(
        "--dirichlet",
        dest="boundary",
        action="store_const",
        const="dirichlet",
        help="the same as --boundary dirichlet",
    )
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    _common_options(ap, periodic=False)
    return ap


def _numbers(text: str, option: str, n: int) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise UserError(f"{option} takes numbers separated by commas, got {text!r}") from None
    if len(vals) != n:
        raise UserError(f"{option} needs {n} values (one per phase or label), got {len(vals)}")
    return vals


def _run_homogenize(argv) -> int:
    import json

    import numpy as np

    args = _homogenize_parser().parse_args(argv)
    if (args.k is None) == (args.E is None):
        raise UserError("give --k (conductivity) or --E and --nu (stiffness)")
    if args.E is not None and args.nu is None:
        raise UserError("--E needs --nu")
    if args.labels and args.threshold is not None:
        raise UserError("give --labels or --threshold, not both")
    pixel_size = _check_pixel_size(args.pixel_size)
    params = _mesh_params(args)
    array = read_image(args.image, args.threshold, labels=args.labels)
    values = np.unique(np.asarray(array).astype(np.int64))
    n = len(values)
    if args.k is not None:
        ks = _numbers(args.k, "--k", n)
        kw = {"conductivity": {int(v): k for v, k in zip(values, ks, strict=True)}}
    else:
        es, nus = _numbers(args.E, "--E", n), _numbers(args.nu, "--nu", n)
        kw = {"stiffness": {int(v): (e, nu) for v, e, nu in zip(values, es, nus, strict=True)}}
    from ._homogenize import homogenize
    from ._pipeline import mesh_image, mesh_labels

    progress = None if args.quiet else _progress_bar(sys.stderr)
    periodic = args.boundary == "periodic"
    mesh = (mesh_labels if args.labels else mesh_image)(
        array, progress=progress, report=not args.no_report, periodic=periodic, **params
    )
    if mesh.report is not None and not mesh.report.ok:
        raise UserError("the mesh failed its fidelity report: " + mesh.report.summary())
    res = homogenize(
        mesh.mesh, boundary=args.boundary, element=args.element, pixel_size=pixel_size, **kw
    )
    tensor = np.asarray(res.tensor)
    what = "conductivity" if args.k is not None else "stiffness (Voigt: 11, 22, 12)"
    if args.json:
        print(
            json.dumps(
                {
                    "quantity": "conductivity" if args.k is not None else "stiffness",
                    "boundary": args.boundary,
                    "periodic_mesh": periodic,
                    "side_pairs": 0 if not periodic else len(mesh.mesh.periodic_pairs),
                    "element": args.element,
                    "tensor": tensor.tolist(),
                    "volume_fractions": {str(k): v for k, v in res.volume_fractions.items()},
                    "triangles": mesh.mesh.n_triangles,
                }
            )
        )
    else:
        sides = (
            f"periodic fluctuations (periodic mesh, {len(mesh.mesh.periodic_pairs)} side "
            "vertex pairs)"
            if periodic
            else "kinematic (Dirichlet) sides"
        )
        print(f"effective {what}, {sides}, {args.element}, "
              f"{mesh.mesh.n_triangles} triangles, frame (row, column):")  # fmt: skip
        for row in tensor:
            print("  " + "  ".join(f"{v: .6g}" for v in row))
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "homogenize":
        try:
            return _run_homogenize(argv[1:])
        except (UserError, ValueError, TypeError, OSError) as exc:
            print(f"morphomesh homogenize: error: {_one_line(exc)}", file=sys.stderr)
            return 2
    if argv and argv[0] == "batch":
        try:
            return _run_batch(argv[1:])
        except (UserError, ValueError, TypeError, OSError) as exc:
            print(f"morphomesh batch: error: {_one_line(exc)}", file=sys.stderr)
            return 2
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except (UserError, ValueError, TypeError, OSError) as exc:
        print(f"morphomesh: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except MemoryError:
        print("morphomesh: error: out of memory", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # nothing half-written is left (see atomic_output)
        print("morphomesh: interrupted (no partial file is left)", file=sys.stderr)
        return 130


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _destinations(args, image_path: Path | None, default: bool) -> list[tuple[Path, str]]:
    """Every file the command will write, with the option that asks for it; checked now."""
    from .io import FORMATS, check_destination, mesh_files

    out: list[tuple[Path, str]] = []
    if args.output is not None:
        if args.output.endswith(os.sep) or Path(args.output).is_dir():
            raise UserError(f"-o {args.output} is a folder: give a file name such as mesh.msh")
        suffix = Path(args.output).suffix.lower()
        if suffix not in FORMATS:
            raise UserError(
                f"unknown mesh format '{Path(args.output).suffix}' for {args.output}; "
                f"use one of {', '.join(FORMATS)}"
            )
        if suffix == ".xdmf" and not _importable("h5py"):
            raise UserError("writing .xdmf needs h5py: pip install h5py")
        files = mesh_files(args.output)
        out += [(files[0], "-o")] + [(f, f"-o (the {f.suffix} beside it)") for f in files[1:]]
    if args.report is not None:
        out.append((Path(args.report), "--report"))
    if args.overlay is not None:
        if Path(args.overlay).suffix.lower() not in OVERLAY_SUFFIXES:
            raise UserError(
                f"--overlay {args.overlay}: the name must end in {', '.join(OVERLAY_SUFFIXES)}"
            )
        out.append((Path(args.overlay), "--overlay"))
    seen: dict[str, str] = {}
    if image_path is not None:
        seen[os.path.realpath(image_path)] = "the input image"
    for path, opt in out:
        real = os.path.realpath(path)
        if real in seen:
            raise UserError(f"{opt} {path} is the same file as {seen[real]}")
        seen[real] = f"{opt} {path}"
        try:
            check_destination(path)
        except OSError as exc:
            hint = ""
            if default and opt.startswith("-o"):
                hint = " (no -o given: the mesh goes beside the image; give -o)"
            raise UserError(f"{opt}: {exc}{hint}") from None
    return out


def _importable(name: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(name) is not None


def _run(args) -> int:
    steps: dict[str, float] = {}
    say = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    # 1. every argument
    if args.image and args.sample:
        raise UserError("give an IMAGE or --sample, not both")
    if not args.image and args.threshold is not None:
        raise UserError("--threshold is for an IMAGE; the samples are masks or label images")
    if args.no_report and (args.report or args.json):
        raise UserError("--no-report leaves nothing for --report or --json")
    if args.labels and args.threshold is not None:
        raise UserError("give --labels or --threshold, not both")
    if args.overlay_scale is not None and not (
        math.isfinite(args.overlay_scale) and args.overlay_scale > 0
    ):
        raise UserError(f"--overlay-scale must be a finite number > 0, got {args.overlay_scale}")
    pixel_size = _check_pixel_size(args.pixel_size)
    _check_writer_options(args)
    phase_names = _phase_names(args)
    t = time.perf_counter()
    from ._pipeline import STAGES, mesh_image, mesh_labels

    params = _mesh_params(args)
    steps["imports"] = time.perf_counter() - t
    image_path = Path(args.image) if args.image else None
    if image_path is not None and args.output is None:
        args.output = str(image_path.with_suffix(".msh"))
        default_output = True
    else:
        default_output = False
    # 2. every destination, before the work
    t = time.perf_counter()
    destinations = _destinations(args, image_path, default_output)
    steps["checks"] = time.perf_counter() - t
    # 3. the image
    t = time.perf_counter()
    if image_path is not None:
        array, grey = read_image(args.image, args.threshold, labels=args.labels, keep_pixels=True)
        label = args.image
        as_label_image = args.labels
    else:
        from .samples import LABEL_SAMPLES, SAMPLES, load_sample

        name = args.sample or "article"
        if name not in SAMPLES:
            raise UserError(f"unknown sample {name!r}; choose one of {', '.join(sorted(SAMPLES))}")
        array = grey = load_sample(name)
        label = f"sample '{name}'"
        as_label_image = args.labels or name in LABEL_SAMPLES
    steps["read"] = time.perf_counter() - t
    # 4. the mesh
    progress = None if args.quiet else _progress_bar(sys.stderr)
    mesh = mesh_labels if as_label_image else mesh_image
    result = mesh(array, progress=progress, report=not args.no_report, **params)
    rep = result.report
    steps.update((k, v) for k, v in result.timings.items() if k != "total")
    # 5. every file, all at once
    from .io import atomic_group, atomic_write_text, write_mesh

    t = time.perf_counter()
    with atomic_group() as written:
        if args.output:
            write_mesh(
                args.output,
                result.mesh,
                pixel_size=pixel_size,
                phase_names=phase_names,
                gmsh_version=args.gmsh_version,
                abaqus_element=args.abaqus_element,
            )
            steps["write mesh"] = time.perf_counter() - t
        if args.report:
            atomic_write_text(args.report, rep.to_json(indent=2))
        if args.overlay:
            t1 = time.perf_counter()
            from ._overlay import write_overlay

            write_overlay(
                args.overlay,
                grey,
                result.mesh,
                labels=array if as_label_image else array.astype("int64"),
                names=phase_names,
                scale=args.overlay_scale,
                wrong=rep.pixels_in_other_label if rep is not None else None,
            )
            steps["overlay"] = time.perf_counter() - t1
    steps["write"] = time.perf_counter() - t - steps.get("overlay", 0.0)
    steps.pop("write mesh", None)
    # 6. what was done
    if args.json:
        print(rep.to_json(indent=2))
    else:
        H, W = array.shape
        print(f"{label}: {H} x {W} px")
        if rep is not None:
            print(rep.summary())
        else:
            m = result.mesh
            print(f"{m.n_triangles} triangles, {m.n_points} points; report skipped (--no-report)")
            if m.periodic_pairs is not None:
                print(f"periodic: {len(m.periodic_pairs)} side vertex pairs (not checked)")
        times = ", ".join(f"{k} {result.timings[k]:.2f}s" for k in STAGES if k in result.timings)
        print(f"time: {result.timings['total']:.2f} s ({times})")
    what = {str(p): opt for p, opt in destinations}
    for p in written:
        opt = what.get(str(p), "")
        note = {
            "--report": " (fidelity report)",
            "--overlay": " (overlay)",
        }.get(opt, "")
        if opt.startswith("-o ("):
            note = f" (the HDF5 data of {args.output}: keep the two files together)"
        elif opt == "-o" and default_output:
            note = " (no -o given: beside the image)"
        say(f"wrote {p}{note}")
    if not args.output:
        say("no -o given: the mesh was not written")
    if args.verbose:
        steps["total wall"] = time.perf_counter() - _T0
        print(
            "steps: " + ", ".join(f"{k} {v:.3f} s" for k, v in steps.items()),
            file=sys.stderr,
        )
    return 0 if rep is None or rep.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
