"""Topology of every label of a volume under the saddle rule, image side and mesh side.

The image side is that of the construction of `_rule` (the partition the mesh must reproduce):

* components: voxels of one label joined by their faces, by the edge prisms the rule fills
  (the two voxels of the bridging label on the ring's diagonal) and through the corner cubes it
  fills (the voxels at the corner that the cube's cells connect, found on the corner's refined
  grid);
* Euler characteristic χ of the closed region: a sum over the voxel corners of the contribution
  of the 27 refined-grid vertices around each (a vertex adds 1 - e/2 + f/4 - c/8 for the
  refined edges, faces and cells of the label around it); a corner the rule does not touch
  contributes a value of its 2×2×2 pattern alone (a table of 256), a filled one is computed on
  its refined grid.

The mesh side counts the same on the tetrahedra: components of same-label tetrahedra joined by a
face, and χ = V - E + F - T of the closed union of each label's tetrahedra.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .._geometry import triangle_keys, unique_values
from ._rule import Rule

__all__ = ["image_topology", "mesh_topology"]


def _vertex_contrib(cells: np.ndarray) -> float:
    """1 - e/2 + f/4 - c/8 at a grid vertex whose eight cells (2, 2, 2) of the label are given."""
    c = cells.sum()
    f = 0
    for ax in range(3):
        a = np.moveaxis(cells, ax, 0)
        f += int(np.sum(a[0] | a[1]))  # the 4 faces through the vertex normal to this axis
    e = 0
    for ax in range(3):
        a = np.moveaxis(cells, ax, 0)
        e += int(np.any(a[0])) + int(np.any(a[1]))  # the 2 edges along this axis
    v = int(c > 0)
    return v - e / 2 + f / 4 - c / 8


# the 4 x 4 x 4 refined cells around a corner, as index tables: each cell's voxel in the
# 2 x 2 x 2 block, how many of its coordinates are half-slabs (3: the corner cube, 2: an edge
# prism), and for an edge prism the slot of its edge in `_rule._EDGES` order (2 axis + side)
_CELL = np.array(list(itertools.product(range(4), repeat=3)), np.int64)
_VOXFLAT = ((_CELL >= 2) * np.array([4, 2, 1])).sum(axis=1)
_SLAB = (_CELL == 1) | (_CELL == 2)
_NSLAB = _SLAB.sum(axis=1)
_EDGE_AXIS = np.argmin(_SLAB, axis=1)
_EDGE_SLOT = 2 * _EDGE_AXIS + (_CELL[np.arange(64), _EDGE_AXIS] >= 2)


def _local_grid(block: np.ndarray, corner_cells, edge_labels) -> np.ndarray:
    """The 4 × 4 × 4 refined cells around a corner: per axis the core and the half-slab of the
    lower voxel, then the half-slab and the core of the upper one."""
    vox = np.asarray(block, np.int64).ravel()[_VOXFLAT]
    lab = vox
    if corner_cells is not None:
        lab = np.where((_NSLAB == 3) & (vox >= 0), np.asarray(corner_cells)[_VOXFLAT], lab)
    e = np.asarray(edge_labels, np.int64)[_EDGE_SLOT]
    lab = np.where((_NSLAB == 2) & (vox >= 0) & (e >= 0), e, lab)
    return lab.reshape(4, 4, 4)


def _vertex_table() -> np.ndarray:
    """`_vertex_contrib` of each 8-bit pattern of a vertex's eight cells (bit 7 - (4x + 2y + z)
    for cell (x, y, z))."""
    out = np.zeros(256)
    for p in range(256):
        cells = np.array([(p >> (7 - c)) & 1 for c in range(8)], bool).reshape(2, 2, 2)
        out[p] = _vertex_contrib(cells)
    return out


_VERTEX = _vertex_table()


def _cluster_contrib(g: np.ndarray, lab: int) -> float:
    """Sum of the vertex contributions of label `lab` over the 27 vertices inside the local
    grid (the cluster of the corner)."""
    m = (g == lab).astype(np.int64)
    pat = np.zeros((3, 3, 3), np.int64)
    for c in range(8):
        x, y, z = c >> 2, (c >> 1) & 1, c & 1
        pat |= m[x : x + 3, y : y + 3, z : z + 3] << (7 - c)
    return float(_VERTEX[pat].sum())


def _plain_table() -> np.ndarray:
    """Contribution of an unfilled corner for each 8-bit pattern of one label's cells."""
    table = np.zeros(256)
    for p in range(256):
        block = np.array([(p >> (7 - c)) & 1 for c in range(8)]).reshape(2, 2, 2)
        g = _local_grid(block, None, -np.ones(6, int))
        table[p] = _cluster_contrib(g, 1)
    return table


