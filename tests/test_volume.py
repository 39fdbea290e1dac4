"""Volumes: a 3D array to one conforming tetrahedral mesh, faithful to the voxels.

Each shape has a known answer (components and Euler characteristic of every label, the label at
every voxel centre), checked here independently of the report: the label of each voxel centre
by barycentric location in the tetrahedra, the topology of the closed tetrahedra of each label
(V - E + F - T, components by shared vertices), conformity by counting faces. The report must
agree, and its checks must fail on a mesh broken on purpose. Kept small (at most 16 x 20 x 20):
the compiled kernels take a minute or two the first time (cached afterwards).
"""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

pytest.importorskip("tetgen")
pytest.importorskip("numba")

import morphomesh  # noqa: E402
from morphomesh import VOLUME_STAGES, VolumeMesh, mesh_image, mesh_labels  # noqa: E402
from morphomesh.io import read_mesh, write_mesh  # noqa: E402

# --- shapes with known answers ---------------------------------------------------------------


def _grid(shape):
    return np.indices(shape).astype(float)


def torus(shape=(12, 20, 20), R=5.5, r=2.2):
    """A solid torus around the plane axis: one component, χ = 0."""
    z, y, x = _grid(shape)
    c = (np.array(shape) - 1) / 2
    rho = np.hypot(y - c[1], x - c[2])
    return (rho - R) ** 2 + (z - c[0]) ** 2 <= r**2


def hollow_ball(n=16, outer=6.5, inner=3.0):
    """A spherical shell: χ = 2; its complement has two components (outside, cavity)."""
    z, y, x = _grid((n, n, n))
    d = np.sqrt(((np.stack([z, y, x]) - (n - 1) / 2) ** 2).sum(0))
    return (d <= outer) & (d > inner)


def three_labels():
    """Two blocks stacked face to face in a matrix, a one-voxel sheet and a one-voxel rod."""
    v = np.zeros((12, 16, 16), np.int32)
    v[2:6, 3:13, 3:13] = 1
    v[6:10, 3:13, 3:13] = 2
    v[1:11, 14, 2:14] = 3  # a sheet one voxel thick
    v[5, 1, 1:15] = 4  # a rod one voxel across
    return v


def diagonal_saddles():
    """Voxels that touch only along an edge or at a corner: one 26-connected object."""
    x = np.zeros((8, 8, 8), bool)
    x[2:4, 2:4, 2:4] = True
    x[4, 4, 2:4] = True  # edge contact with the block
    x[5, 5, 4] = True  # corner contact
    return x


# --- independent checks ----------------------------------------------------------------------


def centre_labels(mesh: VolumeMesh) -> np.ndarray:
    """(P, R, C) the label of the tetrahedra holding each voxel centre (-1: none; -2: tetrahedra
    of two labels hold it strictly inside), by barycentric coordinates."""
    shape = tuple(mesh.shape)
    c = np.indices(shape).reshape(3, -1).T.astype(float)
    p = mesh.points[mesh.tetrahedra]
    inv = np.linalg.inv(np.transpose(p[:, 1:] - p[:, :1], (0, 2, 1)))
    out = np.full(len(c), -1, np.int64)
    for lo in range(0, len(c), 256):
        d = c[None, lo : lo + 256] - p[:, None, 0]
        lam = np.einsum("mij,mkj->mki", inv, d)
        bary = np.concatenate([lam, 1 - lam.sum(-1, keepdims=True)], -1)
        holds = (bary >= -1e-9).all(-1)  # (M, K)
        for k in np.flatnonzero(holds.any(0)):
            labels = np.unique(mesh.phase[holds[:, k]])
            out[lo + k] = labels[0] if len(labels) == 1 else -2
    return out.reshape(shape)


def closed_topology(mesh: VolumeMesh, label) -> tuple[int, int]:
    """(components, Euler characteristic) of the union of the closed tetrahedra of `label`."""
    t = mesh.tetrahedra[mesh.phase == label]
    used = np.unique(t)
    n = mesh.n_points
    rows, cols = np.repeat(t[:, 0], 3), t[:, 1:].ravel()
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    triples = [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)]
    edges = np.unique(np.sort(np.concatenate([t[:, list(q)] for q in pairs]), 1), axis=0)
    faces = np.unique(np.sort(np.concatenate([t[:, list(q)] for q in triples]), 1), axis=0)
    return len(np.unique(comp[used])), len(used) - len(edges) + len(faces) - len(t)


def image_topology(x: np.ndarray, connectivity: int) -> tuple[int, int]:
    """(components, Euler characteristic) of a voxel set, 26- (3) or 6-connected (1)."""
    from skimage.measure import euler_number

    structure = ndimage.generate_binary_structure(3, connectivity)
    return int(ndimage.label(x, structure)[1]), int(euler_number(x, connectivity=connectivity))


