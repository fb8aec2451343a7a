"""Stage 2: one stone hitting the rigid target (spec -> mesh -> body -> solver -> result)."""

from hailfem.stone.output import force_csv, plot_stone_force, write_stone_outputs
from hailfem.stone.placement import stone_body
from hailfem.stone.simulate import StoneResult, simulate_stone
from hailfem.stone.spec import (
    MeshOptions,
    StoneModel,
    StoneSpec,
    auto_symmetry,
    choose_symmetry,
    stone_spec,
)

__all__ = [
    "MeshOptions",
    "StoneModel",
    "StoneResult",
    "StoneSpec",
    "auto_symmetry",
    "choose_symmetry",
    "force_csv",
    "plot_stone_force",
    "simulate_stone",
    "stone_body",
    "stone_spec",
    "write_stone_outputs",
]
