"""The stages chained: `mesh_image` and its parameters."""

from __future__ import annotations

import time
from collections.abc import Callable, Generator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ._validate import as_mask, check_connectivity, check_positive
from .contour import ContourLoops, geodesic_loops
from .mesh import Mesh
from .metrics import FidelityReport, fidelity_report
from .morphology import ThinZones, inner_gradient, thin_zones
from .points import InteriorPoints, interior_points
from .pslg import PSLG, build_pslg
from .skeleton import RemarkablePoints, remarkable_points, skeletons
from .triangulate import triangulate_pslg

__all__ = ["STAGES", "MeshParams", "MeshResult", "StageError", "mesh_image", "mesh_image_steps"]

#: The stages in order, as reported to the progress callback.
STAGES = (
    "contour",
    "thin zones",
    "skeletons",
    "loops",
    "remarkable points",
    "pslg",
    "interior points",
    "triangulation",
    "report",
)


def _side_by_side(f, g):
    """``(f(), g())`` in two threads: the two phases' morphology (scipy.ndimage releases the
    GIL), so both cores work."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        fg = pool.submit(g)
        return f(), fg.result()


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
        Quality bound passed to Triangle (degrees; 0 for none).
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
        if not 0.75 <= self.tolerance <= 1.5:
            raise ValueError(f"tolerance must be between 0.75 and 1.5 px, got {self.tolerance}")
        if self.k_max < 1:
            raise ValueError(f"k_max must be >= 1, got {self.k_max}")
        if self.min_angle > 34:
            raise ValueError(f"min_angle must be at most 34 degrees, got {self.min_angle}")
        check_connectivity(self.connectivity)
        if isinstance(self.smoothing, bool) or not isinstance(self.smoothing, int | np.integer):
            raise TypeError(f"smoothing must be an integer, got {type(self.smoothing).__name__}")
        if self.smoothing < 0:
            raise ValueError(f"smoothing must be >= 0, got {self.smoothing}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise TypeError(f"seed must be an integer, got {type(self.seed).__name__}")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class MeshResult:
    """Everything `mesh_image` computed, stage by stage.

    Attributes
    ----------
    mask : (M, N) ndarray of bool
    params : MeshParams
    contour, contour_complement : (M, N) ndarray of bool
        ∂⁻X and ∂⁻(Xᶜ).
    thin, thin_complement : ThinZones
        P(X), P_g and the same for Xᶜ.
    skeleton, skeleton_complement : (M, N) ndarray of bool
        S(X) and S(Xᶜ), thinned within 2 × max_depth + 4 px of the contour (see `skeletons`):
        every end point that can be remarkable lies there.
    loops : ContourLoops
    remarkable : RemarkablePoints
    pslg : PSLG
    interior : InteriorPoints
    mesh : Mesh
    report : FidelityReport or None
    timings : dict
        Seconds per stage.
    """

    mask: np.ndarray
    params: MeshParams
    contour: np.ndarray
    contour_complement: np.ndarray
    thin: ThinZones
    thin_complement: ThinZones
    skeleton: np.ndarray
    skeleton_complement: np.ndarray
    loops: ContourLoops
    remarkable: RemarkablePoints
    pslg: PSLG
    interior: InteriorPoints
    mesh: Mesh
    report: FidelityReport | None
    timings: dict = field(default_factory=dict)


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


def mesh_image_steps(
    mask,
    *,
    params: MeshParams | None = None,
    report: bool = True,
    threshold: float | None = None,
    until: str | None = None,
    **kwargs,
) -> Generator[tuple[str, float], None, MeshResult]:
    """`mesh_image` as a generator: yields ``(stage, fraction)`` before each stage.

    The generator's return value (``StopIteration.value``, or ``result = yield from ...``) is
    the `MeshResult`. It is what a GUI worker thread runs to show progress; run synchronously
    it is `mesh_image`. Bad input raises at the first ``next()``.

    With `until` set to a name in `STAGES`, it stops after that stage: the later fields of the
    result are None. The napari stage widgets use it to show one stage at a time.
    """
    x = as_mask(mask, threshold=threshold)
    p = _resolve_params(params, kwargs)
    if until is not None and until not in STAGES:
        raise ValueError(f"until must be one of {STAGES}, got {until!r}")
    last = STAGES.index(until) if until is not None else len(STAGES) - (0 if report else 1)
    names = (
        STAGES[: last + 1]
        if until is not None
        else tuple(s for s in STAGES if report or s != "report")
    )
    n_stages = len(names)
    conn = p.connectivity
    timings: dict = {}
    done: dict = {}
    clock = [time.perf_counter()]

    def run(name, fn, *a, **kw):
        try:
            out = fn(*a, **kw)
        except (ValueError, TypeError):
            raise
        except Exception as exc:  # name the stage that failed
            raise StageError(f"stage '{name}' failed: {exc}") from exc
        now = time.perf_counter()
        timings[name] = now - clock[0]
        clock[0] = now
        return out

    def stages():
        yield (
            "contour",
            lambda: dict(
                zip(
                    ("contour", "contour_complement"),
                    _side_by_side(lambda: inner_gradient(x), lambda: inner_gradient(~x)),
                    strict=True,
                )
            ),
        )
        yield (
            "thin zones",
            lambda: dict(
                zip(
                    ("thin", "thin_complement"),
                    _side_by_side(
                        lambda: thin_zones(x, p.thin_radius, contour=done["contour"]),
                        lambda: thin_zones(~x, p.thin_radius, contour=done["contour_complement"]),
                    ),
                    strict=True,
                )
            ),
        )
        yield (
            "skeletons",
            lambda: dict(
                zip(
                    ("skeleton", "skeleton_complement"),
                    skeletons(x, band=2 * p.max_depth + 4),
                    strict=True,
                )
            ),
        )
        yield "loops", lambda: dict(loops=geodesic_loops(x, connectivity=conn))
        yield (
            "remarkable points",
            lambda: dict(
                remarkable=remarkable_points(
                    x,
                    connectivity=conn,
                    max_depth=p.max_depth,
                    loops=done["loops"],
                    skeleton_pair=(done["skeleton"], done["skeleton_complement"]),
                )
            ),
        )
        yield (
            "pslg",
            lambda: dict(
                pslg=build_pslg(
                    done["loops"],
                    remarkable=done["remarkable"],
                    thin_contour=done["thin"].contour,
                    thin_contour_complement=done["thin_complement"].contour,
                    spacing=p.spacing,
                    thin_factor=p.thin_factor,
                    tolerance=p.tolerance,
                    k_max=p.k_max,
                )
            ),
        )
        yield (
            "interior points",
            lambda: dict(
                interior=interior_points(
                    x,
                    done["pslg"].vertices,
                    done["pslg"].segments,
                    spacing=p.interior_spacing,
                    thin=done["thin"].region,
                    thin_complement=done["thin_complement"].region,
                    thin_factor=p.thin_factor,
                    avoid_factor=p.avoid_factor,
                    seed=p.seed,
                )
            ),
        )
        yield (
            "triangulation",
            lambda: dict(
                mesh=triangulate_pslg(
                    done["pslg"],
                    done["interior"],
                    min_angle=p.min_angle,
                    default_phase=1 if x.all() else 0,
                    smoothing=p.smoothing,
                )
            ),
        )
        yield "report", lambda: dict(report=fidelity_report(done["mesh"], x, connectivity=conn))

    for k, (name, work) in enumerate(stages()):
        if name not in names:
            continue
        yield name, k / n_stages
        done.update(run(name, work))
    timings["total"] = sum(timings.values())
    fields = {f: None for f in MeshResult.__dataclass_fields__}
    fields.update(done, mask=x, params=p, timings=timings)
    return MeshResult(**fields)


def mesh_image(
    mask,
    *,
    params: MeshParams | None = None,
    progress: Callable[[str, float], None] | None = None,
    report: bool = True,
    threshold: float | None = None,
    **kwargs,
) -> MeshResult:
    """Mesh a segmented 2D image: both phases, conforming, faithful to the pixels.

    Parameters
    ----------
    mask : (M, N) array_like
        The segmentation: bool (X = True), integer labels (X = label > 0: instance labels are
        accepted and merged until labelled meshing comes), or grey values with `threshold`.
    params : MeshParams, optional
        All parameters at once; keyword arguments (``spacing=8``, ``seed=1``, …, the fields of
        `MeshParams`) override them.
    progress : callable, optional
        Called as ``progress(stage, fraction)`` as each stage starts and once with
        ``("done", 1.0)``.
    report : bool
        Attach the fidelity report (it costs about as much as the meshing on large images).
    threshold : float, optional
        For a grey image: X = image > threshold.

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
    steps = mesh_image_steps(mask, params=params, report=report, threshold=threshold, **kwargs)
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
