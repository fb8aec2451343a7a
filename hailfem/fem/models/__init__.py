"""The registry of physical models: one module per model, one line per model here.

Each slot of the solver (see :data:`base.SLOTS`) takes one model; a model module defines
its options, its kernel record, how it is packed and its numba stages
(:mod:`hailfem.fem.models.stages`).  Adding a model is a new module plus its line below.
"""

from __future__ import annotations

from importlib import import_module

from hailfem.errors import UsageError
from hailfem.fem.models.base import SLOTS, Model, PackContext

__all__ = ["MODELS", "SLOTS", "Model", "PackContext", "model", "model_of", "names"]

# one line per model (a module of this package defining MODEL), in the order CLI help lists them
_MODULES = (
    "von_mises",
    "nodal_pressure",
    "element_pressure",
    "erosion",
    "crushing",
    "crushed_ice",
    "crushed_plateau",
    "no_failure",
    "bulk_viscosity",
    "kinematic_contact",
    "penalty_contact",
    "panel_contact",
)

MODELS: dict[str, dict[str, Model]] = {slot: {} for slot in SLOTS}
for _name in _MODULES:
    _m = import_module(f"{__name__}.{_name}").MODEL
    MODELS[_m.slot][_m.name] = _m


def names(slot: str) -> tuple[str, ...]:
    """Registered model names of ``slot``."""
    return tuple(MODELS[slot])


def model(slot: str, name: str) -> Model:
    """The model ``name`` of ``slot``; a UsageError names the known ones."""
    try:
        return MODELS[slot][name]
    except KeyError:
        raise UsageError(
            f"{slot} model {name!r} is unknown: use one of {', '.join(names(slot))}"
        ) from None


def model_of(options) -> Model:
    """The model whose options ``options`` are."""
    for models in MODELS.values():
        for m in models.values():
            if type(options) is m.options:  # a model's options may extend another's
                return m
    raise TypeError(f"{type(options).__name__} are no registered model's options")
