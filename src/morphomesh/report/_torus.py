"""The checks of a periodic mesh, on the torus.

A periodic mesh of an image is a mesh of the torus that the image tiles: its left and right
sides are one line, and so are its top and bottom. The checks that see across a side are
computed here on the torus, from the mesh and the image alone (the partner vertices are found
again from the coordinates, not taken from ``mesh.periodic_pairs``):

* the sides match: every vertex on a side has a partner at the same place on the opposite
  side, and every side edge a partner edge;
* topology: components and Euler characteristic of every label, image (pixels joined across
  the sides and through the corners the rule joins) against mesh (triangles joined across
  matched side edges), and each image component maps to exactly one mesh component;
* Hausdorff distances of every interface, an interface on a side line included, measured in a
  window of the image wrapped by a margin on every side (so that the nearest point across a
  side is seen);
* adjacency and junctions on the torus.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix

from .._labels import saddle_joins, wrap
from .._mesh import Mesh, edge_table, side_pairs
from ._distances import binary_interface, crack_pairs, interface_distances
from ._executor import InOrder
from ._junctions import compare_adjacency, junction_corners
from ._mesh_side import MeshSide
from ._topology import (
    corner_labels,
    image_components,
    merge_components,
    one_to_one,
    split_diagonals,
)

__all__ = ["TorusChecks", "side_match", "torus_checks"]


class TorusChecks:
    """The checks of a periodic mesh, as `fidelity_report` runs them: the pixels on the tile
    (in its pool), then everything that sees across a side, on the torus (`torus_checks`)."""

    def __init__(self, m: MeshSide, image, labels: np.ndarray, connectivity: int, h: float):
        self.m, self.labels, self.connectivity, self.h = m, labels, connectivity, h

    def pixels(self):
        """Pixel centres in a triangle of their own label, and the tile component there."""
        own, component = self.m.timed("pixels", self.m.pixel_check, self.labels)
        return own, component, None

    def beside_pixels(self) -> None:
        """Nothing: the other checks of a periodic mesh see across its sides (`result`)."""

    def result(self, pixels) -> dict:
        """The checks on the torus, from the tile components the pixel check found."""
        m = self.m
        _, component, _ = pixels
        torus = m.timed(
            "torus", torus_checks, m.mesh, m.ranks, m.values, self.connectivity, m.rank_of_tri,
            m.comp, component, self.h, binary=m.L == 2 and bool(np.all(m.known)), table=m.table,
        )  # fmt: skip
        topo = torus["topology"]
        topo["match"] = bool(topo["match"] and np.all(m.known))
        return {
            "interfaces": torus["interfaces"],
            "topology": topo,
            "adjacency": torus["adjacency"],
            "junctions": torus["junctions"],
            "periodic": torus["sides"],
        }


class _TorusEdges:
    """The mesh's edges on the torus: the tile's edges, with each side edge and its partner
    on the opposite side counted as one edge (matched by their end rows or columns, not by
    their vertices: on a narrow tile two different edges may join the same two vertices)."""

    def __init__(self, mesh: Mesh, table=None):
        H, W = mesh.shape
        table = table if table is not None else edge_table(mesh.triangles, mesh.n_points)
        self.edges, self.etri, count = table
        side = np.flatnonzero(count == 1)
        p = mesh.points[self.edges[side]]  # (S, 2 ends, 2 coords)
        lo_hi = []
        for axis, lo, hi in ((1, -0.5, W - 0.5), (0, -0.5, H - 0.5)):
            other = 1 - axis
            on_lo = np.all(p[:, :, axis] == lo, 1)
            on_hi = np.all(p[:, :, axis] == hi, 1)
            ia, ib = side[on_lo], side[on_hi]
            ka = np.sort(p[on_lo][:, :, other], 1)
            kb = np.sort(p[on_hi][:, :, other], 1)
            both = np.r_[ka, kb]
            keys, inv = np.unique(both.reshape(-1, 2), axis=0, return_inverse=True)
            inv = inv.ravel()
            # a key seen once on each side is a matched pair
            first_a = np.full(len(keys), -1, np.int64)
            first_b = np.full(len(keys), -1, np.int64)
            first_a[inv[: len(ka)]] = ia
            first_b[inv[len(ka) :]] = ib
            n_a = np.bincount(inv[: len(ka)], minlength=len(keys))
            n_b = np.bincount(inv[len(ka) :], minlength=len(keys))
            ok = (n_a == 1) & (n_b == 1)
            lo_hi.append(np.stack([first_a[ok], first_b[ok]], 1))
        self.pairs = np.concatenate(lo_hi).reshape(-1, 2)  # (edge on left/top, partner)
        self.unmatched = int(len(side) - 2 * len(self.pairs))

    def triangle_links(self):
        """(t0, t1) of every torus edge with two triangles."""
        both = self.etri[:, 1] >= 0
        t0 = np.r_[self.etri[both, 0], self.etri[self.pairs[:, 0], 0]]
        t1 = np.r_[self.etri[both, 1], self.etri[self.pairs[:, 1], 0]]
        return t0, t1


def side_match(mesh: Mesh, tol: float = 0.0, table=None):
    """Partners of the side vertices by their coordinates, and of the side edges.

    Returns
    -------
    cls : (N,) ndarray of int64
        Class of each vertex on the torus (partners share one).
    info : dict
        ``unmatched_vertices``, ``unmatched_side_edges``, ``max_offset`` (largest distance
        between a vertex moved by a side length and its partner), ``pairs``.
    tedges : _TorusEdges
    """
    from scipy.sparse.csgraph import connected_components

    H, W = mesh.shape
    p = mesh.points
    P, unmatched = side_pairs(p, (H, W), tol)
    unmatched = int(sum(unmatched))
    off = p[P[:, 1]] - p[P[:, 0]]
    # left-right pairs (moved by W along columns): from column -0.5 to column W - 0.5
    lr = (np.abs(p[P[:, 0], 1] + 0.5) <= tol) & (np.abs(p[P[:, 1], 1] - (W - 0.5)) <= tol)
    off[:, 1] -= np.where(lr, W, 0.0)
    off[:, 0] += np.where(lr, 0.0, H)  # bottom-top pairs: moved by -H along rows
    max_off = float(np.abs(off).max(initial=0.0))
    n = len(p)
    g = coo_matrix((np.ones(len(P)), (P[:, 0], P[:, 1])), shape=(n, n))
    cls = connected_components(g, directed=False)[1].astype(np.int64)
    te = _TorusEdges(mesh, table)
    info = {
        "pairs": int(len(P)),
        "unmatched_vertices": int(unmatched),
        "unmatched_side_edges": int(te.unmatched),
        "max_offset": max_off,
    }
    info["match"] = bool(
        info["unmatched_vertices"] == 0
        and info["unmatched_side_edges"] == 0
        and max_off <= 1e-12 * max(H, W)
    )
    return cls, info, te


def _image_components_torus(R: np.ndarray, connectivity: int):
    """Components of every label on the torus under the saddle rule."""
    H, W = R.shape
    comp, n = image_components(R, connectivity)
    u, v = [comp[:, -1], comp[-1, :]], [comp[:, 0], comp[0, :]]
    same = [R[:, -1] == R[:, 0], R[-1, :] == R[0, :]]
    u = [x[s] for x, s in zip(u, same, strict=True)]
    v = [x[s] for x, s in zip(v, same, strict=True)]
    # corners on the seams: the 2x2 blocks that wrap around
    ext = np.pad(R, ((0, 1), (0, 1)), mode="wrap")
    main, anti = saddle_joins(ext, connectivity)
    ce = np.pad(comp, ((0, 1), (0, 1)), mode="wrap")
    seam = np.zeros(main.shape, bool)
    seam[-1, :] = True
    seam[:, -1] = True
    i, j = np.nonzero(main & seam)
    k, m = np.nonzero(anti & seam)
    u += [ce[i, j], ce[k, m + 1]]
    v += [ce[i + 1, j + 1], ce[k + 1, m]]
    return merge_components(comp, n, np.concatenate(u), np.concatenate(v))


def _image_euler_torus(R: np.ndarray, L: int, connectivity: int) -> np.ndarray:
    """(L,) Euler characteristic of each label's closed pixel squares on the torus."""
    F = np.bincount(R.ravel(), minlength=L)
    down, right = np.roll(R, -1, 0), np.roll(R, -1, 1)
    E = 4 * F - np.bincount(R[R == down], minlength=L) - np.bincount(R[R == right], minlength=L)
    diag = np.roll(right, -1, 0)  # around corner (i + 1/2, j + 1/2): R, right / down, diag
    V = corner_labels(R, right, down, diag, L)
    main, anti = saddle_joins(np.pad(R, ((0, 1), (0, 1)), mode="wrap"), connectivity)
    V += split_diagonals(R, right, down, diag, main, anti, L)
    return V - E + F


