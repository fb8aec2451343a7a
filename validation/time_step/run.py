"""Steps the physics needs: the distortion floor that sets the step, and what moving it
costs the peaks (issue 17 item 1).

The crushed-ice default runs at the step of its worst element for the whole impact: the
step starts at the mesh's smallest altitude (a gmsh sliver, 0.36-0.43 of the median altitude
on these meshes, reported) and then sits at the distortion floor (``--distortion-erosion``, 0.7 of
that start), where the flattest elements of the crushed pile leave as particles.  So the
floor is what a larger step would have to move, and the floor is a numerical limit, not
ice physics: the default's peaks must not depend on it.

Candidates, each on every class of ``validation/field_convergence`` at k = 20 on six
different meshes (``validation/mesh_scatter``'s k (1 + d)):

* the floor alone at 0.2, 0.3, 0.4, 0.5 and 0.9 of the initial step (0.2 is the converged
  reference the default is held to; 0.3 against it shows that it is converged);
* element mass scaling (``--mass-scaled-step R``): the elements whose step is below R times
  the smallest get the density that puts them at R times it (added mass in every summary,
  at most 1 % of the stone), so the floor, a fraction of the initial step, rises with it;
  and the same mass with the floor held where the default has it;
* the crushed pile kept past the floor (failure model ``crush-plateau``: an element at the
  floor stays as a compression-only plateau at the pile's pressure, with no step of its
  own) at the default's floor and at 0.9.

Every comparison is paired, mesh by mesh, in the filtered and the 50 us-mean peak, so that
the mesh scatter of the crushed pile (a few per cent per run) is not read as an effect.
Cost: element-cycles and the solver's own time against the default's on the same mesh.

Checks: the default against the converged floor within issue 17's 5 % (targets); the 0.3
floor on the 0.2 floor's plateau (the reference is converged; nothing below 0.2 is run, so
"converged" rests on 0.3 against 0.2); the raised steps (floor 0.9, mass-scaled step 1.5)
must miss that 5 % somewhere, else the default's check could not rule out a floor
(evidence); crush-plateau at the default's floor against the same converged floor of
``crush`` within the same 5 % (targets of that model).  Each run's mean step over its
largest shows where the step sat, and steps per simulated time the step's own effect apart
from a run that ends earlier.

    python validation/time_step/run.py [--workers N] [--classes NAME ...] [--recheck]

Beside it, ``s0.py`` runs the paper's S0 field at the default floor and at 0.3 (``s0.md``):
what the floor does to the main job's loads and what the converged floor costs it.
"""

from __future__ import annotations

import argparse
import functools
from pathlib import Path

import numpy as np

from hailfem.validation import Check, finish, markdown_table, recheck, script_main, study_module

HERE = Path(__file__).resolve().parent

K = 20.0
N_MESHES = 6
CANDIDATES = {
    "default": {},
    # the reference the default is held to: the converged end of the floor (0.3 against it
    # is checked; a lower floor costs more steps still)
    "distortion limit 0.2": {"distortion_erosion": 0.2},
    "distortion limit 0.3": {"distortion_erosion": 0.3},
    "distortion limit 0.4": {"distortion_erosion": 0.4},
    "distortion limit 0.5": {"distortion_erosion": 0.5},
    "distortion limit 0.9": {"distortion_erosion": 0.9},
    "mass-scaled step 1.25": {"mass_scaled_step": 1.25},
    "mass-scaled step 1.5": {"mass_scaled_step": 1.5},
    # the same added mass with the distortion floor held where the default has it (0.7 of
    # the unscaled step): what the mass alone does to the peaks and the step
    "mass-scaled step 1.5, floor held": {"mass_scaled_step": 1.5, "distortion_erosion": 0.7 / 1.5},
    # the crushed pile kept past the floor as a compression-only plateau (failure model
    # crush-plateau): at the default's floor, and at 0.9
    "crush-plateau": {"failure": "crush-plateau"},
    "crush-plateau, floor 0.9": {"failure": "crush-plateau", "distortion_erosion": 0.9},
}
PEAKS = {"filtered": "peak_filtered_kN", "50 us mean": "peak_mean50us_kN"}
N_SE = 3.0  # a paired difference within three standard errors is not told from scatter
# a paired mean under 1 % is far inside issue 17's 5 % budget: not an effect worth a step
SMALLEST_EFFECT = 0.01
ACCURACY = 0.05  # issue 17: the default within 5 % for every class
CONVERGED = "distortion limit 0.2"
PLATEAU_PROBE = "distortion limit 0.3"
EVIDENCE = ("distortion limit 0.9", "mass-scaled step 1.5")
PLATEAU = "crush-plateau"  # held to the same 5 % at the default's floor


