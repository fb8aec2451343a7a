"""``validation/README.md``, rendered from every case's ``results.json``.

The words (what a case compares with, what it measures) live in ``validation/cases.json``;
every number of the tolerance and result columns comes from the checks the case's last run
recorded.  ``hailfem validate regenerate`` renders the file;
``tests/test_validation_status.py`` fails when the committed file is not the rendering.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

__all__ = ["render_validation_readme", "write_or_check"]

HEAD = """# Validation and benchmarks

Each folder holds one case: `run.py` (run as `python validation/NAME/run.py` or `hailfem validate
NAME`; exit status 1 and one line per failing check when a check fails), its reference data with
provenance, its latest results (`results.json` with every check, its tolerance and the reason for
the tolerance; `report.md`; PNG). `--quick` runs the reduced form the test suite runs: a check there
that carries a full-run check's name measures the same metric on the same meshes, and a known miss
is an expected failure that turns CI red when it is fixed or when a new one appears.

Checks are of three kinds: **targets** (what the code is meant to meet), **evidence** (a trend or
band that a bounding model — the dust jet or the intact ball — fails on the same sweep, so that
passing it says something) and **conservation** (a law or band every model passes, counted apart).
This table is rendered from the results, and the status every summary and the design report carry
is generated from the same files: `hailfem validate regenerate` rewrites both.

