"""`main`: the command line's entry point, which runs a command and translates its errors."""

from __future__ import annotations

import sys

from ..errors import USER_ERRORS, one_line
from ._mesh_command import mesh_parser, run_mesh

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run ``morphomesh`` with the arguments `argv` (default: the process's) and return its exit
    status: bad input is one line on stderr and status 2, never a traceback."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "homogenize":
        from ._homogenize_command import run_homogenize

        return _reported("morphomesh homogenize", run_homogenize, argv[1:])
    if argv and argv[0] == "batch":
        from ._batch_command import run_batch

        return _reported("morphomesh batch", run_batch, argv[1:])
    if "--planes" in argv:  # a stack's planes one by one, as 2D images: the batch command
        return _reported("morphomesh", _planes, argv)
    args = mesh_parser().parse_args(argv)
    try:
        return _reported("morphomesh", run_mesh, args)
    except MemoryError:
        print("morphomesh: error: out of memory", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # nothing half-written is left (see atomic_output)
        print("morphomesh: interrupted (no partial file is left)", file=sys.stderr)
        return 130


def _planes(argv: list[str]) -> int:
    """``morphomesh STACK --planes -o OUTDIR ...``: `morphomesh batch` on the stack (one mesh and
    one report per plane in OUTDIR, and summary.csv)."""
    from ..errors import UserError
    from ._batch_command import run_batch

    rest = [a for a in argv if a != "--planes"]
    single = [a for a in rest if a.split("=")[0] in _ONE_MESH_OPTIONS]
    if single:
        raise UserError(
            f"--planes writes one mesh and one report per plane into the -o folder (as "
            f"'morphomesh batch' does); {single[0].split('=')[0]} is for one mesh"
        )
    if not any(a in ("-o", "--output") or a.startswith("--output=") for a in rest):
        raise UserError("--planes needs -o OUTDIR, the folder for the planes' meshes")
    rest = ["--outdir" if a in ("-o", "--output") else a for a in rest]
    return run_batch(rest)


#: Options of the one-mesh command that --planes (the batch command) has no use for.
_ONE_MESH_OPTIONS = ("--report", "--overlay", "--overlay-scale", "--json", "--sample",
                     "--voxel-size")  # fmt: skip


def _reported(prog: str, run, args) -> int:
    """``run(args)``, its bad input reported in one line as `prog`'s error (status 2)."""
    try:
        return run(args)
    except USER_ERRORS as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return 2
