"""The held step (``--held-step``, dynamic element mass scaling): the converged floor's
peaks at the default's cost?

The default's step sits at its distortion floor (0.7 of the initial step) because the
flattest elements of the crushed pile leave there; the converged floor (0.2) keeps them and
costs 3.3-5x the steps (``report.md``).  The held step keeps the step at a fraction of the
initial one and, instead of letting an element below it leave, gives it the mass that puts
its step back there (its nodes' momentum kept, the kinetic energy that gives up booked as
``mass_scaling``), while the added mass stays within ``--max-added-mass`` (1 % of the
stone); elements leave at the converged floor, or at the held step once the budget is spent.

Each candidate runs on the six meshes per class that ``run.py`` used, with the default
beside it in the same run (cost ratios, and the default's drift against its stored runs,
which a rebuild may move by round-off); the converged floor's runs are ``run.py``'s stored
ones (3-5x the default's cost).  Paired mesh by mesh, as in ``run.py``.  A diagnosis for
issue 17 item 1 (which candidate to make the default), not a check.

    python validation/time_step/held_step.py [--workers 2] [--classes NAME ...]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hailfem.validation import markdown_table, study_module

HERE = Path(__file__).resolve().parent
CANDIDATES = {
    "default": {},
    "held 0.7, floor 0.2": {"held_step": 0.7, "distortion_erosion": 0.2},
    "held 0.6, floor 0.2": {"held_step": 0.6, "distortion_erosion": 0.2},
    "held 0.5, floor 0.2": {"held_step": 0.5, "distortion_erosion": 0.2},
}
CONVERGED = "distortion limit 0.2"  # run.py's reference, stored


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--classes", nargs="*", help="names of field_convergence classes (all)")
    ap.add_argument("--render", action="store_true", help="only rewrite held_step.md")
    a = ap.parse_args(argv)
    stored = json.loads((HERE / "results.json").read_text())["classes"]
    if a.render:
        res = json.loads((HERE / "held_step.json").read_text())
        render(res, stored)
        return res
    study = study_module("time_step")
    scatter = study_module("mesh_scatter")
    classes = study_module("field_convergence").CLASSES
    names = a.classes or list(stored)
    specs = {
        (n, c, d): scatter._spec(classes[n], study.K * (1 + d), **kw)
        for n in names
        for c, kw in CANDIDATES.items()
        for d in stored[n]["realisations_d"]
    }
    with study.tippmann().Runs(a.workers) as runs:
        done = runs(specs)
    res = {"candidates": CANDIDATES, "converged": CONVERGED, "classes": {}}
    for n in names:
        ds = stored[n]["realisations_d"]
        runs_of = {c: [study.metrics_of(done[(n, c, d)][1]) for d in ds] for c in CANDIDATES}
        converged = stored[n]["runs"][CONVERGED]
        res["classes"][n] = {
            "runs": {c: [{k: m[k] for k in study.KEEP} for m in ms] for c, ms in runs_of.items()},
            "default_drift": {
                key: study.paired(
                    [m[key] for m in runs_of["default"]],
                    [r[key] for r in stored[n]["runs"]["default"]],
                )
                for key in study.PEAKS.values()
            },
            "against_converged": {
                c: {
                    key: study.paired([m[key] for m in ms], [r[key] for r in converged])
                    for key in study.PEAKS.values()
                }
                for c, ms in runs_of.items()
            },
            "cost": study.compare(runs_of),
        }
    (HERE / "held_step.json").write_text(json.dumps(res, indent=1) + "\n")
    render(res, stored)
    return res


def render(res: dict, stored: dict) -> None:
    """``held_step.md``: each candidate against the converged floor, and beside it the
    plain floor at the held step's value (``run.py``'s stored runs) at its cost."""
    study = study_module("time_step")
    rows = []
    for n, entry in res["classes"].items():
        for c, kw in CANDIDATES.items():
            ag, cost = entry["against_converged"][c], entry["cost"][c]
            floor = f"distortion limit {kw['held_step']:g}" if "held_step" in kw else None
            plain = stored[n]["against_converged"].get(floor) if floor else None
            plain_cost = stored[n]["candidates"][floor] if plain else None
            rows.append(
                [
                    n,
                    c,
                    *(f"{ag[k]['mean']:+.1%} +- {ag[k]['se']:.1%}" for k in study.PEAKS.values()),
                    f"{1 + cost['element_cycles_ratio']['mean']:.2f}",
                    f"{1 + cost['solver_time_ratio']['mean']:.2f}",
                    f"{cost['added_mass_fraction_max']:.2%}",
                    f"{np.mean([m['impulse_over_momentum'] for m in entry['runs'][c]]):.3f}",
                    " / ".join(f"{plain[k]['mean']:+.1%}" for k in study.PEAKS.values())
                    + f" at {1 + plain_cost['element_cycles_ratio']['mean']:.2f}"
                    if plain
                    else "",
                ]
            )
    lines = [
        "# The held step against the converged floor",
        "",
        "`python validation/time_step/held_step.py`: each candidate on run.py's six meshes per "
        "class, paired against the converged floor's stored runs (mean of the per-mesh ratio "
        "minus 1 +- its standard error); cost against the default run beside it; the last "
        "column is the plain floor at the held step's value, from run.py's stored runs "
        "(filtered / 50 us mean against the converged floor, at its element-cycles over the "
        "default's).  The default's drift against its own stored runs (round-off of a "
        "rebuild) is in held_step.json.",
        "",
        markdown_table(
            [
                "class",
                "candidate",
                "filtered peak vs converged floor",
                "50 us mean vs converged floor",
                "element-cycles / default",
                "solver time / default",
                "added mass (max)",
                "I/mv (mean)",
                "the plain floor at that value",
            ],
            rows,
        ),
    ]
    (HERE / "held_step.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
