"""Code equivalence: do this code and a baseline commit give the same force histories?

For the Tippmann ball (quarter model, k = 20) under every failure treatment and for the
paper's field S0, both codes run in fresh processes on the same committed meshes and the
force histories are compared: bit for bit, or by their largest difference.  Twice: as
built (fast math with FMA contraction: the compiler may fuse a*b + c differently when the
code around it changes, a round-off difference) and with contraction switched off in both
copies (exact IEEE arithmetic: a refactor that keeps every operation must then be bit
identical).

    python validation/code_equivalence/run.py [--quick] [--baseline COMMIT] [--new COMMIT]

Both codes run from git worktrees of their commits (``--new`` defaults to HEAD), so the
working tree can change while it runs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
BASELINE = "adc9e0f"  # main before the solver-core refactor (issue 8)

TREATMENTS = {
    "erode, instantaneous": {"failure": "erode", "failure_delay": 0.0},
    "erode, 3 us": {"failure": "erode", "failure_delay": 3e-6},
    "fail, 3 us": {"failure": "fail", "failure_delay": 3e-6},
    "none": {"failure": "none"},
    "penalty contact": {"contact": "penalty"},
    "element pressure": {"volumetric": "element", "failure_delay": 0.0},
}


def issue8_physics(kw: dict) -> dict:
    """This code's options for what ``kw`` meant in adc9e0f.

    adc9e0f's defaults were issue 8's (erosion after 3 us of tension on the nodal-averaged
    pressure, distortion erosion at 0.2); this code's differ (crushed ice; the element's own
    pressure), so the same keywords alone would run other physics here."""
    from hailfem.validation import ISSUE8_EROSION

    failure = kw.get("failure", ISSUE8_EROSION["failure"])
    out = {"failure": failure, "distortion_erosion": ISSUE8_EROSION["distortion_erosion"]}
    if failure in ("erode", "fail"):
        out["failure_delay"] = ISSUE8_EROSION["failure_delay"]
        out["tension_measure"] = ISSUE8_EROSION["tension_measure"]
    return {**out, **kw}


NOT_LIKE_FOR_LIKE = (
    "The penalty contact was reformulated after adc9e0f (79648dd, issue 9: stiffness from the "
    "current step, kappa 0.05 -> 0.5, the damper only while a node approaches, debris landing "
    "plastically), so no options of this code give adc9e0f's; it is compared against c737f9e "
    "in validation/paper_scene_equivalence"
)

# runs in a fresh process; works with both APIs (before and after the refactor)
_RUNNER = r"""
import json, sys, tempfile
import numpy as np
what, kw, k, out = sys.argv[1], json.loads(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
from hailfem.fem import SolverSettings
import hailfem.stone as st
new = hasattr(st, "stone_spec")
settings = SolverSettings.of(**kw) if new else SolverSettings(**kw)
res = {}
if what == "tippmann":
    if new:
        spec = st.stone_spec(0.0508, speed=60.6, size_factor=k, symmetry="quarter",
                             settings=settings)
    else:
        spec = st.StoneSpec(g1=0.0508, speed=60.6, size_factor=k, symmetry="quarter",
                            settings=settings)
    r = st.simulate_stone(spec)
    res["raw"], res["mean1us"], res["filtered"] = (r.impact.force_raw, r.impact.force,
                                                   r.impact.force_filtered)
else:
    from hailfem.field import paper_field_s0
    f = paper_field_s0()
    with tempfile.TemporaryDirectory() as d:
        if new:
            from hailfem.jobs import Runner
            from hailfem.stone import MeshOptions, StoneModel
            model = StoneModel(mesh=MeshOptions(size_factor=k), settings=settings)
            run = Runner(executor="serial", store=d, progress=False).run([f], model)[0]
        else:
            from hailfem.run import ResultStore, SerialExecutor, run_field
            run = run_field(f, st.StoneSpec(g1=0.01, size_factor=k, settings=settings),
                            SerialExecutor(), ResultStore(d), progress=False)
        for i, key in enumerate(run.keys):
            res[f"stone{i}"] = run.records[key].force
            res[f"stone{i}_filtered"] = run.records[key].filtered
np.savez(out, **res)
"""


def _copy_without_contraction(src: Path, dst: Path) -> Path:
    from hailfem.validation import copy_code

    copy_code(src, dst)
    tet = dst / "hailfem" / "fem" / "tet.py"
    text = tet.read_text()
    patched = text.replace('"contract", ', "")
    assert patched != text, "no 'contract' fast-math flag to remove"
    tet.write_text(patched)
    return dst


def _run(checkout: Path, what: str, kw: dict, k: float, out: Path) -> dict:
    env = {
        **os.environ,
        "PYTHONPATH": str(checkout),
        "NUMBA_NUM_THREADS": "1",
        "HAILFEM_CACHE": str(out.parent / f"cache-{checkout.name}"),
    }
    subprocess.run(
        [sys.executable, "-c", _RUNNER, what, json.dumps(kw), str(k), str(out)],
        capture_output=True,
        text=True,
        env=env,
        cwd=checkout,
        check=True,
    )
    with np.load(out) as z:
        return {name: z[name] for name in z.files}


def _compare(a: dict, b: dict) -> dict:
    out = {"bit_identical": all(a[k].shape == b[k].shape and np.array_equal(a[k], b[k]) for k in a)}
    for k in a:
        if k.endswith("filtered"):
            pa, pb = float(a[k].max()), float(b[k].max())
            out.setdefault("peak_relative_difference", {})[k] = pa / pb - 1 if pb else 0.0
        elif k != "raw":
            n = min(a[k].size, b[k].size)
            scale = max(float(np.abs(b[k]).max()), 1e-300)
            out.setdefault("history_max_difference_over_peak", {})[k] = float(
                np.abs(a[k][:n] - b[k][:n]).max() / scale
            )
            out.setdefault("samples", {})[k] = [int(a[k].size), int(b[k].size)]
    return out


def _short(commit: str, n: int = 12) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", f"--short={n}", commit],
        capture_output=True,
        text=True,
    ).stdout.strip()


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two treatments, k = 8")
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--new", default="HEAD", help="commit to check (default HEAD)")
    ap.add_argument(
        "--out", default=str(HERE), help="folder for results.json and report.md (default here)"
    )
    ap.add_argument(
        "--restamp", action="store_true", help="add scope, kind and reason to stored checks"
    )
    a = ap.parse_args(argv)
    where_to = Path(a.out)
    where_to.mkdir(parents=True, exist_ok=True)
    treatments = dict(TREATMENTS)
    if a.baseline != BASELINE:  # both codes have the crushed-ice default of issue 9
        treatments = {
            "crush (default)": {},
            **{
                n: {"failure": "erode", **kw} if "failure" not in kw and "contact" not in kw else kw
                for n, kw in treatments.items()
            },
        }
    from hailfem.validation import Check, finish, markdown_table, restamp, version_in

    # against adc9e0f the options are its physics, spelled out for this code
    new_options = issue8_physics if a.baseline == BASELINE else dict
    not_compared = {}
    if a.baseline == BASELINE:
        not_compared["penalty contact"] = NOT_LIKE_FOR_LIKE
        treatments.pop("penalty contact")

    check = Check(
        where_to.name,
        scope="solver",
        kind="target",
        reason="a change that leaves the physics alone must execute the same floating-point "
        "operations: with FMA contraction off in both codes the histories are identical to the "
        "bit (contraction lets the compiler fuse operations differently in each build)",
    )
    if a.restamp:
        return restamp(where_to, check, "scope, kind and reason added by --restamp; not rerun")
    cases = (
        [("tippmann", n, TREATMENTS[n]) for n in ("erode, 3 us", "none")]
        if a.quick
        else [("tippmann", n, kw) for n, kw in treatments.items()] + [("S0", "default", {})]
    )
    k = 8 if a.quick else 20
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base, new_tree = tmp / "baseline", tmp / "new"
        for where, commit in ((base, a.baseline), (new_tree, a.new)):
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(where), commit],
                capture_output=True,
                check=True,
            )
        try:
            # what is measured is the worktree of --new, not this checkout
            check.provenance = {
                **check.provenance,
                "solver_source": version_in(new_tree),
                "git_head": _short(a.new),
                "uncommitted_code_changes": False,
                "measured": "a git worktree of git_head",
            }
            exact_new = _copy_without_contraction(new_tree, tmp / "exact-new")
            exact_base = _copy_without_contraction(base, tmp / "exact-base")
            for what, name, kw in cases:
                row = {}
                for mode, (new, old) in {
                    "as built": (new_tree, base),
                    "no FMA contraction": (exact_new, exact_base),
                }.items():
                    ra = _run(new, what, new_options(kw), k, tmp / f"{what}-new.npz")
                    rb = _run(old, what, kw, k, tmp / f"{what}-old.npz")
                    row[mode] = _compare(ra, rb)
                results[f"{what}: {name}"] = row
                check(
                    f"{what} {name}: bit identical without FMA contraction",
                    row["no FMA contraction"]["bit_identical"],
                    row["no FMA contraction"]["bit_identical"],
                    "exact",
                )
                print(f"{what} {name}: {json.dumps(row)[:300]}", flush=True)
        finally:
            for where in (base, new_tree):
                subprocess.run(
                    ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(where)],
                    capture_output=True,
                )
    new_commit = _short(a.new, 7)
    out = {
        "baseline_commit": a.baseline,
        "new_commit": new_commit,
        "k": k,
        "cases": results,
        "not_compared": not_compared,
    }
    if not a.quick:
        rows = []
        for name, row in results.items():
            b = row["as built"]
            rows.append(
                [
                    name,
                    "yes" if row["no FMA contraction"]["bit_identical"] else "NO",
                    "yes" if b["bit_identical"] else "no",
                    max(b.get("history_max_difference_over_peak", {"": 0.0}).values()),
                    max(abs(v) for v in b.get("peak_relative_difference", {"": 0.0}).values()),
                ]
            )
        report = (
            f"# Code equivalence: {new_commit} against {a.baseline}\n\nk = {k}; 1 us bin-mean "
            "force histories "
            "and filtered peaks (butter4-50kHz) of this code against the baseline, run in "
            "fresh processes on the same meshes.\n\n"
            + markdown_table(
                [
                    "case",
                    "bit identical, no FMA contraction",
                    "bit identical as built",
                    "largest history difference / peak, as built",
                    "largest filtered-peak difference, as built",
                ],
                rows,
            )
            + "".join(f"\n\nNot compared: {n}. {why}" for n, why in not_compared.items())
        )
        return finish(where_to, out, report, check)
    check.assert_all()
    return out


if __name__ == "__main__":
    from hailfem.validation import script_main

    script_main(main)
