"""The solver state: the kernel records of one run, built once.

The compiled loop takes six records (:data:`KERNEL_ARGS`), each a ``namedtuple`` of
arrays and numbers read by name, so the argument list exists only here and no two arrays
can be swapped by position.  Model records (one per slot, packed by its model) carry
that model's numbers and state arrays.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from hailfem.errors import UsageError
from hailfem.fem import layout as L
from hailfem.fem.block import scratch_size
from hailfem.fem.body import Body
from hailfem.fem.mass_scaling import added_node_mass, element_steps, scaled_densities
from hailfem.fem.material import Material
from hailfem.fem.models import PackContext
from hailfem.fem.settings import MODEL_SLOTS, SolverSettings

__all__ = [
    "Nodes",
    "Elements",
    "Solid",
    "Control",
    "Book",
    "Physics",
    "SolverState",
    "build_state",
    "reference_time_step",
    "KERNEL_ARGS",
]

Nodes = namedtuple(
    "Nodes", ["x", "v", "f", "fc", "m", "fix", "live", "awake", "n_awake", "sleep_t"]
)
Nodes.__doc__ = """Nodal arrays (N nodes): position (N, 3) m, velocity at the half step
(N, 3) m/s, force and contact force (N, 3) N, lumped mass (N,) kg, bitmask of fixed
velocity components (N,) uint8 (1: x, 2: y, 4: z); live elements on each node (N,) int32;
the nodes the loop still moves, ``awake[:n_awake[0]]`` (N,) uint32, and the time a free
particle left it (N,) s (-1: never): from then on nothing acts on it and it drifts at its
velocity (:meth:`SolverState.sync_positions` brings ``x`` up to date)."""

Elements = namedtuple(
    "Elements", ["conn", "vol0", "rho0", "s", "sm", "status", "active", "n_active", "scratch"]
)
Elements.__doc__ = """Element arrays (E elements): connectivity (E, 4) uint32, reference
volume (E,) m^3, reference density (E,) kg/m^3 (the body's, above it where mass scaling
added mass), deviatoric Cauchy stress (E, 6) and mean stress (E,) Pa, status (E,) int8
(:mod:`layout`), live elements ``active[:n_active[0]]`` (E,) uint32 with the count in
``n_active`` (1,) int64; the element pass's scratch for one block of elements
(:func:`block.scratch_size`,) (:mod:`block`)."""

Solid = namedtuple("Solid", ["bulk", "shear", "density", "m_dil", "inv4g"])
Solid.__doc__ = """Elastic constants: bulk and shear modulus (Pa), the body's density (kg/m^3;
without mass scaling: the element loop reads each element's own, ``Elements.rho0``),
dilatational modulus K + 4G/3 (Pa), 1 / 4G (1/Pa)."""

Control = namedtuple("Control", ["safety", "dt_ref", "dt_distorted", "dt_collapsed", "gravity"])
Control.__doc__ = """Safety factor; the mesh's initial stable step and the element steps below
which an element erodes or the run stops (s); gravity (m/s^2)."""

Book = namedtuple("Book", ["clock", "energy", "info", "out_t", "out_f"])
Book.__doc__ = """Clock (N_CLOCK,), energy ledger (N_ENERGY,), info (N_INFO,) int64 (slots in
:mod:`layout`); per-step output buffers of time (B,) s and target force (B, 3) N: normal,
then its two components along x and y (friction)."""

Physics = namedtuple("Physics", list(MODEL_SLOTS))
Physics.__doc__ = """One record per model slot, packed by the slot's model."""

KERNEL_ARGS = ("nodes", "elements", "solid", "control", "physics", "book")


def reference_time_step(body: Body, material: Material, linear_viscosity: float = 0.0) -> float:
    """Stable step of the undeformed mesh (s): smallest altitude over the dilatational wave
    speed, reduced for the linear bulk viscosity as in the element loop."""
    return float(element_steps(body, material, linear_viscosity).min())


@dataclass
class SolverState:
    """The records of a run (see the namedtuples above for shapes and units)."""

    nodes: Nodes
    elements: Elements
    solid: Solid
    control: Control
    physics: Physics
    book: Book
    added_mass_kg: float = 0.0  # by mass scaling, in the model (not the whole stone)

    def kernel_args(self) -> tuple:
        """Arguments of :func:`hailfem.fem.loop.advance` before ``t_stop``."""
        return tuple(getattr(self, name) for name in KERNEL_ARGS)

    # the arrays monitors, writers and tests read most
    @property
    def x(self) -> np.ndarray:
        return self.nodes.x

    @property
    def v(self) -> np.ndarray:
        return self.nodes.v

    @property
    def m(self) -> np.ndarray:
        return self.nodes.m

    @property
    def conn(self) -> np.ndarray:
        return self.elements.conn

    @property
    def status(self) -> np.ndarray:
        return self.elements.status

    @property
    def s(self) -> np.ndarray:
        return self.elements.s

    @property
    def sm(self) -> np.ndarray:
        return self.elements.sm

    @property
    def active(self) -> np.ndarray:
        return self.elements.active

    @property
    def eps_p(self) -> np.ndarray:
        """Equivalent plastic strain (E,) from the constitutive model (zeros if it has none)."""
        rec = self.physics.constitutive
        return getattr(rec, "eps_p", np.zeros(len(self.elements.conn)))

    @property
    def clock(self) -> np.ndarray:
        return self.book.clock

    @property
    def energy(self) -> np.ndarray:
        return self.book.energy

    @property
    def info(self) -> np.ndarray:
        return self.book.info

    def sync_positions(self) -> None:
        """Move the free particles the loop no longer steps to where they are now."""
        nd = self.nodes
        asleep = nd.sleep_t >= 0.0
        if np.any(asleep):
            t = self.time
            nd.x[asleep] += (t - nd.sleep_t[asleep])[:, None] * nd.v[asleep]
            nd.sleep_t[asleep] = t

    @property
    def time(self) -> float:
        return float(self.book.clock[L.T_NOW])

    @property
    def n_active(self) -> int:
        return int(self.elements.n_active[0])


