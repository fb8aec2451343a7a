"""End of the load: when a quiet run's load is done, against the run followed to its limit.

A run ends once the force has been zero for a quiet time (5 % of g1 / |v|, the crossing
time at the stone's own speed) and the load is done.  Two rules say when it is:

* ``momentum`` (the default): less than 2 % of m v in the node velocities towards the
  plane;
* ``forecast`` (``--end-rule forecast``): less than 0.1 % of m v will still land before the
  time limit, forecast from the state (hailfem/fem/free_flight): the pieces of intact ice
  fly as rigid bodies, turning as they go, and loose nodes fly straight.

Node momentum says nothing about what will land: a stone that spins as it leaves moves half
its nodes towards the plane and never returns, and a cracked stone sliding along a tilted
panel turns its pieces down onto it again while most nodes move away.

Each stone runs three times on the same mesh: with each rule and followed to its time
limit (3 g1 / v_n; the quiet time made longer than the run), the run that follows the pile
to rest.  Targets: the normal and tangential impulses within 0.2 % of the run to the time
limit (issue 17), the filtered and 1 us-mean peaks unchanged, and a stone that spins away
not followed long after its last strike.

The stones: eight field and test classes at k = 20, and the real storm's stones
(``validation/mesh_scatter``: 13-24 mm at 1.3-5.5 m/s normal and 18-20 m/s along a panel
tilted 30 deg; they crack, and their pieces strike the panel again as they slide and turn)
at k = 6, where one run to its time limit costs up to 30 s (at k = 20: 10 min).

    python validation/end_of_load/run.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from hailfem.fem import SolverSettings
from hailfem.stone import simulate_stone, stone_spec
from hailfem.validation import (
    PROVENANCE_NOT_RECORDED,
    Check,
    finish,
    markdown_table,
    script_main,
)

HERE = Path(__file__).resolve().parent

# name: g1 mm, g2 mm, tilt deg, normal speed m/s, tangential speed m/s, its angle deg
STONES = {
    "sphere 12 mm, 100 m/s (normal)": (12.0, 0.0, 0.0, 100.0, 0.0, 0.0),
    "Tippmann ball 50.8 mm, 60.6 m/s": (50.8, 0.0, 0.0, 60.6, 0.0, 0.0),
    "stone 22 mm, g2 6 mm, tilt 25 deg, 80 m/s": (22.0, 6.0, 25.0, 80.0, 0.0, 0.0),
    "stone 20 mm, g2 4 mm, tilt 30 deg, 20 m/s": (20.0, 4.0, 30.0, 20.0, 0.0, 0.0),
    "oblique 20 mm, g2 6 mm, tilt 60 deg, 30 + 25 m/s": (20.0, 6.0, 60.0, 30.0, 25.0, 0.0),
    "oblique 22 mm, g2 6 mm, tilt 25 deg, 20 + 20 m/s": (22.0, 6.0, 25.0, 20.0, 20.0, 0.0),
    "oblique 13 mm, g2 3 mm, tilt 45 deg, 5 + 15 m/s": (13.0, 3.0, 45.0, 5.0, 15.0, 0.0),
    "grazing sphere 13 mm, 0.85 + 17.7 m/s": (13.0, 0.0, 0.0, 0.85, 17.7, 0.0),
}
STONES_K = 20.0
REAL_STORM_K = 6.0
# the tests: a spinning real-storm stone (the default rule follows it to its time limit)
# and a normal impact
QUICK = {
    "real storm 13.8 mm, 1.3 + 18.1 m/s": REAL_STORM_K,
    "sphere 12 mm, 100 m/s (normal)": 8.0,
}
IMPULSE_TOL = 0.002  # issue 17: the impulse within 0.2 % of the run that follows the pile
PEAK_TOL = 1e-6  # the same steps up to the peak: equal to rounding
MODES = ("default", "forecast", "to the time limit")
# what changed in this study's checks against its version at 3af1983 (no tolerance changed)
CHECKS_CHANGED = {
    "reference": "every stone is compared with the same run followed to its time limit; "
    "before, the classes were compared with the quiet-time rule before issue 17 and only the "
    "real-storm stones with their runs to the limit. IMPULSE_TOL (0.2 %) and PEAK_TOL (1e-6) "
    "are unchanged; the check names now say which end rule they concern",
    "removed": "'sphere 12 mm, 100 m/s (normal): the same run as before' (bit-identical): it "
    "compared two quiet-time rules, one of which no longer exists; the normal sphere is held "
    "to the 0.2 % impulse and 1e-6 peak checks against its run to the time limit instead "
    "(looser than bit identity; met at +0.0000 %, both runs end by the time limit)",
    "added": "the forecast's impulse and peak checks; the evidence check that the 0.2 % bound "
    "rules out the default; the spinning stone followed at most 1 % of its time limit after "
    "its last strike (one quiet time is 0.1 % of it), for both rules",
}
FORECAST = {"end_rule": "forecast"}
# a quiet time longer than any run: the time limit ends it
SETTINGS = {"default": {}, "forecast": FORECAST, "to the time limit": {"quiet_time_factor": 1e4}}


def _run(stone, k: float, mode: str) -> dict:
    g1, g2, tilt, vn, vt, angle = stone
    settings = SolverSettings.of(**SETTINGS[mode])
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
    t0 = time.perf_counter()
    r = simulate_stone(spec)
    s = r.summary
    t, f = r.impact.time_raw, r.impact.force_raw
    strikes = np.nonzero(np.abs(f) > 1e-3 * np.abs(f).max(initial=0.0))[0]
    return {
        "peak_filtered_kN": s.peak_force_kN[r.impact.filter_name],
        "peak_mean1us_kN": s.peak_force_kN["mean1us"],
        "impulse_Ns": s.impulse_Ns,
        "tangential_impulse_Ns": float(np.hypot(*s.tangential_impulse_Ns)),
        "impulse_over_momentum": s.impulse_over_momentum,
        "simulated_ms": s.simulated_time_ms,
        "last_strike_ms": float(t[strikes[-1]]) * 1e3 if len(strikes) else 0.0,
        "steps": s.steps,
        "solver_s": s.solver_time_s,
        "wall_s": time.perf_counter() - t0,
        "end_reason": s.end_reason,
        "symmetry": r.spec.model_symmetry,
        "n_elements": s.n_elements,
    }


SCOPE = {"default": "default", "forecast": FORECAST}
SPINS_AWAY = "real storm 13.8 mm, 1.3 + 18.1 m/s"


def _impulse_checks(check: Check, name: str, k: float, run: dict, mode: str) -> list[str]:
    """The 0.2 % checks of one rule on one stone; returns its misses."""
    limit, new, misses = run["to the time limit"], run[mode], []
    for what, key in (("normal", "impulse_Ns"), ("tangential", "tangential_impulse_Ns")):
        if key == "tangential_impulse_Ns" and not limit[key] > 1e-3 * limit["impulse_Ns"]:
            continue  # no friction impulse to speak of
        d = new[key] / limit[key] - 1.0
        ok = check(
            f"{name} (k = {k:g}), {mode}: {what} impulse against the run followed to "
            "its time limit",
            abs(d) <= IMPULSE_TOL,
            f"{d:+.4%} ({new['simulated_ms']:.3f} against {limit['simulated_ms']:.3f} ms)",
            f"within {IMPULSE_TOL:.1%}",
            scope=SCOPE[mode],
            reason="issue 17's bound: ending when the load is done may lose at most 0.2 % of "
            "the impulse of the run that follows the pile (the forecast's 0.1 % of m v that "
            "may still land gives back at most twice that)",
        )
        if not ok:
            misses.append(f"{name}, {what}: {d:+.3%}")
    for key in ("peak_filtered_kN", "peak_mean1us_kN"):
        d = new[key] / limit[key] - 1.0
        check(
            f"{name} (k = {k:g}), {mode}: "
            f"{key.removeprefix('peak_').removesuffix('_kN')} peak unchanged",
            abs(d) <= PEAK_TOL,
            f"{d:+.2e}",
            f"within {PEAK_TOL:g}",
            scope=SCOPE[mode],
            reason="the two runs take the same steps up to the peak: a different peak means "
            "the end rule reached into the load",
            kind="conservation",
        )
    return misses


def evaluate(res: dict, check: Check) -> None:
    groups = [(res["stones"], res["size_factor"]), (res["real_storm"], res["real_storm_k"])]
    misses = {"default": [], "forecast": []}
    for runs, k in groups:
        for name, run in runs.items():
            for mode in misses:
                misses[mode] += _impulse_checks(check, name, k, run, mode)
    if "quick_k" not in res:  # the stones whose pieces strike again run in the full study
        check(
            "the 0.2 % impulse bound rules out the momentum rule (the default)",
            bool(misses["default"]),
            "; ".join(misses["default"]) or "it passes on every stone",
            "fails on at least one stone",
            scope=FORECAST,
            reason="a check counts as evidence only if a rule it should rule out fails it: "
            "node momentum ends the runs of cracked stones whose pieces strike again",
            kind="evidence",
        )
    if SPINS_AWAY in res["real_storm"]:
        run = res["real_storm"][SPINS_AWAY]
        after = {m: run[m]["simulated_ms"] - run[m]["last_strike_ms"] for m in MODES}
        limit = run["to the time limit"]["simulated_ms"]
        for mode in ("default", "forecast"):
            check(
                f"a stone that spins away ({SPINS_AWAY}, k = {res['real_storm_k']:g}), "
                f"{mode}: followed after its last strike",
                after[mode] <= 0.01 * limit,
                f"{after[mode]:.3f} ms after a strike at {run[mode]['last_strike_ms']:.3f} ms "
                f"(time limit {limit:.2f} ms)",
                "<= 1 % of the time limit",
                scope=SCOPE[mode],
                reason="issue 17: end the run when the load is done; once the pieces leave "
                "for good there is nothing left to compute, and the rule's own wait is one "
                "quiet time (here 0.04 ms, 0.1 % of the limit) and a forecast",
            )


def _rows(runs: dict, k: float) -> list[list]:
    rows = []
    for name, run in runs.items():
        d, f, lim = run["default"], run["forecast"], run["to the time limit"]
        rows.append(
            [
                f"{name} (k = {k:g})",
                f"{lim['last_strike_ms']:.3f}",
                f"{d['simulated_ms']:.3f} / {f['simulated_ms']:.3f} / {lim['simulated_ms']:.3f}",
                f"{d['solver_s']:.2f} / {f['solver_s']:.2f} / {lim['solver_s']:.2f}",
                f"{d['impulse_Ns'] / lim['impulse_Ns'] - 1:+.4%}",
                f"{f['impulse_Ns'] / lim['impulse_Ns'] - 1:+.4%}",
                f"{f['peak_filtered_kN'] / lim['peak_filtered_kN'] - 1:+.1e}",
                f["end_reason"],
            ]
        )
    return rows


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two stones (the tests)")
    ap.add_argument(
        "--forecast-only",
        action="store_true",
        help="rerun only the forecast's runs, keeping the stored default and time-limit runs "
        "(valid while only hailfem/fem/free_flight.py changed: those runs never call it)",
    )
    a = ap.parse_args(argv)
    check = Check("end_of_load", scope="solver", kind="target")
    from hailfem.validation import study_module

    storm = study_module("mesh_scatter").REAL_STORM
    _run(STONES["sphere 12 mm, 100 m/s (normal)"], 6.0, "default")  # compile outside timings
    res = {"size_factor": STONES_K, "stones": {}, "real_storm_k": REAL_STORM_K, "real_storm": {}}
    if a.forecast_only:
        stored = json.loads((HERE / "results.json").read_text(encoding="utf-8"))
        res.update({g: stored[g] for g in ("stones", "real_storm")})
        # the default's and the time limit's runs are the stored ones: their code stays theirs
        res["provenance"] = stored.get("provenance") or dict(PROVENANCE_NOT_RECORDED)
        if stored.get("provenance_of_partial_reruns"):
            res["provenance_of_partial_reruns"] = stored["provenance_of_partial_reruns"]
        t0 = time.perf_counter()
        for group, every in (("stones", STONES), ("real_storm", storm)):
            k = STONES_K if group == "stones" else REAL_STORM_K
            for name in res[group]:
                res[group][name]["forecast"] = _run(every[name], k, "forecast")
        res["wall_time_s"] = stored["wall_time_s"]
        res["forecast_rerun"] = {
            "why": "hailfem/fem/free_flight.py changed after the full run (pieces joined "
            "through faces, not nodes; a sample turns a piece by at most 0.05 rad; guards "
            "against non-finite and endless forecasts), and hailfem/fem/settings.py only "
            "gained input checks and help text; the "
            "default and time-limit runs never call it and are kept",
            "wall_time_s": time.perf_counter() - t0,
        }
        plan = []
    elif a.quick:
        plan = [("real_storm", n, storm[n], k) for n, k in QUICK.items() if n in storm]
        plan += [("stones", n, STONES[n], k) for n, k in QUICK.items() if n in STONES]
        res["quick_k"] = dict(QUICK)
    else:
        plan = [("stones", n, s, STONES_K) for n, s in STONES.items()]
        plan += [("real_storm", n, s, REAL_STORM_K) for n, s in storm.items()]
    for group, name, stone, k in plan:
        res[group][name] = {mode: _run(stone, k, mode) for mode in MODES}
    evaluate(res, check)
    rows = _rows(res["stones"], res["size_factor"] if not a.quick else 8.0)
    rows += _rows(res["real_storm"], REAL_STORM_K)
    totals = {
        m: sum(r[m]["solver_s"] for g in ("stones", "real_storm") for r in res[g].values())
        for m in MODES
    }
    report = (
        "# End of the load\n\n"
        "The default end rule (node momentum below 2 % of m v), `--end-rule forecast` (less "
        "than 0.1 % of m v will still land) and the same run followed to its time limit, "
        "same mesh; "
        "`python validation/end_of_load/run.py`. Impulse changes are against the run to the "
        "time limit."
        + (
            " The forecast's runs were rerun after hailfem/fem/free_flight.py changed "
            "(`--forecast-only`); the others are those of the full run."
            if "forecast_rerun" in res
            else ""
        )
        + "\n\n"
        + markdown_table(
            [
                "stone",
                "last strike ms",
                "simulated ms (default / forecast / limit)",
                "solver s (default / forecast / limit)",
                "impulse, default",
                "impulse, forecast",
                "filtered peak, forecast",
                "forecast ended by",
            ],
            rows,
        )
        + f"\n\nSolver time over all stones: default {totals['default']:.1f} s, forecast "
        f"{totals['forecast']:.1f} s, to the time limit {totals['to the time limit']:.1f} s.\n"
    )
    res["solver_s_total"] = totals
    res["checks_changed"] = CHECKS_CHANGED
    print(report)
    if a.quick:
        check.assert_all()
        return {**res, "checks": check.items}
    return finish(HERE, res, report, check)


if __name__ == "__main__":
    script_main(main)
