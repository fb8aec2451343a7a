"""The explicit central-difference time loop, compiled whole.

One call advances the state until ``t_stop`` (or until the output buffers are full, or
something goes wrong) without returning to Python: velocity update, contact, positions,
internal forces, energy ledger and the next stable step are all inside.  The Python
driver calls it once per output interval and runs its hooks (energy check, progress,
writers, termination) between calls.  numba compiles it once per combination of model
records it is given, inlining each model's stages.

Step n -> n+1 (Belytschko's flowchart, variable step)::

    v(n+1/2) = v(n-1/2) + (dt(n-1/2) + dt(n+1/2)) / 2 * a(n)
    x(n+1)   = x(n) + dt(n+1/2) v(n+1/2)
    a(n+1)   = (f_internal(x, v) + f_contact(x, v) + m g) / m
    dt(n+3/2) = safety / sqrt(1/dt_elem^2 + 1/dt_contact^2)
"""

from __future__ import annotations

import math

from numba import njit

from hailfem.fem import layout as L
from hailfem.fem.forces import internal_forces
from hailfem.fem.models.stages import (
    contact_after,
    contact_before,
    contact_predict,
    contact_settle,
    contact_step,
    target_displacement,
)
from hailfem.fem.tet import KERNEL

__all__ = ["advance"]


