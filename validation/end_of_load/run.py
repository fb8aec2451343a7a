"""End of the load: a sliding stone's run ends when its load is done.

A run ends once the force has been zero for a quiet time and less than 2 % of m v still
moves towards the target.  The quiet time was 5 % of g1 / v_n, the crossing time at the
normal speed: a grazing stone (0.85 m/s normal, 17.7 m/s along the target) was followed
for 1 ms after a 0.2 ms load.  It is now 5 % of g1 / |v|, the crossing time at the stone's
own speed: a gap in the load closes at the speed the ice moves, along the target too.

Each stone runs twice on the same mesh: with the default and with the quiet time of
before (re-implemented here as a monitor, the default's quiet time made longer than any
run).  Normal impacts are unchanged by construction (|v| = v_n): one is run to show the
two are bit-identical.  Targets: the normal and tangential impulses within 0.2 % of the
longer run (issue 17), the filtered and 1 us-mean peaks unchanged.

The real storm's stones (``validation/mesh_scatter``: 13-24 mm at 1.3-5.5 m/s normal and
18-20 m/s along a tilted panel) crack, and their pieces strike the panel again as they slide
and turn.  They run at k = 6 with the default and followed to their time limit (3 g1/v_n),
against the same 0.2 %.

    python validation/end_of_load/run.py [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hailfem.fem import SolverSettings
from hailfem.fem.monitors import Monitor
from hailfem.stone import simulate_stone, stone_spec
from hailfem.validation import Check, finish, markdown_table, script_main

HERE = Path(__file__).resolve().parent

# name: g1 mm, g2 mm, tilt deg, normal speed m/s, tangential speed m/s
STONES = {
    "sphere 12 mm, 100 m/s (normal)": (12.0, 0.0, 0.0, 100.0, 0.0),
    "Tippmann ball 50.8 mm, 60.6 m/s": (50.8, 0.0, 0.0, 60.6, 0.0),
    "stone 22 mm, g2 6 mm, tilt 25 deg, 80 m/s": (22.0, 6.0, 25.0, 80.0, 0.0),
    "stone 20 mm, g2 4 mm, tilt 30 deg, 20 m/s": (20.0, 4.0, 30.0, 20.0, 0.0),
    "oblique 20 mm, g2 6 mm, tilt 60 deg, 30 + 25 m/s": (20.0, 6.0, 60.0, 30.0, 25.0),
    "oblique 22 mm, g2 6 mm, tilt 25 deg, 20 + 20 m/s": (22.0, 6.0, 25.0, 20.0, 20.0),
    "oblique 13 mm, g2 3 mm, tilt 45 deg, 5 + 15 m/s": (13.0, 3.0, 45.0, 5.0, 15.0),
    "grazing sphere 13 mm, 0.85 + 17.7 m/s": (13.0, 0.0, 0.0, 0.85, 17.7),
}
QUICK = ["grazing sphere 13 mm, 0.85 + 17.7 m/s", "sphere 12 mm, 100 m/s (normal)"]
# the real storm's stones (validation/mesh_scatter: g1, g2 mm, tilt deg, normal and
# tangential speed m/s, tangential angle deg): they crack and their pieces chatter along the
# panel; at k = 6 (one run to the time limit of 3 g1/v_n costs up to 30 s here, at k = 20
# 10 min), the default against the same run followed to its time limit
REAL_STORM_K = 6.0
IMPULSE_TOL = 0.002  # issue 17: the impulse within 0.2 % of the run that follows the pile
PEAK_TOL = 1e-6  # the same steps up to the peak: equal to rounding


class QuietAtNormalSpeed(Monitor):
    """The rule before issue 17: force zero for 5 % of g1 / v_n (at least 10 us) and less
    than 2 % of m v still moving down."""

    def __init__(self, quiet: float):
        self.quiet = quiet
        self.zero_since = None

    def check(self, run):
        st = run.state
        if run.first_contact is None:
            return None
        if abs(run.last_force) > 1e-3 * run.body.full_mass * run.speed / run.time_scale:
            self.zero_since = None
            return None
        if self.zero_since is None:
            self.zero_since = st.time
        if st.time - self.zero_since < self.quiet:
            return None
        above = st.x[:, 2] > 0.0
        if (
            float(np.sum(st.m[above] * np.minimum(st.v[above, 2], 0.0)))
            < -0.02 * float(st.m.sum()) * run.speed
        ):
            return None
        return "quiet time at the normal speed (before issue 17)"


def _one(stone, k: float, long: bool) -> dict:
    g1, g2, tilt, vn, vt = stone
    # the default's quiet time made longer than any run: the monitor ends it
    settings = SolverSettings.of(quiet_time_factor=10.0) if long else SolverSettings()
    spec = stone_spec(
        g1 * 1e-3, g2 * 1e-3, np.radians(tilt), vn, vt, size_factor=k, settings=settings
    )
    quiet = max(0.05 * spec.g1 / vn, 10e-6)
    t0 = time.perf_counter()
    r = simulate_stone(spec, monitors=[QuietAtNormalSpeed(quiet)] if long else [])
    s = r.summary
    return {
        "peak_filtered_kN": s.peak_force_kN[r.impact.filter_name],
        "peak_mean1us_kN": s.peak_force_kN["mean1us"],
        "impulse_Ns": s.impulse_Ns,
        "tangential_impulse_Ns": float(np.hypot(*s.tangential_impulse_Ns)),
        "impulse_over_momentum": s.impulse_over_momentum,
        "simulated_ms": s.simulated_time_ms,
        "steps": s.steps,
        "solver_s": s.solver_time_s,
        "wall_s": time.perf_counter() - t0,
        "end_reason": s.end_reason,
        "symmetry": r.spec.model_symmetry,
        "n_elements": s.n_elements,
    }


def _to_time_limit(stone, k: float, to_limit: bool) -> dict:
    """A real-storm stone with the default end, or followed to its time limit."""
    g1, g2, tilt, vn, vt, angle = stone
    settings = SolverSettings.of(quiet_time_factor=10.0) if to_limit else SolverSettings()
    spec = stone_spec(
        g1 * 1e-3,
        g2 * 1e-3,
        np.radians(tilt),
        vn,
        vt,
        tangential_angle=np.radians(angle),
        size_factor=k,
        settings=settings,
    )
    r = simulate_stone(spec)
    s = r.summary
    return {
        "impulse_Ns": s.impulse_Ns,
        "tangential_impulse_Ns": float(np.hypot(*s.tangential_impulse_Ns)),
        "peak_filtered_kN": s.peak_force_kN[r.impact.filter_name],
        "simulated_ms": s.simulated_time_ms,
        "solver_s": s.solver_time_s,
        "end_reason": s.end_reason,
    }


def evaluate(res: dict, check: Check) -> None:
    for name, run in res.get("real_storm", {}).items():
        new, old = run["default"], run["to the time limit"]
        for what, key in (("normal", "impulse_Ns"), ("tangential", "tangential_impulse_Ns")):
            d = new[key] / old[key] - 1.0
            check(
                f"{name} (k = {res['real_storm_k']:g}): {what} impulse against the run followed "
                "to its time limit",
                abs(d) <= IMPULSE_TOL,
                f"{d:+.3%} ({new['simulated_ms']:.2f} against {old['simulated_ms']:.2f} ms)",
                f"within {IMPULSE_TOL:.1%}",
                reason="issue 17's bound against the run that follows the pile: the real "
                "storm's pieces strike again after the quiet time",
            )
    for name, run in res["stones"].items():
        new, old = run["default"], run["before"]
        if name.endswith("(normal)"):
            same = all(new[q] == old[q] for q in ("impulse_Ns", "steps", "peak_filtered_kN"))
            check(
                f"{name}: the same run as before",
                same,
                [new["steps"], old["steps"], new["impulse_Ns"], old["impulse_Ns"]],
                "bit-identical",
                reason="|v| = v_n: the quiet time did not change, nor may the result",
                kind="conservation",
            )
            continue
        d_imp = new["impulse_Ns"] / old["impulse_Ns"] - 1.0
        check(
            f"{name}: normal impulse against the rule before",
            abs(d_imp) <= IMPULSE_TOL,
            f"{d_imp:+.4%} ({new['simulated_ms']:.3f} against {old['simulated_ms']:.3f} ms)",
            f"within {IMPULSE_TOL:.1%}",
            reason="issue 17's bound: ending when the load is done may lose at most 0.2 % "
            "of the impulse of the run that follows the pile",
        )
        if old["tangential_impulse_Ns"] > 1e-3 * old["impulse_Ns"]:
            d_t = new["tangential_impulse_Ns"] / old["tangential_impulse_Ns"] - 1.0
            check(
                f"{name}: tangential impulse against the rule before",
                abs(d_t) <= IMPULSE_TOL,
                f"{d_t:+.4%}",
                f"within {IMPULSE_TOL:.1%}",
                reason="the friction impulse is bounded by the normal one: the same 0.2 %",
            )
        for key in ("peak_filtered_kN", "peak_mean1us_kN"):
            d = new[key] / old[key] - 1.0
            check(
                f"{name}: {key.removeprefix('peak_').removesuffix('_kN')} peak unchanged",
                abs(d) <= PEAK_TOL,
                f"{d:+.2e}",
                f"within {PEAK_TOL:g}",
                reason="the two runs take the same steps up to the peak: a different peak "
                "means the end rule reached into the load",
                kind="conservation",
            )


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two stones at k = 8 (the tests)")
    a = ap.parse_args(argv)
    check = Check("end_of_load", scope="solver", kind="target")
    k = 8.0 if a.quick else 20.0
    names = QUICK if a.quick else list(STONES)
    _one(STONES[QUICK[1]], 6.0, long=False)  # compile the kernels outside the timings
    res = {"size_factor": k, "stones": {}}
    for name in names:
        res["stones"][name] = {
            "default": _one(STONES[name], k, long=False),
            "before": _one(STONES[name], k, long=True),
        }
    if not a.quick:
        from hailfem.validation import study_module

        storm = study_module("mesh_scatter").REAL_STORM
        res["real_storm_k"] = REAL_STORM_K
        res["real_storm"] = {
            name: {
                "default": _to_time_limit(stone, REAL_STORM_K, False),
                "to the time limit": _to_time_limit(stone, REAL_STORM_K, True),
            }
            for name, stone in storm.items()
        }
    evaluate(res, check)
    rows = []
    for name, run in res["stones"].items():
        new, old = run["default"], run["before"]
        rows.append(
            [
                name,
                f"{new['simulated_ms']:.3f} / {old['simulated_ms']:.3f}",
                f"{new['solver_s']:.2f} / {old['solver_s']:.2f}",
                f"{new['impulse_Ns'] / old['impulse_Ns'] - 1:+.4%}",
                f"{new['peak_filtered_kN'] / old['peak_filtered_kN'] - 1:+.1e}",
                new["end_reason"],
            ]
        )
    for name, run in res.get("real_storm", {}).items():
        new, old = run["default"], run["to the time limit"]
        rows.append(
            [
                f"{name} (k = {REAL_STORM_K:g}; before: to its time limit)",
                f"{new['simulated_ms']:.3f} / {old['simulated_ms']:.3f}",
                f"{new['solver_s']:.2f} / {old['solver_s']:.2f}",
                f"{new['impulse_Ns'] / old['impulse_Ns'] - 1:+.4%}",
                f"{new['peak_filtered_kN'] / old['peak_filtered_kN'] - 1:+.1e}",
                new["end_reason"],
            ]
        )
    report = (
        f"# End of the load (k = {k:g})\n\n"
        "Default quiet time (g1/|v|) against the one it replaced (g1/v_n), same mesh; "
        "`python validation/end_of_load/run.py`.\n\n"
        + markdown_table(
            [
                "stone",
                "simulated ms (default / before)",
                "solver s (default / before)",
                "impulse change",
                "filtered peak change",
                "default ended by",
            ],
            rows,
        )
    )
    print(report)
    if a.quick:
        check.assert_all()
        return {**res, "checks": check.items}
    return finish(HERE, res, report, check)


if __name__ == "__main__":
    script_main(main)
