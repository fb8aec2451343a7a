"""The README's defaults table and speed section, rendered from the validation results.

Every measured number in those two parts of ``README.md`` is read here from a
``validation/NAME/results.json`` (or from the declared option defaults and the data files)
and written between ``<!-- rendered: NAME -->`` and ``<!-- /rendered -->``;
``hailfem validate regenerate`` renders them, and ``tests/test_validation_status.py``
fails when the committed README is not its own rendering.
"""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Callable, Sequence
from functools import cache
from pathlib import Path

__all__ = ["render_readme", "BLOCKS"]


@cache
def _results(case: str) -> dict:
    from hailfem.validation import validation_root

    return json.loads((validation_root() / case / "results.json").read_text(encoding="utf-8"))


def _check(case: str, name: str) -> dict:
    for c in _results(case)["checks"]:
        if c["check"] == name:
            return c
    raise KeyError(f"{case}: no check {name!r}")


def _v(case: str, name: str) -> str:
    """A check's value, and 'met'/'**not met**' against its tolerance."""
    c = _check(case, name)
    return f"{c['value']} ({'met' if c['passed'] else '**not met**'}: {c['tolerance']})"


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def _variants(case: str) -> dict:
    return {r["label"]: r for r in _results("cost_accuracy")[case]["variants"]}


def _failure_row() -> str:
    from hailfem.fem.settings import SolverSettings

    f = SolverSettings().failure
    t = _results("tippmann2013")["trends"]["crush (default)"]
    lo, hi = t["I_over_mv_range"]
    s0 = _results("field_S0_speed")
    ball, sphere = "Tippmann ball 50.8 mm, 60.6 m/s", "field sphere 12 mm, 100 m/s"
    return (
        f"| failure | `crush`: tensile strength {f.tensile_strength_Pa * 1e-6:g} MPa, crack speed "
        f"{f.crack_speed_m_per_s:g} m/s, crushed friction angle {f.friction_angle_deg:g} deg, "
        f"dispersal at {f.dispersed_dilation:g} x the failed volume "
        "(`hailfem/data/ice_fracture.json`, literature ranges there) | damage over a crack's "
        "travel time, a physical length scale. Tippmann ball, k = 30 -> 40: filtered peak "
        + _v("tippmann2013", "default converges, ball: peak_filtered_kN k 30 -> 40")
        + ", 50 us mean "
        + _v("tippmann2013", "default converges, ball: peak_mean50us_kN k 30 -> 40")
        + ". Field sphere 12 mm, 100 m/s, k = 20 -> 30: filtered peak "
        + _v("tippmann2013", f"default converges, {sphere}: peak_filtered_kN k 20 -> 30")
        + f". I/mv {lo:.3f}-{hi:.3f} on the sweeps (measured 0.8-1.12); F ~ D^"
        f"{t['F_p_exponent_in_D']:.2f} +- {t['F_p_exponent_in_D_se']:.2f}, v^"
        f"{t['F_p_exponent_in_v_13_105']:.2f} +- {t['F_p_exponent_in_v_13_105_se']:.2f}; T_p "
        "over 13-105 m/s: "
        + _v("tippmann2013", "trend, default: T_p does not fall steeply with v (13-105 m/s)")
        + ". Cost: "
        + _v("tippmann2013", "cost of the default against the issue-8 default, ball, k = 20")
        + " (both on the half model; the quarter model, on which adc9e0f ran its default, takes "
        f"1/{_half_over_quarter_wall(ball):.1f} of its wall time: "
        "[mirror_models](validation/mirror_models/report.md))"
        + f"; S0 end to end {s0['cold_s']:.1f} s against "
        f"{min(s0['issue8_default_cold_runs_s']):.1f} s for the issue-8 default in the same run "
        "([field_S0_speed](validation/field_S0_speed/)). The half model against the full "
        "model at k = 20 (one gmsh mesh each): "
        + _v(
            "tippmann2013",
            f"default, {ball}: half model vs the full model, k = 20, peak_filtered_kN",
        )
        + ". No measured force curve is bundled: report the bounds (`--failure erode "
        "--failure-delay 0`, `--failure none`) where it matters "
        "([tippmann2013](validation/tippmann2013/report.md)). |"
    )


