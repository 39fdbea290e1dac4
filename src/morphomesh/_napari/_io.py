"""napari reader and writer for mesh files (plain functions: no napari import)."""

from __future__ import annotations

from pathlib import Path

from .._mesh import VolumeMesh
from ..io import FORMATS, read_mesh, write_mesh
from . import _convert as cv


def get_reader(path):
    """npe2 reader: a function for mesh files written by morphomesh, else None."""
    if isinstance(path, list | tuple):
        if len(path) != 1:
            return None
        path = path[0]
    if Path(str(path)).suffix.lower() not in FORMATS:
        return None
    return read_mesh_layer


def read_mesh_layer(path):
    """The mesh as a Surface layer, phases coloured, in pixel units (pixel size 1)."""
    if isinstance(path, list | tuple):
        path = path[0]
    mesh = read_mesh(path)
    if isinstance(mesh, VolumeMesh):  # in the file's units (voxel size 1 read back)
        return [cv.volume_surface_tuple(mesh, Path(path).stem, {})]
    return [cv.mesh_surface_tuple(mesh, Path(path).stem, {})]


def write_mesh_layer(path: str, data, meta: dict) -> list[str]:
    """npe2 writer for a morphomesh mesh layer: the format from the suffix, the pixel size
    from the layer's scale."""
    mesh, size = cv.mesh_from_layer_data(data, meta)
    if isinstance(mesh, VolumeMesh):
        return [str(write_mesh(path, mesh, voxel_size=size))]
    return [str(write_mesh(path, mesh, pixel_size=size))]


def get_stack_reader(path):
    """npe2 reader for a TIFF stack whose OME or ImageJ metadata gives its voxel size: a
    function that opens it with that size as the layer's scale (the voxel size *Mesh
    segmentation* and the volume stages use), else None (other readers open it)."""
    if isinstance(path, list | tuple):
        if len(path) != 1:
            return None
        path = path[0]
    if Path(str(path)).suffix.lower() not in (".tif", ".tiff"):
        return None
    from ..io.images import read_voxel_size

    found = read_voxel_size(path)
    if found is None or _stack_shape(path) is None:
        return None
    return read_stack_layer


def _stack_shape(path):
    """The shape of a TIFF's first series if it is one 3D grey stack (no colour samples), else
    None; read from the header, not the pixels."""
    import tifffile

    try:
        with tifffile.TiffFile(path) as tf:
            series = tf.series[0]
            shape, axes = tuple(series.shape), series.axes
    except Exception:
        return None
    if len(shape) != 3 or axes.endswith("S"):
        return None
    return shape


def read_stack_layer(path):
    """A TIFF stack as a Labels layer (a segmentation: `_looks_segmented`) or an Image layer
    (intensities, to threshold), its scale the voxel size of its metadata, (dz, dy, dx) in the
    metadata's unit."""
    import numpy as np

    from ..io.images import read_pixels, read_voxel_size

    if isinstance(path, list | tuple):
        path = path[0]
    data, _ = read_pixels(path)
    size, unit, source = read_voxel_size(path)
    meta = {
        "name": Path(path).stem,
        "scale": tuple(float(v) for v in size),
        "metadata": {"voxel_size": tuple(size), "unit": unit, "voxel_size_from": source},
    }
    kind = "labels" if _looks_segmented(data) else "image"
    if data.dtype == bool:
        data = data.astype(np.uint8)
    return [(data, meta, kind)]


def _looks_segmented(data) -> bool:
    """A stack of labels rather than intensities: boolean, or integer pixels of which most
    (at least 3 in 4) equal their neighbour along the last axis (regions, not noise). A raw
    microscope stack is integer too, but its neighbours differ."""
    import numpy as np

    if data.dtype == bool:
        return True
    if not np.issubdtype(data.dtype, np.integer) or data.shape[-1] < 2:
        return False
    return bool(np.mean(data[..., 1:] == data[..., :-1]) >= 0.75)
