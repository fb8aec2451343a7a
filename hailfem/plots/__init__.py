"""PNG plots; matplotlib is imported only when a plot is made (non-interactive Agg backend)."""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import Any

__all__ = ["new_figure", "save_figure", "warm_up", "warm_up_in_background"]


def warm_up() -> None:
    """Import matplotlib on the Agg backend now, so that the first plot does not wait for it."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot  # noqa: F401


def warm_up_in_background() -> threading.Thread:
    """:func:`warm_up` in a daemon thread (a process waiting for workers can spare it)."""
    thread = threading.Thread(target=warm_up, name="hailfem-plot-warm-up", daemon=True)
    thread.start()
    return thread


def new_figure(nrows: int = 1, ncols: int = 1, **kw: Any):
    """``(fig, axes)`` on the Agg backend, whatever the display."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    kw.setdefault("figsize", (6.4 * ncols, 4.4 * nrows))
    kw.setdefault("constrained_layout", True)
    return plt.subplots(nrows, ncols, **kw)


def save_figure(fig, path: str | os.PathLike) -> Path:
    """Save ``fig`` atomically as PNG and close it."""
    import matplotlib.pyplot as plt

    from hailfem.atomic import atomic_write

    path = Path(path)
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=130, format="png"))
    plt.close(fig)
    return path