def assert_conforming(mesh: VolumeMesh):
    """Every face of a tetrahedron shared by two, or on a box side; no inverted tetrahedron;
    the volumes sum to the box."""
    t = mesh.tetrahedra
    faces = np.sort(t[:, [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]].reshape(-1, 3), 1)
    uniq, count = np.unique(faces, axis=0, return_counts=True)
    assert count.max() == 2
    lo, hi = -0.5, np.array(mesh.shape) - 0.5
    outer = mesh.points[uniq[count == 1]]  # (K, 3 vertices, 3)
    on_side = ((np.abs(outer - lo) < 1e-9).all(1) | (np.abs(outer - hi) < 1e-9).all(1)).any(1)
    assert on_side.all(), "a face of one tetrahedron inside the box"
    vol = mesh.volumes()
    assert (vol > 0).all() or (vol < 0).all()
    assert np.isclose(np.abs(vol).sum(), np.prod(mesh.shape) * np.prod(mesh.voxel_size))


def assert_faithful(result, labels: np.ndarray, per_voxel: float = 1.0):
    """The report's guarantees, checked independently; fewer tetrahedra than `per_voxel` per
    voxel (in a tiny box, the small triangles of an edge or corner contact weigh more)."""
    mesh, rep = result.mesh, result.report
    assert isinstance(mesh, VolumeMesh) and mesh.shape == labels.shape
    wrong = centre_labels(mesh) != labels
    assert not wrong.any(), f"{wrong.sum()} voxel centres in another label or none"
    assert_conforming(mesh)
    assert rep.ok, rep.summary()
    assert rep.voxels_in_other_label == 0 and rep.voxels_unlocated == 0
    assert rep.hausdorff_surface <= 1.0 and rep.hausdorff_centres <= 1.0
    assert mesh.n_tetrahedra < per_voxel * labels.size  # fewer elements than voxels


# --- the shapes ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, make",
    [("torus", torus), ("hollow ball", hollow_ball), ("diagonal saddles", diagonal_saddles)],
)
def test_binary_shapes_keep_their_topology(name, make):
    x = make()
    r = mesh_image(x, seed=0)
    # 8³ voxels with an edge and a corner contact: 520 tetrahedra (measured), 1.02 per voxel
    assert_faithful(r, x.astype(np.int64), per_voxel=1.25 if name == "diagonal saddles" else 1.0)
    # objects 26-connected, the complement 6-connected (connectivity=2, the default)
    assert closed_topology(r.mesh, 1) == image_topology(x, 3)
    assert closed_topology(r.mesh, 0) == image_topology(~x, 1)
    known = {"torus": (1, 0), "hollow ball": (1, 2), "diagonal saddles": (1, 1)}
    assert image_topology(x, 3) == known[name]
    if name == "hollow ball":
        assert image_topology(~x, 1)[0] == 2  # the cavity stays a cavity


def test_connectivity_1_makes_the_object_6_connected():
    """connectivity=1 reverses the rule: the diagonal contacts no longer join the object (the
    mesh once swapped its labels here, with a report that agreed with itself)."""
    x = diagonal_saddles()
    r = mesh_image(x, connectivity=1, seed=0)
    assert_faithful(r, x.astype(np.int64))
    assert closed_topology(r.mesh, 1) == image_topology(x, 1) == (3, 3)
    assert closed_topology(r.mesh, 0) == image_topology(~x, 3)


def test_labels_touching_with_a_sheet_and_a_rod():
    v = three_labels()
    r = mesh_labels(v, seed=0)
    assert_faithful(r, v)
    assert sorted(np.unique(r.mesh.phase)) == [0, 1, 2, 3, 4]
    for lab in range(5):  # no saddle here: either connectivity gives the answer
        assert closed_topology(r.mesh, lab) == image_topology(v == lab, 1)
    # one conforming surface: the faces between blocks 1 and 2 are faces of both
    between = r.mesh.face_kind == 0
    pairs = {tuple(sorted(p)) for p in r.mesh.face_phase[between].tolist()}
    assert (1, 2) in pairs and (0, 3) in pairs and (0, 4) in pairs
    # each label's volume near its voxels' (measured -0.7 %, -1.3 %, -5.8 %, -11 %: the
    # simplified surface cuts the corners and edges of a block by less than a voxel and thin
    # parts shrink towards their centres; the restoring moves give most of it back: without
    # them -8 %, -8 %, -37 %, -84 %)
    vols = r.report.volumes
    for lab, bound in ((1, 0.03), (2, 0.03), (3, 0.10), (4, 0.20)):
        assert abs(vols[lab][0] / vols[lab][1] - 1) < bound, (lab, vols[lab])


def test_anisotropic_voxels_and_labels_values_kept():
    v = np.zeros((8, 14, 14), np.int64)
    v[2:6, 3:11, 3:11] = 7
    v[3:5, 5:9, 5:9] = -3
    r = mesh_labels(v, voxel_size=(3.0, 1.0, 1.0), seed=1)
    assert_faithful(r, v)
    assert r.mesh.voxel_size == (3.0, 1.0, 1.0)
    assert set(np.unique(r.mesh.phase)) == {-3, 0, 7}
    box = 8 * 3.0 * 14 * 14
    assert np.isclose(np.abs(r.mesh.volumes()).sum(), box)


