"""The paper's S0 field (six stones, 8.8-15.5 mm, 100 m/s, k = 20) end to end on this machine.

Timings of ``hailfem field run`` in fresh processes with the default options (process pool over
all cores): cold (empty mesh and stone caches), meshes cached (empty stone store, as for a new
set of solver options), and everything cached; and, alternating with the default in the same
run, the issue-8 default (erosion after 3 us, nodal tension, distortion erosion at 0.2) from
empty caches, so that the crushed-ice default's cost is a ratio measured in one run; and the
code before the core refactor (adc9e0f, a ``git archive`` copy) with its own default, so that
issue 17's target (at most 0.75 x its time) is a ratio measured in the same run.  Numba's
compile cache is warmed first by one run of each (reported, not compared).  Design target:
under 30 s cold on 2 cores.

A newcomer's first S0 (issue 17 item 6): a copy of this checkout without any compiled kernel,
``hailfem compile`` (the step setup runs), then ``field run`` from empty caches; and the same
first run without that step, compilation included.

    python validation/field_S0_speed/run.py [--repeats 2] [--baseline COMMIT]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hailfem.validation import (
    ISSUE8_EROSION,
    Check,
    copy_code,
    cpu_name,
    finish,
    recheck,
    script_main,
)

HERE = Path(__file__).resolve().parent
ISSUE8_DEFAULT = [  # the same options as command-line flags (the delay in us)
    "--failure",
    ISSUE8_EROSION["failure"],
    "--failure-delay",
    f"{ISSUE8_EROSION['failure_delay'] * 1e6:g}",
    "--tension-measure",
    ISSUE8_EROSION["tension_measure"],
    "--distortion-erosion",
    f"{ISSUE8_EROSION['distortion_erosion']:g}",
]


def timed(cmd, env, cwd: Path | None = None) -> float:
    """Wall time of ``cmd``.  A copy of the code runs with ``cwd`` inside it: ``python -m``
    puts the working directory first on the path, so from this checkout's root it would
    import this checkout's hailfem whatever PYTHONPATH says."""
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, cwd=cwd)
    return time.perf_counter() - t


BASELINE = "adc9e0f"  # main before the solver-core refactor (issue 8)
BASELINE_TARGET = 0.75  # issue 17: S0 end to end at most 0.75 x the baseline's, in one run
# issue 8: "the default S0 main job from an empty cache no slower than today (11-15 s on 2
# cores)"; issue 5: under 30 s
ISSUE8_BOUND_S = 15.0
NEWCOMER_TARGET_S = 25.0  # issue 17 item 6: a newcomer's first S0 after setup
ROOT = HERE.parents[1]


def newcomer(tmp: Path, compile_first: bool) -> dict:
    """A newcomer's first S0: this checkout copied without numba's kernel cache (it lives in
    ``__pycache__`` beside the sources), optionally setup's ``hailfem compile``, then ``field
    run`` from empty mesh and stone caches; wall times (s)."""
    tag = "after-setup" if compile_first else "no-compile-step"
    copy = copy_code(ROOT, tmp / f"newcomer-{tag}")
    env = {**os.environ, "PYTHONPATH": str(copy), "HAILFEM_CACHE": str(tmp / f"cache-{tag}")}
    out = {}
    if compile_first:
        out["compile_step_s"] = timed([sys.executable, "-m", "hailfem", "compile"], env, copy)
    out["first_S0_s"] = timed(
        [
            sys.executable,
            "-m",
            "hailfem",
            "field",
            "run",
            "--no-progress",
            "--out",
            str(copy / "S0"),
        ],
        env,
        copy,
    )
    return out


