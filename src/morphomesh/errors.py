"""The exceptions every face of morphomesh (the command line, the napari plugin, the batch
runner) translates for its user.

- `UserError`: bad input from the user (a file that is no image, an option out of range), with
  a message in the user's words; the command line prints it in one line and exits with 2.
- `StageError`: a stage of the pipeline failed; the message names the stage (defined with the
  pipeline, `morphomesh._pipeline`, and re-exported here on first use).
- `USER_ERRORS`: what the command line reports in one line as bad input: `UserError` and the
  `ValueError`, `TypeError` and `OSError` the library raises with a message naming the argument
  or the file.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ._pipeline import StageError

__all__ = ["USER_ERRORS", "StageError", "UserError", "one_line"]


class UserError(Exception):
    """Bad input from the command line: reported in one line, exit status 2."""


#: The exceptions reported to the user as bad input, in one line (see the module docstring).
USER_ERRORS = (UserError, ValueError, TypeError, OSError)


def one_line(exc: BaseException) -> str:
    """The message of `exc` on one line (its type's name if it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def __getattr__(name: str):
    # StageError is the pipeline's: imported on first use, so that this module stays light
    # (the command line reads it before anything else) and below the pipeline.
    if name == "StageError":
        from ._pipeline import StageError

        return StageError
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