def paired(values: list[float], reference: list[float]) -> dict:
    """Mean of ``values / reference - 1`` over meshes, its standard error, and each."""
    r = np.asarray(values, dtype=float) / np.asarray(reference, dtype=float) - 1.0
    return {
        "each": r.tolist(),
        "mean": float(r.mean()),
        "se": float(r.std(ddof=1) / np.sqrt(r.size)) if r.size > 1 else float("nan"),
    }


def compare(runs: dict) -> dict:
    """Per candidate: the paired peak differences against the default and its cost."""
    base = runs["default"]
    out = {}
    for cand, ms in runs.items():
        row = {key: paired([m[key] for m in ms], [b[key] for b in base]) for key in PEAKS.values()}
        row["element_cycles_ratio"] = paired(
            [m["element_cycles"] for m in ms], [b["element_cycles"] for b in base]
        )
        row["solver_time_ratio"] = paired(
            [m["solver_s"] for m in ms], [b["solver_s"] for b in base]
        )
        # the step alone, apart from how long the run lasted
        row["steps_per_simulated_time_ratio"] = paired(
            [m["steps"] / m["simulated_time_ms"] for m in ms],
            [b["steps"] / b["simulated_time_ms"] for b in base],
        )
        row["mean_step_over_largest"] = float(np.mean([m["mean_step_over_largest"] for m in ms]))
        row["ended_by_time_limit"] = sum(m["end_reason"] == "time limit" for m in ms)
        row["steps"] = [m["steps"] for m in ms]
        row["added_mass_fraction_max"] = max(m["added_mass_fraction"] for m in ms)
        row["impulse_over_momentum"] = [m["impulse_over_momentum"] for m in ms]
        row["max_energy_balance_error"] = max(m["max_energy_balance_error"] for m in ms)
        out[cand] = row
    return out


def measured(d: dict) -> bool:
    """Both the paired mean and its standard error exist (no run of the pair stopped)."""
    return bool(np.isfinite(d["mean"]) and np.isfinite(d["se"]))


def moved(d: dict) -> bool:
    """A paired difference the mesh scatter does not explain and large enough to matter."""
    return abs(d["mean"]) > N_SE * d["se"] and abs(d["mean"]) > SMALLEST_EFFECT


def misses(d: dict) -> bool:
    """Outside issue 17's 5 %, and beyond what the mesh scatter explains."""
    return abs(d["mean"]) > ACCURACY and abs(d["mean"]) > N_SE * d["se"]


def verdicts(res: dict) -> dict:
    """Per candidate: the class peaks it moves (:func:`moved`) and its mean cost ratio."""
    out = {}
    for cand in CANDIDATES:
        if cand == "default":
            continue
        rows = [row["candidates"][cand] for row in res["classes"].values()]
        out[cand] = {
            "moves": [
                f"{name} {label} {row['candidates'][cand][key]['mean']:+.1%}"
                for name, row in res["classes"].items()
                for label, key in PEAKS.items()
                if moved(row["candidates"][cand][key])
            ],
            "element_cycles_ratio_mean": float(
                np.mean([1 + r["element_cycles_ratio"]["mean"] for r in rows])
            ),
            "steps_per_simulated_time_ratio_mean": float(
                np.mean([1 + r["steps_per_simulated_time_ratio"]["mean"] for r in rows])
            ),
            "mean_step_over_largest": float(np.mean([r["mean_step_over_largest"] for r in rows])),
            "added_mass_fraction_max": max(r["added_mass_fraction_max"] for r in rows),
        }
    return out


def cheapest_floor(res: dict) -> dict | None:
    """The highest floor (the fewest steps) whose peaks are within issue 17's 5 % of the
    converged floor on every class with two standard errors to spare (a pass by a hair
    is not a floor to choose), with its element-cycles over the default's."""
    best = None
    for floor in sorted(FLOORS):
        cand = FLOORS[floor]
        if cand == CONVERGED:
            continue
        diffs = [
            row["against_converged"][cand][key]
            for row in res["classes"].values()
            for key in PEAKS.values()
        ]
        if all(measured(d) and abs(d["mean"]) + 2 * d["se"] <= ACCURACY for d in diffs):
            worst = max(diffs, key=lambda d: abs(d["mean"]))
            best = {
                "floor": floor,
                "largest_difference": worst["mean"],
                "element_cycles_ratio_mean": float(
                    np.mean(
                        [
                            1 + row["candidates"][cand]["element_cycles_ratio"]["mean"]
                            for row in res["classes"].values()
                        ]
                    )
                ),
            }
    return best


