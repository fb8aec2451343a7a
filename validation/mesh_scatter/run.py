"""Mesh scatter: how far one run's peak sits from the same stone on another mesh of it.

A stone meshed at size factor k (1 + d) for d of a few tenths of a percent to 2 % is the
same stone at (nearly) the same resolution on a different mesh; sizes that close can also
give gmsh the very same mesh, so each mesh counts once, by its fingerprint.  Without
fracture the peak is a smooth function of the mesh and barely moves; with the crushed-ice
default, which elements crack first is decided element by element, and the peak moves.
That scatter is part of every single run's error against the converged value, and it is a
floor for a surrogate fitted to single FE runs: held out against single runs, no surrogate
can predict which mesh a stone happened to run on.

Each stone runs on six different meshes, the first six d of 0, +-0.2 %, +-0.4 %, +0.6 %,
+-1 %, +-1.5 %, +-2 % whose meshes differ:

* the nine classes of ``validation/field_convergence`` (g1 8-50.8 mm, 20-120 m/s, one
  oblique with friction) at the default k = 20; the target is issue 17's 5 % for one run,
  so two standard deviations of the scatter must lie within it;
* three of them (the Tippmann ball, the 12 mm sphere, S0's stone 0), which the default runs
  as half models (the spheres as quarter models before issue 17 item 5; all three models of
  the spheres are compared in ``validation/mirror_models``), also as the full model on six
  meshes of its own: issue 17's mirror against full within 5 %, in the means over meshes;
* the Tippmann ball and the 12 mm sphere without failure (``--failure none``): the control,
  which must stay within 1 % (what moves beyond that is fracture, not the perturbation);
* five stones of the real storm (Heymsfield 2020 fall speeds, 15 m/s wind, panel tilted
  30 deg: 1.3-5.5 m/s normal, 18-20 m/s along the panel, friction 0.1) at k = 6, the mesh
  its 1000-field surrogate study runs on in 10 min, and one of them at k = 20 on the meshes
  of d = 0, +-0.2 % (each run 3-11 min on one core), against issue 19's 5 % surrogate target.

    python validation/mesh_scatter/run.py [--quick] [--workers N]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from hailfem.validation import Check, finish, markdown_table, script_main, study_module

HERE = Path(__file__).resolve().parent

# d of k (1 + d), tried in turn until six give six different meshes: sizes a few tenths of a
# percent apart can give gmsh the very same mesh (the meshes' fingerprints tell)
CANDIDATE_DS = (0.0, 0.002, -0.002, 0.004, -0.004, 0.006, 0.01, -0.01, 0.015, -0.015, 0.02, -0.02)
N_MESHES = 6
QUICK_N_MESHES = 3
MIN_MESHES = 3  # fewer distinct meshes than this say nothing about a scatter
ONE_RUN_TARGET = 0.05  # issue 17: the default within 5 % on every field stone
SURROGATE_TARGET = 0.05  # issue 19: held-out RMS error of the surrogate
CONTROL_TOL = 0.01
PEAKS = {"filtered": "peak_filtered_kN", "50 us mean": "peak_mean50us_kN"}
CONTROLS = {
    "Tippmann ball 50.8 mm, 60.6 m/s, no failure": {"g1": 0.0508, "speed": 60.6},
    "sphere 12 mm, 100 m/s, no failure": {"g1": 0.012, "speed": 100.0},
}
# FE design stones of `hailfem study --fall-speed heymsfield2020 --wind 15 --panel-tilt 30
# -k 6 --surrogate --fields 1000 --surrogate-slow bound` (seed 0), from its stones.csv:
# g1, g2 mm, tilt deg, normal and tangential speed m/s, tangential angle deg
REAL_STORM = {
    "real storm 18.3 mm, 3.4 + 19.3 m/s": (18.3499, 3.7617, 39.4205, 3.42559, 19.29827, 166.4249),
    "real storm 21.0 mm, 4.5 + 19.9 m/s": (20.9765, 6.1694, 57.5804, 4.45011, 19.88978, 165.5779),
    "real storm 13.8 mm, 1.3 + 18.1 m/s": (13.8469, 4.6159, 65.4601, 1.29321, 18.06714, 99.2474),
    "real storm 23.7 mm, 5.5 + 20.5 m/s": (23.7101, 11.3749, 64.6029, 5.47224, 20.47991, 81.1557),
    "real storm 18.4 mm, 3.4 + 19.3 m/s": (18.3829, 5.9514, 67.1962, 3.43875, 19.30587, 20.2846),
}
# at k = 20 one such stone runs to its time limit in 10-11 min on one core: one stone, three
# meshes
REAL_STORM_K20 = ("real storm 18.3 mm, 3.4 + 19.3 m/s",)
REAL_STORM_K20_CANDIDATES = (0.0, 0.002, -0.002)
QUICK = {"classes": ["sphere 12 mm, 100 m/s"], "controls": ["sphere 12 mm, 100 m/s, no failure"]}
# classes the default runs as a mirror model, run again as the full model on six meshes
FULL_MODELS = (
    "Tippmann ball 50.8 mm, 60.6 m/s",
    "sphere 12 mm, 100 m/s",
    "S0 stone 0: 12.8 mm, g2 5 mm, tilt 81 deg, 100 m/s",
)


def _storm_case(stone) -> dict:
    g1, g2, tilt, vn, vt, angle = stone
    return {
        "g1": g1 * 1e-3,
        "g2": g2 * 1e-3,
        "tilt": math.radians(tilt),
        "speed": vn,
        "tangential_speed": vt,
        "tangential_angle": math.radians(angle),
    }


def _spec(case: dict, k: float, symmetry: str = "auto", **settings):
    from hailfem.fem import SolverSettings
    from hailfem.stone import stone_spec

    c = dict(case)
    return stone_spec(
        c.pop("g1"),
        size_factor=k,
        symmetry=symmetry,
        settings=SolverSettings.of(**settings),
        **c,
    )


def _ds(ds) -> str:
    return ", ".join(f"{d:+.1%}" for d in ds)


def distinct_meshes(spec_of, candidates, n: int) -> tuple[float, ...]:
    """The first ``n`` of ``candidates`` (d) whose specs ``spec_of(d)`` give different meshes."""
    from hailfem.mesh import mesh_stone
    from hailfem.surrogate.check import mesh_fingerprint

    seen, chosen = set(), []
    for d in candidates:
        fp = mesh_fingerprint(mesh_stone(spec_of(d).mesh_spec()))
        if fp not in seen:
            seen.add(fp)
            chosen.append(d)
        if len(chosen) == n:
            break
    return tuple(chosen)


def scatter(values) -> dict:
    """Mean, sample standard deviation over the mean and range of one peak's realisations."""
    v = np.asarray(values, dtype=float)
    return {
        "values": v.tolist(),
        "mean": float(v.mean()),
        "std_over_mean": float(v.std(ddof=1) / v.mean()),
        "range_over_mean": float(np.ptp(v) / v.mean()),
    }


