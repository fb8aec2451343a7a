"""Elastic bar on a rigid wall against the 1D solution: plateau rho c A v for 2 L / c.

Bars of 4 x 4 x 40 mm (E = 10 GPa, rho = 1000 kg/m^3, nu = 0) at 1 m/s, meshed with 10 to 80
cubes (6 tets each) along their length, with kinematic (default) and penalty contact.

    python validation/elastic_bar/run.py [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hailfem.fem import Material, Monitor, SolverSettings, make_body, simulate
from hailfem.mesh.shapes import box_mesh
from hailfem.validation import Check, markdown_table, write_results

HERE = Path(__file__).resolve().parent
MAT = Material("elastic-nu0", youngs_modulus=10e9, poisson_ratio=0.0, density=1000.0)
L, A_SIDE, V = 0.04, 0.004, 1.0


class TopVelocity(Monitor):
    def __init__(self, nodes):
        self.nodes, self.t, self.v = nodes, [], []

    def check(self, run):
        self.t.append(run.state.time)
        self.v.append(run.state.v[self.nodes, 2].mean())


def bar(n_len: int, contact: str) -> dict:
    n_side = max(2, n_len // 10)
    p, t = box_mesh(A_SIDE, A_SIDE, L, n_side, n_side, n_len)
    body = make_body(p, t, MAT.density)
    top = np.nonzero(np.isclose(body.points[:, 2], L))[0]
    mon = TopVelocity(top)
    c = np.sqrt(MAT.youngs_modulus / MAT.density)
    s = SolverSettings.of(
        output_interval=2e-7, force_filter="raw", end_time_factor=1.0, contact=contact
    )
    t0 = time.perf_counter()
    r = simulate(body, MAT, s, np.array([0.0, 0.0, -V]), time_scale=2.5 * L / c, monitors=[mon])
    plateau = MAT.density * c * A_SIDE**2 * V
    tc = 2 * L / c
    mid = (r.time > 0.2 * tc) & (r.time < 0.8 * tc)
    above = r.time[r.force > 0.5 * plateau]
    vt, tt = np.array(mon.v), np.array(mon.t)
    k = int(np.nonzero(vt > -0.5 * V)[0][0])
    t_front = float(np.interp(-0.5 * V, [vt[k - 1], vt[k]], [tt[k - 1], tt[k]]))
    return {
        "n_along": n_len,
        "contact": contact,
        "n_elements": body.n_elements,
        "plateau_error": float(r.force[mid].mean() / plateau - 1),
        "duration_error": float((above[-1] - above[0]) / tc - 1) if above.size else -1.0,
        "front_arrival_error": t_front / (L / c) - 1,
        "impulse_over_momentum": r.summary.impulse_over_momentum,
        "energy_balance": r.summary.max_energy_balance_error,
        "wall_s": time.perf_counter() - t0,
        "_t": r.time,
        "_f": r.force / plateau,
    }


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    check = Check()
    meshes = (20,) if a.quick else (10, 20, 40, 80)
    runs = [bar(n, c) for c in ("kinematic", "penalty") for n in meshes]
    for r in runs:
        if r["contact"] == "kinematic":
            check(
                f"n={r['n_along']}: plateau rho c A v",
                abs(r["plateau_error"]) < 0.03,
                round(r["plateau_error"], 4),
                "within 3 %",
            )
            tol = 0.08 if r["n_along"] < 20 else 0.05  # 10 cubes: 4 mm elements on a 40 mm bar
            check(
                f"n={r['n_along']}: duration 2 L / c",
                abs(r["duration_error"]) < tol,
                round(r["duration_error"], 4),
                f"within {tol:.0%}",
            )
            check(
                f"n={r['n_along']}: front arrival L / c",
                abs(r["front_arrival_error"]) < 0.05,
                round(r["front_arrival_error"], 4),
                "within 5 %",
            )
        else:  # issue 9: the penalty contact's plateau within 3 % from 20 cubes along the bar
            if r["n_along"] >= 20:
                check(
                    f"n={r['n_along']} penalty: plateau rho c A v",
                    abs(r["plateau_error"]) < 0.03,
                    round(r["plateau_error"], 4),
                    "within 3 %",
                )
        # central differences keep a shadow energy, off the true one by (omega dt)^2 / 4 of
        # the spring's energy: kappa / 4 = 12 % for the penalty spring (omega dt = sqrt(kappa))
        limit = 0.01 if r["contact"] == "kinematic" else 0.02
        check(
            f"n={r['n_along']} {r['contact']}: energy balance",
            r["energy_balance"] < limit,
            round(r["energy_balance"], 5),
            f"< {limit:.0%}",
        )
    results = {
        "checks": check.items,
        "runs": [{k: v for k, v in r.items() if not k.startswith("_")} for r in runs],
    }
    if not a.quick:
        from hailfem.plots import new_figure, save_figure

        fig, ax = new_figure()
        c = np.sqrt(MAT.youngs_modulus / MAT.density)
        for r in runs:
            ax.plot(
                r["_t"] / (2 * L / c),
                r["_f"],
                "-" if r["contact"] == "kinematic" else ":",
                label=f"{r['contact']}, {r['n_along']} cubes",
            )
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set(
            xlabel="t / (2 L / c)",
            ylabel="force / (rho c A v)",
            xlim=(0, 1.5),
            title="Elastic bar on a rigid wall (analytic: 1 for 0 < t < 2L/c)",
        )
        ax.legend(fontsize=7)
        save_figure(fig, HERE / "force.png")
        report = (
            "# Elastic bar on a rigid wall\n\n"
            + check.table()
            + "\n"
            + markdown_table(
                [
                    "contact",
                    "cubes",
                    "tets",
                    "plateau err",
                    "duration err",
                    "front err",
                    "I/mv",
                    "wall s",
                ],
                [
                    [
                        r["contact"],
                        r["n_along"],
                        r["n_elements"],
                        r["plateau_error"],
                        r["duration_error"],
                        r["front_arrival_error"],
                        r["impulse_over_momentum"],
                        r["wall_s"],
                    ]
                    for r in runs
                ],
            )
        )
        write_results(HERE, results, report)
        print(report)
    check.assert_all()
    return results


if __name__ == "__main__":
    main()
