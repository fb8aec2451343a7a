"""One stone's impact as data: shape, attitude, speed, material, mesh and solver options."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field

import numpy as np

from hailfem import __version__
from hailfem.errors import UsageError, check_range
from hailfem.fem.material import Material
from hailfem.fem.settings import SolverSettings
from hailfem.mesh.spec import MeshSpec

__all__ = ["StoneSpec", "choose_symmetry"]


def choose_symmetry(g1: float, g2: float, tilt: float, tangential: bool) -> str:
    """The smallest exact model: quarter for a sphere or an upright stone, half otherwise.

    A tangential velocity with friction breaks the mirror symmetry (full model).
    """
    if tangential:
        return "full"
    if g2 <= 1e-12 * g1 or tilt <= 1e-12:
        return "quarter"
    return "half"


@dataclass(frozen=True)
class StoneSpec:
    """A stone hitting the rigid plane (SI: m, rad, m/s).

    The force history depends only on these fields (SPEC section 2): g1, g2, the
    tilt of the short axis from vertical, the normal speed, the tangential speed
    (only with friction), the material, the mesh and the solver settings.
    ``symmetry = "auto"`` picks the smallest exact model (:func:`choose_symmetry`).
    """

    g1: float
    g2: float = 0.0
    tilt: float = 0.0
    speed: float = 100.0
    tangential_speed: float = 0.0
    material: Material = field(default_factory=Material.preset)
    size_factor: float = 20.0
    pole_size_ratio: float | None = None
    pole_radius: float = 0.15
    symmetry: str = "auto"
    settings: SolverSettings = field(default_factory=SolverSettings)

    def __post_init__(self) -> None:
        check_range("g1", self.g1, 0.0, 1.0, low_open=True, unit="m")
        check_range("g2", self.g2, 0.0, self.g1, high_open=True, unit="m")
        check_range("speed", self.speed, 0.0, 1e4, low_open=True, unit="m/s")
        check_range("tangential speed", self.tangential_speed, 0.0, 1e4, unit="m/s")
        t = float(self.tilt)
        if not 0.0 <= t <= np.pi / 2 + 1e-9:
            raise UsageError(
                f"tilt = {np.degrees(t):.6g} deg is out of range: it must be in "
                "[0, 90] deg (fold with arccos|cos psi2|)"
            )
        if self.symmetry not in ("auto", "full", "half", "quarter"):
            raise UsageError(
                f"symmetry {self.symmetry!r} is unknown: use auto, full, half or quarter"
            )
        if self.symmetry != "full" and self.uses_tangential:
            raise UsageError("a tangential speed with friction needs the full model")
        self.mesh_spec()  # validates the mesh options

    @property
    def uses_tangential(self) -> bool:
        return self.tangential_speed > 0.0 and self.settings.friction > 0.0

    @property
    def minor(self) -> float:
        return self.g1 - self.g2

    @property
    def model_symmetry(self) -> str:
        if self.symmetry != "auto":
            return self.symmetry
        return choose_symmetry(self.g1, self.g2, self.tilt, self.uses_tangential)

    def mesh_spec(self) -> MeshSpec:
        # a sphere has no tilt: fold it to 0 so that its meshes are shared
        tilt = 0.0 if self.g2 <= 1e-12 * self.g1 else float(min(self.tilt, np.pi / 2))
        return MeshSpec(
            self.g1,
            self.minor,
            self.size_factor,
            self.pole_size_ratio,
            self.pole_radius,
            tilt,
            self.model_symmetry,
        )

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
            "material": {k: v for k, v in asdict(self.material).items() if k != "source"},
            "mesh": asdict(ms.normalised()),
            "settings": {k: v for k, v in self.settings.to_dict().items() if k != "frame_interval"},
        }

    def key(self) -> str:
        """Content hash of :meth:`key_dict` (stable across runs and machines)."""
        text = json.dumps(self.key_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:24]
