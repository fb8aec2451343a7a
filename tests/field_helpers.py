"""Tiny fields that run through the solver in seconds."""

from __future__ import annotations

import numpy as np

from hailfem.field import Domain, Field

FAST = ["-k", "6", "--executor", "serial", "--no-progress"]


def tiny_field(n=4, speed=30.0, duplicate=False, seed=3, name="tiny"):
    rng = np.random.default_rng(seed)
    g1 = rng.uniform(5e-3, 7e-3, n)
    g2 = rng.uniform(0, 0.3, n) * g1
    psi2 = rng.uniform(0, np.pi, n)
    if duplicate:
        g1[1], g2[1], psi2[1] = g1[0], g2[0], psi2[0]
    centre = np.c_[rng.uniform(0.1, 0.9, n), rng.uniform(0.1, 0.9, n), np.linspace(0.05, 0.95, n)]
    return Field(
        domain=Domain(1.0, 1.0, 1.0),
        g1=g1,
        g2=g2,
        centre=centre,
        psi1=rng.uniform(0, 2 * np.pi, n),
        psi2=psi2,
        velocity=np.tile([0.0, 0.0, -speed], (n, 1)),
        angular_velocity=np.zeros((n, 3)),
        name=name,
    )
