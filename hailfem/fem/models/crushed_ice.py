"""Failure model ``crush``: cracks that grow at the crack speed turn ice into crushed ice
that keeps carrying compression.

**Damage on a physical scale.**  An intact element whose own largest principal stress
(its deviator plus the mean stress of its own volume ratio, not a nodal average) exceeds
the tensile strength accumulates damage ``D += v_c dt / l``: a crack running at the
measured crack speed ``v_c`` across the element's size ``l``.  ``D`` never heals (it is
accumulated, not a count of consecutive steps); at ``D = 1`` the element has failed.  A
failure front therefore moves through the mesh at ``v_c`` whatever the element size; a
fixed delay instead suppresses more failure on every refinement (issue 9).

**Crushed ice.**  A failed element stays in the mesh as granular ice
(Isakov et al. 2019: fractured ice carries compressive load):

* mean stress from a nodal average of the crushed elements' own volume ratios (so that
  its plastic flow does not lock), compression only: ``p = -K ln J / J`` for ``J < 1``;
  an element joins that average stress-free at the volume it failed at;
* a deviator limited by friction, Drucker-Prager ``q <= M p`` with ``M = 6 sin(phi) /
  (3 - sin(phi))`` (no cohesion) and never above the intact, rate-dependent yield: shear
  flow dissipates energy, so the crushed pile does not spring back.

It leaves the mesh (its mass stays as particles) when it is too distorted to integrate
(``time_step.distortion_erosion``) or when it has fallen apart: no compression at its
nodes and grown beyond ``dispersed_dilation`` times its volume at failure (loose fragments
carry nothing a particle does not).  Each is recorded as its own status.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit

from hailfem.data import load_json
from hailfem.fem import layout as L
from hailfem.fem.energy import u_vol
from hailfem.fem.models.base import Model, PackContext
from hailfem.fem.models.no_failure import LEAVES_AT_FLOOR
from hailfem.fem.models.nodal_pressure import _det6
from hailfem.fem.models.stages import yield_floor, yield_stress
from hailfem.fem.models.von_mises import radial_return
from hailfem.fem.tet import FASTMATH
from hailfem.options import option, validate_options

__all__ = ["CrushedIceOptions", "CrushedIceRecord", "MODEL", "friction_slope"]

_ICE = load_json("ice_fracture.json")


@dataclass(frozen=True)
class CrushedIceOptions:
    """Tensile strength, crack speed and the friction angle of crushed ice (defaults and
    sources in ``hailfem/data/ice_fracture.json``)."""

    tensile_strength_Pa: float = option(
        _ICE["tensile_strength_Pa"]["value"],
        unit="Pa",
        low=0.0,
        high=1e8,
        low_open=True,
        cli="--tensile-strength",
        cli_unit="MPa",
        cli_scale=1e-6,
        label="tensile strength",
        help="largest principal stress intact ice carries before cracks grow",
    )
    crack_speed_m_per_s: float = option(
        _ICE["crack_speed_m_per_s"]["value"],
        unit="m/s",
        low=0.0,
        high=1e4,
        low_open=True,
        cli="--crack-speed",
        label="crack speed",
        help="speed of the cracks that break an element in tension",
    )
    friction_angle_deg: float = option(
        _ICE["crushed_friction_angle_deg"]["value"],
        unit="deg",
        low=0.0,
        high=60.0,
        cli="--crushed-friction-angle",
        label="crushed friction angle",
        help="internal friction angle of crushed ice (Drucker-Prager, no cohesion)",
    )
    dispersed_dilation: float = option(
        1.1,
        low=1.0,
        high=3.0,
        low_open=True,
        cli="--dispersed-dilation",
        label="dispersed dilation",
        help="a crushed element under no compression that has grown by this factor beyond its "
        "volume at failure has fallen apart: it leaves the mesh as particles",
    )

    def __post_init__(self) -> None:
        validate_options(self)


def friction_slope(friction_angle_deg: float) -> float:
    """Drucker-Prager slope ``M = 6 sin(phi) / (3 - sin(phi))`` (q <= M p), matching
    Mohr-Coulomb on the compression meridian."""
    s = math.sin(math.radians(friction_angle_deg))
    return 6.0 * s / (3.0 - s)


CrushedIceRecord = namedtuple(
    "CrushedIceRecord",
    [
        "strength",
        "speed",
        "slope",
        "dilation",
        "length",
        "damage",
        "v_fail",
        "c_vref",
        "c_vcur",
        "c_sm",
    ],
)
CrushedIceRecord.__doc__ = """Tensile strength (Pa), crack speed (m/s), friction slope M,
dispersed dilation;
per element: crack length (E,) m, damage (E,), volume at failure (E,) m^3; per node: the
crushed phase's reference and current volumes (N,) m^3 and its mean stress (N,) Pa."""


