"""Internal forces of the stone: one compiled pass over the live elements per time step.

The element's kinematics are the solver's own (linear tets, one point):

* velocity gradient from the mid-step configuration ``x - dt/2 v`` and the Hughes-Winget
  rotation of the deviatoric stress: exact for rigid rotations;
* the stable step from the element's smallest altitude, its wave speed and the bulk
  viscosity; an element whose step collapses (or that inverts) leaves the mesh where the
  failure model allows it, else the run stops.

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
from hailfem.fem.energy import dev_energy
from hailfem.fem.models.stages import (
    bulk_viscosity,
    deviatoric_stress,
    failed_deviator,
    failed_disperses,
    failed_energy,
    failed_has_deviator,
    failed_inverted,
    failed_leave,
    failed_mean_stress,
    failed_wave_modulus,
    failure_prepass,
    mark_failed,
    may_erode,
    mean_stress,
    tension_verdict,
    volumetric_energy,
    volumetric_leave,
    volumetric_prepass,
)
from hailfem.fem.tet import FASTMATH, KERNEL, cayley_rotate, max_gradient_norm, tet_gradients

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

    dt_min = np.inf
    d_plastic = 0.0
    d_viscous = 0.0
    half = 0.5 * dt
    for i in range(n_active):
        e = active[i]
        st = status[e]
        if st >= L.GONE:
            continue
        na, nb, nc, nd = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]
        x0, y0, z0 = x[na, 0], x[na, 1], x[na, 2]
        x1, y1, z1 = x[nb, 0], x[nb, 1], x[nb, 2]
        x2, y2, z2 = x[nc, 0], x[nc, 1], x[nc, 2]
        x3, y3, z3 = x[nd, 0], x[nd, 1], x[nd, 2]
        u0, v0, w0 = v[na, 0], v[na, 1], v[na, 2]
        u1, v1, w1 = v[nb, 0], v[nb, 1], v[nb, 2]
        u2, v2, w2 = v[nc, 0], v[nc, 1], v[nc, 2]
        u3, v3, w3 = v[nd, 0], v[nd, 1], v[nd, 2]
        det_end, g = tet_gradients(x0, y0, z0, x1, y1, z1, x2, y2, z2, x3, y3, z3)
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
            status[e] = L.ERODED_INVERTED
            n_gone += 1
            continue
        det_mid, gm = tet_gradients(
            x0 - half * u0,
            y0 - half * v0,
            z0 - half * w0,
            x1 - half * u1,
            y1 - half * v1,
            z1 - half * w1,
            x2 - half * u2,
            y2 - half * v2,
            z2 - half * w2,
            x3 - half * u3,
            y3 - half * v3,
            z3 - half * w3,
        )
        # velocity gradient L_ij = sum_a v_a,i dN_a/dx_j at mid-step
        l00 = u0 * gm[0] + u1 * gm[3] + u2 * gm[6] + u3 * gm[9]
        l01 = u0 * gm[1] + u1 * gm[4] + u2 * gm[7] + u3 * gm[10]
        l02 = u0 * gm[2] + u1 * gm[5] + u2 * gm[8] + u3 * gm[11]
        l10 = v0 * gm[0] + v1 * gm[3] + v2 * gm[6] + v3 * gm[9]
        l11 = v0 * gm[1] + v1 * gm[4] + v2 * gm[7] + v3 * gm[10]
        l12 = v0 * gm[2] + v1 * gm[5] + v2 * gm[8] + v3 * gm[11]
        l20 = w0 * gm[0] + w1 * gm[3] + w2 * gm[6] + w3 * gm[9]
        l21 = w0 * gm[1] + w1 * gm[4] + w2 * gm[7] + w3 * gm[10]
        l22 = w0 * gm[2] + w1 * gm[5] + w2 * gm[8] + w3 * gm[11]
        dxx, dyy, dzz = l00, l11, l22
        dxy, dyz, dzx = 0.5 * (l01 + l10), 0.5 * (l12 + l21), 0.5 * (l20 + l02)
        tr = dxx + dyy + dzz
        t3 = tr / 3.0
        exx, eyy, ezz = dxx - t3, dyy - t3, dzz - t3
        rate_e = math.sqrt(
            2.0
            / 3.0
            * (exx * exx + eyy * eyy + ezz * ezz + 2.0 * (dxy * dxy + dyz * dyz + dzx * dzx))
        )
        vol_mid = det_mid / 6.0
        vol_end = det_end / 6.0
        jac_e = det_end / (6.0 * vol0[e])

        sxx, syy, szz, sxy, syz, szx = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        dpl = 0.0
        smv = 0.0
        if st == L.ACTIVE:
            sxx, syy, szz, sxy, syz, szx = cayley_rotate(
                s[e, 0],
                s[e, 1],
                s[e, 2],
                s[e, 3],
                s[e, 4],
                s[e, 5],
                dt * (l21 - l12) * 0.5,
                dt * (l02 - l20) * 0.5,
                dt * (l10 - l01) * 0.5,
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
                gone, counted = failed_leave(phys.failure, solid, conn, e, vol_end, vol0[e], jac_e)
                if crushed_deviator:
                    gone += dev_energy(
                        vol_end, inv4g, s[e, 0], s[e, 1], s[e, 2], s[e, 3], s[e, 4], s[e, 5]
                    )
                d_eroded += gone
                elastic -= counted
                continue
            if crushed_deviator:
                sxx, syy, szz, sxy, syz, szx = cayley_rotate(
                    s[e, 0],
                    s[e, 1],
                    s[e, 2],
                    s[e, 3],
                    s[e, 4],
                    s[e, 5],
                    dt * (l21 - l12) * 0.5,
                    dt * (l02 - l20) * 0.5,
                    dt * (l10 - l01) * 0.5,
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

        rho_e = rho0[e] / jac_e
        modulus = m_dil if st == L.ACTIVE else failed_wave_modulus(phys.failure, solid)
        c_wave = math.sqrt(modulus / rho_e)
        length = 1.0 / max_gradient_norm(g)
        q_visc, q_speed = bulk_viscosity(phys.viscosity, rho_e, length, c_wave, tr)
        sm_new = smv - q_visc
        dvis = -q_visc * tr * vol_mid * dt

        dt_e = length / (q_speed + math.sqrt(q_speed * q_speed + c_wave * c_wave))
        if dt_e < dt_distorted and erodes:
            status[e] = L.ERODED_DISTORTED
            n_gone += 1
            if st == L.ACTIVE:
                gone, counted = _released(
                    phys, solid, conn, e, vol_end, vol0[e], jac_e, sxx, syy, szz, sxy, syz, szx
                )
            else:
                gone, counted = failed_leave(phys.failure, solid, conn, e, vol_end, vol0[e], jac_e)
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
        else:
            elastic += failed_energy(phys.failure, solid, e, vol0[e], jac_e)
            if crushed_deviator:
                elastic += dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)

        # f_a -= V sigma grad N_a at x_{n+1}
        bxx, byy, bzz = sxx + sm_new, syy + sm_new, szz + sm_new
        for k in range(4):
            node = conn[e, k]
            gx, gy, gz = g[3 * k], g[3 * k + 1], g[3 * k + 2]
            f[node, 0] -= vol_end * (bxx * gx + sxy * gy + szx * gz)
            f[node, 1] -= vol_end * (sxy * gx + byy * gy + syz * gz)
            f[node, 2] -= vol_end * (szx * gx + syz * gy + bzz * gz)
    return dt_min, elastic, d_plastic, d_viscous, d_eroded, n_gone, L.OK, -1
