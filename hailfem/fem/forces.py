"""Internal forces of the stone: one compiled pass over the live elements per time step.

The element's kinematics are the solver's own (linear tets, one point):

* velocity gradient from the mid-step configuration ``x - dt/2 v`` and the Hughes-Winget
  rotation of the deviatoric stress: exact for rigid rotations;
* the stable step from the element's smallest altitude, its wave speed and the bulk
  viscosity; an element whose step collapses (or that inverts) leaves the mesh where the
  failure model allows it, else the run stops.

The elements are taken ``BLOCK`` at a time: :func:`block.block_kinematics` computes the
block's kinematics (both gradients, the rate of deformation, the rotated stress, and the
bulk viscosity and stable step with the wave modulus of each element's status) in one
vectorised loop; what depends on an element's state runs per element below, reading them
(an element that fails in the step computes its viscosity and step again).

Everything else is a stage of the model that fills its slot (:mod:`models.stages`): the
deviatoric stress (constitutive), the mean stress (volumetric), what tension does and
what a failed element carries (failure), the shock viscosity.  The elastic energy is a
state function (``V s:s / 4G`` plus the volumetric energy), plastic and viscous work are
accumulated, and an element that leaves moves the energy it held to the eroded account
(:func:`_released`, the one place that computes it), so the ledger checks itself.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hailfem.fem import layout as L
from hailfem.fem.block import (
    BLOCK,
    R_D,
    R_DET,
    R_DT,
    R_F,
    R_JAC,
    R_LENGTH,
    R_LOADS,
    R_Q_VISC,
    R_RATE,
    R_S_ROT,
    R_SIGMA,
    R_TRACE,
    R_VOL_END,
    R_VOL_MID,
    block_forces,
    block_kinematics,
)
from hailfem.fem.energy import dev_energy
from hailfem.fem.models.stages import (
    bulk_viscosity,
    deviatoric_stress,
    enter_floor,
    failed_deviator,
    failed_disperses,
    failed_energy,
    failed_has_deviator,
    failed_inverted,
    failed_leave,
    failed_mean_stress,
    failed_wave_modulus,
    failure_prepass,
    floored_disperses,
    floored_pressure,
    keeps_floored,
    mark_failed,
    may_erode,
    mean_stress,
    tension_verdict,
    volumetric_energy,
    volumetric_leave,
    volumetric_prepass,
)
from hailfem.fem.tet import FASTMATH, KERNEL

__all__ = ["internal_forces"]


@njit(fastmath=FASTMATH, _nrt=False)
def _released(phys, solid, conn, e, vol, vol0, jac, sxx, syy, szz, sxy, syz, szx):
    """``(eroded, counted)``: the energy intact ``e`` holds as it leaves at volume ``vol``
    with deviator ``s``, and the part of it the step already counted as elastic (J)."""
    dev = dev_energy(vol, solid.inv4g, sxx, syy, szz, sxy, syz, szx)
    released, counted = volumetric_leave(phys.volumetric, solid, conn, e, vol, vol0, jac)
    return dev + released, counted


@njit(**KERNEL)
def internal_forces(nodes, elements, solid, control, phys, dt, ledger):
    """Add the internal forces at ``x`` (time n+1) to ``f`` and update the element state.

    ``ledger``: also sum the elastic energy the elements hold (a state function, needed
    only where the ledger is read, at the end of an output interval).

    Returns ``(dt_stable, elastic, d_plastic, d_viscous, d_eroded, n_gone, code, element)``:
    the smallest element stable step (no safety factor), the elastic energy, this step's
    plastic and viscous dissipation and eroded energy (J), the number of elements that left
    the mesh, an error code of :mod:`layout` and the element it names.
    """
    x, v, f = nodes.x, nodes.v, nodes.f
    conn, vol0, rho0, s, sm = elements.conn, elements.vol0, elements.rho0, elements.s, elements.sm
    status, active = elements.status, elements.active
    n_active = elements.n_active[0]
    m_dil, inv4g = solid.m_dil, solid.inv4g
    dt_distorted, dt_collapsed = control.dt_distorted, control.dt_collapsed
    erodes = may_erode(phys.failure)
    d_eroded = 0.0

    code, bad, n_gone, elastic = volumetric_prepass(
        phys.volumetric, solid, nodes, conn, vol0, active, n_active, status, erodes
    )
    if code != L.OK:
        return 0.0, 0.0, 0.0, 0.0, d_eroded, n_gone, code, bad
    elastic += failure_prepass(phys.failure, solid, nodes, conn, active, n_active, status)
    crushed_deviator = failed_has_deviator(phys.failure)
    failed_m = failed_wave_modulus(phys.failure, solid)
    plateau = keeps_floored(phys.failure)  # a constant: the floored branches compile away

    dt_min = np.inf
    d_plastic = 0.0
    d_viscous = 0.0
    kin = elements.scratch
    for start in range(0, n_active, BLOCK):
        m = min(BLOCK, n_active - start)
        block_kinematics(
            x,
            v,
            conn,
            s,
            vol0,
            rho0,
            status,
            active,
            start,
            m,
            dt,
            m_dil,
            failed_m,
            phys.viscosity,
            kin,
        )
        for j in range(m):
            kin[R_LOADS * BLOCK + j] = 0.0  # 1 once it stays in the mesh and loads its nodes
            e = active[start + j]
            st = status[e]
            if st >= L.GONE:
                continue
            st_start = st
            det_end = kin[R_DET * BLOCK + j]
            if det_end <= 0.0:
                if not erodes:
                    return 0.0, 0.0, 0.0, 0.0, d_eroded, n_gone, L.INVERTED, e
                if st == L.ACTIVE or crushed_deviator:
                    # no current volume: what it held, at its reference volume
                    d_eroded += dev_energy(
                        vol0[e], inv4g, s[e, 0], s[e, 1], s[e, 2], s[e, 3], s[e, 4], s[e, 5]
                    )
                if st == L.FAILED:
                    failed_inverted(phys.failure, conn, e)
                if plateau and st == L.FLOORED and kin[R_VOL_MID * BLOCK + j] > 0.0:
                    # its last stress's half of the trapezoid
                    d_plastic += (
                        0.5 * sm[e] * kin[R_TRACE * BLOCK + j] * kin[R_VOL_MID * BLOCK + j] * dt
                    )
                status[e] = L.ERODED_INVERTED
                n_gone += 1
                continue
            exx, eyy, ezz = (
                kin[R_D * BLOCK + j],
                kin[(R_D + 1) * BLOCK + j],
                kin[(R_D + 2) * BLOCK + j],
            )
            dxy, dyz, dzx = (
                kin[(R_D + 3) * BLOCK + j],
                kin[(R_D + 4) * BLOCK + j],
                kin[(R_D + 5) * BLOCK + j],
            )
            tr = kin[R_TRACE * BLOCK + j]
            rate_e = kin[R_RATE * BLOCK + j]
            vol_mid = kin[R_VOL_MID * BLOCK + j]
            vol_end = kin[R_VOL_END * BLOCK + j]
            jac_e = kin[R_JAC * BLOCK + j]

            sxx, syy, szz, sxy, syz, szx = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
            dpl = 0.0
            smv = 0.0
            if st == L.ACTIVE:
                sxx, syy, szz, sxy, syz, szx = (
                    kin[R_S_ROT * BLOCK + j],
                    kin[(R_S_ROT + 1) * BLOCK + j],
                    kin[(R_S_ROT + 2) * BLOCK + j],
                    kin[(R_S_ROT + 3) * BLOCK + j],
                    kin[(R_S_ROT + 4) * BLOCK + j],
                    kin[(R_S_ROT + 5) * BLOCK + j],
                )
                sxx, syy, szz, sxy, syz, szx, deps, y_mean = deviatoric_stress(
                    phys.constitutive,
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
                    rate_e,
                    dt,
                )
                if deps > 0.0:
                    dpl = vol_mid * y_mean * deps
                smv = mean_stress(phys.volumetric, solid, conn, e, jac_e)
                verdict = tension_verdict(
                    phys.failure, solid, e, dt, sxx, syy, szz, sxy, syz, szx, smv, jac_e
                )
                if verdict != L.ACTIVE:
                    gone, counted = _released(
                        phys, solid, conn, e, vol_end, vol0[e], jac_e, sxx, syy, szz, sxy, syz, szx
                    )
                    d_eroded += gone
                    elastic -= counted
                    if verdict == L.ERODED:
                        status[e] = L.ERODED
                        n_gone += 1
                        continue
                    st = L.FAILED
                    status[e] = L.FAILED
                    mixed = mark_failed(phys.failure, solid, conn, e, vol_end, jac_e)
                    d_eroded += mixed
                    elastic -= mixed
                    # the failed element starts from no stress: what it held was released above
                    sxx = syy = szz = sxy = syz = szx = 0.0
                    smv = failed_mean_stress(phys.failure, solid, conn, e, jac_e)
            elif st == L.FAILED:
                smv = failed_mean_stress(phys.failure, solid, conn, e, jac_e)
                if failed_disperses(phys.failure, solid, e, smv, vol_end):
                    status[e] = L.ERODED_DISPERSED
                    n_gone += 1
                    gone, counted = failed_leave(
                        phys.failure, solid, conn, e, vol_end, vol0[e], jac_e
                    )
                    if crushed_deviator:
                        gone += dev_energy(
                            vol_end, inv4g, s[e, 0], s[e, 1], s[e, 2], s[e, 3], s[e, 4], s[e, 5]
                        )
                    d_eroded += gone
                    elastic -= counted
                    continue
                if crushed_deviator:
                    sxx, syy, szz, sxy, syz, szx = (
                        kin[R_S_ROT * BLOCK + j],
                        kin[(R_S_ROT + 1) * BLOCK + j],
                        kin[(R_S_ROT + 2) * BLOCK + j],
                        kin[(R_S_ROT + 3) * BLOCK + j],
                        kin[(R_S_ROT + 4) * BLOCK + j],
                        kin[(R_S_ROT + 5) * BLOCK + j],
                    )
                    sxx, syy, szz, sxy, syz, szx, deps, y_mean = failed_deviator(
                        phys.failure,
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
                        phys.constitutive,
                        rate_e,
                        smv,
                        dt,
                    )
                    if deps > 0.0:
                        dpl = vol_mid * y_mean * deps
            elif plateau and st == L.FLOORED:
                if floored_disperses(phys.failure, e, vol_end):
                    status[e] = L.ERODED_DISPERSED
                    n_gone += 1
                    d_plastic += 0.5 * sm[e] * tr * vol_mid * dt  # its last stress's half
                    continue

            if plateau and st == L.FLOORED:
                q_visc, dt_e = 0.0, np.inf  # no stiffness of its own: it sets no step
            elif st == st_start:  # the block computed them with this status's wave modulus
                q_visc = kin[R_Q_VISC * BLOCK + j]
                dt_e = kin[R_DT * BLOCK + j]
            else:  # it failed in this step
                rho_e = rho0[e] / jac_e
                c_wave = math.sqrt(failed_m / rho_e)
                length = kin[R_LENGTH * BLOCK + j]
                q_visc, q_speed = bulk_viscosity(phys.viscosity, rho_e, length, c_wave, tr)
                dt_e = length / (q_speed + math.sqrt(q_speed * q_speed + c_wave * c_wave))
            sm_new = smv - q_visc
            dvis = -q_visc * tr * vol_mid * dt

            if plateau and st == L.FAILED and dt_e < dt_distorted:
                status[e] = L.FLOORED
                gone, counted = enter_floor(
                    phys.failure, solid, conn, e, vol_end, vol0[e], jac_e, smv
                )
                if crushed_deviator:
                    gone += dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)
                d_eroded += gone
                elastic -= counted
                st = L.FLOORED
                sxx = syy = szz = sxy = syz = szx = 0.0
                q_visc, dt_e = 0.0, np.inf
            if plateau and st == L.FLOORED:
                # resists compression with its plateau pressure, carries nothing in expansion
                sm_new = -floored_pressure(phys.failure, conn, e) if tr < 0.0 else 0.0
                # the work of its stress over the step, trapezoidal as the ledger counts the
                # nodal forces': the step it enters, the crushed stress's half was released
                sm_old = sm[e] if st_start == L.FLOORED else 0.0
                dpl = 0.5 * (sm_old + sm_new) * tr * vol_mid * dt
                dvis = 0.0
            if dt_e < dt_distorted and erodes:
                status[e] = L.ERODED_DISTORTED
                n_gone += 1
                if st == L.ACTIVE:
                    gone, counted = _released(
                        phys, solid, conn, e, vol_end, vol0[e], jac_e, sxx, syy, szz, sxy, syz, szx
                    )
                else:
                    gone, counted = failed_leave(
                        phys.failure, solid, conn, e, vol_end, vol0[e], jac_e
                    )
                    if crushed_deviator:
                        gone += dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)
                d_eroded += gone
                elastic -= counted
                continue
            if dt_e < dt_collapsed:
                return 0.0, 0.0, 0.0, 0.0, d_eroded, n_gone, L.STEP_COLLAPSED, e
            if dt_e < dt_min:
                dt_min = dt_e

            s[e, 0], s[e, 1], s[e, 2], s[e, 3], s[e, 4], s[e, 5] = sxx, syy, szz, sxy, syz, szx
            sm[e] = sm_new
            d_plastic += dpl
            d_viscous += dvis
            if not ledger:
                pass
            elif st == L.ACTIVE:
                elastic += dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)
                elastic += volumetric_energy(phys.volumetric, solid, vol0[e], jac_e)
            elif plateau and st == L.FLOORED:
                pass  # holds no energy
            else:
                elastic += failed_energy(phys.failure, solid, e, vol0[e], jac_e)
                if crushed_deviator:
                    elastic += dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)

            # the Cauchy stress, for the block's nodal forces
            kin[R_SIGMA * BLOCK + j] = sxx + sm_new
            kin[(R_SIGMA + 1) * BLOCK + j] = syy + sm_new
            kin[(R_SIGMA + 2) * BLOCK + j] = szz + sm_new
            kin[(R_SIGMA + 3) * BLOCK + j] = sxy
            kin[(R_SIGMA + 4) * BLOCK + j] = syz
            kin[(R_SIGMA + 5) * BLOCK + j] = szx
            kin[R_LOADS * BLOCK + j] = 1.0
        # f_a -= V sigma grad N_a at x_{n+1}, in the elements' order
        block_forces(m, kin)
        for j in range(m):
            if kin[R_LOADS * BLOCK + j] != 0.0:
                e = active[start + j]
                for k in range(4):
                    node = conn[e, k]
                    f[node, 0] -= kin[(R_F + 3 * k) * BLOCK + j]
                    f[node, 1] -= kin[(R_F + 3 * k + 1) * BLOCK + j]
                    f[node, 2] -= kin[(R_F + 3 * k + 2) * BLOCK + j]
    return dt_min, elastic, d_plastic, d_viscous, d_eroded, n_gone, L.OK, -1
