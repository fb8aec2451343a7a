"""Stage 2a: stone meshes (gmsh oblate spheroids, optional pole refinement and mirror cuts)."""

from hailfem.mesh.cache import cache_dir, mesh_stone, reference_mesh_dir
from hailfem.mesh.quality import tet_min_altitudes, tet_volumes
from hailfem.mesh.spec import SYMMETRIES, MeshSpec, pole_point, tilt_rotation
from hailfem.mesh.stone_mesh import StoneMesh, read_stone_mesh

__all__ = [
    "SYMMETRIES",
    "MeshSpec",
    "StoneMesh",
    "cache_dir",
    "mesh_stone",
    "pole_point",
    "read_stone_mesh",
    "reference_mesh_dir",
    "tet_min_altitudes",
    "tet_volumes",
    "tilt_rotation",
]
