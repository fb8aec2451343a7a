"""Put a meshed stone in the impact frame and give it the exact stone's mass."""

from __future__ import annotations

import numpy as np

from hailfem.fem.body import FIX_X, FIX_Y, Body, make_body
from hailfem.fem.material import Material
from hailfem.mesh.spec import pole_point, tilt_rotation
from hailfem.mesh.stone_mesh import StoneMesh

__all__ = ["stone_body"]


def stone_body(mesh: StoneMesh, material: Material) -> Body:
    """The body of a stone touching Z = 0 at its lowest point at t = 0.

    The mesh is tilted about x (the mirror plane x = 0 stays a mirror plane) and
    shifted so that the exact spheroid's lowest point is at the origin; the mesh's
    nodes lie on the exact surface, so no node starts below the plane.  The
    tessellation is smaller than the spheroid (0.35 % at k = 20), so the density is
    scaled to give the exact mass, and with it the exact momentum and energy; the
    geometry is left as meshed.
    """
    spec = mesh.spec
    rot = tilt_rotation(spec.tilt)
    points = mesh.points @ rot.T
    pole = rot @ pole_point(spec.major, spec.minor, spec.tilt)
    points = points - pole
    points[:, 2] = np.maximum(points[:, 2], 0.0)  # round-off below the plane
    fix = np.zeros(len(points), dtype=np.uint8)
    fix[mesh.mirror_x_nodes] |= FIX_X
    fix[mesh.mirror_y_nodes] |= FIX_Y
    return make_body(
        points,
        mesh.tets,
        material.density,
        fix=fix,
        outer_nodes=mesh.outer_nodes,
        target_volume=spec.exact_volume,
        mass_fraction=spec.fraction,
    )
