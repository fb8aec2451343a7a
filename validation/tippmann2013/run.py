"""Ice physics by evidence: the Tippmann ball (50.8 mm, 60.6 m/s) and two field stones
under every failure treatment, against mesh convergence, code to code and the measured trends.

No measured force curve is available (SPEC.md section 6; reference/README.md), so what is
checked is what holds without one:

* mesh convergence, k = 10, 20, 30, 40 (element size g1/k), of the filtered peak, the 50 us
  window-mean peak, the time of the peak, I/mv and the wall time, for every treatment on
  the Tippmann ball (half model) and two field stones; the default must change <= 5 %
  from k = 30 to 40 on the ball and from k = 20 to 30 on the stones, and the mirror models
  run here must agree with the full model within 5 % at k = 20 (one mesh each; the spheres
  run as the half models ``auto`` chooses for breaking spheres, ``validation/mirror_models``
  compares them with quarter and full models over six meshes);
* the trends of the 149 ice-ball tests (SPEC section 6): peak force rising strongly with
  diameter (31.8-50.8 mm at 60.6 m/s) and speed (30-105 m/s at 50.8 mm), the time of the
  peak short and rising only slightly, impulse / momentum in 0.8-1.12 for shattering ice;
* code to code with OpenRadioss on the same model (openradioss/): instantaneous erosion in
  hailfem's default formulation against their erosion run (the impulse history at every time
  from 0.02 ms; window means from the cumulative impulse: 6.80 kN 50 us, 8.40 kN 10 us),
  and no failure against their run without it;
* the sensitivity of the default to its inputs (tensile strength, crack speed, friction
  angle, dispersal, distortion limit) and to the contact (penalty against kinematic).

Every stone runs through hailfem's result store, so a rerun reuses what is done.  The T_p
miss is diagnosed further in ``tensile_rate.py`` (the speed sweep under a rate-dependent
tensile strength and under each sensitivity input).

    python validation/tippmann2013/run.py [--quick] [--workers N]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from functools import cache
from pathlib import Path

import numpy as np

from hailfem.data import load_json
from hailfem.fem import SolverSettings
from hailfem.fem.signals import apply_filter, window_mean
from hailfem.validation import ISSUE8_EROSION, Check, finish, markdown_table, script_main

HERE = Path(__file__).resolve().parent
BAND = load_json("tippmann2013_experiment.json")["impulse_over_momentum_band"]

# the treatments compared; the first is the default; "before issue 9" are exactly the
# defaults of issue 8 (distortion limit 0.2, criterion on the nodal-averaged pressure)
TREATMENTS = {
    "crush (default)": {},
    "erode, instantaneous": {"failure": "erode", "failure_delay": 0.0},
    "erode, 3 us (before issue 9)": ISSUE8_EROSION,
    "fail, 3 us (before issue 9)": {**ISSUE8_EROSION, "failure": "fail"},
    "none": {"failure": "none"},
}
DEFAULT = "crush (default)"
# every treatment with failure shatters the ball (no rebound): the measured band applies
SHATTERING = (
    "crush (default)",
    "erode, instantaneous",
    "erode, 3 us (before issue 9)",
    "fail, 3 us (before issue 9)",
)

CASES = {
    # the model auto runs for each (breaking spheres: half, validation/mirror_models), stated
    # so that the study's record names the model it holds
    "Tippmann ball 50.8 mm, 60.6 m/s": {"g1": 0.0508, "speed": 60.6, "symmetry": "half"},
    "field sphere 12 mm, 100 m/s": {"g1": 0.012, "speed": 100.0, "symmetry": "half"},
    "field stone 12.8 mm, g2 5 mm, tilt 81 deg, 100 m/s (S0 stone 0)": {
        "g1": 0.0128,
        "g2": 0.005,
        "tilt": float(np.radians(81.1)),
        "speed": 100.0,
        "symmetry": "half",
    },
}
BALL = "Tippmann ball 50.8 mm, 60.6 m/s"
KS = (10, 20, 30, 40)
DIAMETERS_MM = (31.8, 38.1, 44.5, 50.8)
SPEEDS = (13.0, 30.0, 60.6, 105.0)
# crests of the filtered force kept per run, down to this fraction of its peak (the T_p
# candidates below use a band inside it)
CREST_FLOOR = 0.7
# what a force record of lower bandwidth would call the time of the peak (zero-phase, like
# the default's butter4-50kHz)
LOWER_BANDWIDTHS = ("butter4-25kHz", "butter4-15kHz", "butter4-10kHz")
SENSITIVITY = {
    "tensile strength 0.7 MPa": {"tensile_strength": 0.7e6},
    "tensile strength 3.1 MPa": {"tensile_strength": 3.1e6},
    "crack speed 500 m/s": {"crack_speed": 500.0},
    "crack speed 1300 m/s": {"crack_speed": 1300.0},
    "friction angle 20 deg": {"crushed_friction_angle": 20.0},
    "friction angle 35 deg": {"crushed_friction_angle": 35.0},
    "dispersed dilation 1.03": {"dispersed_dilation": 1.03},
    "dispersed dilation 1.3": {"dispersed_dilation": 1.3},
    "distortion limit 0.2": {"distortion_erosion": 0.2},
    "distortion limit 0.8": {"distortion_erosion": 0.8},
    "penalty contact": {"contact": "penalty"},
}


def spec(case: dict, k: float, settings: dict, symmetry: str | None = None):
    from hailfem.stone import stone_spec

    c = dict(case)
    sym = symmetry or c.pop("symmetry")
    c.pop("symmetry", None)
    return stone_spec(
        c.pop("g1"), size_factor=k, symmetry=sym, settings=SolverSettings.of(**settings), **c
    )


NAN_METRICS = (
    "peak_filtered_kN",
    "time_to_peak_ms",
    "impulse_over_momentum",
    "duration_ms",
    "steps",
    "n_elements",
    "wall_s",
    "max_energy_balance_error",
    "peak_mean10us_kN",
    "time_mean10us_ms",
    "peak_mean50us_kN",
    "time_mean50us_ms",
)


def metrics(rec) -> dict:
    """What the tables report, from a stone record (1 us bin means, exact impulse)."""
    if isinstance(rec, Stopped):
        return {
            **{q: float("nan") for q in NAN_METRICS},
            "end_reason": f"stopped: {rec.message}",
            "element_fates": {},
        }
    s = rec.impact
    t_edges = np.arange(len(rec.force) + 1) * rec.interval
    impulse = np.concatenate([[0.0], np.cumsum(rec.force) * rec.interval])
    out = {
        "peak_filtered_kN": s.peak_force_kN[rec.filter_name],
        "time_to_peak_ms": s.time_to_peak_ms[rec.filter_name],
        "impulse_over_momentum": s.impulse_over_momentum,
        "duration_ms": s.contact_duration_ms,
        "steps": s.steps,
        "n_elements": s.n_elements,
        "wall_s": s.wall_time_s,
        "max_energy_balance_error": s.max_energy_balance_error,
        "end_reason": s.end_reason,
        "element_fates": {k: v for k, v in s.element_fates.items() if v > 0},
    }
    for w in (10, 50):
        t, f = window_mean(t_edges, impulse, w * 1e-6)
        k = int(np.argmax(f))
        out[f"peak_mean{w}us_kN"] = float(f[k] * 1e-3)
        out[f"time_mean{w}us_ms"] = float(t[k] * 1e3)
    out["crests"] = crests(rec.filtered, rec.interval)
    out["time_to_peak_by_filter_ms"] = {
        name: float((np.argmax(apply_filter(rec.force, rec.interval, name)) + 0.5) * rec.interval)
        * 1e3
        for name in LOWER_BANDWIDTHS
    }
    return out


def crests(filtered: np.ndarray, interval: float) -> list[list[float]]:
    """The local maxima of a filtered force history (bin centres, ``interval`` s apart) at or
    above :data:`CREST_FLOOR` of its peak: ``[[time ms, force over the peak], ...]``.  The
    peak itself is one of them, so its time is the time of the peak."""
    f = np.asarray(filtered, dtype=float)
    peak = float(f.max(initial=0.0))
    if f.size < 3 or peak <= 0.0:
        return []
    # the first sample of a flat top, as argmax takes it: a crest is never counted twice
    inner = np.nonzero((f[1:-1] > f[:-2]) & (f[1:-1] >= f[2:]))[0] + 1
    idx = np.union1d(inner, [int(np.argmax(f))])
    idx = idx[f[idx] >= CREST_FLOOR * peak]
    return [[float((i + 0.5) * interval * 1e3), float(f[i] / peak)] for i in idx]


@cache
def _mesh_scatter() -> dict:
    return json.loads((HERE.parent / "mesh_scatter" / "results.json").read_text())["classes"][BALL]


def mesh_scatter_band() -> float:
    """Two standard deviations of the Tippmann ball's filtered peak over its meshes at k = 20
    (validation/mesh_scatter/results.json), as a fraction of the peak."""
    return 2.0 * float(_mesh_scatter()["peak_filtered_kN"]["std_over_mean"])


def smallest_consistent_band(crests_by_speed: list[list[list[float]]]) -> float | None:
    """The smallest band below the peak (a fraction of it) within which one crest per speed
    meets the T_p trend (:func:`consistent_times`); None if none does down to CREST_FLOOR."""
    bands = sorted({1.0 - c[1] for cs in crests_by_speed for c in cs})
    for band in bands:
        cands = [[c[0] for c in cs if 1.0 - c[1] <= band] for cs in crests_by_speed]
        if consistent_times(cands, T_P_LOWEST_RATIO) is not None:
            return band
    return None


def consistent_times(candidates: list[list[float]], lowest_ratio: float) -> list[float] | None:
    """One time per speed, from each speed's candidates (in order of speed), such that no
    later time is below ``lowest_ratio`` of an earlier one; ``None`` if there is none.

    Taking at every speed the earliest candidate that the times before it allow is optimal:
    it keeps the largest earlier time, the only thing that constrains later speeds, least."""
    chosen: list[float] = []
    for times in candidates:
        floor = lowest_ratio * max(chosen, default=0.0)
        ok = [t for t in times if t >= floor]
        if not ok:
            return None
        chosen.append(min(ok))
    return chosen


class Runs:
    """Runs stones through the result store (side by side on ``workers`` processes)."""

    def __init__(self, workers: int):
        from hailfem.run import ResultStore, make_executor

        self.store = ResultStore()
        self.executor = make_executor("serial" if workers == 1 else "process", workers)

    def __enter__(self):
        self.ex = self.executor.__enter__()
        return self

    def __exit__(self, *exc):
        return self.executor.__exit__(*exc)

    def __call__(self, specs: dict) -> dict:
        """``{name: spec}`` -> ``{name: (metrics, record)}``; a stone the solver stops (an
        unstable treatment) gets NaN metrics and its message, and the study goes on."""
        from hailfem.errors import SimulationError
        from hailfem.run import run_stones

        try:
            records, _ = run_stones(list(specs.values()), self.ex, self.store, progress=False)
        except SimulationError:
            records = {}
            for sp in specs.values():
                try:
                    records.update(run_stones([sp], self.ex, self.store, progress=False)[0])
                except SimulationError as e:
                    records[sp.key()] = Stopped(str(e))
        return {n: (metrics(records[sp.key()]), records[sp.key()]) for n, sp in specs.items()}


class Stopped:
    """A stone the solver stopped: no force history, the message says where."""

    def __init__(self, message: str):
        self.message = message


def convergence(runs: Runs, ks, cases, treatments) -> dict:
    specs = {
        (c, t, k): spec(cases[c], k, treatments[t]) for c in cases for t in treatments for k in ks
    }
    done = runs(specs)
    out: dict = {}
    for (c, t, k), (m, rec) in done.items():
        out.setdefault(c, {}).setdefault(t, {})[k] = {**m, "_rec": rec}
    return out


def clean_walls(
    treatments: dict, k: float = 20, repeats: int = 2, steps: dict | None = None
) -> dict:
    """Wall time (s) of the ball at ``k`` per treatment, in this process, compiled first,
    best of two: the study's own wall times ran side by side with other stones.  ``steps``
    (a dict) also receives each treatment's time steps."""
    from hailfem.stone import simulate_stone

    out = {}
    for name, t in treatments.items():
        simulate_stone(spec(CASES[BALL], 6, t))  # compile this treatment's kernel
        best = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = simulate_stone(spec(CASES[BALL], k, t))
            best = min(best, time.perf_counter() - t0)
        out[name] = best
        if steps is not None:
            steps[name] = r.summary.steps
    return out


