"""Converters between napari layers and the core's arrays, and layer-data tuples of each stage.

Nothing here imports napari or Qt: layers are read through their attributes (``data``,
``scale``, ``translate``, ``name``) and results are returned as plain ``(data, meta, type)``
tuples, so these functions are tested without a viewer.

The layers of the stage chain carry ``metadata["morphomesh"]`` (see `chain_metadata`): the
stage, the parameters used so far, how the segmentation was read, and what the next stage needs
that the layer data cannot hold (the PSLG's topology). The readers (`remarkable_from_points`,
`pslg_from_shapes`, `interior_from_points`) turn a possibly hand-edited layer back into the
core's input.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace

import numpy as np

from .._mesh import VolumeMesh
from .._skeleton import KIND_NAMES, RemarkablePoints
from .._validate import as_labels, as_mask

#: The two ways to read a Labels layer.
EACH_LABEL, FOREGROUND = "each label", "foreground vs background"

#: Colours of the remarkable point kinds, as in the article's Figure 4.
KIND_COLOURS = {"convexity": "red", "concavity": "green", "cusp": "blue"}
#: Colours of the phases in the mesh layer (RGBA): Xᶜ grey-blue, X orange.
PHASE_COLOURS = np.array([[0.70, 0.76, 0.85, 1.0], [0.96, 0.60, 0.35, 1.0]])
#: Above this many triangles the mesh is not offered as a Shapes layer (too slow to draw).
MAX_SHAPES_TRIANGLES = 5000


def layer_meta(layer) -> dict:
    """Scale and translate of the layer's last two axes, for layers drawn over it."""
    scale = tuple(float(v) for v in np.asarray(layer.scale)[-2:])
    translate = tuple(float(v) for v in np.asarray(layer.translate)[-2:])
    return {"scale": scale, "translate": translate}


def mask_from_layer(layer, *, threshold: float | None = None, volume: bool = False) -> np.ndarray:
    """X from a Labels layer (label > 0) or an Image layer (binary, or grey with a threshold).

    Parameters
    ----------
    layer : napari.layers.Labels or napari.layers.Image
    threshold : float, optional
        For a grey Image layer: X = data > threshold. ``None`` uses Otsu's threshold.

    Raises
    ------
    ValueError
        The layer is not 2D, or is neither a Labels nor an Image layer.
    """
    kind = type(layer).__name__
    if kind not in ("Labels", "Image"):
        raise ValueError(
            f"layer '{layer.name}' is a {kind} layer: choose a Labels layer (a segmentation) "
            "or an Image layer with a threshold"
        )
    data = np.asarray(layer.data)
    if getattr(layer, "rgb", False):
        raise ValueError(f"layer '{layer.name}' is an RGB image: convert it to grey first")
    if data.ndim != 2 and not (volume and data.ndim == 3):
        hint = (
            "morphomesh meshes 2D images and 3D volumes (Mesh segmentation)"
            if volume
            else "this stage is the planar method's: pick one plane, or mesh the stack as a "
            "volume with Mesh segmentation or the volume stages (surface, interior points, "
            "tetrahedra)"
        )
        raise ValueError(
            f"layer '{layer.name}' has {data.ndim} dimensions (shape {data.shape}); {hint}"
        )
    ndim = data.ndim
    if kind == "Labels" or data.dtype == bool:  # told: a Labels layer's mask is label > 0
        return as_mask(
            data,
            name=f"layer '{layer.name}'",
            threshold=0 if kind == "Labels" else None,
            ndim=ndim,
        )
    values = np.unique(data)
    if values.size <= 2 and np.all(np.isin(values, (0, 1))):
        return data > 0
    return as_mask(
        data,
        name=f"layer '{layer.name}'",
        threshold="otsu" if threshold is None else threshold,
        ndim=ndim,
    )


def segmentation_from_layer(
    layer, *, mode: str = EACH_LABEL, threshold: float | None = None, volume: bool = False
):
    """The array to mesh and whether it is a label image.

    A Labels layer is labels: with `mode` ``"each label"`` (the default) every label is its own
    region (`mesh_labels`); with ``"foreground vs background"`` it is the mask label > 0. An
    Image layer is a mask (binary, or grey with a threshold; see `mask_from_layer`).

    Returns
    -------
    data : (M, N) ndarray (int64 labels or bool mask)
    is_labels : bool
    """
    if mode not in (EACH_LABEL, FOREGROUND):
        raise ValueError(f"mode must be {EACH_LABEL!r} or {FOREGROUND!r}, got {mode!r}")
    if type(layer).__name__ == "Labels" and mode == EACH_LABEL:
        mask_from_layer(layer, volume=volume)  # the same checks (2D, kind) and messages
        data = np.asarray(layer.data)
        return as_labels(data, name=f"layer '{layer.name}'", ndim=data.ndim), True
    return mask_from_layer(layer, threshold=threshold, volume=volume), False


