"""The ``morphomesh`` command: mesh a segmented image (or a packaged sample) and export it.

    morphomesh IMAGE -o OUT.msh [--pixel-size S] [--threshold VALUE|otsu] [--seed N]
               [--report report.json] [--overlay overlay.png]
    morphomesh --sample article -o OUT.vtu

Exit status: 0 on success, 1 if the mesh was written but a fidelity check failed, 2 on bad input
(with a one-line message, never a traceback).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import STAGES, mesh_image, mesh_labels
from ._validate import as_labels, as_mask
from .io import FORMATS, atomic_output, atomic_write_text, write_mesh
from .samples import LABEL_SAMPLES, SAMPLES, load_sample


class UserError(Exception):
    """Bad input from the command line: reported in one line, exit status 2."""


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


def read_image(path: str, threshold: str | None, labels: bool = False):
    """A 2D mask from a PNG or TIFF file (binary, or a grey image thresholded), or with
    `labels` the label image itself."""
    import numpy as np

    p = Path(path)
    if not p.exists():
        raise UserError(f"no such image: {path}")
    try:
        from skimage import io as skio

        img = np.asarray(skio.imread(str(p)))
    except Exception as exc:  # unreadable or unknown format
        raise UserError(f"cannot read {path} as an image ({exc})") from None
    if labels:
        if img.ndim != 2:
            raise UserError(f"{path} has shape {img.shape}: a 2D label image is needed")
        try:
            return as_labels(img, name=path)
        except (ValueError, TypeError) as exc:
            raise UserError(str(exc)) from None
    if img.ndim == 3 and img.shape[-1] in (3, 4) and p.suffix.lower() not in (".tif", ".tiff"):
        from skimage.color import rgb2gray

        img = rgb2gray(img[..., :3])
    if img.ndim != 2:
        raise UserError(
            f"{path} has shape {img.shape}: a 2D image is needed (a 3D stack: mesh its planes "
            "with 'morphomesh batch')"
        )
    return image_to_mask(img, threshold, path)


def image_to_mask(img, threshold: str | None, label: str):
    """X from a 2D array: labels > 0 (or 0/255 binary), or grey values thresholded."""
    import numpy as np

    img = np.asarray(img)
    if img.ndim != 2:
        raise UserError(f"{label} has shape {img.shape}: a 2D image is needed")
    values = np.unique(img)
    if threshold is None:
        if img.dtype == bool or set(values.tolist()) <= {0, 1}:
            return img > 0
        if img.dtype.kind in "iu" and len(values) == 2 and values[0] == 0:
            return img > 0  # 0/255 and similar binary images
        if img.dtype.kind in "iu":
            raise UserError(
                f"{label} holds {len(values)} integer values: mesh each label as its own region "
                "with --labels, or make a mask with --threshold VALUE (X = image > VALUE)"
            )
        raise UserError(f"{label} is a grey image: give --threshold VALUE or --threshold otsu")
    try:
        return as_mask(img, name=label, threshold=threshold)
    except ValueError as exc:
        raise UserError(str(exc).replace("threshold must", "--threshold must")) from None


def write_overlay(path: Path, mask, mesh) -> None:
    """A PNG of the mesh over the image, phases (or labels) coloured."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise UserError("--overlay needs matplotlib: pip install matplotlib") from None
    import numpy as np

    H, W = mask.shape
    fig, ax = plt.subplots(figsize=(8, 8 * H / W), dpi=120)
    ax.imshow(mask, cmap="gray", extent=(-0.5, W - 0.5, H - 0.5, -0.5), interpolation="nearest")
    phases = np.unique(mesh.phase)
    if len(phases) <= 2 and set(phases.tolist()) <= {0, 1}:
        cmap = matplotlib.colors.ListedColormap(["#b3c2d9", "#f59a59"])
        colour = (mesh.phase > 0).astype(float)
    else:
        cmap = plt.get_cmap("tab20")
        colour = (np.searchsorted(phases, mesh.phase) % 20) / 19.0
    ax.tripcolor(
        mesh.points[:, 1],
        mesh.points[:, 0],
        mesh.triangles,
        facecolors=colour,
        cmap=cmap,
        alpha=0.55,
        edgecolors="k",
        linewidth=0.2,
    )
    ax.set_xlim(-0.5, W - 0.5)
    ax.set_ylim(H - 0.5, -0.5)
    ax.set_axis_off()
    try:
        with atomic_output(path, suffix=".png") as tmp:
            fig.savefig(tmp, bbox_inches="tight")
    finally:
        plt.close(fig)


