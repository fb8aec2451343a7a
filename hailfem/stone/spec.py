"""One stone's impact as data: its geometry and speed, and the model options stones share.

:class:`StoneModel` is what every stone of a field or study shares (material, mesh
options, solver settings); :class:`StoneSpec` is one stone: its shape, attitude and speed
plus a model.  The force history depends only on a spec (SPEC section 2), so its content
hash is the stone's cache key.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from functools import cached_property

import numpy as np

from hailfem import __version__
from hailfem.data import load_json
from hailfem.errors import UsageError, check_range
from hailfem.fem.material import Material
from hailfem.fem.settings import SolverSettings
from hailfem.mesh.spec import MeshSpec
from hailfem.options import option, validate_options

__all__ = [
    "MeshOptions",
    "StoneModel",
    "StoneSpec",
    "auto_symmetry",
    "choose_symmetry",
    "oblique_friction_default",
    "stone_spec",
    "G2_MAX_FRACTION",
]

# SPEC section 1: g2 (major minus minor diameter) is uniform on [0, g1/2]
G2_MAX_FRACTION = 0.5
_SYMMETRY_ORDER = {"quarter": 0, "half": 1, "full": 2}


def choose_symmetry(
    g1: float, g2: float, tilt: float, tangential: bool, tangential_angle: float = 0.0
) -> str:
    """The smallest exact model: quarter for a sphere or an upright stone, half otherwise.

    A tangential velocity with friction keeps only the mirror plane x = 0 that holds the
    short axis and the vertical, and only if the velocity lies in it (angle 0 or pi, or a
    stone with no tilt direction): half; any other direction needs the full model.
    """
    axisymmetric = g2 <= 1e-12 * g1 or tilt <= 1e-12
    if tangential:
        in_plane = axisymmetric or min(tangential_angle, np.pi - tangential_angle) <= 1e-12
        return "half" if in_plane else "full"
    if axisymmetric:
        return "quarter"
    return "half"


def auto_symmetry(
    g1: float,
    g2: float,
    tilt: float,
    tangential: bool,
    tangential_angle: float = 0.0,
    breaks: bool = True,
) -> str:
    """The model ``--symmetry auto`` runs: :func:`choose_symmetry`, but the half model where
    that is the quarter model and the ice can break (``breaks``: any failure model but
    ``none``).

    A mirror model is exact on its own mesh, but it lets the ice break only as symmetrically
    as its mirror planes allow, and the quarter model's two planes bias the crushed-ice
    sphere's peak beyond what the mesh scatter explains; the half model's one plane keeps it
    within issue 17's 5 % of the full model at half its cost (``validation/mirror_models``
    measures all three on the same stones).
    """
    exact = choose_symmetry(g1, g2, tilt, tangential, tangential_angle)
    return "half" if exact == "quarter" and breaks else exact


def oblique_friction_default() -> float:
    """The sourced ice-on-target friction coefficient for oblique arrivals."""
    return float(load_json("ice_friction.json")["oblique_default"]["value"])


@dataclass(frozen=True)
class MeshOptions:
    """How a stone is meshed (scale-free: sizes relative to g1)."""

    size_factor: float = option(
        20.0,
        low=4.0,
        high=200.0,
        cli="--size-factor",
        aliases=("-k",),
        label="mesh size factor",
        help="element size = g1 / k; the paper uses 20",
    )
    pole_size_ratio: float | None = option(
        None,
        low=0.02,
        high=1.0,
        none_ok=True,
        cli="--pole-refinement",
        label="pole size ratio",
        help="element size at the impact pole as a fraction of g1/k; none: a uniform mesh",
    )
    pole_radius: float = option(
        0.15,
        low=0.0,
        high=0.5,
        low_open=True,
        cli="--pole-radius",
        label="pole radius",
        help="radius of the refined zone as a fraction of g1",
    )
    symmetry: str = option(
        "auto",
        choices=("auto", "full", "half", "quarter"),
        cli="--symmetry",
        help="model: auto = the smallest exact by symmetry (quarter for spheres and upright "
        "stones, half otherwise, full for friction across the mirror plane), but half, not "
        "quarter, where the ice can break",
    )

    def __post_init__(self) -> None:
        validate_options(self)


@dataclass(frozen=True)
class StoneModel:
    """What the stones of a run share: the material, the mesh options, the solver settings."""

    material: Material = field(default_factory=Material.preset)
    mesh: MeshOptions = field(default_factory=MeshOptions)
    settings: SolverSettings = field(default_factory=SolverSettings)

    def key_dict(self) -> dict:
        """Everything of the model a stone's force depends on (not the frame interval)."""
        settings = self.settings.to_dict()
        settings["output"] = {k: v for k, v in settings["output"].items() if k != "frame_interval"}
        return {
            "material": {k: v for k, v in asdict(self.material).items() if k != "source"},
            "mesh": asdict(self.mesh),
            "settings": settings,
        }

    def to_dict(self) -> dict:
        return {
            "material": asdict(self.material),
            "mesh": asdict(self.mesh),
            "settings": self.settings.to_dict(),
        }


