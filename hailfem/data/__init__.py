"""Data shipped with hailfem: presets and every number taken from a publication.

Each file records its source.  Code reads numbers from here and never inlines a
published value.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = ["data_path", "load_json"]


def data_path(name: str) -> Path:
    """Path of the shipped data file ``name`` (e.g. ``"liu2021_S0.csv"``)."""
    return Path(str(resources.files(__name__).joinpath(name)))


@cache
def _load(name: str) -> str:
    return data_path(name).read_text(encoding="utf-8")


def load_json(name: str) -> dict[str, Any]:
    """Parsed copy of the shipped JSON file ``name``."""
    return json.loads(_load(name))
