"""The stages chained: `mesh_image`, `mesh_labels` and their generator forms.

The input is checked once, at the entry: the parameters by `MeshParams` (the one source of the
parameters, `_params`), the work they ask for by `check_work`, the image by `as_mask` or
`as_labels`. The stages (`_stages`) then run in order on checked arrays, on the label order
computed once (`_Run`); the boundary graph is built in a background thread beside the
skeletons, and the fidelity report runs beside the stages (`_ReportBeside`: its checks of the
image alone in a background thread while the mesh is built, then its checks of the mesh).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator
from dataclasses import dataclass, field

import numpy as np

from ._graph import BoundaryGraph
from ._kernels import ContextPool, image_hint
from ._labels import label_order
from ._mesh import Mesh, VolumeMesh
from ._morphology import ThinZones
from ._params import MAX_MIN_ANGLE, MAX_SMOOTHING, MeshParams, explicit_params, resolve_params
from ._points import InteriorPoints
from ._pslg import PSLG
from ._skeleton import RemarkablePoints
from ._stages import (
    contour_stage,
    domain,
    graph_stage,
    interior_stage,
    remarkable_stage,
    skeletons_stage,
    thin_stage,
)
from ._validate import as_labels, as_mask
from .errors import StageError
from .report import SIDE_BY_SIDE_PIXELS, FidelityReport, ImageSide, fidelity_report

__all__ = [
    "MAX_MIN_ANGLE",
    "MAX_SMOOTHING",
    "STAGES",
    "MeshParams",
    "MeshResult",
    "StageError",
    "check_work",
    "mesh_image",
    "mesh_image_steps",
    "mesh_labels",
    "mesh_labels_steps",
]

#: The stages in order, as reported to the progress callback.
STAGES = (
    "contour",
    "thin zones",
    "skeletons",
    "boundary graph",
    "remarkable points",
    "pslg",
    "interior points",
    "triangulation",
    "report",
)


@dataclass(frozen=True, eq=False)
class MeshResult:
    """Everything `mesh_labels` (or `mesh_image`) computed, stage by stage.

    Attributes
    ----------
    labels : (M, N) ndarray of int64, or of uint8 for a binary mask
        The label image meshed (0 and 1 for a binary mask, a view of `mask`: no copy).
    mask : (M, N) ndarray of bool or None
        X, for `mesh_image`; None for `mesh_labels`.
    params : MeshParams
    contour : (M, N) ndarray of bool or None
        ∂⁻ℓ of every label: the pixels sharing an edge with another label.
    thin : ThinZones or None
        P(ℓ) and P_g of every label.
    skeleton, skeleton_complement : (M, N) ndarray of bool or None
        The union over labels of S(ℓ) and of S(ℓᶜ), thinned within 2 × max_depth + 4 px of the
        other labels (see `skeletons`): every end point that can be remarkable lies there.
    graph : BoundaryGraph or None
        The interfaces as chains between junctions (`loops` is the same object).
    remarkable : RemarkablePoints or None
    pslg : PSLG or None
    interior : InteriorPoints or None
    mesh : Mesh or None
    report : FidelityReport or None
    timings : dict
        Seconds per stage.
    report_timings : dict
        Seconds per check of the report (see `fidelity_report`); the checks of the image
        alone (keys ending in ': image') run in a background thread while the mesh is built.
    background : dict
        Seconds of the work run in background threads while the stages went on:
        ``'boundary graph'`` (built beside the skeletons: ``timings['boundary graph']`` is only
        the wait for it) and ``'report: image side'`` (the report's checks of the image
        alone, during the mesh stages; not part of ``timings['report']``).

    surface : Surface or None
        For a volume: the certified simplified surface (interfaces and box sides).

    A 3D array is meshed as a volume: `mesh` is a `VolumeMesh` (tetrahedra), `report` a
    `VolumeReport`, `interior` the volume's interior points, `surface` the simplified surface;
    the planar fields (contour … pslg) are None.

    Fields after the stage given as ``until=`` are None. With ``periodic=True`` the contour,
    thin zones and skeletons are the tile's, while `graph` and `remarkable` are those of the
    image wrapped by ``pslg.stats['periodic_margin']`` pixels on every side (in its
    coordinates); `pslg`, `interior` and `mesh` are the tile's.
    """

    labels: np.ndarray
    mask: np.ndarray | None
    params: MeshParams
    contour: np.ndarray | None
    thin: ThinZones | None
    skeleton: np.ndarray | None
    skeleton_complement: np.ndarray | None
    graph: BoundaryGraph | None
    remarkable: RemarkablePoints | None
    pslg: PSLG | None
    interior: InteriorPoints | None
    mesh: Mesh | None
    report: FidelityReport | None
    timings: dict = field(default_factory=dict)
    report_timings: dict = field(default_factory=dict)
    background: dict = field(default_factory=dict)
    surface: object | None = None

    @property
    def loops(self) -> BoundaryGraph | None:
        """The boundary graph (closed chains are the article's contour loops)."""
        return self.graph

    def __repr__(self) -> str:
        m = self.mesh
        if m is None:
            mesh = "no mesh"
        elif isinstance(m, VolumeMesh):
            mesh = f"{m.n_tetrahedra} tetrahedra, {m.n_points} points"
        else:
            mesh = f"{m.n_triangles} triangles, {m.n_points} points"
        rep = "" if self.report is None else f", report {'ok' if self.report.ok else 'FAILED'}"
        n = len(np.unique(self.labels)) if self.labels is not None else 0
        shape = "x".join(str(k) for k in self.labels.shape)
        return f"MeshResult({shape}, {n} labels, {mesh}{rep})"


def mesh_image_steps(
    mask,
    *,
    params: MeshParams | None = None,
    report: bool = True,
    threshold: float | str | None = None,
    until: str | None = None,
    max_memory: float | None = None,
    voxel_size=None,
    **kwargs,
) -> Generator[tuple[str, float], None, MeshResult]:
    """`mesh_image` as a generator: yields ``(stage, fraction)`` before each stage.

    The generator's return value (``StopIteration.value``, or ``result = yield from ...``) is
    the `MeshResult`. It is what a GUI worker thread runs to show progress; run synchronously
    it is `mesh_image`. Bad input raises at the first ``next()``.

    With `until` set to a name in `STAGES`, it stops after that stage: the later fields of the
    result are None. The napari stage widgets use it to show one stage at a time.

    A 3D array is meshed as a volume (see `mesh_labels`): the stages are `VOLUME_STAGES`.
    """
    if _is_volume(mask, voxel_size):
        p = resolve_params(params, kwargs)
        x = as_mask(mask, threshold=threshold, ndim=3)
        return (yield from _volume(x.view(np.uint8), x, p, voxel_size, report, until))
    _no_voxel_size(voxel_size)
    p = _checked(mask, params, kwargs, max_memory)
    x = as_mask(mask, threshold=threshold)
    return (yield from _steps(x.view(np.uint8), x, p, report, until))


def mesh_labels_steps(
    labels,
    *,
    params: MeshParams | None = None,
    report: bool = True,
    until: str | None = None,
    max_memory: float | None = None,
    voxel_size=None,
    **kwargs,
) -> Generator[tuple[str, float], None, MeshResult]:
    """`mesh_labels` as a generator (see `mesh_image_steps`)."""
    if _is_volume(labels, voxel_size):
        p = resolve_params(params, kwargs)
        lab = as_labels(labels, ndim=3)
        return (yield from _volume(lab, None, p, voxel_size, report, until))
    _no_voxel_size(voxel_size)
    p = _checked(labels, params, kwargs, max_memory)
    lab = as_labels(labels)
    return (yield from _steps(lab, None, p, report, until))


#: Peak memory per pixel of the whole pipeline with its report (measured: 1.9 GB at 4096²,
#: about 110 bytes per pixel), and per expected interior point (its share of Triangle's mesh).
BYTES_PER_PIXEL = 120
BYTES_PER_POINT = 400


def default_max_memory() -> int:
    """The memory `mesh_image` may plan to use by default: 80 % of this machine's RAM."""
    import os

    try:
        return int(0.8 * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # not a POSIX system: assume 8 GiB
        return int(0.8 * 8 * 2**30)


def check_work(shape, p: MeshParams, max_memory: float | None = None) -> int:
    """Estimate the peak memory of meshing an image of `shape` with `p` before any work, and
    raise a ValueError naming the image size or the parameter when it exceeds `max_memory`
    (bytes; default `default_max_memory`). Returns the estimate in bytes."""
    H, W = int(shape[0]), int(shape[1])
    if p.thin_radius > max(H, W, 64):
        raise ValueError(
            f"thin_radius={p.thin_radius:g} px is larger than the image ({H}x{W}): every part "
            "would be thin; use a radius of a few pixels (default 2)"
        )
    m = domain(p, (H, W)).margin  # periodic: the morphology runs on the image wrapped by m
    H, W = H + 2 * m, W + 2 * m
    limit = default_max_memory() if max_memory is None else float(max_memory)
    if not limit > 0:
        raise ValueError(f"max_memory must be a positive number of bytes, got {max_memory}")
    n_px = H * W
    points = n_px / p.interior_spacing**2  # a repulsive process packs fewer than this
    thin_points = n_px / (p.interior_spacing / p.thin_factor) ** 2 * 0.1  # thin zones: rare
    image_bytes = BYTES_PER_PIXEL * n_px
    point_bytes = BYTES_PER_POINT * (points + thin_points)
    total = int(image_bytes + point_bytes)
    if total > limit:
        gib = 2**30
        if image_bytes >= point_bytes:
            why = (
                f"a {H}x{W} image needs about {image_bytes / gib:.1f} GiB "
                f"({BYTES_PER_PIXEL} bytes per pixel)"
            )
            fix = "crop or downsample it, or mesh it in tiles"
        else:
            why = (
                f"interior_spacing={p.interior_spacing:g} px (thin_factor={p.thin_factor:g}) "
                f"on {H}x{W} px means about {points + thin_points:.3g} interior points and "
                f"{point_bytes / gib:.1f} GiB"
            )
            fix = "use a larger interior_spacing"
        raise ValueError(
            f"{why}, more than max_memory ({limit / gib:.1f} GiB): {fix}, or raise max_memory"
        )
    return total


def _checked(image, params, kwargs, max_memory) -> MeshParams:
    """The parameters, and the work they ask for checked before the image is even copied."""
    p = resolve_params(params, kwargs)
    if np.ndim(image) == 2:  # other shapes get their own error from the input checks
        check_work(np.shape(image), p, max_memory)
    return p


#: The stage beside which the boundary graph is built, in a background thread (the skeletons'
#: two threads leave a core idle part of the time).
GRAPH_BESIDE = "skeletons"
#: The stage from which the report's image side runs in a background thread: from there on the
#: stages mostly use one core (the boundary graph stage waits for the graph's thread).
IMAGE_SIDE_FROM = "boundary graph"
#: The name of the report's image side in `MeshResult.background`.
REPORT_IMAGE_SIDE = "report: image side"


def _is_volume(image, voxel_size) -> bool:
    """Whether a 3D array is a volume; (H, W, 3) and (H, W, 4) read as colour unless a
    voxel size says they are volumes (ValueError)."""
    if np.ndim(image) != 3:
        return False
    if np.shape(image)[-1] in (3, 4) and voxel_size is None:
        raise ValueError(
            f"an array of shape {np.shape(image)} looks like a colour image: convert it to "
            "grey and threshold it, or pass one plane, e.g. image[0]; for a volume of "
            f"{np.shape(image)[-1]} columns give voxel_size=(dz, dy, dx)"
        )
    return True


def _no_voxel_size(voxel_size):
    if voxel_size is not None:
        raise ValueError(
            "voxel_size is for 3D volumes; a 2D image takes its pixel size when written "
            "(write_mesh(..., pixel_size=...))"
        )


def _volume(lab, x, p: MeshParams, voxel_size, report: bool, until: str | None):
    """The stages of a volume (`_volume.volume_steps`) on a checked 3D array; returns the
    `MeshResult` (its planar fields None)."""
    from ._volume import volume_steps

    out = yield from volume_steps(lab, p, voxel_size, report=report, until=until)
    fields = {f: None for f in MeshResult.__dataclass_fields__}
    fields.update(
        labels=lab,
        mask=x,
        params=p,
        mesh=out.get("mesh"),
        report=out.get("report"),
        interior=out.get("interior"),
        surface=out.get("surface"),
        timings=out["timings"],
        report_timings={},
        background={},
    )
    return MeshResult(**fields)


def _steps(lab, x, p: MeshParams, report: bool, until: str | None):
    """The stages of the one code path on a checked image (a binary mask is the label image
    0/1) and parameters: yields ``(stage, fraction)`` before each, returns the `MeshResult`."""
    names = _stage_names(report, until)
    run = _Run(lab, x, p, names)
    timings: dict = {}
    clock = time.perf_counter()
    for k, name in enumerate(names):
        yield name, k / len(names)
        # small images: the numpy code, no numba to load (in the work started here too)
        with image_hint(lab.size):
            run.starting(name)
            out = _named(name, getattr(run, name.replace(" ", "_")))
        now = time.perf_counter()
        timings[name], clock = now - clock, now
        run.done.update(out)
    return run.result(timings)


def _stage_names(report: bool, until: str | None) -> tuple:
    """The stages to run: up to `until` (the report included if it is the last), else every
    stage, the report if asked."""
    if until is not None and until not in STAGES:
        raise ValueError(f"until must be one of {STAGES}, got {until!r}")
    if until is not None:
        return STAGES[: STAGES.index(until) + 1]
    return tuple(s for s in STAGES if report or s != "report")


def _named(name: str, stage: Callable[[], dict]) -> dict:
    """Run a stage; an error other than a bad argument names the stage."""
    try:
        return stage()
    except (ValueError, TypeError):
        raise
    except Exception as exc:
        raise StageError(f"stage '{name}' failed: {exc}") from exc


class _Background:
    """Work run in background threads while the main thread goes on with the stages (each
    started where the second core is mostly idle), and its seconds (`MeshResult.background`)."""

    def __init__(self):
        self.seconds: dict = {}
        self._futures: dict = {}

    def start(self, name: str, fn: Callable):
        def work():
            t0 = time.perf_counter()
            try:
                return fn()
            finally:
                self.seconds[name] = time.perf_counter() - t0

        pool = ContextPool(max_workers=1, thread_name_prefix="morphomesh")
        self._futures[name] = pool.submit(work)
        pool.shutdown(wait=False)

    def result(self, name: str):
        """The work's result (waiting for it), or None if it was not started."""
        future = self._futures.get(name)
        return None if future is None else future.result()


class _ReportBeside:
    """The fidelity report, run beside the stages: from `IMAGE_SIDE_FROM` on its checks of the
    image alone (`ImageSide`, up to `SIDE_BY_SIDE_PIXELS`) in a background thread, while the
    mesh is built; then, as the last stage, its checks of the mesh against the image."""

    def __init__(self, target, order, p: MeshParams, background: _Background):
        self.target, self.order, self.p, self.background = target, order, p, background
        self.overlap = order.ranks.size <= SIDE_BY_SIDE_PIXELS

    def starting(self, name: str):
        if self.overlap and name == IMAGE_SIDE_FROM:
            order, conn, periodic = self.order, self.p.connectivity, self.p.periodic
            self.background.start(
                REPORT_IMAGE_SIDE, lambda: ImageSide(order, conn, periodic=periodic)
            )

    def __call__(self, mesh: Mesh) -> dict:
        spent: dict = {}
        rep = fidelity_report(
            mesh, self.target, connectivity=self.p.connectivity, min_angle_bound=self.p.min_angle,
            order=self.order, image=self.background.result(REPORT_IMAGE_SIDE), timings=spent,
        )  # fmt: skip
        return dict(report=rep, report_timings=spent)


class _Run:
    """One run of the stages on a checked image: the label order (computed once), the domain
    the morphology runs on (`_stages.domain`: the image or, periodic, the image wrapped), what
    each stage made (`done`: the `MeshResult`'s fields) and what the later stages need of the
    earlier ones. A method per stage (its name with underscores) returns its fields."""

    def __init__(self, lab, x, p: MeshParams, names: tuple):
        self.lab, self.x, self.p, self.names = lab, x, p, names
        self.order = label_order(lab)
        self.dom = domain(p, lab.shape)
        self.order_w = self.dom.wrapped(self.order)  # the labels the morphology sees
        self.done: dict = {}
        self.background = _Background()
        target = x if x is not None else lab
        self.reporter = _ReportBeside(target, self.order, p, self.background)

    def starting(self, name: str):
        """Start the work that runs beside the stage `name` and those after it."""
        if name == GRAPH_BESIDE and "boundary graph" in self.names:
            # the boundary graph depends on the image alone: beside the skeletons
            order_w, p = self.order_w, self.p
            self.background.start("boundary graph", lambda: graph_stage(order_w, p))
        if "report" in self.names:
            self.reporter.starting(name)

    def contour(self):
        self.contour_w = contour_stage(self.order_w)
        return dict(contour=self.dom.tile(self.contour_w))

    def thin_zones(self):
        self.thin_w = thin_stage(self.order_w, self.contour_w, self.p)
        return dict(thin=self.dom.tile_thin(self.thin_w))

    def skeletons(self):
        self.found = skeletons_stage(self.order_w, self.p)
        tile = self.dom.tile
        return dict(skeleton=tile(self.found[0]), skeleton_complement=tile(self.found[1]))

    def boundary_graph(self):
        graph = self.background.result("boundary graph")
        return dict(graph=graph if graph is not None else graph_stage(self.order_w, self.p))

    def remarkable_points(self):
        return dict(remarkable=remarkable_stage(self.done["graph"], self.p, self.found))

    def pslg(self):
        d = self.done
        tile, self.cut = self.dom.pslg(d["graph"], d["remarkable"], self.thin_w, self.p)
        return dict(pslg=tile)

    def interior_points(self):
        d = self.done
        return dict(interior=interior_stage(self.order, d["pslg"], d["thin"], self.p))

    def triangulation(self):
        phase = int(self.order.values[0])  # the label of an image of one label
        return dict(mesh=self.dom.triangulation(self.cut, self.done["interior"], self.p, phase))

    def report(self):
        return self.reporter(self.done["mesh"])

    def result(self, timings: dict) -> MeshResult:
        timings["total"] = sum(timings.values())
        fields = {f: None for f in MeshResult.__dataclass_fields__}
        fields.update(self.done, labels=self.lab, mask=self.x, params=self.p, timings=timings)
        fields["report_timings"] = fields["report_timings"] or {}
        fields["background"] = dict(self.background.seconds)
        return MeshResult(**fields)


def _drive(steps, progress) -> MeshResult:
    while True:
        try:
            stage, fraction = next(steps)
        except StopIteration as stop:
            result = stop.value
            break
        if progress is not None:
            progress(stage, fraction)
    if progress is not None:
        progress("done", 1.0)
    return result


def mesh_labels(
    labels,
    *,
    spacing: float = 10.0,
    interior_spacing: float = 12.0,
    thin_radius: float = 2.0,
    thin_factor: float = 2.0,
    tolerance: float = 0.9,
    k_max: float = 3.0,
    min_angle: float = 28.0,
    connectivity: int = 2,
    avoid_factor: float = 0.8,
    max_depth: float = 4.0,
    smoothing: int = 3,
    seed: int = 0,
    triangulator: str = "triangle",
    periodic: bool = False,
    coarsen: bool = False,
    max_edge: float = 2.0,
    exact_areas: bool = True,
    params: MeshParams | None = None,
    progress: Callable[[str, float], None] | None = None,
    report: bool = True,
    until: str | None = None,
    max_memory: float | None = None,
    voxel_size=None,
) -> MeshResult:
    """Mesh a label image: every label its own region, one conforming mesh.

    The interfaces between labels are chains that end at junctions (corners where three or
    four labels meet, and where an interface meets the image border); each chain is simplified
    once, within the tolerance of the inter-pixel boundary and under 1 px from the contour pixel
    centres of both its labels, and shared by the two regions. A binary mask is the case of two
    labels, and `mesh_image` is this function on it.

    Parameters
    ----------
    labels : (M, N) array_like of int
        Every distinct value is a region, 0 included (the background of an instance
        segmentation is a region like any other); any integers (negative too).
    spacing : float
        λ, the largest geodesic length of a contour segment (px).
    interior_spacing : float
        θ, the repulsion distance of the interior points (px).
    thin_radius : float
        r, radius of the opening that finds thin zones (parts narrower than about 2r).
    thin_factor : float
        f: the contour and the interior points are f times denser in thin zones (the article
        uses 2).
    tolerance : float
        Largest distance from a boundary segment to the inter-pixel boundary and to the contour
        pixel centres it passes (0.75 to 1.5 px; below 1 keeps the Hausdorff distances under 1
        px).
    k_max : float
        Largest ratio of geodesic to Euclidean length of a contour segment.
    min_angle : float
        Quality bound of the triangulation (degrees, at most 33; 0 for none).
    connectivity : {1, 2}
        The rule at two-label saddles: 2, X 8-connected and Xᶜ 4-connected; 1, the opposite.
    avoid_factor : float
        β: interior points stay β × their spacing away from the boundary segments.
    max_depth : float
        Skeleton end points deeper than this (px) are not remarkable.
    smoothing : int
        Rounds of guarded smoothing of the free vertices after triangulation (see
        `triangulate_pslg`). The default 3 raises the median smallest angle by about 4°, past
        45°; 0 keeps the article's point process alone.
    seed : int
        Seed of the hit-and-run walks (same seed, same mesh).
    triangulator : {'triangle', 'cdt'}
        'triangle' (Shewchuk's Triangle, free for non-commercial use only) or 'cdt' (the CDT
        library through pythoncdt, MPL-2.0: free for commercial use). CDT refines by
        circumcentres, which adds more Steiner points than Triangle's off-centres; those the
        quality bound does not need are then removed (as `coarsen` does, but every interior
        point stays), for 0.99–1.08× Triangle's count, in 4–9× its time.
    periodic : bool
        Take the image as one tile of a periodic medium (a representative volume element): the
        morphology wraps around the sides, and the mesh is periodic: every vertex on a side has
        a partner at the same place on the opposite side (``mesh.periodic_pairs``), and each
        label's components are those of the image on the torus.
    coarsen : bool
        After refinement, remove the vertices that the quality bound does not need (interior
        points, Steiner points, and those on interface segments or the border, whose two pieces
        then merge), while every angle stays above `min_angle` and no new edge is longer than 2θ
        (2θ/f in thin zones): 8–14 % fewer triangles with Triangle, 1–6 % with CDT (whose extra
        Steiner points go anyway), the boundary the same set of points (see `triangulate_pslg`).
        It costs about 0.6 s at 2048², so it is off by default; off, every interior point is a
        mesh vertex.
    max_edge : float
        With `coarsen`, the longest edge the coarsening may create, in units of the interior
        spacing θ (divided by f in thin zones): 2 (2θ, the longest edge the point process
        itself makes) by default; larger gives fewer, larger triangles where the quality bound
        allows them, ``float("inf")`` no cap at all. The boundary, the angle bound and every
        fidelity figure are the same whatever its value.
    exact_areas : bool
        Move the interface vertices, each by at most a quarter of a pixel and within every
        fidelity bound, so that each label's mesh area equals its pixel count (chords that cut
        the corners of a staircase otherwise leave a label up to about 1 % short on 1-px lines,
        a few per cent on small labels). On by default; off keeps every vertex on the
        inter-pixel boundary's corners and edge midpoints. A periodic tile keeps its chords.
    params : MeshParams, optional
        All parameters at once, as a base: a keyword above given a value other than its
        default overrides it. `MeshParams` documents each and holds the checks.
    progress : callable, optional
        Called as ``progress(stage, fraction)`` as each stage starts and once with
        ``("done", 1.0)``.
    report : bool
        Attach the fidelity report (per label: topology, adjacency, interfaces, junctions).
    until : str, optional
        Stop after this stage (a name in `STAGES`): the later fields of the result are None.
    max_memory : float, optional
        Bytes the run may plan to use (default: 80 % of this machine's RAM). The peak is
        estimated from the image size and the parameters before any work (see `check_work`);
        above it a ValueError names the image size or the parameter.
    voxel_size : (3,) sequence of float, optional
        For a volume, (dz, dy, dx): the size of a voxel along planes, rows and columns
        (confocal stacks often have dz 3–5× dx). Shapes are measured and meshed in physical
        space (lengths such as `spacing` are in units of the smallest of the three); the
        fidelity bound holds per axis, in voxels. Default (1, 1, 1). Only for 3D input.

    Returns
    -------
    MeshResult
        ``result.mesh.phase`` holds the input's own label value under each triangle.

    Examples
    --------
    >>> import numpy as np, morphomesh
    >>> lab = np.zeros((30, 40), int); lab[5:25, 5:20] = 3; lab[5:25, 20:35] = 7
    >>> result = morphomesh.mesh_labels(lab, seed=0)
    >>> sorted(np.unique(result.mesh.phase).tolist()), result.report.ok
    ([0, 3, 7], True)
    """
    p = explicit_params(params, locals())
    steps = mesh_labels_steps(
        labels, params=p, report=report, until=until, max_memory=max_memory, voxel_size=voxel_size
    )
    return _drive(steps, progress)


def mesh_image(
    mask,
    *,
    threshold: float | str | None = None,
    spacing: float = 10.0,
    interior_spacing: float = 12.0,
    thin_radius: float = 2.0,
    thin_factor: float = 2.0,
    tolerance: float = 0.9,
    k_max: float = 3.0,
    min_angle: float = 28.0,
    connectivity: int = 2,
    avoid_factor: float = 0.8,
    max_depth: float = 4.0,
    smoothing: int = 3,
    seed: int = 0,
    triangulator: str = "triangle",
    periodic: bool = False,
    coarsen: bool = False,
    max_edge: float = 2.0,
    exact_areas: bool = True,
    params: MeshParams | None = None,
    progress: Callable[[str, float], None] | None = None,
    report: bool = True,
    until: str | None = None,
    max_memory: float | None = None,
    voxel_size=None,
) -> MeshResult:
    """Mesh a segmented 2D image: both phases, conforming, faithful to the pixels.

    Parameters
    ----------
    mask : (M, N) array_like
        The segmentation: bool (X = True) or an image of two values (X = the larger). An image
        of more values is refused unless told how to read it: grey values with `threshold`
        (``threshold=0`` merges the labels of a label image into X = label > 0), or each label
        its own region with `mesh_labels`.
    threshold : float or 'otsu', optional
        For a grey image: X = image > threshold ('otsu': Otsu's threshold of the image).
    spacing : float
        λ, the largest geodesic length of a contour segment (px).
    interior_spacing : float
        θ, the repulsion distance of the interior points (px).
    thin_radius : float
        r, radius of the opening that finds thin zones (parts narrower than about 2r).
    thin_factor : float
        f: the contour and the interior points are f times denser in thin zones (the article
        uses 2).
    tolerance : float
        Largest distance from a boundary segment to the inter-pixel boundary and to the contour
        pixel centres it passes (0.75 to 1.5 px; below 1 keeps the Hausdorff distances under 1
        px).
    k_max : float
        Largest ratio of geodesic to Euclidean length of a contour segment.
    min_angle : float
        Quality bound of the triangulation (degrees, at most 33; 0 for none).
    connectivity : {1, 2}
        The rule at two-label saddles: 2, X 8-connected and Xᶜ 4-connected; 1, the opposite.
    avoid_factor : float
        β: interior points stay β × their spacing away from the boundary segments.
    max_depth : float
        Skeleton end points deeper than this (px) are not remarkable.
    smoothing : int
        Rounds of guarded smoothing of the free vertices after triangulation (see
        `triangulate_pslg`). The default 3 raises the median smallest angle by about 4°, past
        45°; 0 keeps the article's point process alone.
    seed : int
        Seed of the hit-and-run walks (same seed, same mesh).
    triangulator : {'triangle', 'cdt'}
        'triangle' (Shewchuk's Triangle, free for non-commercial use only) or 'cdt' (the CDT
        library through pythoncdt, MPL-2.0: free for commercial use). CDT refines by
        circumcentres, which adds more Steiner points than Triangle's off-centres; those the
        quality bound does not need are then removed (as `coarsen` does, but every interior
        point stays), for 0.99–1.08× Triangle's count, in 4–9× its time.
    periodic : bool
        Take the image as one tile of a periodic medium (a representative volume element): the
        morphology wraps around the sides, and the mesh is periodic: every vertex on a side has
        a partner at the same place on the opposite side (``mesh.periodic_pairs``), and each
        label's components are those of the image on the torus.
    coarsen : bool
        After refinement, remove the vertices that the quality bound does not need (interior
        points, Steiner points, and those on interface segments or the border, whose two pieces
        then merge), while every angle stays above `min_angle` and no new edge is longer than 2θ
        (2θ/f in thin zones): 8–14 % fewer triangles with Triangle, 1–6 % with CDT (whose extra
        Steiner points go anyway), the boundary the same set of points (see `triangulate_pslg`).
        It costs about 0.6 s at 2048², so it is off by default; off, every interior point is a
        mesh vertex.
    max_edge : float
        With `coarsen`, the longest edge the coarsening may create, in units of the interior
        spacing θ (divided by f in thin zones): 2 (2θ, the longest edge the point process
        itself makes) by default; larger gives fewer, larger triangles where the quality bound
        allows them, ``float("inf")`` no cap at all. The boundary, the angle bound and every
        fidelity figure are the same whatever its value.
    exact_areas : bool
        Move the interface vertices, each by at most a quarter of a pixel and within every
        fidelity bound, so that each label's mesh area equals its pixel count (chords that cut
        the corners of a staircase otherwise leave a label up to about 1 % short on 1-px lines,
        a few per cent on small labels). On by default; off keeps every vertex on the
        inter-pixel boundary's corners and edge midpoints. A periodic tile keeps its chords.
    params : MeshParams, optional
        All parameters at once, as a base: a keyword above given a value other than its
        default overrides it. `MeshParams` documents each and holds the checks.
    progress : callable, optional
        Called as ``progress(stage, fraction)`` as each stage starts and once with
        ``("done", 1.0)``.
    report : bool
        Attach the fidelity report (checked independently of how the mesh was made).
    until : str, optional
        Stop after this stage (a name in `STAGES`): the later fields of the result are None.
    max_memory : float, optional
        Bytes the run may plan to use (default: 80 % of this machine's RAM). The peak is
        estimated from the image size and the parameters before any work (see `check_work`);
        above it a ValueError names the image size or the parameter.
    voxel_size : (3,) sequence of float, optional
        For a volume, (dz, dy, dx): the size of a voxel along planes, rows and columns
        (confocal stacks often have dz 3–5× dx). Shapes are measured and meshed in physical
        space (lengths such as `spacing` are in units of the smallest of the three); the
        fidelity bound holds per axis, in voxels. Default (1, 1, 1). Only for 3D input.

    Returns
    -------
    MeshResult
        ``result.mesh`` holds points (row, col), triangles and the phase of each triangle;
        ``result.report`` the fidelity report; every intermediate stage is kept.

    Examples
    --------
    >>> import numpy as np, morphomesh
    >>> mask = np.zeros((40, 40), bool); mask[10:30, 8:25] = True
    >>> result = morphomesh.mesh_image(mask, seed=0)
    >>> result.report.topology["match"], result.report.hausdorff_interpixel <= 1
    (True, True)
    """
    p = explicit_params(params, locals())
    steps = mesh_image_steps(
        mask,
        params=p,
        report=report,
        threshold=threshold,
        until=until,
        max_memory=max_memory,
        voxel_size=voxel_size,
    )
    return _drive(steps, progress)
