"""Mesh many images at once with dask: a folder, a glob, or every plane of a 3D TIFF stack.

Each image (or plane) is one task: read, mesh, write the mesh and its report. Tasks run in local
processes by default, or on an existing dask.distributed cluster given its scheduler address. A
failed image is reported in the summary and the others go on.
"""

from __future__ import annotations

import csv
import glob
import io
import os
import time
from dataclasses import dataclass
from pathlib import Path

from .io import FORMATS, atomic_write_text, check_destination, write_mesh

__all__ = ["BatchItem", "batch_mesh", "expand_inputs"]

IMAGE_SUFFIXES = (".png", ".tif", ".tiff")
SUMMARY_FIELDS = (
    "name",
    "source",
    "plane",
    "ok",
    "error",
    "mesh",
    "report",
    "triangles",
    "triangles_per_pixel",
    "hausdorff_contour",
    "hausdorff_interpixel",
    "labels",
    "topology_kept",
    "min_angle_p5",
    "area_error_max",
    "areas_exact",
    "seconds",
)

#: `voxel_size` of a volume batch given none: each stack's TIFF metadata says (OME, ImageJ).
FROM_FILE = "from file"

#: The columns of ``summary.csv`` for stacks meshed as volumes (``volumes=True``).
VOLUME_SUMMARY_FIELDS = (
    "name",
    "source",
    "voxel_size",
    "ok",
    "error",
    "mesh",
    "report",
    "tetrahedra",
    "tetrahedra_per_voxel",
    "hausdorff_surface",
    "hausdorff_centres",
    "labels",
    "topology_kept",
    "min_dihedral_p5",
    "seconds",
)


@dataclass(frozen=True)
class BatchItem:
    """One image to mesh: a file, or one plane of a 3D TIFF stack."""

    path: str
    plane: int | None
    name: str