@dataclass(frozen=True)
class StoneSpec:
    """A stone hitting the rigid plane (SI: m, rad, m/s) with the shared ``model``.

    g1: major diameter; g2: major minus minor diameter, in [0, g1/2] (SPEC section 1);
    tilt: of the short axis from the target normal, in [0, pi/2]; speed: normal impact
    speed; tangential_speed: along the target, matters only with friction;
    tangential_angle: in [0, pi], from the direction of the short axis' projection on the
    target (the side it leans to, the short axis pointing away from the target) to the
    tangential velocity.  The mirror image (-angle) gives the same normal force and the
    mirrored friction, so the field stage folds it.  In the impact frame the short axis
    leans to -y and the velocity is ``(v_t sin a, -v_t cos a, -v_n)``.
    """

    g1: float
    g2: float = 0.0
    tilt: float = 0.0
    speed: float = 100.0
    tangential_speed: float = 0.0
    model: StoneModel = field(default_factory=StoneModel)
    tangential_angle: float = 0.0

    def __post_init__(self) -> None:
        check_range("g1", self.g1, 0.0, 1.0, low_open=True, unit="m")
        if not 0.0 <= float(self.g2) <= G2_MAX_FRACTION * self.g1 * (1 + 1e-12):
            raise UsageError(
                f"g2 = {self.g2 * 1e3:.6g} mm is out of range: it must be in [0, g1/2] = "
                f"[0, {G2_MAX_FRACTION * self.g1 * 1e3:.6g}] mm (g2 = major minus minor "
                "diameter, SPEC section 1)"
            )
        check_range("speed", self.speed, 0.0, 1e4, low_open=True, unit="m/s")
        check_range("tangential speed", self.tangential_speed, 0.0, 1e4, unit="m/s")
        t = float(self.tilt)
        if not 0.0 <= t <= np.pi / 2 + 1e-9:
            raise UsageError(
                f"tilt = {np.degrees(t):.6g} deg is out of range: it must be in "
                "[0, 90] deg (fold with arccos|cos psi2|)"
            )
        a = float(self.tangential_angle)
        if not 0.0 <= a <= np.pi + 1e-9:
            raise UsageError(
                f"tangential angle = {np.degrees(a):.6g} deg is out of range: it must be in "
                "[0, 180] deg (fold the mirror image, -angle, to +angle)"
            )
        sym = self.model.mesh.symmetry
        required = choose_symmetry(
            self.g1, self.g2, self.tilt, self.uses_tangential, self.effective_tangential_angle
        )
        if sym != "auto" and _SYMMETRY_ORDER[sym] < _SYMMETRY_ORDER[required]:
            raise UsageError(
                f"a {sym} model is not exact for this stone (tilt {np.degrees(t):.3g} deg, "
                f"tangential speed {self.tangential_speed:g} m/s at {np.degrees(a):.3g} deg, "
                f"friction {self.friction:g}): use --symmetry {required} or auto"
            )
        self.mesh_spec()  # validates the mesh options against this stone

    @property
    def material(self) -> Material:
        return self.model.material

    @property
    def friction(self) -> float:
        """The friction coefficient this stone runs with (the option, or its default for
        the arrival: 0 along the normal, the sourced value for an oblique one)."""
        mu = self.model.settings.contact.friction
        if mu is not None:
            return float(mu)
        return oblique_friction_default() if self.tangential_speed > 0.0 else 0.0

    @cached_property
    def settings(self) -> SolverSettings:
        """The shared settings with the friction resolved for this stone."""
        s = self.model.settings
        if s.contact.friction is None:
            return s.with_options(friction=self.friction)
        return s

    @property
    def uses_tangential(self) -> bool:
        return self.tangential_speed > 0.0 and self.friction > 0.0

    @property
    def axisymmetric(self) -> bool:
        """A sphere or an upright stone: no direction along the target is special."""
        return self.g2 <= 1e-12 * self.g1 or self.tilt <= 1e-12

    @property
    def effective_tangential_angle(self) -> float:
        """The angle the run uses: 0 where it does not matter (no friction, axisymmetric)."""
        if not self.uses_tangential or self.axisymmetric:
            return 0.0
        return float(self.tangential_angle)

    @property
    def initial_velocity(self) -> np.ndarray:
        """Velocity in the impact frame (m/s), shape ``(3,)``."""
        vt = self.tangential_speed if self.uses_tangential else 0.0
        a = self.effective_tangential_angle
        return np.array([vt * np.sin(a), -vt * np.cos(a), -self.speed])

    @property
    def minor(self) -> float:
        return self.g1 - self.g2

    @property
    def model_symmetry(self) -> str:
        sym = self.model.mesh.symmetry
        if sym != "auto":
            return sym
        return auto_symmetry(
            self.g1,
            self.g2,
            self.tilt,
            self.uses_tangential,
            self.effective_tangential_angle,
            breaks=self.settings.model_name("failure") != "none",
        )

    def mesh_spec(self) -> MeshSpec:
        # a sphere has no tilt: fold it to 0 so that its meshes are shared
        tilt = 0.0 if self.g2 <= 1e-12 * self.g1 else float(min(self.tilt, np.pi / 2))
        m = self.model.mesh
        return MeshSpec(
            self.g1,
            self.minor,
            m.size_factor,
            m.pole_size_ratio,
            m.pole_radius,
            tilt,
            self.model_symmetry,
        )

    def geometry(self) -> dict:
        """The stone itself in the units users read (mm, deg, m/s)."""
        return {
            "g1_mm": self.g1 * 1e3,
            "g2_mm": self.g2 * 1e3,
            "tilt_deg": float(np.degrees(self.tilt)),
            "speed_m_per_s": self.speed,
            "tangential_speed_m_per_s": self.tangential_speed,
            "tangential_angle_deg": float(np.degrees(self.tangential_angle)),
            "friction": self.friction,
            "symmetry": self.model_symmetry,
        }

    def key_dict(self) -> dict:
        """Everything the force depends on, rounded so equal stones compare equal."""
        ms = self.mesh_spec()
        return {
            "hailfem": __version__,
            "g1_um": round(self.g1 * 1e6, 3),
            "g2_um": round(self.g2 * 1e6, 3),
            "tilt_mdeg": round(np.degrees(ms.tilt) * 1e3, 1),
            "speed_mm_per_s": round(self.speed * 1e3, 1),
            "tangential_mm_per_s": round(self.tangential_speed * 1e3, 1)
            if self.uses_tangential
            else 0.0,
            "tangential_angle_mdeg": round(np.degrees(self.effective_tangential_angle) * 1e3, 1),
            "friction": self.friction,
            "mesh": asdict(ms.normalised()),
            **{k: v for k, v in self.model.key_dict().items() if k != "mesh"},
        }

    def key(self) -> str:
        """Content hash of :meth:`key_dict` (stable across runs and machines)."""
        text = json.dumps(self.key_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:24]


def stone_spec(
    g1: float,
    g2: float = 0.0,
    tilt: float = 0.0,
    speed: float = 100.0,
    tangential_speed: float = 0.0,
    *,
    tangential_angle: float = 0.0,
    material: Material | None = None,
    settings: SolverSettings | None = None,
    **mesh,
) -> StoneSpec:
    """A :class:`StoneSpec` from flat keywords (mesh options by name: ``size_factor``,
    ``pole_size_ratio``, ``pole_radius``, ``symmetry``)."""
    model = StoneModel(
        material=material or Material.preset(),
        mesh=MeshOptions(**mesh),
        settings=settings or SolverSettings(),
    )
    return StoneSpec(g1, g2, tilt, speed, tangential_speed, model, tangential_angle)