def change(rows: dict, k1, k2, q: str) -> float:
    return rows[k2][q] / rows[k1][q] - 1


def code_to_code(runs: Runs, k: float = 20) -> dict:
    """Instantaneous erosion and no failure against OpenRadioss on the same model."""
    ref_e = np.loadtxt(HERE / "openradioss" / "erode_h2.54mm.csv", delimiter=",", skiprows=1)
    ref_n = np.loadtxt(HERE / "openradioss" / "noerode_h2.54mm.csv", delimiter=",", skiprows=1)
    ball = CASES[BALL]
    done = runs(
        {
            "erode": spec(ball, k, TREATMENTS["erode, instantaneous"], "full"),
            "none": spec(ball, k, TREATMENTS["none"], "full"),
        }
    )
    (m_e, rec_e), (m_n, rec_n) = done["erode"], done["none"]
    grid = np.linspace(0.02, 1.0, 99)  # ms
    theirs = np.interp(grid, ref_e[:, 0], ref_e[:, 2])
    mine = np.interp(
        grid,
        np.arange(1, len(rec_e.force) + 1) * rec_e.interval * 1e3,
        np.cumsum(rec_e.force) * rec_e.interval,
    )
    local = np.abs(mine - theirs) / theirs
    worst = int(np.argmax(local))
    momentum = rec_e.impact.momentum_Ns
    refs = {}
    for name, ref in (("erode", ref_e), ("none", ref_n)):
        for w in (10, 50):
            t, f = window_mean(ref[:, 0] * 1e-3, ref[:, 2], w * 1e-6)
            j = int(np.argmax(f))
            refs[f"{name}_mean{w}us"] = (float(f[j] * 1e-3), float(t[j] * 1e3))
    out = {
        "mesh": f"full model, k = {k:g} (h = {50.8 / k:.2f} mm; OpenRadioss h = 2.54 mm)",
        "erode": {
            "ours": {kk: v for kk, v in m_e.items()},
            "openradioss_mean50us_kN_at_ms": refs["erode_mean50us"],
            "openradioss_mean10us_kN_at_ms": refs["erode_mean10us"],
            "impulse_history_worst_local_deviation": float(local[worst]),
            "at_ms": float(grid[worst]),
            "ours_impulse_over_mv_at_0.05ms": float(np.interp(0.05, grid, mine) / momentum),
            "openradioss_impulse_over_mv_at_0.05ms": float(
                np.interp(0.05, grid, theirs) / momentum
            ),
        },
        "none": {
            "ours": {kk: v for kk, v in m_n.items()},
            "openradioss_mean10us_kN_at_ms": refs["none_mean10us"],
            "openradioss_mean50us_kN_at_ms": refs["none_mean50us"],
        },
    }
    e = out["erode"]
    # what differs, computed from the two runs (not prose)
    e["why_they_differ"] = (
        f"largest local difference of the cumulative impulse {local[worst]:.1%} at "
        f"{grid[worst]:.3f} ms; at 0.05 ms ours has delivered "
        f"{e['ours_impulse_over_mv_at_0.05ms']:.3f} m v and OpenRadioss "
        f"{e['openradioss_impulse_over_mv_at_0.05ms']:.3f} m v; the 50 us window-mean peak is "
        f"{m_e['peak_mean50us_kN']:.2f} kN at {m_e['time_mean50us_ms']:.3f} ms against "
        f"{refs['erode_mean50us'][0]:.2f} kN at {refs['erode_mean50us'][1]:.3f} ms"
    )
    # what the checks need, stored so that they can be re-evaluated from the results
    within = np.nonzero(local > 0.10)[0]
    e["impulse_history_within_10pct_from_ms"] = (
        float(grid[within[-1] + 1])
        if within.size and within[-1] + 1 < grid.size
        else (float(grid[0]) if not within.size else None)
    )
    gap = np.abs(mine - theirs) / momentum
    g = int(np.argmax(gap))
    e["impulse_gap_over_mv_max"] = float(gap.max())
    e["impulse_gap_at_ms"] = float(grid[g])
    out["_curves"] = (rec_e, rec_n, ref_e, ref_n)
    return out