_TABLE = None


def _edges_at(rule: Rule, i: int, j: int, k: int) -> np.ndarray:
    """The bridging ranks of the six edges from corner (i, j, k), in `_rule._EDGES` order."""
    e0, e1, e2 = rule.edges
    P, R, C = rule.shape
    out = -np.ones(6, np.int64)
    if i >= 1:
        out[0] = e0[i - 1, j, k]
    if i < P:
        out[1] = e0[i, j, k]
    if j >= 1:
        out[2] = e1[i, j - 1, k]
    if j < R:
        out[3] = e1[i, j, k]
    if k >= 1:
        out[4] = e2[i, j, k - 1]
    if k < C:
        out[5] = e2[i, j, k]
    return out


def _filled_corner(g: np.ndarray, real: np.ndarray) -> list:
    """For a filled corner's refined grid `g` (labels renamed 0, 1, ...; `real[l]` for a label
    of the volume, not the outside): per label, its χ contribution against the plain corner's
    and the pairs of the eight voxels (by their slot c = 4x + 2y + z) that its cells join."""
    from scipy import ndimage as ndi

    # the block of the eight voxels: each voxel's core cell (0 or 3 along each axis)
    block = g[::3, ::3, ::3]
    g0 = _local_grid(np.where(real[block], block, -1), None, -np.ones(6, int))
    out = []
    for lab in range(len(real)):
        if not real[lab]:
            continue
        delta = _cluster_contrib(g, lab) - _cluster_contrib(g0, lab)
        comp, _ = ndi.label(g == lab)
        cores = []
        for c in range(8):
            x, y, z = c >> 2, (c >> 1) & 1, c & 1
            if block[x, y, z] == lab:
                cores.append((c, comp[3 * x, 3 * y, 3 * z]))
        pairs = [
            (c1, c2)
            for (c1, k1), (c2, k2) in itertools.combinations(cores, 2)
            if k1 == k2 and k1 > 0
        ]
        out.append((lab, delta, pairs))
    return out