def voxel_size_of(layer) -> tuple[float, float, float]:
    """(dz, dy, dx): a 3D layer's scale, the size of its voxels in world units."""
    return tuple(float(v) for v in np.asarray(layer.scale)[-3:])


def volume_surface_tuple(mesh, base: str, meta: dict, colours=None):
    """A `VolumeMesh`'s interfaces as a Surface layer (voxel coordinates (plane, row, col)):
    each triangle in the colour of the label on its higher-value side, the values that label.
    The `VolumeMesh` is in the metadata (``morphomesh_mesh``), for the writer."""
    inner = _drawn_faces(mesh)
    top = np.asarray(mesh.face_phase)[inner].max(axis=1)
    return _triangle_surface(
        mesh.points, mesh.faces[inner], top, colours, base, meta, 0.9, {"morphomesh_mesh": mesh}
    )


def _drawn_faces(mesh) -> np.ndarray:
    """The faces a volume's Surface layer draws: its interfaces, or its box sides when it has
    none (one label fills the box; napari cannot draw an empty Surface)."""
    kind = np.asarray(mesh.face_kind)
    inner = np.flatnonzero(kind == 0)
    return inner if len(inner) else np.flatnonzero(kind == 1)


def _triangle_surface(points, tri, labels, colours, base: str, meta: dict, opacity, metadata):
    """A Surface layer tuple of triangles `tri`, each vertex repeated per triangle so each
    triangle takes the colour of its label (`labels`, also the values), with a wireframe."""
    T = len(tri)
    dim = np.shape(points)[1]
    verts = np.asarray(points, np.float64)[np.asarray(tri, np.int64).reshape(-1, 3)].reshape(
        3 * T, dim
    )
    faces = np.arange(3 * T, dtype=np.int64).reshape(T, 3)
    values = np.repeat(np.asarray(labels, np.float64), 3)
    rgba = np.repeat(_value_colours(labels, colours), 3, axis=0).reshape(-1, 4)
    style = {"vertex_colors": rgba, "opacity": opacity, "metadata": metadata}
    wire = {"visible": True, "color": "black", "width": 0.5}
    return ((verts, faces, values), _meta(base, "mesh", meta, wireframe=wire, **style), "surface")


def volume_tuples(result, base: str, layer, colours=None) -> list:
    """The layers of a volume's mesh in the stack's world frame (its scale and translate): the
    interfaces (`volume_surface_tuple`) and the interior points."""
    meta = {
        "scale": tuple(float(v) for v in np.asarray(layer.scale)[-3:]),
        "translate": tuple(float(v) for v in np.asarray(layer.translate)[-3:]),
    }
    out = [volume_surface_tuple(result.mesh, base, meta, colours)]
    out += junction_tuples(result.mesh, base, meta)
    interior = getattr(result.interior, "points", None)
    if interior is not None and len(interior):
        out.append(
            (
                np.asarray(interior, np.float64),
                _meta(base, "interior points", meta, size=0.6, face_color="#2a9d8f"),
                "points",
            )
        )
    return out


def junction_tuples(mesh, base: str, meta: dict) -> list:
    """The junction curves of a `VolumeMesh` (`VolumeMesh.junction_edges`) as a Vectors layer,
    one vector per edge, and their junction points (where curves end or branch: not two curve
    edges) as Points; none if the labels meet nowhere in threes and no interface reaches a
    side."""
    edges = mesh.junction_edges()
    if not len(edges):
        return []
    p = np.asarray(mesh.points, np.float64)
    vectors = np.stack([p[edges[:, 0]], p[edges[:, 1]] - p[edges[:, 0]]], axis=1)
    out = [
        (
            vectors,
            _meta(base, "junction curves", meta, edge_width=0.15, edge_color="#e9c46a",
                  vector_style="line"),
            "vectors",
        )
    ]  # fmt: skip
    degree = np.bincount(edges.ravel(), minlength=len(p))
    ends = np.flatnonzero((degree > 0) & (degree != 2))
    if len(ends):
        style = {"size": 0.8, "face_color": "#e76f51"}
        out.append((p[ends], _meta(base, "junction points", meta, **style), "points"))
    return out


def volume_meta(layer) -> dict:
    """Scale and translate of a 3D layer's last three axes, for layers drawn in its frame."""
    scale = tuple(float(v) for v in np.asarray(layer.scale)[-3:])
    translate = tuple(float(v) for v in np.asarray(layer.translate)[-3:])
    return {"scale": scale, "translate": translate}


def volume_thin_tuple(thin, base: str, meta: dict):
    """Labels: the thin zones P(ℓ) of every label of a volume = 1."""
    return (np.asarray(thin).astype(np.uint8), _meta(base, "thin zones", meta), "labels")


