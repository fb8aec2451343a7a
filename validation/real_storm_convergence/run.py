"""Convergence of the real storm's stones: slow normal impacts that slide along the panel.

The real storm of issue 19 (``--fall-speed heymsfield2020 --wind 15 --panel-tilt 30``)
makes stones that reach the panel at 1.3-5.5 m/s normal to it and slide along it at 18-20
m/s: far below the 20-120 m/s of ``validation/field_convergence``'s classes.  Its five FE
design stones (``validation/mesh_scatter``'s ``REAL_STORM``) run here with the crushed-ice
default at k = 6 (the mesh of the real-storm surrogate study, ``validation/surrogate_study``),
10, 14, 20 (the default) and 28, and the 23.7 mm stone, the cheapest at k = 20, also at
k = 40.  The error of a mesh is its distance to the Richardson extrapolation of the three
finest meshes where they converge monotonically with an order in field_convergence's band,
else to the finest mesh, which understates it.  Target (issue 17's, carried to these
stones): the default mesh within 5 % (scope ``slow``: every run of the default configuration
with a stone this slow concerns it).  The k = 6 errors are reported, not checked: they are
what the real-storm surrogate study's FE peaks carry.

The runs end by the forecast (``--end-rule forecast``), which follows every piece that
will still strike.  Its peaks are the default's (``validation/end_of_load``: 52 of 52 within
1e-6, these five stones among them; checked here again against ``end_of_load/k20.json`` at
k = 20; on the other meshes they rest on the rule's design, which acts only once the force
has been zero for the quiet time); its impulses lie within 0.03 % of the default's at
k = 20, where it takes 0.70 x the default's time steps over the five stones (0.46-1.20 per
stone).  The cost of each mesh projects the real storm's 1000-field study (its 322 FE
stones) onto 2 cores at these five stones' mean solver time under the forecast (five
stones, not a sample of the study's).

    python validation/real_storm_convergence/run.py [--workers N] [--recheck]

``scatter.py`` runs one of the stones on several meshes of k = 20 and 28; ``--recheck``
adds its numbers to the report.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hailfem.validation import (
    Check,
    finish,
    markdown_table,
    recheck,
    richardson,
    script_main,
    study_module,
)

HERE = Path(__file__).resolve().parent
KS = (6, 10, 14, 20, 28)
FINER = {"real storm 23.7 mm, 5.5 + 20.5 m/s": (40,)}  # stones also run on finer meshes
DEFAULT_K = 20
SURROGATE_K = 6  # validation/surrogate_study, C: the real-storm study's mesh
SURROGATE_FE_STONES = 322  # ... and its FE stones
TARGET = 0.05  # issue 17: within 5 % on every class the fields are made of
PEAK_TOL = 1e-6  # validation/end_of_load: the end rule acts after the peak
PEAKS = {"filtered": "peak_filtered_kN", "50 us mean": "peak_mean50us_kN"}
SETTINGS = {"end_rule": "forecast"}


def _spec(stone, k: float):
    ms = study_module("mesh_scatter")
    return ms._spec(ms._storm_case(stone), k, **SETTINGS)


def _ks(name: str) -> tuple[int, ...]:
    return (*KS, *FINER.get(name, ()))


def _reference(row: dict, label: str) -> tuple[float, str]:
    """The reference of one peak (kN): the Richardson estimate where the three finest meshes
    allow one, else the finest mesh's run; and what it is."""
    band = study_module("field_convergence").ORDER_BAND
    est = row["estimates"][label]
    finest = max(int(k) for k in row["runs"])
    ref = row["runs"][str(finest)][PEAKS[label]]
    if not est["converges"]:
        return ref, f"k = {finest} (not monotone)"
    order = est["order"]
    if not band[0] <= order <= band[1]:
        return ref, f"k = {finest} (Richardson order {order:.1f}: not asymptotic)"
    if not est["extrapolated"] > 0:  # a peak is positive
        return ref, f"k = {finest} (Richardson order {order:.1f} extrapolates to <= 0)"
    lowest = row["richardson_ks"][0]
    return est["extrapolated"], f"Richardson from k >= {lowest}, order {order:.1f}"


def errors_at(res: dict, k: int, label: str = "filtered") -> dict[str, float]:
    """Each stone's peak at mesh ``k`` against its reference (relative)."""
    return {
        name: row["runs"][str(k)][PEAKS[label]] / row["reference"][label]["kN"] - 1.0
        for name, row in res["stones"].items()
    }


