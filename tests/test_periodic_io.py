"""Periodic meshes in every format: the vertex pairs written, read back, and used by solvers.

The periodic meshes are structured triangulations of the pixel grid (`grid_mesh`: each pixel
cut into sub × sub squares, two triangles each, the phase from the image) with their edge sets
(sides and interfaces) and ``periodic_pairs = periodic_pairs_of(mesh)``.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import morphomesh
from morphomesh import Mesh, periodic_pairs_of
from morphomesh._mesh import BORDER, INTERFACE
from morphomesh.io import read_mesh, to_meshio, write_mesh

S = 0.25  # pixel size of the files
NAMES = {0: "matrix", 1: "particles"}
H5 = True
try:
    import h5py  # noqa: F401
except ImportError:
    H5 = False


def grid_mesh(image, sub: int = 1, periodic: bool = True) -> Mesh:
    """A triangulation of the image's pixel grid with its sides and interfaces as edge sets."""
    image = np.asarray(image)
    h, w = image.shape
    r = np.linspace(-0.5, h - 0.5, h * sub + 1)
    c = np.linspace(-0.5, w - 0.5, w * sub + 1)
    rr, cc = np.meshgrid(r, c, indexing="ij")
    points = np.stack([rr.ravel(), cc.ravel()], axis=1)
    idx = np.arange(len(points)).reshape(len(r), len(c))
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c_, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tri = np.concatenate([np.stack([a, b, c_], 1), np.stack([a, c_, d], 1)]).astype(np.int64)
    ph = np.repeat(np.repeat(image, sub, axis=0), sub, axis=1).ravel()
    phase = np.concatenate([ph, ph]).astype(np.int64)
    # half-edges k -> k + 1 of every triangle; an edge seen once is on the border
    half = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    owner = np.tile(np.arange(len(tri)), 3)
    key = np.minimum(half[:, 0], half[:, 1]) * len(points) + np.maximum(half[:, 0], half[:, 1])
    _, first, inverse, count = np.unique(
        key, return_index=True, return_inverse=True, return_counts=True
    )
    other = np.full(len(first), -1)
    for k in np.flatnonzero(count[inverse] == 2):
        if k != first[inverse[k]]:
            other[inverse[k]] = owner[k]
    t0 = owner[first]
    p1 = np.where(other >= 0, phase[np.maximum(other, 0)], -1)
    keep = (other < 0) | (phase[t0] != p1)
    edges = half[first][keep]
    mid = points[edges].mean(axis=1)
    side = np.select(
        [mid[:, 0] < -0.49, mid[:, 1] > w - 0.51, mid[:, 0] > h - 0.51, mid[:, 1] < -0.49],
        [0, 1, 2, 3],
        -1,
    )
    side = np.where(other[keep] < 0, side, -1)
    mesh = Mesh(
        points,
        tri,
        phase,
        edges.astype(np.int64),
        np.where(side >= 0, BORDER, INTERFACE).astype(np.int8),
        side.astype(np.int8),
        np.stack([phase[t0[keep]], p1[keep]], axis=1).astype(np.int64),
        (h, w),
    )
    if periodic:
        mesh = dataclasses.replace(mesh, periodic_pairs=periodic_pairs_of(mesh))
    return mesh


def stripes(shape=(8, 10), rows=(2, 5)):
    """Layers across the rows (a laminate): label 1 on rows rows[0]..rows[1]-1."""
    img = np.zeros(shape, np.int64)
    img[rows[0] : rows[1]] = 1
    return img


def square_inclusion(shape=(8, 10)):
    img = np.zeros(shape, np.int64)
    img[2:6, 3:8] = 1
    return img


@pytest.fixture(scope="module")
def mesh():
    return grid_mesh(square_inclusion(), sub=2)


def xy_of(mesh, s=S):
    return np.c_[(mesh.points[:, 1] + 0.5) * s, (mesh.shape[0] - mesh.points[:, 0] - 0.5) * s]


FILES = [
    ("a.msh", {}),
    ("a.msh", {"gmsh_version": "4.1"}),
    ("a.vtu", {}),
    ("a.inp", {}),
    ("a.inp", {"periodic_constraints": "temperature"}),
    ("a.inp", {"periodic_constraints": "displacement", "abaqus_element": "CPE3"}),
] + ([("a.xdmf", {})] if H5 else [])