def test_determinism_under_a_seed_and_stages():
    x = torus()
    seen = []
    gen = morphomesh.mesh_image_steps(x, seed=5)
    while True:
        try:
            seen.append(next(gen)[0])
        except StopIteration as stop:
            a = stop.value
            break
    assert seen == list(VOLUME_STAGES)
    b = mesh_image(x, seed=5)
    assert np.array_equal(a.mesh.points, b.mesh.points)
    assert np.array_equal(a.mesh.tetrahedra, b.mesh.tetrahedra)
    c = mesh_image(x, seed=6)
    assert c.report.ok
    assert "tetrahedra" in repr(a) and "12x20x20" in repr(a)


def test_the_report_fails_on_a_broken_mesh():
    """Break the mesh on purpose: the independent checks and the report both see it."""
    import dataclasses

    from morphomesh._params import resolve_params
    from morphomesh._volume import volume_steps
    from morphomesh._volume._report import volume_report

    x = torus()
    gen = volume_steps(x.astype(np.uint8), resolve_params(None, {"seed": 0}), None)
    try:
        while True:
            next(gen)
    except StopIteration as stop:
        out = stop.value
    mesh = out["mesh"]
    # relabel the tetrahedra nearest the torus's centre line: wrong labels, broken topology
    centre = mesh.points[mesh.tetrahedra].mean(1)
    ring = np.flatnonzero(mesh.phase == 1)
    flip = ring[np.argsort(np.abs(centre[ring, 1] - 9.5))[:40]]
    phase = mesh.phase.copy()
    phase[flip] = 0
    broken = dataclasses.replace(mesh, phase=phase)
    assert (centre_labels(broken) != x).any()
    rep = volume_report(broken, out["rule"], out["fine"], np.array([0, 1]))
    assert not rep.checks["voxel centres"] and not rep.ok
    # move a vertex off the surface by two voxels: the Hausdorff check fails
    pts = mesh.points.copy()
    on_iface = np.unique(mesh.faces[mesh.face_kind == 0])
    pts[on_iface[0]] += 2.0
    moved = dataclasses.replace(mesh, points=pts)
    rep = volume_report(moved, out["rule"], out["fine"], np.array([0, 1]))
    assert not rep.ok


def test_the_report_checks_adjacency_and_junction_curves():
    """Labels that touch in the image touch in the mesh, and the junction curves (three labels,
    or an interface at a box side) stay within a voxel of the image's; each check fails on a
    mesh broken on purpose while the others it does not touch still pass."""
    import dataclasses

    from morphomesh._params import resolve_params
    from morphomesh._volume import rank_values, volume_steps
    from morphomesh._volume._report import volume_report

    v = three_labels()
    gen = volume_steps(v, resolve_params(None, {"seed": 0}), None)
    try:
        while True:
            next(gen)
    except StopIteration as stop:
        out = stop.value
    mesh, rep = out["mesh"], out["report"]
    values = rank_values(out["order"], out["rule"])
    assert rep.checks["adjacency"] and rep.checks["junction curves"] and rep.ok
    assert not rep.adjacency_missing and not rep.adjacency_extra
    assert 0 < rep.junctions["image_to_mesh"] <= 1 and 0 < rep.junctions["mesh_to_image"] <= 1
    assert "junction curves (Hausdorff)" in rep.summary()
    # the faces between labels 1 and 2 said to be between 1 and 0: 1|2 lost, 0|1 kept
    fp = mesh.face_phase.copy()
    between = (np.sort(fp, axis=1) == [1, 2]).all(axis=1)
    assert between.any()
    fp[between] = [1, 0]
    lost = volume_report(dataclasses.replace(mesh, face_phase=fp), out["rule"], out["fine"], values)
    assert lost.adjacency_missing == ["1|2"] and not lost.checks["adjacency"]
    # the junction vertex farthest from the others moved 2 voxels along each axis, towards the
    # box's centre: its curve is then farther than a voxel from the image's
    ends = np.unique(mesh.junction_edges())
    p = mesh.points[ends]
    gap = np.array([np.sort(np.linalg.norm(p - q, axis=1))[1] for q in p])
    j = ends[np.argmax(gap)]
    pts = mesh.points.copy()
    pts[j] += 2.0 * np.sign(np.asarray(v.shape) / 2 - pts[j])
    far = volume_report(dataclasses.replace(mesh, points=pts), out["rule"], out["fine"], values)
    assert far.junctions["mesh_to_image"] > 1 and not far.checks["junction curves"]
    assert far.checks["adjacency"]


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda: mesh_image(np.zeros((20, 20), bool), voxel_size=(1, 1, 1)), "3D volumes"),
        (lambda: mesh_image(np.ones((4, 5, 6), bool), voxel_size=(1, 0, 1)), "positive"),
        (lambda: mesh_image(np.ones((4, 5, 6), bool), voxel_size=(1, 1)), "three numbers"),
        (lambda: mesh_image(np.ones((4, 5, 6), bool), voxel_size=(1, np.nan, 1)), "finite"),
        (lambda: mesh_image(np.ones((4, 5, 6), bool), periodic=True), "periodic"),
        (lambda: mesh_image(np.linspace(0, 1, 120).reshape(4, 5, 6)), "threshold"),
        (lambda: mesh_labels(np.full((4, 5, 6), 0.5)), "whole numbers|integer"),
    ],
)
def test_bad_volume_input_names_the_problem(call, words):
    with pytest.raises((ValueError, TypeError), match=words):
        call()


