"""``hailfem field`` round trips and every bad-input case: exit 2, one line, no traceback."""

import json

import numpy as np
import pytest

from hailfem.cli import main
from hailfem.field import generate_field, load_field, paper_field_s0


def test_new_then_load_round_trip(tmp_path, capsys):
    out = tmp_path / "f.json"
    assert main(["field", "new", "--seed", "4", "--index", "2", "--out", str(out)]) == 0
    f = load_field(out)
    g = generate_field(seed=4, index=2)
    np.testing.assert_allclose(f.g1, g.g1, rtol=1e-14)
    np.testing.assert_allclose(f.centre, g.centre, rtol=1e-14)
    np.testing.assert_allclose(f.psi2, g.psi2, rtol=1e-14)
    csv = load_field(out.with_suffix(".csv"))
    np.testing.assert_allclose(csv.g2, g.g2, rtol=1e-8, atol=1e-12)
    assert "6 stones" in capsys.readouterr().out


def test_new_with_options(tmp_path):
    out = tmp_path / "p.json"
    args = [
        "field",
        "new",
        "--length",
        "3",
        "--width",
        "3",
        "--height",
        "30",
        "--count-law",
        "poisson",
        "--v0",
        "40",
        "--dmin",
        "8",
        "--seed",
        "1",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    d = json.loads(out.read_text())
    assert d["domain_m"] == {"length": 3.0, "width": 3.0, "height": 30.0}
    assert d["parameters"]["count_law"] == "poisson"
    assert all(s["g1_mm"] >= 8.0 for s in d["stones"])
    assert all(s["velocity_m_per_s"] == [0.0, 0.0, -40.0] for s in d["stones"])


def test_show_s0_prints_paper_intervals(capsys, paper):
    assert main(["field", "show"]) == 0
    out = capsys.readouterr().out
    assert (
        "centre X3/v0: " + ", ".join(f"{x:.2f}" for x in [29.0, 44.43, 47.71, 11.69, 33.05]) in out
    )
    assert f"mean {paper['S0_intervals_ms']['mean']:.2f} ms" in out


def test_show_csv_round_trip(tmp_path):
    p = tmp_path / "s0.csv"
    from hailfem.field import field_to_csv

    p.write_text(field_to_csv(paper_field_s0()))
    f = load_field(p)
    np.testing.assert_allclose(f.centre, paper_field_s0().centre, rtol=1e-12)


def test_stats_writes_json_and_plots(tmp_path):
    out = tmp_path / "st"
    assert main(["field", "stats", "--fields", "30", "--seed", "3", "--out", str(out)]) == 0
    d = json.loads((out / "field_stats.json").read_text())
    assert d["summary"]["n_fields"] == 30
    assert d["summary"]["n_stones_total"] == 180
    assert len(d["interference"]["monte_carlo"]) == 9
    for png in ("diameters.png", "convergence.png", "interference.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


BAD = [
    (["field", "new", "--v0", "0"], "--v0"),
    (["field", "new", "--v0", "-5"], "--v0"),
    (["field", "new", "--length", "-1"], "--length"),
    (["field", "new", "--height", "0"], "--height"),
    (["field", "new", "--dmin", "0"], "--dmin"),
    (["field", "new", "--dmin", "-3"], "--dmin"),
    (["field", "new", "--lam", "0"], "--lam"),
    (["field", "new", "--eta", "-2"], "--eta"),
    (["field", "new", "--count-law", "round"], "--count-law"),
    (["field", "new", "--velocity", "0", "0", "10"], "v_z"),
    (["field", "new", "--length", "0.01"], "enlarge the domain"),
    (["field", "stats", "--fields", "0"], "--fields"),
    (["field", "new", "--seed", "-1"], "--seed"),
]


def run_cli(argv):
    """Exit code of ``main(argv)``, whether it returns or argparse exits."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


@pytest.mark.parametrize("argv, word", BAD)
def test_bad_input_one_line_exit_2(argv, word, capsys, tmp_path):
    argv = argv + (["--out", str(tmp_path / "x.json")] if argv[1] == "new" else [])
    code = run_cli(argv)
    err = capsys.readouterr().err
    assert code == 2
    assert word in err
    assert len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "content, word",
    [
        (None, "cannot read"),
        ("{not json", "JSON error"),
        ('{"format": "other"}', "format"),
        ('{"format": "hailfem-field", "version": 1}', "domain_m"),
        ("g1_mm,bad\n1,2\n", "header"),
    ],
)
def test_bad_files(tmp_path, capsys, content, word):
    p = tmp_path / ("f.csv" if content and content.startswith("g1") else "f.json")
    if content is not None:
        p.write_text(content)
    assert main(["field", "show", str(p)]) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1


def _subcommands(parser, prefix=()):
    import argparse

    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield (*prefix, name)
                yield from _subcommands(sub, (*prefix, name))


def test_every_help_page_prints_with_units(capsys):
    from hailfem.cli import build_parser

    commands = list(_subcommands(build_parser()))
    assert ("stone", "run") in commands and ("field", "run") in commands
    for cmd in [(), *commands]:
        try:
            main([*cmd, "--help"])
        except SystemExit as e:
            assert e.code == 0
        out = capsys.readouterr().out
        assert "usage: hailfem" in out
    # the sub-commands with physical inputs say their units
    for cmd in (("field", "new"), ("stone", "run"), ("field", "run"), ("study",)):
        try:
            main([*cmd, "--help"])
        except SystemExit:
            pass
        out = capsys.readouterr().out
        assert "m/s" in out and ("mm" in out or " m " in out)