def _common_options(ap: argparse.ArgumentParser) -> None:
    """Options shared by the single-image command and `morphomesh batch`."""
    ap.add_argument("--threshold", help="for a grey image: a value, or 'otsu'")
    ap.add_argument("--pixel-size", type=float, default=1.0, help="pixel size s (default 1)")
    ap.add_argument(
        "--phase-names",
        default=None,
        help="names in the file: 'A,B' for phases 0 and 1 of a binary image (default "
        "complement,object), or VALUE=NAME,... for labels (default label_VALUE)",
    )
    ap.add_argument(
        "--labels",
        action="store_true",
        help="the image is a label image (uint8/uint16/int32 PNG or TIFF): mesh every label as "
        "its own region",
    )
    ap.add_argument("--spacing", type=float, help="contour spacing λ (px)")
    ap.add_argument("--interior-spacing", type=float, help="interior spacing θ (px)")
    ap.add_argument("--connectivity", type=int, choices=[1, 2], help="2: X 8-connected")
    ap.add_argument("--smoothing", type=int, help="rounds of guarded smoothing")
    ap.add_argument(
        "--triangulator",
        choices=["triangle", "cdt"],
        help="triangle (default; free for non-commercial use only) or cdt (pythoncdt, MPL-2.0: "
        "free for commercial use)",
    )
    ap.add_argument("--seed", type=int, default=0, help="seed of the point process")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")


def _mesh_params(args) -> dict:
    params = {"seed": args.seed}
    for opt in ("spacing", "interior_spacing", "connectivity", "smoothing", "triangulator"):
        if getattr(args, opt) is not None:
            params[opt] = getattr(args, opt)
    return params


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
        return out
    if len(items) != 2:
        raise UserError(
            f"--phase-names takes two names (binary) or VALUE=NAME pairs, got {args.phase_names!r}"
        )
    return {0: items[0], 1: items[1]}


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="morphomesh",
        description="Mesh a segmented 2D image by morphological constrained Delaunay "
        "triangulation, export it for a finite-element solver and report its fidelity.",
    )
    ap.add_argument(
        "image", nargs="?", help="PNG or TIFF segmentation (binary; a label image with --labels)"
    )
    ap.add_argument("-o", "--output", help=f"mesh file to write ({', '.join(FORMATS)})")
    ap.add_argument(
        "--sample",
        choices=sorted(SAMPLES),
        help="mesh a sample that ships with the package (default without IMAGE: article)",
    )
    ap.add_argument("--gmsh-version", default="2.2", choices=["2.2", "4.1"])
    ap.add_argument("--report", help="write the fidelity report as JSON to this file")
    ap.add_argument("--overlay", help="write a PNG of the mesh over the image")
    ap.add_argument("--json", action="store_true", help="print the report as JSON")
    _common_options(ap)
    return ap


def _batch_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="morphomesh batch",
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


def _run_batch(argv) -> int:
    from .batch import batch_mesh

    args = _batch_parser().parse_args(argv)
    phase_names = _phase_names(args)
    params = _mesh_params(args)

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


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "batch":
        try:
            return _run_batch(argv[1:])
        except (UserError, ValueError, TypeError, OSError) as exc:
            print(f"morphomesh batch: error: {exc}", file=sys.stderr)
            return 2
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except UserError as exc:
        print(f"morphomesh: error: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, OSError) as exc:
        print(f"morphomesh: error: {exc}", file=sys.stderr)
        return 2


def _run(args) -> int:
    if args.image and args.sample:
        raise UserError("give an IMAGE or --sample, not both")
    if args.output and Path(args.output).suffix.lower() not in FORMATS:
        raise UserError(
            f"unknown mesh format '{Path(args.output).suffix}' for {args.output}; "
            f"use one of {', '.join(FORMATS)}"
        )
    phase_names = _phase_names(args)
    as_label_image = args.labels
    if args.image:
        mask = read_image(args.image, args.threshold, labels=args.labels)
        label = args.image
    else:
        name = args.sample or "article"
        mask = load_sample(name)
        label = f"sample '{name}'"
        as_label_image = as_label_image or name in LABEL_SAMPLES
    progress = None if args.quiet else _progress_bar(sys.stderr)
    mesh = mesh_labels if as_label_image else mesh_image
    result = mesh(mask, progress=progress, **_mesh_params(args))
    rep = result.report
    if args.output:
        write_mesh(
            args.output,
            result.mesh,
            pixel_size=args.pixel_size,
            phase_names=phase_names,
            gmsh_version=args.gmsh_version,
        )
    if args.report:
        atomic_write_text(args.report, rep.to_json(indent=2))
    if args.overlay:
        write_overlay(Path(args.overlay), mask, result.mesh)
    if args.json:
        print(rep.to_json(indent=2))
    else:
        print(f"{label}: {mask.shape[0]} x {mask.shape[1]} px")
        print(rep.summary())
        times = ", ".join(
            f"{k} {result.timings.get(k, 0):.2f}s" for k in STAGES if k in result.timings
        )
        print(f"time: {result.timings['total']:.2f} s ({times})")
        if args.output:
            print(f"wrote {args.output}")
    return 0 if rep.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