def evaluate(res: dict, check: Check) -> None:
    """The S0 timing targets from the stored timings (``--recheck``)."""
    if res.get("baseline_cold_runs_s"):
        ratio = min(res["cold_runs_s"]) / min(res["baseline_cold_runs_s"])
        check(
            f"S0 end to end from empty caches against {res['baseline_commit']}, same run",
            ratio <= BASELINE_TARGET,
            f"{ratio:.2f}x ({min(res['cold_runs_s']):.1f} vs "
            f"{min(res['baseline_cold_runs_s']):.1f} s)",
            f"<= {BASELINE_TARGET:g}x",
            reason="issue 17's target: the crushed-ice default end to end at three quarters of "
            "the time of the code before the refactor, measured side by side",
        )
    check(
        "S0 end to end from empty caches, default, 2 cores",
        res["cold_s"] < res["target_s"],
        f"{res['cold_s']:.1f} s",
        f"< {res['target_s']:g} s",
        reason="issue 5's design target for the paper's main job on a 2-core machine",
    )
    for name, runs in (
        ("the default", res["cold_runs_s"]),
        ("the issue-8 default (erosion after 3 us)", res["issue8_default_cold_runs_s"]),
    ):
        check(
            f"S0 end to end from empty caches, {name}: no slower than before issue 8",
            min(runs) <= ISSUE8_BOUND_S,
            f"{min(runs):.1f} s",
            f"<= {ISSUE8_BOUND_S:g} s",
            reason="issue 8: no slower than the 11-15 s the main job took before the refactor, "
            "on 2 cores",
        )
    first = res.get("newcomer")
    if first:
        after, none = first["after_setup"], first["without_the_compile_step"]
        check(
            "a newcomer's first S0 after setup, from empty caches",
            after["first_S0_s"] <= NEWCOMER_TARGET_S,
            f"{after['first_S0_s']:.1f} s (setup's compile step {after['compile_step_s']:.1f} s; "
            f"the first S0 without that step, compiling: {none['first_S0_s']:.1f} s)",
            f"<= {NEWCOMER_TARGET_S:g} s",
            reason="issue 17 item 6: setup compiles the default's kernels (hailfem compile) so "
            "that the first run loads them; its own time is reported beside",
        )


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--recheck", action="store_true", help="evaluate the stored timings")
    ap.add_argument("--baseline", default=BASELINE, help="commit to compare with")
    a = ap.parse_args(argv)
    check = Check("field_S0_speed", scope="speed", kind="target")
    if a.recheck:
        return recheck(HERE, check, evaluate)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = [sys.executable, "-m", "hailfem", "field", "run", "--no-progress"]

        def cold(tag: str, options: list[str]) -> float:
            env = {**os.environ, "HAILFEM_CACHE": str(tmp / f"cache-{tag}")}
            return timed(base + ["--out", str(tmp / tag), *options], env)

        base_dir = tmp / "baseline"
        base_dir.mkdir()
        archive = subprocess.run(
            ["git", "-C", str(HERE.parents[1]), "archive", a.baseline],
            check=True,
            capture_output=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(base_dir)], input=archive, check=True)

        def cold_base(tag: str) -> float:
            env = {
                **os.environ,
                "HAILFEM_CACHE": str(tmp / f"cache-{tag}"),
                "PYTHONPATH": str(base_dir),
            }
            return timed(base + ["--out", str(tmp / tag)], env, base_dir)

        warm_up = {
            "default": cold("warm-default", []),
            "issue8": cold("warm-8", ISSUE8_DEFAULT),
            a.baseline: cold_base("warm-base"),
        }
        default_cold, issue8_cold, base_cold = [], [], []
        for i in range(a.repeats):
            default_cold.append(cold(f"d{i}", []))
            issue8_cold.append(cold(f"e{i}", ISSUE8_DEFAULT))
            base_cold.append(cold_base(f"b{i}"))
        env = {**os.environ, "HAILFEM_CACHE": str(tmp / "cache-d0")}
        meshes = timed(base + ["--out", str(tmp / "b"), "--store", str(tmp / "other")], env)
        cached = timed(base + ["--out", str(tmp / "c")], env)
        summary = json.loads((tmp / "d0" / "summary.json").read_text())
        first = {
            "after_setup": newcomer(tmp, True),
            "without_the_compile_step": newcomer(tmp, False),
        }
    res = {
        "cold_s": min(default_cold),
        "cold_runs_s": default_cold,
        "meshes_cached_s": meshes,
        "all_cached_s": cached,
        "issue8_default_cold_runs_s": issue8_cold,
        "baseline_commit": a.baseline,
        "baseline_cold_runs_s": base_cold,
        "default_over_issue8_default": min(default_cold) / min(issue8_cold),
        "first_runs_s (numba compile cache warming)": warm_up,
        "cores": os.cpu_count(),
        "cpu": cpu_name(),
        "stones": summary["n_stones"],
        "elements": [s["n_elements"] for s in summary["stones"]],
        "symmetry": [s["symmetry"] for s in summary["stones"]],
        "peak_force_kN": summary["peak_force_kN"][summary["filter"]],
        "filter": summary["filter"],
        "target_s": 30.0,
        "newcomer": first,
    }
    evaluate(res, check)
    print(
        f"S0 end to end on {os.cpu_count()} cores ({res['cpu']}): cold {res['cold_s']:.1f} s "
        f"(issue-8 default {min(issue8_cold):.1f} s, ratio "
        f"{res['default_over_issue8_default']:.2f}), meshes cached {meshes:.1f} s, all cached "
        f"{cached:.1f} s (target 30 s)"
    )
    return finish(HERE, res, None, check)


if __name__ == "__main__":
    script_main(main)