def _mesh_topology_torus(mesh: Mesh, rank_of_tri, L: int, cls, te: _TorusEdges):
    """Components (per triangle), their count, and the Euler characteristic per label of the
    mesh on the torus."""
    from scipy.sparse.csgraph import connected_components

    t0, t1 = te.triangle_links()
    same = rank_of_tri[t0] == rank_of_tri[t1]
    T = mesh.n_triangles
    g = coo_matrix((np.ones(int(same.sum())), (t0[same], t1[same])), shape=(T, T))
    n_comp, comp = connected_components(g, directed=False)
    F = np.bincount(rank_of_tri, minlength=L)
    # one torus edge per tile edge, but a side edge and its partner are one
    etri = te.etri
    keep = np.ones(len(etri), bool)
    keep[te.pairs[:, 1]] = False
    r0 = rank_of_tri[etri[:, 0]]
    r1 = np.where(etri[:, 1] >= 0, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
    r1[te.pairs[:, 0]] = rank_of_tri[etri[te.pairs[:, 1], 0]]
    r0, r1 = r0[keep], r1[keep]
    E = np.bincount(r0, minlength=L) + np.bincount(r1[(r1 >= 0) & (r1 != r0)], minlength=L)
    vl = np.unique(cls[mesh.triangles].ravel() * L + np.repeat(rank_of_tri, 3))
    V = np.bincount(vl % L, minlength=L)
    return comp, int(n_comp), V - E + F


def _per_label_torus(values, n_comp, chi) -> dict:
    return {
        int(values[k]): {"components": int(n_comp[k]), "euler": int(chi[k])}
        for k in range(len(values))
    }


def _torus_segments(mesh: Mesh, rank_of_tri, LL: int, te: _TorusEdges):
    """The mesh's interface edges on the torus, one copy each: (a, b, pair code)."""
    edges, etri = te.edges, te.etri
    both = etri[:, 1] >= 0
    ra = rank_of_tri[etri[:, 0]]
    rb = np.where(both, rank_of_tri[np.maximum(etri[:, 1], 0)], -1)
    inner = both & (ra != rb)
    e1, e2 = te.pairs[:, 0], te.pairs[:, 1]
    r1, r2 = ra[e1], ra[e2]
    differ = r1 != r2
    a = np.r_[edges[inner, 0], edges[e1[differ], 0]]
    b = np.r_[edges[inner, 1], edges[e1[differ], 1]]
    pair = np.r_[
        np.minimum(ra, rb)[inner] * LL + np.maximum(ra, rb)[inner],
        np.minimum(r1, r2)[differ] * LL + np.maximum(r1, r2)[differ],
    ]
    return mesh.points[a], mesh.points[b], pair.astype(np.int64)


def _junctions_torus(R, mesh: Mesh, rank_of_tri, L: int, cls) -> dict:
    from scipy.spatial import cKDTree

    H, W = R.shape
    right = np.roll(R, -1, 1)
    i, j = np.nonzero(junction_corners(R, right, np.roll(R, -1, 0), np.roll(right, -1, 0)))
    ji = np.c_[i + 0.5, j + 0.5]
    vl = np.unique(cls[mesh.triangles].ravel() * L + np.repeat(rank_of_tri, 3))
    n_lab = np.bincount(vl // L, minlength=int(cls.max()) + 1)
    rep = np.zeros(len(n_lab), np.int64)
    rep[cls] = np.arange(len(cls))
    jm = mesh.points[rep[n_lab >= 3]]
    box = np.array([H, W], float)

    def on_torus(q):
        return np.mod(q + 0.5, box) % box

    if len(ji) and len(jm):
        d_im = cKDTree(on_torus(jm), boxsize=box).query(on_torus(ji))[0]
        d_mi = cKDTree(on_torus(ji), boxsize=box).query(on_torus(jm))[0]
        dist = float(max(d_im.max(), d_mi.max()))
    else:
        dist = 0.0 if len(ji) == len(jm) == 0 else float("inf")
    return {
        "image": int(len(ji)),
        "mesh": int(len(jm)),
        "max_distance": dist,
        "match": bool(len(ji) == len(jm) and dist <= 1.0),
        "on": "torus",
    }


def torus_checks(
    mesh: Mesh,
    R,
    values,
    connectivity,
    rank_of_tri,
    comp,
    component,
    h,
    binary=False,
    table=None,
) -> dict:
    """The checks of a periodic mesh that see across its sides (see the module docstring).

    `comp` is the (tile) component of every triangle and `component` the tile component under
    every pixel centre (-1 where the pixel is not in a triangle of its label), as the report's
    pixel check found them; `table` its `edge_table` of the mesh, if computed. `binary`: two
    labels, every triangle's label in the image (the faster interface sweep).
    """
    cls, sides, te = side_match(mesh, table=table)
    topo = _topology_on_torus(
        mesh, R, values, connectivity, rank_of_tri, comp, component, cls, te, sides["match"]
    )
    interfaces, adjacency = _interfaces_on_torus(mesh, R, values, rank_of_tri, te, h, binary)
    junctions = _junctions_torus(R, mesh, rank_of_tri, len(values), cls)
    return {
        "sides": sides,
        "topology": topo,
        "interfaces": interfaces,
        "adjacency": adjacency,
        "junctions": junctions,
    }


def _topology_on_torus(
    mesh: Mesh, R, values, connectivity, rank_of_tri, comp, component, cls, te, sides_match
) -> dict:
    """Components and Euler characteristic of every label on the torus, image against mesh,
    and whether the image's components map one to one to the mesh's (through the tile
    components `comp` of the triangles and `component` under the pixel centres)."""
    L = len(values)
    img_comp, n_img = _image_components_torus(R, connectivity)
    first = np.zeros(n_img, np.int64)
    first[img_comp.ravel()] = R.ravel()
    img_n = np.bincount(first, minlength=L)
    t_comp, n_t, chi_m = _mesh_topology_torus(mesh, rank_of_tri, L, cls, te)
    firstm = np.zeros(n_t, np.int64)
    firstm[t_comp] = rank_of_tri
    mesh_n = np.bincount(firstm, minlength=L)
    img_topo = _per_label_torus(values, img_n, _image_euler_torus(R, L, connectivity))
    mesh_topo = _per_label_torus(values, mesh_n, chi_m)
    # tile components of the mesh -> torus components
    n_tile = int(comp.max()) + 1 if len(comp) else 0
    to_torus = np.zeros(max(n_tile, 1), np.int64)
    to_torus[comp] = t_comp
    pix = np.where(component >= 0, to_torus[np.maximum(component, 0)], -1)
    one = one_to_one(img_comp, n_img, pix, n_t)
    differs = [v for v in img_topo if img_topo[v] != mesh_topo[v]]
    return {
        "image": img_topo,
        "mesh": mesh_topo,
        "match": bool(not differs and one and sides_match),
        "labels_differing": differs[:20],
        "one_to_one": bool(one),
        "on": "torus",
    }


def _interfaces_on_torus(mesh: Mesh, R, values, rank_of_tri, te, h, binary):
    """The Hausdorff distances of every interface and the adjacency of the labels, measured in
    a window of the image wrapped by a margin: the tile's items are measured, the window's are
    targets."""
    H, W = R.shape
    L = len(values)
    LL = L + 1
    ma, mb, m_pair = _torus_segments(mesh, rank_of_tri, LL, te)
    seg_len = np.sqrt(((mb - ma) ** 2).sum(1)).max(initial=0.0)
    b = int(np.ceil(min(seg_len, max(H, W)))) + 3
    Rw = wrap(R, b)  # the tile repeated periodically, b pixels around it
    wa, wb, wp, wq = _window_segments(ma, mb, m_pair, (H, W), b, Rw.shape)
    crack, c_pair, c_pix = crack_pairs(Rw)
    c_pair = (c_pair // L) * LL + c_pair % L
    mid = crack.mean(axis=1)
    cq = (
        (mid[:, 0] >= b - 0.5) & (mid[:, 0] <= b + H - 0.5)
        & (mid[:, 1] >= b - 0.5) & (mid[:, 1] <= b + W - 0.5)
    )  # fmt: skip
    query = (wq, cq, (b, b + H, b, b + W))
    if binary:  # two labels: one interface, the faster sweep
        with InOrder() as pool:
            interfaces = binary_interface(Rw, values, wa, wb, crack, h, pool, query=query)
    else:
        interfaces = interface_distances(
            Rw, values, LL, wa, wb, wp, crack, c_pair, c_pix, h, query=query
        )
    adjacency = compare_adjacency(values, LL, c_pair[cq], wp[wq])
    adjacency["on"] = "torus"
    return interfaces, adjacency


def _window_segments(ma, mb, m_pair, shape, b: int, window):
    """The mesh's interface segments copied into the wrapped window (the tile at offset `b`, and
    its eight neighbours as far as they reach into the window): (a, b, pair, in the tile)."""
    H, W = shape
    Hw, Ww = window
    A, B, P, Q = [], [], [], []
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            s = np.array([dy * H + b, dx * W + b], float)
            a2, b2 = ma + s, mb + s
            lo, hi = np.minimum(a2, b2), np.maximum(a2, b2)
            ok = (lo[:, 0] >= -0.5) & (lo[:, 1] >= -0.5) & (hi[:, 0] <= Hw - 0.5)
            ok &= hi[:, 1] <= Ww - 0.5
            A.append(a2[ok])
            B.append(b2[ok])
            P.append(m_pair[ok])
            Q.append(np.full(int(ok.sum()), dy == 0 and dx == 0))
    return tuple(np.concatenate(x) for x in (A, B, P, Q))