# --- files -----------------------------------------------------------------------------------

NAMES = {0: "matrix", 1: "shell", 2: "core"}


@pytest.fixture(scope="module")
def nested():
    v = np.zeros((10, 14, 14), np.int32)
    v[2:8, 3:11, 3:11] = 1
    v[4:6, 5:9, 5:9] = 2
    return v, mesh_labels(v, voxel_size=(2.0, 1.0, 1.0), seed=1).mesh


@pytest.mark.parametrize(
    "suffix, kw", [(".msh", {}), (".msh", {"gmsh_version": "4.1"}), (".inp", {}), (".vtu", {}),
                   (".xdmf", {})],
)  # fmt: skip
def test_volume_files_round_trip(tmp_path, nested, suffix, kw):
    if suffix == ".xdmf":
        pytest.importorskip("h5py")
    v, mesh = nested
    path = write_mesh(tmp_path / f"m{suffix}", mesh, phase_names=NAMES, **kw)
    back = read_mesh(path, voxel_size=mesh.voxel_size, phase_names=NAMES)
    assert isinstance(back, VolumeMesh) and back.shape == mesh.shape
    if kw:  # Gmsh 4.1: the nodes entity by entity

        def rows(p):
            return p[np.lexsort(p.T)]

        assert np.allclose(rows(back.points), rows(mesh.points))
    else:
        assert np.allclose(back.points, mesh.points)
    assert np.array_equal(np.sort(back.phase), np.sort(mesh.phase))
    assert np.array_equal(centre_labels(back), v)
    assert len(back.faces) == len(mesh.faces)
    assert_conforming(back)


def test_volume_files_in_meshio_and_physical_frame(tmp_path, nested):
    import meshio

    _, mesh = nested
    m = meshio.read(write_mesh(tmp_path / "m.vtu", mesh, phase_names=NAMES))
    tet = m.cells_dict["tetra"]
    p = m.points[tet]
    vol = np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))
    assert (vol > 0).all()  # positively oriented in (x, y, z)
    assert np.isclose(vol.sum() / 6, 10 * 2.0 * 14 * 14)
    assert np.allclose(m.points.min(0), 0) and np.allclose(m.points.max(0), [14, 14, 20])
    if shutil.which("true") and pytest.importorskip("h5py"):
        cells = meshio.read(write_mesh(tmp_path / "m.xdmf", mesh, phase_names=NAMES))
        facets = meshio.read(tmp_path / "m_facets.xdmf")
        assert len(cells.cells_dict["tetra"]) == mesh.n_tetrahedra
        assert len(facets.cells_dict["triangle"]) == len(mesh.faces)


def test_gmsh_reads_the_volume_msh(tmp_path, nested):
    try:
        import gmsh
    except (ImportError, OSError) as exc:
        pytest.skip(f"gmsh not usable here: {exc}")
    _, mesh = nested
    path = write_mesh(tmp_path / "m.msh", mesh, phase_names=NAMES, gmsh_version="4.1")
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        groups = {gmsh.model.getPhysicalName(d, t): d for d, t in gmsh.model.getPhysicalGroups()}
        n_tet = 0
        for dim, tag in gmsh.model.getPhysicalGroups(3):
            for e in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                types, tags, _ = gmsh.model.mesh.getElements(3, e)
                assert list(types) == [4]  # 4-node tetrahedra
                n_tet += len(tags[0])
    finally:
        gmsh.finalize()
    assert n_tet == mesh.n_tetrahedra
    assert {k for k, d in groups.items() if d == 3} == set(NAMES.values())
    sides = {"left", "right", "bottom", "top", "back", "front"}
    assert sides <= {k for k, d in groups.items() if d == 2}