# candidates held to issue 17's 5 % against the converged floor: what the check says, why
HELD = {
    "default": (
        "the default's distortion floor (0.7) against the converged floor (0.2)",
        "issue 17: the default within 5 % for every class; the distortion floor is a numerical "
        "limit, not ice physics, so its error is part of that budget",
    ),
    PLATEAU: (
        "crush-plateau at the default's distortion floor (0.7) against the converged floor "
        "(crush, 0.2)",
        "issue 17's 5 % for the pile kept past the floor; the default (crush at the same floor) "
        "misses it on the fast flat classes, so the check tells the two apart",
    ),
}


def _held(check: Check, name: str, label: str, cand: str, d: dict) -> None:
    what, reason = HELD[cand]
    check(
        f"{name}: {label} peak, {what}, paired over six meshes",
        measured(d) and abs(d["mean"]) <= ACCURACY,
        f"{d['mean']:+.1%} (standard error {d['se']:.1%})",
        f"within {ACCURACY:.0%}",
        reason=reason,
        scope=dict(CANDIDATES[cand]) if CANDIDATES[cand] else None,
    )


def evaluate(res: dict, check: Check) -> dict:
    for name, row in res["classes"].items():
        for label, key in PEAKS.items():
            ref = {k: v[key] for k, v in row["against_converged"].items()}
            _held(check, name, label, "default", ref["default"])
            p = ref[PLATEAU_PROBE]
            check(
                f"{name}: {label} peak, floor 0.3 against 0.2: the reference is converged",
                measured(p) and not moved(p),
                f"{p['mean']:+.1%} (standard error {p['se']:.1%})",
                f"within {N_SE:g} standard errors or {SMALLEST_EFFECT:.0%}",
                reason="the default is held to the 0.2 floor only if a lower floor no longer "
                "moves the peaks; differences under 1 % are inside issue 17's 5 % with room",
                scope=dict(CANDIDATES[PLATEAU_PROBE]),
            )
            _held(check, name, label, PLATEAU, ref[PLATEAU])
    res["verdicts"] = verdicts(res)
    res["cheapest_floor_within_accuracy"] = cheapest_floor(res)
    for cand in EVIDENCE:
        out = [
            f"{name} {label} {row['against_converged'][cand][key]['mean']:+.1%} "
            f"(standard error {row['against_converged'][cand][key]['se']:.1%})"
            for name, row in res["classes"].items()
            for label, key in PEAKS.items()
            if misses(row["against_converged"][cand][key])
        ]
        check(
            f"the 5 % against the converged floor rules out a raised step: {cand} misses it",
            bool(out),
            "; ".join(out) or "within 5 % on every class and peak",
            f"outside {ACCURACY:.0%} and beyond {N_SE:g} standard errors on at least one class "
            "and peak",
            reason="a check counts as evidence only if a model it should rule out fails it: "
            "the default's check would pass any floor if the peaks did not depend on it",
            kind="evidence",
        )
    return res


def altitude_spread(spec) -> float:
    """The mesh's smallest element altitude over its median: how far below the typical
    element the sliver that sets the initial step lies."""
    from hailfem.mesh import mesh_stone
    from hailfem.mesh.quality import tet_min_altitudes

    mesh = mesh_stone(spec.mesh_spec())
    alt = tet_min_altitudes(mesh.points, mesh.tets)
    return float(alt.min() / np.median(alt))


@functools.cache
def tippmann():
    """The tippmann2013 study, loaded once: its ``Runs``, ``Stopped`` and ``metrics`` (a
    second load would make a second ``Stopped`` class that its own runs are not)."""
    return study_module("tippmann2013")


