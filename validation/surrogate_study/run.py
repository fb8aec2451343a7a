"""Surrogate-accelerated study against full FE (issue 10's targets).

A: the default 1000-field study with --surrogate from an empty cache, training included
(target: <= 10 min on the 2-core machine).  B: fields 0-99 of the same seed, every stone
by FE.  A's exceedance P(F > 1, 2, 3, 4 kN) must lie in B's 95 % CI, its lognormal
parameters in B's CIs and its 1-in-1000 impact load (its design model) in B's CI for the
same model (issue 19); A's five largest peaks must come from FE, and A's surrogate is held
out on fields of seed 7 as C's is below.  Then the interpolants compared on A's training
table: scipy's thin-plate RBF against scikit-learn's Gaussian process (held-out error, fit
time).

C (issue 19): a real storm (Heymsfield 2020 fall speeds, 15 m/s wind, a panel tilted
30 deg: oblique stones sliding with friction), 1000 fields with --surrogate from an empty
cache at k = 6, the mesh on which it runs on this machine in minutes; then held out on
fields of a seed it never saw (7), random stones and the stones with the largest predicted
peaks (the top 1 % of 300 fields), both components, each held-out stone run again on a
second mesh for the FE's own scatter (the floor of any held-out error,
``validation/mesh_scatter``).  The same study at the default k = 20 is projected from the
FE cost per stone that validation/mesh_scatter measured on this storm's stones.

    python validation/surrogate_study/run.py [--quick] [--fields 1000] [--fe-fields 100]

--quick: 40 fields against 12, k = 8 (the test suite's form).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hailfem.surrogate.design import SurrogateOptions
from hailfem.validation import Check, finish, markdown_table, restamp, script_main

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
TOLERANCE = SurrogateOptions().tolerance  # the default held-out peak error target


def study(out: Path, cache: Path, fields: int, extra: list[str]) -> tuple[dict, float]:
    env = {**os.environ, "HAILFEM_CACHE": str(cache)}
    t0 = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "hailfem",
            "study",
            "--fields",
            str(fields),
            "--out",
            str(out),
            "--no-progress",
            *extra,
        ],
        check=True,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    return json.loads((out / "study.json").read_text()), wall


REAL_STORM = [
    "--fall-speed",
    "heymsfield2020",
    "--wind",
    "15",
    "--panel-tilt",
    "30",
    "--surrogate-slow",
    "bound",
    "-k",
    "6",
]
HELD_OUT = {  # name: surrogate check options
    "random": ["--fields", "50", "--stones", "30", "--remesh", "30"],
    "largest 1 %": ["--fields", "300", "--stones", "10", "--remesh", "10", "--largest"],
}


def surrogate_check(out: Path, cache: Path, extra: list[str]) -> dict:
    env = {**os.environ, "HAILFEM_CACHE": str(cache)}
    subprocess.run(
        [sys.executable, "-m", "hailfem", "surrogate", "check", "--seed", "7", "--out", str(out)]
        + ["--no-progress", *extra],
        check=True,
        env=env,
        capture_output=True,
        text=True,
    )
    return json.loads((out / "surrogate_check.json").read_text())


def real_storm(tmp: Path, fields: int) -> dict:
    """Study C and its held-out checks (see the module's text)."""
    cache = tmp / "cache-real-storm"
    sc, wall = study(tmp / "C", cache, fields, ["--surrogate", *REAL_STORM])
    held = {
        name: surrogate_check(tmp / f"C-{i}", cache, [*REAL_STORM, *opts])
        for i, (name, opts) in enumerate(HELD_OUT.items())
    }
    scatter = json.loads((ROOT / "validation" / "mesh_scatter" / "results.json").read_text())
    k20 = scatter["real_storm"].get("20", {})
    per_stone = [w for row in k20.values() for w in row["wall_s"]]
    fe = sc["stone_counts"]["fe"]
    return {
        "options": REAL_STORM,
        "n_fields": fields,
        "wall_s": wall,
        "stone_counts": sc["stone_counts"],
        "surrogate": sc["surrogate"],
        "held_out": held,
        "default_mesh_projection": {
            "fe_stones": fe,
            "fe_wall_s_per_stone_k20": float(np.mean(per_stone)) if per_stone else None,
            "fe_runs_k20": len(per_stone),
            "fe_wall_s_per_stone_k20_source": "validation/mesh_scatter, this storm's stones "
            "at k = 20, one core each",
            "projected_hours_on_2_cores": fe * float(np.mean(per_stone)) / 2 / 3600
            if per_stone
            else None,
        },
    }


def real_storm_checks(c: dict, check: Check) -> None:
    check(
        f"real storm at k = 6: {c['n_fields']}-field surrogate study from an empty cache",
        c["wall_s"] <= 600,
        f"{c['wall_s']:.0f} s ({c['stone_counts']['fe']} FE stones)",
        "<= 600 s",
        scope="speed",
        reason="issue 19's time target on the 2-core machine; at k = 6 (the default k = 20 is "
        "projected beside it)",
    )
    held_out_checks("real storm at k = 6", c["held_out"], check)


def held_out_checks(label: str, held: dict, check: Check) -> None:
    """Issue 19's held-out targets for one storm's ``surrogate check`` runs ``held``."""
    for name, h in held.items():
        floor = h.get("fe_mesh_scatter")
        for what, key in (
            ("peak", "rms_peak_error"),
            ("friction impulse", "rms_tangential_impulse_error"),
        ):
            rms = h.get(key)
            if rms is None:  # no held-out stone, or a surrogate without friction
                continue
            note = (
                f" (one FE run's peak scatter over meshes: {floor:.1%})"
                if what == "peak" and floor is not None
                else ""
            )
            check(
                f"{label}, held-out stones ({name}): RMS {what} error",
                rms <= TOLERANCE,
                f"{rms:.1%} over {h['held_out_stones']} stones{note}",
                f"<= {TOLERANCE:.0%}",
                reason="issue 19's target against FE stones of a seed the surrogate never saw"
                + (
                    "; held out by largest predicted peak, they are the stones the surrogate "
                    "overestimates more often than not"
                    if h.get("selection", "random") != "random"
                    else ""
                ),
            )
        if floor is not None:
            beyond = h["rms_peak_error_beyond_mesh_scatter"]
            check(
                f"{label}, held-out stones ({name}): RMS peak error beyond the FE's own scatter "
                "over meshes",
                beyond <= TOLERANCE,
                f"{beyond:.1%} (held-out {h['rms_peak_error']:.1%}, FE scatter {floor:.1%} "
                f"from {h['fe_mesh_scatter_stones']} pairs)",
                f"<= {TOLERANCE:.0%}",
                reason="what the surrogate adds to the FE's own uncertainty: held out against "
                "single FE runs, no surrogate can be closer than their scatter over meshes",
            )


def largest_stones(table: Path, signal: str, n: int) -> list[dict]:
    """The ``n`` stones of a study's ``stones.csv`` with the largest peaks of ``signal``."""
    import csv

    with open(table, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    col = f"peak_force_{signal}_kN"
    rows.sort(key=lambda r: float(r[col]), reverse=True)
    return [
        {
            "peak_kN": float(r[col]),
            "source": r["source"],
            "field_index": int(r["field_index"]),
            "stone_index": int(r["stone_index"]),
            "cache_key": r["cache_key"],
        }
        for r in rows[:n]
    ]


def design_load_check(sa: dict, sb: dict, p: float, check: Check) -> dict:
    """The surrogate study's design load at per-impact probability ``p`` (its chosen model)
    against the full-FE study's interval for the same model.  An interval's missing upper
    end is unbounded (the profile search found none); a missing lower end or load means the
    full-FE study cannot give that model's load at ``p`` (beyond its data): no check."""
    rows = {
        name: next((r for r in s["design_values"]["per_impact"] if r["p"] == p), None)
        for name, s in (("A", sa), ("B", sb))
    }
    model = sa["design_values"]["model"]
    load = rows["A"]["models"][model]["load_kN"] if rows["A"] else None
    fe = rows["B"]["models"][model] if rows["B"] else {"load_kN": None, "ci_kN": [None, None]}
    lo, hi = fe["ci_kN"]
    out = {
        "p": p,
        "model": model,
        "surrogate_kN": load,
        "fe": fe,
        "fe_model": sb["design_values"]["model"],
    }
    if load is None or lo is None or fe["load_kN"] is None:
        out["not_compared"] = fe.get("note", "no load at this probability")
        return out
    top = math.inf if hi is None else hi
    check(
        f"the 1-in-{1 / p:.0f} impact load ({model}): surrogate study within the FE study's "
        "95 % CI",
        lo <= load <= top,
        f"{load:.3f} vs FE {fe['load_kN']:.3f} [{lo:.3f}, "
        + ("unbounded" if hi is None else f"{hi:.3f}")
        + "] kN",
        "inside the CI",
        reason="issue 19's must-show: the design load with a stated exceedance probability per "
        "impact, from the model the surrogate study chose, against the full-FE computation of "
        "the same fields with the same model",
    )
    return out


def compare_methods(cache: Path) -> list[list]:
    """LOO peak error and fit time of RBF and GP on the training table A left."""
    from hailfem.surrogate.model import Surrogate

    tables = list((cache / "surrogates").rglob("*.npz"))
    if not tables:
        return []
    with np.load(tables[0]) as z:
        a = {k: z[k] for k in z.files}
    rows = []
    for method in ("rbf", "gp"):
        try:
            t0 = time.perf_counter()
            s = Surrogate.from_arrays({**a, "method": np.array([method])})
            fit_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            err = s.loo_peak_errors()
            loo_s = time.perf_counter() - t0
        except ImportError as e:  # the gp extra (scikit-learn) is not installed
            rows.append([method, len(a["x"]), f"not run: {e}", "", "", ""])
            continue
        rows.append(
            [method, s.n, float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err))), fit_s, loo_s]
        )
    return rows


