"""The exceptions every face of morphomesh (the command line, the napari plugin, the batch
runner) translates for its user.

- `UserError`: bad input from the user (a file that is no image, an option out of range), with
  a message in the user's words; the command line prints it in one line and exits with 2.
- `StageError`: a stage of the pipeline failed; the message names the stage (raised by
  `morphomesh._pipeline`).
- `USER_ERRORS`: what the command line reports in one line as bad input: `UserError` and the
  `ValueError`, `TypeError` and `OSError` the library raises with a message naming the argument
  or the file.
"""

from __future__ import annotations

__all__ = ["USER_ERRORS", "StageError", "UserError", "one_line"]


class UserError(Exception):
    """Bad input from the command line: reported in one line, exit status 2."""


class StageError(Exception):
    """A stage of the pipeline failed; the message names it.

    Not a RuntimeError on purpose: Qt worker threads (superqt) take a RuntimeError for a
    deleted widget and drop it silently, and this error must reach the user.
    """


#: The exceptions reported to the user as bad input, in one line (see the module docstring).
USER_ERRORS = (UserError, ValueError, TypeError, OSError)


def one_line(exc: BaseException) -> str:
    """The message of `exc` on one line (its type's name if it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__
