"""The ``morphomesh`` command: mesh a sample that ships with the package and report fidelity.

Reading images from files, exports and batch runs are the command line's own work (see the
project's issues); this first version meshes a packaged sample and prints its fidelity report.
"""

from __future__ import annotations

import argparse
import sys

from . import STAGES, mesh_image
from .samples import SAMPLES, load_sample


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="morphomesh",
        description="Mesh a segmented 2D image by morphological constrained Delaunay "
        "triangulation and print its fidelity report.",
    )
    parser.add_argument(
        "--sample",
        default="article",
        choices=sorted(SAMPLES),
        help="sample image that ships with the package (default: article)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the point process")
    parser.add_argument("--spacing", type=float, default=None, help="contour spacing λ (px)")
    parser.add_argument(
        "--interior-spacing", type=float, default=None, help="interior spacing θ (px)"
    )
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    kw = {"seed": args.seed}
    if args.spacing is not None:
        kw["spacing"] = args.spacing
    if args.interior_spacing is not None:
        kw["interior_spacing"] = args.interior_spacing
    mask = load_sample(args.sample)
    progress = None if args.quiet else _progress_bar(sys.stderr)
    try:
        result = mesh_image(mask, progress=progress, **kw)
    except (ValueError, TypeError) as exc:
        print(f"morphomesh: error: {exc}", file=sys.stderr)
        return 2
    rep = result.report
    if args.json:
        print(rep.to_json(indent=2))
    else:
        print(f"sample '{args.sample}': {mask.shape[0]} x {mask.shape[1]} px")
        print(rep.summary())
        times = ", ".join(
            f"{k} {result.timings.get(k, 0):.2f}s" for k in STAGES if k in result.timings
        )
        print(f"time: {result.timings['total']:.2f} s ({times})")
    return 0 if rep.ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
