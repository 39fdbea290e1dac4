"""``morphomesh IMAGE``: mesh one image (or a packaged sample), write the mesh, its report and
its overlay, all at once."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

from ..errors import UserError
from ._parser import (
    OVERLAY_SUFFIXES,
    STARTED,
    Help,
    Parser,
    check_writer_options,
    common_options,
    mesh_params,
    parse_phase_names,
    parse_voxel_size,
    progress_bar,
)

__all__ = ["mesh_parser", "run_mesh"]


def mesh_parser() -> argparse.ArgumentParser:
    ap = Parser(
        prog="morphomesh",
        formatter_class=Help,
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
    ap.add_argument(
        "--planes",
        action="store_true",
        help="mesh a 3D stack's planes one by one as 2D images into the folder -o OUTDIR (one "
        "mesh and report each, and summary.csv: 'morphomesh batch'); without it a stack is "
        "meshed as one volume",
    )
    common_options(ap)
    return ap


def _destinations(args, image_path: Path | None, default: bool) -> list[tuple[Path, str]]:
    """Every file the command will write, with the option that asks for it; checked now."""
    from ..io import FORMATS, check_destination, mesh_files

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


def run_mesh(args) -> int:
    """Run the command of the parsed `args`: the exit status (0, or 1 if a check failed)."""
    steps: dict[str, float] = {}
    say = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    pixel_size, phase_names = _check_arguments(args)
    t = time.perf_counter()
    from .._pipeline import mesh_image, mesh_labels

    params = mesh_params(args)
    steps["imports"] = time.perf_counter() - t
    image_path = Path(args.image) if args.image else None
    default_output = image_path is not None and args.output is None
    if default_output:
        args.output = str(image_path.with_suffix(".msh"))
    # every destination, before the work
    t = time.perf_counter()
    destinations = _destinations(args, image_path, default_output)
    steps["checks"] = time.perf_counter() - t
    t = time.perf_counter()
    array, grey, label, as_label_image = _read_input(args, image_path)
    steps["read"] = time.perf_counter() - t
    volume = _check_dimension(args, array, label)
    if volume and args.voxel_size is None and image_path is not None:
        _voxel_size_from_file(args, image_path)
    progress = None if args.quiet else progress_bar(sys.stderr)
    mesh = mesh_labels if as_label_image else mesh_image
    if volume:
        params["voxel_size"] = args.voxel_size
    result = mesh(array, progress=progress, report=not args.no_report, **params)
    steps.update((k, v) for k, v in result.timings.items() if k != "total")
    written = _write_files(
        args, result, array, grey, as_label_image, pixel_size, phase_names, steps
    )
    if args.json:
        print(result.report.to_json(indent=2))
    else:
        _print_result(label, array, result)
    _say_written(say, args, written, destinations, default_output)
    if args.verbose:
        steps["total wall"] = time.perf_counter() - STARTED
        print(
            "steps: " + ", ".join(f"{k} {v:.3f} s" for k, v in steps.items()),
            file=sys.stderr,
        )
    rep = result.report
    return 0 if rep is None or rep.ok else 1


def _check_arguments(args) -> tuple[float, dict | None]:
    """Every argument, before anything is read: (pixel size, phase names)."""
    from ..io._frame import check_pixel_size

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
    pixel_size = check_pixel_size(args.pixel_size, "--pixel-size")
    args.voxel_size = parse_voxel_size(args.voxel_size)
    check_writer_options(args)
    suffix = Path(args.output).suffix if args.output else ".msh"  # default: IMAGE.msh
    return pixel_size, parse_phase_names(args, suffix)


def _voxel_size_from_file(args, image_path: Path) -> None:
    """A stack given no --voxel-size takes the one its TIFF metadata gives (OME or ImageJ), and
    says so; with none, the voxels are cubes of side 1."""
    from ..io.images import read_voxel_size

    found = read_voxel_size(image_path)
    if found is None:
        return
    size, unit, source = found
    args.voxel_size = size
    print(
        f"voxel size from the TIFF's {source} metadata: {','.join(f'{v:g}' for v in size)} "
        f"{unit} (dz,dy,dx; --voxel-size overrides it)"
    )


def _check_dimension(args, array, label: str) -> bool:
    """Whether the input is a volume (a 3D stack); the options of the other kind refused."""
    from ..io._abaqus import TETRAHEDRA, TRIANGLES

    element = args.abaqus_element
    if array.ndim != 3:
        if args.voxel_size is not None:
            raise UserError(
                f"--voxel-size is for a 3D stack; {label} is a 2D image (give --pixel-size)"
            )
        if element is not None and element not in TRIANGLES:
            raise UserError(
                f"--abaqus-element {element} is a tetrahedron; {label} is a 2D image: use one "
                f"of {', '.join(TRIANGLES)}"
            )
        return False
    if element is not None and element not in TETRAHEDRA:
        raise UserError(
            f"--abaqus-element {element} is a triangle; {label} is a 3D stack: use one of "
            f"{', '.join(TETRAHEDRA)}"
        )
    if args.output and Path(args.output).suffix.lower() == ".mesh":
        raise UserError(
            f"-o {args.output}: volumes are not written as Medit .mesh files; use .msh, .inp, "
            ".xdmf or .vtu"
        )
    if args.overlay is not None:
        raise UserError(
            f"--overlay draws a 2D image; {label} is a 3D stack: open the mesh in ParaView or "
            "in the napari plugin"
        )
    if getattr(args, "periodic", False):
        raise UserError(f"--periodic is for a 2D image; {label} is a 3D stack")
    if args.pixel_size != 1.0:
        raise UserError(
            f"{label} is a 3D stack: give its voxel size as --voxel-size DZ,DY,DX, not --pixel-size"
        )
    return True


def _read_input(args, image_path: Path | None):
    """(the mask or labels, the image as read for the overlay, how to name it, whether it is a
    label image) of IMAGE or of the sample."""
    if image_path is not None:
        from ..io.images import read_image

        array, grey = read_image(
            args.image, args.threshold, labels=args.labels, keep_pixels=True, volume=True
        )
        return array, grey, args.image, args.labels
    from ..samples import LABEL_SAMPLES, SAMPLES, load_sample

    name = args.sample or "article"
    if name not in SAMPLES:
        raise UserError(f"unknown sample {name!r}; choose one of {', '.join(sorted(SAMPLES))}")
    array = load_sample(name)
    return array, array, f"sample '{name}'", args.labels or name in LABEL_SAMPLES


def _write_files(args, result, array, grey, as_label_image, pixel_size, phase_names, steps):
    """Every file, all at once (`atomic_group`): the list of the files written. Their times go
    to `steps` ('overlay', 'write')."""
    from ..io import atomic_group, atomic_write_text, write_mesh

    rep = result.report
    t = time.perf_counter()
    with atomic_group() as written:
        if args.output:
            write_mesh(
                args.output,
                result.mesh,
                **(
                    {"voxel_size": args.voxel_size}
                    if array.ndim == 3
                    else {"pixel_size": pixel_size}
                ),
                phase_names=phase_names,
                gmsh_version=args.gmsh_version,
                abaqus_element=args.abaqus_element,
            )
        if args.report:
            atomic_write_text(args.report, rep.to_json(indent=2))
        if args.overlay:
            t1 = time.perf_counter()
            from .._overlay import write_overlay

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
    return written


def _print_result(label: str, array, result) -> None:
    """The image's size, the report's summary (or the mesh's size), the stages' times."""
    from .._pipeline import STAGES

    rep = result.report
    m = result.mesh
    if array.ndim == 3:
        from .._volume import VOLUME_STAGES

        P, H, W = array.shape
        print(f"{label}: {P} x {H} x {W} voxels")
        stages = VOLUME_STAGES
    else:
        H, W = array.shape
        print(f"{label}: {H} x {W} px")
        stages = STAGES
    if rep is not None:
        print(rep.summary())
    elif array.ndim == 3:
        print(f"{m.n_tetrahedra} tetrahedra, {m.n_points} points; report skipped (--no-report)")
    else:
        print(f"{m.n_triangles} triangles, {m.n_points} points; report skipped (--no-report)")
        if m.periodic_pairs is not None:
            print(f"periodic: {len(m.periodic_pairs)} side vertex pairs (not checked)")
    times = ", ".join(f"{k} {result.timings[k]:.2f}s" for k in stages if k in result.timings)
    print(f"time: {result.timings['total']:.2f} s ({times})")


def _say_written(say, args, written, destinations, default_output: bool) -> None:
    """One line per file written, with what it is."""
    what = {str(p): opt for p, opt in destinations}
    for p in written:
        opt = what.get(str(p), "")
        note = {
            "--report": " (fidelity report)",
            "--overlay": " (overlay)",
        }.get(opt, "")
        if opt.startswith("-o ("):
            what_file = "facets (the face or edge sets)" if "_facets" in p.name else "cells"
            data = "HDF5 data" if p.suffix == ".h5" else "XDMF"
            note = f" (the {data} of the {what_file} of {args.output}: keep the files together)"
        elif opt == "-o" and default_output:
            note = " (no -o given: beside the image)"
        say(f"wrote {p}{note}")
    if not args.output:
        say("no -o given: the mesh was not written")