def _method_verdict(methods: list[list]) -> str:
    """What the measurements say about the interpolants (computed, not written)."""
    ran = [m for m in methods if isinstance(m[2], float)]
    if len(ran) < 2:
        return "Only one interpolant could be run: no comparison.\n"
    best, other = sorted(ran, key=lambda m: m[2])[:2]
    return (
        f"Lower held-out RMS error: {best[0]} ({best[2]:.2%} against {other[2]:.2%}); largest "
        f"held-out error {best[3]:.1%} against {other[3]:.1%} ({other[0]}); fit and "
        f"leave-one-out time {best[4] + best[5]:.2f} s against {other[4] + other[5]:.2f} s. "
        "The default is rbf: it needs no optional dependency and no random restarts of a "
        "hyperparameter search and refits at once in the adaptive loop; "
        + (
            f"both meet the {TOLERANCE:.0%} tolerance on this table.\n"
            if all(m[2] <= TOLERANCE for m in ran)
            else "on this table "
            + ", ".join(f"{m[0]} {'meets' if m[2] <= TOLERANCE else 'misses'}" for m in ran)
            + f" the {TOLERANCE:.0%} tolerance.\n"
        )
    )


def _held_out_table(held: dict) -> str:
    rows = [
        [
            name,
            h["held_out_stones"],
            h["rms_peak_error"],
            h["max_peak_error"],
            h.get("rms_tangential_impulse_error"),
            h.get("fe_mesh_scatter"),
            h.get("rms_peak_error_beyond_mesh_scatter"),
        ]
        for name, h in held.items()
    ]
    return markdown_table(
        [
            "held-out stones (seed 7)",
            "n",
            "RMS peak error",
            "max",
            "RMS friction impulse error",
            "one FE run's scatter over meshes",
            "peak error beyond it",
        ],
        rows,
    )


