"""Stage 2: one stone hitting the rigid target (spec -> mesh -> body -> solver -> result)."""

from hailfem.stone.output import force_csv, plot_stone_force, write_stone_outputs
from hailfem.stone.placement import stone_body
from hailfem.stone.simulate import StoneResult, simulate_stone
from hailfem.stone.spec import StoneSpec, choose_symmetry

__all__ = [
    "StoneResult",
    "StoneSpec",
    "choose_symmetry",
    "force_csv",
    "plot_stone_force",
    "simulate_stone",
    "stone_body",
    "write_stone_outputs",
]
