"""Failure model ``crush-plateau``: ``crush``, whose crushed ice stays in the mesh past the
distortion floor as a compression-only plateau.

Under ``crush`` a crushed element whose stable step falls below the distortion floor
(``time_step.distortion_erosion``) leaves the mesh; its mass stays as particles, which
carry no load between the stone and the target.  On fast flat stones that pile carries load:
their 50 us-mean peaks fall as the floor rises (``validation/time_step`` measures both
models against the converged floor; the README's distortion-floor row renders the numbers).
Here such an element stays in the mesh (status ``floored``):

* it leaves the crushed nodal average as under ``crush``, so it adds no stiffness and sets
  no step (its own step is the one that fell below the floor);
* it resists further compression with the pressure of the pile around it, the mean of its
  nodes' crushed mean stress, and at least the pressure it carried when it reached the
  floor; in expansion it carries nothing, and it has no deviator;
* the work its stress does goes to the plastic account (trapezoidal over the step, as the
  ledger counts the nodal forces' work): dissipated while it is compressed, and only the
  step on which compression turns to expansion gives a little back;
* it leaves once it inverts or has grown beyond ``dispersed_dilation`` times its volume at
  failure.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from hailfem.fem.models import crushed_ice
from hailfem.fem.models.base import Model, PackContext
from hailfem.fem.tet import FASTMATH

__all__ = ["CrushedPlateauOptions", "CrushedPlateauRecord", "MODEL"]


@dataclass(frozen=True)
class CrushedPlateauOptions(crushed_ice.CrushedIceOptions):
    """``crush``'s options (its sources in ``hailfem/data/ice_fracture.json``)."""


CrushedPlateauRecord = namedtuple(
    "CrushedPlateauRecord", [*crushed_ice.CrushedIceRecord._fields, "floor_pressure"]
)
CrushedPlateauRecord.__doc__ = """``crush``'s record and, per element, the plateau pressure
of a floored element (E,) Pa."""


def pack(options: CrushedPlateauOptions, ctx: PackContext) -> CrushedPlateauRecord:
    return CrushedPlateauRecord(*crushed_ice.pack(options, ctx), np.zeros(ctx.n_elements))


@njit(inline="always", fastmath=FASTMATH)
def failure_prepass(rec, solid, nodes, conn, active, n_active, status):
    energy = crushed_ice.failure_prepass(rec, solid, nodes, conn, active, n_active, status)
    if energy == 0.0:
        # no node of the crushed phase under compression: the pile carries nothing a floored
        # element could take up (with no crushed element left, crush's prepass keeps the
        # last mean stress at the nodes)
        awake, c_sm = nodes.awake, rec.c_sm
        for i in range(nodes.n_awake[0]):
            c_sm[awake[i]] = 0.0
    return energy


@njit(inline="always", fastmath=FASTMATH)
def keeps_floored(rec):
    return True


@njit(inline="always", fastmath=FASTMATH)
def enter_floor(rec, solid, conn, e, vol_now, vol0, jac, sm):
    rec.floor_pressure[e] = max(-sm, 0.0)
    return crushed_ice.failed_leave(rec, solid, conn, e, vol_now, vol0, jac)


@njit(inline="always", fastmath=FASTMATH)
def floored_pressure(rec, conn, e):
    c = rec.c_sm
    pile = -0.25 * (c[conn[e, 0]] + c[conn[e, 1]] + c[conn[e, 2]] + c[conn[e, 3]])
    return max(rec.floor_pressure[e], pile)


@njit(inline="always", fastmath=FASTMATH)
def floored_disperses(rec, e, vol_now):
    return vol_now >= rec.dilation * rec.v_fail[e]


MODEL = Model(
    slot="failure",
    name="crush-plateau",
    options=CrushedPlateauOptions,
    record=CrushedPlateauRecord,
    pack=pack,
    stages={
        **crushed_ice.MODEL.stages,
        "failure_prepass": failure_prepass,
        "keeps_floored": keeps_floored,
        "enter_floor": enter_floor,
        "floored_pressure": floored_pressure,
        "floored_disperses": floored_disperses,
    },
    doc="crush, whose crushed ice past the distortion floor stays as a compression-only "
    "plateau at the pressure it carried there",
)