def _kn(x) -> str:
    return "none" if x is None else f"{x:.3f}"


def _default_storm_report(d: dict) -> str:
    """Study A's tail: its largest stones, held out on seed 7, the 1-in-1000 load."""
    dl = d["design_load"]
    return (
        "\n## A: the default storm's tail\n\n"
        + markdown_table(
            ["largest peaks of A", "peak kN", "source", "field", "stone"],
            [
                [i + 1, r["peak_kN"], r["source"], r["field_index"], r["stone_index"]]
                for i, r in enumerate(d["largest_stones"])
            ],
        )
        + "\n\n"
        + _held_out_table(d["held_out"])
        + f"\n\nThe 1-in-{1 / dl['p']:.0f} impact load from A's design model ({dl['model']}): "
        f"{_kn(dl['surrogate_kN'])} kN; B (full FE, 100 fields) with the same model: "
        f"{_kn(dl['fe']['load_kN'])} kN, 95 % CI {_kn(dl['fe']['ci_kN'][0])}-"
        f"{_kn(dl['fe']['ci_kN'][1])} kN; B's own design model: {dl['fe_model']}.\n"
    )


def _storm_report(c: dict | None) -> str:
    if c is None:
        return ""
    p = c["default_mesh_projection"]
    projected = (
        f"At the default k = 20 the same study would run its {p['fe_stones']} FE stones at "
        f"{p['fe_wall_s_per_stone_k20']:.0f} s each, the mean of "
        f"{p['fe_runs_k20']} runs of one of its stones ({p['fe_wall_s_per_stone_k20_source']}): "
        f"about {p['projected_hours_on_2_cores']:.0f} h on 2 cores, if it needed as many.\n"
        if p["fe_wall_s_per_stone_k20"]
        else ""
    )
    return (
        "\n## C: a real storm (k = 6)\n\n"
        f"`hailfem study {' '.join(c['options'])} --surrogate`, 1000 fields from an empty cache: "
        f"{c['wall_s']:.0f} s, {c['stone_counts']['fe']} FE stones, "
        f"{c['stone_counts']['predicted']} predicted; leave-one-out RMS peak error "
        f"{c['surrogate']['held_out_rms_peak_error']:.1%}.  {projected}\n"
        + _held_out_table(c["held_out"])
        + "\nHeld out by largest predicted peak, the stones are those the surrogate "
        "overestimates more often than not: that selection is part of their error.\n"
    )


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--fields", type=int, default=1000)
    ap.add_argument("--fe-fields", type=int, default=100)
    ap.add_argument(
        "--restamp", action="store_true", help="add scope, kind and reason to stored checks"
    )
    a = ap.parse_args(argv)
    n_sur, n_fe = (40, 12) if a.quick else (a.fields, a.fe_fields)
    extra = ["-k", "8", "--surrogate-initial", "12", "--surrogate-budget", "40"] if a.quick else []
    check = Check(
        "surrogate_study",
        scope="surrogate",
        kind="target",
        reason="issue 10: a surrogate study must not change the design statistics by more "
        "than the sampling uncertainty of the full-FE study it replaces (its 95 % CI)",
        rules=[
            (
                "from an empty cache",
                {"scope": "speed", "reason": "issue 10's time target on the 2-core machine"},
            )
        ],
    )
    if a.restamp:
        return restamp(HERE, check, "scope, kind and reason added by --restamp; not rerun")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cache = tmp / "cache"
        sa, wall_a = study(tmp / "A", cache, n_sur, ["--surrogate", *extra])
        largest = largest_stones(tmp / "A" / "stones.csv", sa["signal"], 5)
        held = (
            {}
            if a.quick
            else {
                name: surrogate_check(tmp / f"A-{i}", cache, opts)
                for i, (name, opts) in enumerate(HELD_OUT.items())
            }
        )
        sb, wall_b = study(tmp / "B", cache, n_fe, extra)
        methods = compare_methods(cache)
        storm = None if a.quick else real_storm(tmp, n_sur)
    sur = sa["surrogate"]
    rows = []
    for ea, eb in zip(sa["exceedance"], sb["exceedance"], strict=True):
        f0 = ea["F0_kN"]
        lo, hi = eb["lognormal_mle_ci"]
        ok = lo <= ea["lognormal_mle"] <= hi
        # the quick form's 12 FE fields hold too few stones above 3 kN for a CI that means much
        if f0 <= 3 or not a.quick:
            check(
                f"P(F > {f0:g} kN): surrogate study within the FE study's 95 % CI",
                ok,
                f"{ea['lognormal_mle']:.4g} vs FE {eb['lognormal_mle']:.4g} [{lo:.4g}, {hi:.4g}]",
                "inside the CI",
            )
        rows.append(
            [
                f0,
                ea["lognormal_mle"],
                eb["lognormal_mle"],
                f"{lo:.4g}-{hi:.4g}",
                ea["empirical"],
                eb["empirical"],
                ea["lognormal_mle"] / eb["lognormal_mle"] - 1 if eb["lognormal_mle"] else "",
            ]
        )
    ma, mb = sa["lognormal_mle"], sb["lognormal_mle"]
    for q, ci in (("median_kN", "median_kN_ci"), ("sigma", "sigma_ci")):
        lo, hi = mb[ci]
        check(
            f"lognormal {q}: surrogate study within the FE study's CI",
            lo <= ma[q] <= hi,
            f"{ma[q]:.4g} vs FE {mb[q]:.4g} [{lo:.4g}, {hi:.4g}]",
            "inside the CI",
        )
    design = None
    if not a.quick:  # the quick form's 40 fields have no tail worth the name
        design = design_load_check(sa, sb, 1e-3, check)
        check(
            f"default storm: the {len(largest)} largest peaks of the {sa['n_fields']}-field "
            "study come from FE",
            all(r["source"] == "fe" for r in largest),
            ", ".join(f"{r['peak_kN']:.3f} kN ({r['source']})" for r in largest),
            "all fe",
            reason="issue 19 item 2: the stones that could carry the design load run by FE (the "
            "surrogate's largest held-out error added to every predicted peak); the largest "
            "peaks are the design load's",
        )
    held_out_checks("default storm", held, check)
    if storm is not None:
        real_storm_checks(storm, check)
    if not a.quick:
        check(
            "1000-field surrogate study from an empty cache",
            wall_a <= 600,
            f"{wall_a:.0f} s",
            "<= 600 s",
        )
    table = [
        [
            "A: surrogate",
            sa["n_fields"],
            sa["stone_counts"]["fe"],
            sa["stone_counts"]["predicted"],
            wall_a,
            sur["held_out_rms_peak_error"],
        ],
        ["B: full FE", sb["n_fields"], sb["stone_counts"]["fe"], 0, wall_b, ""],
    ]
    results = {
        "case": "surrogate-accelerated study against full FE of the same fields",
        "studies": {
            "A": {
                "wall_s": wall_a,
                "stone_counts": sa["stone_counts"],
                "surrogate": sur,
                "lognormal_mle": ma,
                "exceedance": sa["exceedance"],
            },
            "B": {
                "wall_s": wall_b,
                "stone_counts": sb["stone_counts"],
                "lognormal_mle": mb,
                "exceedance": sb["exceedance"],
            },
        },
        "methods": methods,
        "default_storm": {"largest_stones": largest, "held_out": held, "design_load": design},
        "real_storm": storm,
    }
    if not a.quick:
        report = (
            "# Surrogate study against full FE\n\n"
            + check.table()
            + "\n\n"
            + markdown_table(
                ["study", "fields", "FE stones", "predicted", "wall s", "held-out RMS peak error"],
                table,
            )
            + "\n\n## Exceedance (lognormal MLE) and its error against FE\n\n"
            + markdown_table(
                [
                    "F0 kN",
                    "surrogate",
                    "FE",
                    "FE 95 % CI",
                    "surrogate empirical",
                    "FE empirical",
                    "relative error",
                ],
                rows,
            )
            + "\n\n## Interpolants on the same training table\n\n"
            + markdown_table(
                ["method", "FE stones", "LOO RMS peak error", "LOO max", "fit s", "LOO s"], methods
            )
            + "\n\n"
            + _method_verdict(methods)
            + _default_storm_report(results["default_storm"])
            + _storm_report(storm)
        )
        return finish(HERE, results, report, check)
    check.assert_all()
    return {**results, "checks": check.items}


if __name__ == "__main__":
    script_main(main)
