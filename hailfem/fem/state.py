"""The solver state: every array the compiled loop reads and writes, built once per run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hailfem.fem import layout as L
from hailfem.fem.body import Body
from hailfem.fem.material import Material
from hailfem.fem.settings import SolverSettings
from hailfem.mesh.quality import tet_min_altitudes

__all__ = [
    "SolverState",
    "build_state",
    "contact_step_factor",
    "nodal_reference_volumes",
    "reference_time_step",
]


def nodal_reference_volumes(n_nodes: int, tets: np.ndarray, volumes: np.ndarray) -> np.ndarray:
    """A quarter of every element's reference volume gathered at its nodes, shape ``(N,)``."""
    return np.bincount(tets.ravel(), weights=np.repeat(volumes / 4, 4), minlength=n_nodes)


def contact_step_factor(damping_ratio: float) -> float:
    """Largest ``omega dt`` of the node-on-plane spring-damper.

    Central differences with the damper on the lagged velocity are linearly stable up
    to ``2 (sqrt(1 + z^2) - z)`` (0.83 for critical damping), but beyond ``1 / (2 z)``
    an eigenvalue turns negative: the penetration changes sign from step to step, the
    node leaves the plane with speed and debris rebounds (measured: a particle at
    omega dt = 0.745 bounced back at v0).  The smaller bound is used.
    """
    z = damping_ratio
    linear = 2.0 * (np.sqrt(1.0 + z * z) - z)
    return float(min(linear, 1.0 / (2.0 * z))) if z > 0 else float(linear)


def reference_time_step(body: Body, material: Material, linear_viscosity: float = 0.0) -> float:
    """Stable step of the undeformed mesh (s): smallest altitude over the dilatational wave
    speed, reduced for the linear bulk viscosity as in the element loop."""
    alt = tet_min_altitudes(body.points, body.tets)
    rho = body.density
    c = np.sqrt((material.bulk_modulus + 4 * material.shear_modulus / 3) / rho)
    q = linear_viscosity * c
    return float(alt.min() / (q + np.sqrt(q * q + c * c)))


@dataclass
class SolverState:
    """Arrays of a run (shapes: N nodes, E elements).

    Nodal: x, v, f, fc (N, 3) position (m), velocity (m/s, at the half step), force
    and contact force (N); m (N,) kg; fix (N,) uint8; node_vref, node_vcur, node_sm
    (N,) scratch.  Element: conn (E, 4) int32; vol0 (E,); s (E, 6) deviatoric
    stress and sm (E,) mean stress (Pa); eps_p, rate, t_tens, j_fail (E,); status (E,)
    int8; active (E,) int32 with n_active_box[0] live.  Scalars: par, ipar, clock,
    energy, info (see :mod:`hailfem.fem.layout`); log_rates, ratios: rate table.
    """

    x: np.ndarray
    v: np.ndarray
    f: np.ndarray
    fc: np.ndarray
    m: np.ndarray
    fix: np.ndarray
    conn: np.ndarray
    vol0: np.ndarray
    active: np.ndarray
    n_active_box: np.ndarray
    s: np.ndarray
    sm: np.ndarray
    eps_p: np.ndarray
    rate: np.ndarray
    status: np.ndarray
    t_tens: np.ndarray
    j_fail: np.ndarray
    node_vref: np.ndarray
    node_vcur: np.ndarray
    node_sm: np.ndarray
    log_rates: np.ndarray
    ratios: np.ndarray
    par: np.ndarray
    ipar: np.ndarray
    clock: np.ndarray
    energy: np.ndarray
    info: np.ndarray

    def kernel_args(self) -> tuple:
        """Positional arguments of :func:`hailfem.fem.loop.advance` before the buffers."""
        return (
            self.x,
            self.v,
            self.f,
            self.fc,
            self.m,
            self.fix,
            self.conn,
            self.vol0,
            self.active,
            self.n_active_box,
            self.s,
            self.sm,
            self.eps_p,
            self.rate,
            self.status,
            self.t_tens,
            self.j_fail,
            self.node_vref,
            self.node_vcur,
            self.node_sm,
            self.log_rates,
            self.ratios,
            self.par,
            self.ipar,
            self.clock,
            self.energy,
        )

    @property
    def time(self) -> float:
        return float(self.clock[L.T_NOW])

    @property
    def n_active(self) -> int:
        return int(self.n_active_box[0])


