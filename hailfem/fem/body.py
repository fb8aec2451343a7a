"""A deformable body as plain arrays: nodes, tets, lumped masses, constraints.

scikit-fem supplies the reference element volumes and the lumped (row-sum) mass;
nodes are renumbered by reverse Cuthill-McKee so that the element loop touches
memory in order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee

__all__ = ["Body", "make_body", "lumped_mass_skfem", "FIX_X", "FIX_Y", "FIX_Z"]

FIX_X, FIX_Y, FIX_Z = 1, 2, 4


@dataclass(frozen=True)
class Body:
    """Arrays of one body, SI units.

    points: (N, 3) m; tets: (E, 4) int32, positively oriented; node_mass: (N,) kg;
    element_volume: (E,) m^3; density: kg/m^3 used for the masses (after any
    volume correction); fix: (N,) uint8 bitmask of zero velocity components
    (mirror planes); outer_nodes: node indices of the free surface;
    mass_fraction: share of the physical body the model holds (1, 1/2, 1/4).
    """

    points: np.ndarray
    tets: np.ndarray
    node_mass: np.ndarray
    element_volume: np.ndarray
    density: float
    fix: np.ndarray
    outer_nodes: np.ndarray
    mass_fraction: float = 1.0

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @property
    def n_elements(self) -> int:
        return len(self.tets)

    @property
    def mass(self) -> float:
        """Mass of the modelled part (kg)."""
        return float(self.node_mass.sum())

    @property
    def full_mass(self) -> float:
        """Mass of the whole physical body (kg)."""
        return self.mass / self.mass_fraction


def lumped_mass_skfem(points: np.ndarray, tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(row-sum lumped mass per unit density (N,), element volumes (E,))`` via scikit-fem."""
    from skfem import Basis, BilinearForm, ElementTetP1, MeshTet, asm

    mesh = MeshTet(np.ascontiguousarray(points.T), np.ascontiguousarray(tets.T))
    basis = Basis(mesh, ElementTetP1(), intorder=2)

    @BilinearForm
    def mass(u, v, _):
        return u * v

    lumped = np.asarray(asm(mass, basis).sum(axis=1)).ravel()
    return lumped, np.asarray(basis.dx.sum(axis=1))


def _renumber(n_nodes: int, tets: np.ndarray) -> np.ndarray:
    """Permutation ``new -> old`` of the nodes by reverse Cuthill-McKee."""
    rows = np.repeat(tets, 4, axis=1).ravel()
    cols = np.tile(tets, (1, 4)).ravel()
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n_nodes, n_nodes)).tocsr()
    return np.asarray(reverse_cuthill_mckee(graph, symmetric_mode=True))


def make_body(
    points: np.ndarray,
    tets: np.ndarray,
    density: float,
    fix: np.ndarray | None = None,
    outer_nodes: np.ndarray | None = None,
    target_volume: float | None = None,
    mass_fraction: float = 1.0,
) -> Body:
    """Assemble a :class:`Body`; ``target_volume`` rescales the density so that the
    mass equals ``density * target_volume`` (the exact, not the tessellated, volume)."""
    from hailfem.mesh.quality import tet_volumes

    points = np.asarray(points, dtype=float)
    tets = np.array(tets, dtype=np.int64)
    flip = tet_volumes(points, tets) < 0
    tets[flip] = tets[flip][:, [0, 2, 1, 3]]
    n = len(points)
    fix = np.zeros(n, dtype=np.uint8) if fix is None else np.asarray(fix, dtype=np.uint8)
    outer = np.zeros(0, dtype=np.int64) if outer_nodes is None else np.asarray(outer_nodes)
    order = _renumber(n, tets)
    new_of_old = np.empty(n, dtype=np.int64)
    new_of_old[order] = np.arange(n)
    points, fix = points[order], fix[order]
    tets = new_of_old[tets]
    tets = tets[np.argsort(tets.min(axis=1), kind="stable")]
    outer = np.sort(new_of_old[outer])
    lumped, volumes = lumped_mass_skfem(points, tets)
    rho = density if target_volume is None else density * target_volume / volumes.sum()
    return Body(
        points=np.ascontiguousarray(points),
        tets=np.ascontiguousarray(tets.astype(np.int32)),
        node_mass=rho * lumped,
        element_volume=volumes,
        density=float(rho),
        fix=np.ascontiguousarray(fix),
        outer_nodes=outer,
        mass_fraction=mass_fraction,
    )
