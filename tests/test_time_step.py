"""The step: element mass scaling (the flattest elements made heavier so that the mesh takes
a larger step, the added mass reported and bounded) and the distortion floor the step sits
at."""

import numpy as np
import pytest

from hailfem.errors import UsageError
from hailfem.fem import SolverSettings, build_state
from hailfem.fem import layout as L
from hailfem.fem.loop import advance
from hailfem.fem.mass_scaling import element_steps, scaled_densities
from hailfem.mesh import mesh_stone
from hailfem.mesh.quality import tet_min_altitudes, tet_volumes
from hailfem.run.record import record_from_result
from hailfem.stone import simulate_stone, stone_spec
from hailfem.stone.placement import stone_body


def _sphere(ratio: float, **kw):
    settings = SolverSettings.of(failure="none", mass_scaled_step=ratio, **kw)
    return stone_spec(0.012, speed=30.0, size_factor=6, symmetry="quarter", settings=settings)


@pytest.fixture(scope="module")
def body_and_material():
    spec = _sphere(1.0)
    return stone_body(mesh_stone(spec.mesh_spec()), spec.material), spec.material


def test_scaled_elements_reach_the_step_and_the_others_keep_their_density(body_and_material):
    body, mat = body_and_material
    steps = element_steps(body, mat)
    rho = scaled_densities(steps, body.density, 1.2)
    # an element's step grows as the square root of its density
    scaled_steps = steps * np.sqrt(rho / body.density)
    assert scaled_steps.min() == pytest.approx(1.2 * steps.min(), rel=1e-12)
    heavy = rho > body.density
    np.testing.assert_allclose(scaled_steps[heavy], 1.2 * steps.min(), rtol=1e-12)
    assert np.all(rho[~heavy] == body.density)
    assert 0 < heavy.sum() < 0.2 * heavy.size  # a few slivers, not the mesh
    assert np.all(scaled_densities(steps, body.density, 1.0) == body.density)


def test_the_nodes_carry_a_quarter_of_each_element_s_scaled_mass(body_and_material):
    """The lumped mass of a linear tet at its own density, summed element by element from the
    geometric volumes, whatever the assembly does."""
    body, mat = body_and_material
    state = build_state(
        body, mat, SolverSettings.of(failure="none", mass_scaled_step=1.2), [0, 0, -30]
    )
    rho = state.elements.rho0
    expected = np.zeros(body.n_nodes)
    np.add.at(expected, body.tets, (rho * np.abs(tet_volumes(body.points, body.tets)) / 4)[:, None])
    np.testing.assert_allclose(state.nodes.m, expected, rtol=1e-10)
    assert state.added_mass_kg == pytest.approx(
        np.sum((rho - body.density) * body.element_volume), rel=1e-12
    )


def test_without_mass_scaling_the_loop_gets_what_it_got_before(body_and_material):
    """Ratio 1: the masses, densities and step of the code before mass scaling, to the bit."""
    body, mat = body_and_material
    state = build_state(body, mat, SolverSettings.of(failure="none"), [0, 0, -30])
    assert np.array_equal(state.nodes.m, body.node_mass)
    assert np.all(state.elements.rho0 == body.density)
    assert state.added_mass_kg == 0.0
    c = np.sqrt((mat.bulk_modulus + 4 * mat.shear_modulus / 3) / body.density)
    q = SolverSettings().viscosity.linear * c
    alt = tet_min_altitudes(body.points, body.tets)
    assert state.control.dt_ref == float(alt.min() / (q + np.sqrt(q * q + c * c)))


def test_the_first_step_follows_the_heavier_elements(body_and_material):
    body, mat = body_and_material
    plain, scaled = (
        build_state(body, mat, SolverSettings.of(failure="none", mass_scaled_step=r), [0, 0, -30])
        for r in (1.0, 1.2)
    )
    assert scaled.control.dt_ref == pytest.approx(1.2 * plain.control.dt_ref, rel=1e-12)
    assert scaled.clock[L.DT_NEW] == pytest.approx(1.2 * plain.clock[L.DT_NEW], rel=1e-12)
    # the distortion floor is a fraction of the initial step: it rises with it
    assert scaled.control.dt_distorted == pytest.approx(1.2 * plain.control.dt_distorted)
    np.testing.assert_allclose(scaled.nodes.m.sum() - body.mass, scaled.added_mass_kg, rtol=1e-12)
    # the element loop computes each element's step at its own density: in free flight the
    # step stays at the heavier elements' step
    scaled.nodes.x[:, 2] += 0.01
    first = scaled.clock[L.DT_NEW]
    assert advance(*scaled.kernel_args(), 50 * first) == L.OK
    assert scaled.clock[L.STEP] >= 49
    assert scaled.clock[L.DT_NEW] == pytest.approx(first, rel=1e-6)


