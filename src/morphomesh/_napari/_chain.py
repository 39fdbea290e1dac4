"""The stage chain: each stage a function of the previous stage's layers.

remarkable points (Points) ──► PSLG (Shapes) ──► interior points (Points) ──► mesh (Surface)
        ▲                        ▲   ▲                 ▲                          ▲
   segmentation ─────────────────┘   └── segmentation ─┘       PSLG + interior ───┘

Every function here is a generator that yields the name of each step (for a progress bar) and
returns ``(layer_data_tuples, message)``; it takes arrays and core objects already read from
the layers (on the GUI thread, see `_widgets`) and imports neither napari nor Qt, so it runs in a
worker thread or, driven to the end, synchronously in a test. The core does the work: each
function wires the same public stage functions, with the same arguments, as
`morphomesh.mesh_labels_steps`, so unedited layers give `mesh_image`'s mesh exactly.

The parameters travel in the layers' metadata (`_convert.chain_metadata`): each stage sets its
own fields (`_convert.STAGE_FIELDS`) and takes the others from its input layer, so a tolerance
set in the PSLG stage reaches the triangulation.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import _stages as st
from .._labels import label_contour, label_order
from .._morphology import inner_gradient, outer_gradient
from .._params import MeshParams
from .._pipeline import mesh_image_steps, mesh_labels_steps
from .._skeleton import skeleton
from . import _convert as cv

#: Steps yielded by each stage, for a determinate progress bar.
N_STEPS = {
    "contour": 1,
    "thin zones": 2,
    "skeletons": 3,
    "remarkable points": 5,
    "pslg": 4,
    "interior points": 3,
    "triangulation": 1,
    "surface": 3,
    "volume interior points": 3,
    "tetrahedra": 2,
}


def params_from(info: dict | None) -> MeshParams:
    """The parameters a chain layer carries (the defaults for a layer made by hand)."""
    if info is None:
        return MeshParams()
    fields = MeshParams.__dataclass_fields__
    return MeshParams(**{k: v for k, v in info.get("params", {}).items() if k in fields})


def stage_params(upstream: MeshParams, stage: str, values: dict) -> MeshParams:
    """`upstream` with the fields of `stage` set to `values` (checked by `MeshParams`)."""
    unknown = set(values) - set(cv.STAGE_FIELDS[stage])
    if unknown:
        raise TypeError(f"stage '{stage}' does not set {sorted(unknown)}")
    return replace(upstream, **values)


def _morphology(lab, p: MeshParams):
    """The domain of the segmentation `lab` (the image, or a periodic tile's wrapped image),
    its label order, the order the morphology sees and the thin zones there, as
    `mesh_labels` computes them."""
    dom = st.domain(p, np.shape(lab))
    order = label_order(lab)
    order_w = dom.wrapped(order)
    return dom, order, order_w, st.thin_stage(order_w, st.contour_stage(order_w), p)


def _labels(data, is_labels):
    return data if is_labels else np.asarray(data).astype(np.int64)


def _core_until(data, is_labels, until, params: MeshParams):
    """The core pipeline up to `until`, yielding its stage names; returns the `MeshResult`."""
    steps = (mesh_labels_steps if is_labels else mesh_image_steps)(
        data, until=until, report=False, **params.to_dict()
    )
    return (yield from _stage_names(steps))


def _stage_names(steps):
    """A pipeline generator (yielding ``(stage, fraction)``) as a chain stage's: yields the
    stage names, returns its value."""
    while True:
        try:
            stage, _ = next(steps)
        except StopIteration as stop:
            return stop.value
        yield stage


def contour_stage(data, is_labels, *, footprint: str, base, meta):
    """Segmentation → the contour of every label (Labels layer); display only. A volume's
    contour voxels are those with another label among their 6 (or 26) neighbours."""
    yield "contour"
    if np.ndim(data) == 3:
        contour = volume_contour(data, is_labels, footprint)
    elif is_labels and footprint == "cross":
        contour = label_contour(data)
    elif is_labels:  # 3x3: a pixel with another label among its eight neighbours
        from scipy import ndimage as ndi

        contour = ndi.minimum_filter(data, 3, mode="nearest") != ndi.maximum_filter(
            data, 3, mode="nearest"
        )
    else:
        contour = inner_gradient(data, footprint=footprint) | outer_gradient(
            data, footprint=footprint
        )
    return [cv.contour_tuple(contour, data, base, meta)], ""


def thin_zones_stage(data, is_labels, *, radius: float, base, meta, voxel_size=None):
    """Segmentation → thin zones (Labels layer); display only (a volume: in physical units)."""
    if np.ndim(data) == 3:
        return (yield from volume_thin_zones_stage(
            data, is_labels, radius=radius, voxel_size=voxel_size, base=base, meta=meta
        ))  # fmt: skip
    res = yield from _core_until(data, is_labels, "thin zones", MeshParams(thin_radius=radius))
    return [cv.thin_tuple(res.thin, base, meta)], ""


def skeletons_stage(data, is_labels, *, base, meta):
    """Segmentation → skeletons (Labels layer): of the whole image for two labels, in the
    band near the boundaries (as the pipeline uses them) for more."""
    values = np.unique(data) if is_labels else None
    if is_labels and len(values) == 2:  # two labels: the higher is X
        data, is_labels = data == values[1], False
    if is_labels:
        res = yield from _core_until(data, True, "skeletons", MeshParams())
        return [cv.skeleton_tuple(res.skeleton, res.skeleton_complement, base, meta)], ""
    yield "skeletons"
    return [cv.skeleton_tuple(skeleton(data), skeleton(~data), base, meta)], ""


def remarkable_stage(data, is_labels, *, params: MeshParams, base, meta, segmentation):
    """Segmentation → remarkable points (the core pipeline up to that stage)."""
    res = yield from _core_until(data, is_labels, "remarkable points", params)
    # found on the image the morphology saw (a periodic tile's wrapped image): the tile's
    margin = st.domain(params, np.shape(data)).margin
    res = replace(res, remarkable=cv.tile_remarkable(res.remarkable, margin, np.shape(data)))
    chain = cv.chain_metadata(
        "remarkable points", params.to_dict(), segmentation, {"segmentation": segmentation["layer"]}
    )
    n = len(res.remarkable)
    return [cv.remarkable_tuple(res.remarkable, base, meta, chain=chain)], f"{n} remarkable points"


def pslg_stage(
    data,
    is_labels,
    points,
    features,
    *,
    params: MeshParams,
    base,
    meta,
    segmentation,
    sources,
    edited=(),
):
    """Segmentation + remarkable points (as edited) → the PSLG.

    The boundary graph and the thin zones are computed again from the segmentation (cheap);
    the remarkable points are the layer's (`_convert.remarkable_from_points`).
    """
    lab = _labels(data, is_labels)
    yield "contour"
    dom, _, order_w, thin_w = _morphology(lab, params)
    yield "boundary graph"
    graph = st.graph_stage(order_w, params)  # periodic: the chains of the wrapped image
    points, features = cv.shifted_points(points, features, dom.margin)
    yield "remarkable points"
    rem, info = cv.remarkable_from_points(points, features, graph)
    yield "pslg"
    pslg, _ = dom.pslg(graph, rem, thin_w, params)
    chain = cv.chain_metadata("pslg", params.to_dict(), segmentation, sources, edited)
    chain["remarkable"] = info
    msg = f"PSLG: {len(pslg.vertices)} vertices, {len(pslg.segments)} segments"
    changes = [f"{info[k]} {k}" for k in ("snapped", "dropped", "merged") if info[k]]
    if changes:
        msg += "; remarkable points: " + ", ".join(changes)
    return [
        *cv.pslg_tuples(pslg, base, meta, chain=chain),
        cv.junction_tuple(pslg, base, meta),
    ], msg


def interior_stage(
    data, is_labels, pslg, *, params: MeshParams, base, meta, segmentation, sources, edited=()
):
    """Segmentation + PSLG (as edited) → interior points of every region."""
    if tuple(pslg.shape) != tuple(np.shape(data)):
        raise ValueError(
            f"the PSLG is of a {pslg.shape[0]}x{pslg.shape[1]} image but the segmentation "
            f"'{sources['segmentation']}' is {np.shape(data)[0]}x{np.shape(data)[1]}"
        )
    lab = _labels(data, is_labels)
    yield "contour"
    dom, order, _, thin_w = _morphology(lab, params)
    thin = dom.tile_thin(thin_w)  # periodic: the thin zones of the wrapped image, on the tile
    yield "thin zones"
    yield "interior points"
    interior = st.interior_stage(order, pslg, thin, params)
    chain = cv.chain_metadata("interior points", params.to_dict(), segmentation, sources, edited)
    chain["pslg_key"] = cv.fingerprint(pslg.vertices)
    return [cv.interior_tuple(interior, base, meta, chain=chain)], (
        f"{len(interior)} interior points"
    )


def triangulation_stage(
    pslg,
    interior,
    *,
    params: MeshParams,
    base,
    meta,
    segmentation,
    sources,
    edited=(),
    colours=None,
):
    """PSLG (as edited) + interior points (as edited) → the mesh."""
    yield "triangulation"
    dom = st.domain(params, pslg.shape)  # periodic: the sides matched vertex for vertex
    mesh = dom.triangulation(pslg, interior, params, int(pslg.values[0]))
    chain = cv.chain_metadata("triangulation", params.to_dict(), segmentation, sources, edited)
    chain["pslg_key"] = cv.fingerprint(pslg.vertices)
    msg = f"mesh: {mesh.n_triangles} triangles, {mesh.n_points} points"
    if chain["edited"]:
        msg += " (edited by hand: " + ", ".join(chain["edited"]) + ")"
    return [cv.mesh_surface_tuple(mesh, base, meta, colours, chain=chain)], msg


def run(gen):
    """Drive a stage generator to the end on this thread: its ``(tuples, message)``."""
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value


# --- volumes: the stages that make sense in 3D ---------------------------------------------
#
# segmentation ──► surface (Surface) ─────────────────┐
#      │                                              ├──► tetrahedra (Surface of the mesh)
#      └─────────► interior points (Points, 3D) ──────┘
#
# The contour and thin zones stages take a volume as they take an image. Skeletons and
# remarkable points are the planar method's: a volume's features are its junction curves,
# which the surface stage shows.


def _volume_data(data, is_labels):
    """A checked 3D segmentation as the volume stages take it (a mask as 0/1)."""
    return np.asarray(data) if is_labels else np.asarray(data).astype(np.uint8)


def _volume_until(data, is_labels, until, params: MeshParams, voxel_size):
    """The volume stages up to `until`, yielding their names; returns their fields."""
    from .._volume import volume_steps

    steps = volume_steps(
        _volume_data(data, is_labels), params, voxel_size, report=False, until=until
    )
    return (yield from _stage_names(steps))


def volume_contour(data, is_labels, footprint: str) -> np.ndarray:
    """The contour voxels of a volume: a voxel with another label (or, binary, the other
    phase) among its 6 face neighbours (``cross``) or its 26 (``square``)."""
    from scipy import ndimage as ndi

    structure = ndi.generate_binary_structure(3, 1 if footprint == "cross" else 3)
    lab = np.asarray(data if is_labels else np.asarray(data, bool).astype(np.uint8))
    lo = ndi.minimum_filter(lab, footprint=structure, mode="nearest")
    hi = ndi.maximum_filter(lab, footprint=structure, mode="nearest")
    return lo != hi


def volume_thin_zones_stage(data, is_labels, *, radius: float, voxel_size, base, meta):
    """A volume → its thin zones (Labels layer, 1): P(ℓ) of every label, in physical units."""
    from .._volume._pipeline import check_voxel_size
    from .._volume._points import volume_thin_zones

    yield "contour"
    vs = np.asarray(check_voxel_size(voxel_size))
    order = label_order(_volume_data(data, is_labels))
    yield "thin zones"
    thin = volume_thin_zones(order.ranks, float(radius) * vs.min(), vs)
    return [cv.volume_thin_tuple(thin, base, meta)], f"{int(thin.sum())} voxels in thin zones"


def surface_stage(data, is_labels, *, params: MeshParams, voxel_size, base, meta, segmentation,
                  colours=None):  # fmt: skip
    """A volume → its certified simplified surface: the interfaces (Surface), the junction
    curves (Vectors) and points; the `Surface` and what the tetrahedra stage needs are in the
    Surface layer's metadata."""
    out = yield from _volume_until(data, is_labels, "simplification", params, voxel_size)
    from .._volume import rank_values

    surf = out["surface"]
    values = rank_values(out["order"], out["rule"])
    chain = cv.chain_metadata(
        "surface", params.to_dict(), segmentation, {"segmentation": segmentation["layer"]}
    )
    state = {
        "surface": surf,
        "values": values,
        "rule": out["rule"],
        "fine": out["fine"],
        "shape": tuple(int(v) for v in np.shape(data)),
        "voxel_size": tuple(float(v) for v in voxel_size),
        "colours": colours,
    }
    tuples = cv.surface_tuples(surf, values, np.shape(data), voxel_size, base, meta, chain, state)
    if not surf.n_triangles or not np.any(surf.patch_side[surf.patch] < 0):
        return tuples, "surface: one label, no interface (the box sides only)"
    return tuples, (
        f"surface: {surf.n_triangles} triangles ({out['fine'].n_triangles} voxel-face "
        f"triangles), {len(surf.coords)} vertices"
    )


def volume_interior_stage(data, is_labels, *, params: MeshParams, voxel_size, base, meta,
                          segmentation):  # fmt: skip
    """A volume → interior points of every label (Points, 3D), as the pipeline places them."""
    from .._volume import interior_points_of

    yield "contour"
    order = label_order(_volume_data(data, is_labels))
    yield "thin zones"
    yield "interior points"
    points, _ = interior_points_of(order.ranks, params, voxel_size)
    chain = cv.chain_metadata(
        "volume interior points", params.to_dict(), segmentation,
        {"segmentation": segmentation["layer"]},
    )  # fmt: skip
    label = order.values[points.rank]
    return [cv.volume_interior_tuple(points.points, label, points.thin, base, meta, chain)], (
        f"{len(points)} interior points"
    )


def tetrahedra_stage(state: dict, interior, *, params: MeshParams, base, meta, segmentation,
                     sources, edited=(), colours=None, report: bool = True):  # fmt: skip
    """The surface (from the surface stage's layer) + interior points (as edited) → the
    tetrahedral mesh, with its fidelity report when `report`."""
    from .._volume import tetrahedra_of
    from .._volume._report import volume_report

    yield "tetrahedra"
    shape = state["shape"]
    points = cv.volume_points_inside(interior, shape)
    try:
        mesh = tetrahedra_of(
            state["surface"], points, state["values"], shape, state["voxel_size"],
            fine_triangles=state["fine"].n_triangles,
        )  # fmt: skip
    except RuntimeError as exc:  # TetGen refused the points with the surface
        hint = (
            "; an interior point edited by hand may lie on the surface or on a surface vertex: "
            "move it into a label"
            if "interior points" in edited
            else ""
        )
        raise ValueError(f"the tetrahedra stage failed: {exc}{hint}") from None
    msg = f"mesh: {mesh.n_tetrahedra} tetrahedra, {mesh.n_points} points"
    if report:
        yield "report"
        rep = volume_report(mesh, state["rule"], state["fine"], state["values"])
        mesh.info["report"] = rep
        msg += "; report " + ("ok" if rep.ok else "FAILED: " + rep.summary().splitlines()[0])
    chain = cv.chain_metadata("tetrahedra", params.to_dict(), segmentation, sources, edited)
    if chain["edited"]:
        msg += " (edited by hand: " + ", ".join(chain["edited"]) + ")"
    return cv.volume_mesh_tuples(mesh, base, meta, colours, chain), msg
