"""Helpers for the validation studies under ``validation/`` and ``hailfem validate``.

Each study is ``validation/NAME/run.py`` with ``main(argv) -> dict``; ``--quick`` runs a
reduced form that still asserts its physics (the test suite runs every study that way).
"""

from __future__ import annotations

import importlib.util
import json
import sys
from collections.abc import Callable, Sequence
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
    "study_module",
    "richardson",
    "markdown_table",
    "write_results",
    "Check",
    "KINDS",
    "SCOPES",
    "ValidationFailed",
    "finish",
    "provenance",
    "PROVENANCE_NOT_RECORDED",
    "recheck",
    "restamp",
    "script_main",
    "hertz_history",
    "copy_code",
    "version_in",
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


def copy_code(src: Path, dst: Path) -> Path:
    """A copy of the checkout ``src``'s ``hailfem`` in ``dst`` without its ``__pycache__``
    (so without numba's compiled kernels), ``meshes/`` linked; returns ``dst``.  Run it with
    ``PYTHONPATH=dst`` and the working directory inside ``dst``: ``python -m`` and ``-c`` put
    the working directory first on the path."""
    import shutil

    shutil.copytree(src / "hailfem", dst / "hailfem", ignore=shutil.ignore_patterns("__pycache__"))
    (dst / "meshes").symlink_to(src / "meshes")
    return dst


