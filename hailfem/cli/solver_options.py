"""Command-line options for the stone mesh, the material and every solver setting.

All generated from the declarations (:mod:`hailfem.options`): the model of each slot is a
choice among the registered models, and each model's options appear once (an option two
models share, like the failure delay, is declared once and listed with both).
"""

from __future__ import annotations

import argparse

from hailfem.cli.declared import add_declared, from_args, given
from hailfem.fem import models
from hailfem.fem.material import Material
from hailfem.fem.settings import GROUPS, MODEL_SLOTS, SolverSettings
from hailfem.options import declared_options, flat_name
from hailfem.stone.spec import MeshOptions, StoneModel

__all__ = ["add_solver_options", "settings_from_args", "material_from_args", "model_from_args"]

_D = SolverSettings()
# slots whose model is chosen on the command line (one model each for the others)
_CHOICE_SLOTS = ("failure", "contact", "volumetric")


def _owners(slot: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for m in models.MODELS[slot].values():
        for f, info in declared_options(m.options):
            out.setdefault(flat_name(f, info), []).append(m.name)
    return out


def add_solver_options(p: argparse.ArgumentParser) -> None:
    """Mesh, material and solver options (defaults from the declarations)."""
    add_declared(p.add_argument_group("mesh (sizes relative to g1)"), MeshOptions)
    g = p.add_argument_group("material and solver")
    g.add_argument(
        "--material",
        default="tippmann2013",
        help="material preset or JSON file (default tippmann2013: the paper's ice)",
    )
    for slot in _CHOICE_SLOTS:
        lines = "; ".join(f"{m.name}: {m.doc}" for m in models.MODELS[slot].values())
        g.add_argument(
            f"--{slot}",
            choices=models.names(slot),
            default=None,
            help=f"{slot} model (default {_D.model_name(slot)}). {lines}",
        )
    for name, slot in MODEL_SLOTS.items():
        owners = _owners(slot)
        for m in models.MODELS[slot].values():
            default = getattr(_D, name) if type(getattr(_D, name)) is m.options else None
            notes = {
                k: f"{slot} models {', '.join(v)}"
                for k, v in owners.items()
                if len(models.MODELS[slot]) > 1
            }
            add_declared(g, default if default is not None else m.options, notes=notes)
    for group in GROUPS.values():
        add_declared(g, group)


def settings_from_args(a: argparse.Namespace) -> SolverSettings:
    """The :class:`SolverSettings` the options describe (a UsageError names an option given
    for a model that is not selected)."""
    flat = {}
    for slot in _CHOICE_SLOTS:
        if getattr(a, slot, None):
            flat[slot] = getattr(a, slot)
    for slot in MODEL_SLOTS.values():
        for m in models.MODELS[slot].values():
            flat.update(given(a, m.options))
    for group in GROUPS.values():
        flat.update(given(a, group))
    return SolverSettings.of(**flat)


def material_from_args(a: argparse.Namespace) -> Material:
    return Material.load(a.material)


def model_from_args(a: argparse.Namespace, frame_interval_s: float | None = None) -> StoneModel:
    """The :class:`StoneModel` (material, mesh, settings) every stone of a run shares."""
    settings = settings_from_args(a)
    if frame_interval_s is not None:
        settings = settings.replace_group("output", frame_interval=frame_interval_s)
    return StoneModel(
        material=material_from_args(a),
        mesh=from_args(MeshOptions, a),
        settings=settings,
    )