def pack(options: CrushedIceOptions, ctx: PackContext) -> CrushedIceRecord:
    b = ctx.body
    # edge of the regular tetrahedron of the element's volume: the distance a crack crosses
    length = np.cbrt(6.0 * np.sqrt(2.0) * b.element_volume)
    return CrushedIceRecord(
        float(options.tensile_strength_Pa),
        float(options.crack_speed_m_per_s),
        friction_slope(options.friction_angle_deg),
        float(options.dispersed_dilation),
        length,
        np.zeros(b.n_elements),
        np.zeros(b.n_elements),
        np.zeros(b.n_nodes),
        np.zeros(b.n_nodes),
        np.zeros(b.n_nodes),
    )


@njit(inline="always", fastmath=FASTMATH)
def may_erode(rec):
    return True


@njit(inline="always", fastmath=FASTMATH)
def _largest_principal_deviator(sxx, syy, szz, sxy, syz, szx, ss):
    """Largest eigenvalue of a deviator (trigonometric form; ``ss`` = s:s > 0)."""
    j2 = 0.5 * ss
    j3 = (
        sxx * (syy * szz - syz * syz)
        - sxy * (sxy * szz - syz * szx)
        + szx * (sxy * syz - syy * szx)
    )
    r = 1.5 * math.sqrt(3.0) * j3 / (j2 * math.sqrt(j2))
    r = min(1.0, max(-1.0, r))
    return 2.0 * math.sqrt(j2 / 3.0) * math.cos(math.acos(r) / 3.0)


@njit(inline="always", fastmath=FASTMATH)
def tension_verdict(rec, solid, e, dt, sxx, syy, szz, sxy, syz, szx, sm, jac):
    ss = sxx * sxx + syy * syy + szz * szz + 2.0 * (sxy * sxy + syz * syz + szx * szx)
    # ln J / J <= J - 1: most elements are decided here without a log or a square root
    margin = rec.strength - solid.bulk * max(jac - 1.0, 0.0)
    if margin > 0.0 and 2.0 / 3.0 * ss <= margin * margin:
        return L.ACTIVE
    own = solid.bulk * math.log(jac) / jac
    # the largest principal deviator is at most sqrt(2/3 s:s): most elements stop here
    if own + math.sqrt(2.0 / 3.0 * ss) <= rec.strength:
        return L.ACTIVE
    s1 = own + (_largest_principal_deviator(sxx, syy, szz, sxy, syz, szx, ss) if ss > 0 else 0.0)
    if s1 <= rec.strength:
        return L.ACTIVE
    rec.damage[e] += rec.speed * dt / rec.length[e]
    return L.FAILED if rec.damage[e] >= 1.0 else L.ACTIVE


@njit(inline="always", fastmath=FASTMATH)
def failure_prepass(rec, solid, nodes, conn, active, n_active, status):
    x, awake, n_awake = nodes.x, nodes.awake, nodes.n_awake[0]
    c_vref, c_vcur, c_sm = rec.c_vref, rec.c_vcur, rec.c_sm
    for i in range(n_awake):
        c_vcur[awake[i]] = 0.0
    any_failed = False
    for i in range(n_active):
        e = active[i]
        if status[e] != L.FAILED:
            continue
        any_failed = True
        a, b, c, d = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]
        det = _det6(x, a, b, c, d)
        if det > 0.0:  # an inverted element leaves in the element loop
            q = det / 24.0
            c_vcur[a] += q
            c_vcur[b] += q
            c_vcur[c] += q
            c_vcur[d] += q
    energy = 0.0
    if not any_failed:
        return energy
    bulk = solid.bulk
    for i in range(n_awake):
        a = awake[i]
        c_sm[a] = 0.0
        if c_vref[a] > 0.0 and c_vcur[a] > 0.0:
            jac = c_vcur[a] / c_vref[a]
            if jac < 1.0:  # compression only
                c_sm[a] = bulk * math.log(jac) / jac
                energy += c_vref[a] * u_vol(bulk, jac)
    return energy