def surface_tuples(surf, values, shape, voxel_size, base: str, meta: dict, chain, state) -> list:
    """The surface stage's layers: the simplified interfaces (a Surface in the labels'
    colours, named ``<base> surface``, the box sides for a single label; the chain metadata
    and ``morphomesh_surface`` = `state`, what the tetrahedra stage needs, in its metadata),
    the junction curves and points."""
    mesh = _surface_only(surf, values, shape, voxel_size)
    inner = _drawn_faces(mesh)
    top = mesh.face_phase[inner].max(axis=1)
    metadata = {CHAIN_KEY: dict(chain), "morphomesh_surface": state}
    colours = state.get("colours")
    if colours is not None and len(top) and not set(np.unique(top).tolist()) <= set(colours):
        colours = None  # a mask read as 0/1, not the layer's own labels
    data, style, kind = _triangle_surface(
        mesh.points, mesh.faces[inner], top, colours, base, meta, 0.9, metadata
    )
    style["name"] = f"{base} surface"
    return [(data, style, kind), *junction_tuples(mesh, base, meta)]


def _surface_only(surf, values, shape, voxel_size) -> VolumeMesh:
    """A `VolumeMesh` of the surface alone (no tetrahedra), to draw it and its junctions."""
    return VolumeMesh(
        points=surf.coords,
        tetrahedra=np.zeros((0, 4), np.int64),
        phase=np.zeros(0, np.int64),
        **surf.face_fields(values),
        shape=tuple(int(v) for v in shape),
        voxel_size=tuple(float(v) for v in voxel_size),
    )


def volume_interior_tuple(points, label, thin, base: str, meta: dict, chain: dict):
    """Points (3D): the interior points of a volume, their label and thin flag as features."""
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    return (
        pts.copy(),
        _meta(
            base,
            "interior points",
            meta,
            features={"label": np.asarray(label).astype(int), "thin": np.asarray(thin, bool)},
            face_color="#2a9d8f",
            size=0.6,
            border_width=0.0,
            **_chain_kw(chain, pts),
        ),
        "points",
    )


def volume_points_inside(points, shape) -> np.ndarray:
    """(Q, 3) points of a Points layer (as edited) for the tetrahedra: in voxel coordinates,
    each strictly inside the box; a ValueError names the first that is not."""
    pts = np.asarray(points, np.float64)
    if pts.size == 0:
        return np.zeros((0, 3))
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(
            f"the interior points must be 3D (plane, row, col), got an array of shape {pts.shape}"
        )
    if not np.all(np.isfinite(pts)):
        raise ValueError("an interior point is not finite")
    hi = np.asarray(shape, np.float64) - 0.5
    out = np.flatnonzero(np.any((pts <= -0.5) | (pts >= hi), axis=1))
    if len(out):
        raise ValueError(
            f"interior point {int(out[0])} at {tuple(np.round(pts[out[0]], 2))} is not inside "
            f"the {shape[0]}x{shape[1]}x{shape[2]} volume ({len(out)} outside): move or delete it"
        )
    _, first = np.unique(pts, axis=0, return_index=True)  # duplicates dropped, order kept
    return pts[np.sort(first)]


def volume_mesh_tuples(mesh, base: str, meta: dict, colours=None, chain=None) -> list:
    """The tetrahedra stage's layers: the mesh's interfaces (`volume_surface_tuple`, the chain
    metadata beside the mesh) and its junction curves and points."""
    data, style, kind = volume_surface_tuple(mesh, base, meta, colours)
    if chain is not None:
        style["metadata"] = {**style["metadata"], CHAIN_KEY: dict(chain)}
    return [(data, style, kind), *junction_tuples(mesh, base, meta)]


def label_colours(layer, values) -> np.ndarray:
    """(L, 4) RGBA of each label value as the Labels layer draws it (its own colours)."""
    values = np.asarray(values)
    get = getattr(layer, "get_color", None)
    out = np.zeros((len(values), 4))
    for k, v in enumerate(values):
        c = get(int(v)) if get is not None else None
        out[k] = c if c is not None else (0.5, 0.5, 0.5, 1.0)
        if out[k, 3] == 0:  # the background is transparent in the layer: grey in the mesh
            out[k] = (0.70, 0.76, 0.85, 1.0)
    return out


def _meta(base: str, suffix: str, meta: dict, **extra) -> dict:
    return {"name": f"{base} {suffix}", **meta, **extra}


def contour_tuple(contour, labels, base: str, meta: dict):
    """Labels: each contour pixel ∂⁻ℓ holds 1 + the rank of its label (0 off the contour); in
    a binary image ∂⁻(Xᶜ) = 1 and ∂⁻X = 2."""
    lab = np.asarray(labels)
    _, rank = np.unique(lab, return_inverse=True)
    data = np.where(contour, rank.reshape(lab.shape) + 1, 0).astype(np.int32)
    return (data, _meta(base, "contour", meta), "labels")


