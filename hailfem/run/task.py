"""What a worker runs for one stone, in a module that imports only the stone's own stack.

A process-pool worker imports the module of the function it is handed; this one loads
the mesher, the solver and the record format, not the field, statistics and output code of
the process that hands out the stones (``time python -c "import hailfem.run.task"`` on
the 2-core development machine: 0.84 s, against 0.97 s for :mod:`hailfem.run.field_run`).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from hailfem.run.record import StoneRecord, record_from_result
from hailfem.stone.spec import StoneSpec

__all__ = ["run_stone_task"]


def run_stone_task(spec: StoneSpec, frames: bool = False) -> tuple[StoneRecord, dict | None]:
    """Simulate one stone (in a worker): its record and, if asked, its ParaView frames as
    ``{file name: bytes}`` (written in a private temporary folder, then read back)."""
    from hailfem.fem.frames import FrameWriter
    from hailfem.stone.simulate import simulate_stone

    if not frames:
        return record_from_result(spec.key(), simulate_stone(spec)), None
    tmp = Path(tempfile.mkdtemp(prefix="hailfem-frames-"))
    try:
        interval = spec.settings.output.frame_interval or 1e-5
        result = simulate_stone(spec, [FrameWriter(tmp, interval)])
        files = {p.name: p.read_bytes() for p in sorted(tmp.iterdir())}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return record_from_result(spec.key(), result), files
