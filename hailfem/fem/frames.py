"""ParaView output: a VTU file per frame and a ``.pvd`` index, written by a monitor.

Point data: displacement, velocity (m, m/s).  Cell data: von Mises stress,
pressure (Pa, positive in compression), plastic strain, failed (crushed or floored) and
eroded flags, and ``status``, the element's fate (0 intact, 1 failed, 2 floored, 3 eroded
by tension, 4 eroded as too distorted, 5 eroded as inverted, 6 dispersed:
:data:`hailfem.fem.layout.STATUS_NAMES`).  Eroded elements stay in the file with ``eroded =
1`` (threshold them away in ParaView); nodes left without elements are written as vertex
cells, so the debris stays visible.
"""

from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from hailfem.atomic import atomic_write, atomic_write_text
from hailfem.fem import layout as L
from hailfem.fem.monitors import Monitor, Run

__all__ = ["FrameWriter", "write_pvd", "frame_mesh"]


def frame_mesh(run: Run):
    """A ``meshio.Mesh`` of the current state."""
    import meshio

    st = run.state
    s = st.s
    von_mises = np.sqrt(
        1.5
        * (
            s[:, 0] ** 2
            + s[:, 1] ** 2
            + s[:, 2] ** 2
            + 2 * (s[:, 3] ** 2 + s[:, 4] ** 2 + s[:, 5] ** 2)
        )
    )
    eroded = (st.status >= L.GONE).astype(np.int8)
    failed = ((st.status == L.FAILED) | (st.status == L.FLOORED)).astype(np.int8)
    connected = np.zeros(len(st.x), dtype=bool)
    connected[st.conn[st.active[: st.n_active]].ravel()] = True
    free = np.nonzero(~connected)[0]
    cells = [("tetra", st.conn.astype(np.int64))]
    data = {
        "von_mises_Pa": [np.where(eroded, 0.0, von_mises)],
        "pressure_Pa": [np.where(eroded, 0.0, -st.sm)],
        "plastic_strain": [st.eps_p.copy()],
        "failed": [failed],
        "eroded": [eroded],
        "status": [st.status.astype(np.int8)],
    }
    if free.size:
        cells.append(("vertex", free.reshape(-1, 1)))
        for k, v in data.items():
            v.append(
                np.ones(free.size, dtype=v[0].dtype)
                if k == "eroded"
                else np.full(free.size, L.ERODED, dtype=v[0].dtype)
                if k == "status"
                else np.zeros(free.size, dtype=v[0].dtype)
            )
    return meshio.Mesh(
        points=st.x.copy(),
        cells=cells,
        point_data={"displacement_m": st.x - run.body.points, "velocity_m_per_s": st.v.copy()},
        cell_data=data,
    )


def write_pvd(path: str | os.PathLike, entries: list[tuple[float, str]]) -> Path:
    """A ParaView collection file listing ``(time_s, relative_file)`` entries."""
    rows = "\n".join(
        f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(f)}/>'
        for t, f in entries
    )
    text = (
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
        f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n"
    )
    return atomic_write_text(path, text)


class FrameWriter(Monitor):
    """Write ``frame_NNNN.vtu`` every ``interval`` seconds and ``stone.pvd`` beside them."""

    def __init__(self, directory: str | os.PathLike, interval: float, name: str = "stone"):
        self.directory = Path(directory)
        self.interval = interval
        self.name = name
        self.entries: list[tuple[float, str]] = []
        self.next_time = 0.0

    def _write(self, run: Run) -> None:
        import meshio

        fname = f"{self.name}_{len(self.entries):04d}.vtu"
        run.state.sync_positions()
        mesh = frame_mesh(run)
        atomic_write(
            self.directory / fname,
            lambda tmp: meshio.write(tmp, mesh, file_format="vtu", binary=True),
        )
        self.entries.append((run.state.time, fname))
        self.next_time = run.state.time + self.interval

    def start(self, run: Run) -> None:
        self._write(run)

    def check(self, run: Run) -> str | None:
        if run.state.time >= self.next_time - 1e-15:
            self._write(run)
        return None

    def finish(self, run: Run) -> None:
        if not self.entries or self.entries[-1][0] < run.state.time:
            self._write(run)
        write_pvd(self.directory / f"{self.name}.pvd", self.entries)
