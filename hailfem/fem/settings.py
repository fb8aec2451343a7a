"""Solver settings: every numerical choice of a stone run, with its default and unit."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from hailfem.errors import UsageError, check_range

__all__ = ["SolverSettings", "FAILURE_MODES", "CONTACT_MODES", "VOLUMETRIC_MODES"]

FAILURE_MODES = ("erode", "fail", "none")
CONTACT_MODES = ("penalty", "kinematic")
VOLUMETRIC_MODES = ("nodal", "element")


@dataclass(frozen=True)
class SolverSettings:
    """Numerical parameters of the explicit impact solver.

    failure
        What tensile failure does: ``erode`` (the element loses all stiffness, the
        design card), ``fail`` (no tension and no deviatoric
        strength, compressive pressure kept, like crushed ice) or ``none``.
    failure_delay
        Seconds the hydrostatic tension must stay above the failure pressure before
        the element fails (0: the first step it does, the design card's criterion).
        The default 3 us outlasts the tension that rings through elements next to a
        contact for 10-40 steps (the issue's prototype measurement; 0.4-1.6 us at k = 20
        for a 12 mm stone, whose step is 0.04 us), so failure is decided by the stress
        field rather than by numerical noise; ``validation/tippmann2013`` measures its
        effect (on the 50.8 mm ball, whose step is 0.15 us, the peak still rises with k).
    distortion_erosion
        Erode an element (any mode but ``none``) whose stable step falls below this
        fraction of the mesh's initial step, or that inverts.
    min_step_ratio
        Stop with an error when an element's step falls below this fraction and it
        may not be eroded.
    safety_factor
        Time step = safety factor x stable step (elements and contact).
    contact, penalty_scale, contact_damping, friction
        Node-to-plane contact: ``kinematic`` (default: each node lands exactly on the
        plane; exact impulse, no stiffness, no time-step cost) or ``penalty`` with
        stiffness ``penalty_scale * m / dt0^2`` per node and ``contact_damping`` times
        critical damping (softer: a short pulse rises over about 10 element transit
        times, see ``hailfem.fem.contact``); Coulomb friction coefficient.
    bulk_viscosity_quadratic, bulk_viscosity_linear
        Shock viscosity coefficients (LS-DYNA's defaults 1.5 and 0.06).
    volumetric
        ``nodal`` (averaged nodal pressure, locking-free) or ``element`` (plain tet).
    output_interval
        Interval of the resampled force history and of the driver's checks (s).
    force_filter
        Name of the zero-phase filter of the reported force (see ``hailfem.fem.signals``).
    end_time_factor
        Hard time limit as a multiple of g1 / v0 (the stone's crossing time).
    quiet_time_factor
        The run ends once the force has been zero for this multiple of g1 / v0 (at
        least 10 output intervals) and nothing moves towards the plane.
    energy_limit
        Largest energy balance error, as a fraction of the initial energy.
    gravity
        m/s^2 along -z (0: an impact lasts under a millisecond).
    frame_interval
        Interval of ParaView frames (s); ``None`` writes none.
    """

    failure: str = "erode"
    failure_delay: float = 3e-6
    distortion_erosion: float = 0.2
    min_step_ratio: float = 0.01
    safety_factor: float = 0.9
    contact: str = "kinematic"
    penalty_scale: float = 0.05
    contact_damping: float = 1.0
    friction: float = 0.0
    bulk_viscosity_quadratic: float = 1.5
    bulk_viscosity_linear: float = 0.06
    volumetric: str = "nodal"
    output_interval: float = 1e-6
    force_filter: str = "butter4-50kHz"
    end_time_factor: float = 3.0
    quiet_time_factor: float = 0.05
    energy_limit: float = 0.05
    gravity: float = 0.0
    frame_interval: float | None = None

    def __post_init__(self) -> None:
        for name, allowed in (
            ("failure", FAILURE_MODES),
            ("contact", CONTACT_MODES),
            ("volumetric", VOLUMETRIC_MODES),
        ):
            if getattr(self, name) not in allowed:
                raise UsageError(f"{name} {getattr(self, name)!r} is unknown: use one of {allowed}")
        check_range("failure delay", self.failure_delay, 0.0, 1e-3, unit="s")
        check_range("distortion erosion", self.distortion_erosion, 0.0, 0.9)
        check_range("min step ratio", self.min_step_ratio, 0.0, 0.9)
        check_range("safety factor", self.safety_factor, 0.0, 2.0, low_open=True)
        check_range("penalty scale", self.penalty_scale, 0.0, 1.0, low_open=True)
        check_range("contact damping", self.contact_damping, 0.0, 2.0)
        check_range("friction", self.friction, 0.0, 2.0)
        check_range("quadratic bulk viscosity", self.bulk_viscosity_quadratic, 0.0, 10.0)
        check_range("linear bulk viscosity", self.bulk_viscosity_linear, 0.0, 2.0)
        check_range("output interval", self.output_interval, 1e-9, 1e-3, unit="s")
        check_range("end time factor", self.end_time_factor, 0.0, 1e4, low_open=True)
        check_range("quiet time factor", self.quiet_time_factor, 0.0, 10.0)
        check_range("energy limit", self.energy_limit, 0.0, 10.0, low_open=True)
        check_range("gravity", self.gravity, 0.0, 1e3, unit="m/s^2")
        if self.frame_interval is not None:
            check_range("frame interval", self.frame_interval, 1e-9, 1.0, unit="s")
        from hailfem.fem.signals import check_filter

        check_filter(self.force_filter, self.output_interval)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> SolverSettings:
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise UsageError(f"unknown solver settings {sorted(unknown)}")
        return cls(**d)