def sweeps(runs: Runs, k: float, treatments: dict) -> dict:
    ball = CASES[BALL]
    specs = {}
    for t, s in treatments.items():
        for d in DIAMETERS_MM:
            specs[(t, "D", d)] = spec({**ball, "g1": d * 1e-3}, k, s)
        for v in SPEEDS:
            specs[(t, "v", v)] = spec({**ball, "speed": v}, k, s)
    done = runs(specs)
    out: dict = {}
    for (t, what, x), (m, _) in done.items():
        out.setdefault(t, {}).setdefault(what, {})[x] = m
    return out


BOUNDS = {"dust jet": "erode, instantaneous", "intact": "none"}
TREND_REASONS = {
    "F rises with D faster than D^2 (31.8-50.8 mm)": "a dust jet's momentum flux rho v^2 pi "
    "R^2 grows exactly as D^2; the measurements ask for more (SPEC section 6: F_p roughly "
    "linear in kinetic energy, about D^3)",
    "F rises with v (13-105 m/s)": "the measured F_p increases significantly with speed "
    "(SPEC section 6); an exponent below 0.5 would be a load that saturates",
    "T_p does not fall steeply with v (13-105 m/s)": "the measured T_p increases slightly with "
    "speed (SPEC section 6) where a dust jet's R/v falls 8x over 13-105 m/s; a fall of 20 % "
    "between any two speeds of the sweep is allowed for the peak time's sampling and scatter",
    "T_p rises at most slightly with D": "the measured T_p increases slightly with size; at "
    "most doubling over 31.8-50.8 mm (a dust jet's R/v gives 1.6)",
    "I/mv in the measured band": "the 149 Hopkinson-bar tests' impulse over momentum "
    "(hailfem/data/tippmann2013_experiment.json)",
}


def _keyed(rows: dict) -> dict:
    """A table keyed by k, D or v with float keys (results.json stores them as text)."""
    return {float(k): v for k, v in rows.items()}


# the T_p trend allows a fall of 20 % between any two speeds (TREND_REASONS)
T_P_LOWEST_RATIO = 0.8


def _steepest_fall(tp: list[float]) -> float:
    """The smallest ratio of T_p at a higher speed of the sweep to T_p at a lower one."""
    return min(tp[j] / tp[i] for i in range(len(tp)) for j in range(i + 1, len(tp)))


def _slope(x, y) -> tuple[float, float]:
    """Exponent of y ~ x^n by least squares in log-log, and its standard error."""
    (n, _), cov = np.polyfit(np.log(x), np.log(y), 1, cov=True)
    return float(n), float(np.sqrt(cov[0, 0]))


