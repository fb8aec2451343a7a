"""``hailfem compile``: compile the solver's kernels for the default physics, once.

numba compiles the fused time loop the first time a combination of physical models runs
and caches the machine code beside hailfem's sources (:mod:`hailfem.fem.kernel_cache`):
any later process loads it instead of compiling.  Setup runs this, so that a newcomer's
first run does not compile (``validation/field_S0_speed`` times the paper's S0 field as a
newcomer's first run, with and without this step).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

__all__ = ["register", "compile_default_kernels"]

# a small stone of the paper's S0 field (g1 10 mm, g2 4 mm, tilt 80 deg, 100 m/s) on a
# coarse mesh: what it compiles is the default physics, whatever the stone
WARM_STONE = {"g1": 0.010, "g2": 0.004, "tilt_deg": 80.0, "speed": 100.0, "size_factor": 4}


def compile_default_kernels() -> float:
    """Run one small stone with the default physics; returns the wall time (s).

    Its mesh goes to a temporary cache (``HAILFEM_CACHE`` is restored afterwards), so the
    user's mesh and result caches are untouched; only numba's kernel cache fills."""
    import numpy as np

    from hailfem.stone import simulate_stone, stone_spec

    t0 = time.perf_counter()
    before = os.environ.get("HAILFEM_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["HAILFEM_CACHE"] = tmp
        try:
            s = WARM_STONE
            simulate_stone(
                stone_spec(
                    s["g1"],
                    s["g2"],
                    float(np.radians(s["tilt_deg"])),
                    s["speed"],
                    size_factor=s["size_factor"],
                )
            )
        finally:
            if before is None:
                os.environ.pop("HAILFEM_CACHE", None)
            else:
                os.environ["HAILFEM_CACHE"] = before
    return time.perf_counter() - t0


def _compile(a: argparse.Namespace) -> int:
    wall = compile_default_kernels()
    print(f"compiled (or loaded) the default physics' kernels in {wall:.1f} s")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compile",
        help="compile the solver's kernels for the default physics once (setup runs it)",
        description="Run one small stone (10 mm, coarse mesh) with the default physics so that "
        "numba compiles the solver's kernels and caches them beside hailfem's sources; later "
        "runs load them instead of compiling (validation/field_S0_speed measures a first run "
        "with and without this step). Other physics (--failure, --contact, ...) compile on "
        "their first run. Touches no result or mesh cache.",
    )
    p.set_defaults(func=_compile)