@njit(inline="always", fastmath=FASTMATH)
def _node_energy(bulk, vref, vcur):
    if vref > 0.0 and vcur > 0.0:
        jac = vcur / vref
        if jac < 1.0:
            return vref * u_vol(bulk, jac)
    return 0.0


@njit(inline="always", fastmath=FASTMATH)
def mark_failed(rec, solid, conn, e, vol_now, jac):
    """Join the crushed phase stress-free: the nodes' share grows by a quarter of the
    element's current volume; mixing it in lowers their compression, and that energy is
    dissipated (returned)."""
    rec.v_fail[e] = vol_now
    share = 0.25 * vol_now
    dissipated = 0.0
    for k in range(4):
        a = conn[e, k]
        before = _node_energy(solid.bulk, rec.c_vref[a], rec.c_vcur[a])
        rec.c_vref[a] += share
        rec.c_vcur[a] += share
        dissipated += before - _node_energy(solid.bulk, rec.c_vref[a], rec.c_vcur[a])
    return dissipated


@njit(inline="always", fastmath=FASTMATH)
def failed_has_deviator(rec):
    return True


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
    k2 = 2.0 * solid.shear * dt
    sxx += k2 * exx
    syy += k2 * eyy
    szz += k2 * ezz
    sxy += k2 * dxy
    syz += k2 * dyz
    szx += k2 * dzx
    # friction: the flow stress grows with the pressure the grains carry, up to intact yield
    flow = rec.slope * max(-sm, 0.0)
    if flow > yield_floor(constitutive, e):  # only then can the rate-dependent cap bind
        flow = min(flow, yield_stress(constitutive, e, rate))
    if flow <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    sxx, syy, szz, sxy, syz, szx, deps, _ = radial_return(
        sxx, syy, szz, sxy, syz, szx, flow, solid.shear, 0.0
    )
    return sxx, syy, szz, sxy, syz, szx, deps, flow


@njit(inline="always", fastmath=FASTMATH)
def failed_mean_stress(rec, solid, conn, e, jac):
    c = rec.c_sm
    return 0.25 * (c[conn[e, 0]] + c[conn[e, 1]] + c[conn[e, 2]] + c[conn[e, 3]])


@njit(inline="always", fastmath=FASTMATH)
def failed_disperses(rec, solid, e, sm, vol_now):
    # no compression at its nodes and grown well beyond its volume when it broke: its
    # fragments have separated
    return sm >= 0.0 and vol_now >= rec.dilation * rec.v_fail[e]


@njit(inline="always", fastmath=FASTMATH)
def failed_wave_modulus(rec, solid):
    return solid.m_dil  # the grains keep their shear stiffness in unloading


@njit(inline="always", fastmath=FASTMATH)
def failed_energy(rec, solid, e, vol0, jac):
    return 0.0  # the prepass counts the crushed phase's volumetric energy at the nodes


@njit(inline="always", fastmath=FASTMATH)
def failed_leave(rec, solid, conn, e, vol_now, vol0, jac):
    """Leave the crushed average at the nodes' current volume ratio (no pressure jump)."""
    share = 0.25 * vol_now
    released = 0.0
    for k in range(4):
        a = conn[e, k]
        vref, vcur = rec.c_vref[a], rec.c_vcur[a]
        if vref > 0.0 and vcur > 0.0:
            jn = vcur / vref
            dv = share / jn
            if jn < 1.0:
                released += dv * u_vol(solid.bulk, jn)
            rec.c_vref[a] = max(vref - dv, 0.0)
            rec.c_vcur[a] = max(vcur - share, 0.0)
    return released, released


@njit(inline="always", fastmath=FASTMATH)
def failed_inverted(rec, conn, e):
    for k in range(4):
        a = conn[e, k]
        rec.c_vref[a] = max(rec.c_vref[a] - 0.25 * rec.v_fail[e], 0.0)


MODEL = Model(
    slot="failure",
    name="crush",
    options=CrushedIceOptions,
    record=CrushedIceRecord,
    pack=pack,
    stages={
        "may_erode": may_erode,
        "failure_prepass": failure_prepass,
        "tension_verdict": tension_verdict,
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
    },
    doc="cracks grow at the crack speed under principal tension; crushed ice keeps "
    "compression and frictional strength",
)