def trend_verdicts(sw: dict, scatter: float | None = None) -> dict:
    """The measured trends of SPEC section 6 on each treatment's sweep, over the whole
    measured range (D 31.8-50.8 mm at 60.6 m/s, v 13-105 m/s at 50.8 mm).  ``scatter``: the
    fraction of the peak within which a crest could be the peak on another mesh (None: the
    crest check is not made)."""
    verdicts = {}
    for t, s in sw.items():
        d, v = _keyed(s["D"]), _keyed(s["v"])
        fd = [d[x]["peak_mean50us_kN"] for x in DIAMETERS_MM]
        fv = [v[x]["peak_mean50us_kN"] for x in SPEEDS]
        td = [d[x]["time_to_peak_ms"] for x in DIAMETERS_MM]
        tv = [v[x]["time_to_peak_ms"] for x in SPEEDS]
        exp_d, se_d = _slope(DIAMETERS_MM, fd)
        exp_v, se_v = _slope(SPEEDS, fv)
        exp_td, se_td = _slope(DIAMETERS_MM, td)
        fall = _steepest_fall(tv)
        io = [m["impulse_over_momentum"] for m in [*d.values(), *v.values()]]
        out = {
            "F_p_exponent_in_D": exp_d,
            "F_p_exponent_in_D_se": se_d,
            "F_p_exponent_in_v_13_105": exp_v,
            "F_p_exponent_in_v_13_105_se": se_v,
            "T_p_ms_over_v": dict(zip(SPEEDS, tv, strict=True)),
            "T_p_smallest_ratio_higher_over_lower_speed": fall,
            "T_p_50.8_over_31.8": td[-1] / td[0],
            "T_p_exponent_in_D": exp_td,
            "T_p_exponent_in_D_se": se_td,
            "I_over_mv_range": [min(io), max(io)],
            "monotone_F_in_D": bool(np.all(np.diff(fd) > 0)),
            "monotone_F_in_v": bool(np.all(np.diff(fv) > 0)),
        }
        out["meets"] = {
            "F rises with D faster than D^2 (31.8-50.8 mm)": out["monotone_F_in_D"] and exp_d > 2.0,
            "F rises with v (13-105 m/s)": out["monotone_F_in_v"] and exp_v > 0.5,
            "T_p does not fall steeply with v (13-105 m/s)": fall >= T_P_LOWEST_RATIO,
            "T_p rises at most slightly with D": 0.9 <= td[-1] / td[0] <= 2.0,
            "I/mv in the measured band": BAND["low"] <= min(io) and max(io) <= BAND["high"],
        }
        # the diagnosis of the T_p trend (not a check): which crest, which bandwidth
        if all("time_to_peak_by_filter_ms" in v[x] for x in SPEEDS):
            by_f = {
                n: [v[x]["time_to_peak_by_filter_ms"][n] for x in SPEEDS] for n in LOWER_BANDWIDTHS
            }
            out["T_p_by_filter_ms_over_v"] = by_f
            out["T_p_smallest_ratio_by_filter"] = {n: _steepest_fall(tp) for n, tp in by_f.items()}
        if scatter is not None and all("crests" in v[x] for x in SPEEDS):
            cands = [[c[0] for c in v[x]["crests"] if c[1] >= 1.0 - scatter] for x in SPEEDS]
            out["T_p_crest_band"] = scatter
            out["T_p_crest_candidates_ms_over_v"] = dict(zip(SPEEDS, cands, strict=True))
            out["T_p_consistent_crests_ms"] = consistent_times(cands, T_P_LOWEST_RATIO)
            out["T_p_smallest_consistent_band"] = smallest_consistent_band(
                [v[x]["crests"] for x in SPEEDS]
            )
        verdicts[t] = out
    return verdicts


def _trend_value(name: str, verdicts: dict) -> str:
    def one(t: str) -> str:
        v = verdicts[t]
        if name.startswith("F rises with D"):
            x = f"n = {v['F_p_exponent_in_D']:.2f} +- {v['F_p_exponent_in_D_se']:.2f}"
        elif name.startswith("F rises with v"):
            x = f"n = {v['F_p_exponent_in_v_13_105']:.2f} +- {v['F_p_exponent_in_v_13_105_se']:.2f}"
        elif name.startswith("T_p does not fall"):
            x = f"smallest T_p ratio {v['T_p_smallest_ratio_higher_over_lower_speed']:.2f}"
        elif name.startswith("T_p rises"):
            x = (
                f"T_p(50.8)/T_p(31.8) {v['T_p_50.8_over_31.8']:.2f} (T_p ~ D^"
                f"{v['T_p_exponent_in_D']:.2f} +- {v['T_p_exponent_in_D_se']:.2f})"
            )
        else:
            lo, hi = v["I_over_mv_range"]
            x = f"I/mv {lo:.3f}-{hi:.3f}"
        return f"{x} ({'meets' if v['meets'][name] else 'fails'})"

    bounds = "; ".join(f"{b} {one(t)}" for b, t in BOUNDS.items() if t in verdicts)
    return f"default {one(DEFAULT)}; {bounds}"


def trend_checks(verdicts: dict, check: Check) -> None:
    """The default against each trend; evidence only where a bound fails the same trend on
    the same sweep, otherwise a conservation check (reported apart from the headline)."""
    for name, good in verdicts[DEFAULT]["meets"].items():
        ruled_out = [
            b for b, t in BOUNDS.items() if t in verdicts and not verdicts[t]["meets"][name]
        ]
        check(
            f"trend, default: {name}",
            good,
            _trend_value(name, verdicts),
            "SPEC section 6",
            reason=TREND_REASONS[name]
            + (
                f"; discriminates: the {' and the '.join(ruled_out)} fail it"
                if ruled_out
                else "; does not discriminate: both bounds meet it too"
            ),
            kind="evidence" if ruled_out else "conservation",
            scope="default",
        )


def _public(m: dict) -> dict:
    return {k: v for k, v in m.items() if not k.startswith("_")}


