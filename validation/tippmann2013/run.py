"""Ice physics by evidence: the Tippmann ball (50.8 mm, 60.6 m/s) and two field stones
under every failure treatment, against mesh convergence, code to code and the measured trends.

No measured force curve is available (SPEC.md section 6; reference/README.md), so what is
checked is what holds without one:

* mesh convergence, k = 10, 20, 30, 40 (element size g1/k), of the filtered peak, the 50 us
  window-mean peak, the time of the peak, I/mv and the wall time, for every treatment on
  the Tippmann ball (quarter model) and two field stones; the default must change <= 5 %
  from k = 30 to 40 on the ball and from k = 20 to 30 on the stones, and its mirror models
  must agree with the full model within 5 % at k = 20;
* the trends of the 149 ice-ball tests (SPEC section 6): peak force rising strongly with
  diameter (31.8-50.8 mm at 60.6 m/s) and speed (30-105 m/s at 50.8 mm), the time of the
  peak short and rising only slightly, impulse / momentum in 0.8-1.12 for shattering ice;
* code to code with OpenRadioss on the same model (openradioss/): instantaneous erosion in
  hailfem's default formulation against their erosion run (the impulse history at every time
  from 0.02 ms; window means from the cumulative impulse: 6.80 kN 50 us, 8.40 kN 10 us),
  and no failure against their run without it;
* the sensitivity of the default to its inputs (tensile strength, crack speed, friction
  angle, dispersal, distortion limit) and to the contact (penalty against kinematic).

Every stone runs through hailfem's result store, so a rerun reuses what is done.

    python validation/tippmann2013/run.py [--quick] [--workers N]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hailfem.data import load_json
from hailfem.fem import SolverSettings
from hailfem.fem.signals import window_mean
from hailfem.validation import ISSUE8_EROSION, Check, markdown_table, write_results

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
    "Tippmann ball 50.8 mm, 60.6 m/s": {"g1": 0.0508, "speed": 60.6, "symmetry": "quarter"},
    "field sphere 12 mm, 100 m/s": {"g1": 0.012, "speed": 100.0, "symmetry": "quarter"},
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
    return out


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


def clean_walls(treatments: dict, k: float = 20) -> dict:
    """Wall time (s) of the ball at ``k`` per treatment, in this process, compiled first,
    best of two: the study's own wall times ran side by side with other stones."""
    from hailfem.stone import simulate_stone

    out = {}
    for name, t in treatments.items():
        simulate_stone(spec(CASES[BALL], 6, t))  # compile this treatment's kernel
        best = float("inf")
        for _ in range(2):
            t0 = time.perf_counter()
            simulate_stone(spec(CASES[BALL], k, t))
            best = min(best, time.perf_counter() - t0)
        out[name] = best
    return out


def change(rows: dict, k1, k2, q: str) -> float:
    return rows[k2][q] / rows[k1][q] - 1


def code_to_code(runs: Runs, check: Check, k: float = 20) -> dict:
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
    # the issue's check: the impulse delivered so far, at every time from 0.02 ms
    within = np.nonzero(local > 0.10)[0]
    settled = float(grid[within[-1] + 1]) if within.size and within[-1] + 1 < grid.size else None
    check(
        "code to code, instantaneous erosion: cumulative impulse at every time 0.02-1 ms",
        local.max() <= 0.10,
        f"{local.max():.1%} at {grid[worst]:.3f} ms; within 10 % from "
        f"{settled if settled is not None else grid[0]:.3f} ms on",
        "within 10 % of OpenRadioss",
    )
    gap = np.abs(mine - theirs) / momentum
    g = int(np.argmax(gap))
    check(
        "code to code, instantaneous erosion: cumulative impulse difference over m v",
        gap.max() <= 0.05,
        f"{gap.max():.2%} of m v at {grid[g]:.3f} ms",
        "within 5 % of m v",
    )
    for w in (50, 10):
        ref, rt = refs[f"erode_mean{w}us"]
        rel = m_e[f"peak_mean{w}us_kN"] / ref - 1
        check(
            f"code to code, instantaneous erosion: {w} us window-mean peak",
            abs(rel) <= 0.10,
            f"{m_e[f'peak_mean{w}us_kN']:.2f} vs {ref:.2f} kN ({rel:+.1%})",
            "within 10 %",
        )
    ref, rt = refs["none_mean10us"]
    rel, rel_t = m_n["peak_mean10us_kN"] / ref - 1, m_n["time_mean10us_ms"] / rt - 1
    check(
        "code to code, no failure: 10 us window-mean peak",
        abs(rel) <= 0.10,
        f"{m_n['peak_mean10us_kN']:.2f} vs {ref:.2f} kN ({rel:+.1%})",
        "within 10 %",
    )
    check(
        "code to code, no failure: its time",
        abs(rel_t) <= 0.15,
        f"{m_n['time_mean10us_ms']:.3f} vs {rt:.3f} ms ({rel_t:+.1%})",
        "within 15 %",
    )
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