def _contact_row() -> str:
    t = _results("tippmann2013")
    pen = t["sensitivity_k20"]["penalty contact"]
    base = t["convergence"]["Tippmann ball 50.8 mm, 60.6 m/s"]["crush (default)"]["20"]
    return (
        "| contact | `kinematic` | exact impulse (m v for debris), no stiffness to choose, no "
        "time-step cost; the penalty option (stiffness from the step, damped only while "
        "approaching) on the Tippmann ball at k = 20: filtered peak "
        f"{_pct(pen['peak_filtered_kN'] / base['peak_filtered_kN'] - 1)}, 50 us mean "
        f"{_pct(pen['peak_mean50us_kN'] / base['peak_mean50us_kN'] - 1)}, wall "
        f"{pen['wall_s'] / base['wall_s']:.1f} x "
        "([tippmann2013](validation/tippmann2013/report.md)); elastic bar: "
        "[elastic_bar](validation/elastic_bar/report.md) |"
    )


def _friction_row() -> str:
    from hailfem.data import load_json

    mu = load_json("ice_friction.json")["oblique_default"]["value"]
    sweep = _results("oblique_impacts")["friction_sweep_k14"]
    ratios = ", ".join(f"{v['friction_over_mu_normal']:.2f} at {m}" for m, v in sweep.items())
    return (
        f"| friction | none: 0 for normal arrivals (the paper's frictionless plane), {mu:g} for "
        "oblique ones | ice on aluminium, Lishman & Wallen-Russell 2016; no data at hail sliding "
        f"speeds or for glass: sweep it. Friction impulse over mu x normal impulse: {ratios} "
        "([oblique_impacts](validation/oblique_impacts/report.md)) |"
    )


def _mesh_row() -> str:
    rows = []
    for case in ("tippmann", "field stone"):
        v, ref = _variants(case), _results("cost_accuracy")[case]["reference"]
        k20 = v["k=20"]
        rows.append(
            f"{case}: peak {_pct(k20['peak_error'])} from k = 40 at 1/"
            f"{ref['wall_s'] / k20['wall_s']:.0f} of its solver time, impulse "
            f"{_pct(k20['impulse_error'])}"
        )
    worst = max(
        abs(r["impulse_error"])
        for case in ("tippmann", "field stone")
        for r in _results("cost_accuracy")[case]["variants"]
    )
    ms = _results("mesh_scatter")
    std = {n: r["peak_filtered_kN"]["std_over_mean"] for n, r in ms["classes"].items()}
    storm = {
        k: [r["peak_filtered_kN"]["std_over_mean"] for r in g.values()]
        for k, g in ms["real_storm"].items()
    }
    storm_text = ", ".join(
        f"{(sum(x * x for x in v) / len(v)) ** 0.5:.1%} RMS on {len(v)} real-storm "
        f"stone{'s' if len(v) > 1 else ''} at k = {k}"
        for k, v in storm.items()
        if v
    )
    coarse = [
        c
        for c in ms["checks"]
        if c["check"].endswith("at k = 6 against k = 20 (means over meshes)")
    ]
    if coarse:
        storm_text += f"; that stone at k = 6 against k = 20: {coarse[0]['value']}"
    worst_class = max(std, key=std.get)
    return (
        "| mesh factor k | 20 (the paper's) | "
        + "; ".join(rows)
        + f"; impulse of every variant within {100 * worst:.1f} % of k = 40 "
        "([cost_accuracy](validation/cost_accuracy/report.md)); one run against the same "
        f"stone on other meshes of it (filtered peak, std): {min(std.values()):.1%}-"
        f"{max(std.values()):.1%} over the nine field classes at k = 20 (largest: "
        f"{worst_class}), {storm_text} ([mesh_scatter](validation/mesh_scatter/report.md)); "
        + _slow_text()
        + " |"
    )


