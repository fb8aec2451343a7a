"""Mirror models against full ones on the same discretisation; failure keeps mass and
delivers momentum; instabilities stop with a message saying where."""

import numpy as np
import pytest

from hailfem.errors import SimulationError, UsageError
from hailfem.fem import FIX_X, FIX_Y, Material, SolverSettings, apply_filter, make_body, simulate
from hailfem.mesh import MeshSpec, mesh_stone
from hailfem.stone import MeshOptions, StoneModel, StoneSpec, simulate_stone, stone_spec


@pytest.fixture(scope="module")
def quarter_sphere():
    m = mesh_stone(MeshSpec(0.02, 0.02, size_factor=8, symmetry="quarter"))
    points = m.points.copy()
    points[np.abs(points) < 1e-12] = 0.0  # gmsh leaves 1e-18 on the cut planes
    return points, m.tets


def mirror(points, tets, axis):
    """Join a mesh with its mirror image in the plane ``x[axis] = 0``, merging the plane's
    nodes exactly (scikit-fem's ``+`` rounds coordinates to 8 decimals)."""
    q = points.copy()
    q[:, axis] = -q[:, axis] + 0.0  # + 0.0 turns -0.0 into 0.0
    both = np.vstack([points, q])
    uniq, inverse = np.unique(both, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    t = np.vstack([tets, tets + len(points)])
    return uniq, inverse[t]


def _body(mesh, fraction, material):
    p = mesh[0].copy()
    p[:, 2] -= p[:, 2].min()
    tol = 1e-9
    fix = np.zeros(len(p), dtype=np.uint8)
    if fraction <= 0.5:
        fix[np.abs(p[:, 0]) < tol] |= FIX_X
    if fraction <= 0.25:
        fix[np.abs(p[:, 1]) < tol] |= FIX_Y
    return make_body(p, mesh[1], material.density, fix=fix, mass_fraction=fraction)


def _mirror_runs(quarter, failure: str) -> dict:
    """The quarter mesh, it mirrored once (half) and twice (full), each run the same way:
    ``{model fraction: run}``."""
    mat = Material.preset()
    half = mirror(*quarter, axis=1)
    meshes = {0.25: quarter, 0.5: half, 1.0: mirror(*half, axis=0)}
    s = SolverSettings.of(failure=failure, force_filter="raw")
    return {
        frac: simulate(
            _body(mesh, frac, mat), mat, s, np.array([0.0, 0.0, -50.0]), time_scale=0.02 / 50
        )
        for frac, mesh in meshes.items()
    }


@pytest.mark.parametrize("failure", ["none", "fail", "crush"])
def test_half_and_quarter_models_equal_the_full_model(quarter_sphere, failure):
    """The full and half meshes are the quarter mirrored, so the three discretise the same
    body: their force histories agree to round-off (1e-6 of the peak) for the first 60 us;
    later, round-off grows through plastic flow and failure decisions, and peak and impulse
    still agree to 0.5 %."""
    runs = _mirror_runs(quarter_sphere, failure)
    full = runs[1.0]
    for frac in (0.5, 0.25):
        r = runs[frac]
        np.testing.assert_allclose(
            r.force[:60], full.force[:60], rtol=0, atol=1e-6 * full.force.max()
        )
        assert r.force.max() == pytest.approx(full.force.max(), rel=5e-3)
        assert r.summary.impulse_Ns == pytest.approx(full.summary.impulse_Ns, rel=5e-3)
        assert r.summary.mass_kg == pytest.approx(full.summary.mass_kg, rel=1e-12)


def test_crush_plateau_mirror_models_equal_the_full_model_while_all_three_run(quarter_sphere):
    """crush-plateau on the same three discretisations: round-off for the first 60 us and the
    peak to 0.5 % as for every model, and the impulse to 0.5 % up to the end of the shorter
    run.  Its whole-run impulses are not comparable: the plateau's on/off decision (the
    element compressed or not) carries round-off further, and the runs end at different
    times (measured: the quarter model by the end rule at 1.03 ms, the full one at its time
    limit, with 0.9 % more impulse from debris that lands late; up to 1.03 ms -0.25 %)."""
    runs = _mirror_runs(quarter_sphere, "crush-plateau")
    full = runs[1.0]
    for frac in (0.5, 0.25):
        r = runs[frac]
        np.testing.assert_allclose(
            r.force[:60], full.force[:60], rtol=0, atol=1e-6 * full.force.max()
        )
        assert r.force.max() == pytest.approx(full.force.max(), rel=5e-3)
        n = min(len(r.force), len(full.force))
        assert r.force[:n].sum() == pytest.approx(full.force[:n].sum(), rel=5e-3)
        assert r.summary.mass_kg == pytest.approx(full.summary.mass_kg, rel=1e-12)


def test_auto_runs_breaking_spheres_as_half_models():
    """The quarter model is exact on its mesh but breaks the ice four-fold symmetrically:
    ``auto`` runs spheres and upright stones as half models where the ice can break, and as
    quarter models only without failure; an explicit quarter model stays allowed."""

    def model(failure="crush", symmetry="auto"):
        return StoneModel(
            settings=SolverSettings.of(failure=failure), mesh=MeshOptions(symmetry=symmetry)
        )

    for failure in ("crush", "erode", "fail"):
        assert StoneSpec(0.02, model=model(failure)).model_symmetry == "half"
        assert StoneSpec(0.02, 0.005, 0.0, model=model(failure)).model_symmetry == "half"
    assert StoneSpec(0.02, model=model("none")).model_symmetry == "quarter"
    assert StoneSpec(0.02, 0.005, 0.0, model=model("none")).model_symmetry == "quarter"
    assert StoneSpec(0.02, model=model(symmetry="quarter")).model_symmetry == "quarter"
    # what symmetry requires is unchanged: tilted stones half, friction across the plane full
    assert StoneSpec(0.02, 0.005, 0.3, model=model("none")).model_symmetry == "half"
    with pytest.raises(UsageError, match="not exact"):
        StoneSpec(0.02, 0.005, 0.3, model=model(symmetry="quarter"))
    oblique = StoneSpec(0.02, 0.005, 0.3, 20.0, 10.0, model=model(), tangential_angle=0.5)
    assert oblique.model_symmetry == "full"


TREATMENTS = {
    "erode": {"failure": "erode", "failure_delay": 0.0},
    "fail": {"failure": "fail"},
    "crush": {"failure": "crush"},
    "crush-plateau": {"failure": "crush-plateau"},
    "none": {"failure": "none"},
}


@pytest.fixture(scope="module")
def tippmann_runs():
    runs = {}
    for name, kw in TREATMENTS.items():
        spec = stone_spec(g1=0.0508, speed=60.6, size_factor=8, settings=SolverSettings.of(**kw))
        runs[name] = simulate_stone(spec)
    return runs


@pytest.mark.parametrize("failure", list(TREATMENTS))
def test_failure_keeps_mass_and_impulse_is_momentum_change(tippmann_runs, failure):
    r = tippmann_runs[failure]
    st, body_mass = r.impact.state, r.summary.mass_kg * r.summary.model_fraction
    assert st.m.sum() == pytest.approx(body_mass, rel=1e-13)  # no node ever loses mass
    p_final = float(np.sum(st.m * st.v[:, 2])) / r.summary.model_fraction
    p_initial = -r.summary.mass_kg * 60.6
    # impulse of the target force = momentum change of the stone (to the resampling)
    assert r.summary.impulse_Ns == pytest.approx(p_final - p_initial, rel=2e-3)


def test_mass_is_the_exact_spheroids(tippmann_runs):
    r = tippmann_runs["none"]
    exact = Material.preset().density * np.pi / 6 * 0.0508**3
    assert r.summary.mass_kg == pytest.approx(exact, rel=1e-12)


def test_erosion_erodes_and_crushing_crushes(tippmann_runs):
    fates = {k: r.summary.element_fates for k, r in tippmann_runs.items()}
    assert fates["erode"]["eroded_tension"] > 0.9  # the dust jet: erosion by tension
    assert tippmann_runs["fail"].summary.failed_fraction > 0.01
    # crushed ice fails, then leaves the mesh only as dispersed or distorted, never by tension
    assert fates["crush"]["eroded_tension"] == 0.0
    assert fates["crush"]["eroded_dispersed"] + fates["crush"]["eroded_distortion"] > 0.5
    assert tippmann_runs["none"].summary.eroded_fraction == 0.0
    # breaking removes load-bearing ice: the 50 us mean peak falls well below the intact
    # ball's (single-node spikes of this coarse mesh make shorter averages noisy)
    pk = {
        k: apply_filter(v.impact.force, v.impact.interval, "mean50us").max()
        for k, v in tippmann_runs.items()
    }
    assert pk["erode"] < 0.5 * pk["none"]
    assert pk["crush"] < pk["none"] / 1.5
    # debris stops on the plane: impulse m v
    assert tippmann_runs["erode"].summary.impulse_over_momentum == pytest.approx(1, abs=0.01)
    for r in tippmann_runs.values():
        assert r.summary.max_energy_balance_error < 0.01
    for failure in ("erode", "none"):
        assert tippmann_runs[failure].summary.end_reason != "time limit"


def test_unstable_step_stops_with_a_message_saying_where():
    # the element step (smallest altitude over the wave speed) is conservative, so whether
    # 1.9 times it diverges depends on the mesh: this quarter sphere's does (its half and
    # full meshes ring stably, within 2 % of energy)
    spec = stone_spec(
        g1=0.01,
        speed=50.0,
        size_factor=6,
        symmetry="quarter",
        material=Material.preset().elastic(),
        settings=SolverSettings.of(safety_factor=1.9, force_filter="raw"),
    )
    with pytest.raises(SimulationError, match=r"at step \d+, t = .* ms.*element"):
        simulate_stone(spec)


def test_collapsing_element_without_erosion_stops_cleanly():
    """No failure and no erosion at 300 m/s: the crushed mesh cannot go on; the run stops
    naming the element instead of producing garbage."""
    spec = stone_spec(
        g1=0.01,
        speed=300.0,
        size_factor=6,
        settings=SolverSettings.of(failure="none", min_step_ratio=0.05),
    )
    with pytest.raises(SimulationError, match=r"element \d+ at .* mm"):
        simulate_stone(spec)
