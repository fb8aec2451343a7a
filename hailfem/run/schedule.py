"""The order stones run in: the most expensive first, by an estimate of each stone's cost.

A field's stones run side by side, one per worker, and the run ends with the last one to
finish.  Handed out largest first (Graham's longest-processing-time rule), the makespan is
within 4/3 of the best possible when the work is known; here it is estimated, so the order
is as good as the estimate (``tests/test_schedule.py``: S0 within 1.10 of the lower bound
on two workers, where ordering by diameter is not).  What "largest" means is the stone's
compiled-loop work, its tets times steps, not its diameter: on the paper's S0 field the
8.8 mm stone (nearly round, 9066 tets) costs as much as the 15.5 mm one and twice the
12.8 mm stone that is flatter.
"""

from __future__ import annotations

from collections.abc import Mapping

from hailfem.stone.spec import StoneSpec

__all__ = ["estimated_tet_steps", "longest_first"]

MODEL_FRACTION = {"quarter": 0.25, "half": 0.5, "full": 1.0}
# Measured on the default meshes (gmsh, g1/k, validation/field_S0_speed's stones and the
# Tippmann ball): a full stone of axis ratio minor/g1 holds about 2.6 (minor/g1) k^3 tets,
# and the crushed-ice default steps at about 4.45e-5 s per metre of element size g1/k.
TETS_PER_K3 = 2.6
STEP_PER_ELEMENT_SIZE_S_PER_M = 4.45e-5


def estimated_tet_steps(spec: StoneSpec) -> float:
    """Tets times steps of ``spec``'s run to its time limit, estimated: a measure of its work
    for ordering (its element-cycles count only the elements still in the mesh, a run may
    end earlier, and a refined pole adds tets the estimate leaves out).

    tets ~ 2.6 (model fraction) (minor / g1) k^3; steps ~ (end-time factor) (g1 / v_n) / dt
    with dt ~ 4.45e-5 s/m (g1 / k) (pole size ratio): the time step scales with the smallest
    element, the run with the crossing time, so the step count does not depend on g1.
    """
    mesh = spec.model.mesh
    k = float(mesh.size_factor)
    tets = TETS_PER_K3 * MODEL_FRACTION[spec.model_symmetry] * (spec.minor / spec.g1) * k**3
    smallest = spec.g1 / k * (mesh.pole_size_ratio or 1.0)
    run_time = spec.settings.run.end_time_factor * spec.g1 / spec.speed
    return tets * run_time / (STEP_PER_ELEMENT_SIZE_S_PER_M * smallest)


def longest_first(specs: Mapping[str, StoneSpec]) -> list[str]:
    """The keys of ``specs``, the largest estimated work first (ties: the order given)."""
    cost = {k: estimated_tet_steps(s) for k, s in specs.items()}
    return sorted(specs, key=lambda k: -cost[k])
