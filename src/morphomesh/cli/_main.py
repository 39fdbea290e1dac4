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
    args = mesh_parser().parse_args(argv)
    try:
        return _reported("morphomesh", run_mesh, args)
    except MemoryError:
        print("morphomesh: error: out of memory", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # nothing half-written is left (see atomic_output)
        print("morphomesh: interrupted (no partial file is left)", file=sys.stderr)
        return 130


def _reported(prog: str, run, args) -> int:
    """``run(args)``, its bad input reported in one line as `prog`'s error (status 2)."""
    try:
        return run(args)
    except USER_ERRORS as exc:
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return 2
