"""Failure model ``none``: ice never fails; an inverted element stops the run.

Its failed-element stages are never reached; other models that never crush reuse them.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

from numba import njit

from hailfem.fem import layout as L
from hailfem.fem.models.base import Model, PackContext
from hailfem.fem.tet import FASTMATH

__all__ = ["NoFailureOptions", "NoFailureRecord", "MODEL", "NEVER_CRUSHED"]


@dataclass(frozen=True)
class NoFailureOptions:
    """No options."""


NoFailureRecord = namedtuple("NoFailureRecord", ["unused"])


def pack(options: NoFailureOptions, ctx: PackContext) -> NoFailureRecord:
    return NoFailureRecord(0.0)


@njit(inline="always", fastmath=FASTMATH)
def may_erode(rec):
    return False


@njit(inline="always", fastmath=FASTMATH)
def tension_verdict(rec, solid, e, dt, sxx, syy, szz, sxy, syz, szx, sm, jac):
    return L.ACTIVE


@njit(inline="always", fastmath=FASTMATH)
def failure_prepass(rec, solid, nodes, conn, active, n_active, status):
    return 0.0


@njit(inline="always", fastmath=FASTMATH)
def mark_failed(rec, solid, conn, e, vol_now, jac):
    return 0.0


@njit(inline="always", fastmath=FASTMATH)
def failed_has_deviator(rec):
    return False


@njit(inline="always", fastmath=FASTMATH)
def failed_deviator(
    rec,
    solid,
    e,
    sxx,
    syy,
    szz,
    sxy,
    syz,
    szx,
    exx,
    eyy,
    ezz,
    dxy,
    dyz,
    dzx,
    constitutive,
    rate,
    sm,
    dt,
):
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@njit(inline="always", fastmath=FASTMATH)
def failed_mean_stress(rec, solid, conn, e, jac):
    return 0.0


@njit(inline="always", fastmath=FASTMATH)
def failed_disperses(rec, solid, e, sm, vol_now):
    return False


@njit(inline="always", fastmath=FASTMATH)
def failed_wave_modulus(rec, solid):
    return solid.bulk


@njit(inline="always", fastmath=FASTMATH)
def failed_energy(rec, solid, e, vol0, jac):
    return 0.0


@njit(inline="always", fastmath=FASTMATH)
def failed_leave(rec, solid, conn, e, vol_now, vol0, jac):
    return 0.0, 0.0


@njit(inline="always", fastmath=FASTMATH)
def failed_inverted(rec, conn, e):
    pass


@njit(inline="always", fastmath=FASTMATH)
def keeps_floored(rec):
    return False


@njit(inline="always", fastmath=FASTMATH)
def enter_floor(rec, solid, conn, e, vol_now, vol0, jac, sm):
    return 0.0, 0.0


@njit(inline="always", fastmath=FASTMATH)
def floored_pressure(rec, conn, e):
    return 0.0


@njit(inline="always", fastmath=FASTMATH)
def floored_disperses(rec, e, vol_now):
    return True


# the floor stages of a model whose failed elements leave the mesh at the distortion floor
LEAVES_AT_FLOOR = {
    "keeps_floored": keeps_floored,
    "enter_floor": enter_floor,
    "floored_pressure": floored_pressure,
    "floored_disperses": floored_disperses,
}

# the failure stages of a model that never keeps failed elements in the mesh
NEVER_CRUSHED = {
    "failure_prepass": failure_prepass,
    "mark_failed": mark_failed,
    "failed_has_deviator": failed_has_deviator,
    "failed_deviator": failed_deviator,
    "failed_disperses": failed_disperses,
    "failed_mean_stress": failed_mean_stress,
    "failed_wave_modulus": failed_wave_modulus,
    "failed_energy": failed_energy,
    "failed_leave": failed_leave,
    "failed_inverted": failed_inverted,
    **LEAVES_AT_FLOOR,
}

MODEL = Model(
    slot="failure",
    name="none",
    options=NoFailureOptions,
    record=NoFailureRecord,
    pack=pack,
    stages={"may_erode": may_erode, "tension_verdict": tension_verdict, **NEVER_CRUSHED},
    doc="no tensile failure (the intact-ball bound); an inverted element stops the run",
)
