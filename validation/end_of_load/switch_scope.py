"""What making ``--end-rule forecast`` the default would change: the stones the other
validation cases run, under both end rules.

The forecast meets the impulse bound on every stone of ``run.py`` where the default
(node momentum) misses three and follows a stone that spins away to its time limit
(``report.md``).  Switching the default reruns every case whose runs it ends differently;
this lists, for the stones most cases are made of (the paper's S0 field and the nine
classes of ``validation/field_convergence`` at k = 20, one mesh each), whether the forecast
gives the same force history to the bit, and else how far its end, impulse and peaks move.
A diagnosis for issue 17 item 2 (the scope of the switch), not a check.

    python validation/end_of_load/switch_scope.py [--workers 2]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hailfem.validation import markdown_table, study_module, write_results

HERE = Path(__file__).resolve().parent
RULES = {"default": {}, "forecast": {"end_rule": "forecast"}}


def _stones(k: float):
    from hailfem.fem import SolverSettings
    from hailfem.field.io import paper_field_s0
    from hailfem.run.specs import field_stone_specs
    from hailfem.stone.spec import StoneModel

    scatter = study_module("mesh_scatter")
    classes = study_module("field_convergence").CLASSES
    for rule, kw in RULES.items():
        model = StoneModel(settings=SolverSettings.of(**kw))
        for i, sp in enumerate(field_stone_specs(paper_field_s0(), model)):
            yield (f"S0 stone {i}: {sp.g1 * 1e3:.1f} mm", rule), sp
        for name, c in classes.items():
            yield (name, rule), scatter._spec(c, k, **kw)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--k", type=float, default=20.0)
    a = ap.parse_args(argv)
    tip = study_module("tippmann2013")
    specs = dict(_stones(a.k))
    with tip.Runs(a.workers) as runs:
        done = runs(specs)
    names = list(dict.fromkeys(n for n, _ in specs))
    out, rows = {}, []
    for n in names:
        (md, rd), (mf, rf) = done[(n, "default")], done[(n, "forecast")]
        same = bool(np.array_equal(rd.force, rf.force))
        row = {
            "identical_force_history": same,
            "simulated_ms": [rd.impact.simulated_time_ms, rf.impact.simulated_time_ms],
            "end_reason": [rd.impact.end_reason, rf.impact.end_reason],
            "impulse_change": rf.impact.impulse_Ns / rd.impact.impulse_Ns - 1.0,
            "filtered_peak_change": mf["peak_filtered_kN"] / md["peak_filtered_kN"] - 1.0,
            "mean50us_peak_change": mf["peak_mean50us_kN"] / md["peak_mean50us_kN"] - 1.0,
        }
        out[n] = row
        rows.append(
            [
                n,
                "yes" if same else "no",
                f"{row['simulated_ms'][0]:.3f} / {row['simulated_ms'][1]:.3f}",
                f"{row['end_reason'][0]} / {row['end_reason'][1]}",
                f"{row['impulse_change']:+.4%}",
                f"{row['filtered_peak_change']:+.2%}",
                f"{row['mean50us_peak_change']:+.2%}",
            ]
        )
    lines = [
        "# What the forecast as the default end rule would change",
        "",
        f"`python validation/end_of_load/switch_scope.py --k {a.k:g}`: the paper's S0 stones "
        "(the default scene) and the nine field_convergence classes (one mesh, k = "
        f"{a.k:g}) under the default end rule and `--end-rule forecast`; changes are the "
        "forecast's against the default's.",
        "",
        markdown_table(
            [
                "stone",
                "same force history to the bit",
                "simulated ms (default / forecast)",
                "ended by (default / forecast)",
                "impulse",
                "filtered peak",
                "50 us-mean peak",
            ],
            rows,
        ),
    ]
    write_results(HERE, out, "\n".join(lines) + "\n", stem="switch_scope")
    print("\n".join(lines))
    return out


if __name__ == "__main__":
    main()