def metrics_of(rec) -> dict:
    tip = tippmann()
    m = tip.metrics(rec)
    if isinstance(rec, tip.Stopped):
        return {
            **m,
            "element_cycles": float("nan"),
            "solver_s": float("nan"),
            "added_mass_fraction": float("nan"),
            "simulated_time_ms": float("nan"),
            "dt_max_s": float("nan"),
            "dt_min_s": float("nan"),
            "mean_step_over_largest": float("nan"),
        }
    s = rec.impact
    return {
        **m,
        "element_cycles": s.element_cycles,
        "solver_s": s.solver_time_s,
        "added_mass_fraction": s.added_mass_fraction,
        "simulated_time_ms": s.simulated_time_ms,
        "dt_max_s": s.dt_max_s,
        "dt_min_s": s.dt_min_s,
        # the step the run sat at: its mean over the largest (the first, for a crushing run)
        "mean_step_over_largest": s.simulated_time_ms * 1e-3 / s.steps / s.dt_max_s,
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--classes", nargs="*", help="names of field_convergence classes (all)")
    ap.add_argument("--recheck", action="store_true", help="evaluate the stored results")
    a = ap.parse_args(argv)
    check = Check("time_step", scope="default", kind="target")
    if a.recheck:
        return recheck(HERE, check, evaluate)
    tip = tippmann()
    scatter_case = study_module("mesh_scatter")
    classes = study_module("field_convergence").CLASSES
    names = a.classes or list(classes)
    meshes = {}
    for n in names:

        def spec_of(d, n=n):
            return scatter_case._spec(classes[n], K * (1 + d))

        meshes[n] = scatter_case.distinct_meshes(spec_of, scatter_case.CANDIDATE_DS, N_MESHES)
    specs = {
        (n, c, d): scatter_case._spec(classes[n], K * (1 + d), **kw)
        for n in names
        for c, kw in CANDIDATES.items()
        for d in meshes[n]
    }
    with tip.Runs(a.workers) as runs:
        done = runs(specs)
    res = {"size_factor": K, "candidates": CANDIDATES, "classes": {}}
    walls = []
    for n in names:
        runs_of = {c: [metrics_of(done[(n, c, d)][1]) for d in meshes[n]] for c in CANDIDATES}
        walls += [m["wall_s"] for ms in runs_of.values() for m in ms]
        res["classes"][n] = {
            "realisations_d": list(meshes[n]),
            "smallest_over_median_altitude": [
                altitude_spread(scatter_case._spec(classes[n], K * (1 + d))) for d in meshes[n]
            ],
            "runs": {c: [{k: m[k] for k in KEEP} for m in ms] for c, ms in runs_of.items()},
            "candidates": compare(runs_of),
            "against_converged": {
                c: {
                    key: paired([m[key] for m in ms], [r[key] for r in runs_of[CONVERGED]])
                    for key in PEAKS.values()
                }
                for c, ms in runs_of.items()
                if c != CONVERGED
            },
        }
    res["wall_time_s"] = float(np.nansum(walls)) / a.workers
    res["wall_time_definition"] = "sum of the runs' own wall times over the workers"
    evaluate(res, check)
    plot_floor(res, HERE / "floor.png")
    print(report_of(res))
    return finish(HERE, res, report_of(res), check)


KEEP = (
    "peak_filtered_kN",
    "peak_mean50us_kN",
    "impulse_over_momentum",
    "steps",
    "element_cycles",
    "solver_s",
    "wall_s",
    "added_mass_fraction",
    "max_energy_balance_error",
    "end_reason",
    "n_elements",
    "simulated_time_ms",
    "dt_max_s",
    "dt_min_s",
    "mean_step_over_largest",
)


FLOORS = {
    0.2: "distortion limit 0.2",
    0.3: "distortion limit 0.3",
    0.4: "distortion limit 0.4",
    0.5: "distortion limit 0.5",
    0.7: "default",
    0.9: "distortion limit 0.9",
}


def plot_floor(res: dict, path: Path) -> Path:
    """The two peaks of every class against the converged floor, and the cost, against the
    floor: what the default's 0.7 gives up and what a lower floor costs."""
    from hailfem.plots import new_figure, save_figure

    fig, axes = new_figure(1, 3)
    floors = sorted(FLOORS)
    for name, row in res["classes"].items():
        short = name.split(":")[0]
        for ax, key in zip(axes[:2], PEAKS.values(), strict=True):
            y = [
                0.0
                if FLOORS[f] == CONVERGED
                else 100 * row["against_converged"][FLOORS[f]][key]["mean"]
                for f in floors
            ]
            ax.plot(floors, y, marker="o", label=short)
        axes[2].plot(
            floors, [_cycles(row, FLOORS[f]) / _cycles(row, "default") for f in floors], marker="o"
        )
    for ax, label in zip(axes[:2], PEAKS, strict=True):
        ax.axhspan(-100 * ACCURACY, 100 * ACCURACY, color="0.9", zorder=0)
        ax.axvline(0.7, color="0.5", ls=":")
        ax.set(
            xlabel="distortion floor (fraction of the initial step)",
            ylabel=f"{label} peak against floor 0.2 (%)",
            title=f"{label} peak",
        )
    axes[2].axvline(0.7, color="0.5", ls=":")
    axes[2].set(
        xlabel="distortion floor (fraction of the initial step)",
        ylabel="element-cycles over the default's",
        title="cost",
        yscale="log",
    )
    axes[0].legend(fontsize=6)
    return save_figure(fig, path)


def _cycles(row: dict, cand: str) -> float:
    return float(np.mean([m["element_cycles"] for m in row["runs"][cand]]))


def report_of(res: dict) -> str:
    rows = []
    for n, row in res["classes"].items():
        for cand, c in row["candidates"].items():
            cells = [n, cand]
            for key in PEAKS.values():
                d = c[key]
                mean_kn = np.mean([m[key] for m in row["runs"][cand]])
                cells.append(
                    f"{mean_kn:.3f}"
                    if cand == "default"
                    else f"{mean_kn:.3f} ({d['mean']:+.1%} +- {d['se']:.1%})"
                )
            cells += [
                f"{1 + c['element_cycles_ratio']['mean']:.2f}",
                f"{1 + c['steps_per_simulated_time_ratio']['mean']:.2f}",
                f"{c['mean_step_over_largest']:.2f}",
                f"{c['ended_by_time_limit']} of {len(c['steps'])}",
                f"{1 + c['solver_time_ratio']['mean']:.2f}",
                f"{c['added_mass_fraction_max']:.2%}",
                f"{np.mean(c['impulse_over_momentum']):.3f}",
            ]
            rows.append(cells)
    return (
        "# Steps the physics needs: a larger step against the peaks\n\n"
        f"Crushed-ice default at k = {res['size_factor']:g} (1 + d), six different meshes "
        "per class; each candidate against the default on the same mesh (paired: mean of "
        "the per-mesh ratio minus 1, +- its standard error). Cost: element-cycles, steps "
        "per simulated time (the step alone, apart from when the run ended) and solver time "
        "per run over the default's on the same mesh; the run's mean step over its largest "
        "(its first, for a crushing run): where the step sat; runs that ended by the time "
        "limit rather than by the end-of-load rule. "
        "`python validation/time_step/run.py`.\n\n"
        + markdown_table(
            [
                "class",
                "candidate",
                "filtered kN",
                "50 us mean kN",
                "element-cycles",
                "steps per simulated time",
                "mean step / largest",
                "ended by time limit",
                "solver time",
                "added mass (max)",
                "I/mv",
            ],
            rows,
        )
        + "\nThe mesh's smallest element altitude over its median (the sliver that sets the "
        "initial step, and with it the floor): "
        + "; ".join(
            f"{n.split(':')[0]} {min(r['smallest_over_median_altitude']):.2f}-"
            f"{max(r['smallest_over_median_altitude']):.2f}"
            for n, r in res["classes"].items()
        )
        + ".\n"
        + "\n![the peaks and the cost against the distortion floor](floor.png)\n"
        + f"\n## Against the converged floor ({CONVERGED})\n\n"
        "Each candidate against the converged floor on the same mesh (paired), and its "
        "element-cycles over the converged floor's: the accuracy each step buys, and its "
        "price.\n\n"
        + markdown_table(
            ["class", "candidate", "filtered", "50 us mean", "element-cycles vs converged"],
            [
                [n, cand]
                + [
                    f"{row['against_converged'][cand][key]['mean']:+.1%} +- "
                    f"{row['against_converged'][cand][key]['se']:.1%}"
                    for key in PEAKS.values()
                ]
                + [f"{_cycles(row, cand) / _cycles(row, CONVERGED):.2f}"]
                for n, row in res["classes"].items()
                for cand in row["against_converged"]
            ],
        )
        + "\n## What each candidate buys and costs\n\n"
        f"A peak counts as moved when its paired mean is beyond {N_SE:g} standard errors and "
        f"beyond {SMALLEST_EFFECT:.0%}.\n\n"
        + markdown_table(
            [
                "candidate",
                "element-cycles (mean over classes)",
                "steps per simulated time (mean)",
                "mean step / largest (mean)",
                "added mass (max)",
                "peaks moved",
            ],
            [
                [
                    cand,
                    f"{v['element_cycles_ratio_mean']:.2f}",
                    f"{v['steps_per_simulated_time_ratio_mean']:.2f}",
                    f"{v['mean_step_over_largest']:.2f}",
                    f"{v['added_mass_fraction_max']:.2%}",
                    "; ".join(v["moves"]) or "none",
                ]
                for cand, v in res["verdicts"].items()
            ],
        )
    )


if __name__ == "__main__":
    script_main(main)
