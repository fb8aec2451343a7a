"""Diagnosis: does the crushed pile kept past the distortion floor converge where the
fields live?  ``run.py``'s nine classes and meshes (k = 14, 20, 28, 40) with the failure
model ``crush-plateau`` (an element at the floor stays as a compression-only plateau;
``validation/time_step`` holds it to the converged floor at k = 20), each k = 20 peak
against its own converged value by ``run.py``'s rule (Richardson of the three finest where
they converge with an order in its band, else k = 40), beside the default's from
``results.json``.  Writes ``plateau.md`` and ``plateau.json``; no checks (the default's are
``run.py``'s).

    python validation/field_convergence/plateau.py [--workers N] [--rerender]

``--rerender`` reads crush-plateau's runs back from ``plateau.json`` and sets them beside the
default's as ``results.json`` holds them now (after a rerun of ``run.py``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hailfem.validation import markdown_table, richardson, study_module, write_results

HERE = Path(__file__).resolve().parent
SETTINGS = {"failure": "crush-plateau"}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--rerender", action="store_true", help="crush-plateau's runs from plateau.json (no run)"
    )
    a = ap.parse_args(argv)
    from hailfem.fem import SolverSettings

    fc = study_module("field_convergence")
    if a.rerender:
        stored = json.loads((HERE / "plateau.json").read_text())["classes"]
        measured = {n: stored[n]["runs"] for n in fc.CLASSES}
    else:
        tip = study_module("tippmann2013")
        settings = SolverSettings.of(**SETTINGS)
        specs = {
            (n, k): fc._spec(fc.CLASSES[n], k, settings=settings) for n in fc.CLASSES for k in fc.KS
        }
        with tip.Runs(a.workers) as runs:
            done = runs(specs)
        keys = ("peak_filtered_kN", "peak_mean50us_kN", "steps", "n_elements", "wall_s")
        measured = {
            n: {str(k): {key: done[(n, k)][0][key] for key in keys} for k in fc.KS}
            for n in fc.CLASSES
        }
    default = json.loads((HERE / "results.json").read_text())
    res = {"settings": SETTINGS, "ks": list(fc.KS), "classes": {}}
    rows = []
    default_within = 0
    for n in fc.CLASSES:
        runs_of = measured[n]
        h = [1.0 / k for k in fc.KS]
        row = {
            "runs": runs_of,
            "estimates": {
                label: richardson(h, [runs_of[str(k)][key] for k in fc.KS])
                for label, key in fc.PEAKS.items()
            },
        }
        cells = [n]
        for label, key in fc.PEAKS.items():
            ref, against = fc._reference(res, row, label)
            err = runs_of["20"][key] / ref - 1.0
            d_row = default["classes"][n]
            d_ref, d_against = fc._reference(default, d_row, label)
            d_err = d_row["runs"]["20"][key] / d_ref - 1.0
            default_within += abs(d_err) <= fc.TARGET
            row.setdefault("k20_error", {})[label] = {"error": err, "against": against}
            cells += [f"{err:+.1%} ({against})", f"{d_err:+.1%}"]
        d_run = default["classes"][n]["runs"]["20"]
        cells.append(f"{runs_of['20']['steps'] / d_run['steps']:.2f}")
        res["classes"][n] = row
        rows.append(cells)
    within = sum(
        abs(r["k20_error"][label]["error"]) <= fc.TARGET
        for r in res["classes"].values()
        for label in fc.PEAKS
    )
    res["within_target"] = {"peaks": within, "of": 2 * len(fc.CLASSES), "target": fc.TARGET}
    res["default_within_target"] = default_within
    if a.rerender:
        res["rerendered"] = (
            "crush-plateau's runs read back from plateau.json (measured before results "
            "recorded their code); the default's from results.json as it stands"
        )
    report = (
        "# crush-plateau: convergence of the k = 20 peaks (diagnosis)\n\n"
        f"`python validation/field_convergence/plateau.py`: `{SETTINGS}` on `run.py`'s classes "
        f"and meshes (k = {', '.join(map(str, fc.KS))}); each k = 20 peak against its own "
        "converged value by `run.py`'s rule, beside the default's (`results.json`). "
        f"Within {fc.TARGET:.0%}: {within} of {2 * len(fc.CLASSES)} peaks (the default: "
        f"{default_within}).{' ' + res['rerendered'] + '.' if a.rerender else ''}\n\n"
        + markdown_table(
            [
                "class",
                "filtered, crush-plateau",
                "filtered, default",
                "50 us mean, crush-plateau",
                "50 us mean, default",
                "steps at k = 20 over the default's",
            ],
            rows,
        )
    )
    write_results(HERE, res, report, stem="plateau")
    print(report)
    return res


if __name__ == "__main__":
    main()