def expand_inputs(inputs, volumes: bool = False) -> list[BatchItem]:
    """Files, folders (their PNG and TIFF files) and glob patterns, with stacks split in planes
    (kept whole with `volumes`).

    Raises
    ------
    ValueError
        An input matches no image.
    """
    files: list[Path] = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            found = sorted(f for f in p.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
        elif p.exists():
            found = [p]
        else:
            found = sorted(Path(f) for f in glob.glob(str(item)))
            found = [f for f in found if f.suffix.lower() in IMAGE_SUFFIXES]
        if not found:
            raise ValueError(f"no PNG or TIFF image matches {item!r}")
        files.extend(found)
    items: list[BatchItem] = []
    seen: set[str] = set()
    for f in files:
        n_planes = 1 if volumes else _n_planes(f)
        for k in range(n_planes) if n_planes > 1 else [None]:
            name = f.stem if k is None else f"{f.stem}_z{k:03d}"
            while name in seen:
                name += "_"
            seen.add(name)
            items.append(BatchItem(str(f), k, name))
    return items


def _n_planes(path: Path) -> int:
    if path.suffix.lower() not in (".tif", ".tiff"):
        return 1
    import tifffile

    with tifffile.TiffFile(path) as tf:
        shape = tf.series[0].shape
    if len(shape) == 3 and shape[-1] not in (3, 4):
        return int(shape[0])
    return 1


def _read(item: BatchItem, threshold, labels: bool = False, volume: bool = False):
    from .io.images import image_to_mask, read_image

    if item.plane is None:
        return read_image(item.path, threshold, labels=labels, volume=volume)
    import tifffile

    plane = tifffile.imread(item.path)[item.plane]
    return image_to_mask(plane, threshold, f"{item.path} plane {item.plane}", labels=labels)


def _mesh_one(
    item: BatchItem,
    outdir: str,
    suffix: str,
    threshold,
    pixel_size,
    phase_names,
    params,
    write: dict | None = None,
    report: bool = True,
    voxel_size=None,
) -> dict:
    """One task: never raises, returns a summary row. `threshold` is (threshold, labels);
    `write` holds `write_mesh`'s other options; `voxel_size` (a tuple) meshes a stack as a
    volume (None: stacks were split in planes)."""
    from ._pipeline import mesh_image, mesh_labels
    from .io import atomic_group

    threshold, labels = threshold if isinstance(threshold, tuple) else (threshold, False)
    write = write or {}

    t0 = time.perf_counter()
    row = {
        "name": item.name,
        "source": item.path,
        "plane": "" if item.plane is None else item.plane,
        "ok": False,
        "error": "",
    }
    try:
        volume = voxel_size is not None
        mask = _read(item, threshold, labels, volume=volume)
        if volume and mask.ndim == 3:
            return _mesh_volume(item, mask, outdir, suffix, labels, voxel_size, phase_names,
                                params, write, report, row, t0)  # fmt: skip
        res = (mesh_labels if labels else mesh_image)(mask, report=report, **params)
        out = Path(outdir) / f"{item.name}{suffix}"
        rep_path = Path(outdir) / f"{item.name}.json"
        with atomic_group():  # the mesh and its report together, or neither
            write_mesh(out, res.mesh, pixel_size=pixel_size, phase_names=phase_names, **write)
            if report:
                atomic_write_text(rep_path, res.report.to_json(indent=2))
        rep = res.report
        if rep is None:
            row.update(ok=True, mesh=str(out), report="", triangles=res.mesh.n_triangles)
            row["seconds"] = round(time.perf_counter() - t0, 3)
            return row
        row.update(
            ok=bool(rep.ok),
            mesh=str(out),
            report=str(rep_path),
            triangles=rep.n_triangles,
            triangles_per_pixel=round(rep.triangles_per_pixel, 6),
            hausdorff_contour=round(rep.hausdorff_contour, 4),
            hausdorff_interpixel=round(rep.hausdorff_interpixel, 4),
            labels=rep.n_labels,
            topology_kept=bool(rep.topology["match"]),
            min_angle_p5=round(rep.min_angle["p5"], 2),
            area_error_max=round(rep.worst_area_error, 4),
            areas_exact=not rep.areas_off,
        )
        if not rep.ok:
            row["error"] = "fidelity checks failed: " + ", ".join(
                k for k, v in rep.checks.items() if not v
            )
    except Exception as exc:  # a failed image is reported, the others go on
        row["error"] = f"{type(exc).__name__}: {exc}".replace("\n", " ")
    row["seconds"] = round(time.perf_counter() - t0, 3)
    return row


def _mesh_volume(item, vol, outdir, suffix, labels, voxel_size, phase_names, params, write,
                 report, row, t0) -> dict:  # fmt: skip
    """`_mesh_one` for a stack meshed as a volume: its summary row (raises on failure)."""
    from ._pipeline import mesh_image, mesh_labels
    from .io import atomic_group

    if voxel_size == FROM_FILE:  # the stack's own metadata, else cubes of side 1
        from .io.images import read_voxel_size

        found = read_voxel_size(item.path)
        voxel_size = found[0] if found is not None else (1.0, 1.0, 1.0)
    row["voxel_size"] = ",".join(f"{v:g}" for v in voxel_size)
    res = (mesh_labels if labels else mesh_image)(
        vol, report=report, voxel_size=voxel_size, **params
    )
    out = Path(outdir) / f"{item.name}{suffix}"
    rep_path = Path(outdir) / f"{item.name}.json"
    options = {"gmsh_version": write.get("gmsh_version", "2.2")}
    if write.get("abaqus_element") in ("C3D4", "DC3D4"):
        options["abaqus_element"] = write["abaqus_element"]
    with atomic_group():  # the mesh and its report together, or neither
        write_mesh(out, res.mesh, voxel_size=voxel_size, phase_names=phase_names, **options)
        if report:
            atomic_write_text(rep_path, res.report.to_json(indent=2))
    rep = res.report
    row.update(ok=True, mesh=str(out), tetrahedra=res.mesh.n_tetrahedra)
    if rep is not None:
        row.update(
            ok=bool(rep.ok),
            report=str(rep_path),
            tetrahedra_per_voxel=round(rep.n_tetrahedra / max(rep.n_voxels, 1), 6),
            hausdorff_surface=round(rep.hausdorff_surface, 4),
            hausdorff_centres=round(rep.hausdorff_centres, 4),
            labels=len(rep.volumes),
            topology_kept=bool(rep.topology_ok),
            min_dihedral_p5=round(rep.p5_dihedral, 2),
        )
        if not rep.ok:
            row["error"] = "fidelity checks failed: " + ", ".join(
                k for k, v in rep.checks.items() if not v
            )
    row["seconds"] = round(time.perf_counter() - t0, 3)
    return row


def batch_mesh(
    inputs,
    outdir,
    *,
    suffix: str = ".msh",
    scheduler: str | None = None,
    workers: int | None = None,
    threshold: str | None = None,
    labels: bool = False,
    pixel_size: float = 1.0,
    phase_names: dict | None = None,
    gmsh_version: str = "2.2",
    abaqus_element: str = "CPS3",
    report: bool = True,
    progress=None,
    volumes: bool = False,
    voxel_size=None,
    **params,
) -> list[dict]:
    """Mesh every image of `inputs` into `outdir`, in parallel with dask.

    Parameters
    ----------
    inputs : list of str
        Files, folders or glob patterns; 3D TIFF stacks are split into their planes.
    outdir : str or Path
        Created if missing. Receives ``NAME.<suffix>``, ``NAME.json`` and ``summary.csv``.
    suffix : str
        Mesh format (see `morphomesh.io.FORMATS`).
    scheduler : str, optional
        Address of a running dask.distributed scheduler (``tcp://host:8786``); by default the
        tasks run in local processes.
    workers : int, optional
        Local processes (default: the number of cores).
    labels : bool
        The images are label images: mesh every label as its own region (`mesh_labels`).
    threshold : str, optional
        For grey images: a value or ``"otsu"``.
    pixel_size : float
    phase_names : dict, optional
    gmsh_version, abaqus_element : str
        As in `morphomesh.write_mesh`.
    report : bool
        Compute and write each image's fidelity report (``NAME.json``); without it the summary
        has the mesh sizes only.
    progress : callable, optional
        Called as ``progress(done, total)`` as tasks finish.
    volumes : bool
        Mesh each 3D TIFF stack as one volume (tetrahedra) instead of plane by plane; the
        summary then has the volume report's columns (`VOLUME_SUMMARY_FIELDS`).
    voxel_size : (3,) tuple of float, optional
        (dz, dy, dx) of the stacks, with `volumes`; by default each stack's own, from its TIFF
        metadata (OME ``PhysicalSize*``, or ImageJ's ``spacing`` and resolution), else 1, 1, 1
        (the summary's ``voxel_size`` column says which).
    **params
        `MeshParams` fields.

    Returns
    -------
    list of dict
        One summary row per image, in input order (also written to ``summary.csv``).

    Raises
    ------
    ValueError, TypeError
        A bad argument or parameter, or an input that matches no image: before any work.
    OSError
        The output folder cannot be created or written.
    """
    import dask  # noqa: F401 (every path needs it: without it, fail before any work)

    items, out = _checked(
        inputs, outdir, suffix, threshold, labels, pixel_size, params, gmsh_version, abaqus_element,
        volumes,
    )  # fmt: skip
    write = {"gmsh_version": gmsh_version, "abaqus_element": abaqus_element}
    if volumes:
        from ._volume._pipeline import check_voxel_size

        voxel_size = FROM_FILE if voxel_size is None else check_voxel_size(voxel_size)
        if suffix == ".mesh":
            raise ValueError("volumes are not written as Medit .mesh files; use .msh, .inp, "
                             ".xdmf or .vtu")  # fmt: skip
    elif voxel_size is not None:
        raise ValueError("voxel_size is for volumes=True (stacks meshed as volumes)")
    args = (
        str(out),
        suffix,
        (threshold, bool(labels)),
        pixel_size,
        phase_names,
        params,
        write,
        bool(report),
        voxel_size if volumes else None,
    )
    if scheduler:
        rows = _on_cluster(scheduler, items, args, progress)
    else:
        rows = _in_processes(workers, items, args, progress)
    buf = io.StringIO()
    fields = VOLUME_SUMMARY_FIELDS if volumes else SUMMARY_FIELDS
    writer = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: row.get(k, "") for k in fields})
    atomic_write_text(out / "summary.csv", buf.getvalue())
    return rows