| case | reference | metric | tolerance | latest result | wall time |
|---|---|---|---|---|---|
"""


def _cell(text: str) -> str:
    return str(text).replace("|", "/").replace("\n", " ")


def _value(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{...}"
    return str(v)


def _result_cell(checks: list[dict]) -> str:
    def count(kind: str) -> tuple[int, int]:
        mine = [c for c in checks if c["kind"] == kind]
        return sum(c["passed"] for c in mine), len(mine)

    tp, tt = count("target")
    ep, et = count("evidence")
    cp, ct = count("conservation")
    parts = []
    if tt or et:
        parts.append(f"{tp + ep} of {tt + et} targets and evidence checks pass")
        if et:
            parts[-1] += f" ({ep} of {et} evidence)"
    if ct:
        parts.append(f"{cp} of {ct} conservation checks pass")
    text = "; ".join(parts) + "."
    failing = [c for c in checks if not c["passed"]]
    if failing:
        text += " **Not met**: " + "; ".join(
            f"{c['check']}: {_value(c['value'])} ({c['tolerance']})" for c in failing
        )
        text += "."
    met = [c for c in checks if c["passed"] and c["kind"] != "conservation"][:6]
    if met:
        text += " Met, e.g.: " + "; ".join(f"{c['check']}: {_value(c['value'])}" for c in met)
        extra = sum(1 for c in checks if c["passed"] and c["kind"] != "conservation") - len(met)
        text += f" (and {extra} more)." if extra > 0 else "."
    return text


def _tolerances(checks: list[dict]) -> str:
    seen: list[str] = []
    for c in checks:
        if c["tolerance"] not in seen:
            seen.append(c["tolerance"])
    shown = seen[:6]
    return "; ".join(shown) + (f" (and {len(seen) - len(shown)} more)" if len(seen) > 6 else "")


def render_validation_readme(root: str | Path | None = None) -> str:
    """The table of every case under ``root`` (default: the repository's ``validation/``)."""
    from hailfem.validation import validation_root

    root = Path(root) if root is not None else validation_root()
    words = json.loads((root / "cases.json").read_text(encoding="utf-8"))["cases"]
    rows = []
    for res in sorted(root.glob("*/results.json")):
        name = res.parent.name
        data = json.loads(res.read_text(encoding="utf-8"))
        checks = data.get("checks") or []
        w = words.get(name, {"reference": "(not described in cases.json)", "metric": ""})
        wall = data.get("wall_time_s")
        report = (
            " ([report](" + name + "/report.md))" if (res.parent / "report.md").exists() else ""
        )
        rows.append(
            "| "
            + " | ".join(
                [
                    f"[{name}]({name}/)",
                    _cell(w["reference"]),
                    _cell(w["metric"]),
                    _cell(_tolerances(checks)),
                    _cell(_result_cell(checks)) + report,
                    f"{wall:.0f} s" if isinstance(wall, (int, float)) else "not recorded",
                ]
            )
            + " |"
        )
    return HEAD + "\n".join(rows) + "\n" + _provenance_section(root)


PROVENANCE_HEAD = """
## The code behind each result

Each full run records the code it measured, taken when it starts (`provenance` in its
`results.json`, `hailfem.validation.provenance`): the solver source, a hash of `hailfem/fem`,
`hailfem/mesh`, `hailfem/stone` and the ice presets (`hailfem.run.version.source_version`, the
same on every machine with the same files), and git's HEAD at the run (the results are usually
committed in the commit after it). Only the cases that simulate stones depend on the solver
source. A case that uses measurements of other runs (another study's results, steps read back)
names them; their code is theirs. A result that ran on another solver source may still be
today's to round-off (`code_equivalence` checks that for the default); this table says only
which code measured it.
"""


def _provenance_cell(data: dict, today: str) -> list[str]:
    p = data.get("provenance")
    p = p if isinstance(p, dict) else {}
    src = p.get("solver_source")
    parts = [str(x) for x in data.get("parts_from_other_runs") or []]
    later = [r for r in data.get("provenance_of_partial_reruns") or [] if isinstance(r, dict)]
    same = ("yes" if src == today else "no") if src else "unknown"
    if parts:
        same += f" (with measurements of other runs: {'; '.join(parts)})"
    if later:
        same += "; partly rerun on " + ", ".join(
            f"{r.get('solver_source')} ({str(r.get('started_utc', ''))[:10]})" for r in later
        )
    if not src:
        return ["not recorded", same, "", ""]
    head = str(p.get("git_head") or "no git checkout")
    if p.get("uncommitted_code_changes"):
        head += " + uncommitted changes"
    return [f"`{src}`", same, str(p.get("started_utc", ""))[:16].replace("T", " "), head]


def _provenance_section(root: Path) -> str:
    """Which code each case's results were measured on, against today's solver source."""
    from hailfem.run.version import source_version

    today = source_version()
    rows = []
    for res in sorted(root.glob("*/results.json")):
        data = json.loads(res.read_text(encoding="utf-8"))
        rows.append([f"[{res.parent.name}]({res.parent.name}/)", *_provenance_cell(data, today)])
    recorded = [r for r in rows if r[1] != "not recorded"]
    current = [r for r in recorded if r[2] == "yes"]
    summary = (
        f"Today's solver source: `{today}`. {len(recorded)} of {len(rows)} cases record the "
        f"code they ran on; {len(current)} of them ran on today's solver source alone (no "
        "measurement of another run in them).\n\n"
    )
    table = "\n".join(
        ["| case | solver source at the run | today's | started (UTC) | git HEAD at the run |"]
        + ["|---|---|---|---|---|"]
        + ["| " + " | ".join(_cell(x) for x in r) + " |" for r in rows]
    )
    return PROVENANCE_HEAD + "\n" + summary + table + "\n"


def write_or_check(path: Path, text: str, write: bool) -> int:
    """Write the generated ``text`` to ``path`` (``write``), or say whether it is up to date:
    0 when written or up to date, 1 when stale."""
    from hailfem.atomic import atomic_write_text

    if write:
        atomic_write_text(path, text)
        print(path)
        return 0
    same = path.read_text(encoding="utf-8") == text
    print(f"{path} is up to date" if same else f"{path} is stale: hailfem validate regenerate")
    return 0 if same else 1


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m hailfem.report.validation_table",
        description="Render validation/README.md from validation/*/results.json",
    )
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args(argv)
    from hailfem.validation import validation_root

    return write_or_check(validation_root() / "README.md", render_validation_readme(), a.write)


if __name__ == "__main__":
    raise SystemExit(main())
