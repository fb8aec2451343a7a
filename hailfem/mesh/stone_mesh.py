"""A meshed stone: scikit-fem mesh plus the node sets the solver needs."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hailfem.mesh.quality import tet_volumes
from hailfem.mesh.spec import MeshSpec

__all__ = ["StoneMesh", "read_stone_mesh"]


@dataclass(frozen=True)
class StoneMesh:
    """Linear tetrahedra of one stone in its body frame (short axis z), SI units.

    points: (N, 3) m; tets: (E, 4) node indices, positively oriented; outer_nodes,
    mirror_x_nodes, mirror_y_nodes: node indices of the tagged surfaces; skfem: the
    scikit-fem ``MeshTet`` of the same nodes (with its named boundaries).
    """

    spec: MeshSpec
    points: np.ndarray
    tets: np.ndarray
    outer_nodes: np.ndarray
    mirror_x_nodes: np.ndarray
    mirror_y_nodes: np.ndarray
    min_altitude_ratio: float
    skfem: object

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @property
    def n_elements(self) -> int:
        return len(self.tets)

    @property
    def volume(self) -> float:
        """Volume of the tessellation (m^3); a little below the exact spheroid's."""
        return float(tet_volumes(self.points, self.tets).sum())


def _boundary_nodes(mesh, name: str) -> np.ndarray:
    facets = (mesh.boundaries or {}).get(name)
    if facets is None:
        return np.zeros(0, dtype=np.int64)
    return np.unique(mesh.facets[:, facets]).astype(np.int64)


def read_stone_mesh(
    path: str | os.PathLike, spec: MeshSpec, min_altitude_ratio: float
) -> StoneMesh:
    """Read a normalised (g1 = 1) mesh file and scale it to ``spec.major``."""
    import meshio
    from skfem.io.meshio import from_meshio

    # name the format: for .msh meshio tries ANSYS first and prints its failure
    mesh = from_meshio(meshio.read(str(Path(path)), file_format="gmsh"))
    mesh = mesh.scaled(spec.major)
    points = np.ascontiguousarray(mesh.p.T)
    tets = np.ascontiguousarray(mesh.t.T.astype(np.int64))
    vol = tet_volumes(points, tets)
    flip = vol < 0
    if np.any(flip):  # keep every element positively oriented
        tets[flip] = tets[flip][:, [0, 2, 1, 3]]
    return StoneMesh(
        spec=spec,
        points=points,
        tets=tets,
        outer_nodes=_boundary_nodes(mesh, "outer"),
        mirror_x_nodes=_boundary_nodes(mesh, "mirror_x"),
        mirror_y_nodes=_boundary_nodes(mesh, "mirror_y"),
        min_altitude_ratio=min_altitude_ratio,
        skfem=mesh,
    )