def _distinct_check(check: Check, name: str, row: dict) -> None:
    check(
        f"{name}: different meshes at k = {row['size_factor']:g}",
        row["distinct_meshes"] >= MIN_MESHES,
        f"{row['distinct_meshes']} (d = {_ds(row['realisations_d'])})",
        f">= {MIN_MESHES}",
        reason="a scatter over fewer meshes says nothing; each counts once (by its "
        "fingerprint: sizes a few tenths of a percent apart can give the same mesh)",
        kind="conservation",
    )


def evaluate(res: dict, check: Check, targets: bool = True) -> None:
    """The checks; ``targets=False`` (the quick form) keeps the conservation checks only."""
    for group, k_label in (("classes", "default"), ("controls", "control")):
        for name, row in res[group].items():
            k = row["size_factor"]
            _distinct_check(check, name, row)
            for label, key in PEAKS.items():
                s = row[key]
                if k_label == "control":
                    check(
                        f"{name}: {label} peak over mesh realisations at k = {k:g}",
                        s["std_over_mean"] <= CONTROL_TOL,
                        f"{s['std_over_mean']:.2%} (range {s['range_over_mean']:.2%})",
                        f"std within {CONTROL_TOL:.0%}",
                        reason="the realisations change the element size by at most "
                        f"{max(abs(d) for d in row['realisations_d']):.1%}: without fracture "
                        "the peak, a smooth function of the mesh, must barely move; what moves "
                        "beyond this is the fracture's",
                        kind="conservation",
                        scope={"failure": "none"},
                    )
                    continue
                if not targets:
                    continue
                two_sigma = 2.0 * s["std_over_mean"]
                check(
                    f"{name}: {label} peak, two standard deviations over mesh realisations "
                    f"at k = {k:g}",
                    two_sigma <= ONE_RUN_TARGET,
                    f"{two_sigma:.1%} (std {s['std_over_mean']:.2%}, range "
                    f"{s['range_over_mean']:.1%}; mean {s['mean']:.3f} kN)",
                    f"within {ONE_RUN_TARGET:.0%}",
                    reason="issue 17's 5 % for one run: a single run can sit anywhere in this "
                    "scatter about the meshes' mean, so with two standard deviations above "
                    "5 % the target cannot hold for one run even with no bias",
                )
    extra = [(f"{n} (full model)", r) for n, r in res.get("full_models", {}).items()]
    extra += [(n, r) for g in res["real_storm"].values() for n, r in g.items()]
    for name, row in extra:
        _distinct_check(check, name, row)
    for name, full in res.get("full_models", {}).items():
        mirror = res["classes"][name]
        n = len(full["realisations_d"])
        for label, key in PEAKS.items():
            a, b = mirror[key], full[key]
            diff = a["mean"] / b["mean"] - 1.0
            # standard error of the difference of two means over n meshes each
            se = float(np.hypot(a["std_over_mean"], b["std_over_mean"]) / np.sqrt(n))
            check(
                f"{name}: {label} peak, mirror model against the full model (means over "
                f"{n} meshes each)",
                abs(diff) <= ONE_RUN_TARGET,
                f"{diff:+.1%} ({a['mean']:.3f} vs {b['mean']:.3f} kN; standard error {se:.1%})",
                f"within {ONE_RUN_TARGET:.0%}",
                reason="issue 17: the default's mirror and full models within 5 %; compared "
                "in the mean over meshes, since one run of each scatters by the table's std",
            )
            check(
                f"{name}: {label} peak, mirror model against the full model: no bias beyond "
                "three standard errors",
                abs(diff) <= 3.0 * se,
                f"{diff:+.1%} against 3 x {se:.1%}",
                "within 3 standard errors",
                reason="a mirror model is exact by symmetry on a mirrored mesh "
                "(tests/test_fem_symmetry_failure.py), but it allows only fracture that is "
                "symmetric too: a difference beyond the mesh scatter is the bias that costs",
            )
    coarse, fine = res["real_storm"].get("6", {}), res["real_storm"].get("20", {})
    for name in sorted(set(coarse) & set(fine)):
        a, b = coarse[name]["peak_filtered_kN"], fine[name]["peak_filtered_kN"]
        ratio = a["mean"] / b["mean"]
        check(
            f"{name}: filtered peak at k = 6 against k = 20 (means over meshes)",
            abs(ratio - 1.0) <= ONE_RUN_TARGET,
            f"{ratio - 1:+.0%} ({a['mean']:.3f} vs {b['mean']:.3f} kN)",
            f"within {ONE_RUN_TARGET:.0%}",
            reason="k = 6 is the mesh on which the real storm's 1000-field surrogate study runs "
            "in minutes: its loads mean something only if they are the default mesh's",
            scope="surrogate",
        )
    for k_key, rows in res["real_storm"].items():
        stds = [row["peak_filtered_kN"]["std_over_mean"] for row in rows.values()]
        if not stds:
            continue
        rms = float(np.sqrt(np.mean(np.square(stds))))
        check(
            f"real storm at k = {k_key}: filtered peak scatter over mesh realisations (RMS "
            f"over {len(stds)} stones) against the surrogate's target",
            rms <= SURROGATE_TARGET,
            f"{rms:.1%} (per stone {', '.join(f'{s:.1%}' for s in stds)})",
            f"within {SURROGATE_TARGET:.0%}",
            reason="issue 19's 5 % RMS is measured against single FE runs held out: it cannot "
            "be met where those runs scatter more than 5 % over meshes of the same stone",
            scope="surrogate",
        )