@pytest.mark.parametrize("name, kw", FILES)
def test_read_mesh_gives_the_pairs_back(tmp_path, mesh, name, kw):
    path = write_mesh(tmp_path / name, mesh, pixel_size=S, phase_names=NAMES, **kw)
    back = read_mesh(path, pixel_size=S, phase_names=NAMES)
    assert back.periodic and back.n_points == mesh.n_points
    assert back.periodic_pairs.dtype == np.int64
    assert np.array_equal(back.periodic_pairs, periodic_pairs_of(back))
    # the same pairs of points as the original's (the vertex order may differ: Gmsh 4.1)
    assert np.allclose(back.points[back.periodic_pairs], mesh.points[mesh.periodic_pairs])
    morphomesh.homogenize(back, conductivity={0: 1.0, 1: 2.0})  # takes the pairs as they are


@pytest.mark.parametrize("name, kw", [*FILES[:4], ("a.mesh", {})])
def test_a_mesh_that_is_not_periodic_reads_back_without_pairs(tmp_path, mesh, name, kw):
    plain = dataclasses.replace(mesh, periodic_pairs=None)
    back = read_mesh(write_mesh(tmp_path / name, plain, pixel_size=S, **kw), pixel_size=S)
    assert back.periodic_pairs is None
    # Medit has no place for the pairs: a periodic mesh reads back without them
    if name.endswith(".mesh"):
        back = read_mesh(write_mesh(tmp_path / name, mesh, pixel_size=S), pixel_size=S)
        assert back.periodic_pairs is None


def test_gmsh_41_is_periodic_for_gmsh(tmp_path, mesh):
    """Gmsh reads the $Periodic section of the 4.1 file: `right` is a copy of `left`
    translated by W·s, `top` of `bottom` by H·s, node for node as the mesh's pairs."""
    try:
        import gmsh
    except (ImportError, OSError) as exc:  # the wheel loads GLU and X libraries
        pytest.skip(f"gmsh not usable here: {exc}")
    path = write_mesh(tmp_path / "a.msh", mesh, pixel_size=S, gmsh_version="4.1")
    pairs = mesh.periodic_pairs
    p = mesh.points[pairs]
    n_lr = int(np.sum(np.isclose(p[:, 0, 1], -0.5) & np.isclose(p[:, 1, 1], mesh.shape[1] - 0.5)))
    H, W = np.array(mesh.shape) * S
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        got = {}
        for tag in (101, 100):  # right, top
            master, nodes, masters, affine = gmsh.model.mesh.getPeriodicNodes(1, tag)
            got[tag] = master, np.c_[masters, nodes].astype(np.int64) - 1, np.asarray(affine)
        assert gmsh.model.mesh.getPeriodicNodes(1, 103)[0] == 103  # left: its own master
    finally:
        gmsh.finalize()
    for tag, master, want, shift in (
        (101, 103, pairs[:n_lr], (W, 0)),
        (100, 102, pairs[n_lr:], (0, H)),
    ):
        got_master, got_pairs, affine = got[tag]
        assert got_master == master
        assert sorted(map(tuple, got_pairs.tolist())) == sorted(map(tuple, want.tolist()))
        T = np.eye(4)
        T[:2, 3] = shift
        assert np.allclose(affine.reshape(4, 4), T)


def test_gmsh_22_has_the_periodic_section_too(tmp_path, mesh):
    """meshio writes $Periodic in 2.2 as well; Gmsh (4.15) keeps it only as a model attribute,
    so for Gmsh itself 4.1 is the version to use (the docs say so)."""
    import meshio

    path = write_mesh(tmp_path / "a.msh", mesh, pixel_size=S)
    assert path.read_text().startswith("$MeshFormat\n2.2")
    links = meshio.read(path).gmsh_periodic
    assert [(d, tuple(t)) for d, t, _, _ in links] == [(1, (101, 103)), (1, (100, 102))]
    H, W = np.array(mesh.shape) * S
    assert np.allclose(np.reshape(links[0][2], (4, 4))[:2, 3], (W, 0))
    assert np.allclose(np.reshape(links[1][2], (4, 4))[:2, 3], (0, H))


