"""`fidelity_report`: the checks of a mesh against its image, flat or on the torus."""

from __future__ import annotations

import numpy as np

from .._labels import label_order
from .._mesh import Mesh
from .._validate import check_connectivity
from ._executor import Timer, executor
from ._flat import FlatChecks
from ._image_side import ImageSide
from ._mesh_side import MeshSide
from ._topology import as_label_image
from ._torus import TorusChecks
from ._value import FidelityReport

__all__ = ["fidelity_report"]


def fidelity_report(
    mesh: Mesh,
    labels,
    *,
    connectivity: int = 2,
    sample_step: float | None = None,
    timings: dict | None = None,
    min_angle_bound: float | None = None,
    order=None,
    image: ImageSide | None = None,
) -> FidelityReport:
    """Measure a mesh against the label image (or binary mask) it was made from.

    Every figure is computed from the mesh and the image alone, so it can be checked on any
    mesh, however it was made.

    Parameters
    ----------
    mesh : Mesh
    labels : (M, N) array_like of int or bool
        The labels (a boolean mask is the labels 0 = Xᶜ and 1 = X).
    connectivity : {1, 2}
        The saddle rule the mesh follows (see `boundary_graph`).
    sample_step : float, optional
        Sampling step h along curves for the Hausdorff distances (default 0.02 px). Distances
        are exact point-to-segment distances; the reported values are upper bounds within h/2.
    min_angle_bound : float, optional
        The quality bound the mesh was made with: ``min_angle`` then also counts the triangles
        under it and those whose smallest angle lies between two constrained edges (an angle of
        the PSLG itself, at a junction or a sharp corner, which no refinement can remove).
    order : LabelOrder, optional
        ``label_order(labels)``, if already computed (it depends on the image alone).
    image : ImageSide, optional
        ``ImageSide(order, connectivity)``, if already computed (it depends on the image
        alone, and is used only if made from the same ``order.ranks`` array and rule).
    timings : dict, optional
        Filled with the seconds each check took (checks run side by side in threads, so they
        may add up to more than the wall time).

    Returns
    -------
    FidelityReport
        Per interface (pair of labels a|b): ``hausdorff_interpixel`` between the mesh's
        edges between a and b and the inter-pixel boundary between them; ``hausdorff_contour``
        between those edges and the centres of the contour pixels of a along b and of b along a
        (the article's definition, for both labels). The top-level figures are the worst over
        interfaces. ``topology``: components and holes of every label in the image and in the
        mesh, and whether every image component maps to exactly one mesh component of its label
        and back. ``adjacency``: which labels touch which, image vs mesh. ``junctions``: image
        junctions vs mesh vertices where three labels (or two on the border) meet.
        ``conformity``: area, manifold edges, orientation, and no degenerate triangle (smallest
        angle under 0.01° or area under 1e-6 px²: what a solver cannot invert).
        ``pixel_disagreement``: fraction of pixel centres not covered by a triangle of their own
        label.

    References
    ----------
    N'Guyen, Kanit & Imad, Computation 2025, 13(2), 52, §3 (the Hausdorff distance to the
    contour pixel centres) and §4 (topology and quality of the meshes).

    Examples
    --------
    >>> import numpy as np, morphomesh
    >>> mask = np.zeros((30, 30), bool); mask[8:22, 6:20] = True
    >>> mesh = morphomesh.mesh_image(mask, report=False, seed=0).mesh
    >>> rep = morphomesh.fidelity_report(mesh, mask)
    >>> rep.ok, rep.topology["match"], rep.hausdorff_interpixel <= 1.0
    (True, True, True)
    >>> rep.checks["conforming"]
    True
    """
    conn = check_connectivity(connectivity)
    lab = as_label_image(labels)
    if tuple(mesh.shape) != lab.shape:
        raise ValueError(f"mesh shape {tuple(mesh.shape)} differs from image shape {lab.shape}")
    h = 0.02 if sample_step is None else float(sample_step)
    timed = Timer(timings if timings is not None else {})
    if order is None or tuple(order.ranks.shape) != lab.shape:
        order = label_order(lab)
    periodic = getattr(mesh, "periodic_pairs", None) is not None
    checks_of = TorusChecks if periodic else FlatChecks
    ready = image is not None and image.matches(order, conn, periodic)
    with executor(lab.size) as pool:
        # the image's figures, while the mesh's first ones are computed
        f_image = None if ready else pool.submit(ImageSide, order, conn, periodic=periodic)
        m = MeshSide(mesh, order, pool, timed, min_angle_bound)
        image = image if ready else f_image.result()
        checks = checks_of(m, image, lab, conn, h)
        timed.add(image.timings)
        m.measure(image)
        f_pixels = pool.submit(checks.pixels)
        checks.beside_pixels()
        pixels = f_pixels.result()
    return _report(m, checks.result(pixels), pixels[0], h)


def _report(m: MeshSide, found: dict, own: np.ndarray, h: float) -> FidelityReport:
    """The report of the figures `found` by the flat or the torus checks."""
    mesh = m.mesh
    H, W = mesh.shape
    interfaces = found["interfaces"]
    hd_i = max((v["hausdorff_interpixel"] for v in interfaces.values()), default=0.0)
    hd_c = max((v["hausdorff_contour"] for v in interfaces.values()), default=0.0)
    pixel_disagreement = float((~own).mean())
    checks = {
        "hausdorff_contour_below_1px": hd_c < 1.0,
        "hausdorff_interpixel_at_most_1px": hd_i <= 1.0,
        "topology_kept": found["topology"]["match"],
        "adjacency_kept": found["adjacency"]["match"],
        "junctions_within_1px": found["junctions"]["match"],
        "conforming": m.conformity["ok"],
        "pixel_disagreement_at_most_0.5%": pixel_disagreement <= 0.005,
    }
    if found["periodic"] is not None:
        checks["periodic_sides_match"] = found["periodic"]["match"]
    if "below_bound_unexplained" in m.min_angle:  # a bound was asked for
        checks["angles_under_bound_explained"] = m.min_angle["below_bound_unexplained"] == 0
    return FidelityReport(
        shape=(H, W),
        n_points=int(mesh.n_points),
        n_triangles=int(mesh.n_triangles),
        triangles_per_pixel=mesh.n_triangles / (H * W),
        min_angle=m.min_angle,
        radius_ratio=m.radius_ratio,
        area=m.area,
        hausdorff_contour=float(hd_c),
        hausdorff_interpixel=float(hd_i),
        topology=found["topology"],
        conformity=m.conformity,
        pixel_disagreement=pixel_disagreement,
        sample_step=float(h),
        checks=checks,
        interfaces=interfaces,
        adjacency=found["adjacency"],
        junctions=found["junctions"],
        n_labels=int(m.L),
        pixels_in_other_label=int(np.count_nonzero(~own)),
        periodic=found["periodic"],
    )
