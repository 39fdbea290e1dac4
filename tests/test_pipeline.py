"""The whole pipeline on shapes with known answers and on images that ship with scikit-image.

Every mesh must keep the topology of both phases, stay within a pixel of the contour (Hausdorff
(i) < 1 px to the contour pixel centres, (ii) <= 1 px to the inter-pixel boundary), tile the
image exactly, and leave at most 0.5 % of the pixel centres in the other phase.
"""

import numpy as np
import pytest
from skimage import data, filters
from skimage.morphology import skeletonize

import morphomesh
from morphomesh import STAGES, MeshParams, mesh_image

from .conftest import disc, ring


def _lines_and_loops():
    x = np.zeros((40, 60), bool)
    x[5, 3:50] = True  # a straight 1-px line
    x[10:30, 40] = True  # a vertical one
    rr, cc = np.mgrid[0:40, 0:60]
    d = np.hypot(rr - 22, cc - 18)
    x |= np.abs(d - 9) < 0.5  # a 1-px loop
    return x


def _diagonal_chains():
    x = np.zeros((40, 40), bool)
    i = np.arange(30)
    x[i + 2, i + 5] = True
    x[i[:20] + 15, 30 - i[:20]] = True
    return x


def _checkerboard():
    x = np.zeros((30, 30), bool)
    x[5:20, 5:25] = (np.indices((15, 20)).sum(0) % 2) == 0
    return x


def _touching_every_side():
    x = np.zeros((40, 50), bool)
    x[0:6, 10:30] = True  # top
    x[30:40, 40:50] = True  # bottom-right corner
    x[15:25, 0:3] = True  # left
    x[0, 0] = True  # top-left corner pixel
    x[0:40, 46] = True  # a line from top to bottom near the right side
    return x


def _single_pixel():
    x = np.zeros((9, 9), bool)
    x[4, 4] = True
    return x


def _one_pixel_hole():
    x = np.zeros((20, 20), bool)
    x[3:17, 3:17] = True
    x[9, 9] = False
    x[5, 12] = False
    return x


def _noise():
    return np.random.default_rng(5).random((48, 48)) < 0.45


def _horse():
    return ~data.horse().astype(bool)


def _coins():
    img = data.coins()
    return img > filters.threshold_otsu(img)


def _skeletonised_horse():
    return skeletonize(_horse())


def _nuclei():
    """A real micrograph: the haematoxylin channel of scikit-image's IHC sample, Otsu (about
    660 nuclei and fragments, rough pixel-level edges)."""
    from skimage.color import rgb2hed

    h = rgb2hed(data.immunohistochemistry())[..., 0]
    return h > filters.threshold_otsu(h)


def _galaxies():
    """A real image with hundreds of small objects: the Hubble deep field, Otsu, 400² crop."""
    from skimage.color import rgb2gray

    g = rgb2gray(data.hubble_deep_field())[:400, :400]
    return g > filters.threshold_otsu(g)


SHAPES = {
    "article": morphomesh.article_shape,
    "disc": disc,
    "ring": ring,
    "lines_and_loops": _lines_and_loops,
    "diagonal_chains": _diagonal_chains,
    "checkerboard": _checkerboard,
    "touching_sides": _touching_every_side,
    "single_pixel": _single_pixel,
    "one_pixel_hole": _one_pixel_hole,
    "noise": _noise,
    "horse": _horse,
    "coins": _coins,
    "skeleton_horse": _skeletonised_horse,
    "nuclei": _nuclei,
    "galaxies": _galaxies,
    "micrograph": lambda: morphomesh.synthetic_micrograph((256, 256), n_particles=80, seed=2),
}


