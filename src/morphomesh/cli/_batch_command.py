"""``morphomesh batch``: mesh many images, or the planes of a stack, in parallel (dask)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import UserError
from ..io._frame import check_pixel_size
from ._parser import (
    Help,
    Parser,
    check_writer_options,
    common_options,
    mesh_params,
    parse_phase_names,
    parse_voxel_size,
)

__all__ = ["batch_parser", "run_batch"]


def batch_parser() -> argparse.ArgumentParser:
    from ..io import FORMATS

    ap = Parser(
        prog="morphomesh batch",
        formatter_class=Help,
        description="Mesh many images in parallel with dask: files, folders, globs, or every "
        "plane of a 3D TIFF stack. One mesh and one JSON report per image, and summary.csv.",
    )
    ap.add_argument("inputs", nargs="+", help="images, folders or glob patterns")
    ap.add_argument("-o", "--outdir", required=True, help="output folder (created if missing)")
    ap.add_argument("--format", default=".msh", choices=sorted(FORMATS), help="mesh format")
    ap.add_argument("--scheduler", help="address of a dask.distributed scheduler")
    ap.add_argument("--workers", type=int, help="local processes (default: the cores)")
    ap.add_argument(
        "--volumes",
        action="store_true",
        help="mesh each 3D TIFF stack as one volume (tetrahedra; --voxel-size DZ,DY,DX) "
        "instead of plane by plane",
    )
    common_options(ap)
    return ap


def run_batch(argv) -> int:
    """Run ``morphomesh batch`` with the arguments `argv`: the exit status (0, or 1 if an image
    failed)."""
    args = batch_parser().parse_args(argv)
    phase_names = parse_phase_names(args, args.format)
    params = mesh_params(args)
    check_pixel_size(args.pixel_size, "--pixel-size")
    check_writer_options(args)
    from ..io._abaqus import TETRAHEDRA, TRIANGLES

    voxel_size = parse_voxel_size(args.voxel_size)
    if args.volumes:
        if args.abaqus_element is not None and args.abaqus_element not in TETRAHEDRA:
            raise UserError(
                f"--abaqus-element must be one of {', '.join(TETRAHEDRA)} with --volumes, got "
                f"{args.abaqus_element!r}"
            )
        if args.format == ".mesh":
            raise UserError("--volumes: volumes are not written as Medit .mesh files")
        if getattr(args, "periodic", False):
            raise UserError("--periodic is for 2D images, not with --volumes")
    else:
        if args.abaqus_element is not None and args.abaqus_element not in TRIANGLES:
            raise UserError(
                f"--abaqus-element must be one of {', '.join(TRIANGLES)} (batch meshes 2D "
                f"images and the planes of stacks), got {args.abaqus_element!r}"
            )
        if voxel_size is not None:
            raise UserError("--voxel-size is for stacks meshed as volumes: add --volumes")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers must be >= 1, got {args.workers}")
    if args.labels and args.threshold is not None:
        raise UserError("give --labels or --threshold, not both")
    from ..batch import batch_mesh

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
        abaqus_element=args.abaqus_element or "CPS3",
        report=not args.no_report,
        progress=show,
        volumes=args.volumes,
        voxel_size=voxel_size if args.volumes else None,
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
