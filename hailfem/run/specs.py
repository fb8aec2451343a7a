"""From a field's stones to stone specs: only what the force depends on (SPEC section 2)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hailfem.field.model import Field
from hailfem.stone.spec import StoneSpec

__all__ = ["field_stone_specs"]


def field_stone_specs(field: Field, template: StoneSpec) -> list[StoneSpec]:
    """One spec per stone of ``field``: ``template``'s material, mesh and solver options
    with the stone's g1, g2, tilt arccos|cos psi2| and normal speed -v_z.

    Position and precession psi1 do not change the force on an infinite horizontal
    target; the tangential speed matters only with friction.
    """
    specs = []
    for i in range(field.n_stones):
        v = field.velocity[i]
        specs.append(
            replace(
                template,
                g1=float(field.g1[i]),
                g2=float(field.g2[i]),
                tilt=float(field.tilt[i]),
                speed=float(-v[2]),
                tangential_speed=float(np.hypot(v[0], v[1])),
            )
        )
    return specs
