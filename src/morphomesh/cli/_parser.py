"""What the commands share: the parser (one-line errors, defaults shown), the options common to
every command, and their checks (each a `UserError` naming the option)."""

from __future__ import annotations

import argparse
import math
import time

from ..errors import UserError

__all__ = [
    "OVERLAY_SUFFIXES",
    "PARAM_CHOICES",
    "PARAM_HELP",
    "PARAM_TYPES",
    "STARTED",
    "Help",
    "Parser",
    "check_writer_options",
    "common_options",
    "mesh_params",
    "option_name",
    "parse_phase_names",
    "progress_bar",
]

#: When the command started (its module was imported): ``-v`` prints the wall time since.
STARTED = time.perf_counter()


#: The `MeshParams` fields the command line sets, with their option and help text.
PARAM_HELP = {
    "spacing": "contour spacing λ, the longest contour segment (px)",
    "interior_spacing": "interior spacing θ, the repulsion distance of interior points (px)",
    "thin_radius": "radius of the opening that finds thin zones (px)",
    "thin_factor": "thin zones are this many times denser (>= 1)",
    "tolerance": "largest distance of a boundary segment to the pixel boundary (0.75 to 1.5 px)",
    "k_max": "largest geodesic / Euclidean length ratio of a contour segment (>= 1)",
    "min_angle": "smallest triangle angle asked of the triangulator (degrees, 0 for none)",
    "max_edge": "with --coarsen, the longest new edge in units of the interior spacing "
    "(default 2; inf for no cap: fewer, larger triangles)",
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


def option_name(field: str) -> str:
    return "--" + field.replace("_", "-")


class Parser(argparse.ArgumentParser):
    def error(self, message):
        """One line, like every other error of the command."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class Help(argparse.RawDescriptionHelpFormatter):
    """Shows every default; the mesh parameters' defaults are read from `MeshParams` only when
    the help is printed (so that parsing stays light)."""

    def __init__(self, prog):
        super().__init__(prog, max_help_position=32, width=100)

    def _get_help_string(self, action):
        text = action.help or ""
        if action.dest in PARAM_HELP:
            from .._pipeline import MeshParams

            default = getattr(MeshParams(), action.dest)
            if text.endswith(")"):
                return f"{text[:-1]}; default {default})"
            return f"{text} (default {default})"
        if action.dest == "sample":
            from ..samples import SAMPLES

            return f"{text}: {', '.join(sorted(SAMPLES))}"
        if action.dest in ("output", "format"):
            from ..io import FORMATS

            return f"{text} ({', '.join(FORMATS)})"
        if action.dest == "abaqus_element":  # the types write_mesh knows
            return text
        default = action.default
        if default not in (None, False, argparse.SUPPRESS) and "default" not in text:
            text += " (default %(default)s)"
        return text


def progress_bar(stream):
    width = 30

    def show(stage: str, fraction: float) -> None:
        filled = int(round(width * fraction))
        label = "done" if stage == "done" else stage
        stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {label:<20}")
        if stage == "done":
            stream.write("\n")
        stream.flush()

    return show


def version_text() -> str:
    from .._version import __version__

    return f"morphomesh {__version__}"


class Version(argparse.Action):
    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kw):
        super().__init__(option_strings, dest, nargs=0, help="print the version and exit", **kw)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit()


def common_options(ap: argparse.ArgumentParser, periodic: bool = True) -> None:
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
        "--voxel-size",
        default=None,
        metavar="DZ,DY,DX",
        help="for a 3D stack (meshed as a volume): the voxel size along planes, rows and "
        "columns in your unit, e.g. 2,0.5,0.5; the volume is meshed in physical space "
        "(default: what the TIFF's OME or ImageJ metadata says, else 1,1,1)",
    )
    out.add_argument(
        "--phase-names",
        default=None,
        metavar="NAMES",
        help="names in the file: 'A,B' for phases 0 and 1 of a binary image (default "
        "complement,object), or VALUE=NAME,... for labels, each once (default label_VALUE); "
        "checked before meshing, for .inp as Abaqus names",
    )
    out.add_argument("--gmsh-version", default="2.2", choices=["2.2", "4.1"], help="for .msh")
    out.add_argument(
        "--abaqus-element",
        default=None,
        metavar="TYPE",
        help="element type of .inp files: triangles CPS3 plane stress (default), CPE3 plane "
        "strain, CAX3 axisymmetric, S3/STRI3 shells; tetrahedra (a 3D stack) C3D4 (default), "
        "DC3D4",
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
        par.add_argument(option_name(name), **kw)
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
    par.add_argument(
        "--no-exact-areas",
        dest="exact_areas",
        action="store_false",
        help="keep every boundary vertex on a pixel corner or edge midpoint (by default the "
        "interface vertices move by at most 1/4 px so that each label's mesh area equals its "
        "pixel count)",
    )
    other = ap.add_argument_group("other")
    other.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    other.add_argument("-v", "--verbose", action="store_true", help="print the time of every step")
    other.add_argument("--version", action=Version)


def mesh_params(args) -> dict:
    """The mesh parameters given, checked now (a UserError naming the option)."""
    params = {n: getattr(args, n) for n in PARAM_HELP if getattr(args, n, None) is not None}
    if getattr(args, "periodic", False):
        params["periodic"] = True
    if getattr(args, "coarsen", False):
        params["coarsen"] = True
    if getattr(args, "exact_areas", True) is False:
        params["exact_areas"] = False
    from .._pipeline import MeshParams

    try:
        MeshParams(**params)
    except (ValueError, TypeError) as exc:
        msg = str(exc)
        for name in sorted(PARAM_HELP, key=len, reverse=True):
            if msg.startswith(name + " "):
                msg = option_name(name) + msg[len(name) :]
                break
        raise UserError(msg) from None
    return params


def check_writer_options(args) -> None:
    from ..io._abaqus import TETRAHEDRA, TRIANGLES

    known = TRIANGLES + TETRAHEDRA
    if args.abaqus_element is not None and args.abaqus_element not in known:
        raise UserError(
            f"--abaqus-element must be one of {', '.join(known)}, got {args.abaqus_element!r}"
        )


def parse_voxel_size(text: str | None) -> tuple[float, float, float] | None:
    """``--voxel-size``: DZ,DY,DX (or one number for cubic voxels) as three positive finite
    floats, None when not given."""
    if text is None:
        return None
    parts = [t.strip() for t in str(text).split(",")]
    try:
        values = [float(t) for t in parts]
    except ValueError:
        raise UserError(f"--voxel-size must be DZ,DY,DX (numbers), got {text!r}") from None
    if len(values) == 1:
        values *= 3
    if len(values) != 3:
        raise UserError(f"--voxel-size must be three numbers DZ,DY,DX, got {len(values)}: {text!r}")
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise UserError(f"--voxel-size must be positive and finite, got {text!r}")
    return tuple(values)


def parse_phase_names(args, suffix: str | None = None) -> dict | None:
    """``--phase-names a,b`` (binary: Xᶜ, X) or ``VALUE=NAME,...`` (labels), checked now: each
    label once, the names distinct words, and names the format of `suffix` (the mesh file's)
    can hold (Abaqus: identifiers)."""
    if args.phase_names is None:
        return None
    items = [n.strip() for n in args.phase_names.split(",")]
    if all("=" in n for n in items):
        out = {}
        for n in items:
            k, v = n.split("=", 1)
            try:
                value = int(k)
            except ValueError:
                raise UserError(f"--phase-names: {k!r} is not a label value") from None
            if value in out:
                raise UserError(
                    f"--phase-names: label {value} is named twice ({out[value]!r} and "
                    f"{v.strip()!r}); give each label one name"
                )
            out[value] = v.strip()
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
    if suffix is not None and suffix.lower() == ".inp":
        from ..io._abaqus import check_abaqus_phase_names

        try:
            check_abaqus_phase_names(out)
        except ValueError as exc:
            raise UserError(f"--phase-names for {suffix}: {exc}") from None
    return out
