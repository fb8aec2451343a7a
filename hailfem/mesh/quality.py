"""Shape measures of linear tetrahedra that decide the explicit time step."""

from __future__ import annotations

import numpy as np

__all__ = ["tet_volumes", "tet_min_altitudes"]

_FACES = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])


def tet_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Signed volumes, shape ``(E,)``; ``points`` (N, 3), ``tets`` (E, 4)."""
    p = points[tets]
    return (
        np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))
        / 6.0
    )


def tet_min_altitudes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Smallest altitude of each tetrahedron, 3 V / largest face area, shape ``(E,)``.

    This is the characteristic length of the CFL condition for linear tets.
    """
    p = points[tets]
    areas = np.stack(
        [
            0.5 * np.linalg.norm(np.cross(p[:, f[1]] - p[:, f[0]], p[:, f[2]] - p[:, f[0]]), axis=1)
            for f in _FACES
        ],
        axis=1,
    )
    return 3.0 * np.abs(tet_volumes(points, tets)) / areas.max(axis=1)