def version_in(checkout: Path, name: str = "source_version", patch: str = "") -> str:
    """``hailfem.run.version.<name>()`` of another checkout (a copy or a worktree), in a fresh
    interpreter; ``patch`` is Python run first with the module as ``v`` (tests)."""
    import os
    import subprocess

    code = f"import hailfem.run.version as v; {patch}print(v.{name}())"
    return subprocess.run(
        [sys.executable, "-c", code],
        cwd=checkout,
        env={**os.environ, "PYTHONPATH": str(checkout)},
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()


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
    """The repository's ``validation/`` folder (``$HAILFEM_VALIDATION_ROOT`` overrides it)."""
    import os

    given = os.environ.get("HAILFEM_VALIDATION_ROOT")
    return Path(given) if given else Path(__file__).resolve().parents[1] / "validation"


def study_names() -> list[str]:
    root = validation_root()
    return sorted(p.parent.name for p in root.glob("*/run.py"))


def study_module(name: str):
    """The module ``validation/NAME/run.py`` (tests reuse a study's own procedures)."""
    path = validation_root() / name / "run.py"
    if not path.exists():
        raise UsageError(f"no validation study {name!r}: known are {', '.join(study_names())}")
    spec = importlib.util.spec_from_file_location(f"hailfem_validation_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def run_study(name: str, argv: Sequence[str] = ()) -> dict:
    """Import ``validation/NAME/run.py`` and call its ``main(argv)``."""
    return study_module(name).main(list(argv))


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


def write_results(
    folder: Path, results: dict, report: str | None = None, stem: str | None = None
) -> None:
    """Write ``results.json`` and ``report.md`` (atomically) into ``folder``; a side study of
    the case names its own pair, ``stem.json`` and ``stem.md``."""
    data, text = (f"{stem}.json", f"{stem}.md") if stem else ("results.json", "report.md")
    atomic_write_text(folder / data, json.dumps(results, indent=1, default=float) + "\n")
    if report is not None:
        atomic_write_text(folder / text, report)


KINDS = ("target", "evidence", "conservation")
SCOPES = ("default", "solver", "field", "plate", "surrogate", "speed", "slow")


class ValidationFailed(AssertionError):
    """Checks of a validation study failed; ``lines`` holds one line per failing check."""

    def __init__(self, study: str, lines: list[str], items: list[dict] | None = None):
        self.study = study
        self.lines = lines
        self.items = items or []
        super().__init__(f"{study}: {len(lines)} check(s) failed: " + "; ".join(lines))


class Check:
    """Collects the pass/fail checks of a study; ``assert_all`` raises on any failure.

    Every check records, beside its value and tolerance, ``reason`` (why that tolerance: what
    the physics or the measurement allows), ``kind`` (``target``: a stated target of the
    code; ``evidence``: a trend or band that at least one of the bounding models fails on the
    same sweep, so passing it says something about the model; ``conservation``: a law or band
    every model passes, reported apart from the headline count) and ``scope`` (what it
    concerns: ``default`` the default configuration, ``solver`` every stone run, ``field``,
    ``plate``, ``surrogate``, ``speed``, ``slow`` the default configuration where a run has
    a stone slower than :data:`hailfem.report.status.SLOW_NORMAL_SPEED_M_S` normal to the
    target, or a dict of solver options, the keyword names of
    ``SolverSettings.of``, naming another treatment, e.g. ``{"failure": "erode",
    "failure_delay": 0.0}``).  ``scope``, ``kind`` and ``reason`` given to the constructor are
    the study's defaults.
    """

    def __init__(
        self,
        study: str = "study",
        *,
        scope: str | dict = "solver",
        kind: str = "target",
        reason: str | None = None,
        rules: Sequence[tuple[str, dict]] = (),
    ):
        import time

        self.study = study
        self.defaults = {"scope": scope, "kind": kind, "reason": reason}
        self.rules = tuple(rules)
        self.items: list[dict] = []
        self.started = time.perf_counter()
        # the code this process runs is the code imported now, not the code on disk when the
        # study finishes (an edit or commit during a long run must not be recorded as it)
        self.provenance = provenance()

    def meta(self, name: str, **given) -> dict:
        """``scope``, ``kind`` and ``reason`` of the check ``name``: the study's defaults,
        then the first rule whose text occurs in ``name``, then what the call gave."""
        out = dict(self.defaults)
        for text, values in self.rules:
            if text in name:
                out.update(values)
                break
        out.update({k: v for k, v in given.items() if v is not None})
        return out

    def __call__(
        self,
        name: str,
        ok: bool,
        value,
        tolerance: str,
        *,
        reason: str | None = None,
        scope: str | dict | None = None,
        kind: str | None = None,
    ) -> bool:
        m = self.meta(name, scope=scope, kind=kind, reason=reason)
        scope, kind, reason = m["scope"], m["kind"], m["reason"]
        if kind not in KINDS:
            raise ValueError(f"check kind {kind!r}: use one of {KINDS}")
        if not isinstance(scope, dict) and scope not in SCOPES:
            raise ValueError(f"check scope {scope!r}: use one of {SCOPES} or a dict of options")
        if not reason:
            raise ValueError(f"check {name!r} has no reason for its tolerance")
        self.items.append(
            {
                "check": name,
                "passed": bool(ok),
                "value": value,
                "tolerance": tolerance,
                "reason": reason,
                "kind": kind,
                "scope": scope,
            }
        )
        return bool(ok)

    def failures(self) -> list[dict]:
        return [c for c in self.items if not c["passed"]]

    def failure_lines(self) -> list[str]:
        """One line per failing check: name, value and tolerance."""
        return [f"{c['check']}: {c['value']} ({c['tolerance']})" for c in self.failures()]

    def assert_all(self) -> None:
        """Raise :class:`ValidationFailed` (an ``AssertionError``) if any check failed."""
        if self.failures():
            raise ValidationFailed(self.study, self.failure_lines(), self.items)

    def counts(self) -> dict:
        """Passed and total per kind (the headline counts targets and evidence only)."""
        out = {}
        for kind in KINDS:
            mine = [c for c in self.items if c["kind"] == kind]
            out[kind] = {"passed": sum(c["passed"] for c in mine), "total": len(mine)}
        return out

    def table(self) -> str:
        return markdown_table(
            ["check", "kind", "value", "tolerance", "passed", "why this tolerance"],
            [
                [
                    c["check"],
                    c["kind"],
                    c["value"],
                    c["tolerance"],
                    "yes" if c["passed"] else "NO",
                    c["reason"],
                ]
                for c in self.items
            ],
        )


# what a study that carries over measurements of a run that recorded no provenance passes on
PROVENANCE_NOT_RECORDED = {
    "solver_source": None,
    "why": "measurements carried over from a run before results recorded their code",
}


# the code a study runs: the package's sources and ice presets and the studies' own scripts
# (not the data files a regenerate rewrites, such as hailfem/data/validation_status.json)
RUN_CODE = (
    ":(glob)hailfem/**/*.py",
    ":(glob)hailfem/data/*_ice.json",
    ":(glob)validation/**/*.py",
)


def provenance() -> dict:
    """The code a study's measurements come from, recorded in its ``results.json``:
    ``solver_source`` (:func:`hailfem.run.version.source_version`, the hash of the mesher,
    solver and stone stage and the ice presets: equal on every machine with the same files),
    ``libraries`` (their versions), ``git_head``, whether the code it runs (:data:`RUN_CODE`)
    had uncommitted changes (None outside a git checkout; a run usually precedes the commit that
    stores its results, so HEAD is the commit those changes were made on), and the time (UTC).
    :class:`Check` takes it when a study starts."""
    import datetime
    import subprocess

    from hailfem.run.version import library_versions, source_version

    root = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(
                ["git", *args], cwd=root, capture_output=True, text=True, timeout=10
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip() if out.returncode == 0 else None

    head = git("rev-parse", "--short=12", "HEAD") if (root / ".git").exists() else None
    status = git("--no-optional-locks", "status", "--porcelain", "--", *RUN_CODE) if head else None
    return {
        "solver_source": source_version(),
        "libraries": library_versions(),
        "git_head": head,
        "uncommitted_code_changes": None if status is None else bool(status),
        "started_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def finish(
    folder: Path, results: dict, report: str | None, check: Check, timed: bool = True
) -> dict:
    """Write a full study's ``results.json`` (with its checks and their counts) and report,
    then raise :class:`ValidationFailed` if any check failed: every full study asserts its
    targets, and a study with a failing check exits non-zero.

    A run that measured (``timed``) records its provenance (``check.provenance``, taken when
    the study started; a study that measures other code sets it).  Results carried over from
    an earlier run keep that run's provenance (a study that reruns part of its measurements
    passes the stored ``provenance`` on); this run is then listed under
    ``provenance_of_partial_reruns``.  A study that uses measurements of other runs lists them
    in ``parts_from_other_runs``.  A recheck measures nothing and records nothing."""
    import time

    results = {**results, "checks": check.items, "check_counts": check.counts()}
    if timed:  # a recheck measures nothing: it keeps the stored wall time, if any
        results.setdefault("wall_time_s", time.perf_counter() - check.started)
        now = check.provenance
        if results.get("provenance"):
            results["provenance_of_partial_reruns"] = [
                *results.get("provenance_of_partial_reruns", []),
                now,
            ]
        else:
            results["provenance"] = now
    write_results(folder, results, report)
    check.assert_all()
    return results


def recheck(
    folder: Path,
    check: Check,
    evaluate: Callable[[dict, Check], dict | None],
    report: Callable[[dict, Check], str] | None = None,
) -> dict:
    """``--recheck`` of a study: ``evaluate(results, check)`` on the measurements stored in
    ``folder/results.json`` (no simulation), then :func:`finish` (``evaluate`` may return the
    results it changed); ``report(results, check)``, if given, writes the report again."""
    res = json.loads((Path(folder) / "results.json").read_text(encoding="utf-8"))
    res["checks_reevaluated"] = "checks evaluated from the stored measurements by --recheck"
    res = evaluate(res, check) or res
    text = report(res, check) if report is not None else None
    return finish(Path(folder), res, text, check, timed=False)


def restamp(folder: Path, check: Check, why: str) -> dict:
    """Give the stored checks of ``folder/results.json`` the scope, kind and reason that
    ``check`` (the study's configured :class:`Check`) declares, without rerunning the study:
    values and verdicts stay as measured; ``why`` is recorded in the results."""
    path = Path(folder) / "results.json"
    results = json.loads(path.read_text(encoding="utf-8"))
    for c in results["checks"]:
        c.update(check.meta(c["check"]))
        check.items.append(c)
    results["check_counts"] = check.counts()
    results["checks_restamped"] = why
    write_results(Path(folder), results)
    return results


def script_main(main: Callable[[list[str] | None], dict]) -> None:
    """``if __name__ == "__main__"`` of a study: exit 1 with one line per failing check, no
    traceback."""
    try:
        main(sys.argv[1:])
    except ValidationFailed as e:
        for line in e.lines:
            print(f"{e.study}: FAILED: {line}", file=sys.stderr)
        raise SystemExit(1) from None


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
