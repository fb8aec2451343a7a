"""Statistics of a study (K fields run through the solver): pooled peaks, exceedance,
interference against v0 and convergence of the averages with K."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hailfem.data import load_json
from hailfem.field.interference import clopper_pearson, interference_study
from hailfem.field.stats import summarise_ensemble
from hailfem.run.field_run import FieldRun
from hailfem.stats.lognormal import (
    PaperFit,
    fit_lognormal,
    fit_paper_form,
    lognormal_exceedance,
)

__all__ = ["study_statistics", "pooled_peaks"]


def pooled_peaks(runs: Sequence[FieldRun], signal: str) -> np.ndarray:
    """Peak force (N) of every stone of every field for the named signal."""
    return np.array(
        [r.records[k].summary["peak_force_kN"][signal] * 1e3 for r in runs for k in r.keys]
    )


def study_statistics(
    runs: Sequence[FieldRun],
    thresholds_kn: Sequence[float] = (1, 2, 3, 4),
    speeds: Sequence[float] = (100, 300, 500, 700, 900),
    plate_length: float = 1.0,
    wave_speed: float = 2000.0,
    threshold: float = 0.05,
    confidence: float = 0.95,
) -> dict:
    """Everything ``hailfem study`` reports, as a JSON-ready dict."""
    signal = runs[0].history.filter_name
    peaks = pooled_peaks(runs, signal)
    peaks = peaks[peaks > 0]
    fit = fit_lognormal(peaks, confidence)
    paper_form = fit_paper_form(peaks)
    paper = load_json("liu2021_reference.json")
    pl = paper["lognormal_peak_force_fit"]
    paper_fit = PaperFit(pl["A"], pl["B"], pl["F_C_kN"])
    exceed = []
    for f0 in thresholds_kn:
        p, ci = lognormal_exceedance(fit, f0 * 1e3, confidence)
        k = int(np.count_nonzero(peaks > f0 * 1e3))
        exceed.append(
            {
                "F0_kN": f0,
                "lognormal_mle": p,
                "lognormal_mle_ci": list(ci),
                "empirical": k / peaks.size,
                "empirical_ci": list(clopper_pearson(k, peaks.size, confidence)),
                "this_study_paper_form": paper_form.exceedance(f0),
                "paper_eq30_as_printed": paper_fit.exceedance(f0),
                "paper_eq30_normalised_A_1": PaperFit(1.0, pl["B"], pl["F_C_kN"]).exceedance(f0),
            }
        )
    fields = [r.field for r in runs]
    ens = summarise_ensemble(fields)
    inter = interference_study(fields, speeds, plate_length, wave_speed, threshold, confidence)
    per_field_mean = [
        float(np.mean([r.records[k].summary["peak_force_kN"][signal] for k in r.keys]))
        if r.keys
        else np.nan
        for r in runs
    ]
    sums = np.cumsum(
        [np.sum([r.records[k].summary["peak_force_kN"][signal] for k in r.keys]) for r in runs]
    )
    counts = np.cumsum([len(r.keys) for r in runs])
    return {
        "signal": signal,
        "n_fields": len(runs),
        "n_stones": int(peaks.size),
        "peak_force_kN": {
            "max": float(peaks.max() * 1e-3),
            "min": float(peaks.min() * 1e-3),
            "mean": float(peaks.mean() * 1e-3),
            "median": float(np.median(peaks) * 1e-3),
        },
        "lognormal_mle": fit.to_dict(),
        "paper_form_least_squares": paper_form.to_dict(),
        "paper_eq30": {**paper_fit.to_dict(), "source": paper["source"]},
        "exceedance": exceed,
        "exceedance_note": "paper_eq30_as_printed is 1 - integral of Eq. (30) with its A = "
        "1.0222, which reproduces the paper's 0.0018 at 3 kN but is no "
        "probability (the integral tends to A > 1); with A = 1 the paper's "
        "B and F_C give 0.0234, SPEC's value",
        "interference": inter.to_dict(),
        "convergence": {
            "per_field_mean_peak_kN": per_field_mean,
            "running_mean_peak_kN": [float(x) for x in sums / counts],
            **{
                k: v
                for k, v in ens.to_dict().items()
                if k.startswith("running") or k.startswith("pooled") or k == "expected_g1_mm"
            },
        },
    }
