"""The design report: a self-contained page with the study's own numbers."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from hailfem.cli import main
from hailfem.data import load_json

ROOT = Path(__file__).resolve().parents[1]


def test_design_report_of_an_oblique_study(tmp_path, monkeypatch):
    monkeypatch.setenv("HAILFEM_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "study"
    argv = [
        "study",
        "--fields",
        "2",
        "--seed",
        "1",
        "--length",
        "2",
        "--width",
        "2",
        "--height",
        "8",
        "--fall-speed",
        "heymsfield2020",
        "--wind",
        "10",
        "--panel-tilt",
        "30",
        "-k",
        "5",
        "--executor",
        "serial",
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    page = (out / "report.html").read_text()
    study = json.loads((out / "study.json").read_text())
    assert page.count("data:image/png;base64,") >= 6  # self-contained: every figure inline
    assert "src='http" not in page and 'src="http' not in page
    for heading in (
        "Storm",
        "Peak force per stone",
        "Exceedance",
        "Normal and tangential loads",
        "interference",
        "Model and its validation",
    ):
        assert heading in page
    assert "heymsfield2020" in page and "Corrigendum" in page
    median = study["lognormal_mle"]["median_kN"]
    assert f"{median:.4g}" in page
    ratio = study["loads"]["tangential_over_normal_impulse"]
    assert 0 < ratio <= 0.1 + 1e-9  # Coulomb: friction impulse <= mu x normal impulse
    assert f"{ratio:.4g}" in page
    missed = study["validation"]["targets_not_met"]
    assert missed and f"misses {len(missed)} of its" in page  # the misses, next to the numbers


def test_validation_status_matches_the_latest_results():
    """The report's and the summaries' validation lines quote validation/*/results.json, not
    memory: each entry naming a check has that check's value and pass/fail."""
    entries = [e for e in load_json("validation_status.json")["entries"] if "check" in e]
    assert any(not e["met"] for e in entries)  # the misses are stated, not only the passes
    for e in entries:
        res = ROOT / "validation" / e["case"] / "results.json"
        if not res.exists():
            pytest.skip("validation results not in this checkout")
        checks = {c["check"]: c for c in json.loads(res.read_text())["checks"]}
        c = checks[e["check"]]
        assert c["passed"] == e["met"], e["check"]
        if isinstance(c["value"], str):
            assert e["latest"] == c["value"], e["check"]
        else:
            quoted = float(re.sub("[^0-9.eE+-]", "", e["latest"]))
            assert quoted == pytest.approx(c["value"], abs=5e-4), e["check"]


def test_every_summary_states_what_its_model_misses():
    """A default run's summary lists the default's missed targets; another treatment says
    that the targets were set for the default."""
    from hailfem.fem.settings import SolverSettings
    from hailfem.report import validation_summary

    status = load_json("validation_status.json")["entries"]
    default = validation_summary(SolverSettings())
    missed = [e for e in status if not e["met"] and e["model"] in ("crush", "any")]
    assert len(default["targets_not_met"]) == len(missed) and default["is_validated_default"]
    other = validation_summary(SolverSettings.of(failure="none"))
    assert not other["is_validated_default"] and "'crush'" in other["note"]
