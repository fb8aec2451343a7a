"""Element mass scaling: the mesh's few flattest elements made heavier so that the whole
mesh runs at a larger step.

The explicit step is set by the mesh's smallest altitude, and a gmsh mesh of a stone has
a few slivers far below its typical element (``validation/time_step`` reports how far on
its meshes).  An element's stable step grows as the square root of its density
(``dt = l / (c (c_lin + sqrt(1 + c_lin^2)))`` with ``c = sqrt(M / rho)``), so the elements
whose step is below ``ratio`` times the smallest get the density that puts them at exactly
that step.  The cost is inertia that
is not ice: the added mass, reported in every summary and bounded by the caller.
"""

from __future__ import annotations

import numpy as np

from hailfem.fem.body import Body
from hailfem.fem.material import Material
from hailfem.mesh.quality import tet_min_altitudes

__all__ = ["element_steps", "scaled_densities", "added_node_mass"]


def element_steps(body: Body, material: Material, linear_viscosity: float = 0.0) -> np.ndarray:
    """Stable step of every undeformed element at the body's density (s), shape ``(E,)``:
    its smallest altitude over the dilatational wave speed, reduced for the linear bulk
    viscosity as in the element loop."""
    c = np.sqrt((material.bulk_modulus + 4 * material.shear_modulus / 3) / body.density)
    q = linear_viscosity * c
    return tet_min_altitudes(body.points, body.tets) / (q + np.sqrt(q * q + c * c))


def scaled_densities(steps: np.ndarray, density: float, ratio: float) -> np.ndarray:
    """Density of every element (kg/m^3), shape ``(E,)``, such that no element's stable
    step is below ``ratio`` times the smallest of ``steps`` (E,); ``ratio`` 1: all
    ``density``."""
    target = ratio * float(steps.min())
    return density * np.maximum(1.0, (target / steps) ** 2)


def added_node_mass(body: Body, densities: np.ndarray) -> np.ndarray:
    """The lumped mass the densities ``densities`` (E,) add to each node (kg), shape ``(N,)``:
    a quarter of each element's added mass (the row-sum lumping of a linear tet)."""
    extra = (densities - body.density) * body.element_volume / 4.0
    return np.bincount(body.tets.ravel(), weights=np.repeat(extra, 4), minlength=body.n_nodes)