def thin_tuple(thin, base: str, meta: dict):
    """Labels: the thin zones P(ℓ) of every label = 1, their contour part P_g = 2."""
    data = np.zeros(thin.region.shape, np.uint8)
    data[thin.region] = 1
    data[thin.contour] = 2
    return (data, _meta(base, "thin zones", meta), "labels")


def skeleton_tuple(skel, skel_complement, base: str, meta: dict):
    """Labels: S(ℓ) of every label = 1, S(ℓᶜ) near ℓ = 2 (both where they meet: 3)."""
    data = skel.astype(np.uint8) + 2 * skel_complement.astype(np.uint8)
    return (data, _meta(base, "skeletons", meta), "labels")


def junction_tuple(pslg, base: str, meta: dict):
    """Points: the junctions of the boundary graph (three or four labels, or an interface
    meeting the image border), fixed vertices of the PSLG."""
    return (
        pslg.vertices[pslg.junction].copy(),
        _meta(base, "junctions", meta, face_color="magenta", size=3.0, border_width=0.0),
        "points",
    )


def remarkable_tuple(remarkable, base: str, meta: dict, chain: dict | None = None):
    """Points coloured by kind (convexity red, concavity green, cusp blue); kind, label, the
    graph edge each point starts and its skeleton end point as features, so the layer can be
    read back (`remarkable_from_points`) after editing."""
    names = np.asarray(KIND_NAMES, dtype=object)[remarkable.kind]
    colours = [KIND_COLOURS[k] for k in names] if len(names) else "red"
    n = len(remarkable)
    label = remarkable.label if remarkable.label is not None else np.ones(n, np.int64)
    features = {
        "kind": names.astype(str),
        "label": np.asarray(label, np.int64),
        "edge": np.asarray(remarkable.edge, np.int64),
        "origin_row": np.asarray(remarkable.origin, np.int64).reshape(-1, 2)[:, 0],
        "origin_col": np.asarray(remarkable.origin, np.int64).reshape(-1, 2)[:, 1],
    }
    return (
        remarkable.position.copy(),
        _meta(
            base,
            "remarkable points",
            meta,
            features=features,
            face_color=colours,
            size=3.0,
            border_width=0.0,
            **_chain_kw(chain, remarkable.position),
        ),
        "points",
    )


def pslg_tuples(pslg, base: str, meta: dict, chain: dict | None = None):
    """Shapes (one path per chain, closed chains closed, then one path per border segment) and
    the vertices as Points.

    Each shape has the labels on its left and right, and its kind (``interface`` or
    ``border``, with the image side), as features. With `chain`, the Shapes layer's metadata
    keeps the PSLG itself and the vertex indices of every shape, so the next stages get the
    exact graph back (`pslg_from_shapes`), with any vertex moved by hand at its new place.
    """
    keep = [
        k for k in range(pslg.n_chains) if pslg.chain_offsets[k + 1] - pslg.chain_offsets[k] >= 2
    ]
    chain_idx = [
        pslg.chain_vertices[pslg.chain_offsets[k] : pslg.chain_offsets[k + 1]] for k in keep
    ]
    border_seg = np.flatnonzero(pslg.kind == 1)
    index = chain_idx + [pslg.segments[s] for s in border_seg]
    shapes = [pslg.vertices[i] for i in index]
    # the labels of each chain, from its first segment
    seg_of = {(int(a), int(b)): s for s, (a, b) in enumerate(pslg.segments)}
    labels = pslg.segment_labels
    first = [seg_of.get((int(i[0]), int(i[1])), -1) for i in chain_idx]
    left = [int(labels[s, 0]) if s >= 0 else -1 for s in first] + [-1] * len(border_seg)
    right = [int(labels[s, 1]) if s >= 0 else -1 for s in first] + [-1] * len(border_seg)
    sides = ("top", "right", "bottom", "left")
    features = {
        "kind": np.array(["interface"] * len(keep) + ["border"] * len(border_seg), dtype=str),
        "left": np.array(left, np.int64),
        "right": np.array(right, np.int64),
        "side": np.array([""] * len(keep) + [sides[pslg.side[s]] for s in border_seg], dtype=str),
    }
    types = ["path"] * len(shapes)
    colours = ["orange"] * len(keep) + ["gray"] * len(border_seg)
    extra = {}
    if chain is not None:
        info = {**chain, "pslg": pslg, "shape_vertices": [np.asarray(i, np.int64) for i in index]}
        extra = {"metadata": {CHAIN_KEY: info}}
    shapes_t = (
        shapes,
        _meta(
            base,
            "PSLG",
            meta,
            shape_type=types,
            edge_color=colours,
            edge_width=0.3,
            face_color="transparent",
            features=features,
            **extra,
        ),
        "shapes",
    )
    points_t = (
        pslg.vertices.copy(),
        _meta(
            base,
            "PSLG vertices",
            meta,
            face_color="orange",
            size=1.5,
            border_width=0.0,
            features={"remarkable": pslg.remarkable >= 0, "junction": pslg.junction.copy()},
        ),
        "points",
    )
    return [shapes_t, points_t]