@njit(**KERNEL)
def advance(nodes, elements, solid, control, physics, book, t_stop):
    """Advance to ``t_stop``; returns a code from :mod:`hailfem.fem.layout`.

    The records are those of :mod:`hailfem.fem.state`; ``book.out_t``/``out_f`` receive the
    time and the target force of every step (normal, then the two tangential components)
    and the target's displacement under the stone,
    ``book.info[INFO_WRITTEN]`` how many.
    """
    x, v, f, fc, m, fix = nodes.x, nodes.v, nodes.f, nodes.fc, nodes.m, nodes.fix
    live, awake, sleep_t = nodes.live, nodes.awake, nodes.sleep_t
    conn, status, active = elements.conn, elements.status, elements.active
    clock, energy, info, out_t, out_f = book.clock, book.energy, book.info, book.out_t, book.out_f
    n_nodes = x.shape[0]
    grav = control.gravity
    safety = control.safety
    dt_contact = contact_step(physics.contact)
    cap = out_t.shape[0]
    written = 0
    info[L.INFO_ERODED_NOW] = 0
    code = L.OK
    while clock[L.T_NOW] < t_stop:
        if written >= cap:
            code = L.BUFFER_FULL
            break
        dt_old, dt = clock[L.DT_OLD], clock[L.DT_NEW]
        dt_avg = 0.5 * (dt_old + dt)
        # one pass per node before the elements: velocity, position, contact known now
        force = 0.0
        n_awake = nodes.n_awake[0]
        for i in range(n_awake):
            a = awake[i]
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
            x[a, 0] += dt * v[a, 0]
            x[a, 1] += dt * v[a, 1]
            x[a, 2] += dt * v[a, 2]
            f[a, 0] = 0.0
            f[a, 1] = 0.0
            f[a, 2] = 0.0
            force += contact_before(physics.contact, a, x, v, f, fc, m, live, dt)
        clock[L.T_NOW] += dt
        # the elastic energy is a state function: summed only on the step the ledger is read
        ledger = clock[L.T_NOW] >= t_stop
        dt_elem, elastic, d_pl, d_vis, d_er, n_gone, err, bad = internal_forces(
            nodes, elements, solid, control, physics, dt, ledger
        )
        energy[L.E_PLASTIC] += d_pl
        energy[L.E_VISCOUS] += d_vis
        energy[L.E_ERODED] += d_er
        if n_gone > 0:
            n_active = elements.n_active[0]
            j = 0
            for i in range(n_active):
                e = active[i]
                if status[e] < L.GONE:
                    active[j] = e
                    j += 1
                else:
                    for k in range(4):
                        live[conn[e, k]] -= 1
            elements.n_active[0] = j
            info[L.INFO_ERODED_NOW] += n_gone
        if err != L.OK:
            code = err
            info[L.INFO_ELEMENT] = bad
            break
        if ledger:
            energy[L.E_ELASTIC] = elastic
        inv2 = 0.0
        if dt_elem < math.inf:
            inv2 += 1.0 / (dt_elem * dt_elem)
        inv2 += 1.0 / (dt_contact * dt_contact)
        dt_next = safety / math.sqrt(inv2) if inv2 > 0.0 else dt
        # Energy at n+1 from half steps: KE(n+1) = (KE(n+1/2) + KE(n+3/2)) / 2, and the work
        # each force does in the coming update, f . (v(n+1/2) + v(n+3/2)) / 2 dt_avg (exact
        # for leapfrog), booked half now and half at the next step: exact for impulsive
        # contact forces, the usual estimate for smooth ones.
        h = 0.5 * (dt + dt_next)
        ke_next = 0.0
        w_contact = 0.0
        w_gravity = 0.0
        # one pass per node after the elements: contact that needs them, then the ledger
        ke_asleep = energy[L.E_KINETIC_ASLEEP]
        force_x = 0.0
        force_y = 0.0
        contact_predict(physics.contact, dt, dt_next)
        for i in range(n_awake):
            a = awake[i]
            force += contact_after(physics.contact, a, x, v, f, fc, m, live, dt, dt_next, grav)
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
        # a moving target settles the landing forces against its own response
        force = contact_settle(physics.contact, awake, n_awake, f, fc, m, force, dt, dt_next)
        j = 0
        for i in range(n_awake):
            a = awake[i]
            inv = h / m[a]
            vx = v[a, 0] + f[a, 0] * inv
            vy = v[a, 1] + f[a, 1] * inv
            vz = v[a, 2] + f[a, 2] * inv - h * grav
            ke_next += 0.5 * m[a] * (vx * vx + vy * vy + vz * vz)
            if fc[a, 2] != 0.0:
                force_x += fc[a, 0]
                force_y += fc[a, 1]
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
            if live[a] == 0 and grav == 0.0 and vz >= 0.0 and x[a, 2] >= 0.0:
                # a free particle off the plane and not moving towards it: without gravity
                # nothing acts on it again, so it leaves the loop and drifts (sync_positions)
                v[a, 0], v[a, 1], v[a, 2] = vx, vy, vz
                f[a, 0] = f[a, 1] = f[a, 2] = 0.0
                sleep_t[a] = clock[L.T_NOW]
                energy[L.E_KINETIC_ASLEEP] += 0.5 * m[a] * (vx * vx + vy * vy + vz * vz)
            else:
                awake[j] = a
                j += 1
        nodes.n_awake[0] = j
        ke_next += ke_asleep
        energy[L.E_KINETIC] = 0.5 * (energy[L.E_KINETIC_HALF] + ke_next)
        energy[L.E_KINETIC_HALF] = ke_next
        energy[L.E_CONTACT] -= 0.5 * (energy[L.E_CONTACT_HALF] + w_contact)
        energy[L.E_CONTACT_HALF] = w_contact
        energy[L.E_EXTERNAL] += 0.5 * (energy[L.E_EXTERNAL_HALF] + w_gravity)
        energy[L.E_EXTERNAL_HALF] = w_gravity
        kinetic = energy[L.E_KINETIC]
        out_t[written] = clock[L.T_NOW]
        out_f[written, 0] = force
        out_f[written, 1] = force_x
        out_f[written, 2] = force_y
        out_f[written, 3] = target_displacement(physics.contact)
        written += 1
        clock[L.STEP] += 1
        if not (math.isfinite(kinetic) and math.isfinite(force) and math.isfinite(elastic)):
            code = L.NOT_FINITE
            node = -1
            for a in range(n_nodes):
                if not (
                    math.isfinite(v[a, 0]) and math.isfinite(v[a, 1]) and math.isfinite(v[a, 2])
                ):
                    node = a
                    break
            info[L.INFO_NODE] = node
            break
        clock[L.DT_OLD] = dt
        clock[L.DT_NEW] = dt_next
        if dt_next < clock[L.DT_SMALLEST]:
            clock[L.DT_SMALLEST] = dt_next
        if dt_next > clock[L.DT_LARGEST]:
            clock[L.DT_LARGEST] = dt_next
    info[L.INFO_WRITTEN] = written
    return code