def _checked(
    inputs, outdir, suffix, threshold, labels, pixel_size, params, gmsh_version, abaqus_element,
    volumes=False,
):  # fmt: skip
    """Every argument, checked now rather than in every task: the items to mesh and the output
    folder (created; the temporary files of killed runs in it removed)."""
    if suffix not in FORMATS:
        raise ValueError(f"unknown mesh format {suffix!r}; use one of {', '.join(FORMATS)}")
    from ._pipeline import MeshParams
    from .io._frame import check_pixel_size
    from .io._options import check_element_and_version

    unknown = sorted(set(params) - set(MeshParams.__dataclass_fields__))
    if unknown:
        raise TypeError(f"unknown parameter(s) {unknown}; see MeshParams")
    MeshParams(**params)
    check_pixel_size(pixel_size)
    volume_element = volumes and abaqus_element in ("C3D4", "DC3D4")
    check_element_and_version(gmsh_version, None if volume_element else abaqus_element)
    if labels and threshold is not None:
        raise ValueError("give labels=True or a threshold, not both")
    items = expand_inputs(inputs, volumes=volumes)
    out = Path(outdir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OSError(f"cannot create the output folder {out}: {exc.strerror or exc}") from None
    check_destination(out / "summary.csv")  # also removes the temporary files of killed runs
    return items, out


def _on_cluster(scheduler: str, items, args, progress) -> list[dict]:
    """The tasks on the dask.distributed cluster of `scheduler`: their rows, in input order."""
    from distributed import Client, as_completed

    with Client(scheduler) as client:
        futures = [client.submit(_mesh_one, it, *args, pure=False) for it in items]
        done = 0
        for _ in as_completed(futures):
            done += 1
            if progress:
                progress(done, len(items))
        return client.gather(futures)


def _in_processes(workers: int | None, items, args, progress) -> list[dict]:
    """The tasks in `workers` local processes (in this one for a single image or worker)."""
    import dask

    tasks = [dask.delayed(_mesh_one)(it, *args) for it in items]
    n = workers or os.cpu_count() or 1
    if len(items) == 1 or n == 1:
        rows = []
        for k, t in enumerate(tasks):
            rows.append(t.compute(scheduler="synchronous"))
            if progress:
                progress(k + 1, len(items))
        return rows
    rows = list(dask.compute(*tasks, scheduler="processes", num_workers=n))
    if progress:
        progress(len(items), len(items))
    return rows