def _slow_text() -> str:
    """The real storm's slow stones at the default mesh and at the surrogate study's."""
    from hailfem.report.status import SLOW_NORMAL_SPEED_M_S

    res = _results("real_storm_convergence")
    stones = [row["stone_g1_g2_mm_tilt_deg_vn_vt_m_s_angle_deg"] for row in res["stones"].values()]
    default = list(res["default_mesh_errors"]["filtered"].values())
    coarse = list(res["surrogate_mesh_errors"]["filtered"].values())
    targets = [c for c in res["checks"] if c["kind"] == "target"]
    return (
        f"stones slower than {SLOW_NORMAL_SPEED_M_S:g} m/s normal to the target, the real "
        f"storm's {len(stones)} ({min(s[3] for s in stones):.1f}-{max(s[3] for s in stones):.1f}"
        f" m/s, sliding at {min(s[4] for s in stones):.0f}-{max(s[4] for s in stones):.0f} m/s): "
        f"filtered peak against the finest mesh at k = {res['default_k']} "
        f"{_pct(min(default))} to {_pct(max(default))} ({sum(c['passed'] for c in targets)} of "
        f"{len(targets)} peak targets met), at k = {res['surrogate_k']} (the real-storm "
        f"surrogate study's mesh) {_pct(min(coarse))} to {_pct(max(coarse))}"
        + _slow_scatter_text()
        + " ([real_storm_convergence](validation/real_storm_convergence/report.md))"
    )


def _slow_scatter_text() -> str:
    """One slow stone's filtered peak over meshes of one k (real_storm_convergence/scatter.py)."""
    from hailfem.validation import validation_root

    path = validation_root() / "real_storm_convergence" / "scatter.json"
    if not path.exists():
        return ""
    sc = json.loads(path.read_text(encoding="utf-8"))
    per_k = ", ".join(
        f"{e['filtered']['std_over_mean']:.1%} at k = {k} ({len(e['filtered']['values_kN'])})"
        for k, e in sc["by_k"].items()
    )
    return f"; one of them over meshes of one k, filtered peak std: {per_k}"


def _safety_row() -> str:
    from hailfem.fem.settings import SolverSettings

    changes = []
    for case in ("tippmann", "field stone"):
        v = _variants(case)
        base = v["k=20"]["peak_kN"]
        for label, r in v.items():
            if label.startswith("k=20 safety"):
                changes.append(abs(r["peak_kN"] / base - 1))
    return (
        f"| safety factor | {SolverSettings().time_step.safety_factor:g} | peaks change by up to "
        f"{100 * max(changes):.1f} % between 0.5 and 1.0 "
        "([cost_accuracy](validation/cost_accuracy/report.md)) |"
    )


