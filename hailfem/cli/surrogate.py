"""``hailfem surrogate show | check``: inspect a study's surrogate and test it against FE.

A surrogate is trained by ``hailfem study --surrogate`` and cached with the stones (keyed
by the solver's code version, material, mesh and settings); these commands take the same
solver options to find it.
"""

from __future__ import annotations

import argparse
import json

from hailfem.cli.args import integer
from hailfem.errors import UsageError

__all__ = ["register"]


def _load(a: argparse.Namespace):
    from hailfem.cli.run_options import runner_from_args
    from hailfem.cli.solver_options import model_from_args
    from hailfem.surrogate.check import load_surrogate

    model = model_from_args(a)
    runner = runner_from_args(a)
    sur = load_surrogate(model, runner.result_store())
    if sur is None:
        raise UsageError(
            "no surrogate is cached for these solver options: train one with "
            "`hailfem study --surrogate` (same options)"
        )
    return model, runner, sur


def _show(a: argparse.Namespace) -> int:
    import numpy as np

    from hailfem.surrogate.features import FEATURES

    _, _, sur = _load(a)
    err = sur.loo_peak_errors()
    print(f"surrogate ({sur.method}) trained on {sur.n} FE stones")
    for name, lo, hi in zip(FEATURES, sur.box.low, sur.box.high, strict=True):
        print(f"  {name:<12} {lo:10.4g} .. {hi:<10.4g}")
    print(
        f"held-out (leave-one-out) peak error: RMS {np.sqrt(np.mean(err**2)):.1%}, "
        f"max {np.max(np.abs(err)):.1%}"
    )
    et = sur.loo_tangential_errors()
    if et is not None:
        print(
            f"held-out (leave-one-out) friction impulse error (friction {sur.friction:g}): "
            f"RMS {np.sqrt(np.mean(et**2)):.1%}, max {np.max(et):.1%}"
        )
    return 0


def _check(a: argparse.Namespace) -> int:
    from hailfem.cli.declared import from_args
    from hailfem.cli.field import parameters_from_args
    from hailfem.field import generate_ensemble
    from hailfem.plots import new_figure, save_figure
    from hailfem.surrogate.check import check_surrogate
    from hailfem.surrogate.design import SurrogateOptions

    from_args(SurrogateOptions, a)  # the study's options: checked, not used
    model, runner, sur = _load(a)
    from hailfem.atomic import output_dir

    out = output_dir(a.out)
    fields = list(generate_ensemble(parameters_from_args(a), seed=a.seed, count=a.fields))
    with runner.executor_context() as ex:
        c = check_surrogate(
            sur, fields, model, ex, runner.result_store(), a.stones, a.seed, a.remesh, a.largest
        )
    d = c.to_dict()
    from hailfem.atomic import atomic_write_text

    atomic_write_text(out / "surrogate_check.json", json.dumps(d, indent=1) + "\n")
    if d["held_out_stones"]:
        fig, ax = new_figure()
        ax.plot(c.fe_peak_N * 1e-3, c.predicted_peak_N * 1e-3, "C0o", ms=4)
        top = float(max(c.fe_peak_N.max(), c.predicted_peak_N.max()) * 1e-3)
        ax.plot([0, top], [0, top], "k-", lw=0.8)
        ax.set(
            xlabel="FE peak force (kN)",
            ylabel="surrogate peak force (kN)",
            title=f"{d['held_out_stones']} held-out stones: RMS error {d['rms_peak_error']:.1%}",
        )
        save_figure(fig, out / "surrogate_check.png")
        friction = (
            f"; friction impulse error RMS {d['rms_tangential_impulse_error']:.1%}, max "
            f"{d['max_tangential_impulse_error']:.1%}"
            if d.get("rms_tangential_impulse_error") is not None
            else ""
        )
        print(
            f"{d['held_out_stones']} held-out stones (FE): peak error RMS "
            f"{d['rms_peak_error']:.1%}, max {d['max_peak_error']:.1%}{friction}; "
            f"{d['outside_the_box_refused']} outside the training box refused"
        )
        if "fe_mesh_scatter" in d:
            print(
                f"FE scatter over meshes of the same stone ({d['fe_mesh_scatter_stones']} "
                f"stones run twice): {d['fe_mesh_scatter']:.1%}, the floor of any held-out "
                f"error; the peak error beyond it: "
                f"{d['rms_peak_error_beyond_mesh_scatter']:.1%}"
            )
    else:
        print(f"no held-out stone inside the box; {d['outside_the_box_refused']} outside refused")
    print(
        f"wrote {out}/surrogate_check.json"
        + (", surrogate_check.png" if d["held_out_stones"] else "")
    )
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    from hailfem.cli.field import add_generation_options
    from hailfem.cli.run_options import add_run_options
    from hailfem.cli.solver_options import add_solver_options

    sp = sub.add_parser("surrogate", help="inspect a study's surrogate, check it against FE")
    ss = sp.add_subparsers(dest="surrogate_command", metavar="SUBCOMMAND", parser_class=type(sp))
    ss.required = True
    p = ss.add_parser("show", help="training stones, box and held-out error of the surrogate")
    add_run_options(p)
    add_solver_options(p)
    p.set_defaults(func=_show)
    p = ss.add_parser(
        "check",
        help="FE against the surrogate on held-out stones of fresh fields (JSON + PNG)",
        description="Draw fields of the storm (generation options as in `hailfem study`; "
        "use another --seed than the study's), run up to --stones distinct stones the "
        "surrogate was not trained on with FE and compare peaks. Stones outside the "
        "training box are refused, never extrapolated.",
    )
    add_generation_options(p)
    p.add_argument(
        "--seed", type=integer(0), default=1, help="seed of the fresh fields (default 1)"
    )
    p.add_argument("--fields", type=integer(1), default=10, help="fields to draw (default 10)")
    p.add_argument(
        "--stones", type=integer(1), default=20, help="held-out stones to run (default 20)"
    )
    p.add_argument(
        "--largest",
        action="store_true",
        help="hold out the stones with the largest predicted peaks (the tail that sets design "
        "loads) instead of a random draw",
    )
    p.add_argument(
        "--remesh",
        type=integer(0),
        default=10,
        help="held-out stones also run on a second mesh of them (size factor x 1.004): the "
        "FE's own scatter, the floor of any held-out error (default 10; 0: none)",
    )
    p.add_argument("--out", default="surrogate-check", help="output folder")
    from hailfem.cli.declared import add_declared
    from hailfem.surrogate.design import SurrogateOptions

    g = p.add_argument_group(
        "the study's surrogate options: accepted, so that one set of options (or one --config) "
        "serves a study and its check; the check reads none of them (a held-out stone slower "
        "than the study's --surrogate-min-normal-speed lies outside the box and is refused)"
    )
    add_declared(g, SurrogateOptions)
    add_run_options(p)
    add_solver_options(p)
    p.set_defaults(func=_check)