def _assert_faithful(result):
    rep = result.report
    assert rep.hausdorff_contour < 1.0, rep.summary()
    assert rep.hausdorff_interpixel <= 1.0, rep.summary()
    assert rep.topology["match"], rep.summary()
    assert rep.conformity["ok"], rep.conformity
    assert rep.conformity["inverted_or_degenerate"] == 0
    assert rep.pixel_disagreement <= 0.005, rep.summary()
    assert rep.ok


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_shapes_are_meshed_faithfully(name):
    x = SHAPES[name]()
    result = mesh_image(x, seed=0)
    _assert_faithful(result)
    m = result.mesh
    # both phases present and tagged where the image has them
    assert set(np.unique(m.phase).tolist()) == set(np.unique(x).astype(int).tolist())


@pytest.mark.parametrize("connectivity", [1, 2])
def test_connectivity_rule_decides_saddles(connectivity):
    x = _checkerboard()
    result = mesh_image(x, connectivity=connectivity)
    _assert_faithful(result)
    topo = result.report.topology["mesh"]
    if connectivity == 2:
        assert topo[1]["components"] == 1
    else:
        assert topo[1]["components"] == x.sum()


@pytest.mark.parametrize("value", [False, True])
def test_empty_and_full_masks_mesh_the_rectangle(value):
    x = np.full((20, 30), value)
    result = mesh_image(x)
    m = result.mesh
    assert np.all(m.phase == int(value))
    assert abs(m.areas().sum() - 600) < 1e-9
    assert result.report.ok


def test_api_contract():
    x = disc()
    result = morphomesh.mesh_image(x, seed=0)
    m = result.mesh
    assert m.points.dtype == np.float64 and m.points.shape[1] == 2
    assert m.triangles.dtype == np.int64 and m.triangles.shape[1] == 3
    assert m.phase.shape == (len(m.triangles),)
    # (row, col) with pixel centres on integers: the mesh spans the pixel edges
    assert m.points[:, 0].min() == -0.5 and m.points[:, 0].max() == x.shape[0] - 0.5
    assert m.points[:, 1].min() == -0.5 and m.points[:, 1].max() == x.shape[1] - 0.5
    assert (m.areas() > 0).all()
    # area of each phase close to its pixel count
    a1 = m.areas()[m.phase == 1].sum()
    assert abs(a1 - x.sum()) < 0.05 * x.sum()
    # every intermediate stage is kept
    for attr in ("contour", "thin", "skeleton", "loops", "remarkable", "pslg", "interior"):
        assert getattr(result, attr) is not None


def test_economy_on_a_blob_image():
    x = data.binary_blobs(256, blob_size_fraction=0.15, volume_fraction=0.4, rng=3)
    result = mesh_image(x)
    _assert_faithful(result)
    rep = result.report
    assert rep.triangles_per_pixel < 0.1
    assert rep.min_angle["p5"] >= 28.0


def test_same_seed_same_mesh_bit_for_bit():
    x = morphomesh.article_shape()
    a = mesh_image(x, seed=7, report=False).mesh
    b = mesh_image(x, seed=7, report=False).mesh
    c = mesh_image(x, seed=8, report=False).mesh
    assert np.array_equal(a.points, b.points)
    assert np.array_equal(a.triangles, b.triangles)
    assert np.array_equal(a.phase, b.phase)
    assert not (a.points.shape == c.points.shape and np.array_equal(a.points, c.points))


@pytest.mark.parametrize("factor", [2, 5])
def test_de_densified_interiors_stay_valid(factor):
    """The article's Figure 21: densities θ/2 and θ/5 (spacings ×2 and ×5) still valid."""
    x = morphomesh.article_shape()
    base = mesh_image(x, report=False)
    p = MeshParams()
    result = mesh_image(x, interior_spacing=p.interior_spacing * factor, min_angle=0)
    _assert_faithful(result)
    assert len(result.interior) < len(base.interior)


def test_density_parameters_change_the_mesh():
    x = morphomesh.article_shape()
    fine = mesh_image(x, spacing=5, interior_spacing=6, report=False).mesh
    coarse = mesh_image(x, spacing=14, interior_spacing=20, report=False).mesh
    assert fine.n_triangles > coarse.n_triangles