def evaluate(res: dict, check: Check) -> None:
    default_peaks = res["default_rule_k20"]
    missing = set(res["stones"]) - set(default_peaks)
    if missing:
        raise KeyError(f"end_of_load/k20.json has no default run of {sorted(missing)}")
    for name, row in res["stones"].items():
        for label, key in PEAKS.items():
            ref, against = _reference(row, label)
            row.setdefault("reference", {})[label] = {"kN": ref, "what": against}
            run = row["runs"][str(DEFAULT_K)]
            err = run[key] / ref - 1.0
            check(
                f"{name}: {label} peak at k = {DEFAULT_K} (the default mesh) against the "
                "finest mesh (Richardson where it applies)",
                abs(err) <= TARGET,
                f"{err:+.1%} against {against} ({run[key]:.4f} vs {ref:.4f} kN)",
                f"within {TARGET:.0%}",
                reason="issue 17's target for every stone class the fields are made of, here "
                "the real storm's",
            )
        mine = row["runs"][str(DEFAULT_K)]["peak_filtered_kN"]
        theirs = default_peaks[name]
        check(
            f"{name}: filtered peak at k = {DEFAULT_K}, the forecast's run against the "
            "default's (end_of_load/k20.json)",
            abs(mine / theirs - 1.0) <= PEAK_TOL,
            f"{mine / theirs - 1.0:+.1e} ({mine:.6f} vs {theirs:.6f} kN)",
            f"within {PEAK_TOL:g}",
            reason="the runs here end by the forecast: its peaks must be the default's for "
            "these checks to concern the default (the end rule acts only once the force "
            "has been zero for the quiet time)",
            kind="conservation",
        )
    res["default_mesh_errors"] = {label: errors_at(res, DEFAULT_K, label) for label in PEAKS}
    # the real-storm surrogate study ran its FE at k = 6: reported, not checked here (a check
    # of k = 6 would concern no configuration the scopes can name)
    res["surrogate_mesh_errors"] = {label: errors_at(res, SURROGATE_K, label) for label in PEAKS}


def _runs_table(res: dict) -> str:
    rows = []
    for name, row in res["stones"].items():
        for k in sorted(row["runs"], key=float):
            r = row["runs"][k]
            rows.append(
                [
                    name,
                    k,
                    f"{r['peak_filtered_kN']:.4f}",
                    f"{r['peak_mean50us_kN']:.4f}",
                    f"{r['impulse_over_momentum']:.3f}",
                    f"{r['friction_over_mu_impulse']:.4f}",
                    r["n_elements"],
                    r["steps"],
                    f"{r['solver_s']:.1f}",
                ]
            )
    return markdown_table(
        [
            "stone",
            "k",
            "filtered peak kN",
            "50 us mean peak kN",
            "I / m v_n",
            "J_t / (mu I)",
            "tets",
            "steps",
            "solver s",
        ],
        rows,
    )


def _cost_table(res: dict) -> str:
    rows = []
    for k in KS:
        solver = [row["runs"][str(k)]["solver_s"] for row in res["stones"].values()]
        # a stone whose reference is this mesh's own run has no error to report here
        errs = [
            abs(e)
            for name, e in errors_at(res, k).items()
            if not res["stones"][name]["reference"]["filtered"]["what"].startswith(f"k = {k} ")
        ]
        mean = float(np.mean(solver))
        rows.append(
            [
                k,
                f"{mean:.1f}",
                f"{mean * SURROGATE_FE_STONES / 2 / 3600:.2f}",
                f"{float(np.sqrt(np.mean(np.square(errs)))):.1%}" if errs else "-",
                f"{max(errs):.1%}" if errs else "-",
                f"{len(errs)} of {len(solver)}",
            ]
        )
    return markdown_table(
        [
            "k",
            "mean solver s per stone (1 core)",
            f"{SURROGATE_FE_STONES} FE stones on 2 cores, h",
            "RMS filtered-peak error",
            "largest",
            "stones (those whose reference is this mesh left out)",
        ],
        rows,
    )


def _plot(res: dict) -> None:
    from hailfem.plots import new_figure, save_figure

    fig, axes = new_figure(1, 2, figsize=(13, 4.8))
    for ax, (label, key) in zip(axes, PEAKS.items(), strict=True):
        for name, row in res["stones"].items():
            ks = sorted(row["runs"], key=float)
            ref = row["reference"][label]["kN"]
            ax.plot(
                [float(k) for k in ks],
                [row["runs"][k][key] / ref for k in ks],
                "o-",
                label=name.removeprefix("real storm "),
            )
        ax.axhspan(1 - TARGET, 1 + TARGET, color="0.85", label=f"within {TARGET:.0%}")
        ax.axvline(DEFAULT_K, color="0.5", ls=":")
        ks_all = sorted({float(k) for row in res["stones"].values() for k in row["runs"]})
        ax.set_xscale("log")
        ax.set_xticks(ks_all, [f"{k:g}" for k in ks_all])
        ax.minorticks_off()
        ax.set(
            xlabel="mesh size factor k (element size g1 / k)",
            ylabel=f"{label} peak / the finest mesh's",
            title=f"real storm: {label} peak against the mesh",
        )
        ax.legend(fontsize=7)
    save_figure(fig, HERE / "convergence.png")


