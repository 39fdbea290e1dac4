import dataclasses
import os

import numpy as np
import pytest

import morphomesh
from morphomesh.io import mesh_files, read_mesh, to_meshio, write_mesh

FORMATS = [
    (".msh", {}),
    (".msh", {"gmsh_version": "4.1"}),
    (".vtu", {}),
    (".inp", {}),
    (".mesh", {}),
]
try:
    import h5py  # noqa: F401

    FORMATS.append((".xdmf", {}))
except ImportError:
    pass


@pytest.fixture(scope="module")
def mesh():
    return morphomesh.mesh_image(morphomesh.article_shape(), report=False).mesh


def _by_centroid(m):
    c = np.round(m.points[m.triangles].mean(1), 6)
    o = np.lexsort(c.T)
    return c[o], m.phase[o]


def _edges_by_side(m):
    mid = np.round(m.points[m.edges].mean(1), 6)
    o = np.lexsort(mid.T)
    return mid[o], m.edge_side[o]


@pytest.mark.parametrize("suffix, kw", FORMATS)
def test_round_trip(tmp_path, mesh, suffix, kw):
    path = tmp_path / f"out{suffix}"
    write_mesh(path, mesh, pixel_size=0.25, **kw)
    back = read_mesh(path, pixel_size=0.25)
    assert back.shape == mesh.shape
    ca, pa = _by_centroid(mesh)
    cb, pb = _by_centroid(back)
    assert np.allclose(ca, cb) and np.array_equal(pa, pb)
    ea, sa = _edges_by_side(mesh)
    eb, sb = _edges_by_side(back)
    assert np.allclose(ea, eb) and np.array_equal(sa, sb)
    extra = ["out.h5", "out_facets.xdmf", "out_facets.h5"] if suffix == ".xdmf" else []
    assert sorted(os.listdir(tmp_path)) == sorted([path.name, *extra])
    assert [p.name for p in mesh_files(path)] == [path.name, *extra]


@pytest.mark.parametrize("suffix, kw", FORMATS)
@pytest.mark.parametrize("stem", [" lead", "two  spaces ", "\tt"])
def test_names_with_spaces_are_kept_exactly(tmp_path, mesh, suffix, kw, stem):
    """The file and its sidecar keep the exact name (a leading space included), and read_mesh
    finds the sidecar the writer wrote."""
    path = tmp_path / f"{stem}{suffix}"
    write_mesh(path, mesh, **kw)
    sidecars = {f"{stem}.h5", f"{stem}_facets.xdmf", f"{stem}_facets.h5"}
    expect = {path.name} | (sidecars if suffix == ".xdmf" else set())
    assert set(os.listdir(tmp_path)) == expect
    order = [path.name] + ([f"{stem}.h5", f"{stem}_facets.xdmf", f"{stem}_facets.h5"]
                           if suffix == ".xdmf" else [])  # fmt: skip
    assert [p.name for p in morphomesh.io.mesh_files(path)] == order
    back = read_mesh(path)
    assert np.array_equal(_by_centroid(back)[1], _by_centroid(mesh)[1])


def test_xdmf_refuses_a_colon_in_its_name(tmp_path, mesh):
    """An XDMF file names its HDF5 data FILE:/DATASET: a ':' in the name cannot be read."""
    pytest.importorskip("h5py")
    with pytest.raises(ValueError, match="cannot hold a ':'"):
        write_mesh(tmp_path / "a:b.xdmf", mesh)
    assert os.listdir(tmp_path) == []
    write_mesh(tmp_path / "a:b.msh", mesh)  # one file, nothing to name