def test_vtu_field_data_and_xdmf_dataset(tmp_path, mesh):
    import meshio

    m = meshio.read(write_mesh(tmp_path / "a.vtu", mesh, pixel_size=S))
    assert np.array_equal(m.field_data["periodic_pairs"], mesh.periodic_pairs)
    assert set(to_meshio(mesh, file_format="vtu").field_data) >= {"periodic_pairs"}
    if not H5:
        return
    path = write_mesh(tmp_path / "a.xdmf", mesh, pixel_size=S)
    # each vertex's partner across the left/right and bottom/top sides (-1: none), as node
    # attributes of the cells' grid, which meshio reads as point data
    grid = ET.parse(path).getroot().find("Domain").find("Grid")
    partner = {
        a.get("Name"): np.array(a.find("DataItem").text.split(), dtype=np.int64)
        for a in grid.findall("Attribute")
        if a.get("Center") == "Node"
    }
    assert set(partner) == {"periodic_x", "periodic_y"}
    pairs = [np.c_[np.flatnonzero(p >= 0), p[p >= 0]] for p in partner.values()]
    assert {tuple(q) for q in np.concatenate(pairs).tolist()} == {
        tuple(q) for q in mesh.periodic_pairs.tolist()
    }
    assert np.array_equal(read_mesh(path, pixel_size=S).periodic_pairs, mesh.periodic_pairs)
    import meshio

    assert set(meshio.read(path).point_data) == {"periodic_x", "periodic_y"}


# --- Abaqus ----------------------------------------------------------------------------------


def nset(text, name):
    """The members of node set `name`, in the file's order."""
    block = re.split(rf"\*NSET, NSET={name}(?:, UNSORTED)?\n", text)[1].split("*")[0]
    return [int(v) for v in block.replace("\n", ",").split(",") if v.strip()]


def test_abaqus_partner_ordered_sets(tmp_path, mesh):
    path = write_mesh(tmp_path / "a.inp", mesh, pixel_size=S)
    text = path.read_text()
    xy = xy_of(mesh)
    H, W = np.array(mesh.shape) * S
    corners = {
        name: nset(text, name) for name in ("bottom_left", "bottom_right", "top_right", "top_left")
    }
    assert all(len(v) == 1 for v in corners.values())
    where = {name: tuple(xy[v[0] - 1]) for name, v in corners.items()}
    assert where == {
        "bottom_left": (0, 0),
        "bottom_right": (W, 0),
        "top_right": (W, H),
        "top_left": (0, H),
    }
    corner_nodes = {v[0] for v in corners.values()}
    for a, b, axis, shift in (("left", "right", 1, W), ("bottom", "top", 0, H)):
        first, second = nset(text, f"periodic_{a}"), nset(text, f"periodic_{b}")
        assert f"*NSET, NSET=periodic_{a}, UNSORTED\n" in text
        p, q = xy[np.array(first) - 1], xy[np.array(second) - 1]
        assert len(first) == len(second) > 0
        assert np.allclose(q[:, 1 - axis], p[:, 1 - axis] + shift) and np.allclose(
            q[:, axis], p[:, axis]
        )
        assert not corner_nodes & (set(first) | set(second))
        # the side sets stay: sorted, corners included
        side = nset(text, a)
        assert side == sorted(side) and set(side) == set(first) | (corner_nodes & set(side))
        assert len(set(side) & corner_nodes) == 2
    assert "*EQUATION" not in text and text.count("*NODE\n") == 1


@pytest.mark.parametrize("kind, dofs", [("temperature", [11]), ("displacement", [1, 2])])
def test_abaqus_equations_tie_each_node_once(tmp_path, mesh, kind, dofs):
    path = write_mesh(tmp_path / "a.inp", mesh, pixel_size=S, periodic_constraints=kind)
    text = path.read_text()
    n = mesh.n_points
    assert nset(text, "ref_x") == [n + 1] and nset(text, "ref_y") == [n + 2]
    block = text.split("*EQUATION\n")[1].split("*")[0].splitlines()
    counts, rows = block[0::2], [line.split(", ") for line in block[1::2]]
    assert all(int(c) * 3 == len(r) for c, r in zip(counts, rows, strict=True))
    terms = [
        [(int(r[i]), int(r[i + 1]), float(r[i + 2])) for i in range(0, len(r), 3)] for r in rows
    ]
    dependent = [t[0][:2] for t in terms]
    assert len(set(dependent)) == len(dependent)  # each tied once
    others = {(node, dof) for t in terms for node, dof, _ in t[1:]}
    assert not others & set(dependent)  # no chains
    lr = len(nset(text, "periodic_left"))
    bt = len(nset(text, "periodic_bottom"))
    assert len(terms) == len(dofs) * (lr + bt + 3)
    assert {dof for _, dof in dependent} == set(dofs)
    # every right/top/corner node but bottom_left is dependent, and nothing else
    pairs = mesh.periodic_pairs + 1
    tied = set(pairs[:, 1]) | set(pairs[:, 0])
    bl = nset(text, "bottom_left")[0]
    free = set(nset(text, "periodic_left")) | set(nset(text, "periodic_bottom")) | {bl}
    assert {node for node, _ in dependent} == tied - free
    # each equation: u(dependent) - u(partner) - jumps = 0, with the jump of its sides
    xy = xy_of(mesh)
    H, W = np.array(mesh.shape) * S
    for t in terms:
        (d, _, a), *rest = t
        assert a == 1.0 and all(c == -1.0 for _, _, c in rest)
        partner = [node for node, _, _ in rest if node <= n]
        refs = sorted(node - n for node, _, _ in rest if node > n)
        assert len(partner) == 1
        shift = xy[d - 1] - xy[partner[0] - 1]
        assert np.allclose(shift, (W * (1 in refs), H * (2 in refs)))


