"""The paper's S0 field at the default distortion floor and at the converged one: what the
floor does to the main job's loads, and what the converged floor costs it.

All six S0 stones are fast (100 m/s) and flat (g2/g1 0.03-0.47), the class whose 50 us
mean depends most on the floor (``run.py``).  One mesh per stone (the default k = 20), so
a stone's difference carries its one-run scatter (a few per cent, ``validation/mesh_scatter``);
the mean over the six is the field's.  A diagnosis beside ``run.py``, not a check.

    python validation/time_step/s0.py [--floor 0.3] [--workers 2]

(``s0.md``; another floor writes ``s0_floor<F>.md``, e.g. 0.5, whose paired means are within
5 % of the converged floor on every class of ``run.py``, S0 stone 0 at -4.9 % +- 0.8 %;
``run.py``'s own choice, which also counts two standard errors, is 0.4.)
"""

from __future__ import annotations

import argparse
from pathlib import Path

HERE = Path(__file__).resolve().parent
PEAKS = {"filtered": "peak_filtered_kN", "50 us mean": "peak_mean50us_kN"}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--floor", type=float, default=0.3, help="the converged floor (0.3)")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    from hailfem.fem import SolverSettings
    from hailfem.field.io import paper_field_s0
    from hailfem.run.specs import field_stone_specs
    from hailfem.stone.spec import StoneModel
    from hailfem.validation import markdown_table, study_module, write_results

    case = study_module("time_step")
    tip = case.tippmann()
    field = paper_field_s0()
    models = {
        "default": StoneModel(),
        f"floor {a.floor:g}": StoneModel(settings=SolverSettings.of(distortion_erosion=a.floor)),
    }
    specs = {
        (m, i): sp
        for m, model in models.items()
        for i, sp in enumerate(field_stone_specs(field, model))
    }
    with tip.Runs(a.workers) as runs:
        done = runs(specs)
    stones = {m: [case.metrics_of(done[(m, i)][1]) for i in range(6)] for m in models}
    lower = f"floor {a.floor:g}"
    res = {
        "field": "S0",
        "floor": a.floor,
        "stones": {m: [{k: s[k] for k in case.KEEP} for s in ms] for m, ms in stones.items()},
        "difference": {
            label: case.paired([s[key] for s in stones["default"]], [s[key] for s in stones[lower]])
            for label, key in PEAKS.items()
        },
        "element_cycles_ratio": float(
            sum(s["element_cycles"] for s in stones[lower])
            / sum(s["element_cycles"] for s in stones["default"])
        ),
    }
    rows = [
        [i, f"{field.g1[i] * 1e3:.1f}"]
        + [f"{stones[m][i][key]:.3f}" for key in PEAKS.values() for m in models]
        for i in range(6)
    ]
    text = (
        f"# S0 at the default distortion floor (0.7) and at {a.floor:g}\n\n"
        f"`python validation/time_step/s0.py --floor {a.floor:g}`: the six stones at k = 20, "
        "one mesh each. The default against the lower floor, mean over the stones of the "
        "per-stone ratio minus 1: "
        + "; ".join(
            f"{label} {d['mean']:+.1%} +- {d['se']:.1%}" for label, d in res["difference"].items()
        )
        + f". Element-cycles of the whole field at {a.floor:g} over the default's: "
        f"{res['element_cycles_ratio']:.2f}.\n\n"
        + markdown_table(
            ["stone", "g1 mm"] + [f"{label} kN, {m}" for label in PEAKS for m in models],
            rows,
        )
    )
    # the converged floor's pair is s0.json/md; any other floor writes its own beside it
    write_results(HERE, res, text, stem="s0" if a.floor == 0.3 else f"s0_floor{a.floor:g}")
    print(text)
    return res


if __name__ == "__main__":
    main()
