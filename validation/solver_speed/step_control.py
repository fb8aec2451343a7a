"""Which elements set the time step of the crushed-ice default, and what a softer crushed
phase could gain (issue 17 item 1: "steps the physics needs").

A monitor samples the run once per output interval: every live element's elastic stable
step ``h / c`` (smallest altitude over the wave speed of its wave modulus at its current
density; the bulk viscosity's share is left out, so these are upper bounds of the kernel's
element steps), the smallest over intact and over crushed elements, and the step the run
took.  From those it estimates how many steps the same trajectory would take if crushed
ice had a wave modulus ``r`` times intact ice's (its step ``h / (c sqrt r)``), with the
intact elements, the contact and the distortion floor unchanged: each interval's steps
scaled by its smallest element step over the one it would have (exact at r = 1), an
estimate of what crushed ice's own stiffness could save before any such model is built,
on the assumption that the trajectory stays the same (its effect on the peaks is not
estimated).  A diagnosis, not a check.

    python validation/solver_speed/step_control.py [--k 20]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hailfem.fem.monitors import Monitor
from hailfem.validation import write_results

HERE = Path(__file__).resolve().parent
RATIOS = (1.0, 0.5, 0.25, 0.1)  # crushed wave modulus over intact


class StepControl(Monitor):
    """Per output interval: the time (s), the steps taken so far, and the smallest elastic
    steps (s) of the intact and the crushed elements."""

    def __init__(self):
        self.rows: list[tuple[float, float, float, float]] = []

    def check(self, run) -> None:
        from hailfem.fem import layout as L
        from hailfem.mesh.quality import tet_min_altitudes, tet_volumes

        st = run.state
        live = st.active[: st.n_active]
        status = st.status[live]
        conn = st.conn[live]
        el = st.elements
        jac = tet_volumes(st.x, conn) / el.vol0[live]
        ok = jac > 0.0
        h = tet_min_altitudes(st.x, conn)
        # the crushed phase keeps intact ice's wave modulus (crushed_ice.failed_wave_modulus)
        c = np.sqrt(st.solid.m_dil * np.where(ok, jac, 1.0) / el.rho0[live])
        dt = np.where(ok, h / c, np.inf)
        intact = dt[status == L.ACTIVE]
        crushed = dt[status == L.FAILED]
        self.rows.append(
            (
                st.time,
                float(st.clock[L.STEP]),
                float(intact.min()) if intact.size else np.inf,
                float(crushed.min()) if crushed.size else np.inf,
            )
        )


def _cases(k: int):
    from hailfem.field.io import paper_field_s0
    from hailfem.run.specs import field_stone_specs
    from hailfem.stone import stone_spec
    from hailfem.stone.spec import StoneModel

    ball = stone_spec(0.0508, speed=60.6, size_factor=k)
    yield f"Tippmann ball 50.8 mm, 60.6 m/s, k = {k} ({ball.model_symmetry})", ball
    for i, sp in enumerate(field_stone_specs(paper_field_s0(), StoneModel())):
        yield f"S0 stone {i}: {sp.g1 * 1e3:.1f} mm ({sp.model_symmetry})", sp


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, default=20, help="size factor of the Tippmann ball")
    a = ap.parse_args(argv)
    from hailfem.stone.simulate import simulate_stone

    out = []
    for name, spec in _cases(a.k):
        mon = StepControl()
        r = simulate_stone(spec, [mon])
        t, taken, intact, crushed = (np.array(c) for c in zip(*mon.rows, strict=True))
        interval, steps_in = np.diff(t, prepend=0.0), np.diff(taken, prepend=0.0)
        base = np.minimum(intact, crushed)
        steps = {}
        for ratio in RATIOS:
            bound = np.minimum(intact, crushed / np.sqrt(ratio))
            steps[str(ratio)] = float(np.sum(steps_in * base / bound))
        crushed_sets = float(np.sum(interval[crushed < intact]) / t[-1])
        # the run's mean step over its largest, the intact elements' lowest bound over its
        # value at the first output interval
        mean_step = t[-1] / r.summary.steps
        row = {
            "case": name,
            "steps_run": r.summary.steps,
            "simulated_ms": t[-1] * 1e3,
            "time_crushed_controls": crushed_sets,
            "mean_step_over_largest": float(mean_step / r.summary.dt_max_s),
            "intact_bound_lowest_over_first": float(np.min(intact) / intact[0]),
            "estimated_steps": steps,
        }
        out.append(row)
        print(json.dumps(row), flush=True)
    lines = [
        "# Which elements set the step of the crushed-ice default",
        "",
        f"`python validation/solver_speed/step_control.py --k {a.k}`.  Per output interval: "
        "the smallest elastic step h / c over intact and over crushed elements; the steps "
        "the same trajectory would take if crushed ice's wave modulus were r times intact "
        "ice's (intact elements, contact and safety factor unchanged; each interval's steps "
        "scaled by its smallest element step over the one it would have; the same trajectory "
        "assumed, peaks not estimated).  'Crushed elements set the step' compares elastic "
        "steps without the bulk viscosity: where both sit at the floor it is close to a tie.",
        "",
        "| case | steps (run) | simulated ms | mean step over the largest | intact elements' "
        "lowest bound over their first | crushed elements set the step, share of time | "
        + " | ".join(f"steps estimated, r = {r}" for r in RATIOS)
        + " |",
        "|---|---|---|---|---|---|" + "---|" * len(RATIOS),
    ]
    for row in out:
        est = row["estimated_steps"]
        lines.append(
            f"| {row['case']} | {row['steps_run']} | {row['simulated_ms']:.3f} | "
            f"{row['mean_step_over_largest']:.2f} | {row['intact_bound_lowest_over_first']:.2f} | "
            f"{row['time_crushed_controls']:.0%} | "
            + " | ".join(f"{est[str(r)]:.0f}" for r in RATIOS)
            + " |"
        )
    write_results(HERE, out, "\n".join(lines) + "\n", stem="step_control")
    print("\n".join(lines))
    return {"cases": out}


if __name__ == "__main__":
    main()