def interior_tuple(interior, base: str, meta: dict, chain: dict | None = None):
    """Points: the hit-and-run points, X and Xᶜ, with the phase and thin flag as features."""
    return (
        interior.points.copy(),
        _meta(
            base,
            "interior points",
            meta,
            features={"phase": interior.phase.astype(int), "thin": interior.thin},
            face_color="black",
            size=1.5,
            border_width=0.0,
            **_chain_kw(chain, interior.points),
        ),
        "points",
    )


def _phase_colours(mesh, colours) -> np.ndarray:
    """(T, 4) RGBA per triangle: from `colours` (label value -> RGBA, e.g. a Labels layer's)
    or the binary phase colours, or a fixed cycle for many labels."""
    return _value_colours(mesh.phase, colours)


def _value_colours(labels, colours) -> np.ndarray:
    """(K, 4) RGBA of each of the label values `labels` (see `_phase_colours`)."""
    values, idx = np.unique(np.asarray(labels), return_inverse=True)
    idx = idx.ravel()
    if colours is not None:
        table = np.array([colours[int(v)] for v in values], dtype=float).reshape(-1, 4)
    elif set(values.tolist()) <= {0, 1}:
        table = PHASE_COLOURS[values]
    else:
        rng = np.random.default_rng(0)
        table = np.c_[rng.uniform(0.25, 0.95, (len(values), 3)), np.ones(len(values))]
    return table[idx]


def mesh_surface_tuple(mesh, base: str, meta: dict, colours=None, chain: dict | None = None):
    """Surface: vertices repeated per triangle so each triangle takes its label's colour; the
    values are the phase (label) of each vertex's triangle.

    A Surface layer draws 100 000 triangles in a fraction of a second, where a Shapes layer of
    polygons takes seconds for a few thousand; the wireframe shows the edges. The `Mesh` itself
    is in the metadata (``morphomesh_mesh``), for the writer.
    """
    metadata = {"morphomesh_mesh": mesh}
    if chain is not None:
        metadata[CHAIN_KEY] = dict(chain)
    return _triangle_surface(
        mesh.points, mesh.triangles, mesh.phase, colours, base, meta, 0.8, metadata
    )


def mesh_from_layer_data(data, meta: dict):
    """The `Mesh` behind a mesh layer (kept in its metadata) and the pixel size (its scale)."""
    mesh = (meta.get("metadata") or {}).get("morphomesh_mesh")
    if mesh is None:
        raise ValueError(
            f"layer '{meta.get('name', '')}' is not a morphomesh mesh layer (it holds no phases "
            "or edge sets); mesh a segmentation first"
        )
    if isinstance(mesh, VolumeMesh):  # the voxel size is the layer's scale (dz, dy, dx)
        scale = np.asarray(meta.get("scale", (1.0, 1.0, 1.0)), dtype=float)[-3:]
        return mesh, tuple(float(v) for v in scale)
    scale = np.asarray(meta.get("scale", (1.0, 1.0)), dtype=float)[-2:]
    if not np.isclose(scale[0], scale[1]):
        raise ValueError(f"the layer's pixels are not square (scale {tuple(scale)})")
    return mesh, float(scale[0])


def mesh_shapes_tuple(mesh, base: str, meta: dict, colours=None):
    """Shapes: one polygon per triangle (selectable, editable); for small meshes only."""
    if mesh.n_triangles > MAX_SHAPES_TRIANGLES:
        raise ValueError(
            f"{mesh.n_triangles} triangles are too many for a Shapes layer (at most "
            f"{MAX_SHAPES_TRIANGLES}); use the Surface layer"
        )
    polys = list(mesh.points[mesh.triangles])
    face = _phase_colours(mesh, colours)
    return (
        polys,
        _meta(
            base,
            "mesh triangles",
            meta,
            shape_type="polygon",
            face_color=face,
            edge_color="black",
            edge_width=0.1,
            features={"phase": mesh.phase.astype(int)},
        ),
        "shapes",
    )