@pytest.mark.skipif(shutil.which("ccx") is None, reason="CalculiX not installed")
def test_calculix_heat_through_two_layers_is_the_series_conductance(tmp_path):
    """Two labels side by side along x: the heat through the box is A ΔT / (L1/k1 + L2/k2),
    which linear tetrahedra give exactly on a conforming mesh."""
    v = np.zeros((6, 6, 8), np.int32)
    v[:, :, 4:] = 1
    vs = (2.0, 1.0, 0.5)
    mesh = mesh_labels(v, voxel_size=vs, seed=0).mesh
    names = {0: "soft", 1: "hard"}
    k = {"soft": 1.0, "hard": 10.0}
    text = write_mesh(tmp_path / "m.inp", mesh, phase_names=names).read_text()
    for name, kv in k.items():
        text += f"*MATERIAL, NAME=M_{name}\n*CONDUCTIVITY\n{kv!r}\n"
        text += f"*SOLID SECTION, ELSET={name}, MATERIAL=M_{name}\n"
    text += (
        "*STEP\n*HEAT TRANSFER, STEADY STATE\n*BOUNDARY\nleft, 11, 11, 1.0\n"
        "right, 11, 11, 0.0\n*NODE PRINT, NSET=left, TOTALS=ONLY\nRFL\n*END STEP\n"
    )
    (tmp_path / "heat.inp").write_text(text)
    out = subprocess.run(["ccx", "-i", "heat"], cwd=tmp_path, capture_output=True, text=True)
    errors = [line for line in out.stdout.splitlines() if "*ERROR" in line]
    assert out.returncode == 0 and not errors, "\n".join(errors) or out.stdout[-2000:]
    dat = (tmp_path / "heat.dat").read_text()
    m = re.search(r"for set LEFT and time\s+\S+\s*\n\s*\n(.+)\n", dat)
    assert m, dat
    flux = abs(float(m.group(1).split()[0]))
    area = 6 * vs[1] * 6 * vs[0]
    length = 4 * vs[2]
    expected = area / (length / k["soft"] + length / k["hard"])
    print(f"CalculiX {flux:.9g}, series conductance {expected:.9g}")
    assert flux == pytest.approx(expected, rel=1e-6)


# --- the command -----------------------------------------------------------------------------


def test_the_command_meshes_a_stack_as_a_volume(tmp_path):
    import json
    import sys

    import tifffile

    v = np.zeros((10, 14, 14), np.uint8)
    v[2:8, 3:11, 3:11] = 1
    v[4:6, 5:9, 5:9] = 2
    tifffile.imwrite(tmp_path / "stack.tif", v, photometric="minisblack")

    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "morphomesh", "-q", *args],
            capture_output=True, text=True, timeout=600, cwd=tmp_path,
        )  # fmt: skip

    out = run("stack.tif", "--labels", "--voxel-size", "2,1,1", "-o", "m.inp",
              "--report", "r.json")  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "10 x 14 x 14 voxels" in out.stdout and "tetrahedra" in out.stdout
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["ok"] and rep["voxels_in_other_label"] == 0
    back = read_mesh(tmp_path / "m.inp", voxel_size=(2, 1, 1))
    assert np.array_equal(centre_labels(back), v)
    assert "*ELEMENT, TYPE=C3D4" in (tmp_path / "m.inp").read_text()
    for args, words in (
        (("--voxel-size", "1,0,1"), "--voxel-size must be positive"),
        (("--voxel-size", "1,2"), "three numbers"),
        (("--overlay", "o.png"), "--overlay draws a 2D image"),
        (("--abaqus-element", "CPS3", "-o", "x.inp"), "is a triangle"),
        (("-o", "x.mesh"), "not written as Medit"),
        (("--pixel-size", "2"), "--voxel-size"),
    ):
        out = run("stack.tif", "--labels", *args)
        assert out.returncode == 2 and words in out.stderr, (args, out.stderr)
        assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.inp", "r.json", "stack.tif"]
    # --planes: each plane a 2D mesh, as morphomesh batch does
    out = run("stack.tif", "--labels", "--planes", "-o", "planes", "--workers", "1")
    assert out.returncode == 0, out.stderr
    names = sorted(p.name for p in (tmp_path / "planes").iterdir())
    assert names == sorted(
        [f"stack_z{k:03d}.{e}" for k in range(10) for e in ("msh", "json")] + ["summary.csv"]
    )
    assert isinstance(read_mesh(tmp_path / "planes" / "stack_z005.msh"), morphomesh.Mesh)
    out = run("stack.tif", "--planes", "--report", "r2.json", "-o", "p2")
    assert out.returncode == 2 and "--report is for one mesh" in out.stderr


