"""``morphomesh homogenize``: mesh an image and print its effective conductivity or stiffness."""

from __future__ import annotations

import argparse
import sys

from ..errors import UserError
from ._parser import Help, Parser, common_options, mesh_params, progress_bar

__all__ = ["homogenize_parser", "run_homogenize"]


def homogenize_parser() -> argparse.ArgumentParser:
    ap = Parser(
        prog="morphomesh homogenize",
        formatter_class=Help,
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
    common_options(ap, periodic=False)
    return ap


def _numbers(text: str, option: str, n: int) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise UserError(f"{option} takes numbers separated by commas, got {text!r}") from None
    if len(vals) != n:
        raise UserError(f"{option} needs {n} values (one per phase or label), got {len(vals)}")
    return vals


def run_homogenize(argv) -> int:
    """Run ``morphomesh homogenize`` with the arguments `argv`: the exit status (0)."""
    import numpy as np

    from ..io._frame import check_pixel_size
    from ..io.images import read_image

    args = homogenize_parser().parse_args(argv)
    if (args.k is None) == (args.E is None):
        raise UserError("give --k (conductivity) or --E and --nu (stiffness)")
    if args.E is not None and args.nu is None:
        raise UserError("--E needs --nu")
    if args.labels and args.threshold is not None:
        raise UserError("give --labels or --threshold, not both")
    pixel_size = check_pixel_size(args.pixel_size, "--pixel-size")
    params = mesh_params(args)
    array = read_image(args.image, args.threshold, labels=args.labels)
    kw = _properties(args, np.unique(np.asarray(array).astype(np.int64)))
    from .._homogenize import homogenize
    from .._pipeline import mesh_image, mesh_labels

    progress = None if args.quiet else progress_bar(sys.stderr)
    periodic = args.boundary == "periodic"
    mesh = (mesh_labels if args.labels else mesh_image)(
        array, progress=progress, report=not args.no_report, periodic=periodic, **params
    )
    if mesh.report is not None and not mesh.report.ok:
        raise UserError("the mesh failed its fidelity report: " + mesh.report.summary())
    res = homogenize(
        mesh.mesh, boundary=args.boundary, element=args.element, pixel_size=pixel_size, **kw
    )
    _print_tensor(args, mesh.mesh, res, periodic)
    return 0


def _properties(args, values) -> dict:
    """`homogenize`'s conductivity or stiffness argument: one value per label, in label order."""
    n = len(values)
    if args.k is not None:
        ks = _numbers(args.k, "--k", n)
        return {"conductivity": {int(v): k for v, k in zip(values, ks, strict=True)}}
    es, nus = _numbers(args.E, "--E", n), _numbers(args.nu, "--nu", n)
    return {"stiffness": {int(v): (e, nu) for v, e, nu in zip(values, es, nus, strict=True)}}


def _print_tensor(args, mesh, res, periodic: bool) -> None:
    """The effective tensor, as JSON or as a few lines."""
    import json

    import numpy as np

    tensor = np.asarray(res.tensor)
    what = "conductivity" if args.k is not None else "stiffness (Voigt: 11, 22, 12)"
    if args.json:
        print(
            json.dumps(
                {
                    "quantity": "conductivity" if args.k is not None else "stiffness",
                    "boundary": args.boundary,
                    "periodic_mesh": periodic,
                    "side_pairs": 0 if not periodic else len(mesh.periodic_pairs),
                    "element": args.element,
                    "tensor": tensor.tolist(),
                    "volume_fractions": {str(k): v for k, v in res.volume_fractions.items()},
                    "triangles": mesh.n_triangles,
                }
            )
        )
    else:
        sides = (
            f"periodic fluctuations (periodic mesh, {len(mesh.periodic_pairs)} side vertex pairs)"
            if periodic
            else "kinematic (Dirichlet) sides"
        )
        print(f"effective {what}, {sides}, {args.element}, "
              f"{mesh.n_triangles} triangles, frame (row, column):")  # fmt: skip
        for row in tensor:
            print("  " + "  ".join(f"{v: .6g}" for v in row))
