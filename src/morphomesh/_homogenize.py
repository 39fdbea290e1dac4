"""Effective conductivity and plane-strain stiffness of a mesh taken as a unit cell.

The cell problem is solved with scikit-fem (P1 or P2 Lagrange elements) under unit macroscopic
gradients (conductivity) or unit macroscopic strains (stiffness), with periodic fluctuations or
with kinematic (Dirichlet) conditions on the rectangle's sides. scikit-fem is imported inside the
functions only: ``import morphomesh`` does not need it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ._mesh import check_pairs, pair_graph, periodic_pairs_of, side_pairs

__all__ = ["EffectiveProperties", "homogenize", "periodic_pairs_of"]


_PERIODIC_HINT = (
    "periodic_pairs needed (mesh_image(..., periodic=True) gives them; for a mesh whose "
    "opposite sides already match, periodic_pairs_of(mesh)) or boundary='dirichlet'"
)


@dataclass(frozen=True, eq=False)
class EffectiveProperties:
    """The effective tensor of a cell and the fluctuation fields that gave it.

    Attributes
    ----------
    tensor : (2, 2) or (3, 3) ndarray
        The effective conductivity (axes: 0 = row, 1 = column, the frame of ``Mesh.points``) or
        the plane-strain effective stiffness in Voigt notation (σ11, σ22, σ12 against ε11, ε22
        and the engineering shear γ12 = 2 ε12; 1 = row, 2 = column).
    kind : str
        ``'conductivity'`` or ``'stiffness'``.
    fluctuations : ndarray
        The fluctuation ũ at the mesh points for each load case: (2, N) for conductivity
        (unit gradient along rows, then columns), (3, N, 2) for stiffness (unit ε11, ε22, γ12;
        the last axis is the displacement's row and column components). In the length unit of
        ``pixel_size``. With P2 these are the values at the vertices (the P2 field is exact
        there); the periodic solution has zero mean over the cell.
    volume_fractions : dict
        Area fraction of each label.
    boundary : str
        ``'periodic'`` or ``'dirichlet'``.
    element : str
        ``'P1'`` or ``'P2'``.
    info : dict
        Sizes and checks: degrees of freedom, the solver's relative residual, the tensor's
        relative asymmetry, the time taken.
    """

    tensor: np.ndarray
    kind: str
    fluctuations: np.ndarray
    volume_fractions: dict
    boundary: str
    element: str
    info: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        rows = "; ".join(" ".join(f"{v:.6g}" for v in row) for row in self.tensor)
        return f"EffectiveProperties({self.kind}, {self.boundary}, {self.element}, [{rows}])"


def homogenize(
    mesh,
    *,
    conductivity: dict | None = None,
    stiffness: dict | None = None,
    periodic_pairs=None,
    boundary: str = "periodic",
    element: str = "P1",
    pixel_size: float = 1.0,
) -> EffectiveProperties:
    """Effective conductivity or plane-strain stiffness of a mesh taken as a unit cell.

    The mesh's rectangle Y is loaded by unit macroscopic gradients E = e1, e2 (conductivity) or
    unit macroscopic strains ε11, ε22, γ12 (stiffness); the field is the macroscopic one plus a
    fluctuation ũ solving the cell problem div(k (E + ∇ũ)) = 0. With ``boundary='periodic'``
    ũ is periodic (the effective tensor of the periodic medium of which the image is one
    tile); with ``boundary='dirichlet'`` ũ = 0 on the sides (the kinematic, "apparent"
    tensor, an upper bound of the periodic one in the Loewner order). The tensor is the
    average flux (stress) per unit gradient (strain):
    K_ij = (1/|Y|) ∫_Y e_i · k (e_j + ∇ũ_j).

    Parameters
    ----------
    mesh : Mesh or VolumeMesh
        A mesh of the whole image (``mesh_image(...).mesh`` or ``mesh_labels(...).mesh``). A
        volume mesh (tetrahedra) takes ``boundary='dirichlet'`` only and gives the 3×3
        conductivity or the 6×6 stiffness (σ11, σ22, σ33, σ23, σ13, σ12 against ε11, ε22, ε33
        and the engineering shears γ23, γ13, γ12; (E, nu) for an isotropic phase, or a 6×6
        matrix), in physical space (the mesh's ``voxel_size``), axes (plane, row, col).
    conductivity : dict, optional
        ``{label: k}`` for every label of ``mesh.phase``; k a positive number or a symmetric
        positive definite 2×2 tensor in the (row, column) frame.
    stiffness : dict, optional
        ``{label: (E, nu)}`` (Young's modulus E > 0, Poisson's ratio -1 < nu < 0.5; plane
        strain) or ``{label: C}`` with C a symmetric positive definite 3×3 plane-strain Voigt
        matrix. Give exactly one of `conductivity` and `stiffness`.
    periodic_pairs : (K, 2) array_like of int, optional
        Vertex pairs on opposite sides (left/bottom vertex, right/top partner), needed with
        ``boundary='periodic'``; by default ``mesh.periodic_pairs`` where the mesh has them.
        They are checked, not trusted: the periodic constraints tie every degree of freedom on
        the left (bottom) side to the one at the same row (column) on the right (top) side,
        matched by coordinates, which covers the edge-midpoint DOFs of P2; the pairs must give
        the same vertex matching.
    boundary : {'periodic', 'dirichlet'}
    element : {'P1', 'P2'}
        Lagrange elements of degree 1 or 2.
    pixel_size : float
        Length of a pixel. The tensors do not depend on it; the fluctuations are in its unit.

    Returns
    -------
    EffectiveProperties
        ``.tensor`` (2×2 or 3×3), ``.fluctuations``, ``.volume_fractions``, ``.boundary``.

    Raises
    ------
    ValueError
        A label of the mesh has no property, a property is out of range, periodic conditions
        without pairs, or a mesh whose opposite sides do not match.
    ImportError
        scikit-fem is not installed (``pip install morphomesh[homogenize]``).

    Notes
    -----
    The tensors use the mesh's (row, column) frame. In the frame of the exported files
    (x = column, y = rows upwards) the conductivity is R K Rᵀ with R = [[0, 1], [-1, 0]]:
    K_xx = K_11, K_yy = K_00, K_xy = -K_01. The periodic problem pins one vertex (the
    fluctuation is defined up to a constant, or a rigid translation) and then shifts ũ to
    zero mean.

    References
    ----------
    .. [1] Z. Hashin and S. Shtrikman, "A variational approach to the theory of the effective
       magnetic permeability of multiphase materials", J. Appl. Phys. 33, 3125 (1962); and
       "A variational approach to the theory of the elastic behaviour of multiphase
       materials", J. Mech. Phys. Solids 11, 127-140 (1963).
    .. [2] H. Moulinec and P. Suquet, "A numerical method for computing the overall response
       of nonlinear composites with complex microstructure", Comput. Methods Appl. Mech.
       Engrg. 157, 69-94 (1998).
    .. [3] E. Sanchez-Palencia, "Non-Homogeneous Media and Vibration Theory", Lecture Notes in
       Physics 127, Springer (1980); S. Kanit, S. Forest, I. Galliet, V. Mounoury and
       D. Jeulin, "Determination of the size of the representative volume element for random
       composites", Int. J. Solids Struct. 40, 3647-3679 (2003) (periodic and kinematic
       conditions compared).

    Examples
    --------
    >>> import numpy as np, morphomesh
    >>> mask = np.zeros((32, 32), bool)
    >>> mask[8:24] = True                      # one layer across the image
    >>> mesh = morphomesh.mesh_image(mask, seed=0).mesh
    >>> res = morphomesh.homogenize(mesh, conductivity={0: 1.0, 1: 10.0}, boundary="dirichlet")
    >>> round(float(res.tensor[1, 1]), 6)      # along the layer: the arithmetic mean
    5.5
    >>> cell = morphomesh.mesh_image(mask, periodic=True, seed=0).mesh  # its own pairs
    >>> K = morphomesh.homogenize(cell, conductivity={0: 1.0, 1: 10.0}).tensor
    >>> round(float(K[0, 0]), 6), round(float(K[1, 1]), 6)  # across (harmonic), along
    (1.818182, 5.5)
    """
    if (conductivity is None) == (stiffness is None):
        raise ValueError(
            "give exactly one of conductivity={label: k} and stiffness={label: (E, nu)}"
        )
    pixel_size = _check_options(mesh, boundary, element, pixel_size)
    labels = np.unique(np.asarray(mesh.phase))
    dim = 3 if _is_volume(mesh) else 2
    if dim == 3 and boundary != "dirichlet":
        raise ValueError(
            "a volume mesh is a box, not a periodic cell: use boundary='dirichlet' (the "
            "kinematic, apparent tensor)"
        )
    if conductivity is not None:
        kind, props = "conductivity", _conductivities(conductivity, labels, dim)
    else:
        kind, props = "stiffness", _stiffnesses(stiffness, labels, dim)
    if boundary == "periodic":
        if periodic_pairs is None:
            periodic_pairs = getattr(mesh, "periodic_pairs", None)
        if periodic_pairs is None:
            raise ValueError(f"boundary='periodic': {_PERIODIC_HINT}")
        check_pairs(mesh, periodic_pairs)
    return _solve(mesh, kind, props, boundary, element, pixel_size)


# --- validation ------------------------------------------------------------------------------


def _check_options(mesh, boundary: str, element: str, pixel_size) -> float:
    """Raise for an unknown boundary condition or element, a pixel size that is not a positive
    number, or a `mesh` that is not a Mesh; the pixel size as a float."""
    if boundary not in ("periodic", "dirichlet"):
        raise ValueError(f"boundary must be 'periodic' or 'dirichlet', got {boundary!r}")
    if element not in ("P1", "P2"):
        raise ValueError(f"element must be 'P1' or 'P2', got {element!r}")
    try:
        pixel_size = float(pixel_size)
    except (TypeError, ValueError):
        raise ValueError(f"pixel_size must be a positive number, got {pixel_size!r}") from None
    if not (math.isfinite(pixel_size) and pixel_size > 0):
        raise ValueError(f"pixel_size must be a positive number, got {pixel_size!r}")
    cells = "tetrahedra" if _is_volume(mesh) else "triangles"
    for name in ("points", cells, "phase", "shape"):
        if not hasattr(mesh, name):
            raise TypeError(f"mesh must be a morphomesh.Mesh (no attribute {name!r})")
    return pixel_size


def _is_volume(mesh) -> bool:
    return hasattr(mesh, "tetrahedra")


def _property(table: dict, label, name: str):
    key = int(label)
    if key not in table:
        given = ", ".join(str(k) for k in table) or "none"
        raise ValueError(f"{name} has no value for label {key} (labels given: {given})")
    return table[key]


def _spd(value: np.ndarray, label: int, name: str, n: int) -> np.ndarray:
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{name} of label {label} holds NaN or infinite values")
    scale = np.abs(value).max()
    if not np.allclose(value, value.T, rtol=0, atol=1e-12 * scale):
        raise ValueError(f"{name} of label {label} must be a symmetric {n}×{n} matrix")
    if scale == 0 or np.linalg.eigvalsh(value).min() <= 0:
        raise ValueError(f"{name} of label {label} must be positive definite")
    return 0.5 * (value + value.T)


def _conductivities(table, labels, dim: int = 2) -> dict:
    if not isinstance(table, dict):
        raise TypeError("conductivity must be a dict {label: k}")
    out = {}
    for label in labels:
        k = np.asarray(_property(table, label, "conductivity"), dtype=float)
        if k.ndim == 0:
            if not (math.isfinite(k) and k > 0):
                raise ValueError(f"conductivity of label {label} must be positive, got {k:g}")
            out[int(label)] = float(k) * np.eye(dim)
        elif k.shape == (dim, dim):
            out[int(label)] = _spd(k, int(label), "conductivity", dim)
        else:
            raise ValueError(
                f"conductivity of label {label} must be a number or a {dim}×{dim} tensor, "
                f"got shape {k.shape}"
            )
    return out


def plane_strain_voigt(young: float, poisson: float) -> np.ndarray:
    """The 3×3 plane-strain stiffness (σ11, σ22, σ12 against ε11, ε22, γ12) of an isotropic
    material."""
    lam = young * poisson / ((1 + poisson) * (1 - 2 * poisson))
    mu = young / (2 * (1 + poisson))
    return np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])


def isotropic_voigt(young: float, poisson: float) -> np.ndarray:
    """The 6×6 stiffness (σ11, σ22, σ33, σ23, σ13, σ12 against ε11, ε22, ε33 and the
    engineering shears γ23, γ13, γ12) of an isotropic material."""
    lam = young * poisson / ((1 + poisson) * (1 - 2 * poisson))
    mu = young / (2 * (1 + poisson))
    c = np.zeros((6, 6))
    c[:3, :3] = lam
    c[[0, 1, 2], [0, 1, 2]] = lam + 2 * mu
    c[[3, 4, 5], [3, 4, 5]] = mu
    return c


def _stiffnesses(table, labels, dim: int = 2) -> dict:
    if not isinstance(table, dict):
        raise TypeError("stiffness must be a dict {label: (E, nu)}")
    out = {}
    for label in labels:
        c = np.asarray(_property(table, label, "stiffness"), dtype=float)
        if c.shape == (2,):
            young, nu = (float(v) for v in c)
            if not (math.isfinite(young) and young > 0):
                raise ValueError(
                    f"Young's modulus of label {label} must be positive, got {young:g}"
                )
            if not (math.isfinite(nu) and -1.0 < nu < 0.5):
                raise ValueError(
                    f"Poisson's ratio of label {label} must be in (-1, 0.5), got {nu:g}"
                )
            out[int(label)] = (plane_strain_voigt if dim == 2 else isotropic_voigt)(young, nu)
        elif c.shape == (3 * (dim - 1), 3 * (dim - 1)):
            out[int(label)] = _spd(c, int(label), "stiffness", 3 * (dim - 1))
        else:
            n = 3 * (dim - 1)
            raise ValueError(
                f"stiffness of label {label} must be (E, nu) or a {n}×{n} Voigt matrix, "
                f"got shape {c.shape}"
            )
    return out


# --- periodic matching -----------------------------------------------------------------------


def _periodic_classes(x: np.ndarray, shape, tol: float) -> np.ndarray:
    """(n,) class of each DOF at x: DOFs tied by periodicity share a class (0..n_classes-1)."""
    from scipy.sparse.csgraph import connected_components

    pairs, unmatched = side_pairs(x, shape, tol)
    if unmatched[0] or unmatched[1]:
        raise ValueError(
            f"the mesh is not periodic: {sum(unmatched)} degrees of freedom on its sides have "
            "no partner on the opposite side"
        )
    return connected_components(pair_graph(pairs, len(x)), directed=False)[1]


# --- the cell problem ------------------------------------------------------------------------


def _solve(mesh, kind: str, props: dict, boundary: str, element: str, pixel_size: float):
    """The cell problem of `mesh` with the checked `props` of every label: its effective tensor
    and fluctuations (see `homogenize`)."""
    try:
        import skfem
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "homogenize needs scikit-fem: pip install 'morphomesh[homogenize]'"
        ) from exc

    t0 = time.perf_counter()
    points = np.asarray(mesh.points, dtype=float)
    volume = _is_volume(mesh)
    if volume:  # in physical space: the voxel size shapes the tensor
        points = points * np.asarray(mesh.voxel_size, float)
    tris = np.asarray(mesh.tetrahedra if volume else mesh.triangles, dtype=np.int64)
    phase = np.asarray(mesh.phase)
    # the cell problem is solved in pixel units; only the fluctuations carry pixel_size
    basis, a = _assembled(skfem, points, tris, phase, kind, props, element)
    macro, components = _macro_fields(basis, kind)
    rhs = -(a @ macro)
    p = _reduction(basis, components, boundary, mesh.shape)
    fluct, n_unknowns, residual = _solve_reduced(a, p, rhs)

    area = np.abs(mesh.volumes()) if volume else _areas(points, tris)  # physical either way
    cell = area.sum()
    if boundary == "periodic":  # zero mean over the cell, component by component
        weights = skfem.LinearForm(lambda v, w: v if kind == "conductivity" else v[0] + v[1])
        weights = weights.assemble(basis)  # ∫ φ_i
        for idx in components:
            fluct[idx] -= (weights[idx] @ fluct[idx]) / cell
    tensor = macro.T @ (a @ (macro + fluct)) / cell
    asym = np.abs(tensor - tensor.T).max() / np.abs(tensor).max()

    dim = points.shape[1]
    if kind == "conductivity":
        at_points = fluct[basis.nodal_dofs[0]].T  # (dim, N)
    else:
        at_points = np.stack([fluct[basis.nodal_dofs[c]] for c in range(dim)], axis=-1)
        at_points = np.moveaxis(at_points, 1, 0)  # (cases, N, dim)
    fractions = {int(lab): float(area[phase == lab].sum() / cell) for lab in props}
    info = {
        "n_dofs": int(basis.N),
        "n_unknowns": n_unknowns,
        "residual": float(residual),
        "asymmetry": float(asym),
        "seconds": time.perf_counter() - t0,
    }
    return EffectiveProperties(
        tensor=tensor,
        kind=kind,
        fluctuations=at_points * pixel_size,
        volume_fractions=fractions,
        boundary=boundary,
        element=element,
        info=info,
    )


def _assembled(skfem, points, tris, phase, kind: str, props: dict, element: str):
    """The finite-element basis (P1 or P2, scalar or vector) and the stiffness matrix (CSR)
    of the cell, each triangle with its label's conductivity or stiffness."""
    dim = points.shape[1]
    if dim == 3:
        fem_mesh = skfem.MeshTet(points.T.copy(), tris.T.copy())
        scalar = skfem.ElementTetP1() if element == "P1" else skfem.ElementTetP2()
    else:
        fem_mesh = skfem.MeshTri(points.T.copy(), tris.T.copy())
        scalar = skfem.ElementTriP1() if element == "P1" else skfem.ElementTriP2()
    elem = scalar if kind == "conductivity" else skfem.ElementVector(scalar)
    basis = skfem.Basis(fem_mesh, elem)
    nq = basis.X.shape[1]
    n = dim if kind == "conductivity" else 3 * (dim - 1)
    coef = np.empty((n, n, len(tris)))
    for label, value in props.items():
        coef[:, :, phase == label] = value[:, :, None]
    w = {f"c{i}{j}": np.repeat(coef[i, j][:, None], nq, axis=1) for i in range(n) for j in range(n)}

    if kind == "conductivity":

        @skfem.BilinearForm
        def form(u, v, w):
            gu, gv = u.grad, v.grad
            return sum(w[f"c{i}{j}"] * gu[j] * gv[i] for i in range(dim) for j in range(dim))

    else:

        def voigt(g):
            if dim == 2:
                return (g[0][0], g[1][1], g[0][1] + g[1][0])
            return (g[0][0], g[1][1], g[2][2], g[1][2] + g[2][1], g[0][2] + g[2][0],
                    g[0][1] + g[1][0])  # fmt: skip

        @skfem.BilinearForm
        def form(u, v, w):
            eu, ev = voigt(u.grad), voigt(v.grad)
            return sum(w[f"c{i}{j}"] * eu[j] * ev[i] for i in range(n) for j in range(n))

    return basis, form.assemble(basis, **w).tocsr()


def _macro_fields(basis, kind: str):
    """The macroscopic fields E·x (or Ē x) of the unit loads at the DOFs, (ndof, cases), exact
    in the P1 and P2 spaces; and the DOFs of each component of the field."""
    ndof = basis.N
    x = basis.doflocs
    if kind == "conductivity":
        return np.stack(list(x), axis=1), [np.arange(ndof)]  # (ndof, dim)
    components = basis.split_indices()  # component c of the displacement
    if len(x) == 3:  # ε11, ε22, ε33, then the engineering shears γ23, γ13, γ12
        macro = np.zeros((ndof, 6))
        for c in range(3):
            macro[components[c], c] = x[c, components[c]]
        for case, (i, j) in zip((3, 4, 5), ((1, 2), (0, 2), (0, 1)), strict=True):
            macro[components[i], case] = 0.5 * x[j, components[i]]
            macro[components[j], case] = 0.5 * x[i, components[j]]
        return macro, components
    macro = np.zeros((ndof, 3))
    r, c = components
    macro[r, 0] = x[0, r]  # ε11 = 1
    macro[c, 1] = x[1, c]  # ε22 = 1
    macro[r, 2] = 0.5 * x[1, r]  # γ12 = 1: ε12 = ε21 = 1/2
    macro[c, 2] = 0.5 * x[0, c]
    return macro, components


def _reduction(basis, components, boundary: str, shape):
    """P, (ndof, unknowns): the fluctuation is ũ = P ũ_r. Periodic: the DOFs tied across the
    sides share an unknown, one vertex pinned (no constant mode); Dirichlet: the DOFs on the
    sides are zero."""
    from scipy.sparse import csr_matrix

    ndof = basis.N
    if boundary == "periodic":
        x = basis.doflocs
        cls = np.empty(ndof, dtype=np.int64)
        offset = 0
        tol = 1e-9 * max(shape)
        for idx in components:
            sub = _periodic_classes(x[:, idx].T, shape, tol)
            cls[idx] = sub + offset
            offset += sub.max() + 1
        pinned = np.unique(cls[[idx[0] for idx in components]])  # one vertex: no constant mode
        free_cls = np.setdiff1d(np.arange(offset), pinned)
        col = np.full(offset, -1, dtype=np.int64)
        col[free_cls] = np.arange(len(free_cls))
        rows = np.flatnonzero(col[cls] >= 0)
        return csr_matrix((np.ones(len(rows)), (rows, col[cls[rows]])), shape=(ndof, len(free_cls)))
    fixed = np.zeros(ndof, dtype=bool)
    fixed[basis.get_dofs().flatten()] = True
    rows = np.flatnonzero(~fixed)
    return csr_matrix((np.ones(len(rows)), (rows, np.arange(len(rows)))), shape=(ndof, len(rows)))


def _solve_reduced(a, p, rhs):
    """The fluctuations (ndof, cases) solving the reduced problem PᵀAP ũ_r = Pᵀb, the number
    of unknowns, and the solver's relative residual."""
    from scipy.sparse.linalg import splu

    a_r = (p.T @ a @ p).tocsc()
    b_r = p.T @ rhs
    # symmetric positive definite: a symmetric ordering and no pivoting (COLAMD fills in 10×)
    lu = splu(
        a_r, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )
    sol_r = lu.solve(np.asarray(b_r))
    residual = np.linalg.norm(a_r @ sol_r - b_r) / max(np.linalg.norm(b_r), 1e-300)
    return p @ sol_r, int(a_r.shape[0]), residual


def _areas(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    p = points[tris]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