def test_dolfinx_reads_the_volume_xdmf_and_gives_the_series_conductance(tmp_path):
    """The docs' FEniCSx volume example, run by Debian's dolfinx on the two .xdmf files."""
    pytest.importorskip("h5py")
    ok = subprocess.run(["/usr/bin/python3", "-c", "import dolfinx"], capture_output=True)
    if ok.returncode != 0:
        pytest.skip("dolfinx not installed for /usr/bin/python3 (python3-dolfinx)")
    from pathlib import Path

    v = np.zeros((6, 6, 8), np.int32)
    v[:, :, 4:] = 1
    vs = (2.0, 1.0, 0.5)
    mesh = mesh_labels(v, voxel_size=vs, seed=0).mesh
    path = write_mesh(tmp_path / "cell.xdmf", mesh)
    script = Path(__file__).resolve().parents[1] / "docs" / "examples"
    out = subprocess.run(
        ["/usr/bin/python3", str(script / "dolfinx_volume_conduction.py"), str(path),
         "1=1.0,2=10.0"],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    flux = float(re.search(r"left side: (\S+)", out.stdout).group(1))
    expected = (6 * vs[1] * 6 * vs[0]) / (4 * vs[2] / 1.0 + 4 * vs[2] / 10.0)
    assert f"{mesh.n_tetrahedra} tetrahedra" in out.stdout
    assert flux == pytest.approx(expected, rel=1e-8)


def test_batch_meshes_stacks_as_volumes(tmp_path):
    import csv

    import tifffile

    from morphomesh.batch import VOLUME_SUMMARY_FIELDS, batch_mesh

    v = np.zeros((8, 12, 12), np.uint8)
    v[2:6, 3:9, 3:9] = 1
    v[3:5, 5:7, 4:8] = 2
    for name in ("a", "b"):
        tifffile.imwrite(tmp_path / f"{name}.tif", v, photometric="minisblack")
    out = tmp_path / "out"
    rows = batch_mesh([str(tmp_path / "*.tif")], out, suffix=".vtu", labels=True, workers=1,
                      volumes=True, voxel_size=(2.0, 1.0, 1.0), seed=0)  # fmt: skip
    assert [r["ok"] for r in rows] == [True, True], rows
    back = read_mesh(out / "a.vtu", voxel_size=(2.0, 1.0, 1.0))
    assert isinstance(back, VolumeMesh) and np.array_equal(centre_labels(back), v)
    with open(out / "summary.csv") as f:
        table = list(csv.DictReader(f))
    assert tuple(table[0]) == VOLUME_SUMMARY_FIELDS and table[0]["topology_kept"] == "True"
    with pytest.raises(ValueError, match="voxel_size is for volumes"):
        batch_mesh([str(tmp_path / "a.tif")], out, voxel_size=(1, 1, 1))
    with pytest.raises(ValueError, match="Medit"):
        batch_mesh([str(tmp_path / "a.tif")], out, suffix=".mesh", volumes=True)


def test_voxel_size_from_the_tiff_metadata(tmp_path):
    """A stack given no --voxel-size takes its OME or ImageJ voxel size (and says so); the
    option overrides it; a TIFF without one, a PNG, a damaged size: cubes of side 1."""
    import json
    import sys

    import tifffile

    from morphomesh.batch import batch_mesh
    from morphomesh.io.images import read_voxel_size

    v = np.zeros((6, 10, 12), np.uint8)
    v[1:5, 3:7, 4:9] = 1
    tifffile.imwrite(tmp_path / "ij.tif", v, imagej=True, resolution=(2.0, 4.0),
                     metadata={"spacing": 3.0, "unit": "um", "axes": "ZYX"})  # fmt: skip
    tifffile.imwrite(tmp_path / "ome.tif", v, ome=True,
                     metadata={"axes": "ZYX", "PhysicalSizeX": 0.5, "PhysicalSizeY": 0.25,
                               "PhysicalSizeZ": 2.0, "PhysicalSizeXUnit": "µm"})  # fmt: skip
    tifffile.imwrite(tmp_path / "plain.tif", v, photometric="minisblack")
    tifffile.imwrite(tmp_path / "zero.tif", v, ome=True,
                     metadata={"axes": "ZYX", "PhysicalSizeX": 0.0})  # fmt: skip
    assert read_voxel_size(tmp_path / "ij.tif") == ((3.0, 0.25, 0.5), "um", "ImageJ")
    assert read_voxel_size(tmp_path / "ome.tif") == ((2.0, 0.25, 0.5), "µm", "OME")
    assert read_voxel_size(tmp_path / "plain.tif") is None
    assert read_voxel_size(tmp_path / "zero.tif") is None  # not a voxel size

    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "morphomesh", "-q", *args],
            capture_output=True, text=True, timeout=600, cwd=tmp_path,
        )  # fmt: skip

    def extent(path):  # of the points as written, (x, y, z)
        import meshio

        pts = meshio.read(tmp_path / path).points
        return tuple(float(v) for v in np.round(pts.max(0) - pts.min(0), 6))

    out = run("ome.tif", "--labels", "-o", "ome.vtu", "--report", "r.json")
    assert out.returncode == 0, out.stderr
    assert "voxel size from the TIFF's OME metadata: 2,0.25,0.5 µm" in out.stdout
    assert json.loads((tmp_path / "r.json").read_text())["ok"]
    # the physical box: 12 x 0.5 by 10 x 0.25 by 6 x 2, in the file's (x, y, z)
    assert extent("ome.vtu") == (6.0, 2.5, 12.0)
    out = run("ij.tif", "--labels", "-o", "ij.vtu", "--voxel-size", "1,1,1")
    assert out.returncode == 0 and "metadata" not in out.stdout  # the option wins
    assert extent("ij.vtu") == (12.0, 10.0, 6.0)
    out = run("plain.tif", "--labels", "-o", "plain.vtu")
    assert out.returncode == 0 and "metadata" not in out.stdout
    assert extent("plain.vtu") == (12.0, 10.0, 6.0)
    rows = batch_mesh([str(tmp_path / "ij.tif"), str(tmp_path / "plain.tif")], tmp_path / "b",
                      suffix=".vtu", labels=True, workers=1, volumes=True)  # fmt: skip
    assert [r["voxel_size"] for r in rows] == ["3,0.25,0.5", "1,1,1"], rows
    assert extent("b/ij.vtu") == (6.0, 2.5, 18.0)


