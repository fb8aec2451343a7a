"""Stone meshes: shape, tags, quality gate, mirror cuts, pole refinement and the cache."""

import json

import numpy as np
import pytest

from hailfem.errors import UsageError
from hailfem.mesh import MeshSpec, mesh_stone, pole_point, tet_min_altitudes, tilt_rotation


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HAILFEM_CACHE", str(tmp_path / "cache"))


def _ellipsoid(points, spec):
    a, c = spec.major / 2, spec.minor / 2
    return (points[:, 0] ** 2 + points[:, 1] ** 2) / a**2 + points[:, 2] ** 2 / c**2


def test_spheroid_mesh_geometry_and_tags():
    spec = MeshSpec(0.012, 0.009, size_factor=12)
    m = mesh_stone(spec)
    r = _ellipsoid(m.points, spec)
    assert r.max() < 1 + 1e-9  # inscribed
    np.testing.assert_allclose(r[m.outer_nodes], 1.0, atol=1e-6)  # surface nodes on it
    assert 0 < 1 - m.volume / spec.exact_volume < 0.02
    assert m.mirror_x_nodes.size == 0
    alt = tet_min_altitudes(m.points, m.tets)
    assert alt.min() / spec.element_size >= 0.12 and m.min_altitude_ratio >= 0.12
    # element size near the target: median edge within 40 % of g1/k
    edges = np.linalg.norm(m.points[m.tets[:, 0]] - m.points[m.tets[:, 1]], axis=1)
    assert np.median(edges) == pytest.approx(spec.element_size, rel=0.4)


@pytest.mark.parametrize("symmetry, planes", [("half", (0,)), ("quarter", (0, 1))])
def test_mirror_cuts(symmetry, planes):
    spec = MeshSpec(0.01, 0.01, size_factor=8, symmetry=symmetry)
    m = mesh_stone(spec)
    assert m.volume == pytest.approx(spec.exact_volume, rel=0.03)  # k = 8: 2 % facet loss
    for axis, nodes in zip((0, 1), (m.mirror_x_nodes, m.mirror_y_nodes), strict=True):
        if axis in planes:
            assert nodes.size > 10
            np.testing.assert_allclose(m.points[nodes, axis], 0.0, atol=1e-12)
            assert m.points[:, axis].min() > -1e-12
        else:
            assert nodes.size == 0


def test_quarter_of_tilted_stone_is_refused():
    with pytest.raises(UsageError, match="quarter"):
        MeshSpec(0.01, 0.008, tilt=0.3, symmetry="quarter")


def test_pole_point_is_lowest_after_tilt():
    spec = MeshSpec(0.012, 0.008, tilt=np.radians(35))
    x = pole_point(spec.major, spec.minor, spec.tilt)
    assert _ellipsoid(x[None], spec)[0] == pytest.approx(1.0)
    # the lowest of many surface points after tilting is the pole point
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 400), np.linspace(0, np.pi, 200))
    s = np.stack(
        [
            spec.major / 2 * np.cos(u) * np.sin(v),
            spec.major / 2 * np.sin(u) * np.sin(v),
            spec.minor / 2 * np.cos(v),
        ],
        axis=-1,
    ).reshape(-1, 3)
    z = s @ tilt_rotation(spec.tilt).T
    assert (tilt_rotation(spec.tilt) @ x)[2] <= z[:, 2].min() + 1e-12


def test_pole_refinement_refines_the_pole_only():
    base = MeshSpec(0.02, 0.02, size_factor=8, symmetry="quarter")
    fine = MeshSpec(0.02, 0.02, size_factor=8, symmetry="quarter", pole_size_ratio=0.25)
    pole = pole_point(0.02, 0.02, 0.0)
    for spec in (base, fine):
        m = mesh_stone(spec)
        d = np.linalg.norm(m.points[m.tets].mean(axis=1) - pole, axis=1)
        e = np.linalg.norm(m.points[m.tets[:, 0]] - m.points[m.tets[:, 1]], axis=1)
        near, far = np.median(e[d < 0.002]), np.median(e[d > 0.012])
        if spec is fine:
            assert near < 0.5 * far
        else:
            assert near == pytest.approx(far, rel=0.5)


def test_cache_reuses_and_scales(tmp_path):
    a = mesh_stone(MeshSpec(0.01, 0.008, size_factor=8))
    files = list((tmp_path / "cache" / "meshes").glob("*.msh"))
    meta = json.loads(files[0].with_suffix(".json").read_text())
    assert len(files) == 1 and meta["spec"]["major"] == 1.0
    # a stone twice as big with the same shape reuses the normalised mesh
    b = mesh_stone(MeshSpec(0.02, 0.016, size_factor=8))
    assert len(list((tmp_path / "cache" / "meshes").glob("*.msh"))) == 1
    np.testing.assert_allclose(b.points, 2 * a.points, rtol=1e-12)
    np.testing.assert_array_equal(b.tets, a.tets)


def test_fingerprint_tells_the_same_mesh_from_another():
    """Size factors 1 % apart can give gmsh the very same mesh (this quarter sphere at k = 6
    and 6.06): the fingerprint says so, scale-free (g1 20 and 30 mm), and tells a mesh of
    another size (k = 8) apart."""
    from hailfem.surrogate.check import mesh_fingerprint

    same = [
        mesh_fingerprint(mesh_stone(MeshSpec(g1, g1, size_factor=k, symmetry="quarter")))
        for g1, k in ((0.02, 6.0), (0.03, 6.0), (0.02, 6.06))
    ]
    assert len(set(same)) == 1
    other = mesh_stone(MeshSpec(0.02, 0.02, size_factor=8.0, symmetry="quarter"))
    assert mesh_fingerprint(other) != same[0]
