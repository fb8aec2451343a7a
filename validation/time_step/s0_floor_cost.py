"""What a lower distortion floor costs the main job: S0 end to end from empty caches at the
default floor (0.7), at 0.5 and at 0.4, beside adc9e0f's default, in one run.

The floors are the candidates of ``run.py`` that keep every class within 5 % of the
converged floor (0.5 on the paired means, 0.4 also with two standard errors); adc9e0f is
issue 17's cost reference (``validation/field_S0_speed``).  Each variant is ``hailfem field
run`` in a fresh process from empty mesh and stone caches, alternating over ``--repeats``
rounds after one warm-up each (numba's compile cache); the best of the rounds counts.  A
diagnosis for issue 17 (the floor's price), not a check.

    python validation/time_step/s0_floor_cost.py [--repeats 2] [--floors 0.5 0.4]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from hailfem.validation import cpu_name, markdown_table, study_module, write_results

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--floors", type=float, nargs="*", default=[0.5, 0.4])
    a = ap.parse_args(argv)
    speed = study_module("field_S0_speed")
    cmd = [sys.executable, "-m", "hailfem", "field", "run", "--no-progress"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base_dir = tmp / "baseline"
        base_dir.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", speed.BASELINE], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(base_dir)], input=archive, check=True)
        variants = {speed.BASELINE: (base_dir, [])}
        variants["default (0.7)"] = (None, [])
        variants.update(
            {f"floor {f:g}": (None, ["--distortion-erosion", f"{f:g}"]) for f in a.floors}
        )

        def cold(name: str, tag: str) -> tuple[float, float]:
            """Wall time (s) and the field history's peak (kN) of one cold run."""
            where, options = variants[name]
            env = {**os.environ, "HAILFEM_CACHE": str(tmp / f"cache-{tag}")}
            if where is not None:
                env["PYTHONPATH"] = str(where)
            out = tmp / f"out-{tag}"
            wall = speed.timed([*cmd, "--out", str(out), *options], env, where)
            summary = json.loads((out / "summary.json").read_text())
            return wall, float(summary["field_history_peak_kN"])

        names = list(variants)
        for i, name in enumerate(names):
            cold(name, f"warm{i}")
        runs = {name: [] for name in names}
        for r in range(a.repeats):
            for i, name in enumerate(names):
                runs[name].append(cold(name, f"{r}-{i}"))
    best = {name: min(w for w, _ in rs) for name, rs in runs.items()}
    res = {
        "baseline_commit": speed.BASELINE,
        "cpu": cpu_name(),
        "runs": {
            name: [{"wall_s": w, "field_history_peak_kN": p} for w, p in rs]
            for name, rs in runs.items()
        },
        "best_wall_s": best,
        "over_baseline": {name: best[name] / best[speed.BASELINE] for name in names},
    }
    rows = [
        [
            name,
            f"{best[name]:.2f}",
            " / ".join(f"{w:.2f}" for w, _ in runs[name]),
            f"{res['over_baseline'][name]:.2f}",
            f"{runs[name][0][1]:.3f}",
        ]
        for name in names
    ]
    text = (
        "# What the distortion floor costs S0 end to end\n\n"
        f"`python validation/time_step/s0_floor_cost.py --repeats {a.repeats}` on "
        f"{res['cpu']}: `hailfem field run` from empty caches, alternating, best of "
        f"{a.repeats} rounds.  A shared 2-core machine: compare the ratios, measured in one "
        "run.\n\n"
        + markdown_table(
            ["variant", "best wall s", "rounds s", f"over {speed.BASELINE}", "field peak kN"], rows
        )
    )
    write_results(HERE, res, text, stem="s0_floor_cost")
    print(text)
    return res


if __name__ == "__main__":
    main()
