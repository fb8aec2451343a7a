"""Every validation study in its reduced form: it asserts its own physics (see each run.py)."""

import pytest

from hailfem.cli import main
from hailfem.report.status import validation_status
from hailfem.validation import ValidationFailed, run_study, study_names

PHYSICS = [
    "elastic_bar",
    "hertz",
    "taylor_bar",
    "tippmann2013",
    "stability",
    "seed_field_S0",
    "cost_accuracy",
    "plate_modes",
    "plate_navier",
    "plate_static",
    "plate_speed",
    "glass_strength",
    "fall_speed",
    "oblique_impacts",
    "surrogate_study",
    "end_of_load",
    "coupled_impact",
    "mesh_scatter",
]


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HAILFEM_CACHE", str(tmp_path / "cache"))


def test_every_study_has_a_folder_and_a_table_row():
    names = study_names()
    assert set(PHYSICS) <= set(names)
    from hailfem.validation import validation_root

    table = (validation_root() / "README.md").read_text()
    for name in names:
        assert f"[{name}]({name}/)" in table, f"validation/README.md has no row for {name}"


@pytest.mark.slow
@pytest.mark.parametrize("name", PHYSICS)
def test_study_quick(name):
    """The reduced form of every study.  A check that carries the name of a full-run check
    is that check's reduced counterpart (same metric, same meshes): it must agree with the
    full run's verdict in the packaged status.  A known miss is therefore an expected
    failure naming the full run's value, and strict: a fix (the counterpart passes) and a
    new miss both fail here until the full run and the status are redone."""
    try:
        checks = run_study(name, ["--quick"])["checks"]
    except ValidationFailed as e:
        checks = e.items
    assert checks
    full = {e["check"]: e for e in validation_status()["entries"] if e["case"] == name}
    new_misses = [
        c for c in checks if not c["passed"] and full.get(c["check"], {}).get("passed", True)
    ]
    fixed = [
        c for c in checks if c["passed"] and c["check"] in full and not full[c["check"]]["passed"]
    ]
    assert not new_misses, "; ".join(
        f"{c['check']}: {c['value']} ({c['tolerance']})" for c in new_misses
    )
    assert not fixed, (
        "known misses now pass; rerun the full study and regenerate the status: "
        + "; ".join(c["check"] for c in fixed)
    )
    known = [c for c in checks if not c["passed"]]
    if known:
        pytest.xfail(
            "known misses, failing here as in the full run: "
            + "; ".join(
                f"{c['check']}: {c['value']} (full run: {full[c['check']]['value']}; "
                f"{c['tolerance']})"
                for c in known
            )
        )


def test_validate_command_lists_and_refuses(capsys):
    assert main(["validate", "list"]) == 0
    assert "tippmann2013" in capsys.readouterr().out
    assert main(["validate", "no-such-study"]) == 2