def test_label_images_are_read_as_x_when_told():
    lab = np.zeros((40, 40), np.uint16)
    lab[5:15, 5:15] = 3
    lab[20:35, 20:30] = 12
    with pytest.raises(ValueError, match="mesh_labels"):  # three values: not a mask
        mesh_image(lab)
    result = mesh_image(lab, threshold=0)
    assert result.report.topology["image"][1]["components"] == 2
    assert result.report.ok


def test_grey_image_needs_a_threshold():
    img = data.coins()[:64, :64]
    with pytest.raises(ValueError, match="threshold"):
        mesh_image(img.astype(float))
    assert mesh_image(img.astype(float), threshold=100.0).report.ok


def test_progress_reports_every_stage():
    seen = []
    mesh_image(disc(), progress=lambda s, f: seen.append((s, f)))
    names = [s for s, _ in seen]
    assert names == list(STAGES) + ["done"]
    fr = [f for _, f in seen]
    assert fr == sorted(fr) and fr[-1] == 1.0


def test_smoothing_raises_angles_and_keeps_fidelity():
    x = morphomesh.synthetic_micrograph((200, 200), n_particles=40, seed=4)
    plain = mesh_image(x, seed=1, smoothing=0)
    smooth = mesh_image(x, seed=1)  # default: 3 rounds
    _assert_faithful(smooth)
    assert smooth.report.min_angle["median"] > plain.report.min_angle["median"] + 1.0
    assert smooth.report.min_angle["p5"] >= plain.report.min_angle["p5"] - 0.5

    # the boundary does not move: the same interface vertices in both
    def iface(m):
        return {tuple(p) for p in m.points[np.unique(m.interface_edges)]}

    assert iface(plain.mesh) == iface(smooth.mesh)
    with pytest.raises(ValueError, match="smoothing"):
        mesh_image(x, smoothing=-1)


def test_steps_generator_yields_progress_and_returns_the_result():
    from morphomesh import mesh_image_steps

    gen = mesh_image_steps(disc(), seed=3, report=False)
    seen = []
    while True:
        try:
            seen.append(next(gen))
        except StopIteration as stop:
            result = stop.value
            break
    assert [s for s, _ in seen] == [s for s in STAGES if s != "report"]
    same = mesh_image(disc(), seed=3, report=False)
    assert np.array_equal(result.mesh.triangles, same.mesh.triangles)
    with pytest.raises(ValueError, match="2D image"):
        next(mesh_image_steps(np.zeros((2, 3, 4, 5))))


@pytest.mark.parametrize(
    "size,n,radius,roughness", [(2048, 300, 36, 0.02), (1024, 100, 18, 0.06)], ids=str
)
def test_economy_and_quality_on_micrographs(size, n, radius, roughness):
    """Hundreds of particles and pores, default settings: at most 0.03 triangles per pixel,
    smallest angles p5 >= 28° and median >= 45°, every fidelity check passing (smooth
    particles at 2048², rough ones at 1024²)."""
    x = morphomesh.synthetic_micrograph(
        (size, size), n_particles=n, mean_radius=radius, roughness=roughness, seed=0
    )
    rep = mesh_image(x).report
    assert rep.topology["image"][1]["components"] >= 0.3 * n
    assert rep.topology["image"][0]["holes"] >= 0.3 * n
    assert rep.ok, rep.summary()
    assert rep.triangles_per_pixel <= 0.03, rep.summary()
    assert rep.min_angle["p5"] >= 28.0 and rep.min_angle["median"] >= 45.0, rep.summary()


