"""Every validation result says which code measured it, and the table says whether that is
today's solver.

A full run records its provenance; a recheck (nothing measured) keeps the stored one; a study
that reruns part of its measurements keeps the stored provenance and lists the rerun beside
it; ``validation/README.md`` renders, per case, whether the solver source it ran on is
today's.  The solver source's hash depends on the files alone (not where they are), and
changes when a solver file does.
"""

from __future__ import annotations

import json
from pathlib import Path

from hailfem.report.validation_table import render_validation_readme
from hailfem.run.version import source_version
from hailfem.validation import (
    PROVENANCE_NOT_RECORDED,
    Check,
    copy_code,
    finish,
    recheck,
    version_in,
)

ROOT = Path(__file__).resolve().parents[1]


def _one_check(name: str = "one") -> Check:
    check = Check(name, scope="solver", reason="a test of the provenance")
    check("value below one", True, 0.5, "< 1")
    return check


def _stored(folder: Path) -> dict:
    return json.loads((folder / "results.json").read_text())


def test_a_full_run_records_its_code_and_a_recheck_keeps_it(tmp_path):
    finish(tmp_path, {"measured": 1.0}, None, _one_check())
    first = _stored(tmp_path)["provenance"]
    assert first["solver_source"] == source_version()
    assert first["started_utc"].endswith("+00:00")
    assert "numba=" in first["libraries"]
    # a stored provenance from another solver: a recheck measures nothing and must keep it
    data = _stored(tmp_path)
    data["provenance"] = {**first, "solver_source": "0123456789abcdef"}
    (tmp_path / "results.json").write_text(json.dumps(data))
    recheck(tmp_path, _one_check(), lambda res, check: None)
    assert _stored(tmp_path)["provenance"]["solver_source"] == "0123456789abcdef"
    assert "provenance_of_partial_reruns" not in _stored(tmp_path)


def test_a_partial_rerun_keeps_the_stored_provenance_and_lists_itself(tmp_path):
    older = {"solver_source": "0123456789abcdef", "started_utc": "2026-01-01T00:00:00+00:00"}
    finish(tmp_path, {"provenance": older}, None, _one_check())
    data = _stored(tmp_path)
    assert data["provenance"] == older
    assert [r["solver_source"] for r in data["provenance_of_partial_reruns"]] == [source_version()]
    # carried over from a run that recorded nothing: still not today's
    finish(tmp_path, {"provenance": dict(PROVENANCE_NOT_RECORDED)}, None, _one_check())
    assert _stored(tmp_path)["provenance"]["solver_source"] is None


def _case(root: Path, name: str, **results) -> None:
    (root / name).mkdir()
    (root / name / "results.json").write_text(json.dumps({"checks": [], **results}))


def test_the_table_says_which_results_ran_on_today_s_solver(tmp_path):
    (tmp_path / "cases.json").write_text(json.dumps({"cases": {}}))
    today = {"solver_source": source_version(), "started_utc": "2026-12-18T15:00:00+00:00"}
    _case(tmp_path, "a_today", provenance={**today, "git_head": "abc", "libraries": ""})
    _case(tmp_path, "b_older", provenance={**today, "solver_source": "0123456789abcdef"})
    _case(tmp_path, "c_unknown")
    _case(
        tmp_path,
        "d_partly",
        provenance={**today, "uncommitted_code_changes": True},
        parts_from_other_runs=["step A read back"],
        provenance_of_partial_reruns=[{"solver_source": "fedcba9876543210"}],
    )
    _case(tmp_path, "e_odd", provenance="not a dict", provenance_of_partial_reruns=[3])
    text = render_validation_readme(tmp_path)
    rows = {
        line.split("]")[0].strip("| ["): line.split(" | ")
        for line in text[text.index("## The code behind") :].splitlines()
        if line.startswith("| [")
    }
    assert rows["a_today"][2] == "yes" and rows["a_today"][4].startswith("abc")
    assert rows["b_older"][2] == "no"
    assert rows["c_unknown"][1:3] == ["not recorded", "unknown"]
    assert rows["d_partly"][2].startswith("yes (with measurements of other runs: step A read")
    assert "partly rerun on fedcba9876543210" in rows["d_partly"][2]
    assert rows["d_partly"][4] == "no git checkout + uncommitted changes |"
    assert rows["e_odd"][1:3] == ["not recorded", "unknown"]
    # a case with measurements of other runs is not counted as today's alone
    assert "3 of 5 cases record the code they ran on; 1 of them ran on today's" in text


def test_a_study_that_measures_other_code_records_that_code(tmp_path):
    check = _one_check()
    check.provenance = {**check.provenance, "solver_source": "0123456789abcdef"}
    finish(tmp_path, {}, None, check)
    assert _stored(tmp_path)["provenance"]["solver_source"] == "0123456789abcdef"


def test_the_solver_source_is_the_files_not_their_place(tmp_path):
    same = copy_code(ROOT, tmp_path / "same")
    assert version_in(same) == source_version()
    edited = copy_code(ROOT, tmp_path / "edited")
    forces = edited / "hailfem" / "fem" / "forces.py"
    forces.write_text(forces.read_text() + "\n# an edit\n")
    assert version_in(edited) != source_version()
    # outside the solver's packages: the same solver
    cli = edited / "hailfem" / "cli" / "main.py"
    forces.write_text(forces.read_text().removesuffix("\n# an edit\n"))
    cli.write_text(cli.read_text() + "\n# an edit\n")
    assert version_in(edited) == source_version()


def test_the_solver_source_leaves_the_library_versions_out(tmp_path):
    """Other library versions give another cache key (round-off may differ) but the same
    solver source (the validation table's question is which code measured a result)."""
    copy = copy_code(ROOT, tmp_path / "copy")
    other = "v.library_versions = lambda: 'numba=0.0'; "
    assert version_in(copy, patch=other) == source_version()
    keys = [version_in(copy, "code_version", patch) for patch in ("", other)]
    assert keys[0] != keys[1]