def _floor_row() -> str:
    from hailfem.fem.settings import SolverSettings

    res = _results("time_step")
    peaks = {"filtered": "peak_filtered_kN", "50 us mean": "peak_mean50us_kN"}
    classes = res["classes"]
    n_meshes = len(next(iter(classes.values()))["realisations_d"])

    def against(cand: str, key: str) -> dict[str, float]:
        return {n: row["against_converged"][cand][key]["mean"] for n, row in classes.items()}

    def span(cand: str) -> str:
        parts = []
        for label, key in peaks.items():
            by_class = against(cand, key)
            worst = max(by_class, key=lambda n: abs(by_class[n]))
            parts.append(
                f"{label} {_pct(min(by_class.values()))} to {_pct(max(by_class.values()))} "
                f"(largest: {worst.split(':')[0]})"
            )
        return "; ".join(parts)

    def farthest(cand: str) -> str:
        values = [v for key in peaks.values() for v in against(cand, key).values()]
        return _pct(max(values, key=abs))

    own = [c for c in res["checks"] if c["kind"] == "target" and c["scope"] == "default"]
    misses = [c for c in own if not c["passed"]]
    miss_text = (
        f" (**not met** on {len(misses)} of {len(own)} class peaks: <= 5 %)"
        if misses
        else " (met: <= 5 % on every class)"
    )
    v = res["verdicts"]
    ts = SolverSettings().time_step
    held = "mass-scaled step 1.5, floor held"
    largest_held = max(
        (row["candidates"][held][key] for row in classes.values() for key in peaks.values()),
        key=lambda d: abs(d["mean"]),
    )
    sat = {f: v[f"distortion limit {f}"]["mean_step_over_largest"] for f in ("0.9", "0.2")}
    best = res.get("cheapest_floor_within_accuracy")
    cheapest = (
        "the highest floor within 5 % of the converged one on every class, with two standard "
        f"errors to spare, is {best['floor']:g} "
        f"(largest difference {_pct(best['largest_difference'])}), at "
        f"{best['element_cycles_ratio_mean']:.2f} x the default's element-cycles"
        if best
        else "no floor above 0.2 is within 5 % of it on every class"
    )
    plateau = "crush-plateau"
    own_plateau = [c for c in res["checks"] if c["kind"] == "target" and c["scope"] != "default"]
    own_plateau = [c for c in own_plateau if c["scope"].get("failure") == plateau]
    plateau_misses = [c for c in own_plateau if not c["passed"]]
    plateau_text = (
        f"**not met** on {len(plateau_misses)} of {len(own_plateau)} class peaks: <= 5 %"
        if plateau_misses
        else "met: <= 5 % on every class"
    )
    return (
        f"| distortion floor | {ts.distortion_erosion:g} of the initial step | the run's step "
        f"sits at it (mean step over the first: {sat['0.9']:.2f} at 0.9, {sat['0.2']:.2f} at "
        "0.2); element-cycles "
        f"over the default's: 0.9 {v['distortion limit 0.9']['element_cycles_ratio_mean']:.2f} x, "
        f"0.3 {v['distortion limit 0.3']['element_cycles_ratio_mean']:.2f} x, 0.2 "
        f"{v['distortion limit 0.2']['element_cycles_ratio_mean']:.2f} x (means over "
        f"{len(classes)} classes at k = {res['size_factor']:g}). The default against the "
        f"converged floor (0.2), paired over {n_meshes} meshes: {span('default')}{miss_text}; "
        f"largest difference at 0.9 {farthest('distortion limit 0.9')}, at the default "
        f"{farthest('default')}; {cheapest}. Mass scaling of the slivers that set the initial step "
        f"(`--mass-scaled-step`, at most {ts.max_added_mass:.0%} added mass by default) raises "
        "the floor with it: 1.5 costs "
        f"{v['mass-scaled step 1.5']['element_cycles_ratio_mean']:.2f} x, largest difference "
        f"{farthest('mass-scaled step 1.5')}; with the floor held it costs "
        f"{v[held]['element_cycles_ratio_mean']:.2f} x and moves {len(v[held]['moves'])} class "
        f"peaks beyond 3 standard errors and 1 % against the default (largest "
        f"{_pct(largest_held['mean'])} +- {100 * largest_held['se']:.1f} %). The crushed pile "
        f"kept past the floor as a compression-only plateau (`--failure {plateau}`), against "
        f"the same converged floor: at the default's floor {span(plateau)} ({plateau_text}) at "
        f"{v[plateau]['element_cycles_ratio_mean']:.2f} x the default's element-cycles; at 0.9 "
        f"{span(plateau + ', floor 0.9')} at "
        f"{v[plateau + ', floor 0.9']['element_cycles_ratio_mean']:.2f} x "
        "([time_step](validation/time_step/report.md)) |"
    )


def _end_row() -> str:
    """How a quiet run ends: both rules against the run followed to its time limit."""
    from hailfem.fem.settings import SolverSettings

    res = _results("end_of_load")
    impulse = [c for c in res["checks"] if "impulse against the run followed" in c["check"]]

    def tally(rule: str) -> str:
        mine = [c for c in impulse if f"), {rule}:" in c["check"]]
        worst = max(mine, key=lambda c: abs(float(c["value"].split("%")[0])))
        return (
            f"{sum(c['passed'] for c in mine)} of {len(mine)} within 0.2 % (largest "
            f"{worst['value'].split(' (')[0]}: {worst['check'].split(' (k')[0]})"
        )

    spin = {
        rule: c
        for c in res["checks"]
        for rule in ("default", "forecast")
        if c["check"].startswith("a stone that spins away") and f"), {rule}:" in c["check"]
    }
    runs = [r for g in ("stones", "real_storm") for r in res[g].values()]
    steps = {rule: sum(r[rule]["steps"] for r in runs) for rule in ("default", "forecast")}
    n = len(runs)
    return (
        f"| end of a run | `{SolverSettings().run.end_rule}`: force zero for 5 % of g1/|v| "
        "(g1/v_n without friction) and less than 2 % of m v in the node velocities towards the "
        "plane | normal and "
        f"tangential impulses against the same run followed to its time limit, {n} stones: "
        f"default {tally('default')}; `--end-rule forecast` (what will still land, the pieces "
        f"flying as rigid bodies, below 0.1 % of m v) {tally('forecast')}. A stone that spins "
        f"away is followed after its last strike for {spin['default']['value'].split(' after')[0]}"
        f" by the default, {spin['forecast']['value'].split(' after')[0]} by the forecast; time "
        f"steps over the {n} stones: default {steps['default']:,}, forecast "
        f"{steps['forecast']:,} ({steps['forecast'] / steps['default']:.2f} x). The default "
        "stays until every case has been rerun with "
        "the forecast ([end_of_load](validation/end_of_load/report.md)) |"
    )


