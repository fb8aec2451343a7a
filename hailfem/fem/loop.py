"""The explicit central-difference time loop, compiled whole.

One call advances the state until ``t_stop`` (or until the output buffers are
full, or something goes wrong) without returning to Python: velocity update,
contact, positions, internal forces, energy ledger and the next stable step are
all inside.  The Python driver calls it once per output interval and runs its
hooks (energy check, progress, writers, termination) between calls.

Step n -> n+1 (Belytschko's flowchart, variable step)::

    v(n+1/2) = v(n-1/2) + (dt(n-1/2) + dt(n+1/2)) / 2 * a(n)
    x(n+1)   = x(n) + dt(n+1/2) v(n+1/2)
    a(n+1)   = (f_internal(x, v) + f_contact(x, v) + m g) / m
    dt(n+3/2) = safety / sqrt(1/dt_elem^2 + 1/dt_contact^2)   (no contact term if kinematic)
"""

from __future__ import annotations

import math

from numba import njit

from hailfem.fem.contact import kinematic_contact, penalty_contact
from hailfem.fem.forces import internal_forces
from hailfem.fem.layout import (
    BUFFER_FULL,
    CONTACT_KINEMATIC,
    CONTACT_MODE,
    DT_CONTACT,
    DT_LARGEST,
    DT_NEW,
    DT_OLD,
    DT_SMALLEST,
    E_CONTACT,
    E_CONTACT_HALF,
    E_ELASTIC,
    E_ERODED,
    E_EXTERNAL,
    E_EXTERNAL_HALF,
    E_KINETIC,
    E_KINETIC_HALF,
    E_PLASTIC,
    E_VISCOUS,
    ERODED,
    GRAVITY,
    INFO_ELEMENT,
    INFO_ERODED_NOW,
    INFO_NODE,
    INFO_WRITTEN,
    NOT_FINITE,
    OK,
    SAFETY,
    STEP,
    T_NOW,
)
from hailfem.fem.tet import FASTMATH

__all__ = ["advance"]