def plots(conv, c2c, sw, sens) -> None:
    from hailfem.plots import new_figure, save_figure

    fig, axes = new_figure(len(conv), 3, figsize=(16, 4.2 * len(conv)))
    for row, (case, by_t) in zip(np.atleast_2d(axes), conv.items(), strict=True):
        for t, rows in by_t.items():
            ks = sorted(rows)
            row[0].plot(ks, [rows[k]["peak_filtered_kN"] for k in ks], "o-", label=t)
            row[1].plot(ks, [rows[k]["peak_mean50us_kN"] for k in ks], "o-", label=t)
            row[2].plot(ks, [rows[k]["time_to_peak_ms"] for k in ks], "o-", label=t)
        row[0].set(xlabel="k (element size g1/k)", ylabel="peak, butter4-50kHz (kN)", title=case)
        row[1].set(xlabel="k", ylabel="peak of the 50 us window mean (kN)")
        row[2].set(xlabel="k", ylabel="time of the filtered peak (ms)", yscale="log")
        row[0].legend(fontsize=7)
    save_figure(fig, HERE / "convergence.png")

    fig, ax = new_figure()
    for t, rows in conv[BALL].items():
        ran = [k for k in rows if not isinstance(rows[k]["_rec"], Stopped)]
        if not ran:
            continue
        rec = rows[max(ran)]["_rec"]
        tt = (np.arange(len(rec.filtered)) + 0.5) * rec.interval * 1e3
        ax.plot(tt, rec.filtered * 1e-3, label=f"{t}, k = {max(ran)}")
    ax.set(
        xlabel="time (ms)",
        ylabel="force, butter4-50kHz (kN)",
        xlim=(0, 1.5),
        title="Tippmann ball: the failure treatment decides the load\n(no measured curve "
        "available; SPEC section 6)",
    )
    ax.legend(fontsize=8)
    save_figure(fig, HERE / "treatments.png")

    rec_e, rec_n, ref_e, ref_n = c2c["_curves"]
    fig, (a1, a2) = new_figure(1, 2)
    for lab, rec, ref in (("erode, instantaneous", rec_e, ref_e), ("none", rec_n, ref_n)):
        te = np.arange(len(rec.force) + 1) * rec.interval
        imp = np.concatenate([[0.0], np.cumsum(rec.force) * rec.interval])
        t, f = window_mean(te, imp, 10e-6)
        a1.plot(t * 1e3, f * 1e-3, label=f"hailfem {lab}, 10 us window mean")
        tr, fr = window_mean(ref[:, 0] * 1e-3, ref[:, 2], 10e-6)
        a1.plot(tr * 1e3, fr * 1e-3, "--", label=f"OpenRadioss {lab}")
        a2.plot(te * 1e3, imp, label=f"hailfem {lab}")
        a2.plot(ref[:, 0], ref[:, 2], "--", label=f"OpenRadioss {lab}")
    a1.set(xlabel="time (ms)", ylabel="force (kN)", xlim=(0, 1.2), title="code to code, g1/20")
    a2.set(xlabel="time (ms)", ylabel="impulse (N s)", xlim=(0, 1.2))
    a1.legend(fontsize=7)
    a2.legend(fontsize=7)
    save_figure(fig, HERE / "code_to_code.png")

    fig, axes = new_figure(2, 2, figsize=(12, 8))
    scatter = mesh_scatter_band()
    for t, s in sw.items():
        d, v = s["D"], s["v"]
        axes[0, 0].plot(
            DIAMETERS_MM, [d[x]["peak_mean50us_kN"] for x in DIAMETERS_MM], "o-", label=t
        )
        axes[0, 1].plot(SPEEDS, [v[x]["peak_mean50us_kN"] for x in SPEEDS], "o-", label=t)
        axes[1, 0].plot(
            DIAMETERS_MM, [d[x]["time_to_peak_ms"] for x in DIAMETERS_MM], "o-", label=t
        )
        line = axes[1, 1].plot(SPEEDS, [v[x]["time_to_peak_ms"] for x in SPEEDS], "o-", label=t)
        for x in SPEEDS:
            near = [c[0] for c in v[x].get("crests", []) if c[1] >= 1.0 - scatter]
            axes[1, 1].plot([x] * len(near), near, "_", ms=12, color=line[0].get_color())
    axes[0, 0].set(
        xlabel="diameter (mm), 60.6 m/s", ylabel="50 us-mean peak (kN)", xscale="log", yscale="log"
    )
    axes[0, 1].set(
        xlabel="speed (m/s), 50.8 mm", ylabel="50 us-mean peak (kN)", xscale="log", yscale="log"
    )
    axes[1, 0].set(xlabel="diameter (mm)", ylabel="time of peak (ms)", yscale="log")
    axes[1, 1].set(
        title="dashes: crests within the peak's mesh scatter (2 sd)",
        xlabel="speed (m/s)",
        ylabel="time of peak (ms); dashes: crests near it",
        yscale="log",
    )
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Trends against SPEC section 6: F_p rises strongly, T_p short and rising slightly")
    save_figure(fig, HERE / "trends.png")


def measured_comparison(rec):
    """The default's finest ball against every measured curve in reference/ (a CSV with its
    provenance lines, see reference/README.md): peak, time to peak, impulse."""
    from hailfem.reference_curve import compare_with_measured, read_measured_curve

    curves = sorted((HERE / "reference").glob("*.csv"))
    if not curves:
        return (
            "none bundled (SPEC.md section 6); every comparison is code to code, against the "
            "measured trends or against the mesh itself"
        )
    t = (np.arange(len(rec.filtered)) + 0.5) * rec.interval
    return [compare_with_measured(t, rec.filtered, read_measured_curve(p)) for p in curves]


def treatment_scope(name: str):
    """The scope of a check on treatment ``name``: ``default``, or its options that differ
    from the default (what a run with that treatment reports as its treatment)."""
    from hailfem.report.status import treatment_of

    t = treatment_of(SolverSettings.of(**TREATMENTS[name]))
    return t or "default"


def make_check() -> Check:
    return Check(
        "tippmann2013",
        scope="default",
        kind="target",
        reason="the issue's target: within 5 %, the accuracy a designer asks of a load",
    )


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument(
        "--recheck",
        action="store_true",
        help="re-evaluate the checks from the measurements stored in results.json (no FE)",
    )
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    check = make_check()
    if a.quick:
        return quick(check)
    if a.recheck:
        res = json.loads((HERE / "results.json").read_text())
        res["checks_reevaluated"] = "checks evaluated from the stored measurements by --recheck"
        res = evaluate(res, check)
        return finish(HERE, res, report(res, check), check, timed=False)
    t0 = time.perf_counter()
    with Runs(a.workers) as runs:
        conv = convergence(runs, KS, CASES, TREATMENTS)
        full = runs(
            {
                "ball": spec(CASES[BALL], 20, {}, "full"),
                "stone": spec(CASES[list(CASES)[2]], 20, {}, "full"),
            }
        )
        c2c = code_to_code(runs)
        sw = sweeps(runs, 20, {t: TREATMENTS[t] for t in (DEFAULT, *BOUNDS.values())})
        sens = runs({n: spec(CASES[BALL], 20, s) for n, s in SENSITIVITY.items()})
    walls = clean_walls({"new": {}, "old": TREATMENTS["erode, 3 us (before issue 9)"]})
    plots(conv, c2c, sw, sens)
    measured = {
        "case": "Tippmann et al. 2013 ice ball and two field stones, rigid plane",
        "measured_reference": measured_comparison(conv[BALL][DEFAULT][max(KS)]["_rec"]),
        "convergence": {
            c: {t: {k: _public(m) for k, m in rows.items()} for t, rows in by_t.items()}
            for c, by_t in conv.items()
        },
        "full_model_k20": {n: _public(m) for n, (m, _) in full.items()},
        "code_to_code": {k: v for k, v in c2c.items() if not k.startswith("_")},
        "sweeps": sw,
        "sensitivity_k20": {n: m for n, (m, _) in sens.items()},
        "cost_k20": {
            "default_s": walls["new"],
            "issue8_default_s": walls["old"],
            "default_steps": conv[BALL][DEFAULT][20]["steps"],
            "issue8_default_steps": conv[BALL]["erode, 3 us (before issue 9)"][20]["steps"],
            "how": "one process, warm, best of two",
        },
        "wall_time_s": time.perf_counter() - t0,
        "parts_from_other_runs": [
            "the ball's filtered-peak scatter over meshes that sets the crest band "
            "(validation/mesh_scatter/results.json)"
        ],
    }
    # evaluated from the JSON form, exactly as --recheck evaluates it
    res = evaluate(json.loads(json.dumps(measured, default=float)), check)
    text = report(res, check)
    print(text)
    return finish(HERE, res, text, check)


