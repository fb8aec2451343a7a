"""ParaView scene of a field: every stone placed and oriented at t = 0, and the target.

``scene.pvd`` holds two parts: ``target.vtu`` (the plane Z = 0 under the domain) and
``stones.vtu`` (each stone's mesh rotated by R = Rz(psi1) Rx(psi2) and moved to its
centre; cell data ``stone`` and ``g1_mm``).  With per-stone deformation frames,
``frames.pvd`` lists every stone's series as its own part at field time (arrival +
frame time); those frames are in each stone's impact frame (tilted about x, lowest
point at the origin).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from hailfem.atomic import atomic_write, atomic_write_text
from hailfem.field.model import Field
from hailfem.mesh.cache import mesh_stone
from hailfem.mesh.spec import MeshSpec

__all__ = ["euler_rotation", "write_field_scene", "write_frames_index"]


def euler_rotation(psi1: float, psi2: float) -> np.ndarray:
    """R = Rz(psi1) Rx(psi2), shape ``(3, 3)``: body frame (short axis z) to the field."""
    c1, s1, c2, s2 = np.cos(psi1), np.sin(psi1), np.cos(psi2), np.sin(psi2)
    rz = np.array([[c1, -s1, 0.0], [s1, c1, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c2, -s2], [0.0, s2, c2]])
    return rz @ rx


def _write(path: Path, mesh) -> None:
    import meshio

    atomic_write(path, lambda tmp: meshio.write(tmp, mesh, file_format="vtu", binary=True))


def write_field_scene(fld: Field, out: str | os.PathLike, size_factor: float = 8.0) -> Path:
    """Write ``out/scene.pvd`` with the stones (full meshes, ``g1/size_factor``) and target."""
    import meshio

    out = Path(out)
    points, cells, stone_id, g1 = [], [], [], []
    offset = 0
    for i in range(fld.n_stones):
        m = mesh_stone(MeshSpec(float(fld.g1[i]), float(fld.minor_diameter[i]), size_factor))
        p = m.points @ euler_rotation(fld.psi1[i], fld.psi2[i]).T + fld.centre[i]
        points.append(p)
        cells.append(m.tets + offset)
        stone_id.append(np.full(len(m.tets), i))
        g1.append(np.full(len(m.tets), fld.g1[i] * 1e3))
        offset += len(p)
    stones = meshio.Mesh(
        points=np.vstack(points) if points else np.zeros((0, 3)),
        cells=[("tetra", np.vstack(cells) if cells else np.zeros((0, 4), dtype=int))],
        cell_data={
            "stone": [np.concatenate(stone_id) if stone_id else np.zeros(0, int)],
            "g1_mm": [np.concatenate(g1) if g1 else np.zeros(0)],
        },
    )
    d = fld.domain
    target = meshio.Mesh(
        points=np.array(
            [[0, 0, 0], [d.length, 0, 0], [d.length, d.width, 0], [0, d.width, 0]], dtype=float
        ),
        cells=[("quad", np.array([[0, 1, 2, 3]]))],
    )
    _write(out / "stones.vtu", stones)
    _write(out / "target.vtu", target)
    text = (
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        '    <DataSet timestep="0" part="0" file="target.vtu"/>\n'
        '    <DataSet timestep="0" part="1" file="stones.vtu"/>\n'
        "  </Collection>\n</VTKFile>\n"
    )
    return atomic_write_text(out / "scene.pvd", text)


def write_frames_index(path: str | os.PathLike, stones: list[tuple[int, float, Path]]) -> Path:
    """``frames.pvd``: for each ``(stone, arrival_s, stone_pvd)`` its frames at field time."""
    from xml.etree import ElementTree

    path = Path(path)
    rows = []
    for stone, arrival, pvd in stones:
        root = ElementTree.parse(pvd).getroot()
        for ds in root.findall("./Collection/DataSet"):
            f = os.path.relpath(pvd.parent / ds.get("file"), path.parent)
            rows.append((arrival + float(ds.get("timestep")), f, stone))
    rows.sort()
    text = "\n".join(f'    <DataSet timestep="{t:.9g}" part="{p}" file="{f}"/>' for t, f, p in rows)
    return atomic_write_text(
        path,
        '<?xml version="1.0"?>\n<VTKFile type="Collection" '
        f'version="0.1">\n  <Collection>\n{text}\n  </Collection>\n'
        "</VTKFile>\n",
    )
