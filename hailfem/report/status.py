"""What the validation says about the configuration a run used, for every summary.

The packaged ``hailfem/data/validation_status.json`` is *generated* from every study's
``validation/NAME/results.json`` by ``hailfem validate regenerate`` (never edited by
hand; ``tests/test_validation_status.py`` fails when the two disagree in either direction).
Each entry is one check of one study with its value, tolerance, the reason for the tolerance,
its kind (target, evidence, conservation) and its scope (what configuration it concerns).

A run is *validated* only where its configuration is the validated one: the default material,
mesh options and solver settings (:class:`hailfem.stone.StoneModel` with no argument).  Every
summary says which of its settings differ from that configuration, and lists the failing checks
that concern it, with value and tolerance.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from hailfem.data import data_path, load_json
from hailfem.fem.settings import MODEL_SLOTS, SolverSettings

__all__ = [
    "build_status",
    "configuration_differences",
    "missed_targets_line",
    "speed_scopes",
    "stone_uses",
    "treatment_of",
    "validation_status",
    "validation_summary",
]

STATUS_FILE = "validation_status.json"
# the fields of a check that the status carries
_FIELDS = ("check", "passed", "value", "tolerance", "reason", "kind", "scope")
# every stone run concerns these scopes; field runs add "field", studies what they use
RUN_SCOPES = ("solver", "speed")
# The slowest normal impact of validation/field_convergence's classes (m/s): where its
# convergence evidence ends.  A run with a stone slower than this also concerns the "slow"
# checks, validation/real_storm_convergence's: the only stones measured below it are the real
# storm's (1.3-5.5 m/s normal, sliding at 18-20 m/s), so a stone at 6-20 m/s, sliding or not,
# gets their verdicts as the nearest evidence there is, not as a measurement of its own.
SLOW_NORMAL_SPEED_M_S = 20.0


def speed_scopes(slowest_normal_speed: float | None) -> tuple[str, ...]:
    """``("slow",)`` for a run whose slowest stone reaches the target slower than
    :data:`SLOW_NORMAL_SPEED_M_S` (m/s) along its normal, else ``()`` (also for None)."""
    if slowest_normal_speed is not None and slowest_normal_speed < SLOW_NORMAL_SPEED_M_S:
        return ("slow",)
    return ()


def stone_uses(spec) -> tuple[str, ...]:
    """The scopes one stone's run (a :class:`~hailfem.stone.StoneSpec`) concerns."""
    return (*RUN_SCOPES, *speed_scopes(spec.speed))


def build_status(root: str | Path | None = None) -> dict:
    """The status generated from ``root/*/results.json`` (default: the repository's
    ``validation/``): one entry per check, in case order.  Raises ``ValueError`` naming a
    study whose results record no checks or a check without reason, kind or scope."""
    from hailfem.validation import validation_root

    root = Path(root) if root is not None else validation_root()
    entries = []
    for res in sorted(root.glob("*/results.json")):
        case = res.parent.name
        checks = json.loads(res.read_text(encoding="utf-8")).get("checks")
        if not checks:
            raise ValueError(f"{res}: records no checks")
        for c in checks:
            missing = [k for k in _FIELDS if k not in c]
            if missing:
                raise ValueError(f"{res}: check {c.get('check')!r} lacks {missing}")
            entries.append(
                {"case": case, **{k: c[k] for k in _FIELDS}, "command": f"hailfem validate {case}"}
            )
    if not entries:
        raise ValueError(f"{root}: no validation results found")
    return {
        "note": "Generated from validation/*/results.json by `hailfem validate regenerate`; do "
        "not edit. One entry per check: kind 'target' (a stated target), "
        "'evidence' (a trend or band a bounding model fails on the same sweep), "
        "'conservation' (a law every model passes); scope: what configuration it concerns.",
        "entries": entries,
        "known_limits": load_json("known_limits.json")["limits"],
    }


def validation_status() -> dict:
    """The packaged status: ``entries`` (case, check, passed, value, tolerance, reason,
    kind, scope, command) and ``known_limits``."""
    return load_json(STATUS_FILE)


def _flat_defaults(settings: SolverSettings) -> dict[str, Any]:
    """The defaults of the models ``settings`` chose, in keyword form."""
    return SolverSettings.of(**{name: settings.model_name(name) for name in MODEL_SLOTS}).flat()


def treatment_of(settings: SolverSettings) -> dict[str, Any]:
    """How ``settings`` differ from the default, as ``SolverSettings.of`` keywords: the model
    names that differ, and every option that differs from its model's default.  The output
    options that do not change the physics are left out."""
    base_models = SolverSettings()
    same_models = _flat_defaults(settings)
    out: dict[str, Any] = {}
    for key, value in settings.flat().items():
        if key in MODEL_SLOTS:
            if value != base_models.model_name(key):
                out[key] = value
        elif key != "frame_interval" and same_models.get(key) != value:
            out[key] = value
    return out