def _row(done: dict, name: str, k, ds, size_factor: float | None = None) -> dict:
    """One stone's realisations ``done[(name, k, d)]`` (``k``: the size factor, or a tag)."""
    ms = [done[(name, k, d)][0] for d in ds]
    recs = [done[(name, k, d)][1] for d in ds]
    return {
        "size_factor": k if size_factor is None else size_factor,
        "symmetry": recs[0].stone.get("symmetry"),
        "realisations_d": list(ds),
        **{key: scatter([m[key] for m in ms]) for key in PEAKS.values()},
        "n_elements": [m["n_elements"] for m in ms],
        "distinct_meshes": len(ds),
        "wall_s": [m["wall_s"] for m in ms],
        "impulse_over_momentum": [m["impulse_over_momentum"] for m in ms],
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one class and one control, k = 8")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    tip = study_module("tippmann2013")
    classes = study_module("field_convergence").CLASSES
    check = Check("mesh_scatter", scope="default", kind="target")
    n_meshes = QUICK_N_MESHES if a.quick else N_MESHES
    k0 = 8.0 if a.quick else 20.0
    names = QUICK["classes"] if a.quick else list(classes)
    controls = QUICK["controls"] if a.quick else list(CONTROLS)
    fulls = [] if a.quick else list(FULL_MODELS)
    # (group, name, tag) -> (spec of d, size factor, candidate d, meshes wanted)
    plan = {}
    for n in names:
        plan[("classes", n, k0)] = (lambda d, n=n: _spec(classes[n], k0 * (1 + d)), k0)
    for n in controls:
        plan[("controls", n, k0)] = (
            lambda d, n=n: _spec(CONTROLS[n], k0 * (1 + d), failure="none"),
            k0,
        )
    for n in fulls:
        plan[("full_models", n, "full")] = (
            lambda d, n=n: _spec(classes[n], k0 * (1 + d), symmetry="full"),
            k0,
        )
    storm_ks = {} if a.quick else {6.0: (REAL_STORM, CANDIDATE_DS), 20.0: (REAL_STORM_K20, None)}
    for k, (ns, _) in storm_ks.items():
        for n in ns:
            plan[("real_storm", n, k)] = (
                lambda d, n=n, k=k: _spec(_storm_case(REAL_STORM[n]), k * (1 + d)),
                k,
            )
    chosen = {}
    for key, (spec_of, _) in plan.items():
        group, _, k = key
        if group == "real_storm" and k == 20.0:  # 3-11 min a run: the three that were run
            chosen[key] = distinct_meshes(spec_of, REAL_STORM_K20_CANDIDATES, n_meshes)
        else:
            chosen[key] = distinct_meshes(spec_of, CANDIDATE_DS, n_meshes)
    specs = {(n, tag, d): plan[(g, n, tag)][0](d) for (g, n, tag), ds in chosen.items() for d in ds}
    with tip.Runs(1 if a.quick else a.workers) as runs:
        done = runs(specs)
    res = {
        "candidate_d": list(CANDIDATE_DS),
        "classes": {},
        "controls": {},
        "full_models": {},
        "real_storm": {f"{k:g}": {} for k in storm_ks},
    }
    for (g, n, tag), ds in chosen.items():
        row = _row(done, n, tag, ds, size_factor=plan[(g, n, tag)][1])
        if g == "real_storm":
            res[g][f"{tag:g}"][n] = row
        else:
            res[g][n] = row
    walls = [
        w
        for g in (res["classes"], res["controls"], res["full_models"])
        for r in g.values()
        for w in r["wall_s"]
    ]
    walls += [w for g in res["real_storm"].values() for r in g.values() for w in r["wall_s"]]
    # the cost of the case, also when its runs come from the result store
    res["wall_time_s"] = sum(walls) / (1 if a.quick else a.workers)
    res["wall_time_definition"] = "sum of the runs' own wall times over the workers"
    evaluate(res, check, targets=not a.quick)
    rows = []
    groups = [("classes", res["classes"]), ("controls", res["controls"])]
    groups += [("full models", {f"{n} (full model)": r for n, r in res["full_models"].items()})]
    groups += [(f"real storm, k = {k}", g) for k, g in res["real_storm"].items()]
    for _, group in groups:
        for n, row in group.items():
            f, m = row["peak_filtered_kN"], row["peak_mean50us_kN"]
            rows.append(
                [
                    n,
                    f"{row['size_factor']:g}",
                    f"{f['mean']:.3f}",
                    f"{f['std_over_mean']:.1%}",
                    f"{f['range_over_mean']:.1%}",
                    f"{m['mean']:.3f}",
                    f"{m['std_over_mean']:.1%}",
                    f"{np.mean(row['wall_s']):.1f}",
                ]
            )
    report = (
        "# Mesh scatter: one stone on six meshes of it\n\n"
        f"Size factors k (1 + d), the first {n_meshes} of d = {_ds(CANDIDATE_DS)} that give "
        f"different meshes (k = 20 real storm: of {_ds(REAL_STORM_K20_CANDIDATES)}); peaks in kN; "
        "std: sample standard deviation over the mean. `python validation/mesh_scatter/run.py`."
        "\n\n"
        + markdown_table(
            [
                "stone",
                "k",
                "filtered mean",
                "filtered std",
                "filtered range",
                "50 us mean",
                "50 us std",
                "wall s per run",
            ],
            rows,
        )
    )
    print(report)
    if a.quick:
        check.assert_all()
        return {**res, "checks": check.items}
    return finish(HERE, res, report, check)


if __name__ == "__main__":
    script_main(main)
