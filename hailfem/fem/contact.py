"""Node-to-plane contact with the rigid target Z = 0, for the compiled loop.

Every node is a contact candidate, including nodes left without elements (free
particles of eroded ice), so the whole mass reaches the target.

* ``penalty``: normal force ``k g - c v_z`` while the node is inside the plane
  (penetration ``g = -z > 0``), with ``k = kappa m / dt_ref^2`` proportional to the
  node's mass and ``c`` a fraction of the critical damping ``2 sqrt(k m)``.
  Critically damped, a particle that hits the plane comes to rest on it: impulse
  ``m v`` exactly.  The damper is *not* clipped at zero: clipping the force when
  it turns negative (at ``omega t = 2`` of the critically damped motion) releases
  the node at ``exp(-2) v = 0.135 v`` and debris rebounds (impulse 1.14 m v);
  an undamped penalty returns the momentum elastically (2 m v).  The damper can
  therefore hold a receding node back by at most ``c v_z`` until it leaves the
  plane.
* ``kinematic``: the force that makes a node land exactly on the plane at the next
  step (a perfectly plastic node impact, like a kinematic rigid wall).  No
  stiffness to choose, no penetration and no time-step cost.

The penalty's softness matters for short pulses: the spring in series with a body
of impedance Z = rho c A relaxes with tau = Z / k, about (2 alpha^2 / kappa) h / c for
element size h and time-step ratio alpha = c dt / h, which is 10 element transit
times at the defaults; the kinematic contact has no such lag.

Friction (optional) is Coulomb, capped at the force that stops the tangential
motion within the step.  Both write each node's contact force to ``fc`` and return
the target force; the loop books the energy the contact takes.
"""

from __future__ import annotations

import math

from numba import njit

from hailfem.fem.layout import DAMPING, FRICTION, PENALTY_K
from hailfem.fem.tet import FASTMATH

__all__ = ["penalty_contact", "kinematic_contact"]


@njit(inline="always", fastmath=FASTMATH)
def _apply(a, fx, fy, fz, f, fc):
    """Record node ``a``'s contact force and add it to the force; returns its normal part."""
    fc[a, 0], fc[a, 1], fc[a, 2] = fx, fy, fz
    if fz != 0.0:
        f[a, 0] += fx
        f[a, 1] += fy
        f[a, 2] += fz
    return fz


@njit(inline="always", fastmath=FASTMATH)
def penalty_contact(x, v, f, fc, m, dt, par):
    """Add penalty forces at positions ``x`` (n+1), velocities ``v`` (n+1/2) to ``f``.

    ``fc`` (N, 3) receives each node's contact force.  Returns the target force (N).
    """
    k_per_mass, c_per_mass, mu = par[PENALTY_K], par[DAMPING], par[FRICTION]
    total = 0.0
    for a in range(x.shape[0]):
        fx = fy = fz = 0.0
        z = x[a, 2]
        if z < 0.0:
            fz = m[a] * (-k_per_mass * z - c_per_mass * v[a, 2])
            if fz > 0.0 and mu > 0.0:
                vt = math.sqrt(v[a, 0] ** 2 + v[a, 1] ** 2)
                if vt > 0.0:
                    ft = min(mu * fz, m[a] * vt / dt)
                    fx = -ft * v[a, 0] / vt
                    fy = -ft * v[a, 1] / vt
        total += _apply(a, fx, fy, fz, f, fc)
    return total


@njit(inline="always", fastmath=FASTMATH)
def kinematic_contact(x, v, f, fc, m, dt, dt_next, grav, par):
    """The force that makes each node land exactly on the plane at the next step.

    Called at time n+1 after the internal forces: the predicted velocity
    ``v(n+3/2) = v(n+1/2) + dt_avg (f / m - g)`` is checked against ``z + dt_next v_z >= 0``
    and a node that would cross gets the normal force that sets ``v_z = -z / dt_next``
    (a perfectly plastic node impact, like a kinematic rigid wall).  Because it is an
    ordinary force at n+1, the kinetic energy and the work use the same discrete
    forms as for every other force.  ``dt`` is the step just taken (n+1/2),
    ``dt_next`` the next one.  Returns the target force (N).
    """
    mu = par[FRICTION]
    dt_avg = 0.5 * (dt + dt_next)
    total = 0.0
    for a in range(x.shape[0]):
        fx = fy = fz = 0.0
        inv = dt_avg / m[a]
        vz = v[a, 2] + f[a, 2] * inv - dt_avg * grav
        if x[a, 2] + dt_next * vz < 0.0:
            fz = m[a] * (-x[a, 2] / dt_next - vz) / dt_avg
            if mu > 0.0:
                vx = v[a, 0] + f[a, 0] * inv
                vy = v[a, 1] + f[a, 1] * inv
                vt = math.sqrt(vx * vx + vy * vy)
                if vt > 0.0:
                    ft = min(mu * fz, m[a] * vt / dt_avg)
                    fx = -ft * vx / vt
                    fy = -ft * vy / vt
        total += _apply(a, fx, fy, fz, f, fc)
    return total