def _resolve_failure(settings: SolverSettings, material: Material):
    """A material that never fails runs the ``none`` failure model whatever is asked."""
    from hailfem.fem.models.no_failure import NoFailureOptions

    if material.tensile_failure_pressure is None:
        return NoFailureOptions()
    return settings.failure


def build_state(
    body: Body,
    material: Material,
    settings: SolverSettings,
    velocity: np.ndarray,
    angular_velocity: np.ndarray | None = None,
    buffer: int = 256,
) -> SolverState:
    """Initial state: body free of stress, moving at ``velocity`` (m/s: (3,) for all nodes
    or (N, 3) node by node) and spinning at ``angular_velocity`` (3,) rad/s about its
    centre of mass; output buffers of ``buffer`` steps (the driver resizes them)."""
    from hailfem.fem.models import model_of

    n, e = body.n_nodes, body.n_elements
    x = body.points.copy()
    velocity = np.asarray(velocity, dtype=float)
    v = velocity.copy() if velocity.shape == (n, 3) else np.tile(velocity.reshape(3), (n, 1))

    ts = settings.time_step
    steps = element_steps(body, material, settings.viscosity.linear)
    densities = scaled_densities(steps, body.density, ts.mass_scaled_step)
    node_mass = body.node_mass.copy()
    added = 0.0
    if ts.mass_scaled_step > 1.0:
        extra = added_node_mass(body, densities)
        added = float(extra.sum())
        if added > ts.max_added_mass * body.mass:
            raise UsageError(
                f"mass_scaled_step {ts.mass_scaled_step:g} adds {added / body.mass:.3%} of the "
                f"stone's mass, above max_added_mass {ts.max_added_mass:.3%}: lower the step "
                "ratio or raise the limit (at most 5 %)"
            )
        node_mass += extra
    if angular_velocity is not None and np.any(angular_velocity):
        # about the centre of the mass that moves, added mass included: no net momentum
        centre = (node_mass[:, None] * x).sum(axis=0) / float(node_mass.sum())
        v += np.cross(np.asarray(angular_velocity, dtype=float), x - centre)
    for bit, axis in ((1, 0), (2, 1), (4, 2)):
        v[(body.fix & bit) != 0, axis] = 0.0
    dt_ref = ts.mass_scaled_step * float(steps.min())
    ctx = PackContext(material=material, body=body, dt_ref=dt_ref)
    options = {name: getattr(settings, name) for name in MODEL_SLOTS}
    options["failure"] = _resolve_failure(settings, material)
    physics = Physics(**{k: model_of(o).pack(o, ctx) for k, o in options.items()})

    control = Control(
        float(ts.safety_factor),
        dt_ref,
        ts.distortion_erosion * dt_ref,
        ts.min_step_ratio * dt_ref,
        float(settings.run.gravity),
    )
    g_mod = material.shear_modulus
    solid = Solid(
        float(material.bulk_modulus),
        float(g_mod),
        float(body.density),
        float(material.bulk_modulus + 4.0 / 3.0 * g_mod),
        float(1.0 / (4.0 * g_mod)),
    )
    clock = np.zeros(L.N_CLOCK)
    dt_contact = physics.contact.dt
    inv2 = 1.0 / dt_ref**2 + (0.0 if not np.isfinite(dt_contact) else 1.0 / dt_contact**2)
    clock[L.DT_NEW] = ts.safety_factor / np.sqrt(inv2)
    clock[L.DT_SMALLEST] = clock[L.DT_LARGEST] = clock[L.DT_NEW]
    energy = np.zeros(L.N_ENERGY)
    energy[L.E_KINETIC] = 0.5 * float(np.sum(node_mass[:, None] * v * v))
    energy[L.E_INITIAL] = energy[L.E_KINETIC]
    energy[L.E_KINETIC_HALF] = energy[L.E_KINETIC]  # a(0) = 0: v(1/2) = v(0)
    return SolverState(
        nodes=Nodes(
            x,
            v,
            np.zeros((n, 3)),
            np.zeros((n, 3)),
            node_mass,
            body.fix.copy(),
            np.bincount(body.tets.ravel(), minlength=n).astype(np.int32),
            np.arange(n, dtype=np.uint32),
            np.array([n], dtype=np.int64),
            np.full(n, -1.0),
        ),
        elements=Elements(
            # unsigned: numba then skips the negative-index wrap-around on every gather and
            # scatter of the element loop (measured: 7 % of it)
            body.tets.astype(np.uint32),
            body.element_volume.copy(),
            densities,
            np.zeros((e, 6)),
            np.zeros(e),
            np.zeros(e, dtype=np.int8),
            np.arange(e, dtype=np.uint32),
            np.array([e], dtype=np.int64),
            np.zeros(scratch_size()),
        ),
        solid=solid,
        control=control,
        physics=physics,
        book=Book(
            clock,
            energy,
            np.zeros(L.N_INFO, dtype=np.int64),
            np.empty(buffer),
            np.empty((buffer, 4)),
        ),
        added_mass_kg=added,
    )
