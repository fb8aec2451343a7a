"""Analytic and published references on small meshes: Hertz and the Taylor bar."""

import json
from pathlib import Path

import numpy as np
import pytest

from hailfem.fem import Material, SolverSettings, make_body, simulate
from hailfem.mesh.shapes import quarter_cylinder_mesh
from hailfem.stone import StoneSpec, simulate_stone
from hailfem.validation import hertz_history

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_hertz_elastic_sphere_with_refined_pole():
    """Elastic ice sphere (R = 10 mm) at 5 m/s, quarter model, k = 10 with the pole refined
    to about a quarter of the Hertz contact radius (0.24 mm elements, a = 0.97 mm).

    Tolerance with that refinement: peak +-8 %, contact time at 5 % of the peak +-6 %,
    L2 history error 12 % (constant-strain tets are a little stiff: peak +6 %,
    duration -4 % measured).  A uniform k = 10 mesh puts the whole patch inside one
    element and is not a Hertz contact at all."""
    mat = Material.preset().elastic()
    radius, speed = 0.01, 5.0
    hertz, tc = hertz_history(mat.youngs_modulus, mat.poisson_ratio, mat.density, radius, speed)
    spec = StoneSpec(
        g1=2 * radius,
        speed=speed,
        material=mat,
        size_factor=10,
        pole_size_ratio=0.12,
        pole_radius=0.1,
        symmetry="quarter",
        settings=SolverSettings(
            output_interval=tc / 200,
            force_filter="raw",
            end_time_factor=3 * tc * speed / (2 * radius),
        ),
    )
    r = simulate_stone(spec).impact
    ref = hertz(r.time)
    peak = ref.max()
    assert r.force.max() == pytest.approx(peak, rel=0.08)
    thr = 0.05 * peak
    assert np.ptp(r.time[r.force > thr]) == pytest.approx(np.ptp(r.time[ref > thr]), rel=0.06)
    assert np.sqrt(np.sum((r.force - ref) ** 2) / np.sum(ref**2)) < 0.12
    assert r.summary["impulse_over_momentum"] == pytest.approx(2.0, abs=0.01)


def _taylor(h, volumetric):
    ref = json.loads((ROOT / "validation/taylor_bar/reference.json").read_text())
    mat = Material(
        "copper",
        ref["youngs_modulus_Pa"],
        ref["poisson_ratio"],
        ref["density_kg_per_m3"],
        ref["yield_stress_Pa"],
        ref["hardening_modulus_Pa"],
    )
    length, radius = ref["length_mm"] * 1e-3, ref["radius_mm"] * 1e-3
    p, t, fix = quarter_cylinder_mesh(radius, length, h)
    body = make_body(p, t, mat.density, fix=fix, mass_fraction=0.25)
    end = ref["end_time_us"] * 1e-6
    s = SolverSettings(
        failure="none",
        volumetric=volumetric,
        force_filter="raw",
        end_time_factor=1.0,
        quiet_time_factor=10.0,
    )
    r = simulate(body, mat, s, np.array([0.0, 0.0, -ref["velocity_m_per_s"]]), time_scale=end)
    x = r.state.x
    face = x[:, 2] < 0.02 * length
    return ref, x[:, 2].max(), np.hypot(x[face, 0], x[face, 1]).max()


@pytest.mark.slow
def test_taylor_bar_and_volumetric_locking():
    """Copper Taylor bar (quarter model, 1.6 and 1.0 mm tets, 80 us).

    Nodal pressure: final length within 1.5 % of the published 21.42-21.48 mm and face
    radius within 3 % of 7.1-7.2 mm on both meshes, the face radius changing by under
    2 % between them.  Element pressure (plain tets) locks: the mushroom cannot spread,
    its face radius stays more than 10 % smaller on both meshes."""
    results = {}
    for h in (1.6e-3, 1.0e-3):
        for vol in ("nodal", "element"):
            ref, length, face = _taylor(h, vol)
            results[h, vol] = (length, face)
    lo_l, hi_l = ref["final_length_mm"]["low"] * 1e-3, ref["final_length_mm"]["high"] * 1e-3
    lo_r, hi_r = (
        ref["final_impact_face_radius_mm"]["low"] * 1e-3,
        ref["final_impact_face_radius_mm"]["high"] * 1e-3,
    )
    for h in (1.6e-3, 1.0e-3):
        length, face = results[h, "nodal"]
        assert 0.985 * lo_l < length < 1.015 * hi_l
        assert 0.97 * lo_r < face < 1.03 * hi_r
        assert results[h, "element"][1] < 0.9 * face
    assert results[1.0e-3, "nodal"][1] == pytest.approx(results[1.6e-3, "nodal"][1], rel=0.02)