FIELD_STONE_REASON = (
    "the issue's target at the default mesh (k = 20): a field stone's load within 5 % of the "
    "next refinement"
)


def mirror_check(check: Check, case: str, q: str, mirror: float, whole: float) -> None:
    ch = mirror / whole - 1
    symmetry = CASES[case]["symmetry"]
    auto = spec(CASES[case], 20, {}, symmetry="auto").model_symmetry
    if symmetry != auto:  # the study holds the default's model, or it says nothing of it
        raise ValueError(f"CASES runs {case} as the {symmetry} model, auto as the {auto} one")
    name = f"default, {case}: {symmetry} model vs the full model, k = 20, {q}"
    check(
        name,
        abs(ch) <= 0.05,
        f"{mirror:.3f} vs {whole:.3f} kN ({ch:+.1%})",
        "within 5 %",
        reason="the mirror model is exact by symmetry on the same mesh; gmsh meshes the two "
        "differently, and the mirror planes allow only symmetric fracture, so they may differ, "
        "which the default must keep within its 5 %",
    )


def cost_check(check: Check, cost: dict) -> None:
    ratio = cost["default_s"] / cost["issue8_default_s"]
    check(
        "cost of the default against the issue-8 default, ball, k = 20",
        ratio <= 2.0,
        f"{cost['default_s']:.2f} s vs {cost['issue8_default_s']:.2f} s ({ratio:.1f}x; "
        f"{cost['default_steps']} vs {cost['issue8_default_steps']} steps; {cost['how']})",
        "<= 2x",
        reason="the issue's cost target: the converging model may cost at most twice the "
        "model it replaced",
        scope="speed",
    )


def evaluate_code_to_code(c2c: dict, check: Check) -> None:
    """The code-to-code checks from the stored comparison."""
    scope_erode = treatment_scope("erode, instantaneous")
    e = c2c["erode"]
    check(
        "code to code, instantaneous erosion: cumulative impulse at every time 0.02-1 ms",
        e["impulse_history_worst_local_deviation"] <= 0.10,
        f"{e['impulse_history_worst_local_deviation']:.1%} at {e['at_ms']:.3f} ms; within 10 % "
        f"from {e['impulse_history_within_10pct_from_ms']:.3f} ms on",
        "within 10 % of OpenRadioss",
        reason="the same model on the same element size in two explicit codes: they differ by "
        "element formulation and erosion bookkeeping only, which the issue allows 10 %",
        scope=scope_erode,
    )
    check(
        "code to code, instantaneous erosion: cumulative impulse difference over m v",
        e["impulse_gap_over_mv_max"] <= 0.05,
        f"{e['impulse_gap_over_mv_max']:.2%} of m v at {e['impulse_gap_at_ms']:.3f} ms",
        "within 5 % of m v",
        reason="the absolute form of the impulse comparison: early on the impulse is small, "
        "so its local difference is large while the momentum delivered differs little",
        scope=scope_erode,
    )
    for w in (50, 10):
        ref = e[f"openradioss_mean{w}us_kN_at_ms"][0]
        mine = e["ours"][f"peak_mean{w}us_kN"]
        rel = mine / ref - 1
        check(
            f"code to code, instantaneous erosion: {w} us window-mean peak",
            abs(rel) <= 0.10,
            f"{mine:.2f} vs {ref:.2f} kN ({rel:+.1%})",
            "within 10 %",
            reason="same model, same element size, two codes: 10 % for formulation differences",
            scope=scope_erode,
        )
    n = c2c["none"]
    ref, rt = n["openradioss_mean10us_kN_at_ms"]
    rel = n["ours"]["peak_mean10us_kN"] / ref - 1
    rel_t = n["ours"]["time_mean10us_ms"] / rt - 1
    none = treatment_scope("none")
    check(
        "code to code, no failure: 10 us window-mean peak",
        abs(rel) <= 0.10,
        f"{n['ours']['peak_mean10us_kN']:.2f} vs {ref:.2f} kN ({rel:+.1%})",
        "within 10 %",
        reason="same elastic-plastic model, same element size, two codes: 10 % for "
        "formulation differences",
        scope=none,
    )
    check(
        "code to code, no failure: its time",
        abs(rel_t) <= 0.10,
        f"{n['ours']['time_mean10us_ms']:.3f} vs {rt:.3f} ms ({rel_t:+.1%})",
        "within 10 %",
        reason="the time of the same peak in the same comparison gets the peak's 10 %; it was "
        "widened to 15 % once the value came out at +10.5 % without a derivation, and is back "
        "at 10 %",
        scope=none,
    )