@pytest.mark.parametrize("name", ["article", "nuclei", "phases"])
def test_the_cdt_triangulator_passes_every_check(name):
    """The permissive backend (pythoncdt, MPL-2.0) gives a mesh with every fidelity check and
    the same angle bound as Triangle's."""
    pytest.importorskip("pythoncdt")
    img = morphomesh.load_sample(name)
    mesh = morphomesh.mesh_image if name == "article" else morphomesh.mesh_labels
    res = mesh(img, triangulator="cdt")
    assert res.report.ok, res.report.summary()
    assert res.mesh.info["triangle_switches"].startswith("pythoncdt")
    # no angle under the bound except where two input segments meet at a smaller one
    ref = mesh(img)
    assert res.report.min_angle["p5"] >= 28.0
    assert res.report.min_angle["min"] >= min(28.0, ref.report.min_angle["min"]) - 1e-6
    assert set(np.unique(res.mesh.phase)) == set(np.unique(ref.mesh.phase))


def test_unknown_triangulator_is_refused():
    with pytest.raises(ValueError, match="triangulator must be one of"):
        morphomesh.mesh_image(np.eye(4, dtype=bool), triangulator="gmsh")


def test_parameters_are_spelled_out_with_the_defaults_of_meshparams():
    """help(), IDEs and magicgui see every parameter of mesh_image and mesh_labels, keyword
    only, with MeshParams' defaults (its one source of checks); params= is a base that the
    keywords given a non-default value override."""
    import dataclasses
    import inspect

    import morphomesh

    fields = {f.name: f.default for f in dataclasses.fields(morphomesh.MeshParams)}
    for fn in (morphomesh.mesh_image, morphomesh.mesh_labels):
        sig = inspect.signature(fn)
        assert not any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
        for name, default in fields.items():
            p = sig.parameters[name]
            assert p.kind is p.KEYWORD_ONLY and p.default == default, (fn.__name__, name)
    mask = np.zeros((24, 24), bool)
    mask[6:18, 5:19] = True
    base = morphomesh.MeshParams(spacing=6.0, seed=3)
    r = morphomesh.mesh_image(mask, params=base, min_angle=20.0, report=False)
    assert (r.params.spacing, r.params.seed, r.params.min_angle) == (6.0, 3, 20.0)
    assert morphomesh.mesh_image(mask, spacing=7.0, report=False).params.spacing == 7.0


def test_the_parameters_have_one_source():
    """MeshParams is the one source of the parameters: mesh_image and mesh_labels spell every
    field out (written there for help(), IDEs and the documentation, which read them without
    running code) in its order, with its default (above) and with its type and description,
    word for word."""
    import dataclasses
    import inspect

    from morphomesh._params import field_docs

    names = [f.name for f in dataclasses.fields(MeshParams)]
    want = field_docs(MeshParams)
    assert list(want) == names and all(text for _, text in want.values())
    for fn in (morphomesh.mesh_image, morphomesh.mesh_labels):
        given = [n for n in inspect.signature(fn).parameters if n in want]
        assert given == names, fn.__name__
        got = field_docs(fn, "Parameters")
        for name in names:
            assert got.get(name) == want[name], (fn.__name__, name, got.get(name), want[name])


def test_cdt_never_hands_over_a_bad_mesh():
    """Found by the limit fuzz: CDT without refinement crashed when no edge was split, and its
    refinement near small input angles ran away into slivers. Now: min_angle=0 works, and a
    refinement that cannot finish is refused with a message naming the way out; whatever CDT
    returns passes every check."""
    import morphomesh

    pytest.importorskip("pythoncdt")
    m = np.zeros((40, 40), bool)
    m[10:30, 8:25] = True
    assert morphomesh.mesh_image(m, triangulator="cdt", min_angle=0).report.ok
    assert morphomesh.mesh_image(np.zeros((1, 1), bool), triangulator="cdt").report.ok
    rng = np.random.default_rng(0)
    refused = 0
    for _ in range(4):
        noise = rng.random((50, 50)) < 0.5
        for bound in (28, 33):
            try:
                rep = morphomesh.mesh_image(noise, triangulator="cdt", min_angle=bound).report
            except ValueError as e:
                assert "use triangulator='triangle' or a lower min_angle" in str(e)
                refused += 1
            else:
                assert rep.ok, rep.summary()
    assert refused >= 4  # 33 degrees on noise: CDT cannot
