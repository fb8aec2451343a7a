"""Mirror models of breaking spheres: the quarter, half and full model on six meshes each.

A mirror model is exact by symmetry on a mirrored mesh (``tests/test_fem_symmetry_failure.py``),
but it lets the ice break only as symmetrically as its planes allow: a crack pattern that
the full model picks freely is repeated in every mirror image.  `validation/mesh_scatter`
found the quarter model of the Tippmann ball (crushed ice, k = 20) +6.7 % above the full
model in the filtered peak, beyond three standard errors of the mesh scatter.  This case
runs the three spheres of ``validation/field_convergence`` (the Tippmann ball; 12 mm at
100 m/s; 8 mm at 60 m/s) with the crushed-ice default at k = 20 as the quarter, half and
full model, each on the first six meshes of k (1 + d) that differ (mesh_scatter's d), and
compares the means over meshes:

* targets: the model ``--symmetry auto`` runs against the full model within 5 % (issue 17
  item 5) and within three standard errors of the difference (no bias the mesh scatter
  does not explain), filtered and 50 us-mean peak;
* evidence: the quarter model, which ``auto`` ran for spheres before and no longer does,
  must miss the 5 % on at least one sphere and peak, else the check could not tell the two
  apart.

    python validation/mirror_models/run.py [--workers N] [--recheck]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hailfem.validation import Check, finish, markdown_table, recheck, script_main, study_module

HERE = Path(__file__).resolve().parent

SPHERES = (
    "Tippmann ball 50.8 mm, 60.6 m/s",
    "sphere 12 mm, 100 m/s",
    "sphere 8 mm, 60 m/s",
)
MODELS = ("quarter", "half", "full")
K = 20.0
TARGET = 0.05  # issue 17: the default's mirror and full models within 5 %
N_SE = 3.0  # a difference within three standard errors is not told apart from mesh scatter
PEAKS = {"filtered": "peak_filtered_kN", "50 us mean": "peak_mean50us_kN"}


def difference(mirror: dict, full: dict) -> tuple[float, float]:
    """``(mean mirror / mean full - 1, its standard error)`` of one peak's realisations."""
    n_m, n_f = len(mirror["values"]), len(full["values"])
    se = float(
        np.hypot(mirror["std_over_mean"] / np.sqrt(n_m), full["std_over_mean"] / np.sqrt(n_f))
    )
    return mirror["mean"] / full["mean"] - 1.0, se


def evaluate(res: dict, check: Check) -> None:
    quarter_misses = []
    for name, row in res["spheres"].items():
        auto = row["auto_model"]
        full = row["models"]["full"]
        for label, key in PEAKS.items():
            mirror = row["models"][auto][key]
            diff, se = difference(mirror, full[key])
            value = (
                f"{diff:+.1%} (standard error {se:.1%}; {mirror['mean']:.3f} vs "
                f"{full[key]['mean']:.3f} kN)"
            )
            what = f"{name}: {label} peak, the default's {auto} model against the full model"
            check(
                f"{what} (means over six meshes each)",
                abs(diff) <= TARGET,
                value,
                f"within {TARGET:.0%}",
                reason="issue 17 item 5: the default's mirror and full models within 5 %, "
                "compared in the means over meshes, since one run of each scatters by the "
                "table's std",
            )
            check(
                f"{what}: no bias beyond three standard errors",
                abs(diff) <= N_SE * se,
                f"{diff:+.1%} against {N_SE:g} x {se:.1%}",
                f"within {N_SE:g} standard errors",
                reason="a mirror model is exact by symmetry on a mirrored mesh "
                "(tests/test_fem_symmetry_failure.py), but it allows only fracture that is "
                "symmetric too: a difference beyond the mesh scatter is a bias of the planes",
            )
            q_diff, _ = difference(row["models"]["quarter"][key], full[key])
            if abs(q_diff) > TARGET:
                quarter_misses.append(f"{name} {label} {q_diff:+.1%}")
    check(
        "the quarter model (auto's choice for spheres before) misses the 5 % the default meets",
        bool(quarter_misses),
        "; ".join(quarter_misses) or "within 5 % on every sphere and peak",
        "outside 5 % on at least one sphere and peak",
        reason="a check counts as evidence only if the model it should rule out fails it",
        kind="evidence",
    )


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--recheck", action="store_true", help="evaluate the stored results")
    a = ap.parse_args(argv)
    check = Check("mirror_models", scope="default", kind="target")
    if a.recheck:
        return recheck(HERE, check, evaluate)
    tip = study_module("tippmann2013")
    scatter_case = study_module("mesh_scatter")
    classes = study_module("field_convergence").CLASSES
    chosen = {}
    for n in SPHERES:
        for sym in MODELS:

            def spec_of(d, n=n, sym=sym):
                return scatter_case._spec(classes[n], K * (1 + d), symmetry=sym)

            chosen[(n, sym)] = (
                spec_of,
                scatter_case.distinct_meshes(spec_of, scatter_case.CANDIDATE_DS, 6),
            )
    specs = {(n, sym, d): f(d) for (n, sym), (f, ds) in chosen.items() for d in ds}
    with tip.Runs(a.workers) as runs:
        done = runs(specs)
    res = {"size_factor": K, "candidate_d": list(scatter_case.CANDIDATE_DS), "spheres": {}}
    walls = []
    for n in SPHERES:
        auto = scatter_case._spec(classes[n], K).model_symmetry
        row = {"auto_model": auto, "models": {}}
        for sym in MODELS:
            ds = chosen[(n, sym)][1]
            ms = [done[(n, sym, d)][0] for d in ds]
            walls += [m["wall_s"] for m in ms]
            row["models"][sym] = {
                "realisations_d": list(ds),
                **{key: scatter_case.scatter([m[key] for m in ms]) for key in PEAKS.values()},
                "n_elements": [m["n_elements"] for m in ms],
                "wall_s": [m["wall_s"] for m in ms],
            }
        res["spheres"][n] = row
    res["wall_time_s"] = sum(walls) / a.workers
    res["wall_time_definition"] = "sum of the runs' own wall times over the workers"
    evaluate(res, check)
    rows = []
    for n, row in res["spheres"].items():
        full = row["models"]["full"]
        for sym in MODELS:
            r = row["models"][sym]
            cells = [n, sym + (" (auto)" if sym == row["auto_model"] else "")]
            for key in PEAKS.values():
                diff, se = difference(r[key], full[key])
                cells += [
                    f"{r[key]['mean']:.3f}",
                    f"{r[key]['std_over_mean']:.1%}",
                    "" if sym == "full" else f"{diff:+.1%} ({diff / se:+.1f} se)",
                ]
            cells += [f"{np.mean(r['n_elements']):.0f}", f"{np.mean(r['wall_s']):.1f}"]
            rows.append(cells)
    report = (
        "# Mirror models of breaking spheres\n\n"
        f"Crushed-ice default, k = {K:g} (1 + d), six different meshes per model (d of "
        f"{', '.join(f'{d:+.1%}' for d in scatter_case.CANDIDATE_DS)}, the first six whose "
        "meshes differ); means over the meshes, std over the mean, difference against the "
        "full model's mean in standard errors of the difference. "
        "`python validation/mirror_models/run.py`.\n\n"
        + markdown_table(
            [
                "sphere",
                "model",
                "filtered kN",
                "std",
                "vs full",
                "50 us mean kN",
                "std",
                "vs full",
                "tets",
                "wall s per run",
            ],
            rows,
        )
    )
    print(report)
    return finish(HERE, res, report, check)


if __name__ == "__main__":
    script_main(main)
