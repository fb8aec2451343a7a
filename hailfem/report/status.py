"""What the validation says about the model a run used, for every summary.

The entries live in ``hailfem/data/validation_status.json`` (each mirrors a row of
``validation/README.md`` and is checked against the case's ``results.json`` by the tests), so a
target the default misses is stated next to every number it produced, not only in the
validation folder.
"""

from __future__ import annotations

from hailfem.data import load_json
from hailfem.fem.settings import SolverSettings

__all__ = ["missed_targets_line", "validation_status", "validation_summary"]


def validation_status() -> dict:
    """The bundled status file: ``entries`` (case, what, metric, tolerance, latest, met,
    model, check, command) and ``known_limits``."""
    return load_json("validation_status.json")


def validation_summary(settings: SolverSettings) -> dict:
    """The validation targets that concern ``settings``' failure treatment.

    Returns ``{"failure_model", "is_validated_default", "targets_not_met", "targets_met",
    "see"}``; each target is a one-line ``"what: latest (tolerance)"``.
    """
    failure = settings.model_name("failure")
    default = SolverSettings().model_name("failure")
    mine = [e for e in validation_status()["entries"] if e["model"] in (failure, "any")]

    def line(e: dict) -> str:
        return f"{e['what']}: {e['latest']} (tolerance {e['tolerance']})"

    out = {
        "failure_model": failure,
        "is_validated_default": failure == default,
        "targets_not_met": [line(e) for e in mine if not e["met"]],
        "targets_met": [line(e) for e in mine if e["met"]],
        "see": "validation/README.md",
    }
    if failure != default:
        out["note"] = (
            f"the validation targets are set for the default failure treatment {default!r}; "
            f"{failure!r} is measured beside it as a comparison (validation/tippmann2013)"
        )
    return out


def missed_targets_line(summary: dict) -> str | None:
    """The one line a command prints when ``summary`` (from :func:`validation_summary`)
    lists missed targets, else ``None``."""
    missed = summary["targets_not_met"]
    if not missed:
        return None
    return (
        f"validation: failure model {summary['failure_model']!r} misses {len(missed)} of its "
        "targets (listed in summary.json, 'validation')"
    )
