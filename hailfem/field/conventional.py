"""The conventional add-one-and-check-overlap placement, kept as the speed baseline.

Each new stone gets a uniform random centre inside the domain and is accepted when
it lies at least ``delta`` from every stone placed so far (the same constraint as
the grid method), else it is redrawn.  Every insertion checks all previous stones,
so the cost grows as O(n^2); the paper's Fig. 8 compares against this method.
"""

from __future__ import annotations

import numpy as np

from hailfem.errors import UsageError

__all__ = ["sequential_centres"]


def sequential_centres(
    rng: np.random.Generator,
    n: int,
    extent_m: np.ndarray,
    delta_m: float,
    max_tries: int = 10_000,
) -> np.ndarray:
    """Centres (m) placed one at a time with overlap checks, shape ``(n, 3)``."""
    extent = np.asarray(extent_m, dtype=float)
    low, high = np.full(3, delta_m / 2), extent - delta_m / 2
    if np.any(high < low):
        raise UsageError(f"domain {tuple(extent)} m is smaller than one stone of {delta_m} m")
    centres = np.empty((n, 3))
    delta2 = delta_m * delta_m
    for i in range(n):
        for _ in range(max_tries):
            c = rng.uniform(low, high)
            d = centres[:i] - c
            if i == 0 or np.min(np.einsum("ij,ij->i", d, d)) >= delta2:
                centres[i] = c
                break
        else:
            raise UsageError(f"no free place for stone {i + 1} of {n} after {max_tries} tries")
    return centres