def evaluate(res: dict, check: Check) -> dict:
    """Every check of the study from its stored measurements (``res``, the JSON form of
    results.json); returns ``res`` with ``trends`` and ``stopped_runs``."""
    conv = {
        c: {t: _keyed(rows) for t, rows in by_t.items()} for c, by_t in res["convergence"].items()
    }
    c2c, full = res["code_to_code"], res["full_model_k20"]
    evaluate_code_to_code(c2c, check)
    scatter = mesh_scatter_band()
    verdicts = trend_verdicts(res["sweeps"], scatter)
    trend_checks(verdicts, check)
    d = conv[BALL][DEFAULT]
    for q in ("peak_filtered_kN", "peak_mean50us_kN"):
        ch = change(d, 30, 40, q)
        check(f"default converges, ball: {q} k 30 -> 40", abs(ch) <= 0.05, f"{ch:+.1%}", "<= 5 %")
    for case in list(CASES)[1:]:
        d = conv[case][DEFAULT]
        for q in ("peak_filtered_kN", "peak_mean50us_kN"):
            ch = change(d, 30, 40, q)  # the finest pair, beside the issue's target below
            check(
                f"default converges, {case}: {q} k 30 -> 40 (finest pair)",
                abs(ch) <= 0.05,
                f"{ch:+.1%}",
                "<= 5 %",
            )
            ch = change(d, 20, 30, q)
            check(
                f"default converges, {case}: {q} k 20 -> 30",
                abs(ch) <= 0.05,
                f"{ch:+.1%}",
                "<= 5 %",
                reason=FIELD_STONE_REASON,
            )
    for name, case in (("ball", BALL), ("stone", list(CASES)[2])):
        for q in ("peak_filtered_kN", "peak_mean50us_kN"):
            mirror_check(check, case, q, conv[case][DEFAULT][20][q], full[name][q])
    stopped = []
    for case, by_t in conv.items():
        for t, rows in by_t.items():
            for k, m in rows.items():
                if m["end_reason"].startswith("stopped") and t != DEFAULT:
                    # an older treatment the solver stops on this mesh: a finding, not a claim
                    stopped.append({"case": case, "treatment": t, "k": k, "why": m["end_reason"]})
                    continue
                io = m["impulse_over_momentum"]
                band = (BAND["low"], BAND["high"]) if t in SHATTERING else (1.0, 2.0)
                what = "shattering band" if t in SHATTERING else "elastic-rebound band"
                # the band tells models apart only where a bound leaves it on the same run; a
                # bound the solver stopped (NaN) did not run, so it leaves nothing
                bounds_out = [
                    b
                    for b, bt in BOUNDS.items()
                    if bt in by_t
                    and k in by_t[bt]
                    and math.isfinite(by_t[bt][k]["impulse_over_momentum"])
                    and not BAND["low"] <= by_t[bt][k]["impulse_over_momentum"] <= BAND["high"]
                ]
                check(
                    f"{case}, {t}, k = {k:g}: I/mv in the {what}",
                    band[0] <= io <= band[1],
                    round(io, 4),
                    f"[{band[0]}, {band[1]}]",
                    reason="momentum: shattered ice delivers m v and little more (measured "
                    "0.8-1.12); an intact ball rebounds, up to 2 m v",
                    kind="evidence" if t == DEFAULT and bounds_out else "conservation",
                    scope=treatment_scope(t),
                )
                check(
                    f"{case}, {t}, k = {k:g}: energy balance",
                    m["max_energy_balance_error"] < 0.05,
                    round(m["max_energy_balance_error"], 5),
                    "< 5 %",
                    reason="the solver's own energy limit (--energy-limit): beyond it a run "
                    "stops as unstable",
                    kind="conservation",
                    scope=treatment_scope(t),
                )
    cost_check(check, res["cost_k20"])
    res = {k: v for k, v in res.items() if k not in ("checks", "check_counts")}
    res["trends"] = verdicts
    res["stopped_runs"] = stopped
    return res


def tp_diagnosis(trends: dict) -> str:
    """Why the T_p trend is missed, from the stored sweeps: which crest the argmax picks,
    and what a force record of lower bandwidth would report (a diagnosis, not a check)."""
    if not all("T_p_crest_candidates_ms_over_v" in v for v in trends.values()):
        return ""
    band = next(iter(trends.values()))["T_p_crest_band"]
    meshes = len(_mesh_scatter()["realisations_d"])
    speeds = " / ".join(f"{x:g}" for x in SPEEDS)

    def times(ts) -> str:
        return " / ".join(f"{x:.4f}" for x in ts)

    lines = []
    for t, v in trends.items():
        chosen = v["T_p_consistent_crests_ms"]
        smallest = v["T_p_smallest_consistent_band"]
        ratios = ", ".join(
            f"{n.split('-')[1]} {r:.2f}" for n, r in v["T_p_smallest_ratio_by_filter"].items()
        )
        lines.append(
            f"- **{t}**: T_p {times(v['T_p_ms_over_v'].values())} ms at {speeds} m/s, steepest "
            f"fall {v['T_p_smallest_ratio_higher_over_lower_speed']:.2f}. One crest per speed "
            f"within {band:.1%} of its peak that meets the trend: "
            + (f"{times(chosen)} ms." if chosen else "none.")
            + " The smallest band that has one: "
            + (
                f"{smallest:.2%}."
                if smallest is not None
                else f"none within {1 - CREST_FLOOR:.0%}."
            )
            + f" Steepest fall through a record of lower bandwidth: {ratios}"
            f" (the trend asks >= {T_P_LOWEST_RATIO})."
        )
    rows = [
        [
            t,
            x,
            v["T_p_ms_over_v"][x],
            ", ".join(f"{c:.4f}" for c in v["T_p_crest_candidates_ms_over_v"][x]),
            *(f"{v['T_p_by_filter_ms_over_v'][n][i]:.4f}" for n in LOWER_BANDWIDTHS),
        ]
        for t, v in trends.items()
        for i, x in enumerate(SPEEDS)
    ]
    return (
        "\n## The time of the peak, diagnosed (v sweep, k = 20, half model)\n\n"
        "A crest is a local maximum of the filtered force (butter4-50kHz). Those within "
        f"{band:.1%} of the peak (two standard deviations of the ball's filtered peak over "
        f"{meshes} meshes at 60.6 m/s, validation/mesh_scatter; used at every speed) could be the "
        "peak on another mesh of the same ball; two crests swap places on another mesh within "
        f"about {band * 2**0.5:.2%} (the scatter of their difference). "
        "The lower bandwidths are the same zero-phase Butterworth at a lower cut-off: what a "
        "force record that resolves less would call T_p. The bandwidth of the 149 tests' record "
        "is not known here (SPEC section 6 has their abstract only).\n\n"
        + "\n".join(lines)
        + "\n\n"
        + markdown_table(
            [
                "treatment",
                "v m/s",
                "T_p ms (argmax)",
                f"crests within {band:.1%} of the peak, ms",
                *(f"T_p ms, {n}" for n in LOWER_BANDWIDTHS),
            ],
            rows,
        )
        + _tensile_rate_diagnosis()
    )


