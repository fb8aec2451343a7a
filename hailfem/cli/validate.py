"""``hailfem validate NAME``: run a validation study from ``validation/``."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def _validate(a: argparse.Namespace) -> int:
    from hailfem.validation import run_study, study_names

    if a.name == "list":
        print("\n".join(study_names()))
        return 0
    run_study(a.name, ["--quick"] if a.quick else [])
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="run a validation study (validation/NAME)",
        description="Run validation/NAME/run.py: its results, plots and report "
        "go to that folder ('list' lists the studies).",
    )
    p.add_argument("name", help="study name, or 'list'")
    p.add_argument(
        "--quick",
        action="store_true",
        help="the reduced form the test suite runs (asserts the physics, writes nothing)",
    )
    p.set_defaults(func=_validate)
