"""Stage 2: one stone's impact, from its spec to its force history."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hailfem.fem.monitors import Monitor
from hailfem.fem.solve import ImpactResult, simulate
from hailfem.mesh.cache import mesh_stone
from hailfem.stone.placement import stone_body
from hailfem.stone.spec import StoneSpec

__all__ = ["StoneResult", "simulate_stone"]


@dataclass
class StoneResult:
    """A stone's spec, its impact result and the mesh it ran on."""

    spec: StoneSpec
    impact: ImpactResult
    mesh_min_altitude_ratio: float

    @property
    def summary(self) -> dict:
        return self.impact.summary


def simulate_stone(spec: StoneSpec, monitors: Sequence[Monitor] = ()) -> StoneResult:
    """Mesh (cached), place and run one stone; time limits scale with g1 / v0."""
    mesh = mesh_stone(spec.mesh_spec())
    body = stone_body(mesh, spec.material)
    velocity = np.array([0.0, spec.tangential_speed if spec.uses_tangential else 0.0, -spec.speed])
    impact = simulate(
        body,
        spec.material,
        spec.settings,
        velocity,
        time_scale=spec.g1 / spec.speed,
        monitors=monitors,
    )
    impact.summary.update(
        {
            "g1_mm": spec.g1 * 1e3,
            "g2_mm": spec.g2 * 1e3,
            "tilt_deg": float(np.degrees(spec.tilt)),
            "speed_m_per_s": spec.speed,
            "symmetry": spec.model_symmetry,
            "size_factor": spec.size_factor,
            "pole_size_ratio": spec.pole_size_ratio,
            "mesh_min_altitude_ratio": mesh.min_altitude_ratio,
            "material": spec.material.name,
            "failure": spec.settings.failure,
            "key": spec.key(),
        }
    )
    return StoneResult(spec=spec, impact=impact, mesh_min_altitude_ratio=mesh.min_altitude_ratio)
