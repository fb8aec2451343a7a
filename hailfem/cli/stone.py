"""``hailfem stone run``: one stone on the rigid plane, end to end."""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from hailfem.atomic import output_dir
from hailfem.cli.args import number
from hailfem.cli.solver_options import add_solver_options, model_from_args
from hailfem.errors import UsageError
from hailfem.standards import preset_names

__all__ = ["register"]


def _run(a: argparse.Namespace) -> int:
    from hailfem.fem.frames import FrameWriter
    from hailfem.fem.monitors import ProgressBar
    from hailfem.stone import StoneSpec, simulate_stone, write_stone_outputs

    frame = a.frame_interval * 1e-6 if a.paraview else None
    model = model_from_args(a, frame)
    g1, g2, speed, what = a.g1, a.g2, a.v0, ""
    if a.preset:
        from hailfem.standards import hail_test_preset

        given_geometry = [f for f in ("g1", "v0") if getattr(a, f) is not None]
        if given_geometry:
            raise UsageError(
                f"--preset {a.preset} sets the ball: leave out --{', --'.join(given_geometry)}"
            )
        p = hail_test_preset(a.preset, model.material.density)
        g1, g2, speed = p.diameter * 1e3, 0.0, p.speed
        model = replace(model, material=replace(model.material, density=p.density))
        what = f" ({p.standard} {p.name}: {p.mass * 1e3:.4g} g, {p.energy:.4g} J; {p.derived})"
    elif g1 is None:
        raise UsageError("give --g1 (major diameter in mm) or --preset NAME")
    spec = StoneSpec(
        g1=g1 * 1e-3,
        g2=g2 * 1e-3,
        tilt=np.radians(a.tilt),
        speed=100.0 if speed is None else speed,
        tangential_speed=a.tangential_speed,
        model=model,
        tangential_angle=np.radians(a.tangential_angle),
    )
    out = output_dir(a.out)  # a bad --out stops before the run
    monitors = [ProgressBar(f"stone {g1:g} mm", enabled=None if a.progress else False)]
    if frame:
        monitors.append(FrameWriter(out / "paraview", frame))
    result = simulate_stone(spec, monitors)
    write_stone_outputs(result, out, csv=a.per_stone_csv)
    from hailfem.run.dataset import write_stone_store

    write_stone_store(result, out, {"stone": spec.key_dict(), "model": spec.model.key_dict()})
    s = result.summary
    peaks = ", ".join(f"{v:.3f} kN ({k})" for k, v in s.peak_force_kN.items())
    fates = ", ".join(f"{k} {v:.1%}" for k, v in s.element_fates.items() if v > 0)
    oblique = (
        f", {spec.tangential_speed:g} m/s along the target at {a.tangential_angle:g} deg "
        f"(friction {spec.friction:g})"
        if spec.tangential_speed
        else ""
    )
    print(
        f"stone g1 {g1:g} mm, g2 {g2:g} mm, tilt {a.tilt:g} deg at {spec.speed:.4g} m/s{oblique}"
        f"{what} ({spec.model_symmetry} model, {s.n_elements} tets, failure "
        f"{spec.settings.model_name('failure')})"
    )
    print(f"peak force {peaks}")
    if spec.uses_tangential:
        jx, jy = s.tangential_impulse_Ns
        print(
            f"friction: peak {s.peak_tangential_force_kN:.3f} kN, impulse ({jx:.4g}, {jy:.4g}) "
            "N s along the impact frame's x, y"
        )
    if s.target:
        print(
            f"panel {spec.settings.contact.panel}: peak deflection under the stone "
            f"{s.target['peak_panel_deflection_mm']:.4g} mm, work on the panel "
            f"{s.target['panel_work_J']:.4g} J (panel_deflection.csv)"
        )
    print(
        f"impulse {s.impulse_Ns:.4g} N s = {s.impulse_over_momentum:.3f} m v; contact "
        f"{s.contact_duration_ms:.3f} ms; elements: {fates}"
    )
    print(
        f"{s.steps} steps, dt {s.dt_min_s:.3g}..{s.dt_max_s:.3g} s, energy balance "
        f"within {s.max_energy_balance_error:.2%}, {s.wall_time_s:.2f} s wall "
        f"({s.ns_per_element_cycle:.0f} ns per element-cycle); ended: {s.end_reason}"
    )
    from hailfem.report.status import missed_targets_line, stone_uses, validation_summary

    if line := missed_targets_line(validation_summary(spec.model, stone_uses(spec))):
        print(line)
    print(
        f"wrote {out}/forces.nc, stones.csv, summary.json, force.png"
        + (", panel_deflection.csv" if s.target else "")
        + (", force.csv, force_raw.csv, energy.csv" if a.per_stone_csv else "")
        + (", paraview/stone.pvd" if frame else "")
    )
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser("stone", help="simulate one stone hitting the rigid target")
    ss = sp.add_subparsers(dest="stone_command", metavar="SUBCOMMAND", parser_class=type(sp))
    ss.required = True
    p = ss.add_parser(
        "run",
        help="one stone: force history (CSV), summary (JSON), plot (PNG)",
        description="Simulate one oblate-spheroid hailstone hitting the rigid plane "
        "Z = 0. Sizes in mm, angles in degrees, speeds in m/s, times "
        "in microseconds; results in ms and kN.",
    )
    p.add_argument(
        "--g1",
        type=number(0, 1000, low_open=True, unit="mm"),
        default=None,
        help="major diameter in mm (or --preset)",
    )
    p.add_argument(
        "--preset",
        choices=preset_names(),
        default=None,
        help="an ice ball of a hail-test standard (diameter, mass, speed from "
        "hailfem/data/hail_test_standards.json; see 'hailfem standard list')",
    )
    p.add_argument(
        "--g2",
        type=number(0, unit="mm"),
        default=0.0,
        help="major minus minor diameter in mm, 0..g1/2 (default 0: a sphere)",
    )
    p.add_argument(
        "--tilt",
        type=number(0, 90, unit="deg"),
        default=0.0,
        help="short-axis tilt from vertical in degrees, 0..90 (default 0)",
    )
    p.add_argument(
        "--v0",
        type=number(0, 1e4, low_open=True, unit="m/s"),
        default=None,
        help="impact speed normal to the target in m/s (default 100)",
    )
    p.add_argument(
        "--tangential-speed",
        type=number(0, 1e4, unit="m/s"),
        default=0.0,
        help="speed along the target in m/s; acts through friction (--friction; default "
        "0.1 for an oblique impact, hailfem/data/ice_friction.json) (default 0)",
    )
    p.add_argument(
        "--tangential-angle",
        type=number(0, 180, unit="deg"),
        default=0.0,
        help="angle in deg, 0..180, from the direction the short axis leans to (the "
        "impact frame's -y) to the tangential velocity (default 0)",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--paraview", action="store_true", help="also write a VTU series and stone.pvd for ParaView"
    )
    p.add_argument(
        "--frame-interval",
        type=number(0.001, 1e6, unit="us"),
        default=10.0,
        help="ParaView frame interval in microseconds (default 10)",
    )
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    p.add_argument(
        "--per-stone-csv",
        action="store_true",
        help="also write force.csv, force_raw.csv and energy.csv (the same histories are in "
        "forces.nc either way)",
    )
    add_solver_options(p)
    p.set_defaults(func=_run)
