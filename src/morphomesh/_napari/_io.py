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
