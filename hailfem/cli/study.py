"""``hailfem study``: K random fields through the solver, pooled design statistics."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hailfem.atomic import atomic_write_text
from hailfem.cli.args import integer, number
from hailfem.cli.field import (
    add_generation_options,
    add_interference_options,
    parameters_from_args,
)
from hailfem.cli.run_options import add_run_options, executor_from_args, template_from_args
from hailfem.cli.solver_options import add_solver_options

__all__ = ["register"]


def _study(a: argparse.Namespace) -> int:
    from hailfem.field import generate_ensemble, save_field
    from hailfem.plots.field_plots import plot_interference
    from hailfem.run import ResultStore, make_executor, run_fields
    from hailfem.run.field_run import field_run_summary
    from hailfem.stats.plots import (
        plot_exceedance,
        plot_peak_distribution,
        plot_study_convergence,
    )
    from hailfem.stats.study import pooled_peaks, study_statistics

    params = parameters_from_args(a)
    fields = list(generate_ensemble(params, seed=a.seed, count=a.fields))
    template = template_from_args(a)
    out = Path(a.out)
    store = ResultStore(a.store)
    with make_executor(**executor_from_args(a)) as ex:
        runs = run_fields(fields, template, ex, store, progress=None if a.progress else False)
    for r in runs:
        save_field(r.field, out / "fields" / f"{r.field.name}.json")
        atomic_write_text(
            out / "fields" / f"{r.field.name}.summary.json",
            json.dumps(field_run_summary(r), indent=1, default=float) + "\n",
        )
    stats = study_statistics(
        runs, a.thresholds, a.speeds, a.plate_length, a.wave_speed, a.threshold
    )
    stats["seed"] = a.seed
    stats["template"] = template.key_dict()
    atomic_write_text(out / "study.json", json.dumps(stats, indent=1, default=float) + "\n")
    peaks = pooled_peaks(runs, stats["signal"])
    plot_peak_distribution(peaks[peaks > 0], stats, out / "peak_distribution.png")
    plot_exceedance(peaks[peaks > 0], stats, out / "exceedance.png")
    plot_study_convergence(stats, out / "convergence.png")
    from hailfem.field import interference_study

    plot_interference(
        interference_study(fields, a.speeds, a.plate_length, a.wave_speed, a.threshold),
        out / "interference.png",
    )
    m = stats["lognormal_mle"]
    print(
        f"{a.fields} fields, {stats['n_stones']} stones ({stats['signal']} peaks): mean "
        f"{stats['peak_force_kN']['mean']:.3f} kN, max {stats['peak_force_kN']['max']:.3f} kN"
    )
    print(
        f"lognormal MLE: median {m['median_kN']:.3f} kN (95 % CI {m['median_kN_ci'][0]:.3f}"
        f"-{m['median_kN_ci'][1]:.3f}), sigma {m['sigma']:.3f}; Anderson-Darling p = "
        f"{m['goodness_of_fit']['p_value']:.3f}"
    )
    for e in stats["exceedance"]:
        print(
            f"P(F > {e['F0_kN']:g} kN) = {e['lognormal_mle']:.4f} (95 % CI "
            f"{e['lognormal_mle_ci'][0]:.4f}-{e['lognormal_mle_ci'][1]:.4f}); empirical "
            f"{e['empirical']:.4f}"
        )
    print(
        f"wrote {out}/study.json, peak_distribution.png, exceedance.png, convergence.png, "
        "interference.png, fields/"
    )
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "study",
        help="K random fields through the solver: design statistics",
        description="Draw K fields (seeded), simulate every stone (cached, so a "
        "study resumes and reuses stones shared with others), and fit "
        "the pooled peak forces. Units as in `hailfem field`.",
    )
    add_generation_options(p)
    p.add_argument(
        "--fields", type=integer(1, 100000), default=10, help="number of fields K (default 10)"
    )
    p.add_argument("--seed", type=integer(0), default=0, help="random seed (default 0)")
    p.add_argument(
        "--thresholds",
        type=number(0, low_open=True, unit="kN"),
        nargs="+",
        default=[1.0, 2.0, 3.0, 4.0],
        help="F0 values in kN for P(F > F0)",
    )
    add_interference_options(p)
    p.add_argument("--out", default="hailfem-study", help="output folder (default hailfem-study)")
    add_run_options(p)
    add_solver_options(p)
    p.set_defaults(func=_study)
