"""The ``morphomesh`` command: mesh a segmented image (or a packaged sample) and export it.

    morphomesh IMAGE [-o OUT.msh] [--pixel-size S] [--threshold VALUE|otsu | --labels]
               [--report report.json] [--overlay overlay.png|.svg] [mesh parameters]
    morphomesh --sample article -o OUT.vtu
    morphomesh batch IMAGES... -o OUTDIR        (see ``morphomesh batch --help``)
    morphomesh homogenize IMAGE --k 1,10        (see ``morphomesh homogenize --help``)

Every argument and every destination is checked before the meshing starts, and nothing is
written unless everything can be: the files appear together at the end (see
`morphomesh.io.atomic_group`).

Exit status: 0 on success, 1 if the files were written but a fidelity check failed, 2 on bad
input (with a one-line message, never a traceback).

Only what a command uses is imported: dask for ``batch`` alone, numba for large images only,
matplotlib and napari never (the overlay is drawn with numpy and Pillow), meshio for formats
other than .msh, and neither scipy.spatial, scipy.sparse.csgraph, scipy.linalg nor
skimage.morphology (`morphomesh._light`). ``-v`` prints the time of every step.

The parser and the options every command shares are in `_parser`, `main` in `_main`, and each
command in its module (`_mesh_command`, `_batch_command`, `_homogenize_command`); images are
read by `morphomesh.io.images`.
"""

from ..errors import UserError
from ._main import main
from ._parser import OVERLAY_SUFFIXES, PARAM_CHOICES, PARAM_HELP, PARAM_TYPES

_IMAGES = ("image_to_mask", "read_image", "read_pixels")

__all__ = [
    "OVERLAY_SUFFIXES",
    "PARAM_CHOICES",
    "PARAM_HELP",
    "PARAM_TYPES",
    "UserError",
    "image_to_mask",
    "main",
    "read_image",
    "read_pixels",
]


def __getattr__(name: str):
    # the image readers, as before in this module: from morphomesh.io.images on first use (that
    # loads numpy and the formats, which --help and --version do without)
    if name in _IMAGES:
        from ..io import images

        return getattr(images, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
