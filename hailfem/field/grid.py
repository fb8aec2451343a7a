"""Non-overlapping stone centres on a grid of cubes of side delta (SPEC section 1).

The domain is divided into ``floor(C_k / delta)`` cubes per axis (the paper's ceil
would let the last layer stick out of the domain) and ``n`` distinct cubes are
drawn uniformly without replacement (the paper's independent per-axis draws can
put two stones in one cube).  Centres of distinct cubes are at least ``delta``
apart, so stones no larger than ``delta`` never overlap.  Cost is O(n) whatever
the domain volume: numpy's sampler without replacement draws from the cube
index range without enumerating it.
"""

from __future__ import annotations

import numpy as np

from hailfem.errors import UsageError

__all__ = ["cells_per_axis", "grid_centres"]


def cells_per_axis(extent_m: np.ndarray, delta_m: float) -> np.ndarray:
    """Number of whole cubes of side ``delta_m`` along each axis, shape ``(3,)``."""
    # the small relative slack keeps an exact multiple (2 m / 0.5 m) from losing a cube
    return np.floor(np.asarray(extent_m, dtype=float) / delta_m * (1.0 + 1e-12)).astype(np.int64)


def grid_centres(
    rng: np.random.Generator, n: int, extent_m: np.ndarray, delta_m: float
) -> np.ndarray:
    """Centres (m) of ``n`` distinct random cubes, shape ``(n, 3)``.

    Raises :class:`UsageError` when the domain holds fewer than ``n`` cubes.
    """
    counts = cells_per_axis(extent_m, delta_m)
    total = int(np.prod(counts))
    if n > total:
        raise UsageError(
            f"domain {tuple(float(c) for c in extent_m)} m holds {total} cubes of side "
            f"{delta_m * 1e3:.3g} mm (the largest stone) but the field has {n} "
            f"stone{'s' if n != 1 else ''}: enlarge the domain"
        )
    if n == 0:
        return np.zeros((0, 3))
    flat = rng.choice(total, size=n, replace=False, shuffle=True)
    j = np.stack(np.unravel_index(flat, tuple(counts)), axis=1)
    return (j + 0.5) * delta_m