def trend_checks(sw: dict, check: Check) -> dict:
    """The measured trends, on each treatment (only the default must meet them)."""
    verdicts = {}
    for t, s in sw.items():
        d, v = s["D"], s["v"]
        fd = [d[x]["peak_mean50us_kN"] for x in DIAMETERS_MM]
        tv = {x: v[x]["time_to_peak_ms"] for x in SPEEDS}
        td = [d[x]["time_to_peak_ms"] for x in DIAMETERS_MM]
        fv = [v[x]["peak_mean50us_kN"] for x in SPEEDS]
        # SPEC 6: F_p rises significantly with D and v: monotone, and faster than the area
        # (a dust jet gives D^2, the literature about D^3)
        exp_d = float(np.polyfit(np.log(DIAMETERS_MM), np.log(fd), 1)[0])
        exp_v = float(np.polyfit(np.log(SPEEDS[1:]), np.log(fv[1:]), 1)[0])
        # T_p short and rising only slightly: from 30 to 105 m/s no steep fall (a dust jet's
        # R/v falls to 0.29), and over the diameters at most doubling
        tp_v = tv[105.0] / tv[30.0]
        tp_d = td[-1] / td[0]
        io = [m["impulse_over_momentum"] for m in [*d.values(), *v.values()]]
        verdicts[t] = {
            "F_p_exponent_in_D": exp_d,
            "F_p_exponent_in_v_30_105": exp_v,
            "T_p_105_over_30": tp_v,
            "T_p_50.8_over_31.8": tp_d,
            "I_over_mv_range": [min(io), max(io)],
            "monotone_F_in_D": bool(np.all(np.diff(fd) > 0)),
            "monotone_F_in_v": bool(np.all(np.diff(fv) > 0)),
        }
        ok = {
            "F rises with D faster than D^2": verdicts[t]["monotone_F_in_D"] and exp_d > 2.0,
            "F rises with v": verdicts[t]["monotone_F_in_v"] and exp_v > 0.5,
            "T_p does not fall steeply with v (30 -> 105 m/s)": tp_v >= 0.8,
            "T_p rises at most slightly with D": 0.9 <= tp_d <= 2.0,
            "I/mv in the measured band": BAND["low"] <= min(io) and max(io) <= BAND["high"],
        }
        verdicts[t]["meets"] = ok
        if t == DEFAULT:
            for name, good in ok.items():
                check(f"trend, default: {name}", good, verdicts[t], "SPEC section 6")
    return verdicts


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
    for t, s in sw.items():
        d, v = s["D"], s["v"]
        axes[0, 0].plot(
            DIAMETERS_MM, [d[x]["peak_mean50us_kN"] for x in DIAMETERS_MM], "o-", label=t
        )
        axes[0, 1].plot(SPEEDS, [v[x]["peak_mean50us_kN"] for x in SPEEDS], "o-", label=t)
        axes[1, 0].plot(
            DIAMETERS_MM, [d[x]["time_to_peak_ms"] for x in DIAMETERS_MM], "o-", label=t
        )
        axes[1, 1].plot(SPEEDS, [v[x]["time_to_peak_ms"] for x in SPEEDS], "o-", label=t)
    axes[0, 0].set(
        xlabel="diameter (mm), 60.6 m/s", ylabel="50 us-mean peak (kN)", xscale="log", yscale="log"
    )
    axes[0, 1].set(
        xlabel="speed (m/s), 50.8 mm", ylabel="50 us-mean peak (kN)", xscale="log", yscale="log"
    )
    axes[1, 0].set(xlabel="diameter (mm)", ylabel="time of peak (ms)", yscale="log")
    axes[1, 1].set(xlabel="speed (m/s)", ylabel="time of peak (ms)", yscale="log")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Trends against SPEC section 6: F_p rises strongly, T_p short and rising slightly")
    save_figure(fig, HERE / "trends.png")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    check = Check()
    if a.quick:
        return quick(check)
    with Runs(a.workers) as runs:
        conv = convergence(runs, KS, CASES, TREATMENTS)
        full = runs(
            {
                "ball": spec(CASES[BALL], 20, {}, "full"),
                "stone": spec(CASES[list(CASES)[2]], 20, {}, "full"),
            }
        )
        c2c = code_to_code(runs, check)
        sw = sweeps(runs, 20, {t: TREATMENTS[t] for t in (DEFAULT, "erode, instantaneous", "none")})
        sens = runs({n: spec(CASES[BALL], 20, s) for n, s in SENSITIVITY.items()})
    verdicts = trend_checks(sw, check)
    # convergence and mirror targets of the default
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
            )
    for name, case in (("ball", BALL), ("stone", list(CASES)[2])):
        mirror = conv[case][DEFAULT][20]
        whole = full[name][0]
        for q in ("peak_filtered_kN", "peak_mean50us_kN"):
            ch = mirror[q] / whole[q] - 1
            check(
                f"default, {case}: {CASES[case]['symmetry']} model vs the full model, k = 20, {q}",
                abs(ch) <= 0.05,
                f"{mirror[q]:.3f} vs {whole[q]:.3f} kN ({ch:+.1%})",
                "within 5 %",
            )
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
                check(
                    f"{case}, {t}, k = {k}: I/mv in the {what}",
                    band[0] <= io <= band[1],
                    round(io, 4),
                    f"[{band[0]}, {band[1]}]",
                )
                check(
                    f"{case}, {t}, k = {k}: energy balance",
                    m["max_energy_balance_error"] < 0.05,
                    round(m["max_energy_balance_error"], 5),
                    "< 5 %",
                )
    base = conv[BALL][DEFAULT][20]
    old = conv[BALL]["erode, 3 us (before issue 9)"][20]
    walls = clean_walls({"new": {}, "old": TREATMENTS["erode, 3 us (before issue 9)"]})
    cost = walls["new"] / walls["old"]
    check(
        "cost of the default against the issue-8 default, ball, k = 20",
        cost <= 2.0,
        f"{walls['new']:.2f} s vs {walls['old']:.2f} s ({cost:.1f}x; {base['steps']} vs "
        f"{old['steps']} steps; one process, warm, best of two)",
        "<= 2x",
    )
    results = {
        "case": "Tippmann et al. 2013 ice ball and two field stones, rigid plane",
        "measured_reference": "none bundled (SPEC.md section 6); every comparison is code to "
        "code, against the measured trends or against the mesh itself",
        "checks": check.items,
        "stopped_runs": stopped,
        "convergence": {
            c: {t: {k: _public(m) for k, m in rows.items()} for t, rows in by_t.items()}
            for c, by_t in conv.items()
        },
        "full_model_k20": {n: _public(m) for n, (m, _) in full.items()},
        "code_to_code": {k: v for k, v in c2c.items() if not k.startswith("_")},
        "sweeps": sw,
        "trends": verdicts,
        "sensitivity_k20": {n: m for n, (m, _) in sens.items()},
        "wall_time_s": time.perf_counter() - t0,
    }
    plots(conv, c2c, sw, sens)
    write_results(HERE, results, report(results, check))
    print(report(results, check))
    return results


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
    out.append("\n## Trends (k = 20, quarter model; SPEC section 6)\n\n")
    out.append(
        markdown_table(
            [
                "treatment",
                "F ~ D^n: n",
                "F ~ v^n (30-105): n",
                "T_p(105)/T_p(30)",
                "T_p(50.8)/T_p(31.8)",
                "I/mv range",
                "meets all",
            ],
            [
                [
                    t,
                    v["F_p_exponent_in_D"],
                    v["F_p_exponent_in_v_30_105"],
                    v["T_p_105_over_30"],
                    v["T_p_50.8_over_31.8"],
                    v["I_over_mv_range"],
                    all(v["meets"].values()),
                ]
                for t, v in res["trends"].items()
            ],
        )
    )
    out.append("\n## Sensitivity of the default (ball, k = 20, quarter)\n\n")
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
    """The reduced forms the test suite runs: they fail if the default stops converging or
    stops agreeing with OpenRadioss."""
    with Runs(1) as runs:
        # convergence on a field stone: the default's 50 us-mean peak settles from k = 10 on
        sphere = CASES["field sphere 12 mm, 100 m/s"]
        conv = convergence(runs, (10, 15, 20), {"sphere": sphere}, {DEFAULT: {}})
        rows = conv["sphere"][DEFAULT]
        ch = change(rows, 15, 20, "peak_mean50us_kN")
        check(
            "quick: default converges on the field sphere, k 15 -> 20 (50 us mean)",
            abs(ch) <= 0.05,
            f"{ch:+.1%}",
            "<= 5 %",
        )
        for k, m in rows.items():
            io = m["impulse_over_momentum"]
            check(
                f"quick: field sphere k = {k}: I/mv in the shattering band",
                BAND["low"] <= io <= BAND["high"],
                round(io, 4),
                "[0.8, 1.12]",
            )
        # code to code at k = 10 against OpenRadioss's g1/20 run without failure
        ref_n = np.loadtxt(HERE / "openradioss" / "noerode_h2.54mm.csv", delimiter=",", skiprows=1)
        t, f = window_mean(ref_n[:, 0] * 1e-3, ref_n[:, 2], 10e-6)
        m = runs({"none": spec(CASES[BALL], 10, TREATMENTS["none"])})["none"][0]
        rel = m["peak_mean10us_kN"] / f.max() * 1e3 - 1
        check(
            "quick: no failure, ball k = 10 against OpenRadioss (10 us window mean)",
            abs(rel) <= 0.10,
            f"{m['peak_mean10us_kN']:.2f} vs {f.max() * 1e-3:.2f} kN ({rel:+.1%})",
            "within 10 %",
        )
    check.assert_all()
    return {"checks": check.items, "quick_convergence": {k: _public(v) for k, v in rows.items()}}


if __name__ == "__main__":
    main()