def test_a_mass_scaled_run_conserves_energy_and_reports_its_mass():
    plain, scaled = simulate_stone(_sphere(1.0)).summary, simulate_stone(_sphere(1.2)).summary
    # stable at the larger step only because the nodes carry the added mass too (the
    # contact's flattened elements soon set the step: 590 against 622 steps here)
    assert scaled.max_energy_balance_error < 0.01
    assert 0 < scaled.added_mass_fraction < 0.01
    assert plain.added_mass_fraction == 0.0
    # the added mass moves with the stone: its kinetic energy is in the ledger, and the
    # momentum the summary reports is the stone's own
    half_mv2 = 0.5 * scaled.mass_kg * 30.0**2
    assert scaled.energies_J["initial"] / half_mv2 - 1 == pytest.approx(
        scaled.added_mass_fraction, rel=1e-9
    )
    assert scaled.momentum_Ns == plain.momentum_Ns


def test_mass_scaling_beyond_its_bound_stops_with_a_message():
    with pytest.raises(UsageError, match=r"mass_scaled_step 3 adds .* above max_added_mass 1\.0"):
        simulate_stone(_sphere(3.0))


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="validation/time_step: the default's 50 us-mean peak of S0 stone 0 is -11.5 % from "
    "the converged distortion floor (0.2) at k = 20 over six meshes, -6.7 % here (k = 10, "
    "four meshes): the floor erodes the crushed pile that carries the load",
)
def test_the_default_50us_mean_is_independent_of_the_distortion_floor():
    from hailfem.validation import study_module

    case = study_module("time_step")
    scatter = study_module("mesh_scatter")
    s0_stone = study_module("field_convergence").CLASSES[
        "S0 stone 0: 12.8 mm, g2 5 mm, tilt 81 deg, 100 m/s"
    ]

    def spec(d, **kw):
        return scatter._spec(s0_stone, 10 * (1 + d), **kw)

    ds = scatter.distinct_meshes(spec, scatter.CANDIDATE_DS, 4)
    peak = {
        floor: [simulate_stone(spec(d, distortion_erosion=floor)) for d in ds]
        for floor in (0.7, 0.2)
    }
    means = {
        floor: [case.metrics_of(record_from_result("", r))["peak_mean50us_kN"] for r in runs]
        for floor, runs in peak.items()
    }
    d = case.paired(means[0.7], means[0.2])
    if not (np.isfinite(d["mean"]) and np.isfinite(d["se"])):  # not the expected failure
        raise ValueError(f"a run stopped or gave no peak: {d}")
    assert abs(d["mean"]) <= case.ACCURACY, d


def test_a_spinning_mass_scaled_stone_spins_about_the_centre_of_the_mass_that_moves():
    s = SolverSettings.of(failure="none", mass_scaled_step=1.2)
    spec = stone_spec(0.012, speed=30.0, size_factor=6, symmetry="full", settings=s)
    mat = spec.material
    body = stone_body(mesh_stone(spec.mesh_spec()), mat)  # no mirror plane holds a node
    state = build_state(body, mat, s, [0.0, 0.0, 0.0], angular_velocity=[300.0, -200.0, 100.0])
    momentum = (state.nodes.m[:, None] * state.nodes.v).sum(axis=0)
    typical = state.nodes.m.sum() * 300.0 * np.ptp(body.points[:, 0])
    np.testing.assert_allclose(momentum, 0.0, atol=1e-12 * typical)


@pytest.mark.parametrize("floor", [0.7, 0.5])
def test_the_crushed_default_s_step_sits_at_its_distortion_floor(floor):
    """What --distortion-erosion's help and validation/solver_speed/step_control.md say: the
    pile's flattest elements pin the step at the floor for the whole impact (the mean step
    over the largest, the first, within 0.01 of it; 0.700 and 0.501 measured): the step
    reaches the floor early and stays there."""
    settings = SolverSettings.of(distortion_erosion=floor)
    spec = stone_spec(0.012, speed=100.0, size_factor=8, symmetry="quarter", settings=settings)
    s = simulate_stone(spec).summary
    mean_step = s.simulated_time_ms * 1e-3 / s.steps
    assert mean_step / s.dt_max_s == pytest.approx(floor, abs=0.01)