def test_tetgen_leaves_no_file_behind_when_it_refuses_a_surface(tmp_path, monkeypatch):
    """TetGen writes _skipped.node/.face into the working directory when the surface
    intersects itself: the error stays, the files go (a file of that name already there
    stays)."""
    pytest.importorskip("tetgen")
    from morphomesh._volume._tetra import tetrahedralize

    corner = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    pts = np.concatenate([corner, corner + 0.3])  # two tetrahedra that cut each other
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    faces = np.concatenate([faces, faces + 4])
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RuntimeError, match="self-intersections"):
        tetrahedralize(pts, faces)
    assert list(tmp_path.iterdir()) == []
    # files of those names that TetGen does not touch (a surface it accepts) stay
    for name in ("_skipped.node", "_skipped.face"):
        (tmp_path / name).write_text("mine")
    nodes, tets = tetrahedralize(corner, faces[:4])
    assert len(tets) >= 1
    assert [(tmp_path / n).read_text() for n in ("_skipped.node", "_skipped.face")] == ["mine"] * 2


#: A random 10×11×9 volume of four labels (a fuzz case): with voxels of 0.5×3×3, TetGen lost the
#: diagonal of two surface triangles in physical space without a word.
_LOST_DIAGONAL = (
    "eNotkwsWxCAIA/nc/84yE1/drgqEEOhuDaurp3r31v3XTE3tLBd3Wly256y3O+/urfM8n7Pf+VwLjPvVj5wYujHsXV/A"
    "hRF9LjN9S7w7AngZuEnmezA2cNjv8RaEJs9e/JLk2Lb84LWbgKEoN/haGOzNXi34GDHQcgduC0FdigHz4bbDUcRUybt+"
    "1kK+rexxdoUoIlC4ooY0hMaIQYX+GCsFUG6LFrgLCvVSl+ilXBWyFSqcaeMF4Ghqu1bh2VRqWWOfTYBYpOmWLPoehaIU"
    "TYQh8JapsFEFNOgmKOUwyMxjp8WkHsfq/zp4pZhYPvGi/HFUxhniPWG+yAjwaiIi4xLZ4btWOs6h7bc8R06ppatsRjgB"
    "rX4oq6QqC76lq4xFZ8rtPEGkjwQdkdWu/4QrVAbYD0ZOad3IWsGdjSgOiiNSobP5ajaMuFV3x8DvMzfjENRvlK2bEJyM"
    "M6/65R/jeV14BdI="
)


def test_a_surface_triangle_tetgen_loses_in_physical_space_is_kept(monkeypatch):
    """Every surface triangle is a face of the tetrahedra: where TetGen loses one in physical
    space (anisotropic voxels), the complex is tetrahedralised again in voxel space; with no
    way to keep it, a clear error."""
    pytest.importorskip("tetgen")
    import base64
    import zlib

    from morphomesh._volume import _tetra

    v = np.frombuffer(zlib.decompress(base64.b64decode(_LOST_DIAGONAL)), np.uint8)
    v = v.reshape(10, 11, 9).astype(np.int64)
    r = mesh_labels(v, voxel_size=(0.5, 3.0, 3.0), seed=5)
    assert_faithful(r, v, per_voxel=100.0)  # a random-voxel box: fidelity, not economy
    # TetGen that always loses a triangle: refused by name, with or without a voxel size
    real = _tetra._tetgen
    corner = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])

    def lossy(pts, tri, *args):
        nodes, tets = real(pts, tri, *args)
        return nodes, tets[:0]

    monkeypatch.setattr(_tetra, "_tetgen", lossy)
    for vs in (None, (0.5, 3.0, 3.0)):
        with pytest.raises(RuntimeError, match="did not keep 4 of the 4 surface triangles"):
            _tetra.tetrahedralize(corner, faces, voxel_size=vs)


def test_triangle_keys_past_two_million_nodes():
    """The keys that match surface triangles to tetrahedron faces take any node ids: a product
    key (a n + b) n + c passes 2^63 beyond two million nodes and wraps, and with n = 2^32 the
    triangles (1, 5, x) and (2, 5, x) would share one. Equal triangles in any order match,
    others do not."""
    from morphomesh._geometry import triangle_keys
    from morphomesh._volume._tetra import _missing_faces

    x = 2**32 - 1
    tets = np.array([[1, 5, x, 6], [7, 8, 9, 10]], np.int64)
    tris = np.array([[x, 1, 5], [2, 5, x], [10, 9, 8]], np.int64)
    tk, fk = triangle_keys(tris, np.sort(tets[:, [0, 1, 2]], 1))
    assert tk[0] == fk[0] and tk[1] != fk[0]
    assert _missing_faces(tets, tris) == 1  # (2, 5, x) is no face