def test_periodic_constraints_errors(tmp_path, mesh):
    plain = dataclasses.replace(mesh, periodic_pairs=None)
    with pytest.raises(ValueError, match="needs a periodic mesh"):
        write_mesh(tmp_path / "a.inp", plain, periodic_constraints="temperature")
    with pytest.raises(ValueError, match="needs an .inp file"):
        write_mesh(tmp_path / "a.msh", mesh, periodic_constraints="temperature")
    with pytest.raises(ValueError, match="must be None, 'temperature' or 'displacement'"):
        write_mesh(tmp_path / "a.inp", mesh, periodic_constraints="heat")
    bad = mesh.periodic_pairs.copy()
    bad[0, 1] = bad[1, 1]  # the first left vertex tied to the second one's partner
    for name in ("a.msh", "a.vtu", "a.inp"):
        with pytest.raises(ValueError, match="mesh.periodic_pairs: periodic_pairs do not match"):
            write_mesh(tmp_path / name, dataclasses.replace(mesh, periodic_pairs=bad))
    assert not list(tmp_path.iterdir())


def test_read_mesh_rejects_pairs_that_do_not_tie_the_sides(tmp_path, mesh):
    path = write_mesh(tmp_path / "a.inp", mesh, pixel_size=S)
    text = path.read_text()
    right = nset(text, "periodic_right")
    swapped = right[1:2] + right[0:1] + right[2:]
    old = "*NSET, NSET=periodic_right, UNSORTED\n" + ", ".join(map(str, right[:8]))
    new = "*NSET, NSET=periodic_right, UNSORTED\n" + ", ".join(map(str, swapped[:8]))
    path.write_text(text.replace(old, new))
    with pytest.raises(ValueError, match="periodic node pairs are not the mesh's"):
        read_mesh(path, pixel_size=S)


# --- CalculiX: the constraints give homogenize's effective tensors ----------------------------

needs_ccx = pytest.mark.skipif(
    shutil.which("ccx") is None, reason="CalculiX not installed (apt-get install calculix-ccx)"
)
THICKNESS = 2.0


def _ccx(folder, text):
    (folder / "job.inp").write_text(text)
    out = subprocess.run(["ccx", "-i", "job"], cwd=folder, capture_output=True, text=True)
    errors = [line for line in out.stdout.splitlines() if "*ERROR" in line]
    assert out.returncode == 0 and not errors, "\n".join(errors) or out.stdout[-2000:]
    return (folder / "job.dat").read_text()


def _blocks(dat, title):
    """The tables CalculiX prints under `title` (one per step), as arrays."""
    found = re.finditer(rf"{title} .*?time\s+\S+\s*\n\s*\n((?:[ \t]+-?\d.*\n)+)", dat)
    return [np.loadtxt(m.group(1).splitlines(), ndmin=2) for m in found]


def _mean_per_step(dat, title, columns):
    """The volume average of element output `title` (columns `columns` of its table) in each
    step: the elements' values (constant in a 3-node triangle) weighted by their volumes."""
    means = []
    for values, volumes in zip(_blocks(dat, title), _blocks(dat, "volume"), strict=True):
        vol = dict(zip(volumes[:, 0].astype(int).tolist(), volumes[:, 1], strict=True))
        w = np.array([vol[int(e)] for e in values[:, 0]])
        means.append((values[:, columns] * w[:, None]).sum(0) / w.sum())
    return np.array(means)


def _model(props: dict, keyword: str) -> str:
    out = ["*ELSET, ELSET=CELL", ", ".join(NAMES.values())]
    for p, name in NAMES.items():
        out += [f"*MATERIAL, NAME=M_{name}", keyword, ", ".join(repr(v) for v in props[p])]
        out += [f"*SOLID SECTION, ELSET={name}, MATERIAL=M_{name}", repr(THICKNESS)]
    return "\n".join(out) + "\n"


