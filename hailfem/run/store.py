"""Finished stones on disk, content-addressed by stone key and code version.

One file per stone, written atomically as it finishes, so an interrupted field run
resumes from what is done and every study reuses every stone it shares with
another.  Default location ``$HAILFEM_CACHE/stones`` (``~/.cache/hailfem/stones``).
"""

from __future__ import annotations

import os
from pathlib import Path

from hailfem.atomic import atomic_write_bytes
from hailfem.mesh.cache import cache_dir
from hailfem.run.record import StoneRecord
from hailfem.run.version import code_version

__all__ = ["ResultStore"]


class ResultStore:
    """Get and put :class:`StoneRecord` objects by key."""

    def __init__(self, directory: str | os.PathLike | None = None):
        root = Path(directory) if directory else cache_dir() / "stones"
        self.directory = root / code_version()

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def has(self, key: str) -> bool:
        return self.path(key).exists()

    def get(self, key: str) -> StoneRecord:
        return StoneRecord.from_bytes(self.path(key).read_bytes())

    def put(self, record: StoneRecord) -> Path:
        return atomic_write_bytes(self.path(record.key), record.to_bytes())