def _tensile_rate_diagnosis() -> str:
    """What ``tensile_rate.py`` found, read from its ``tensile_rate.json`` (if it ran)."""
    path = HERE / "tensile_rate.json"
    if not path.exists():
        return ""
    tr = json.loads(path.read_text())
    rows = [
        [f"(v/60.6)^{m}", " / ".join(f"{t:.4f}" for t in r["T_p_ms"]), r["T_p_steepest_fall"]]
        for m, r in tr["by_exponent"].items()
    ] + [
        [n, " / ".join(f"{t:.4f}" for t in r["T_p_ms"]), r["T_p_steepest_fall"]]
        for n, r in tr["by_input"].items()
    ]
    t13 = [r["T_p_ms"][0] for part in ("by_exponent", "by_input") for r in tr[part].values()]
    met = tr["exponents_meeting_the_trend"] + tr["inputs_meeting_the_trend"]
    return (
        f"\n\nThe same sweep with the tensile strength set by the speed ({tr['law']}) and under "
        "each sensitivity input (`tensile_rate.py`, diagnosis): "
        + (f"met by {', '.join(map(str, met))}" if met else "no variant meets the trend")
        + f"; T_p at 13 m/s {min(t13):.4f}-{max(t13):.4f} ms over all of them.\n\n"
        + markdown_table(["tensile strength or input", "T_p ms", "smallest T_p ratio"], rows)
    )


def report(res: dict, check: Check) -> str:
    out = ["# Ice physics by evidence: results\n", check.table()]
    if res.get("stopped_runs"):
        out.append("\n## Runs the solver stopped (older treatments; NaN in the tables)\n\n")
        out.append(
            markdown_table(
                ["case", "treatment", "k", "why"],
                [[r["case"], r["treatment"], r["k"], r["why"]] for r in res["stopped_runs"]],
            )
        )
    for case, by_t in res["convergence"].items():
        rows = []
        for t, by_k in by_t.items():
            for k, m in by_k.items():
                rows.append(
                    [
                        t,
                        k,
                        m["n_elements"],
                        m["peak_filtered_kN"],
                        m["peak_mean50us_kN"],
                        m["time_to_peak_ms"],
                        m["impulse_over_momentum"],
                        m["steps"],
                        m["wall_s"],
                    ]
                )
        out.append(f"\n## {case}\n\n")
        out.append(
            markdown_table(
                [
                    "treatment",
                    "k",
                    "tets",
                    "filtered peak kN",
                    "50 us-mean peak kN",
                    "T_p ms",
                    "I/mv",
                    "steps",
                    "wall s",
                ],
                rows,
            )
        )
    out.append("\n## Trends (k = 20, half model; SPEC section 6)\n\n")
    out.append(
        markdown_table(
            [
                "treatment",
                "F ~ D^n: n",
                "F ~ v^n (13-105): n",
                "T_p (ms) at 13 / 30 / 60.6 / 105 m/s",
                "smallest T_p ratio, higher over lower speed",
                "T_p ~ D^n: n",
                "I/mv range",
                "meets all",
            ],
            [
                [
                    t,
                    f"{v['F_p_exponent_in_D']:.2f} +- {v['F_p_exponent_in_D_se']:.2f}",
                    f"{v['F_p_exponent_in_v_13_105']:.2f} +- "
                    f"{v['F_p_exponent_in_v_13_105_se']:.2f}",
                    " / ".join(f"{x:.4f}" for x in v["T_p_ms_over_v"].values()),
                    v["T_p_smallest_ratio_higher_over_lower_speed"],
                    f"{v['T_p_exponent_in_D']:.2f} +- {v['T_p_exponent_in_D_se']:.2f}",
                    v["I_over_mv_range"],
                    all(v["meets"].values()),
                ]
                for t, v in res["trends"].items()
            ],
        )
    )
    out.append(tp_diagnosis(res["trends"]))
    out.append("\n## Sensitivity of the default (ball, k = 20, half model)\n\n")
    out.append(
        markdown_table(
            ["variant", "filtered peak kN", "50 us-mean peak kN", "T_p ms", "I/mv", "wall s"],
            [
                [
                    n,
                    m["peak_filtered_kN"],
                    m["peak_mean50us_kN"],
                    m["time_to_peak_ms"],
                    m["impulse_over_momentum"],
                    m["wall_s"],
                ]
                for n, m in res["sensitivity_k20"].items()
            ],
        )
    )
    c = res["code_to_code"]
    out.append(f"\n## Code to code ({c['mesh']})\n\n{c['erode']['why_they_differ']}\n")
    return "".join(out)


def quick(check: Check) -> dict:
    """The reduced form the test suite runs: the full run's own checks (same names, same
    metrics, same meshes) for the targets that are cheap enough: the field sphere's
    convergence k 20 -> 30, code to code at k = 20, the S0 stone's mirror against its full
    model, and the cost of the default.  Known misses fail here as in the full run; the test
    suite holds them as strict expected failures with the full run's value."""
    with Runs(1) as runs:
        sphere = CASES["field sphere 12 mm, 100 m/s"]
        stone = list(CASES)[2]
        conv = convergence(runs, (20, 30), {"field sphere 12 mm, 100 m/s": sphere}, {DEFAULT: {}})
        mirror = runs(
            {
                "mirror": spec(CASES[stone], 20, {}),
                "stone": spec(CASES[stone], 20, {}, "full"),
            }
        )
        c2c = code_to_code(runs)
    # the two timed runs give the step counts too (the ball is not run through the store first)
    steps: dict = {}
    walls = clean_walls(
        {"new": {}, "old": TREATMENTS["erode, 3 us (before issue 9)"]}, repeats=1, steps=steps
    )
    res = json.loads(
        json.dumps(
            {
                "convergence": {
                    c: {t: {k: _public(m) for k, m in rows.items()} for t, rows in by_t.items()}
                    for c, by_t in conv.items()
                },
                "mirror_k20": {n: _public(m) for n, (m, _) in mirror.items()},
                "code_to_code": {k: v for k, v in c2c.items() if not k.startswith("_")},
                "cost_k20": {
                    "default_s": walls["new"],
                    "issue8_default_s": walls["old"],
                    "default_steps": steps["new"],
                    "issue8_default_steps": steps["old"],
                    "how": "one process, warm, one run each",
                },
            },
            default=float,
        )
    )
    evaluate_code_to_code(res["code_to_code"], check)
    d = _keyed(res["convergence"]["field sphere 12 mm, 100 m/s"][DEFAULT])
    for q in ("peak_filtered_kN", "peak_mean50us_kN"):
        ch = change(d, 20, 30, q)
        check(
            f"default converges, field sphere 12 mm, 100 m/s: {q} k 20 -> 30",
            abs(ch) <= 0.05,
            f"{ch:+.1%}",
            "<= 5 %",
            reason=FIELD_STONE_REASON,
        )
    m, whole = res["mirror_k20"]["mirror"], res["mirror_k20"]["stone"]
    for q in ("peak_filtered_kN", "peak_mean50us_kN"):
        mirror_check(check, stone, q, m[q], whole[q])
    cost_check(check, res["cost_k20"])
    return {**res, "checks": check.items}


if __name__ == "__main__":
    script_main(main)
