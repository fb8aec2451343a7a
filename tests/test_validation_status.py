"""What hailfem says about its own accuracy is generated from the validation results.

The packaged status must equal what ``validation/*/results.json`` say (both directions, no
skip); a changed result changes every summary and the design report; a run outside the
validated configuration says so; ``hailfem validate`` fails with one line per failing check.
"""

from __future__ import annotations

import html
import json
import shutil
from pathlib import Path

import pytest

from hailfem.cli import main
from hailfem.fem.settings import SolverSettings
from hailfem.report.design import validation_html
from hailfem.report.status import (
    RUN_SCOPES,
    SLOW_NORMAL_SPEED_M_S,
    build_status,
    missed_targets_line,
    speed_scopes,
    stone_uses,
    validation_status,
    validation_summary,
)
from hailfem.run.field_run import _validation
from hailfem.stone.spec import MeshOptions, StoneModel, stone_spec
from hailfem.validation import study_names

ROOT = Path(__file__).resolve().parents[1]
BALL_CHECK = "default converges, ball: peak_filtered_kN k 30 -> 40"


def test_packaged_status_is_the_one_the_results_generate():
    """Fails until `python -m hailfem.report.status --write` is run after a study changes."""
    assert (ROOT / "validation").is_dir()  # the results ship with the checkout: no skip
    assert build_status(ROOT / "validation") == validation_status()


def test_every_study_records_checks_with_reasons():
    status = validation_status()
    cases = {e["case"] for e in status["entries"]}
    assert cases == set(study_names())  # every study, speed studies included, records checks
    for e in status["entries"]:
        assert e["reason"].strip() and e["kind"] in ("target", "evidence", "conservation")


def _copy_with_flipped(tmp_path: Path, case: str, check: str) -> Path:
    root = tmp_path / "validation"
    for res in (ROOT / "validation").glob("*/results.json"):
        (root / res.parent.name).mkdir(parents=True)
        shutil.copy(res, root / res.parent.name / "results.json")
    path = root / case / "results.json"
    data = json.loads(path.read_text())
    (c,) = [c for c in data["checks"] if c["check"] == check]
    c["passed"] = not c["passed"]
    path.write_text(json.dumps(data))
    return root


def test_a_changed_result_changes_status_summary_and_report(tmp_path):
    root = _copy_with_flipped(tmp_path, "tippmann2013", BALL_CHECK)
    fresh = build_status(root)
    assert fresh != validation_status()  # the consistency test above would fail now
    default = StoneModel()
    before = validation_summary(default)
    after = validation_summary(default, status=fresh)
    flipped = [x for x in after["targets_not_met"] if BALL_CHECK in x]
    assert flipped and not [x for x in before["targets_not_met"] if BALL_CHECK in x]
    assert len(after["targets_not_met"]) == len(before["targets_not_met"]) + 1
    page_before = "".join(validation_html(default, RUN_SCOPES))
    page_after = "".join(validation_html(default, RUN_SCOPES, fresh))
    shown = html.escape(BALL_CHECK)
    assert shown not in page_before and shown in page_after


def test_the_default_lists_every_failing_check_that_concerns_it():
    status = validation_status()
    summary = validation_summary(StoneModel())
    expected = [
        e
        for e in status["entries"]
        if not e["passed"]
        and e["kind"] != "conservation"
        and e["scope"] in ("default", "solver", "speed")
    ]
    assert summary["is_validated"] and not summary["differs_from_validated"]
    assert len(summary["targets_not_met"]) == len(expected) > 0
    for e, line in zip(expected, summary["targets_not_met"], strict=True):
        assert e["check"] in line and str(e["value"]) in line and e["tolerance"] in line
    assert "misses" in missed_targets_line(summary)


@pytest.mark.parametrize(
    "model, differs",
    [
        (StoneModel(mesh=MeshOptions(size_factor=5)), "mesh size factor k = 5"),
        (StoneModel(settings=SolverSettings.of(volumetric="element")), "volumetric = 'element'"),
        (StoneModel(settings=SolverSettings.of(contact="penalty")), "contact = 'penalty'"),
        (StoneModel(settings=SolverSettings.of(safety_factor=1.2)), "safety_factor = 1.2"),
        (StoneModel(mesh=MeshOptions(symmetry="full")), "mesh symmetry = 'full'"),
    ],
)
def test_a_run_outside_the_validated_configuration_says_so(model, differs):
    summary = validation_summary(model)
    assert not summary["is_validated"]
    assert any(d.startswith(differs) for d in summary["differs_from_validated"])
    default_only = {e["check"] for e in validation_status()["entries"] if e["scope"] == "default"}
    assert not any(e in line for line in summary["targets_not_met"] for e in default_only)
    assert "outside the validated configuration" in missed_targets_line(summary)


