"""The stages chained: `mesh_image` and its parameters."""

from __future__ import annotations

import time
from collections.abc import Callable, Generator
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ._graph import BoundaryGraph, boundary_graph, label_order
from ._mesh import Mesh
from ._morphology import ThinZones, label_contour, label_thin_zones
from ._points import InteriorPoints, label_interior_points
from ._pslg import PSLG, build_pslg
from ._skeleton import RemarkablePoints, label_remarkable_points, label_skeletons
from ._triangulate import triangulate_pslg
from ._validate import as_labels, as_mask, check_connectivity, check_positive
from .report import SIDE_BY_SIDE_PIXELS, FidelityReport, ImageSide, fidelity_report

__all__ = [
    "STAGES",
    "MeshParams",
    "MeshResult",
    "StageError",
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


#: The largest quality bound accepted (degrees).
MAX_MIN_ANGLE = 33.0
#: The most rounds of smoothing accepted.
MAX_SMOOTHING = 100


@dataclass(frozen=True)
class MeshParams:
    """Parameters of `mesh_image` (all lengths in pixels).

    Attributes
    ----------
    spacing : float
        λ, the largest geodesic length of a contour segment.
    interior_spacing : float
        θ, the repulsion distance of the interior points.
    thin_radius : float
        r, radius of the opening that finds thin zones (parts narrower than about 2r).
    thin_factor : float
        f: contour and interior are f times denser in thin zones (the article uses 2).
    tolerance : float
        Largest distance from a boundary segment to the inter-pixel boundary and to the contour
        pixel centres it passes (0.75 to 1; below 1 keeps the Hausdorff distances under 1 px).
    k_max : float
        Largest ratio of geodesic to Euclidean length of a contour segment.
    min_angle : float
        Quality bound passed to the triangulator (degrees, at most 33; 0 for none).
    connectivity : int
        2: X 8-connected and Xᶜ 4-connected; 1: the opposite.
    avoid_factor : float
        β: interior points stay β × their spacing away from the PSLG.
    max_depth : float
        Skeleton end points farther than this from the boundary are not remarkable.
    smoothing : int
        Rounds of guarded smoothing of the free vertices after triangulation (see
        `triangulate_pslg`). The default 3 raises the median smallest angle by about 4°, past
        45°; 0 keeps the article's point process alone.
    seed : int
        Seed of the hit-and-run walks.
    triangulator : str
        'triangle' (Shewchuk's Triangle, free for non-commercial use only) or 'cdt' (the CDT
        library through pythoncdt, MPL-2.0: free for commercial use). CDT refines by
        circumcentres, which adds more Steiner points than Triangle's off-centres; those the
        quality bound does not need are then removed (as `coarsen` does, but every interior
        point stays), for 0.99–1.08× Triangle's count.
    periodic : bool
        The image is one tile of a periodic medium: objects cut by a side continue on the
        opposite side, and the mesh's opposite sides match vertex for vertex
        (``mesh.periodic_pairs``).
    coarsen : bool
        After refinement, remove the vertices that the quality bound does not need (interior
        points, Steiner points, and those on interface segments or the border, whose two
        pieces then merge), while every angle stays above `min_angle` and no new edge is
        longer than 2θ (2θ/f in thin zones): 8–14 % fewer triangles with Triangle, 1–6 % with
        CDT (whose extra Steiner points go anyway), the boundary the same set of points (see
        `triangulate_pslg`). It costs about 0.6 s at 2048², so it is off by default; off,
        every interior point is a mesh vertex.
    """

    spacing: float = 10.0
    interior_spacing: float = 12.0
    thin_radius: float = 2.0
    thin_factor: float = 2.0
    tolerance: float = 0.9
    k_max: float = 3.0
    min_angle: float = 28.0
    connectivity: int = 2
    avoid_factor: float = 0.8
    max_depth: float = 4.0
    smoothing: int = 3
    seed: int = 0
    triangulator: str = "triangle"
    periodic: bool = False
    coarsen: bool = False

    def __post_init__(self):
        for name in (
            "spacing",
            "interior_spacing",
            "thin_radius",
            "thin_factor",
            "tolerance",
            "k_max",
            "avoid_factor",
            "max_depth",
        ):
            check_positive(getattr(self, name), name)
        check_positive(self.min_angle, "min_angle", allow_zero=True)
        if self.thin_factor < 1:
            raise ValueError(f"thin_factor must be >= 1, got {self.thin_factor}")
        for name, least in (("spacing", 1.0), ("interior_spacing", 1.0)):
            v = getattr(self, name)
            if v < least:
                raise ValueError(
                    f"{name} must be at least {least:g} px (a pixel image has nothing finer; "
                    f"smaller values only cost time and memory), got {v:g}"
                )
            if v / self.thin_factor < 0.5:
                raise ValueError(
                    f"thin_factor={self.thin_factor:g} makes the thin-zone {name} "
                    f"{v / self.thin_factor:.3g} px: keep {name} / thin_factor >= 0.5 px "
                    f"(thin_factor at most {2 * v:g} here)"
                )
        if self.avoid_factor * self.interior_spacing / self.thin_factor < 0.1 * (1 - 1e-9):
            raise ValueError(
                f"avoid_factor={self.avoid_factor:g} keeps interior points only "
                f"{self.avoid_factor * self.interior_spacing / self.thin_factor:.3g} px from the "
                "boundary segments: keep avoid_factor × interior_spacing / thin_factor >= 0.1 px"
            )
        if not 0.75 <= self.tolerance <= 1.5:
            raise ValueError(f"tolerance must be between 0.75 and 1.5 px, got {self.tolerance}")
        if self.k_max < 1:
            raise ValueError(f"k_max must be >= 1, got {self.k_max}")
        if self.min_angle > MAX_MIN_ANGLE:
            raise ValueError(
                f"min_angle must be at most {MAX_MIN_ANGLE:g} degrees, got {self.min_angle}: "
                "closer to Triangle's theoretical limit (about 34 degrees) quality refinement "
                "does not end well (millions of slivers)"
            )
        check_connectivity(self.connectivity)
        if isinstance(self.smoothing, bool) or not isinstance(self.smoothing, int | np.integer):
            raise TypeError(f"smoothing must be an integer, got {type(self.smoothing).__name__}")
        if not 0 <= self.smoothing <= MAX_SMOOTHING:
            raise ValueError(
                f"smoothing must be between 0 and {MAX_SMOOTHING} rounds (more changes nothing "
                f"measurable), got {self.smoothing}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise TypeError(f"seed must be an integer, got {type(self.seed).__name__}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")
        for name in ("periodic", "coarsen"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        from ._triangulate import TRIANGULATORS

        if self.triangulator not in TRIANGULATORS:
            raise ValueError(
                f"triangulator must be one of {TRIANGULATORS}, got {self.triangulator!r}"
            )

    def to_dict(self) -> dict:
        return asdict(self)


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

    @property
    def loops(self) -> BoundaryGraph | None:
        """The boundary graph (closed chains are the article's contour loops)."""
        return self.graph

    def __repr__(self) -> str:
        m = self.mesh
        mesh = f"{m.n_triangles} triangles, {m.n_points} points" if m is not None else "no mesh"
        rep = "" if self.report is None else f", report {'ok' if self.report.ok else 'FAILED'}"
        n = len(np.unique(self.labels)) if self.labels is not None else 0
        return f"MeshResult({self.labels.shape[0]}x{self.labels.shape[1]}, {n} labels, {mesh}{rep})"


class StageError(Exception):
    """A stage of the pipeline failed; the message names it.

    Not a RuntimeError on purpose: Qt worker threads (superqt) take a RuntimeError for a
    deleted widget and drop it silently, and this error must reach the user.
    """


def _resolve_params(params: MeshParams | None, kwargs: dict) -> MeshParams:
    p = params if params is not None else MeshParams()
    if not isinstance(p, MeshParams):
        raise TypeError(f"params must be a MeshParams, got {type(p).__name__}")
    if kwargs:
        unknown = sorted(set(kwargs) - set(MeshParams.__dataclass_fields__))
        if unknown:
            raise TypeError(f"unknown parameter(s) {unknown}; see MeshParams")
        p = replace(p, **kwargs)
    return p


def _explicit_params(params: MeshParams | None, given: dict) -> MeshParams:
    """MeshParams from the keyword parameters of `mesh_image` / `mesh_labels`: on `params`
    (if given) those that differ from the defaults."""
    defaults = MeshParams()
    fields = MeshParams.__dataclass_fields__
    if params is None:
        return MeshParams(**{f: given[f] for f in fields})
    changed = {f: given[f] for f in fields if given[f] != getattr(defaults, f)}
    return _resolve_params(params, changed)


def mesh_image_steps(
    mask,
    *,
    params: MeshParams | None = None,
    report: bool = True,
    threshold: float | str | None = None,
    until: str | None = None,
    max_memory: float | None = None,
    **kwargs,
) -> Generator[tuple[str, float], None, MeshResult]:
    """`mesh_image` as a generator: yields ``(stage, fraction)`` before each stage.

    The generator's return value (``StopIteration.value``, or ``result = yield from ...``) is
    the `MeshResult`. It is what a GUI worker thread runs to show progress; run synchronously
    it is `mesh_image`. Bad input raises at the first ``next()``.

    With `until` set to a name in `STAGES`, it stops after that stage: the later fields of the
    result are None. The napari stage widgets use it to show one stage at a time.
    """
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
    **kwargs,
) -> Generator[tuple[str, float], None, MeshResult]:
    """`mesh_labels` as a generator (see `mesh_image_steps`)."""
    p = _checked(labels, params, kwargs, max_memory)
    lab = as_labels(labels)
    return (yield from _steps(lab, None, p, report, until))


def thin_stage(order, contour, p: MeshParams) -> ThinZones:
    """Stage 'thin zones': P(ℓ) and P_g of every label (article §2.5)."""
    return label_thin_zones(order.ranks, p.thin_radius, contour=contour)


def pslg_stage(graph, remarkable, thin: ThinZones, p: MeshParams) -> PSLG:
    """Stage 'pslg': the chains simplified, remarkable points fixed (article §2.6)."""
    return build_pslg(
        graph,
        remarkable=remarkable,
        thin_contour=thin.contour,
        spacing=p.spacing,
        thin_factor=p.thin_factor,
        tolerance=p.tolerance,
        k_max=p.k_max,
    )


def interior_stage(order, pslg: PSLG, thin: ThinZones, p: MeshParams) -> InteriorPoints:
    """Stage 'interior points': hit-and-run with repulsion in every region (article §2.7)."""
    return label_interior_points(
        order.ranks,
        pslg.vertices,
        pslg.segments,
        values=order.values,
        spacing=p.interior_spacing,
        thin=thin.region,
        thin_factor=p.thin_factor,
        avoid_factor=p.avoid_factor,
        thin_radius=p.thin_radius,
        seed=p.seed,
    )


def triangulation_stage(pslg: PSLG, interior, p: MeshParams, default_phase: int) -> Mesh:
    """Stage 'triangulation': one constrained Delaunay triangulation (article §2.8–2.9)."""
    return triangulate_pslg(
        pslg,
        interior,
        min_angle=p.min_angle,
        default_phase=default_phase,
        smoothing=p.smoothing,
        triangulator=p.triangulator,
        **_coarsening(p),
    )


def _coarsening(p: MeshParams) -> dict:
    """`triangulate_pslg`'s coarsening keywords for `p`: with ``coarsen=True`` every vertex
    the bound does not need may go; with CDT and ``coarsen=False``, the refiner's Steiner
    points only (CDT refines by circumcentres and adds a third more than Triangle: this takes
    those the bound does not need back, and every interior point stays a vertex)."""
    kw = {
        "coarsen_edge": 2.0 * p.interior_spacing,
        "thin_factor": p.thin_factor,
        "coarsen_border": not p.periodic,  # a periodic mesh's sides must match
    }
    if p.coarsen:
        return kw
    if p.triangulator == "cdt":
        return {**kw, "keep_interior": True}
    return {}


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
    if p.periodic:  # the morphology runs on the image wrapped by a margin on every side
        from ._periodic import periodic_margin

        m = periodic_margin(p)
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
    p = _resolve_params(params, kwargs)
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


def _steps(lab, x, p, report, until):
    """The stages of the one code path: a binary mask is the label image 0/1."""
    if until is not None and until not in STAGES:
        raise ValueError(f"until must be one of {STAGES}, got {until!r}")
    names = (
        STAGES[: STAGES.index(until) + 1]
        if until is not None
        else tuple(s for s in STAGES if report or s != "report")
    )
    n_stages = len(names)
    conn = p.connectivity
    order = label_order(lab)
    timings: dict = {}
    done: dict = {}
    clock = [time.perf_counter()]

    def run(name, fn):
        try:
            out = fn()
        except (ValueError, TypeError):
            raise
        except Exception as exc:  # name the stage that failed
            raise StageError(f"stage '{name}' failed: {exc}") from exc
        now = time.perf_counter()
        timings[name] = now - clock[0]
        clock[0] = now
        return out

    # work that runs in background threads while the main thread goes on with other stages
    # (each started where the second core is mostly idle): `background` holds its seconds
    background: dict = {}
    futures: dict = {}

    def start(name, fn):
        from concurrent.futures import ThreadPoolExecutor

        def work():
            t0 = time.perf_counter()
            try:
                return fn()
            finally:
                background[name] = time.perf_counter() - t0

        pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="morphomesh")
        futures[name] = pool.submit(work)
        pool.shutdown(wait=False)

    def fidelity():
        target = x if x is not None else lab
        spent: dict = {}
        f = futures.get(REPORT_IMAGE_SIDE)
        rep = fidelity_report(
            done["mesh"], target, connectivity=conn, min_angle_bound=p.min_angle, order=order,
            image=f.result() if f is not None else None, timings=spent,
        )  # fmt: skip
        return dict(report=rep, report_timings=spent)

    def graph():
        f = futures.get("boundary graph")
        g = f.result() if f is not None else boundary_graph(lab, connectivity=conn, order=order)
        return dict(graph=g)

    def skeletons():
        found = label_skeletons(order, max_depth=p.max_depth)
        done["_found"] = found
        return dict(skeleton=found[0], skeleton_complement=found[1])

    d = done
    if p.periodic:
        table = _periodic_table(lab, order, p, done, fidelity)
    else:
        table = {
            "contour": lambda: dict(contour=label_contour(order.ranks)),
            "thin zones": lambda: dict(thin=thin_stage(order, d["contour"], p)),
            "skeletons": skeletons,
            "boundary graph": graph,
            "remarkable points": lambda: dict(
                remarkable=label_remarkable_points(
                    d["graph"], max_depth=p.max_depth, skeletons_found=d.get("_found")
                )
            ),
            "pslg": lambda: dict(pslg=pslg_stage(d["graph"], d["remarkable"], d["thin"], p)),
            "interior points": lambda: dict(
                interior=interior_stage(order, d["pslg"], d["thin"], p)
            ),
            "triangulation": lambda: dict(
                mesh=triangulation_stage(d["pslg"], d["interior"], p, int(order.values[0]))
            ),
            "report": fidelity,
        }
    from ._accel import image_hint

    overlap = "report" in names and lab.size <= SIDE_BY_SIDE_PIXELS
    for k, name in enumerate(names):
        yield name, k / n_stages
        if name == GRAPH_BESIDE and "boundary graph" in names and not p.periodic:
            # the boundary graph depends on the image alone: beside the skeletons
            start("boundary graph", lambda: boundary_graph(lab, connectivity=conn, order=order))
        if overlap and name == IMAGE_SIDE_FROM:
            start(REPORT_IMAGE_SIDE, lambda: ImageSide(order, conn, periodic=p.periodic))
        with image_hint(lab.size):  # small images: the numpy code, no numba to load
            done.update(run(name, table[name]))
    for k in [k for k in done if k.startswith("_")]:
        done.pop(k)
    timings["total"] = sum(timings.values())
    fields = {f: None for f in MeshResult.__dataclass_fields__}
    fields.update(done, labels=lab, mask=x, params=p, timings=timings)
    fields["report_timings"] = fields["report_timings"] or {}
    fields["background"] = dict(background)
    return MeshResult(**fields)


def periodic_pslg_stage(graph_w, remarkable_w, thin_w: ThinZones, p: MeshParams, shape):
    """Stage 'pslg' of a periodic tile: the chains of the wrapped image (`graph_w`, with its
    remarkable points and thin zones) simplified with the tile's sides as seams, then cut to
    the tile. Returns the tile's PSLG and its `TileCut`."""
    from . import _periodic as per

    m = per.periodic_margin(p)
    lam = min(p.spacing, float(graph_w.n_edges + 2 * (shape[0] + shape[1]) + 2))
    wrapped = build_pslg(
        graph_w,
        remarkable=remarkable_w,
        thin_contour=thin_w.contour,
        spacing=p.spacing,
        thin_factor=p.thin_factor,
        tolerance=p.tolerance,
        k_max=p.k_max,
        seams=per.seams(m, shape),
    )
    return per.periodic_pslg(wrapped, m, shape, border_spacing=2.0 * lam)


def periodic_triangulation_stage(cut, interior, p: MeshParams, default_phase: int) -> Mesh:
    """Stage 'triangulation' of a periodic tile: `triangulation_stage`, with the sides matched
    vertex for vertex (`cut`: the `TileCut` or the tile's PSLG; see `triangulate_periodic`)."""
    from ._periodic import triangulate_periodic

    return triangulate_periodic(
        cut,
        interior,
        triangulate_pslg,
        min_angle=p.min_angle,
        default_phase=default_phase,
        smoothing=p.smoothing,
        triangulator=p.triangulator,
        **_coarsening(p),
    )


def _periodic_table(lab, order, p: MeshParams, d: dict, fidelity):
    """The stages on a periodic tile: the morphology on the image wrapped around its sides,
    the PSLG cut to the tile with matching sides, the interior points and the triangulation on
    the tile (see `_periodic`). The result's contour, thin zones and skeletons are the tile's;
    its graph and remarkable points are those of the wrapped image (coordinates shifted by
    ``result.pslg.stats['periodic_margin']``)."""
    from . import _periodic as per

    m = per.periodic_margin(p)
    shape = lab.shape
    lab_w = per.wrap(lab, m)
    order_w = per.wrapped_order(order, m)

    def contour():
        d["_contour_w"] = label_contour(order_w.ranks)
        return dict(contour=per.crop(d["_contour_w"], m, shape))

    def thin():
        d["_thin_w"] = thin_stage(order_w, d["_contour_w"], p)
        return dict(thin=per.crop_thin(d["_thin_w"], m, shape))

    def skeletons():
        found = label_skeletons(order_w, max_depth=p.max_depth)
        d["_found"] = found
        return dict(
            skeleton=per.crop(found[0], m, shape), skeleton_complement=per.crop(found[1], m, shape)
        )

    def pslg():
        tile, cut = periodic_pslg_stage(d["graph"], d["remarkable"], d["_thin_w"], p, shape)
        d["_cut"] = cut
        return dict(pslg=tile)

    def triangulation():
        return dict(
            mesh=periodic_triangulation_stage(d["_cut"], d["interior"], p, int(order.values[0]))
        )

    return {
        "contour": contour,
        "thin zones": thin,
        "skeletons": skeletons,
        "boundary graph": lambda: dict(
            graph=boundary_graph(lab_w, connectivity=p.connectivity, order=order_w)
        ),
        "remarkable points": lambda: dict(
            remarkable=label_remarkable_points(
                d["graph"], max_depth=p.max_depth, skeletons_found=d.get("_found")
            )
        ),
        "pslg": pslg,
        "interior points": lambda: dict(interior=interior_stage(order, d["pslg"], d["thin"], p)),
        "triangulation": triangulation,
        "report": fidelity,
    }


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
    params: MeshParams | None = None,
    progress: Callable[[str, float], None] | None = None,
    report: bool = True,
    until: str | None = None,
    max_memory: float | None = None,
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
        f: contour and interior points are f times denser in thin zones.
    tolerance : float
        Largest distance from a boundary segment to the inter-pixel boundary (0.75 to 1.5 px).
    k_max : float
        Largest ratio of geodesic to Euclidean length of a contour segment.
    min_angle : float
        Quality bound of the triangulation (degrees, at most 33; 0 for none).
    connectivity : {1, 2}
        The rule at two-label saddles (2: X 8-connected and Xᶜ 4-connected).
    avoid_factor : float
        β: interior points stay β × their spacing away from the boundary segments.
    max_depth : float
        Skeleton end points deeper than this (px) are not remarkable.
    smoothing : int
        Rounds of guarded smoothing of the free vertices after triangulation.
    seed : int
        Seed of the hit-and-run walks (same seed, same mesh).
    triangulator : {'triangle', 'cdt'}
        Shewchuk's Triangle (free for non-commercial use) or CDT (MPL-2.0, free for
        commercial use; its Steiner points that the quality bound does not need are removed
        after refinement: 0.99–1.08× Triangle's count, in 4–9× its time).
    periodic : bool
        Take the image as one tile of a periodic medium (a representative volume element): the
        morphology wraps around the sides, and the mesh is periodic: every vertex on a side
        has a partner at the same place on the opposite side (``mesh.periodic_pairs``), and
        each label's components are those of the image on the torus.
    coarsen : bool
        Remove the vertices the quality bound does not need after refinement (no angle under
        `min_angle`, no new edge over 2θ; the boundary the same set of points, pieces of an
        interface segment merged): 8–14 % fewer triangles with Triangle, 1–6 % with CDT
        (whose extra Steiner points go anyway), for about 0.6 s at 2048². Off by default:
        every interior point is then a vertex.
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
    p = _explicit_params(params, locals())
    steps = mesh_labels_steps(labels, params=p, report=report, until=until, max_memory=max_memory)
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
    params: MeshParams | None = None,
    progress: Callable[[str, float], None] | None = None,
    report: bool = True,
    until: str | None = None,
    max_memory: float | None = None,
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
        f: contour and interior points are f times denser in thin zones.
    tolerance : float
        Largest distance from a boundary segment to the inter-pixel boundary (0.75 to 1.5 px).
    k_max : float
        Largest ratio of geodesic to Euclidean length of a contour segment.
    min_angle : float
        Quality bound of the triangulation (degrees, at most 33; 0 for none).
    connectivity : {1, 2}
        The rule at two-label saddles (2: X 8-connected and Xᶜ 4-connected).
    avoid_factor : float
        β: interior points stay β × their spacing away from the boundary segments.
    max_depth : float
        Skeleton end points deeper than this (px) are not remarkable.
    smoothing : int
        Rounds of guarded smoothing of the free vertices after triangulation.
    seed : int
        Seed of the hit-and-run walks (same seed, same mesh).
    triangulator : {'triangle', 'cdt'}
        Shewchuk's Triangle (free for non-commercial use) or CDT (MPL-2.0, free for
        commercial use; its Steiner points that the quality bound does not need are removed
        after refinement: 0.99–1.08× Triangle's count, in 4–9× its time).
    periodic : bool
        Take the image as one tile of a periodic medium (a representative volume element): the
        morphology wraps around the sides, and the mesh is periodic: every vertex on a side
        has a partner at the same place on the opposite side (``mesh.periodic_pairs``), and
        each label's components are those of the image on the torus.
    coarsen : bool
        Remove the vertices the quality bound does not need after refinement (no angle under
        `min_angle`, no new edge over 2θ; the boundary the same set of points, pieces of an
        interface segment merged): 8–14 % fewer triangles with Triangle, 1–6 % with CDT
        (whose extra Steiner points go anyway), for about 0.6 s at 2048². Off by default:
        every interior point is then a vertex.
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
    p = _explicit_params(params, locals())
    steps = mesh_image_steps(
        mask, params=p, report=report, threshold=threshold, until=until, max_memory=max_memory
    )
    return _drive(steps, progress)