@njit(fastmath=FASTMATH, cache=True, nogil=True)
def advance(
    x,
    v,
    f,
    fc,
    m,
    fix,
    conn,
    vol0,
    active,
    n_active_box,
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
    clock,
    energy,
    out_t,
    out_f,
    info,
    t_stop,
):
    """Advance to ``t_stop``; returns a code from :mod:`hailfem.fem.layout`.

    Arrays are those of :class:`hailfem.fem.state.SolverState` (shapes documented
    there); ``out_t``/``out_f`` (B,) receive time and target force of every step,
    ``info[INFO_WRITTEN]`` how many.  ``fix`` (N,) is a bitmask of constrained
    velocity components (1: x, 2: y, 4: z).
    """
    n_nodes = x.shape[0]
    grav = par[GRAVITY]
    kinematic = ipar[CONTACT_MODE] == CONTACT_KINEMATIC
    dt_contact = par[DT_CONTACT]
    safety = par[SAFETY]
    n_active = n_active_box[0]
    cap = out_t.shape[0]
    written = 0
    info[INFO_ERODED_NOW] = 0
    code = OK
    while clock[T_NOW] < t_stop:
        if written >= cap:
            code = BUFFER_FULL
            break
        dt_old, dt = clock[DT_OLD], clock[DT_NEW]
        dt_avg = 0.5 * (dt_old + dt)
        for a in range(n_nodes):
            inv = dt_avg / m[a]
            v[a, 0] += f[a, 0] * inv
            v[a, 1] += f[a, 1] * inv
            v[a, 2] += f[a, 2] * inv - dt_avg * grav
            if fix[a] != 0:
                if fix[a] & 1:
                    v[a, 0] = 0.0
                if fix[a] & 2:
                    v[a, 1] = 0.0
                if fix[a] & 4:
                    v[a, 2] = 0.0
        force = 0.0
        for a in range(n_nodes):
            x[a, 0] += dt * v[a, 0]
            x[a, 1] += dt * v[a, 1]
            x[a, 2] += dt * v[a, 2]
            f[a, 0] = 0.0
            f[a, 1] = 0.0
            f[a, 2] = 0.0
        clock[T_NOW] += dt
        if not kinematic:
            force = penalty_contact(x, v, f, fc, m, dt, par)
        dt_elem, elastic, d_pl, d_vis, d_er, n_er, err, bad = internal_forces(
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
        )
        energy[E_PLASTIC] += d_pl
        energy[E_VISCOUS] += d_vis
        energy[E_ERODED] += d_er
        if n_er > 0:
            j = 0
            for i in range(n_active):
                e = active[i]
                if status[e] != ERODED:
                    active[j] = e
                    j += 1
            n_active = j
            info[INFO_ERODED_NOW] += n_er
        if err != OK:
            code = err
            info[INFO_ELEMENT] = bad
            break
        energy[E_ELASTIC] = elastic
        inv2 = 0.0
        if dt_elem < math.inf:
            inv2 += 1.0 / (dt_elem * dt_elem)
        if not kinematic:
            inv2 += 1.0 / (dt_contact * dt_contact)
        dt_next = safety / math.sqrt(inv2) if inv2 > 0.0 else dt
        if kinematic:
            force = kinematic_contact(x, v, f, fc, m, dt, dt_next, grav, par)
        # Energy at n+1 from half steps: KE(n+1) = (KE(n+1/2) + KE(n+3/2)) / 2, and the work
        # each force does in the coming update, f . (v(n+1/2) + v(n+3/2)) / 2 dt_avg (exact
        # for leapfrog), booked half now and half at the next step: exact for impulsive
        # contact forces, the usual estimate for smooth ones.
        h = 0.5 * (dt + dt_next)
        ke_next = 0.0
        w_contact = 0.0
        w_gravity = 0.0
        for a in range(n_nodes):
            if fix[a] != 0:
                if fix[a] & 1:
                    f[a, 0] = 0.0
                    fc[a, 0] = 0.0
                if fix[a] & 2:
                    f[a, 1] = 0.0
                    fc[a, 1] = 0.0
                if fix[a] & 4:
                    f[a, 2] = 0.0
                    fc[a, 2] = 0.0
            inv = h / m[a]
            vx = v[a, 0] + f[a, 0] * inv
            vy = v[a, 1] + f[a, 1] * inv
            vz = v[a, 2] + f[a, 2] * inv - h * grav
            ke_next += 0.5 * m[a] * (vx * vx + vy * vy + vz * vz)
            if fc[a, 2] != 0.0:
                w_contact += (
                    0.5
                    * h
                    * (
                        fc[a, 0] * (v[a, 0] + vx)
                        + fc[a, 1] * (v[a, 1] + vy)
                        + fc[a, 2] * (v[a, 2] + vz)
                    )
                )
            w_gravity -= 0.5 * h * m[a] * grav * (v[a, 2] + vz)
        energy[E_KINETIC] = 0.5 * (energy[E_KINETIC_HALF] + ke_next)
        energy[E_KINETIC_HALF] = ke_next
        energy[E_CONTACT] -= 0.5 * (energy[E_CONTACT_HALF] + w_contact)
        energy[E_CONTACT_HALF] = w_contact
        energy[E_EXTERNAL] += 0.5 * (energy[E_EXTERNAL_HALF] + w_gravity)
        energy[E_EXTERNAL_HALF] = w_gravity
        kinetic = energy[E_KINETIC]
        out_t[written] = clock[T_NOW]
        out_f[written] = force
        written += 1
        clock[STEP] += 1
        if not (math.isfinite(kinetic) and math.isfinite(force) and math.isfinite(elastic)):
            code = NOT_FINITE
            node = -1
            for a in range(n_nodes):
                if not (
                    math.isfinite(v[a, 0]) and math.isfinite(v[a, 1]) and math.isfinite(v[a, 2])
                ):
                    node = a
                    break
            info[INFO_NODE] = node
            break
        clock[DT_OLD] = dt
        clock[DT_NEW] = dt_next
        if dt_next < clock[DT_SMALLEST]:
            clock[DT_SMALLEST] = dt_next
        if dt_next > clock[DT_LARGEST]:
            clock[DT_LARGEST] = dt_next
    n_active_box[0] = n_active
    info[INFO_WRITTEN] = written
    return code
