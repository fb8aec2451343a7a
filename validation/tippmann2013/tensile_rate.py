"""Would a rate-dependent tensile strength give the measured T_p trend?  A diagnosis for
issue 17 item 7, not a check.

The default's time of the peak falls from 0.0695 ms at 13 m/s to 0.0325 ms at 30 m/s
(``run.py``'s speed sweep, 50.8 mm); the 149 tests say T_p rises only slightly with v.  The
study's sensitivity table points at the tensile strength (a weaker ice peaks sooner at
60.6 m/s), and the default's does not depend on the rate.  Whether one that did could give
the trend is tested here: the ball's speed sweep is run again with a tensile strength that
rises as a power of the ball's nominal strain rate v / D (a hypothesis, not a sourced law):

    sigma_t(v) = sigma_0 (v / 60.6 m/s)^m,   sigma_0 the default's (hailfem/data/ice_fracture.json)

so the Tippmann case itself (60.6 m/s) is the default's, for m in ``EXPONENTS``.  For each
m: T_p at every speed and its steepest fall (the trend allows 0.8), the smallest crest band
within which a consistent choice exists (``run.smallest_consistent_band``), the peak
force's exponent in v and I/mv.  Same meshes (k = 20, run.py's half model), same result store as
``run.py``: the m = 0 runs are the default's.

    python validation/tippmann2013/tensile_rate.py [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from hailfem.data import load_json
from hailfem.validation import markdown_table, study_module

HERE = Path(__file__).resolve().parent
SIGMA_0 = load_json("ice_fracture.json")["tensile_strength_Pa"]["value"]
V_REF = 60.6  # m/s: the Tippmann case, whose strength stays the default's
EXPONENTS = (0.0, 0.15, 0.3, 0.5, 0.75, 1.0)
K = 20


def strength(v: float, m: float) -> float:
    """The tensile strength (Pa) at ball speed ``v`` (m/s) under exponent ``m``."""
    return SIGMA_0 * (v / V_REF) ** m


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    run = study_module("tippmann2013")
    ball = run.CASES[run.BALL]
    specs = {
        (m, v): run.spec({**ball, "speed": v}, K, {"tensile_strength": strength(v, m)})
        for m in EXPONENTS
        for v in run.SPEEDS
    }
    # each of run.py's sensitivity inputs on the same speed sweep: which of them moves T_p
    inputs = {n: s for n, s in run.SENSITIVITY.items() if "contact" not in s}
    specs |= {
        (n, v): run.spec({**ball, "speed": v}, K, s) for n, s in inputs.items() for v in run.SPEEDS
    }
    t0 = time.perf_counter()
    with run.Runs(a.workers) as runs:
        done = runs(specs)
    wall = time.perf_counter() - t0
    by_input, input_rows = {}, []
    for n in inputs:
        ms = [done[(n, v)][0] for v in run.SPEEDS]
        tp = [x["time_to_peak_ms"] for x in ms]
        fall = run._steepest_fall(tp)
        band = run.smallest_consistent_band([x["crests"] for x in ms])
        by_input[n] = {
            "T_p_ms": tp,
            "T_p_steepest_fall": fall,
            "T_p_smallest_consistent_band": band,
            "peak_mean50us_kN": [x["peak_mean50us_kN"] for x in ms],
        }
        input_rows.append(
            [
                n,
                " / ".join(f"{t:.4f}" for t in tp),
                f"{fall:.2f} ({'meets' if fall >= run.T_P_LOWEST_RATIO else 'fails'})",
                "none" if band is None else f"{band:.1%}",
                " / ".join(f"{x['peak_mean50us_kN']:.2f}" for x in ms),
            ]
        )
    rows, out = [], {}
    for m in EXPONENTS:
        ms = [done[(m, v)][0] for v in run.SPEEDS]
        tp = [x["time_to_peak_ms"] for x in ms]
        fp = [x["peak_mean50us_kN"] for x in ms]
        io = [x["impulse_over_momentum"] for x in ms]
        n, se = run._slope(run.SPEEDS, fp)
        band = run.smallest_consistent_band([x["crests"] for x in ms])
        fall = run._steepest_fall(tp)
        out[f"{m:g}"] = {
            "tensile_strength_MPa": [strength(v, m) * 1e-6 for v in run.SPEEDS],
            "T_p_ms": tp,
            "T_p_steepest_fall": fall,
            "T_p_trend_met": fall >= run.T_P_LOWEST_RATIO,
            "T_p_smallest_consistent_band": band,
            "peak_filtered_kN": [x["peak_filtered_kN"] for x in ms],
            "peak_mean50us_kN": fp,
            "F_p_exponent_in_v": n,
            "F_p_exponent_in_v_se": se,
            "impulse_over_momentum": io,
        }
        rows.append(
            [
                f"{m:g}",
                " / ".join(f"{strength(v, m) * 1e-6:.2f}" for v in run.SPEEDS),
                " / ".join(f"{t:.4f}" for t in tp),
                f"{fall:.2f} ({'meets' if fall >= run.T_P_LOWEST_RATIO else 'fails'})",
                "none" if band is None else f"{band:.1%}",
                " / ".join(f"{f:.2f}" for f in fp),
                f"{n:.2f} +- {se:.2f}",
                f"{min(io):.3f}-{max(io):.3f}",
            ]
        )
    met = [m for m in EXPONENTS if out[f"{m:g}"]["T_p_trend_met"]]
    verdict = (
        f"The trend (no fall below {run.T_P_LOWEST_RATIO}) is met from m = {min(met):g} "
        f"on this grid ({', '.join(f'{m:g}' for m in met)})."
        if met
        else f"No exponent up to {max(EXPONENTS):g} meets the trend on this grid."
    )
    results = {
        "case": "the Tippmann ball's speed sweep with a tensile strength rising as (v/60.6)^m",
        "law": "sigma_t = sigma_0 (v / 60.6 m/s)^m, sigma_0 = "
        f"{SIGMA_0 * 1e-6:g} MPa (hailfem/data/ice_fracture.json)",
        "k": K,
        "speeds_m_per_s": list(run.SPEEDS),
        "by_exponent": out,
        "exponents_meeting_the_trend": met,
        "by_input": by_input,
        "inputs_meeting_the_trend": [
            n for n, r in by_input.items() if r["T_p_steepest_fall"] >= run.T_P_LOWEST_RATIO
        ],
        "wall_s": wall,
        "command": "python validation/tippmann2013/tensile_rate.py",
    }
    (HERE / "tensile_rate.json").write_text(json.dumps(results, indent=1) + "\n")
    (HERE / "tensile_rate.md").write_text(
        "# T_p against a rate-dependent tensile strength (diagnosis, not a check)\n\n"
        f"{results['law']}; the 50.8 mm ball at {', '.join(f'{v:g}' for v in run.SPEEDS)} "
        f"m/s, k = {K}, {run.CASES[run.BALL]['symmetry']} model. `{results['command']}` "
        f"({wall:.0f} s).\n\n"
        + markdown_table(
            [
                "m",
                "sigma_t MPa",
                "T_p ms",
                "steepest fall",
                "smallest consistent crest band",
                "F 50 us kN",
                "F exponent in v",
                "I/mv",
            ],
            rows,
        )
        + f"\n\n{verdict}\n\n"
        "## The same sweep under each of run.py's sensitivity inputs (rate-independent)\n\n"
        + markdown_table(
            ["input", "T_p ms", "steepest fall", "smallest consistent crest band", "F 50 us kN"],
            input_rows,
        )
        + "\n"
    )
    print((HERE / "tensile_rate.md").read_text())
    return results


if __name__ == "__main__":
    main()