def _pole_row() -> str:
    ratios = []
    for case in ("tippmann", "field stone"):
        v = _variants(case)
        for label, r in v.items():
            if "pole" in label:
                ratios.append(r["steps"] / v[label.split(" pole")[0]]["steps"])
    return (
        "| pole refinement | off | mixed effect on impact peaks against k = 40 at "
        f"{min(ratios):.1f}-{max(ratios):.1f} x the steps "
        "([cost_accuracy](validation/cost_accuracy/report.md)); needed for low-speed elastic "
        "contacts whose patch is smaller than an element "
        "([hertz](validation/hertz/report.md)) |"
    )


def _symmetry_row() -> str:
    mirror = _results("mirror_models")
    return (
        "| model | `auto`: the smallest exact by symmetry (half for tilted stones, half or full "
        "with friction), but half, not quarter, for spheres and upright stones where the ice "
        "can break; quarter for them without failure | exact by symmetry on the same mesh "
        "(`tests/test_fem_symmetry_failure.py`, every failure model), but the mirror planes "
        "let the ice break only symmetrically. The default's model against the full model, "
        "means over six meshes each: "
        + "; ".join(_mirror_text(c) for c in mirror["checks"] if _is_mirror(c))
        + "".join(
            f"; beyond three standard errors: {c['check'].split(': ')[0].split(',')[0]} "
            f"{c['check'].split(' peak, ')[0].rsplit(': ', 1)[1]} {c['value']} (**not met**)"
            for c in mirror["checks"]
            if "no bias beyond" in c["check"] and not c["passed"]
        )
        + "; the quarter model, which it ran before, outside 5 %: "
        + next(
            c["value"] + ("" if c["passed"] else " (**not met**: the check tells nothing apart)")
            for c in mirror["checks"]
            if c["kind"] == "evidence"
        )
        + " ([mirror_models](validation/mirror_models/report.md)); on the S0 stone (half "
        "model), one mesh each: "
        + _v(
            "tippmann2013",
            "default, field stone 12.8 mm, g2 5 mm, tilt 81 deg, 100 m/s (S0 stone 0): half "
            "model vs the full model, k = 20, peak_mean50us_kN",
        )
        + " ([tippmann2013](validation/tippmann2013/report.md)), "
        + "; ".join(
            _mirror_text(c)
            for c in _results("mesh_scatter")["checks"]
            if _is_mirror(c, "mirror model against the full model (means") and "S0" in c["check"]
        )
        + " over six meshes ([mesh_scatter](validation/mesh_scatter/report.md)) |"
    )


def _is_mirror(c: dict, marker: str = "against the full model (means") -> bool:
    return marker in c["check"]


def _mirror_text(c: dict) -> str:
    """'Tippmann ball 50.8 mm filtered +4.2%' from a mirror-against-full check."""
    name, label = c["check"].split(" peak, ")[0].rsplit(": ", 1)
    verdict = "" if c["passed"] else " (**not met**)"
    return f"{name.split(':')[0].split(',')[0]} {label} {c['value'].split(' (')[0]}{verdict}"


def _half_over_quarter_wall(sphere: str) -> float:
    """Wall time per run of the default's half model of ``sphere`` over the quarter model's."""
    import numpy as np

    models = _results("mirror_models")["spheres"][sphere]["models"]
    return float(np.mean(models["half"]["wall_s"]) / np.mean(models["quarter"]["wall_s"]))


def _filter_row() -> str:
    from hailfem.fem.settings import SolverSettings

    return (
        f"| force filter | `{SolverSettings().output.force_filter}`, zero phase | a load "
        "cell's bandwidth; raw, bin-mean and filtered peaks are all reported, each with its "
        "name |"
    )


