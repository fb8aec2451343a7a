"""How far one run of a real-storm stone moves with its mesh, beside how far k moves it.

`run.py` compares one mesh per k.  Here the 23.7 mm stone (the cheapest at k = 28) runs on
several meshes of the same k (size factor k (1 + d), the first d of ``mesh_scatter``'s list
whose meshes differ), at k = 20 and k = 28, with ``run.py``'s settings: if the spread over
meshes at one k is as large as the change from k = 20 to the finest mesh, a single run's
5 % target asks more than the FE can say about that stone.

    python validation/real_storm_convergence/scatter.py
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from hailfem.validation import markdown_table, study_module, write_results

HERE = Path(__file__).resolve().parent
STONE = "real storm 23.7 mm, 5.5 + 20.5 m/s"
MESHES = {20: 4, 28: 3}  # k: how many meshes of it


def main() -> dict:
    case = study_module("real_storm_convergence")
    ms = study_module("mesh_scatter")
    stone = ms.REAL_STORM[STONE]
    t0 = time.perf_counter()
    ds = {
        k: ms.distinct_meshes(lambda d, k=k: case._spec(stone, k * (1 + d)), ms.CANDIDATE_DS, n)
        for k, n in MESHES.items()
    }
    specs = {(k, d): case._spec(stone, k * (1 + d)) for k in ds for d in ds[k]}
    with study_module("tippmann2013").Runs(2) as runs:
        done = runs(specs)
    out: dict = {"stone": STONE, "settings": case.SETTINGS, "by_k": {}}
    for k in ds:
        rows = {f"{d:+.3f}": done[(k, d)][0] for d in ds[k]}
        entry: dict = {"d": list(ds[k]), "runs": {}}
        for label, key in case.PEAKS.items():
            v = np.array([rows[d][key] for d in rows])
            entry[label] = {
                "values_kN": v.tolist(),
                "mean_kN": float(v.mean()),
                "std_over_mean": float(v.std(ddof=1) / v.mean()),
            }
        entry["runs"] = {
            d: {q: r[q] for q in ("steps", "n_elements", "wall_s")} for d, r in rows.items()
        }
        out["by_k"][str(k)] = entry
    finest = json.loads((HERE / "results.json").read_text(encoding="utf-8"))["stones"][STONE]
    k_max = max(finest["runs"], key=float)
    out["finest"] = {
        "k": float(k_max),
        **{q: finest["runs"][k_max][key] for q, key in case.PEAKS.items()},
    }
    out["wall_time_s"] = time.perf_counter() - t0
    rows = []
    for k, e in out["by_k"].items():
        for label in case.PEAKS:
            p = e[label]
            rows.append(
                [
                    k,
                    label,
                    len(p["values_kN"]),
                    ", ".join(f"{x:.4f}" for x in p["values_kN"]),
                    f"{p['mean_kN']:.4f}",
                    f"{p['std_over_mean']:.1%}",
                    f"{p['mean_kN'] / out['finest'][label] - 1:+.1%}",
                ]
            )
    report = (
        f"# {STONE}: its peak over meshes of one k\n\n"
        "`python validation/real_storm_convergence/scatter.py`: meshes of size factor k (1 + d) "
        f"(d: {out['by_k']['20']['d']} at k = 20, {out['by_k']['28']['d']} at k = 28); "
        f"{out['wall_time_s']:.0f} s on 2 workers. Against: the stone's finest mesh in "
        f"`run.py`, k = {out['finest']['k']:g}.\n\n"
        + markdown_table(
            [
                "k",
                "peak",
                "meshes",
                "peaks kN",
                "mean kN",
                "std / mean",
                f"mean against k = {out['finest']['k']:g}",
            ],
            rows,
        )
        + "\n"
    )
    write_results(HERE, out, report, stem="scatter")
    print(report)
    return out


if __name__ == "__main__":
    main()
