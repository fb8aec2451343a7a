"""The code version that cached results are keyed by: a hash of the solver's source."""

from __future__ import annotations

import hashlib
from functools import cache
from pathlib import Path

__all__ = ["code_version"]

_SOLVER_PACKAGES = ("fem", "mesh", "stone")


@cache
def code_version() -> str:
    """sha256 (first 16 hex) of every source file a stone result depends on.

    Any change to the mesher, solver or stone stage gives new keys, so no stale
    result is ever reused; changes elsewhere (CLI, statistics) keep the cache.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for pkg in _SOLVER_PACKAGES:
        for f in sorted((root / pkg).glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    h.update((root / "data" / "tippmann2013_ice.json").read_bytes())
    return h.hexdigest()[:16]