def _defaults() -> str:
    return "\n".join(
        [
            "| setting | default | why |",
            "|---|---|---|",
            _failure_row(),
            _contact_row(),
            _friction_row(),
            _mesh_row(),
            _symmetry_row(),
            _safety_row(),
            _floor_row(),
            _end_row(),
            _pole_row(),
            _filter_row(),
        ]
    )


def _speed() -> str:
    g = _results("field_generation_speed")
    largest = max(g["rows"], key=lambda r: r["volume_m3"])
    runs = {(r["model"], r["treatment"]): r for r in _results("solver_speed")["runs"]}

    def ns(model: str, treatment: str) -> str:
        r = runs[(model, treatment)]
        b = r["baseline"]
        new = r["new"]["ns_per_element_cycle"]
        if not b:
            return f"{new:.1f} ns"
        return f"{new:.1f} ns (baseline {b['ns_per_element_cycle']:.1f} ns)"

    sp = _results("solver_speed")
    s0 = _results("field_S0_speed")
    sur = _results("surrogate_study")["studies"]["A"]
    plate = _results("plate_speed")["speed"]
    return "\n".join(
        [
            f"- Field generation (grid of cubes): {largest['grid_stones_per_s']:.3g} stones per "
            f"second ({largest['stones']} stones in {largest['grid_s']:.3f} s at "
            f"{largest['volume_m3']:g} m^3) against {largest['conventional_s']:.1f} s for "
            "add-one-and-check-overlap "
            "([`field_generation_speed`](validation/field_generation_speed/)).",
            f"- Solver, one core, 50.8 mm sphere at k = 20 ({sp['cpu']}), ns per element-cycle "
            f"against {sp['baseline_commit']} in the same run: no failure "
            + ns("full", "none")
            + ", instantaneous erosion "
            + ns("full", "erode, instantaneous")
            + ", the crushed-ice default "
            + ns("full", "crush (default, this code only)")
            + "; start-up "
            + _v("solver_speed", "start-up of a fresh process with warm caches")
            + " "
            "([`solver_speed`](validation/solver_speed/report.md)).",
            "- The paper's S0 end to end on 2 cores from empty caches: "
            + _v("field_S0_speed", "S0 end to end from empty caches, default, 2 cores")
            + "; against issue 8's bound "
            + _v(
                "field_S0_speed",
                "S0 end to end from empty caches, the default: no slower than before issue 8",
            )
            + f"; the issue-8 default {min(s0['issue8_default_cold_runs_s']):.1f} s in the same "
            f"run; {s0['all_cached_s']:.1f} s fully cached "
            "([`field_S0_speed`](validation/field_S0_speed/)).",
            f"- The default 1000-field study with `--surrogate`: {sur['wall_s']:.0f} s from an "
            f"empty cache ({sur['stone_counts']['fe']} FE stones, "
            f"{sur['stone_counts']['predicted']} predicted, held-out RMS peak error "
            f"{100 * sur['surrogate']['held_out_rms_peak_error']:.1f} %) "
            "([`surrogate_study`](validation/surrogate_study/report.md)).",
            f"- S0 on the 1.7 m x 1.0 m x 3.2 mm glass panel (`hailfem plate run`): "
            f"{plate['cold_s']:.1f} s with no cached modes, one core "
            "([`plate_speed`](validation/plate_speed/)).",
        ]
    )


BLOCKS: dict[str, Callable[[], str]] = {"defaults": _defaults, "speed": _speed}
_BLOCK = re.compile(r"(<!-- rendered: (\w+) -->\n)(.*?)(<!-- /rendered -->)", re.S)


def render_readme(text: str) -> str:
    """``text`` (the README) with every rendered block replaced by its rendering."""
    _results.cache_clear()

    def sub(m: re.Match) -> str:
        return m.group(1) + BLOCKS[m.group(2)]() + "\n" + m.group(4)

    return _BLOCK.sub(sub, text)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m hailfem.report.readme",
        description="Render the README's defaults table and speed section from the results",
    )
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args(argv)
    from hailfem.report.validation_table import write_or_check

    path = Path(__file__).resolve().parents[2] / "README.md"
    return write_or_check(path, render_readme(path.read_text(encoding="utf-8")), a.write)


if __name__ == "__main__":
    raise SystemExit(main())