def test_another_treatment_gets_the_checks_of_that_treatment():
    erode = validation_summary(SolverSettings.of(failure="erode", failure_delay=0.0))
    assert erode["treatment"] == {"failure": "erode", "failure_delay": 0.0}
    assert any("code to code, instantaneous erosion" in x for x in erode["targets_not_met"])
    assert not erode["is_validated"]


def _entry(check: str, scope, passed: bool = False, kind: str = "target") -> dict:
    return {
        "case": "real_storm_convergence",
        "check": check,
        "passed": passed,
        "value": "+50%",
        "tolerance": "within 5%",
        "reason": "a test",
        "kind": kind,
        "scope": scope,
    }


def test_a_slow_stone_gets_the_checks_of_slow_stones(monkeypatch):
    """A run with a stone slower than field_convergence's classes lists the failing checks of
    the ``slow`` scope (in the default configuration only), a run of fast stones does not."""
    import hailfem.report.status as status_module

    status = {"entries": [_entry("slow miss", "slow"), _entry("slow pass", "slow", True)]}
    status["entries"].append(_entry("solver miss", "solver"))
    monkeypatch.setattr(status_module, "validation_status", lambda: status)
    assert speed_scopes(SLOW_NORMAL_SPEED_M_S * 0.99) == ("slow",)
    assert speed_scopes(SLOW_NORMAL_SPEED_M_S) == () == speed_scopes(None)
    slow = stone_spec(0.0183, 0.0038, 0.69, 3.4, 19.3)
    fast = stone_spec(0.0183, 0.0038, 0.69, 100.0)
    eroding = stone_spec(
        0.0183, 0.0038, 0.69, 3.4, 19.3, settings=SolverSettings.of(failure="erode")
    )
    for summary, concerned in (
        (validation_summary(slow.model, stone_uses(slow)), True),
        (_validation([fast, slow]), True),
        (validation_summary(fast.model, stone_uses(fast)), False),
        (_validation([fast]), False),
        (validation_summary(eroding.model, stone_uses(eroding)), False),
    ):
        missed = summary["targets_not_met"]
        assert any("solver miss" in line for line in missed)
        assert any("slow miss" in line for line in missed) == concerned
        assert not any("slow pass" in line for line in missed)
        assert summary["slow_targets_not_met"] == int(concerned)
        line = missed_targets_line(summary) or ""
        assert ("validation/real_storm_convergence" in line) == concerned


@pytest.mark.parametrize("slowest, concerned", [(3.4, True), (100.0, False), (None, False)])
def test_a_study_concerns_the_slow_checks_by_its_slowest_stone(slowest, concerned):
    from types import SimpleNamespace

    from hailfem.jobs import StudyResult

    loads = {"normal_speed_m_per_s": {"min": slowest, "max": None, "mean": None}}
    study = StudyResult(
        seed=0, model=StoneModel(), runs=[], statistics=SimpleNamespace(loads=loads)
    )
    assert ("slow" in study.uses()) == concerned


FAILING_STUDY = """
from pathlib import Path
from hailfem.validation import Check, finish

def main(argv=None):
    check = Check("fake", scope="solver", reason="a test of the exit status")
    check("first", False, 1.5, "< 1")
    check("second", True, 0.5, "< 1")
    check("third", False, 7, "< 1")
    return finish(Path(__file__).parent, {}, None, check)
"""


def test_validate_fails_with_one_line_per_failing_check(tmp_path, monkeypatch, capsys):
    (tmp_path / "fake").mkdir()
    (tmp_path / "fake" / "run.py").write_text(FAILING_STUDY)
    monkeypatch.setenv("HAILFEM_VALIDATION_ROOT", str(tmp_path))
    assert main(["validate", "fake"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "first: 1.5 (< 1)" in err[0] and "third: 7 (< 1)" in err[1]
    assert "Traceback" not in "".join(err)
    written = json.loads((tmp_path / "fake" / "results.json").read_text())
    assert written["check_counts"]["target"] == {"passed": 1, "total": 3}


def test_the_validation_table_is_rendered_from_the_results():
    from hailfem.report.validation_table import render_validation_readme

    assert (ROOT / "validation" / "README.md").read_text() == render_validation_readme(
        ROOT / "validation"
    ), "run python -m hailfem.report.validation_table --write"


def test_the_readme_numbers_are_rendered_from_the_results():
    """The defaults table and the speed section of README.md are their own rendering."""
    from hailfem.report.readme import render_readme

    text = (ROOT / "README.md").read_text()
    assert "<!-- rendered: defaults -->" in text and "<!-- rendered: speed -->" in text
    assert render_readme(text) == text, "run python -m hailfem.report.readme --write"