def build_state(
    body: Body,
    material: Material,
    settings: SolverSettings,
    velocity: np.ndarray,
    angular_velocity: np.ndarray | None = None,
) -> SolverState:
    """Initial state: body free of stress, moving at ``velocity`` (m/s: (3,) for all nodes
    or (N, 3) node by node) and spinning at ``angular_velocity`` (3,) rad/s about its
    centre of mass."""
    n, e = body.n_nodes, body.n_elements
    x = body.points.copy()
    velocity = np.asarray(velocity, dtype=float)
    v = velocity.copy() if velocity.shape == (n, 3) else np.tile(velocity.reshape(3), (n, 1))
    if angular_velocity is not None and np.any(angular_velocity):
        centre = (body.node_mass[:, None] * x).sum(axis=0) / body.mass
        v += np.cross(np.asarray(angular_velocity, dtype=float), x - centre)
    for bit, axis in ((1, 0), (2, 1), (4, 2)):
        v[(body.fix & bit) != 0, axis] = 0.0

    dt_ref = reference_time_step(body, material, settings.bulk_viscosity_linear)
    kappa, zeta = settings.penalty_scale, settings.contact_damping
    par = np.zeros(L.N_PAR)
    par[L.BULK] = material.bulk_modulus
    par[L.SHEAR] = material.shear_modulus
    par[L.DENSITY] = body.density
    par[L.YIELD] = material.yield_stress
    par[L.HARDENING] = material.hardening_modulus
    par[L.TENSION] = (
        np.inf if material.tensile_failure_pressure is None else material.tensile_failure_pressure
    )
    par[L.Q_QUAD] = settings.bulk_viscosity_quadratic
    par[L.Q_LIN] = settings.bulk_viscosity_linear
    par[L.PENALTY_K] = kappa / dt_ref**2
    par[L.DAMPING] = 2.0 * zeta * np.sqrt(kappa) / dt_ref
    par[L.FRICTION] = settings.friction
    par[L.GRAVITY] = settings.gravity
    par[L.FAIL_DELAY] = settings.failure_delay
    par[L.DISTORTION] = settings.distortion_erosion
    par[L.MIN_STEP] = settings.min_step_ratio
    par[L.SAFETY] = settings.safety_factor
    par[L.DT_REF] = dt_ref
    par[L.DT_CONTACT] = contact_step_factor(zeta) * dt_ref / np.sqrt(kappa)

    ipar = np.zeros(L.N_IPAR, dtype=np.int64)
    has_failure = material.tensile_failure_pressure is not None
    ipar[L.FAILURE_MODE] = (
        {"none": L.FAIL_NONE, "erode": L.FAIL_ERODE, "fail": L.FAIL_CRUSH}[settings.failure]
        if has_failure
        else L.FAIL_NONE
    )
    ipar[L.CONTACT_MODE] = (
        L.CONTACT_KINEMATIC if settings.contact == "kinematic" else L.CONTACT_PENALTY
    )
    ipar[L.NODAL_PRESSURE] = 1 if settings.volumetric == "nodal" else 0
    ipar[L.ERODE_DISTORTED] = 1 if ipar[L.FAILURE_MODE] != L.FAIL_NONE else 0

    clock = np.zeros(L.N_CLOCK)
    inv2 = 1.0 / dt_ref**2 + (
        0.0 if settings.contact == "kinematic" else 1.0 / par[L.DT_CONTACT] ** 2
    )
    clock[L.DT_NEW] = settings.safety_factor / np.sqrt(inv2)
    clock[L.DT_SMALLEST] = clock[L.DT_LARGEST] = clock[L.DT_NEW]
    energy = np.zeros(L.N_ENERGY)
    energy[L.E_KINETIC] = 0.5 * float(np.sum(body.node_mass[:, None] * v * v))
    energy[L.E_INITIAL] = energy[L.E_KINETIC]
    energy[L.E_KINETIC_HALF] = energy[L.E_KINETIC]  # a(0) = 0: v(1/2) = v(0)
    log_rates, ratios = material.table_arrays()
    return SolverState(
        x=x,
        v=v,
        f=np.zeros((n, 3)),
        fc=np.zeros((n, 3)),
        m=body.node_mass.copy(),
        fix=body.fix.copy(),
        conn=body.tets,
        vol0=body.element_volume.copy(),
        active=np.arange(e, dtype=np.int32),
        n_active_box=np.array([e], dtype=np.int64),
        s=np.zeros((e, 6)),
        sm=np.zeros(e),
        eps_p=np.zeros(e),
        rate=np.zeros(e),
        status=np.zeros(e, dtype=np.int8),
        t_tens=np.zeros(e),
        j_fail=np.ones(e),
        node_vref=nodal_reference_volumes(n, body.tets, body.element_volume),
        node_vcur=np.zeros(n),
        node_sm=np.zeros(n),
        log_rates=log_rates,
        ratios=ratios,
        par=par,
        ipar=ipar,
        clock=clock,
        energy=energy,
        info=np.zeros(L.N_INFO, dtype=np.int64),
    )