def image_topology(rule: Rule) -> dict:
    """Components and Euler characteristic of every rank's region, image side.

    Returns
    -------
    dict with 'components' (n_ranks,) int, 'euler' (n_ranks,) int, 'labels' (P, R, C) int64
    component id of each voxel (ids unique across ranks), 'rank_of_component' (K,) int.
    """
    global _TABLE
    if _TABLE is None:
        _TABLE = _plain_table()
    q = rule.ranks
    n_ranks = int(q.max()) + 1 if q.size else 0
    P, R, C = rule.shape
    inner = q[1:-1, 1:-1, 1:-1]
    idx = np.arange(inner.size, dtype=np.int64).reshape(inner.shape)
    rows, cols = [], []
    # faces
    for a in range(3):
        s0 = [slice(None)] * 3
        s1 = [slice(None)] * 3
        s0[a] = slice(0, -1)
        s1[a] = slice(1, None)
        same = inner[tuple(s0)] == inner[tuple(s1)]
        rows.append(idx[tuple(s0)][same])
        cols.append(idx[tuple(s1)][same])
    # bridged edges: the two voxels of the bridging label on the ring's diagonal
    for a, e in enumerate(rule.edges):
        ea = np.moveaxis(e, a, 0)
        ia = np.moveaxis(np.pad(idx, 1, constant_values=-1), a, 0)[1:-1]
        qa = np.moveaxis(q, a, 0)[1:-1]
        r0, r1, r2, r3 = (
            (slice(None), slice(0, -1), slice(0, -1)),
            (slice(None), slice(1, None), slice(0, -1)),
            (slice(None), slice(1, None), slice(1, None)),
            (slice(None), slice(0, -1), slice(1, None)),
        )
        for p_, q_ in ((r0, r2), (r1, r3)):
            hit = (ea >= 0) & (qa[p_] == ea) & (qa[q_] == ea)
            rows.append(ia[p_][hit])
            cols.append(ia[q_][hit])
    # filled corners: connections through their refined grid
    ccells = rule.corner_cells
    corner_rows, corner_cols = [], []
    euler = np.zeros(n_ranks)
    cshape = rule.corner_shape
    memo: dict = {}  # filled corners repeat: each configuration (labels renamed) is solved once
    for n_c, flat in enumerate(rule.corners):
        i, j, k = np.unravel_index(int(flat), cshape)
        block = q[i : i + 2, j : j + 2, k : k + 2]
        ev = _edges_at(rule, i, j, k)
        g = _local_grid(block, ccells[n_c], ev)
        labels, canon = np.unique(g, return_inverse=True)
        key = canon.astype(np.int8).tobytes()
        if key not in memo:
            memo[key] = _filled_corner(canon.reshape(g.shape), labels >= 0)
        for slot, delta, pairs in memo[key]:
            lab = labels[slot]
            euler[lab] += delta
            for c1, c2 in pairs:
                x1, y1, z1 = c1 >> 2, (c1 >> 1) & 1, c1 & 1
                x2, y2, z2 = c2 >> 2, (c2 >> 1) & 1, c2 & 1
                corner_rows.append(idx[i + x1 - 1, j + y1 - 1, k + z1 - 1])
                corner_cols.append(idx[i + x2 - 1, j + y2 - 1, k + z2 - 1])
    rows.append(np.array(corner_rows, np.int64))
    cols.append(np.array(corner_cols, np.int64))
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    n = inner.size
    graph = coo_matrix((np.ones(len(r), np.int8), (r, c)), shape=(n, n))
    ncomp, comp = connected_components(graph, directed=False)
    comp_rank = np.zeros(ncomp, np.int64)
    comp_rank[comp] = inner.ravel()
    components = np.bincount(comp_rank, minlength=n_ranks)
    # χ of the plain corners: every corner's 8-bit pattern for each rank present in it
    blocks = [
        q[x : x + P + 1, y : y + R + 1, z : z + C + 1]
        for x in (0, 1)
        for y in (0, 1)
        for z in (0, 1)
    ]
    stack = np.stack([b.ravel() for b in blocks], axis=1)  # (corners, 8)
    mixed = np.any(stack != stack[:, :1], axis=1)
    st = stack[mixed]
    weights = (1 << np.arange(7, -1, -1)).astype(np.int64)
    for lab in range(n_ranks):
        has = np.any(st == lab, axis=1)
        if not has.any():
            continue
        pat = ((st[has] == lab).astype(np.int64) * weights).sum(axis=1)
        euler[lab] += _TABLE[pat].sum()
    # a rank filling whole blocks contributes nothing there (an inner vertex adds 0)
    return {
        "components": components,
        "euler": np.rint(euler).astype(np.int64),
        "labels": comp.reshape(inner.shape),
        "rank_of_component": comp_rank,
    }


def mesh_topology(tets: np.ndarray, label: np.ndarray, n_ranks: int, n_points: int) -> dict:
    """Components (tetrahedra of one label joined by a face) and χ = V - E + F - T of the closed
    union of each label's tetrahedra."""
    tets = np.asarray(tets, np.int64)
    label = np.asarray(label, np.int64)
    K = len(tets)
    faces = np.concatenate(
        [
            np.sort(tets[:, [1, 2, 3]], 1),
            np.sort(tets[:, [0, 2, 3]], 1),
            np.sort(tets[:, [0, 1, 3]], 1),
            np.sort(tets[:, [0, 1, 2]], 1),
        ]
    )
    owner = np.tile(np.arange(K), 4)
    (fkey,) = triangle_keys(faces)
    order = np.argsort(fkey, kind="stable")
    fk = fkey[order]
    ow = owner[order]
    pair = np.flatnonzero(fk[1:] == fk[:-1])
    a, b = ow[pair], ow[pair + 1]
    same = label[a] == label[b]
    graph = coo_matrix((np.ones(same.sum(), np.int8), (a[same], b[same])), shape=(K, K))
    ncomp, comp = connected_components(graph, directed=False)
    comp_label = np.zeros(ncomp, np.int64)
    comp_label[comp] = label
    components = np.bincount(comp_label, minlength=n_ranks)
    euler = np.zeros(n_ranks, np.int64)
    edges = np.concatenate(
        [np.sort(tets[:, [i, j]], 1) for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))]
    )
    ekey = edges[:, 0] * n_points + edges[:, 1]
    elab = np.tile(label, 6)
    flab = np.repeat(label, 1)[owner]
    for lab in range(n_ranks):
        sel = label == lab
        if not sel.any():
            continue
        V = len(unique_values(tets[sel]))
        E = len(unique_values(ekey[elab == lab]))
        F = len(unique_values(fkey[flab == lab]))
        euler[lab] = V - E + F - int(sel.sum())
    return {"components": components, "euler": euler, "component_of_tet": comp}