def configuration_differences(model) -> list[str]:
    """Each setting of ``model`` (a :class:`~hailfem.stone.StoneModel`, or bare
    :class:`SolverSettings`, meshed by default) that differs from the validated configuration,
    as ``"name = value (validated: value)"``."""
    from hailfem.stone.spec import StoneModel

    if isinstance(model, SolverSettings):
        model = StoneModel(settings=model)
    base = StoneModel()
    out = []
    mine, theirs = asdict(model.material), asdict(base.material)
    for key in mine:
        if key != "source" and mine[key] != theirs[key]:
            out.append(f"material {key} = {mine[key]!r} (validated: {theirs[key]!r})")
    mine, theirs = asdict(model.mesh), asdict(base.mesh)
    for key in mine:
        if mine[key] != theirs[key]:
            label = "mesh size factor k" if key == "size_factor" else f"mesh {key}"
            out.append(f"{label} = {mine[key]!r} (validated: {theirs[key]!r})")
    default_flat = base.settings.flat()
    for key, value in treatment_of(model.settings).items():
        out.append(f"{key} = {value!r} (validated: {default_flat.get(key, '-')!r})")
    return out


def _concerns(scope, is_default: bool, treatment: dict, uses: Iterable[str]) -> bool:
    if isinstance(scope, dict):
        return scope == treatment
    if scope == "default":
        return is_default
    if scope == "slow":  # the default configuration's checks on slow stones
        return is_default and "slow" in uses
    return scope in uses


def _line(e: dict) -> str:
    return f"{e['case']}: {e['check']}: {e['value']} (tolerance {e['tolerance']})"


def validation_summary(model, uses: Sequence[str] = RUN_SCOPES, status: dict | None = None) -> dict:
    """What the validation says about a run of ``model`` (a ``StoneModel`` or bare
    ``SolverSettings``) that uses the parts ``uses`` (scopes beyond the configuration's own:
    ``solver``, ``speed``, ``field``, ``plate``, ``surrogate``).

    Returns ``is_validated`` (the run's configuration is the validated one),
    ``differs_from_validated`` (one line per differing setting), ``failure_model``,
    ``targets_not_met`` (every failing target or evidence check that concerns the run:
    ``"case: check: value (tolerance ...)"``), ``conservation_not_met`` (failing
    conservation checks), ``counts`` (passed / total per kind of the checks that concern the
    run), ``slow_targets_not_met`` (how many of the failing ones are of the ``slow`` scope:
    stones slower than :data:`SLOW_NORMAL_SPEED_M_S` normal to the target) and ``see``.
    ``status`` defaults to the packaged one.
    """
    from hailfem.stone.spec import StoneModel

    if isinstance(model, SolverSettings):
        model = StoneModel(settings=model)
    status = validation_status() if status is None else status
    differs = configuration_differences(model)
    treatment = treatment_of(model.settings)
    mine = [e for e in status["entries"] if _concerns(e["scope"], not differs, treatment, uses)]
    counts = {}
    for kind in ("target", "evidence", "conservation"):
        of_kind = [e for e in mine if e["kind"] == kind]
        counts[kind] = {"passed": sum(e["passed"] for e in of_kind), "total": len(of_kind)}
    out = {
        "is_validated": not differs,
        "differs_from_validated": differs,
        "failure_model": model.settings.model_name("failure"),
        "treatment": treatment,
        "targets_not_met": [
            _line(e) for e in mine if not e["passed"] and e["kind"] != "conservation"
        ],
        "conservation_not_met": [
            _line(e) for e in mine if not e["passed"] and e["kind"] == "conservation"
        ],
        "counts": counts,
        "slow_targets_not_met": sum(
            e["scope"] == "slow" and not e["passed"] and e["kind"] != "conservation" for e in mine
        ),
        "see": "validation/README.md",
    }
    if differs:
        out["note"] = (
            "outside the validated configuration ("
            + "; ".join(differs)
            + "): the default's targets do not apply; listed are the checks of this "
            "treatment and of the parts every run shares"
        )
    return out


def missed_targets_line(summary: dict) -> str | None:
    """The one line a command prints about its validation (from :func:`validation_summary`):
    the missed targets, and whether the configuration is the validated one."""
    missed = summary["targets_not_met"]
    c = summary["counts"]
    total = c["target"]["total"] + c["evidence"]["total"]
    parts = []
    if not summary["is_validated"]:
        parts.append(
            "outside the validated configuration ("
            + "; ".join(summary["differs_from_validated"])
            + ")"
        )
    if missed:
        slow = summary.get("slow_targets_not_met", 0)
        parts.append(
            f"misses {len(missed)} of the {total} validation targets that concern it"
            + (
                f" ({slow} of them for stones slower than {SLOW_NORMAL_SPEED_M_S:g} m/s "
                "normal to the target: validation/real_storm_convergence)"
                if slow
                else ""
            )
        )
    if not parts:
        return None
    return "validation: this run " + " and ".join(parts) + " (listed in summary.json, 'validation')"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m hailfem.report.status",
        description="Generate hailfem/data/validation_status.json from validation/*/results.json",
    )
    ap.add_argument("--write", action="store_true", help="write the packaged file")
    ap.add_argument("--root", help="the validation folder (default: the repository's)")
    a = ap.parse_args(argv)
    from hailfem.report.validation_table import write_or_check

    text = json.dumps(build_status(a.root), indent=1, default=float) + "\n"
    return write_or_check(data_path(STATUS_FILE), text, a.write)


if __name__ == "__main__":
    raise SystemExit(main())