def result_tuples(
    result,
    base: str,
    meta: dict,
    *,
    with_shapes: bool = False,
    colours=None,
    segmentation: dict | None = None,
) -> list:
    """Every stage of a `MeshResult` as layer-data tuples, in drawing order. `colours` maps
    label values to RGBA (a Labels layer's own colours) for the mesh.

    The remarkable points, PSLG, interior points and mesh layers carry the chain metadata
    (`chain_metadata`, with ``result.params`` and `segmentation`, how the segmentation was read),
    so a stage widget can take over from them: edit the interior points and triangulate again.
    """
    params = result.params.to_dict()
    seg = dict(segmentation or {})
    src = {"segmentation": seg.get("layer", base)}

    def chain(stage):
        return chain_metadata(stage, params, seg, src)

    out = [
        contour_tuple(result.contour, result.labels, base, meta),
        thin_tuple(result.thin, base, meta),
        skeleton_tuple(result.skeleton, result.skeleton_complement, base, meta),
        mesh_surface_tuple(
            result.mesh,
            base,
            meta,
            colours,
            chain={**chain("triangulation"), "pslg_key": fingerprint(result.pslg.vertices)},
        ),
        *pslg_tuples(result.pslg, base, meta, chain=chain("pslg")),
        interior_tuple(
            result.interior,
            base,
            meta,
            chain={**chain("interior points"), "pslg_key": fingerprint(result.pslg.vertices)},
        ),
        remarkable_tuple(_tile_remarkable(result), base, meta, chain=chain("remarkable points")),
        junction_tuple(result.pslg, base, meta),
    ]
    if with_shapes and result.mesh.n_triangles <= MAX_SHAPES_TRIANGLES:
        out.append(mesh_shapes_tuple(result.mesh, base, meta, colours))
    return out


def _tile_remarkable(result):
    """The remarkable points over the image: those of a periodic mesh were found on the image
    wrapped by a margin (``result.pslg.stats['periodic_margin']``); shifted back, the ones on
    the tile are kept."""
    rem = result.remarkable
    m = (getattr(result.pslg, "stats", None) or {}).get("periodic_margin")
    if not m or rem is None:
        return rem
    return tile_remarkable(rem, m, np.shape(result.labels))


def tile_remarkable(rem, m: int, shape):
    """Remarkable points of the image wrapped by `m` pixels, shifted back onto the tile of
    `shape`: those on the tile (all of them, as they are, for m = 0)."""
    if not m:
        return rem
    H, W = shape
    pos = rem.position - m
    keep = np.all((pos >= -0.5) & (pos <= np.array([H, W]) - 0.5), axis=1)
    return replace(
        rem,
        position=pos[keep],
        origin=(np.asarray(rem.origin).reshape(-1, 2) - m)[keep],
        kind=rem.kind[keep],
        edge=np.asarray(rem.edge)[keep],
        label=None if rem.label is None else np.asarray(rem.label)[keep],
    )


# --- the chain of stage layers: metadata, and layers read back into the core's inputs --------

#: The key of the chain metadata in a layer's ``metadata``.
CHAIN_KEY = "morphomesh"

#: The `MeshParams` fields each chained stage sets; the others come from its input layers.
STAGE_FIELDS = {
    "remarkable points": ("connectivity", "max_depth", "periodic"),
    "pslg": ("spacing", "thin_radius", "thin_factor", "tolerance", "k_max", "exact_areas"),
    "interior points": ("interior_spacing", "avoid_factor", "seed"),
    "triangulation": ("min_angle", "smoothing", "triangulator", "coarsen"),
    # volumes
    "surface": ("connectivity", "tolerance", "spacing"),
    "volume interior points": (
        "interior_spacing",
        "avoid_factor",
        "seed",
        "thin_radius",
        "thin_factor",
    ),  # fmt: skip
    "tetrahedra": (),
}
#: The stages of a volume's chain, in order (the others are a planar image's).
VOLUME_CHAIN = ("surface", "volume interior points", "tetrahedra")


def fingerprint(array) -> str:
    """A short digest of an array's values, to tell whether a layer was edited."""
    a = np.ascontiguousarray(np.asarray(array, dtype=np.float64))
    return hashlib.blake2b(a.tobytes() + str(a.shape).encode(), digest_size=8).hexdigest()


def chain_metadata(stage: str, params: dict, segmentation: dict, sources: dict, edited=()) -> dict:
    """The value of ``metadata["morphomesh"]`` on a layer of the stage chain.

    Parameters
    ----------
    stage : str
        The stage that made the layer (a name in `morphomesh.STAGES`).
    params : dict
        Every `MeshParams` field: the values set by this stage and carried from its inputs.
    segmentation : dict
        How the segmentation was read: ``layer`` (its name), ``mode``, ``otsu``, ``threshold``,
        ``shape``.
    sources : dict
        The names of the input layers, by role.
    edited : sequence of str
        The layers of this chain edited by hand before this stage (none: the layer is what the
        one-call pipeline gives with `params`).
    """
    return {
        "stage": stage,
        "params": dict(params),
        "segmentation": dict(segmentation),
        "sources": dict(sources),
        "edited": list(dict.fromkeys(edited)),
    }


def chain_info(metadata) -> dict | None:
    """The chain metadata of a layer (None for a layer that no morphomesh stage made)."""
    info = (metadata or {}).get(CHAIN_KEY)
    return info if isinstance(info, dict) else None


def _chain_kw(chain, data) -> dict:
    if chain is None:
        return {}
    return {"metadata": {CHAIN_KEY: {**chain, "data_key": fingerprint(data)}}}


