"""The real storm's stones at the default mesh (k = 20): what each end rule costs there.

`run.py` checks both rules against runs followed to the time limit at k = 6; at k = 20 one
run to the limit costs up to 17 min, so here each of the five stones runs with each rule
once (2 workers, one stone per core, as a study runs them) and the forecast's impulse is
compared with the default's.  Where the default runs to the time limit, that is the run
that follows the pile.  The mean solver time per stone projects the real storm's
1000-field study at k = 20 (its 322 FE stones, ``validation/surrogate_study``) beside the
projection made from the default.

    python validation/end_of_load/k20.py
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor
from functools import cache
from pathlib import Path

from hailfem.validation import markdown_table, write_results

HERE = Path(__file__).resolve().parent
K = 20.0
SURROGATE_FE_STONES = 322  # validation/surrogate_study, C: the real storm's FE stones at k = 6


@cache
def _case():
    from hailfem.validation import study_module

    return study_module("end_of_load"), study_module("mesh_scatter").REAL_STORM


def _one(task: tuple[str, str]) -> tuple[str, str, dict]:
    name, mode = task
    eol, storm = _case()
    return name, mode, eol._run(storm[name], K, mode)


def main(argv=None) -> dict:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--forecast-only",
        action="store_true",
        help="rerun only the forecast's runs, keeping the stored default runs (valid while "
        "only hailfem/fem/free_flight.py changed: the default never calls it)",
    )
    a = ap.parse_args(argv)
    _, storm = _case()
    modes = ("forecast",) if a.forecast_only else ("forecast", "default")
    tasks = [(n, m) for n in storm for m in modes]
    t0 = time.perf_counter()
    out: dict = {n: {} for n in storm}
    if a.forecast_only:
        stored = json.loads((HERE / "k20.json").read_text(encoding="utf-8"))
        out = {n: {"default": stored["stones"][n]["default"]} for n in storm}
    with ProcessPoolExecutor(2) as pool:
        for name, mode, row in pool.map(_one, tasks):
            out[name][mode] = row
            print(name, mode, row["solver_s"], row["simulated_ms"], row["end_reason"], flush=True)
    wall = time.perf_counter() - t0
    if a.forecast_only:
        wall = stored["wall_time_s"]
    rows = []
    for name, r in out.items():
        d, f = r["default"], r["forecast"]
        rows.append(
            [
                name,
                f"{d['last_strike_ms']:.3f}",
                f"{d['simulated_ms']:.3f} / {f['simulated_ms']:.3f}",
                f"{d['solver_s']:.1f} / {f['solver_s']:.1f}",
                f"{f['impulse_Ns'] / d['impulse_Ns'] - 1:+.4%}",
                f"{f['peak_filtered_kN'] / d['peak_filtered_kN'] - 1:+.1e}",
                d["end_reason"],
                f["end_reason"],
            ]
        )
    mean = {
        m: sum(r[m]["solver_s"] for r in out.values()) / len(out) for m in ("default", "forecast")
    }
    projection = {m: mean[m] * SURROGATE_FE_STONES / 2 / 3600 for m in mean}
    report = (
        "# The real storm's stones at k = 20 under both end rules\n\n"
        "`python validation/end_of_load/k20.py`: each stone once per rule on its k = 20 mesh, "
        f"2 workers; {wall:.0f} s in all"
        + (
            "; the forecast's runs rerun after hailfem/fem/free_flight.py changed"
            if a.forecast_only
            else ""
        )
        + ".\n\n"
        + markdown_table(
            [
                "stone",
                "last strike ms (default)",
                "simulated ms (default / forecast)",
                "solver s (default / forecast)",
                "impulse, forecast against default",
                "filtered peak, forecast against default",
                "default ended by",
                "forecast ended by",
            ],
            rows,
        )
        + f"\n\nMean solver time per stone: default {mean['default']:.0f} s, forecast "
        f"{mean['forecast']:.0f} s. The real storm's {SURROGATE_FE_STONES} FE stones at that "
        f"mean on 2 cores: default {projection['default']:.1f} h, forecast "
        f"{projection['forecast']:.1f} h (five stones, not a sample of the study's).\n"
    )
    res = {
        "size_factor": K,
        "stones": out,
        "mean_solver_s": mean,
        "projected_study_h": projection,
        "wall_time_s": wall,
    }
    if a.forecast_only:
        res["forecast_rerun"] = {
            "why": "hailfem/fem/free_flight.py changed after the full run (pieces joined "
            "through faces, not nodes; a sample turns a piece by at most 0.05 rad; guards "
            "against non-finite and endless forecasts), and hailfem/fem/settings.py only "
            "gained input checks and help text; the "
            "default runs never call it and are kept",
            "wall_time_s": time.perf_counter() - t0,
        }
    write_results(HERE, res, report, stem="k20")
    print(report)
    return res


if __name__ == "__main__":
    main()
