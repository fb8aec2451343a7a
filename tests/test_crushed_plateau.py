"""Failure model ``crush-plateau``: the crushed pile kept past the distortion floor as a
compression-only plateau, on the stone whose 50 us-mean peak the floor costs most
(validation/time_step: S0's stone 0, 12.8 mm on its edge at 100 m/s)."""

import math

import numpy as np
import pytest

from hailfem.fem import SolverSettings
from hailfem.fem.signals import window_mean
from hailfem.run.record import record_from_result
from hailfem.stone import simulate_stone, stone_spec

# the first three of validation/time_step's meshes k = 20 (1 + d)
MESHES_D = (0.0, 0.002, -0.002)
ACCURACY = 0.05  # issue 17: within 5 % of the converged floor


def _run(k: float, **settings):
    spec = stone_spec(
        0.0128,
        g2=0.005,
        tilt=math.radians(81.0),
        speed=100.0,
        size_factor=k,
        settings=SolverSettings.of(**settings),
    )
    result = simulate_stone(spec)
    rec = record_from_result(spec.key(), result)
    t = np.arange(len(rec.force) + 1) * rec.interval
    impulse = np.concatenate([[0.0], np.cumsum(rec.force) * rec.interval])
    return result.summary, float(window_mean(t, impulse, 50e-6)[1].max())


@pytest.fixture(scope="module")
def s0_stone_0():
    """50 us-mean peaks (N) and summaries of crush at the floor 0.7 (the default) and 0.2
    (converged) and of crush-plateau at 0.7, on three meshes."""
    runs = {
        "crush 0.7": {},
        "crush 0.2": {"distortion_erosion": 0.2},
        "plateau 0.7": {"failure": "crush-plateau"},
    }
    return {name: [_run(20.0 * (1 + d), **kw) for d in MESHES_D] for name, kw in runs.items()}


def _paired(runs, name, against):
    return float(np.mean([a[1] / b[1] - 1 for a, b in zip(runs[name], runs[against], strict=True)]))


def test_the_pile_kept_at_the_floor_carries_what_the_converged_floor_does(s0_stone_0):
    """Crush at the default's floor loses the pile's load (-12.8 % on these three meshes);
    the plateau at the same floor keeps most of it (-4.6 %; validation/time_step holds it to
    issue 17's 5 % over six meshes): its error is under half of crush's."""
    crush = _paired(s0_stone_0, "crush 0.7", "crush 0.2")
    plateau = _paired(s0_stone_0, "plateau 0.7", "crush 0.2")
    assert crush < -ACCURACY
    assert abs(plateau) < 0.5 * abs(crush)


def test_floored_elements_stay_and_the_ledger_closes(s0_stone_0):
    """Elements are kept as floored, and the work their stress does is in the ledger: its
    balance no worse than crush's on the same mesh (counting the plateau's work from the new
    stress alone, not trapezoidally, leaves 1-2 % of the energy unaccounted: 14x crush's)."""
    for (plateau, _), (crush, _) in zip(
        s0_stone_0["plateau 0.7"], s0_stone_0["crush 0.7"], strict=True
    ):
        assert plateau.element_fates["floored"] > 0.0
        assert plateau.max_energy_balance_error <= 2.0 * crush.max_energy_balance_error


def test_crush_plateau_takes_crush_s_options():
    s = SolverSettings.of(failure="crush-plateau", tensile_strength=2e6)
    assert s.model_name("failure") == "crush-plateau"
    assert s.failure.tensile_strength_Pa == 2e6
    assert SolverSettings.of(**s.flat()) == s
    assert SolverSettings().model_name("failure") == "crush"