def edited(data, metadata) -> bool:
    """The layer's data differs from what the stage wrote (points added, deleted or moved)."""
    info = chain_info(metadata)
    key = None if info is None else info.get("data_key")
    a = np.asarray(data, np.float64)
    dim = a.shape[-1] if a.ndim == 2 and a.shape[-1] in (2, 3) else 2
    return key is None or key != fingerprint(a.reshape(-1, dim))


def _column(features, name, n):
    if features is None or name not in getattr(features, "columns", features):
        return None
    col = np.asarray(features[name])
    return col if len(col) == n else None


def shifted_points(points, features, m: int):
    """A remarkable-points layer's data and features moved by `m` pixels into the wrapped
    image of a periodic tile (`shifted_origins`); as they are for m = 0."""
    if not m:
        return points, features
    return np.asarray(points, dtype=np.float64).reshape(-1, 2) + m, shifted_origins(features, m)


def shifted_origins(features, m: int):
    """The features of a remarkable-points layer with ``origin_row`` / ``origin_col`` moved by
    `m` pixels (into the wrapped image of a periodic tile); the others as they are."""
    if features is None:
        return None
    out = {
        k: np.asarray(features[k])
        for k in (features.columns if hasattr(features, "columns") else features)
    }
    for k in ("origin_row", "origin_col"):
        if k in out:
            v = out[k].astype(np.int64)
            out[k] = np.where(v >= 0, v + m, v)
    return out


def remarkable_from_points(points, features, graph, *, max_snap: float = 2.0):
    """The remarkable points of a (possibly hand-edited) Points layer, for `build_pslg`.

    `build_pslg` fixes a vertex at the start corner of each remarkable point's edge of the
    boundary graph. A point the stage wrote keeps its edge (the ``edge`` feature, checked
    against its position); a point added or moved by hand goes to the nearest corner where an
    edge starts (not a saddle), if one lies within `max_snap` pixels; farther points are
    dropped. Two points on one edge count once.

    Parameters
    ----------
    points : (K, 2) array_like of float
        (row, col) in pixels: the layer's data.
    features : pandas.DataFrame or dict, optional
        The layer's features: ``kind`` (a name in `KIND_NAMES`; unknown: convexity), ``edge``,
        ``label``, ``origin_row``, ``origin_col``.
    graph : BoundaryGraph
        The boundary graph of the segmentation.
    max_snap : float
        Largest distance from a hand-placed point to the corner it goes to (pixels).

    Returns
    -------
    remarkable : RemarkablePoints
        Sorted by edge, as `label_remarkable_points` gives them; ``origin`` is (-1, -1) for a
        point placed by hand.
    info : dict
        ``kept`` (points on their own edge), ``snapped`` (points moved to a corner),
        ``dropped`` (points too far from the boundary), ``merged`` (points on an edge already
        taken).
    """
    from scipy.spatial import cKDTree

    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = len(pts)
    E = graph.n_edges
    allowed = ~graph.saddle_start if E else np.zeros(0, bool)
    edge = np.full(n, -1, np.int64)
    stored = _column(features, "edge", n)
    if stored is not None and E:
        e = np.asarray(stored, dtype=np.float64)
        ok = np.isfinite(e) & (e >= 0) & (e < E) & (e == np.round(e))
        ei = np.where(ok, e, 0).astype(np.int64)
        ok &= allowed[ei] & np.all(np.abs(graph.start[ei] - pts) <= 1e-9, axis=1)
        edge[ok] = ei[ok]
    kept = int((edge >= 0).sum())
    todo = np.flatnonzero(edge < 0)
    cand = np.flatnonzero(allowed)
    if len(todo) and len(cand):
        dist, k = cKDTree(graph.start[cand]).query(pts[todo])
        near = dist <= max_snap
        edge[todo[near]] = cand[k[near]]
    snapped = int((edge >= 0).sum()) - kept
    dropped = n - kept - snapped

    names = _column(features, "kind", n)
    codes = {name: c for c, name in enumerate(KIND_NAMES)}
    kind = np.array([codes.get(str(v), 0) for v in names] if names is not None else [0] * n)
    label = _column(features, "label", n)
    label = np.array(label, np.int64) if label is not None else np.ones(n, np.int64)
    origin = np.full((n, 2), -1, np.int64)
    rows, cols = _column(features, "origin_row", n), _column(features, "origin_col", n)
    if rows is not None and cols is not None:
        origin[:] = np.c_[np.array(rows, np.int64), np.array(cols, np.int64)]
    is_hand = np.zeros(n, bool)
    is_hand[todo] = True
    origin[is_hand] = -1
    if E and is_hand.any():  # a hand-placed point belongs to the label on its edge's left
        lab_left = np.asarray(graph.values)[graph.left_rank[np.maximum(edge, 0)]]
        label[is_hand] = lab_left[is_hand]

    on = edge >= 0
    edge, kind, label, origin = edge[on], kind[on], label[on], origin[on]
    uniq, first = np.unique(edge, return_index=True)
    merged = int(len(edge) - len(uniq))
    rp = RemarkablePoints(
        position=graph.start[uniq].copy() if E else np.zeros((0, 2)),
        origin=origin[first],
        kind=kind[first].astype(np.int8),
        edge=uniq.astype(np.int64),
        label=label[first],
    )
    return rp, {"kept": kept, "snapped": snapped, "dropped": dropped, "merged": merged}