def test_junction_edges_are_where_three_labels_or_a_side_meet():
    """Two cubes side by side in the background: one closed junction curve around their contact
    face, every vertex of it among tetrahedra of all three labels; nested cubes: none; a cube
    through the box: its interface's rim on the sides."""
    v = np.zeros((10, 14, 18), np.int64)
    v[2:8, 3:11, 3:9] = 1
    v[2:8, 3:11, 9:15] = 2
    m = mesh_labels(v, seed=0, report=False).mesh
    e = m.junction_edges()
    assert len(e) >= 4
    ids = np.unique(e)
    assert np.all(np.bincount(e.ravel())[ids] == 2)  # a closed loop
    P = m.points[ids]
    assert np.allclose(P[:, 2], 8.5)  # on the contact plane, within a voxel of its rim
    to_rim = np.minimum.reduce([P[:, 0] - 1.5, 7.5 - P[:, 0], P[:, 1] - 2.5, 10.5 - P[:, 1]])
    assert np.all(to_rim > -1e-9) and np.all(to_rim <= 1.0)
    for k in ids:
        assert set(np.unique(m.phase[(m.tetrahedra == k).any(1)])) == {0, 1, 2}
    nested = np.zeros((10, 14, 14), np.int64)
    nested[2:8, 3:11, 3:11] = 1
    nested[4:6, 5:9, 5:9] = 2
    assert len(mesh_labels(nested, seed=0, report=False).mesh.junction_edges()) == 0
    rod = np.zeros((8, 10, 10), np.int64)
    rod[:, 3:7, 3:7] = 1  # through the box from plane 0 to the last
    e = mesh_labels(rod, seed=0, report=False).mesh.junction_edges()
    z = mesh_labels(rod, seed=0, report=False).mesh.points[np.unique(e), 0]
    assert len(e) and np.all(np.isclose(z, -0.5) | np.isclose(z, 7.5))


def test_gmsh_optimisation_lifts_the_dihedral_angles_and_keeps_the_surface(monkeypatch):
    """gmsh's optimiser moves interior nodes and swaps inside each label only: the surface
    nodes and triangles are the same as without it, the report still passes, and the 5th
    percentile of the smallest dihedral angle rises (measured on this ball: 12.1 -> 17.4°, the
    smallest 3.5 -> 7.3°);
    a caller's own gmsh session and options are left as they were."""
    gmsh = pytest.importorskip("gmsh")
    from morphomesh._volume import _pipeline

    v = hollow_ball().astype(np.int32)
    on = mesh_labels(v, seed=0)
    assert on.mesh.info["optimised"] and on.report.ok
    monkeypatch.setattr(
        _pipeline,
        "optimize_tetrahedra",
        lambda nodes, tets, rank, *a, **k: (nodes, tets, rank, False),
    )
    off = mesh_labels(v, seed=0)
    assert not off.mesh.info["optimised"] and off.report.ok
    ns = len(on.surface.coords)
    assert np.array_equal(on.mesh.points[:ns], off.mesh.points[:ns])
    assert np.array_equal(on.mesh.faces, off.mesh.faces)
    assert not np.array_equal(on.mesh.points[ns:], off.mesh.points[ns : len(on.mesh.points)])
    assert on.report.p5_dihedral >= off.report.p5_dihedral + 3.0
    assert on.report.min_dihedral >= off.report.min_dihedral
    monkeypatch.undo()
    # the caller's gmsh: its model and options survive
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.model.add("mine")
        gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.OptimizeThreshold", 0.2)
        again = mesh_labels(v, seed=0, report=False)
        assert gmsh.model.getCurrent() == "mine"
        assert gmsh.model.getEntities(3) == [(3, 1)]
        assert gmsh.option.getNumber("Mesh.OptimizeThreshold") == 0.2
    finally:
        gmsh.finalize()
    assert np.array_equal(again.mesh.points, on.mesh.points)
    assert np.array_equal(again.mesh.tetrahedra, on.mesh.tetrahedra)


def test_without_a_working_gmsh_the_tetrahedra_are_tetgen_s(monkeypatch):
    """A gmsh that cannot load (no wheel, or its library missing a system library: OSError)
    or that fails leaves TetGen's tetrahedra, a valid mesh, with a warning for the failure."""
    import builtins
    import sys

    pytest.importorskip("gmsh")
    v = hollow_ball().astype(np.int32)
    real_import = builtins.__import__

    def no_gmsh(name, *a, **k):
        if name == "gmsh":
            raise OSError("libGLU.so.1: cannot open shared object file")
        return real_import(name, *a, **k)

    monkeypatch.delitem(sys.modules, "gmsh")
    monkeypatch.setattr(builtins, "__import__", no_gmsh)
    r = mesh_labels(v, seed=0)
    assert not r.mesh.info["optimised"] and r.report.ok
    monkeypatch.undo()
    import gmsh

    def broken(*a, **k):
        raise Exception("gmsh: something went wrong")

    monkeypatch.setattr(gmsh.model.mesh, "optimize", broken)
    with pytest.warns(RuntimeWarning, match="not optimised"):
        r2 = mesh_labels(v, seed=0)
    assert not r2.mesh.info["optimised"] and r2.report.ok
    assert np.array_equal(r2.mesh.tetrahedra, r.mesh.tetrahedra)
    assert not gmsh.isInitialized()  # finalised after the failure too
