"""The typed summary of one impact: what a stone run reports, with units in every name."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from hailfem.fem import layout as L

__all__ = ["ImpactSummary", "CONTACT_DURATION_DEFINITION", "peak"]

CONTACT_DURATION_DEFINITION = "first to last output bin above 1 % of the peak"


def peak(t: np.ndarray, f: np.ndarray) -> tuple[float, float]:
    """``(largest value, its time)`` of a signal (0, 0 if empty)."""
    if f.size == 0:
        return 0.0, 0.0
    k = int(np.argmax(f))
    return float(f[k]), float(t[k])


@dataclass(frozen=True)
class ImpactSummary:
    """Scalars of one impact (whole physical body, even when a half or quarter ran).

    ``peak_force_kN`` and ``time_to_peak_ms`` are keyed by signal name (``raw``, the bin
    mean ``mean1us``, the run's filter); ``element_fates`` gives the fraction of elements
    per final status (:data:`layout.STATUS_NAMES`); ``physics`` names the model of every
    slot with its options (:meth:`SolverSettings.describe`).
    """

    peak_force_kN: dict[str, float]
    time_to_peak_ms: dict[str, float]
    impulse_Ns: float
    momentum_Ns: float
    impulse_over_momentum: float
    contact_duration_ms: float
    energies_J: dict[str, float]
    element_fates: dict[str, float]
    steps: int
    dt_min_s: float
    dt_max_s: float
    n_nodes: int
    n_elements: int
    model_fraction: float
    mass_kg: float
    simulated_time_ms: float
    end_reason: str | None
    max_energy_balance_error: float
    solver_time_s: float
    wall_time_s: float
    element_cycles: float
    ns_per_element_cycle: float
    physics: dict[str, Any]
    contact_duration_definition: str = CONTACT_DURATION_DEFINITION
    tangential_impulse_Ns: tuple[float, float] = (0.0, 0.0)
    peak_tangential_force_kN: float = 0.0
    target: dict = field(default_factory=dict)  # a moving target's numbers (contact model)
    # mass scaling's added mass as a fraction of mass_kg (momentum_Ns is without it)
    added_mass_fraction: float = 0.0

    @property
    def eroded_fraction(self) -> float:
        """Fraction of elements that left the mesh, for any reason."""
        return float(sum(v for k, v in self.element_fates.items() if k.startswith("eroded")))

    @property
    def failed_fraction(self) -> float:
        """Fraction of elements failed (crushed ice, floored included) and still in the mesh."""
        return float(self.element_fates.get("failed", 0.0) + self.element_fates.get("floored", 0.0))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["eroded_fraction"] = self.eroded_fraction
        d["failed_fraction"] = self.failed_fraction
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ImpactSummary:
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})


def element_fates(status: np.ndarray) -> dict[str, float]:
    """Fraction of elements per status name, shape-independent."""
    counts = np.bincount(status.astype(np.int64), minlength=len(L.STATUS_NAMES))
    n = max(status.size, 1)
    return {name: float(counts[i] / n) for i, name in enumerate(L.STATUS_NAMES)}
