"""The code version that cached results are keyed by: a hash of the solver's source."""

from __future__ import annotations

import hashlib
from functools import cache
from importlib import metadata
from pathlib import Path

__all__ = ["code_version", "source_version", "library_versions", "RESULT_PACKAGES"]

# every subpackage a stone's result depends on (searched recursively) and the libraries
# whose versions can change its round-off
RESULT_PACKAGES = ("fem", "mesh", "stone")
RESULT_LIBRARIES = ("numba", "numpy", "gmsh", "scikit-fem")


def library_versions() -> str:
    """``name=version;...`` of the numerical libraries whose versions can change round-off."""
    out = []
    for name in RESULT_LIBRARIES:
        try:
            out.append(f"{name}={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            out.append(f"{name}=?")
    return ";".join(out)


def _hash_sources(h) -> None:
    root = Path(__file__).resolve().parents[1]
    for pkg in RESULT_PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    for f in sorted((root / "data").glob("*_ice.json")):
        h.update(f.name.encode())
        h.update(f.read_bytes())


@cache
def source_version() -> str:
    """sha256 (first 16 hex) of the same sources as :func:`code_version`, without the
    library versions: equal on every machine that has the same files, so a validation
    result can say whether it ran on today's solver (:func:`hailfem.validation.provenance`)."""
    h = hashlib.sha256()
    _hash_sources(h)
    return h.hexdigest()[:16]


@cache
def code_version() -> str:
    """sha256 (first 16 hex) of every source file a stone result depends on.

    Every ``.py`` under ``hailfem/fem``, ``hailfem/mesh`` and ``hailfem/stone``, in any
    subfolder, plus the shipped material presets and the versions of the numerical
    libraries: any change to the mesher, solver or stone stage gives new keys, so no stale
    result is ever reused; changes elsewhere (CLI, statistics) keep the cache.
    """
    h = hashlib.sha256()
    _hash_sources(h)
    h.update(library_versions().encode())
    return h.hexdigest()[:16]