def _to_xy(K):
    """A (row, column) frame conductivity in the files' (x, y) frame."""
    R = np.array([[0.0, 1.0], [-1.0, 0.0]])
    return R @ K @ R.T


def _ccx_periodic_conductivity(tmp_path, mesh, k: dict) -> np.ndarray:
    """CalculiX's effective conductivity of a periodic mesh: the .inp with its periodic
    constraints, macroscopic gradients e_x then e_y through ref_x = W, ref_y = H; step j's
    mean heat flux is -K_eff e_j."""
    path = write_mesh(
        tmp_path / "cell.inp", mesh, pixel_size=S, phase_names=NAMES,
        periodic_constraints="temperature",
    )  # fmt: skip
    H, W = (float(v) * S for v in mesh.shape)
    steps = ""
    for gx, gy in ((1.0, 0.0), (0.0, 1.0)):
        steps += f"""*STEP
*HEAT TRANSFER, STEADY STATE
*BOUNDARY, OP=NEW
bottom_left, 11, 11, 0.0
ref_x, 11, 11, {gx * W!r}
ref_y, 11, 11, {gy * H!r}
*EL PRINT, ELSET=CELL
HFL
*EL PRINT, ELSET=CELL
EVOL
*END STEP
"""
    dat = _ccx(
        tmp_path, path.read_text() + _model({p: (k[p],) for p in k}, "*CONDUCTIVITY") + steps
    )
    return -_mean_per_step(dat, "heat flux", [2, 3]).T  # step j: the mean (q_x, q_y) for e_j


def _ccx_against_homogenize(tmp_path, mesh, k):
    """CalculiX's periodic conductivity, homogenize's P1 tensor, and their relative gap."""
    K_ccx = _ccx_periodic_conductivity(tmp_path, mesh, k)
    K_ref = _to_xy(morphomesh.homogenize(mesh, conductivity=k, element="P1").tensor)
    return K_ccx, K_ref, np.abs(K_ccx - K_ref).max() / np.abs(K_ref).max()


@needs_ccx
@pytest.mark.parametrize("image", ["stripes", "stripes_t", "square"])
def test_calculix_periodic_heat_gives_homogenize_conductivity(tmp_path, image):
    """Macroscopic gradients e_x, e_y through ref_x = W, ref_y = H: the mean heat flux is
    -K_eff e_j, the same as homogenize's P1 tensor on the mesh; for a laminate, the arithmetic
    mean along the layers and the harmonic mean across them."""
    img = {"stripes": stripes(), "stripes_t": stripes().T, "square": square_inclusion()}[image]
    mesh = grid_mesh(img, sub=2)
    k = {0: 1.0, 1: 10.0}
    K_ccx, K_ref, rel = _ccx_against_homogenize(tmp_path, mesh, k)
    print(f"{image}: CalculiX {K_ccx.ravel()}, homogenize {K_ref.ravel()}, rel {rel:.1e}")
    assert rel < 1e-6
    if image.startswith("stripes"):
        f = float(np.mean(img == 1))
        arithmetic, harmonic = (1 - f) * k[0] + f * k[1], 1 / ((1 - f) / k[0] + f / k[1])
        along, across = (0, 1) if image == "stripes" else (1, 0)  # layers along x: rows
        assert np.isclose(K_ccx[along, along], arithmetic, rtol=1e-6)
        assert np.isclose(K_ccx[across, across], harmonic, rtol=1e-6)


