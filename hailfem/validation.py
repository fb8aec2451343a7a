"""Helpers for the validation studies under ``validation/`` and ``hailfem validate``.

Each study is ``validation/NAME/run.py`` with ``main(argv) -> dict``; ``--quick`` runs a
reduced form that still asserts its physics (the test suite runs every study that way).
"""

from __future__ import annotations

import importlib.util
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hailfem.atomic import atomic_write_text
from hailfem.errors import UsageError

__all__ = [
    "ISSUE8_EROSION",
    "cpu_name",
    "validation_root",
    "study_names",
    "run_study",
    "richardson",
    "markdown_table",
    "write_results",
    "Check",
    "hertz_history",
]

# the failure treatment that was the default before issue 9 (erosion after tension persisting
# 3 us, the criterion on the nodal-averaged pressure, distortion erosion at 0.2 dt_ref): the
# studies that compare the crushed-ice default with it share this one definition
ISSUE8_EROSION = {
    "failure": "erode",
    "failure_delay": 3e-6,
    "tension_measure": "nodal",
    "distortion_erosion": 0.2,
}


def cpu_name() -> str:
    """The CPU's model name (timings are only comparable on one machine, so reports name it)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    import platform

    return platform.processor() or "unknown"


def validation_root() -> Path:
    """The repository's ``validation/`` folder."""
    return Path(__file__).resolve().parents[1] / "validation"


def study_names() -> list[str]:
    root = validation_root()
    return sorted(p.parent.name for p in root.glob("*/run.py"))


def run_study(name: str, argv: Sequence[str] = ()) -> dict:
    """Import ``validation/NAME/run.py`` and call its ``main(argv)``."""
    path = validation_root() / name / "run.py"
    if not path.exists():
        raise UsageError(f"no validation study {name!r}: known are {', '.join(study_names())}")
    spec = importlib.util.spec_from_file_location(f"hailfem_validation_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module.main(list(argv))


def richardson(h: Sequence[float], q: Sequence[float]) -> dict:
    """Richardson estimate from the three finest of a refinement sequence.

    ``h``: element sizes (any unit), ``q``: the quantity.  Returns the observed
    order p, the extrapolated value and whether the sequence allows it (monotone
    convergence: successive differences of one sign, shrinking).
    """
    h = np.asarray(h, dtype=float)
    q = np.asarray(q, dtype=float)
    if h.size < 3:
        return {
            "converges": False,
            "order": None,
            "extrapolated": None,
            "change_last_refinement": None,
            "note": "needs three meshes",
        }
    order = np.argsort(h)[:3]
    (h1, h2, h3), (q1, q2, q3) = h[order], q[order]  # h1 finest
    d21, d32 = q2 - q1, q3 - q2
    out = {
        "converges": False,
        "order": None,
        "extrapolated": None,
        "change_last_refinement": float(abs(d21) / max(abs(q1), 1e-300)),
    }
    if d21 == 0:
        out.update(converges=True, order=float("inf"), extrapolated=float(q1))
        return out
    if d21 * d32 <= 0 or abs(d21) >= abs(d32):
        return out
    r21, r32 = h2 / h1, h3 / h2
    p = np.log(abs(d32) / abs(d21)) / np.log(r21 if np.isclose(r21, r32) else np.sqrt(r21 * r32))
    out.update(converges=True, order=float(p), extrapolated=float(q1 - d21 / (r21**p - 1)))
    return out


def markdown_table(header: Sequence[str], rows: Sequence[Sequence]) -> str:
    def fmt(x):
        if isinstance(x, float):
            return f"{x:.4g}"
        return str(x)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(x) for x in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_results(folder: Path, results: dict, report: str | None = None) -> None:
    atomic_write_text(folder / "results.json", json.dumps(results, indent=1, default=float) + "\n")
    if report is not None:
        atomic_write_text(folder / "report.md", report)


class Check:
    """Collects pass/fail checks of a study; ``assert_all`` raises on any failure."""

    def __init__(self):
        self.items: list[dict] = []

    def __call__(self, name: str, ok: bool, value, tolerance: str) -> bool:
        self.items.append(
            {"check": name, "passed": bool(ok), "value": value, "tolerance": tolerance}
        )
        return bool(ok)

    def assert_all(self) -> None:
        bad = [c for c in self.items if not c["passed"]]
        if bad:
            raise AssertionError(
                "; ".join(f"{c['check']}: {c['value']} ({c['tolerance']})" for c in bad)
            )

    def table(self) -> str:
        return markdown_table(
            ["check", "value", "tolerance", "passed"],
            [
                [c["check"], c["value"], c["tolerance"], "yes" if c["passed"] else "NO"]
                for c in self.items
            ],
        )


def hertz_history(
    youngs_modulus: float, poisson_ratio: float, density: float, radius: float, speed: float
):
    """Hertz impact of an elastic sphere on a rigid plane: ``(force(t), contact_time)``.

    Integrates m d'' = -4/3 E* sqrt(R) d^(3/2), E* = E / (1 - nu^2), from d = 0 at ``speed``
    (quasi-static contact, valid while the contact time is long against the sphere's wave
    transit time); ``force`` maps times (s) to N, zero outside contact.
    """
    from scipy.integrate import solve_ivp

    e_star = youngs_modulus / (1 - poisson_ratio**2)
    mass = density * 4 / 3 * np.pi * radius**3
    k = 4 / 3 * e_star * np.sqrt(radius)

    def rhs(t, y):
        return [y[1], -k * max(y[0], 0.0) ** 1.5 / mass]

    def leaves(t, y):
        return y[0] if t > 0 else 1.0

    leaves.terminal = True
    sol = solve_ivp(
        rhs,
        [0, 1.0],
        [0.0, speed],
        events=leaves,
        dense_output=True,
        rtol=1e-10,
        atol=1e-15,
        max_step=1e-7,
    )
    tc = float(sol.t_events[0][0])

    def force(t):
        t = np.asarray(t, dtype=float)
        d = sol.sol(np.clip(t, 0, tc))[0]
        return np.where((t >= 0) & (t <= tc), k * np.maximum(d, 0) ** 1.5, 0.0)

    return force, tc
