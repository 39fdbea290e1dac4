"""The parameters of a mesh, in one place: `MeshParams`.

Each field holds its default, its checks (in ``__post_init__``) and, in ``metadata["widget"]``,
the range a form offers for it; its description is the entry of the same name in the
docstring's Attributes (`field_docs` reads them). `mesh_image` and `mesh_labels` spell every
field out as a keyword-only parameter, with the same default and the same description
(written there for `help()`, IDEs and the documentation, which read them without running
code; ``tests/test_pipeline.py`` holds them to this source), and the napari widgets build
their fields from it.
"""

from __future__ import annotations

import inspect
from dataclasses import asdict, dataclass, field, fields, replace

import numpy as np

from ._validate import check_connectivity, check_positive

__all__ = ["MAX_MIN_ANGLE", "MAX_SMOOTHING", "TRIANGULATORS", "MeshParams", "field_docs"]

#: The constrained Delaunay triangulators: Triangle (non-commercial licence) and CDT (MPL-2.0).
TRIANGULATORS = ("triangle", "cdt")
#: The largest quality bound accepted (degrees).
MAX_MIN_ANGLE = 33.0
#: The most rounds of smoothing accepted.
MAX_SMOOTHING = 100


def _spin(least: float, most: float, step: float) -> dict:
    """A field's form range: ``metadata["widget"]``."""
    return {"widget": {"min": least, "max": most, "step": step}}


@dataclass(frozen=True)
class MeshParams:
    """Parameters of `mesh_image` and `mesh_labels` (all lengths in pixels).

    Attributes
    ----------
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
        pixel centres it passes (0.75 to 1.5 px; below 1 keeps the Hausdorff distances under
        1 px).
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
        morphology wraps around the sides, and the mesh is periodic: every vertex on a side
        has a partner at the same place on the opposite side (``mesh.periodic_pairs``), and
        each label's components are those of the image on the torus.
    coarsen : bool
        After refinement, remove the vertices that the quality bound does not need (interior
        points, Steiner points, and those on interface segments or the border, whose two
        pieces then merge), while every angle stays above `min_angle` and no new edge is
        longer than 2θ (2θ/f in thin zones): 8–14 % fewer triangles with Triangle, 1–6 % with
        CDT (whose extra Steiner points go anyway), the boundary the same set of points (see
        `triangulate_pslg`). It costs about 0.6 s at 2048², so it is off by default; off,
        every interior point is a mesh vertex.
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
    """

    spacing: float = field(default=10.0, metadata=_spin(1.0, 1000.0, 0.5))
    interior_spacing: float = field(default=12.0, metadata=_spin(1.0, 1000.0, 0.5))
    thin_radius: float = field(default=2.0, metadata=_spin(0.5, 50.0, 0.5))
    thin_factor: float = field(default=2.0, metadata=_spin(1.0, 100.0, 0.5))
    tolerance: float = field(default=0.9, metadata=_spin(0.75, 1.5, 0.05))
    k_max: float = field(default=3.0, metadata=_spin(1.0, 10.0, 0.5))
    min_angle: float = field(default=28.0, metadata=_spin(0.0, MAX_MIN_ANGLE, 0.5))
    connectivity: int = 2
    avoid_factor: float = field(default=0.8, metadata=_spin(0.05, 10.0, 0.05))
    max_depth: float = field(default=4.0, metadata=_spin(0.5, 50.0, 0.5))
    smoothing: int = field(default=3, metadata=_spin(0, MAX_SMOOTHING, 1))
    seed: int = field(default=0, metadata=_spin(0, 2**31 - 1, 1))
    triangulator: str = "triangle"
    periodic: bool = False
    coarsen: bool = False
    max_edge: float = field(default=2.0, metadata=_spin(0.5, 1000.0, 0.5))
    exact_areas: bool = True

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
        if isinstance(self.max_edge, bool) or not isinstance(
            self.max_edge, int | float | np.number
        ):
            raise TypeError(f"max_edge must be a number, got {type(self.max_edge).__name__}")
        if not (self.max_edge > 0):  # inf allowed: no cap
            raise ValueError(f"max_edge must be > 0 (inf for no cap), got {self.max_edge}")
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
        if self.triangulator not in TRIANGULATORS:
            raise ValueError(
                f"triangulator must be one of {TRIANGULATORS}, got {self.triangulator!r}"
            )

    def to_dict(self) -> dict:
        return asdict(self)


def field_docs(obj=MeshParams, section: str = "Attributes") -> dict[str, tuple[str, str]]:
    """The entries of a numpydoc section of `obj`'s docstring: ``{name: (type, description)}``,
    the description's lines joined by spaces (`MeshParams`' Attributes by default; the
    Parameters of `mesh_image` hold the same for its fields)."""
    lines = inspect.cleandoc(obj.__doc__ or "").splitlines()
    try:
        at = lines.index(section) + 2  # past the title's underline
    except ValueError:
        return {}
    out: dict[str, tuple[str, str]] = {}
    name = None
    for line in lines[at:]:
        if not line.strip():
            continue
        if not line.startswith(" "):
            if " : " not in line:  # the next section's title
                break
            name, kind = line.split(" : ", 1)
            out[name] = (kind, "")
        elif name is not None:
            kind, text = out[name]
            out[name] = (kind, f"{text} {line.strip()}".strip())
    return out


def resolve_params(params: MeshParams | None, kwargs: dict) -> MeshParams:
    """`params` (or the defaults) with the fields of `kwargs` set, checked."""
    p = params if params is not None else MeshParams()
    if not isinstance(p, MeshParams):
        raise TypeError(f"params must be a MeshParams, got {type(p).__name__}")
    if kwargs:
        unknown = sorted(set(kwargs) - {f.name for f in fields(MeshParams)})
        if unknown:
            raise TypeError(f"unknown parameter(s) {unknown}; see MeshParams")
        p = replace(p, **kwargs)
    return p


def explicit_params(params: MeshParams | None, given: dict) -> MeshParams:
    """MeshParams from the keyword parameters of `mesh_image` / `mesh_labels` (`given`, their
    values by name): on `params` (if given) those that differ from the defaults."""
    names = [f.name for f in fields(MeshParams)]
    if params is None:
        return MeshParams(**{f: given[f] for f in names})
    defaults = MeshParams()
    changed = {f: given[f] for f in names if given[f] != getattr(defaults, f)}
    return resolve_params(params, changed)