@needs_ccx
def test_calculix_periodic_plane_strain_gives_homogenize_stiffness(tmp_path):
    """Macroscopic strains through the displacement jumps of ref_x, ref_y (CPE3): the mean
    stress is C_eff E, the same as homogenize's plane-strain P1 stiffness on the mesh."""
    mesh = grid_mesh(square_inclusion(), sub=2)
    mat = {0: (1000.0, 0.3), 1: (10000.0, 0.2)}
    path = write_mesh(
        tmp_path / "cell.inp", mesh, pixel_size=S, phase_names=NAMES,
        periodic_constraints="displacement", abaqus_element="CPE3",
    )  # fmt: skip
    H, W = (float(v) * S for v in mesh.shape)
    steps = ""
    for exx, eyy, gxy in ((1e-3, 0, 0), (0, 1e-3, 0), (0, 0, 1e-3)):
        exy = gxy / 2
        steps += f"""*STEP
*STATIC
*BOUNDARY, OP=NEW
bottom_left, 1, 2, 0.0
ref_x, 1, 1, {W * exx!r}
ref_x, 2, 2, {W * exy!r}
ref_y, 1, 1, {H * exy!r}
ref_y, 2, 2, {H * eyy!r}
*EL PRINT, ELSET=CELL
S
*EL PRINT, ELSET=CELL
EVOL
*END STEP
"""
    dat = _ccx(tmp_path, path.read_text() + _model(mat, "*ELASTIC") + steps)
    sig = _mean_per_step(dat, "stresses", [2, 3, 5])  # sxx, syy, sxy (szz is column 4)
    C_ccx = sig.T / 1e-3
    C = morphomesh.homogenize(mesh, stiffness=mat, element="P1").tensor
    # (row, column) Voigt to (x, y): xx = column column, yy = row row, xy = -row column
    perm, sign = [1, 0, 2], np.array([1.0, 1.0, -1.0])
    C_ref = C[np.ix_(perm, perm)] * np.outer(sign, sign)
    rel = np.abs(C_ccx - C_ref).max() / np.abs(C_ref).max()
    print(f"plane strain: CalculiX {C_ccx.ravel()}, homogenize {C_ref.ravel()}, rel {rel:.1e}")
    assert rel < 1e-6


@needs_ccx
def test_a_real_periodic_mesh_in_every_format_and_in_calculix(tmp_path):
    """mesh_image(..., periodic=True) of discs cut by a side and a corner: every format gives
    its pairs back, and CalculiX's periodic conduction on the .inp is homogenize's."""
    r, c = np.mgrid[0:40, 0:48]
    mask = (np.hypot(r - 8, c - 40) < 10) | (np.hypot(r - 25, c - 15) < 8)
    mesh = morphomesh.mesh_image(mask, periodic=True, report=False).mesh
    assert mesh.periodic
    for name, kw in FILES:
        back = read_mesh(write_mesh(tmp_path / name, mesh, pixel_size=S, **kw), pixel_size=S)
        assert np.array_equal(back.periodic_pairs, periodic_pairs_of(back))
        assert np.allclose(back.points[back.periodic_pairs], mesh.points[mesh.periodic_pairs])
    k = {0: 1.0, 1: 10.0}
    K_ccx, K_ref, rel = _ccx_against_homogenize(tmp_path, mesh, k)
    print(f"mesh_image periodic: CalculiX {K_ccx.ravel()}, homogenize {K_ref.ravel()}, {rel:.1e}")
    assert rel < 1e-6


# --- dolfinx (FEniCSx) -----------------------------------------------------------------------

SYSTEM_PYTHON = "/usr/bin/python3"
EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def _system_python_has(module: str) -> bool:
    try:
        out = subprocess.run(
            [SYSTEM_PYTHON, "-c", f"import {module}"], capture_output=True, timeout=120
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return out.returncode == 0


needs_dolfinx = pytest.mark.skipif(
    not (_system_python_has("dolfinx") and _system_python_has("gmsh")),
    reason="dolfinx and gmsh not installed for /usr/bin/python3 (python3-dolfinx, python3-gmsh)",
)


def _run(script, path):
    out = subprocess.run(
        [SYSTEM_PYTHON, str(EXAMPLES / script), str(path)],
        cwd=path.parent,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


@needs_dolfinx
def test_dolfinx_reads_the_periodic_files_and_their_pairs(tmp_path, mesh):
    """dolfinx reads the periodic .xdmf and Gmsh 4.1 files as it reads the others (the same
    flux in the docs' conduction example), and the docs' pairs example maps the file's pairs
    to dolfinx's renumbered nodes: each right (top) node is its partner moved by W (H)."""
    files = [
        write_mesh(tmp_path / "p.xdmf", mesh, pixel_size=S),
        write_mesh(tmp_path / "p.msh", mesh, pixel_size=S, gmsh_version="4.1"),
    ]
    plain = dataclasses.replace(mesh, periodic_pairs=None)
    reference = _run("dolfinx_conduction.py", write_mesh(tmp_path / "n.xdmf", plain, pixel_size=S))
    for path in files:
        assert _run("dolfinx_conduction.py", path) == reference
        out = _run("dolfinx_periodic_pairs.py", path)
        assert f"{len(mesh.periodic_pairs)} periodic pairs of dolfinx nodes" in out
        assert float(re.search(r"moved by the cell: (\S+)", out).group(1)) < 1e-12