def pslg_from_shapes(data, metadata, *, name: str = "PSLG"):
    """The PSLG behind a PSLG Shapes layer, with the vertices where the layer has them.

    The topology (which vertices each segment joins, the labels on either side) is the one the
    PSLG stage kept in the layer's metadata; the positions come from the layer, so a vertex
    moved by hand is at its new place (every shape through it must agree). Adding or deleting
    shapes or vertices is refused: edit the remarkable points and run the PSLG stage again.

    Returns
    -------
    pslg : PSLG
    moved : int
        The number of vertices moved by hand.

    Raises
    ------
    ValueError
        The layer is not a PSLG layer of morphomesh, its shapes were added or deleted, or the
        moved vertices make segments cross.
    """
    from .._pslg import segment_intersections

    info = chain_info(metadata)
    pslg = None if info is None else info.get("pslg")
    index = None if info is None else info.get("shape_vertices")
    if pslg is None or index is None:
        raise ValueError(
            f"layer '{name}' is not a PSLG layer of morphomesh (its metadata holds no PSLG): "
            "run the PSLG stage on the segmentation and the remarkable points first"
        )
    shapes = list(data)
    counts = [len(s) for s in shapes]
    if len(shapes) != len(index) or any(c != len(i) for c, i in zip(counts, index, strict=False)):
        raise ValueError(
            f"shapes or vertices were added to or deleted from layer '{name}': only moving "
            "vertices is supported; to change the PSLG, edit the remarkable points and run the "
            "PSLG stage again"
        )
    V = pslg.vertices
    V32 = V.astype(np.float32)  # napari keeps shapes in float32
    new = V.copy()
    moved = np.zeros(len(V), bool)
    for s, idx in zip(shapes, index, strict=True):
        d = np.asarray(s, dtype=np.float64)[:, -2:]
        ch = np.any(d.astype(np.float32) != V32[idx], axis=1)
        if not ch.any():
            continue
        i, p = idx[ch], d[ch]
        clash = moved[i] & np.any(new[i] != p, axis=1)
        if clash.any():
            raise ValueError(
                f"vertex {int(i[clash][0])} of layer '{name}' was moved to two different places "
                "(it is on several shapes): move it to one place"
            )
        new[i] = p
        moved[i] = True
    if not moved.any():
        return pslg, 0
    hits = segment_intersections(new, pslg.segments)
    if len(hits):
        a, b = (int(v) for v in hits[0])
        raise ValueError(
            f"the vertices moved in layer '{name}' make {len(hits)} pair(s) of PSLG segments "
            f"cross (e.g. segments {a} and {b}): the triangulation needs a planar graph"
        )
    return replace(pslg, vertices=new), int(moved.sum())


def interior_from_points(points, features, shape, *, name: str = "interior points"):
    """The interior points of a (possibly hand-edited) Points layer, for `triangulate_pslg`.

    Raises
    ------
    ValueError
        A point lies outside the image rectangle [-0.5, M - 0.5] × [-0.5, N - 0.5] (it would
        be a vertex of no triangle).
    """
    from .._points import InteriorPoints

    pts = np.asarray(points, dtype=np.float64)
    if pts.size and (pts.ndim != 2 or pts.shape[1] != 2):
        raise ValueError(
            f"layer '{name}' holds {pts.shape[-1]}D points: the triangulation takes the 2D "
            "interior points of an image (a volume's go to the tetrahedra stage)"
        )
    pts = pts.reshape(-1, 2).copy()
    n = len(pts)
    M, N = shape
    out = ~((pts[:, 0] > -0.5) & (pts[:, 0] < M - 0.5) & (pts[:, 1] > -0.5) & (pts[:, 1] < N - 0.5))
    if out.any():
        k = int(np.flatnonzero(out)[0])
        raise ValueError(
            f"{int(out.sum())} point(s) of layer '{name}' lie outside the image "
            f"(e.g. point {k} at {tuple(float(v) for v in pts[k])}, image {M}x{N}): move or "
            "delete them"
        )
    phase = _column(features, "phase", n)
    thin = _column(features, "thin", n)
    return InteriorPoints(
        points=pts,
        phase=np.zeros(n, np.int64) if phase is None else np.asarray(phase, np.int64),
        thin=np.zeros(n, bool) if thin is None else np.asarray(thin, bool),
    )