def test_physical_coordinates_groups_and_areas(mesh):
    s = 0.5
    m = to_meshio(mesh, pixel_size=s, phase_names={0: "matrix", 1: "particles"}, file_format="gmsh")
    H, W = mesh.shape
    assert np.isclose(m.points[:, 0].min(), 0) and np.isclose(m.points[:, 0].max(), W * s)
    assert np.isclose(m.points[:, 1].min(), 0) and np.isclose(m.points[:, 1].max(), H * s)
    names = set(m.field_data)
    assert {"matrix", "particles", "interface", "left", "right", "bottom", "top"} <= names
    assert m.field_data["particles"].tolist() == [2, 2] and m.field_data["left"][1] == 1
    # triangles counter-clockwise in (x, y); each phase's area = its pixel count x s²
    mask = morphomesh.article_shape()
    for block, tag in zip(m.cells, m.cell_data["gmsh:physical"], strict=True):
        if block.type != "triangle":
            continue
        P = m.points[block.data][:, :, :2]
        u, v = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
        a = 0.5 * (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
        assert (a > 0).all()
        npx = mask.sum() if tag[0] == 2 else (~mask).sum()
        assert abs(a.sum() - npx * s * s) < 0.05 * npx * s * s
    # the left side's edges are at x = 0
    left = [
        b
        for b, t in zip(m.cells, m.cell_data["gmsh:physical"], strict=True)
        if b.type == "line" and t[0] == 103
    ][0]
    assert np.allclose(m.points[left.data][:, :, 0], 0)


def test_abaqus_sets(tmp_path, mesh):
    path = write_mesh(
        tmp_path / "a.inp", mesh, phase_names={0: "matrix", 1: "particles"}, abaqus_element="CPE3"
    )
    text = path.read_text()
    for name in ("matrix", "particles"):
        assert f"*ELEMENT, TYPE=CPE3, ELSET={name}" in text
    assert text.count("*ELEMENT") == 2  # triangles only: no section-less line elements
    for name in ("interface", "left", "right", "bottom", "top"):
        assert f"*NSET, NSET={name}\n" in text
        assert f"*SURFACE, NAME={name}, TYPE=ELEMENT\n" in text
    assert "*SURFACE, NAME=interface_B, TYPE=ELEMENT\n" in text
    back = read_mesh(path, phase_names={0: "matrix", 1: "particles"})
    assert set(np.unique(back.phase)) == {0, 1}


@pytest.mark.parametrize(
    "kw, exc, words",
    [
        ({"pixel_size": 0}, ValueError, "pixel_size must be a finite number > 0"),
        ({"pixel_size": float("inf")}, ValueError, "pixel_size"),
        ({"pixel_size": "a"}, TypeError, "pixel_size must be a number"),
        ({"gmsh_version": "3"}, ValueError, "gmsh_version"),
        ({"abaqus_element": "C3D4"}, ValueError, "abaqus_element"),
        ({"phase_names": {1: "my particles"}}, ValueError, "no spaces"),
    ],
)
def test_bad_arguments(tmp_path, mesh, kw, exc, words):
    with pytest.raises(exc, match=words):
        write_mesh(tmp_path / "a.msh", mesh, **kw)
    assert not list(tmp_path.iterdir())


def test_unknown_suffix_and_unwritable_folder(tmp_path, mesh):
    with pytest.raises(ValueError, match="unknown mesh format '.stl'"):
        write_mesh(tmp_path / "a.stl", mesh)
    with pytest.raises(OSError, match="does not exist"):
        write_mesh(tmp_path / "missing" / "a.msh", mesh)
    import morphomesh.io._atomic as mio

    orig = mio.os.access
    try:  # root ignores permission bits, so the check is exercised through os.access
        mio.os.access = lambda p, mode: False
        with pytest.raises(OSError, match="not writable"):
            write_mesh(tmp_path / "a.msh", mesh)
    finally:
        mio.os.access = orig
    assert not list(tmp_path.iterdir())


def test_failed_write_leaves_no_file(tmp_path, mesh, monkeypatch):
    import meshio

    def boom(self, *a, **k):
        with open(a[0], "w") as f:
            f.write("half")
        raise RuntimeError("disk full")

    monkeypatch.setattr(meshio.Mesh, "write", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_mesh(tmp_path / "a.vtu", mesh)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("version", ["2.2", "4.1"])
def test_msh_opens_in_gmsh_with_physical_groups(tmp_path, mesh, version):
    try:
        import gmsh
    except (ImportError, OSError) as exc:  # the wheel loads a shared library
        pytest.skip(f"gmsh not usable here: {exc}")
    path = write_mesh(
        tmp_path / "a.msh", mesh, gmsh_version=version, phase_names={0: "matrix", 1: "particles"}
    )
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        groups = {gmsh.model.getPhysicalName(d, t): d for d, t in gmsh.model.getPhysicalGroups()}
        assert groups["matrix"] == 2 and groups["particles"] == 2
        for side in ("left", "right", "bottom", "top", "interface"):
            assert groups[side] == 1
        types, tags, _ = gmsh.model.mesh.getElements(2)
        assert sum(len(t) for t in tags) == mesh.n_triangles
    finally:
        gmsh.finalize()


@pytest.fixture(scope="module")
def labelled():
    lab = np.zeros((40, 48), np.int64)
    lab[4:20, 4:22] = -3
    lab[20:36, 22:44] = 65535
    lab[4:20, 22:44] = 7
    return lab, morphomesh.mesh_labels(lab, report=False).mesh


@pytest.mark.parametrize("suffix", [".msh", ".vtu", ".xdmf", ".inp"])
def test_labelled_round_trip_keeps_the_label_values(tmp_path, labelled, suffix):
    lab, mesh = labelled
    back = read_mesh(write_mesh(tmp_path / f"l{suffix}", mesh, pixel_size=0.5), pixel_size=0.5)
    assert back.n_triangles == mesh.n_triangles
    assert sorted(np.unique(back.phase).tolist()) == [-3, 0, 7, 65535]
    assert np.array_equal(np.sort(back.phase), np.sort(mesh.phase))


def test_medit_references_are_the_label_values(tmp_path, labelled):
    """Medit keeps each triangle's label value as its reference and reads it back; a label no
    reference can hold (negative, or past 32 bits) is refused, naming it."""
    lab, mesh = labelled
    with pytest.raises(ValueError, match=r"Medit.*0 to 2147483647; label -3 is not"):
        write_mesh(tmp_path / "l.mesh", mesh)
    assert not (tmp_path / "l.mesh").exists()
    for shift in (3, 2**31 - 1 - 65535):  # labels 0, 3, 10, 65538; up to 2**31 - 1
        shifted = dataclasses.replace(mesh, phase=mesh.phase + shift)
        path = write_mesh(tmp_path / f"s{shift}.mesh", shifted)
        text = path.read_text().split("Triangles\n")[1:]
        refs = {int(line.split()[-1]) for block in text for line in block.splitlines()[1:]
                if len(line.split()) == 4}  # fmt: skip
        assert refs == set(np.unique(shifted.phase).tolist())
        back = read_mesh(path)
        assert np.array_equal(np.sort(back.phase), np.sort(shifted.phase))
        assert np.array_equal(_by_centroid(back)[1], _by_centroid(shifted)[1])
    too_big = dataclasses.replace(mesh, phase=mesh.phase + 2**31 - 65535)
    with pytest.raises(ValueError, match="label 2147483648 is not"):
        write_mesh(tmp_path / "big.mesh", too_big)


def test_labelled_groups_per_label_and_interface_pair(tmp_path, labelled):
    lab, mesh = labelled
    m = to_meshio(mesh, file_format="gmsh")
    surfaces = {k for k, v in m.field_data.items() if v[1] == 2}
    curves = {k for k, v in m.field_data.items() if v[1] == 1}
    assert surfaces == {"label_m3", "label_0", "label_7", "label_65535"}
    pairs = {tuple(sorted(p)) for p in morphomesh.boundary_graph(lab).chain_labels.tolist()}
    expect = {"interface_" + "_".join(str(v) if v >= 0 else f"m{-v}" for v in p) for p in pairs}
    assert curves == expect | {"left", "right", "bottom", "top"}
    named = to_meshio(mesh, file_format="gmsh", phase_names={7: "fibre", 0: "matrix"})
    assert {"fibre", "matrix", "interface_matrix_fibre"} <= set(named.field_data)
    # tags never collide, even with 100 labels or more
    many = np.arange(120).reshape(10, 12).repeat(4, 0).repeat(4, 1)
    mm = morphomesh.mesh_labels(many, report=False).mesh
    tags = [int(v[0]) for v in to_meshio(mm, file_format="gmsh").field_data.values()]
    assert len(tags) == len(set(tags))


def _inp_numbers(text):
    """The coordinate fields of the *NODE block of an Abaqus file."""
    block = text.split("*NODE\n")[1].split("*")[0]
    return [f.strip() for line in block.splitlines() for f in line.split(",")[1:]]


@pytest.mark.parametrize("pixel", [1.0, 0.25, 0.1, 1e-6])
def test_abaqus_numbers_fit_20_characters(tmp_path, mesh, pixel):
    """CalculiX and Abaqus read 20 characters of a number: every coordinate fits, and reads
    back to the double written (the few that need 17 digits and an exponent within 1e-15)."""
    path = write_mesh(tmp_path / "a.inp", mesh, pixel_size=pixel)
    fields = _inp_numbers(path.read_text())
    assert max(len(f) for f in fields) <= 20
    xy = np.array([float(f) for f in fields]).reshape(-1, 2)
    exact = to_meshio(mesh, pixel_size=pixel, file_format="abaqus").points
    assert np.allclose(xy, exact, rtol=1e-15, atol=0)


def test_abaqus_float_is_short_and_exact_where_it_can_be():
    from morphomesh.io._abaqus import abaqus_float as _abaqus_float

    rng = np.random.default_rng(1)
    for x in rng.uniform(0.01, 1e6, 2000).tolist() + [0.0, -0.0, 0.1 + 0.2, 1e22, 5e-324]:
        text = _abaqus_float(x)
        assert len(text) <= 20 and float(text) == x and text == min(text, repr(x), key=len)
    for x in rng.uniform(1e-9, 1e-4, 2000).tolist():
        text = _abaqus_float(x)
        assert len(text) <= 20 and abs(float(text) - x) <= 1e-15 * x
    for x in (-1.2345678901234567e-5, 1.2345678901234567e-10):  # 15 digits fit
        assert abs(float(_abaqus_float(x)) - x) <= 1e-14 * abs(x)
    assert _abaqus_float(2.5e-7) == "2.5e-7"  # exponents unpadded
    with pytest.raises(ValueError, match="cannot write nan"):
        _abaqus_float(float("nan"))


def _surface_check(path, mesh, names, first_side):
    """Every surface's faces are exactly its edge set's edges, on the side it names."""
    from morphomesh.io._abaqus import read_abaqus as _read_abaqus
    from morphomesh.io._names import edge_set_index as _edge_set_index

    node_id, xy, elements, etype, elsets, surfaces, spelled, _ = _read_abaqus(path)
    assert set(etype.values()) == {"CPS3"}  # triangles only
    phase_of = {e: name for name, ids in elsets.items() for e in ids if name in first_side}
    for name, idx, pair in _edge_set_index(mesh, names, custom=False):
        want = {tuple(sorted(e)) for e in (mesh.edges[idx] + 1).tolist()}
        sides = [name] if pair is None else [name, name + "_B"]
        for k, sname in enumerate(sides):
            faces = surfaces[sname.upper()]
            got = [tuple(sorted((elements[e][f - 1], elements[e][f % 3]))) for e, f in faces]
            assert len(got) == len(want) and set(got) == want, sname
            if pair is not None:  # the side of the first label, then of the second
                assert {phase_of[e] for e, _ in faces} == {names[pair[k]].upper()}
        nset = text_nset(path, name)
        assert nset == {n for e in want for n in e}


def text_nset(path, name):
    text = path.read_text()
    block = text.split(f"*NSET, NSET={name}\n")[1].split("*")[0]
    return {int(v) for v in block.replace("\n", ",").split(",") if v.strip()}


def test_abaqus_surfaces_lie_on_their_edges_and_sides(tmp_path, mesh, labelled):
    from morphomesh.io._names import label_name

    path = write_mesh(tmp_path / "a.inp", mesh)
    names = {0: "complement", 1: "object"}
    _surface_check(path, mesh, names, {"COMPLEMENT", "OBJECT"})
    _, lab_mesh = labelled
    path = write_mesh(tmp_path / "l.inp", lab_mesh)
    names = {p: label_name(p) for p in (-3, 0, 7, 65535)}
    _surface_check(path, lab_mesh, names, {n.upper() for n in names.values()})
    assert "*SURFACE, NAME=interface_m3_0_B, TYPE=ELEMENT" in path.read_text()


@pytest.mark.parametrize(
    "phase_names, words",
    [
        ({0: "2nd", 1: "x"}, "start with a letter"),
        ({0: "matrix", 1: "p" * 81}, "up to 80"),
        ({0: "Matrix", 1: "matrix"}, "ignore case"),
    ],
)
def test_abaqus_names_must_be_identifiers(tmp_path, mesh, phase_names, words):
    with pytest.raises(ValueError, match=words):
        write_mesh(tmp_path / "a.inp", mesh, phase_names=phase_names)
    assert not list(tmp_path.iterdir())
    write_mesh(tmp_path / "a.msh", mesh, phase_names=phase_names)  # other formats take them


def test_abaqus_heat_transfer_elements(tmp_path, mesh):
    path = write_mesh(tmp_path / "a.inp", mesh, abaqus_element="DC2D3")
    assert path.read_text().count("*ELEMENT, TYPE=DC2D3") == 2
    assert read_mesh(path).n_triangles == mesh.n_triangles


def test_files_of_morphomesh_0_1_still_read(tmp_path, mesh):
    """Abaqus files with T2D2 line elements for the edge sets, and XDMF files with one mixed
    grid, as morphomesh 0.1 wrote them through meshio."""
    from meshio.abaqus import _abaqus

    m = to_meshio(mesh, pixel_size=0.25, file_format="abaqus")
    saved = dict(_abaqus.meshio_to_abaqus_type)
    try:
        _abaqus.meshio_to_abaqus_type.update(triangle="CPS3", line="T2D2")
        m.write(tmp_path / "old.inp", file_format="abaqus")
    finally:
        _abaqus.meshio_to_abaqus_type.update(saved)
    assert "T2D2" in (tmp_path / "old.inp").read_text()
    olds = [tmp_path / "old.inp"]
    if FORMATS[-1][0] == ".xdmf":
        to_meshio(mesh, pixel_size=0.25, file_format="xdmf").write(tmp_path / "old.xdmf")
        assert 'TopologyType="Mixed"' in (tmp_path / "old.xdmf").read_text()
        olds.append(tmp_path / "old.xdmf")
    for path in olds:
        back = read_mesh(path, pixel_size=0.25)
        assert np.allclose(_by_centroid(back)[0], _by_centroid(mesh)[0])
        assert np.array_equal(_by_centroid(back)[1], _by_centroid(mesh)[1])
        assert np.array_equal(_edges_by_side(back)[1], _edges_by_side(mesh)[1])


def test_xdmf_has_a_triangle_grid_and_a_facet_grid(tmp_path, mesh):
    """What dolfinx and meshio read: one grid per file (the cells in NAME.xdmf, the facets in
    NAME_facets.xdmf, each with its own .h5), no mixed topology, the tags each grid's first
    attribute, the names as meshio's field data."""
    pytest.importorskip("h5py")
    import xml.etree.ElementTree as ET

    import meshio

    path = write_mesh(tmp_path / "a.xdmf", mesh, phase_names={0: "matrix", 1: "particles"})
    info = {}
    for file, name, kind, tags in (
        (path, "mesh", "Triangle", "cell_tags"),
        (tmp_path / "a_facets.xdmf", "facet_tags", "Polyline", "facet_tags"),
    ):
        grids = ET.parse(file).getroot().find("Domain").findall("Grid")
        assert [g.get("Name") for g in grids] == [name]
        g = grids[0]
        assert g.find("Topology").get("TopologyType") == kind
        assert g.find("Attribute").get("Name") == tags
        assert g.find("Geometry").get("GeometryType") == "XY"
        assert file.with_suffix(".h5").name in g.find("Topology").find("DataItem").text
        m = meshio.read(file)  # meshio reads one grid a file
        info.update({k: int(v[0]) for k, v in m.field_data.items()})
        assert tags in m.cell_data
    assert info == {
        "matrix": 1, "particles": 2, "interface": 200,
        "top": 100, "right": 101, "bottom": 102, "left": 103,
    }  # fmt: skip


@pytest.mark.parametrize("sample", ["article", "nuclei"])
def test_gmsh22_is_meshios_bytes(tmp_path, sample):
    """write_mesh writes ASCII Gmsh 2.2 itself, a block at a time: the bytes meshio writes."""
    img = morphomesh.load_sample(sample)
    fn = morphomesh.mesh_image if sample == "article" else morphomesh.mesh_labels
    mesh = fn(img, report=False).mesh
    names = {0: "matrix", 1: "fibre"} if sample == "article" else None
    write_mesh(tmp_path / "fast.msh", mesh, pixel_size=0.37, phase_names=names)
    m = to_meshio(mesh, pixel_size=0.37, phase_names=names, file_format="gmsh")
    m.write(tmp_path / "meshio.msh", file_format="gmsh22", binary=False)
    assert (tmp_path / "fast.msh").read_bytes() == (tmp_path / "meshio.msh").read_bytes()


@pytest.mark.parametrize("suffix, kw", FORMATS)
def test_read_back_order_is_by_label_then_the_meshs(tmp_path, suffix, kw):
    """read_mesh's documented order: triangles grouped by label value, each group in the
    mesh's order (a per-triangle array a lines up as a[np.argsort(phase, kind="stable")])."""
    m = morphomesh.mesh_labels(morphomesh.load_sample("phases")[:90, :110], seed=0).mesh
    back = read_mesh(write_mesh(tmp_path / f"m{suffix}", m, **kw))
    order = np.argsort(m.phase, kind="stable")
    assert np.allclose(back.points[back.triangles].mean(1), m.points[m.triangles].mean(1)[order])
    assert np.array_equal(back.phase, m.phase[order])
    if kw.get("gmsh_version") != "4.1":  # Gmsh 4.1 lists the nodes entity by entity
        assert np.allclose(back.points, m.points)
