"""Internal forces of the stone: one compiled pass over the live elements per time step.

Formulation (linear tets, one point):

* velocity gradient from the mid-step configuration ``x - dt/2 v`` and the
  Hughes-Winget rotation of the deviatoric stress: exact for rigid rotations;
* hypoelastic deviator ``s += 2 G dev(D) dt`` with a von Mises radial return whose
  yield is scaled by the rate table at the *total* equivalent deviatoric strain
  rate (known before the return, so no iteration; it is also what the OpenRadioss
  reference uses);
* mean stress from an averaged nodal volume ratio (Bonet & Burton's nodal-pressure
  tet): each node's J is the current volume of the intact elements around it over
  its reference volume, ``sigma_m = K ln J / J`` at the nodes (the derivative of
  ``U(J) = K (ln J)^2 / 2``), averaged over the element's four nodes.  Isochoric
  plastic flow then no longer locks the mesh; ``nodal_pressure = 0`` gives the
  plain element-J tet for comparison.  Nodal reference volumes are state: when an
  element leaves the average (eroded or crushed) its share is removed at the
  node's current J, so the neighbours' pressure does not jump (a jump would create
  energy);
* bulk viscosity (linear + quadratic) in compression;
* tensile failure: hydrostatic tension above the failure pressure for longer than
  the failure delay either erodes the element (all stiffness gone) or crushes it
  (no deviatoric strength; pressure from its own J with the compression-only
  energy ``U(J)`` for J < 1, 0 otherwise).

The elastic energy is a state function (``V s:s / 4G`` plus the volumetric ``U``),
plastic (``sigma_y d eps_p``) and viscous (``-q tr D``) dissipation are
accumulated, and eroding or crushing moves the state energy it removes to the
eroded account; the ledger therefore checks itself (see ``hailfem.fem.solve``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hailfem.fem.constitutive import radial_return, table_ratio
from hailfem.fem.layout import (
    ACTIVE,
    BULK,
    DENSITY,
    DISTORTION,
    DT_REF,
    ERODE_DISTORTED,
    ERODED,
    FAIL_DELAY,
    FAIL_ERODE,
    FAIL_NONE,
    FAILED,
    FAILURE_MODE,
    HARDENING,
    INVERTED,
    MIN_STEP,
    NODAL_PRESSURE,
    OK,
    Q_LIN,
    Q_QUAD,
    SHEAR,
    STEP_COLLAPSED,
    TENSION,
    YIELD,
)
from hailfem.fem.tet import FASTMATH, cayley_rotate, max_gradient_norm, tet_gradients

__all__ = ["internal_forces"]


@njit(inline="always", fastmath=FASTMATH)
def _det6(x, a, b, c, d):
    e1x, e1y, e1z = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
    e2x, e2y, e2z = x[c, 0] - x[a, 0], x[c, 1] - x[a, 1], x[c, 2] - x[a, 2]
    e3x, e3y, e3z = x[d, 0] - x[a, 0], x[d, 1] - x[a, 1], x[d, 2] - x[a, 2]
    return (
        e1x * (e2y * e3z - e2z * e3y)
        + e1y * (e2z * e3x - e2x * e3z)
        + e1z * (e2x * e3y - e2y * e3x)
    )


@njit(inline="always", fastmath=FASTMATH)
def _u_vol(bulk, jac):
    lj = math.log(jac)
    return 0.5 * bulk * lj * lj


@njit(inline="always", fastmath=FASTMATH)
def _leave_average(conn, e, vol_now, bulk, node_vref, node_vcur):
    """Take element ``e`` out of the nodal average at the nodes' current J; returns
    the volumetric energy its share held (J)."""
    share = 0.25 * vol_now
    released = 0.0
    for k in range(4):
        a = conn[e, k]
        if node_vref[a] > 0.0 and node_vcur[a] > 0.0:
            jac = node_vcur[a] / node_vref[a]
            dv = share / jac
            released += dv * _u_vol(bulk, jac)
            node_vref[a] = max(node_vref[a] - dv, 0.0)
            node_vcur[a] = max(node_vcur[a] - share, 0.0)
    return released


@njit(fastmath=FASTMATH, cache=True, nogil=True)
def internal_forces(
    x,
    v,
    dt,
    f,
    conn,
    vol0,
    active,
    n_active,
    s,
    sm,
    eps_p,
    rate,
    status,
    t_tens,
    j_fail,
    node_vref,
    node_vcur,
    node_sm,
    log_rates,
    ratios,
    par,
    ipar,
):
    """Add the internal forces at ``x`` (time n+1) to ``f`` and update element state.

    x, v, f: (N, 3) positions at n+1, velocities at n+1/2, force accumulator.
    conn: (E, 4) int32; vol0: (E,) reference volumes; active[:n_active]: live elements.
    s: (E, 6) deviatoric Cauchy stress (xx, yy, zz, xy, yz, zx); sm: (E,) mean stress.
    eps_p, rate, t_tens: (E,) plastic strain, equivalent strain rate (1/s), time
    spent in tension (s); j_fail: (E,) volume ratio at which a crushed element
    failed (its compression is measured from there); status: (E,) int8.
    node_vref: (N,) nodal reference volumes (state); node_vcur, node_sm: (N,) scratch.

    Returns ``(dt_stable, elastic, d_plastic, d_viscous, d_eroded, n_eroded, code, element)``:
    the smallest element stable step (no safety factor), the elastic energy, this
    step's plastic and viscous dissipation and eroded energy, the number of
    elements eroded, an error code and the element it names.
    """
    bulk, shear, rho0 = par[BULK], par[SHEAR], par[DENSITY]
    y0, hard, p_tension = par[YIELD], par[HARDENING], par[TENSION]
    c_quad, c_lin = par[Q_QUAD], par[Q_LIN]
    fail_delay = par[FAIL_DELAY]
    dt_distorted = par[DISTORTION] * par[DT_REF]
    dt_collapsed = par[MIN_STEP] * par[DT_REF]
    mode = ipar[FAILURE_MODE]
    nodal = ipar[NODAL_PRESSURE] == 1
    erode_distorted = ipar[ERODE_DISTORTED] == 1
    m_dil = bulk + 4.0 / 3.0 * shear
    n_nodes = x.shape[0]
    n_eroded = 0
    d_eroded = 0.0
    elastic = 0.0

    if nodal:
        for a in range(n_nodes):
            node_vcur[a] = 0.0
        for i in range(n_active):
            e = active[i]
            if status[e] != ACTIVE:
                continue
            a, b, c, d = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]
            det = _det6(x, a, b, c, d)
            if det <= 0.0:
                if not erode_distorted:
                    return 0.0, 0.0, 0.0, 0.0, d_eroded, n_eroded, INVERTED, e
                # an inverted element has no current share: drop its reference share
                status[e] = ERODED
                n_eroded += 1
                for k in range(4):
                    node = conn[e, k]
                    node_vref[node] = max(node_vref[node] - 0.25 * vol0[e], 0.0)
                continue
            q = det / 24.0
            node_vcur[a] += q
            node_vcur[b] += q
            node_vcur[c] += q
            node_vcur[d] += q
        for a in range(n_nodes):
            if node_vref[a] > 0.0 and node_vcur[a] > 0.0:
                jac = node_vcur[a] / node_vref[a]
                node_sm[a] = bulk * math.log(jac) / jac
                elastic += node_vref[a] * _u_vol(bulk, jac)
            else:
                node_sm[a] = 0.0

    dt_min = np.inf
    d_plastic = 0.0
    d_viscous = 0.0
    half = 0.5 * dt
    inv4g = 1.0 / (4.0 * shear)
    for i in range(n_active):
        e = active[i]
        st = status[e]
        if st == ERODED:
            continue
        na, nb, nc, nd = conn[e, 0], conn[e, 1], conn[e, 2], conn[e, 3]
        x0, y0_, z0 = x[na, 0], x[na, 1], x[na, 2]
        x1, y1, z1 = x[nb, 0], x[nb, 1], x[nb, 2]
        x2, y2, z2 = x[nc, 0], x[nc, 1], x[nc, 2]
        x3, y3, z3 = x[nd, 0], x[nd, 1], x[nd, 2]
        u0, v0, w0 = v[na, 0], v[na, 1], v[na, 2]
        u1, v1, w1 = v[nb, 0], v[nb, 1], v[nb, 2]
        u2, v2, w2 = v[nc, 0], v[nc, 1], v[nc, 2]
        u3, v3, w3 = v[nd, 0], v[nd, 1], v[nd, 2]
        det_end, g = tet_gradients(x0, y0_, z0, x1, y1, z1, x2, y2, z2, x3, y3, z3)
        if det_end <= 0.0:
            if not erode_distorted:
                return 0.0, 0.0, 0.0, 0.0, d_eroded, n_eroded, INVERTED, e
            if st == ACTIVE and not nodal:
                d_eroded += s_energy(s, e, vol0[e], inv4g)
            status[e] = ERODED
            n_eroded += 1
            continue
        det_mid, gm = tet_gradients(
            x0 - half * u0,
            y0_ - half * v0,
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
        rate[e] = rate_e
        vol_mid = det_mid / 6.0
        vol_end = det_end / 6.0
        jac_e = det_end / (6.0 * vol0[e])

        sxx, syy, szz, sxy, syz, szx = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        dpl = 0.0
        if st == ACTIVE:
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
            k2 = 2.0 * shear * dt
            sxx += k2 * exx
            syy += k2 * eyy
            szz += k2 * ezz
            sxy += k2 * dxy
            syz += k2 * dyz
            szx += k2 * dzx
            y_now = y0 * table_ratio(rate_e, log_rates, ratios) + hard * eps_p[e]
            sxx, syy, szz, sxy, syz, szx, deps, y_new = radial_return(
                sxx, syy, szz, sxy, syz, szx, y_now, shear, hard
            )
            if deps > 0.0:
                eps_p[e] += deps
                dpl = vol_mid * 0.5 * (y_now + y_new) * deps
            if nodal:
                smv = 0.25 * (node_sm[na] + node_sm[nb] + node_sm[nc] + node_sm[nd])
            else:
                smv = bulk * math.log(jac_e) / jac_e
            if mode != FAIL_NONE:
                if smv > p_tension:
                    t_tens[e] += dt
                    if t_tens[e] >= fail_delay:
                        dev = _dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)
                        d_eroded += dev
                        if nodal:
                            # the node loop already counted this share as elastic
                            released = _leave_average(conn, e, vol_end, bulk, node_vref, node_vcur)
                            d_eroded += released
                            elastic -= released
                        else:
                            d_eroded += vol0[e] * _u_vol(bulk, jac_e)
                        if mode == FAIL_ERODE:
                            status[e] = ERODED
                            n_eroded += 1
                            continue
                        st = FAILED
                        status[e] = FAILED
                        j_fail[e] = jac_e
                        sxx = syy = szz = sxy = syz = szx = 0.0
                else:
                    t_tens[e] = 0.0
        jac_c = jac_e / j_fail[e]
        if st == FAILED:
            # crushed: compression only, from the volume it failed at (no energy appears)
            smv = bulk * math.log(jac_c) / jac_c if jac_c < 1.0 else 0.0

        rho_e = rho0 / jac_e
        c_wave = math.sqrt((m_dil if st == ACTIVE else bulk) / rho_e)
        length = 1.0 / max_gradient_norm(g)
        # the stable step keeps the linear term whatever the sign of tr D: switching it on
        # only in compression made the step jump with round-off (tr D = -1e-13)
        q_visc = 0.0
        q_speed = c_lin * c_wave
        if tr < 0.0:
            q_visc = rho_e * length * (c_quad * length * tr * tr - c_lin * c_wave * tr)
            q_speed -= c_quad * length * tr
        sm_new = smv - q_visc
        dvis = -q_visc * tr * vol_mid * dt

        dt_e = length / (q_speed + math.sqrt(q_speed * q_speed + c_wave * c_wave))
        if dt_e < dt_distorted and erode_distorted:
            status[e] = ERODED
            n_eroded += 1
            if st == ACTIVE:
                d_eroded += _dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)
                if nodal:
                    released = _leave_average(conn, e, vol_end, bulk, node_vref, node_vcur)
                    d_eroded += released
                    elastic -= released
                else:
                    d_eroded += vol0[e] * _u_vol(bulk, jac_e)
            elif jac_c < 1.0:
                d_eroded += vol0[e] * j_fail[e] * _u_vol(bulk, jac_c)
            continue
        if dt_e < dt_collapsed:
            return 0.0, 0.0, 0.0, 0.0, d_eroded, n_eroded, STEP_COLLAPSED, e
        if dt_e < dt_min:
            dt_min = dt_e

        s[e, 0], s[e, 1], s[e, 2], s[e, 3], s[e, 4], s[e, 5] = sxx, syy, szz, sxy, syz, szx
        sm[e] = sm_new
        d_plastic += dpl
        d_viscous += dvis
        if st == ACTIVE:
            elastic += _dev_energy(vol_end, inv4g, sxx, syy, szz, sxy, syz, szx)
            if not nodal:
                elastic += vol0[e] * _u_vol(bulk, jac_e)
        elif jac_c < 1.0:
            elastic += vol0[e] * j_fail[e] * _u_vol(bulk, jac_c)

        # f_a -= V sigma grad N_a at x_{n+1}
        bxx, byy, bzz = sxx + sm_new, syy + sm_new, szz + sm_new
        for k in range(4):
            node = conn[e, k]
            gx, gy, gz = g[3 * k], g[3 * k + 1], g[3 * k + 2]
            f[node, 0] -= vol_end * (bxx * gx + sxy * gy + szx * gz)
            f[node, 1] -= vol_end * (sxy * gx + byy * gy + syz * gz)
            f[node, 2] -= vol_end * (szx * gx + syz * gy + bzz * gz)
    return dt_min, elastic, d_plastic, d_viscous, d_eroded, n_eroded, OK, -1


@njit(inline="always", fastmath=FASTMATH)
def _dev_energy(vol, inv4g, sxx, syy, szz, sxy, syz, szx):
    """Deviatoric elastic energy V s:s / 4G (J) of a stress deviator."""
    return (
        vol
        * inv4g
        * (sxx * sxx + syy * syy + szz * szz + 2.0 * (sxy * sxy + syz * syz + szx * szx))
    )


@njit(inline="always", fastmath=FASTMATH)
def s_energy(s, e, vol, inv4g):
    """Deviatoric elastic energy of element ``e``'s stored stress."""
    return _dev_energy(vol, inv4g, s[e, 0], s[e, 1], s[e, 2], s[e, 3], s[e, 4], s[e, 5])
