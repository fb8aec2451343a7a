"""The hail field as data: a domain, the parameters it was drawn with, and its stones."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hailfem.errors import UsageError, check_range
from hailfem.field.arrival import contact_times, half_extent, symmetry_axis, tilt
from hailfem.field.distribution import SizeDistribution

__all__ = ["Domain", "FieldParameters", "Field", "COUNT_LAWS"]

COUNT_LAWS = ("ceil", "poisson")


@dataclass(frozen=True)
class Domain:
    """Cuboid C_L x C_W x C_H (m) above the target plane Z = 0."""

    length: float = 2.0
    width: float = 2.0
    height: float = 20.0

    def __post_init__(self) -> None:
        for name in ("length", "width", "height"):
            check_range(f"domain {name}", getattr(self, name), 0.0, low_open=True, unit="m")

    @property
    def extent(self) -> np.ndarray:
        """(C_L, C_W, C_H) in m, shape ``(3,)``."""
        return np.array([self.length, self.width, self.height])

    @property
    def volume(self) -> float:
        """m^3."""
        return self.length * self.width * self.height


@dataclass(frozen=True)
class FieldParameters:
    """Everything a random field is drawn from.

    ``velocity`` (m/s) is shared by all stones; its z component must be negative
    (falling).  The paper's case is ``(0, 0, -v0)``; a horizontal part gives an
    oblique fall.  ``g2_max_fraction`` bounds g2 / g1 (the paper: 1/2).
    """

    domain: Domain = field(default_factory=Domain)
    distribution: SizeDistribution = field(default_factory=SizeDistribution.preset)
    velocity: tuple[float, float, float] = (0.0, 0.0, -100.0)
    count_law: str = "ceil"
    g2_max_fraction: float = 0.5

    def __post_init__(self) -> None:
        if self.count_law not in COUNT_LAWS:
            raise UsageError(f"count law {self.count_law!r} is unknown: use one of {COUNT_LAWS}")
        if len(self.velocity) != 3:
            raise UsageError(f"velocity {self.velocity!r} must have three components (m/s)")
        vz = float(self.velocity[2])
        if not vz < 0:
            raise UsageError(f"v_z = {vz} m/s must be < 0: stones fall towards Z = 0 (v0 > 0)")
        check_range("g2 max fraction", self.g2_max_fraction, 0.0, 1.0, high_open=True)

    @property
    def v0(self) -> float:
        """Normal impact speed -v_z (m/s)."""
        return -float(self.velocity[2])

    @property
    def expected_count(self) -> float:
        """n_V * V, the mean number of stones."""
        return self.distribution.number_density * self.domain.volume


@dataclass
class Field:
    """A realised hail field; arrays are SI, one row per stone.

    g1, g2: (N,) m.  centre: (N, 3) m.  psi1, psi2: (N,) rad.  velocity,
    angular_velocity: (N, 3) m/s and rad/s.
    """

    domain: Domain
    g1: np.ndarray
    g2: np.ndarray
    centre: np.ndarray
    psi1: np.ndarray
    psi2: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    parameters: FieldParameters | None = None
    seed: int | None = None
    index: int = 0
    name: str = ""

    def __post_init__(self) -> None:
        n = len(self.g1)
        shapes = {
            "g2": (self.g2, (n,)),
            "centre": (self.centre, (n, 3)),
            "psi1": (self.psi1, (n,)),
            "psi2": (self.psi2, (n,)),
            "velocity": (self.velocity, (n, 3)),
            "angular_velocity": (self.angular_velocity, (n, 3)),
        }
        for key, (arr, shape) in shapes.items():
            if np.shape(arr) != shape:
                raise UsageError(f"field array {key} has shape {np.shape(arr)}, expected {shape}")
        if n and (np.any(self.g1 <= 0) or np.any(self.g2 < 0) or np.any(self.g2 >= self.g1)):
            raise UsageError("every stone needs g1 > 0 and 0 <= g2 < g1")

    @property
    def n_stones(self) -> int:
        return len(self.g1)

    @property
    def minor_diameter(self) -> np.ndarray:
        """g1 - g2 (m), shape ``(N,)``."""
        return self.g1 - self.g2

    @property
    def tilt(self) -> np.ndarray:
        """Short-axis tilt from vertical in [0, pi/2] (rad), shape ``(N,)``."""
        return tilt(self.psi2)

    @property
    def axis(self) -> np.ndarray:
        """Unit short axis of every stone, shape ``(N, 3)``."""
        return symmetry_axis(self.psi1, self.psi2)

    @property
    def half_extent(self) -> np.ndarray:
        """Vertical half-extent (m), shape ``(N,)``."""
        return half_extent(self.g1, self.g2, self.psi2)

    @property
    def contact_time(self) -> np.ndarray:
        """First contact with Z = 0 from the support height (s), shape ``(N,)``."""
        return contact_times(self.centre[:, 2], self.half_extent, self.velocity[:, 2])

    @property
    def centre_arrival_time(self) -> np.ndarray:
        """The paper's X3 / v0 (s), shape ``(N,)``."""
        return contact_times(self.centre[:, 2], 0.0, self.velocity[:, 2])