def _scatter_text() -> str:
    """One stone over several meshes of one k (``scatter.py``), if it has run."""
    path = HERE / "scatter.json"
    if not path.exists():
        return ""
    sc = json.loads(path.read_text(encoding="utf-8"))
    parts = []
    for k, e in sc["by_k"].items():
        f = e["filtered"]
        parts.append(
            f"k = {k}: {len(f['values_kN'])} meshes, filtered peak std / mean "
            f"{f['std_over_mean']:.1%}, mean {f['mean_kN'] / sc['finest']['filtered'] - 1:+.1%} "
            f"against k = {sc['finest']['k']:g}"
        )
    return (
        f"\n\n## One stone over meshes of one k ([scatter.md](scatter.md))\n\n{sc['stone']}: "
        + "; ".join(parts)
        + "."
    )


def _report(res: dict, check: Check) -> str:
    _plot(res)
    return (
        "# Convergence of the real storm's stones\n\n"
        "`python validation/real_storm_convergence/run.py`: the five FE design stones of the "
        "real storm (1.3-5.5 m/s normal, 18-20 m/s along the panel, friction 0.1), crushed-ice "
        "default, runs ended by the forecast (the default's peaks, checked at k = 20). "
        "Peaks in kN; errors against each stone's reference (Richardson where the "
        "three finest meshes allow it, else the finest mesh).\n\n"
        + _runs_table(res)
        + "\n\n![peaks against the mesh](convergence.png)\n\n## Reference values\n\n"
        + markdown_table(
            ["stone", "filtered", "50 us mean"],
            [
                [
                    n,
                    *(
                        f"{r['reference'][p]['kN']:.4f} ({r['reference'][p]['what']})"
                        for p in PEAKS
                    ),
                ]
                for n, r in res["stones"].items()
            ],
        )
        + "\n\n## Cost against error, per mesh\n\n"
        + _cost_table(res)
        + _scatter_text()
        + "\n\n"
        + check.table()
        + "\n"
    )


def _row(m: dict, rec, spec) -> dict:
    from hailfem.fem.models.kinematic_contact import resolved_friction

    if not hasattr(rec, "impact"):  # the solver stopped it: NaN metrics and the message
        nan = float("nan")
        return {
            "peak_filtered_kN": nan,
            "peak_mean50us_kN": nan,
            "impulse_over_momentum": nan,
            "friction_over_mu_impulse": nan,
            "n_elements": None,
            "steps": None,
            "solver_s": nan,
            "simulated_ms": nan,
            "end_reason": m["end_reason"],
        }
    s = rec.impact
    tangential = float(np.hypot(*s.tangential_impulse_Ns))
    mu = resolved_friction(getattr(spec.settings.contact, "friction", None))
    return {
        "peak_filtered_kN": m["peak_filtered_kN"],
        "peak_mean50us_kN": m["peak_mean50us_kN"],
        "impulse_over_momentum": m["impulse_over_momentum"],
        "friction_over_mu_impulse": tangential / (mu * s.impulse_Ns),
        "n_elements": m["n_elements"],
        "steps": m["steps"],
        "solver_s": s.solver_time_s,
        "simulated_ms": s.simulated_time_ms,
        "end_reason": m["end_reason"],
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--recheck", action="store_true", help="evaluate the stored results")
    a = ap.parse_args(argv)
    check = Check("real_storm_convergence", scope="slow", kind="target")
    if a.recheck:
        return recheck(HERE, check, evaluate, _report)
    storm = study_module("mesh_scatter").REAL_STORM
    specs = {(n, k): _spec(storm[n], k) for n in storm for k in _ks(n)}
    with study_module("tippmann2013").Runs(a.workers) as runs:
        done = runs(specs)
    k20 = json.loads((HERE.parent / "end_of_load" / "k20.json").read_text(encoding="utf-8"))
    res: dict = {
        "ks": list(KS),
        "finer": {n: list(v) for n, v in FINER.items()},
        "default_k": DEFAULT_K,
        "surrogate_k": SURROGATE_K,
        "settings": SETTINGS,
        "default_rule_k20": {n: k20["stones"][n]["default"]["peak_filtered_kN"] for n in storm},
        "stones": {},
        "parts_from_other_runs": [
            "the default end rule's filtered peaks at k = 20 (validation/end_of_load/k20.json)"
        ],
    }
    for n in storm:
        ks = _ks(n)
        runs_n = {str(k): _row(*done[(n, k)], specs[(n, k)]) for k in ks}
        fine = sorted(ks)[-3:]
        res["stones"][n] = {
            "stone_g1_g2_mm_tilt_deg_vn_vt_m_s_angle_deg": list(storm[n]),
            "runs": runs_n,
            "richardson_ks": fine,
            "estimates": {
                label: richardson([1.0 / k for k in fine], [runs_n[str(k)][key] for k in fine])
                for label, key in PEAKS.items()
            },
        }
    evaluate(res, check)
    return finish(HERE, res, _report(res, check), check)


if __name__ == "__main__":
    script_main(main)
