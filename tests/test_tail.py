"""Tail models for design: the GPD above a threshold, the bootstrap empirical exceedance,
the chooser between them and the lognormal, and the per-field design load.

Every test runs on fixed seeds; each docstring states the probability that the test would
fail over random seeds with the code correct (its false-failure rate)."""

from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from hailfem.report.design import _design_values_html
from hailfem.stats import fit_lognormal
from hailfem.stats.design_values import design_values, per_impact_equivalent
from hailfem.stats.empirical import EmpiricalTail
from hailfem.stats.tail import GPDFit, fit_gpd, fit_tail

XI, SIGMA, U0, ZETA0 = 0.2, 400.0, 2000.0, 0.2


def _gpd_tailed(rng, n: int) -> np.ndarray:
    """Peaks (N) whose top ZETA0 share is exactly U0 + GPD(XI, SIGMA), the rest below U0."""
    body = np.exp(rng.normal(np.log(1100.0), 0.25, n))
    body = body[body < U0][: int(round(n * (1 - ZETA0)))]
    tail = U0 + stats.genpareto.rvs(XI, scale=SIGMA, size=n - body.size, random_state=rng)
    return rng.permutation(np.concatenate([body, tail]))


def _true_level(p: float) -> float:
    return U0 + stats.genpareto.isf(p / ZETA0, XI, scale=SIGMA)


def _split(x: np.ndarray, rng, mean: float):
    counts = rng.poisson(mean, size=10 * int(x.size / mean))
    counts = counts[np.cumsum(counts) <= x.size]
    counts[-1] += x.size - counts.sum()
    maxima = np.array([s.max() if s.size else 0.0 for s in np.split(x, np.cumsum(counts)[:-1])])
    return counts, maxima


def test_gpd_mle_is_the_likelihood_maximum():
    """Deterministic: our one-dimensional MLE equals scipy's generic fit (floc = 0) to the
    optimiser's tolerance, for bounded, exponential-like and heavy tails."""
    rng = np.random.default_rng(1)
    for xi in (-0.3, 0.0, 0.4):
        y = stats.genpareto.rvs(xi, scale=2.0, size=400, random_state=rng)
        ours = fit_gpd(y)
        c, _, s = stats.genpareto.fit(y, floc=0)
        assert ours[2] >= stats.genpareto.logpdf(y, c, scale=s).sum() - 1e-6
        assert ours[0] == pytest.approx(c, abs=2e-3) and ours[1] == pytest.approx(s, rel=2e-3)


def test_profile_intervals_cover_the_truth():
    """Shape, scale and 1-in-1000 load intervals (95 %) over 100 seeded samples of 150
    GPD excesses: coverage above 95 % - 4 binomial SE (false-failure probability about 6e-5
    at nominal coverage)."""
    rng = np.random.default_rng(7)
    n_rep, hits = 100, np.zeros(3)
    for _ in range(n_rep):
        y = stats.genpareto.rvs(XI, scale=SIGMA, size=150, random_state=rng)
        xi, s, ll = fit_gpd(y)
        g = GPDFit(U0, 0.8, int(150 / ZETA0), y, xi, s, ll, np.nan, np.nan)
        lo, hi = g.shape_ci()
        hits[0] += lo <= XI <= hi
        lo, hi = g.scale_ci_N()
        hits[1] += lo <= SIGMA <= hi
        lo, hi = g.level_ci(1e-3)
        hits[2] += lo <= _true_level(1e-3) <= (np.inf if hi is None else hi)
    assert np.all(hits / n_rep > 0.95 - 4 * np.sqrt(0.95 * 0.05 / n_rep)), hits


def test_threshold_rule_and_design_values_on_a_known_gpd_tail():
    """4000 peaks whose top 20 % is exactly GPD: the threshold rule accepts a candidate at or
    above the true onset, the fit's shape and scale intervals cover the truth there, and the
    per-impact and per-field 1-in-100 and 1-in-1000 loads' intervals cover theirs (about 6
    correlated 95 % statements: false-failure rate below 30 % over seeds; this seed passes,
    and a bias or a wrong interval fails it)."""
    rng = np.random.default_rng(3)
    x = _gpd_tailed(rng, 4000)
    tail = fit_tail(x, n_mc=99, seed=1)
    g = tail.chosen
    assert g is not None and g.threshold_N >= U0 * 0.99
    lo, hi = g.shape_ci()
    assert lo <= XI <= hi
    lo, hi = g.scale_ci_N()  # the GPD is threshold stable: sigma_u = sigma + xi (u - u0)
    assert lo <= SIGMA + XI * (g.threshold_N - U0) <= hi
    counts, maxima = _split(x, rng, 40.0)
    dv = design_values(
        fit_lognormal(x, n_mc=99), tail, EmpiricalTail(x, n_boot=300), counts, maxima, n_mc=99
    )
    assert dv.choice == "gpd_tail", dv.reason
    for e in dv.per_impact:
        assert e["ci_kN"][0] <= _true_level(e["p"]) * 1e-3 <= e["ci_kN"][1]
    for e in dv.per_field:
        truth = _true_level(per_impact_equivalent(e["p"], counts))
        assert e["ci_kN"][0] <= truth * 1e-3 <= (e["ci_kN"][1] or np.inf)
        # the field maxima's own empirical load exists only within the data, p >= 1/K
        assert (e["field_maxima_empirical"]["load_kN"] is None) == (e["p"] * counts.size < 1)


def test_chooser_picks_the_lognormal_on_lognormal_peaks():
    """Three seeded samples of 3000 lognormal peaks: the design values use the lognormal in
    at least two (it needs both Anderson-Darling tests, all peaks and the tail, to accept: at
    most 1 - 0.95^2, about 10 %, of samples fail, so two of three with about 3 %: the
    false-failure rate).  Where chosen, its 1-in-100 load lies in the empirical band."""
    picks = []
    for seed in (11, 12, 13):
        rng = np.random.default_rng(seed)
        x = np.exp(rng.normal(np.log(1035.0), 0.5, 3000))
        counts, maxima = _split(x, rng, 100.0)
        dv = design_values(
            fit_lognormal(x, n_mc=199, seed=seed),
            fit_tail(x, n_mc=49, seed=seed),
            EmpiricalTail(x, n_boot=200),
            counts,
            maxima,
            n_mc=199,
            seed=seed,
        )
        picks.append(dv.choice)
        if dv.choice == "lognormal":
            assert dv.reason.startswith("the lognormal is accepted")
            e = dv.per_impact[0]
            lo, hi = e["models"]["empirical"]["ci_kN"]
            assert lo <= e["load_kN"] <= hi
    assert picks.count("lognormal") >= 2, picks


def test_heavy_tail_rejects_the_lognormal_and_the_gpd_is_chosen():
    """A lognormal body with a 10 % GPD(0.25) tail: the lognormal is rejected (its AD power
    here is near 1), a threshold is accepted and the GPD chosen (a false failure needs every
    candidate rejected: below 5 % over seeds).  The report names the choice and why."""
    rng = np.random.default_rng(5)
    n = 3000
    heavy = rng.random(n) < 0.1
    x = np.where(
        heavy,
        2000.0 + stats.genpareto.rvs(0.25, scale=600.0, size=n, random_state=rng),
        np.exp(rng.normal(np.log(1100.0), 0.25, n)),
    )
    counts, maxima = _split(x, rng, 100.0)
    fit = fit_lognormal(x, n_mc=199)
    dv = design_values(
        fit, fit_tail(x, n_mc=49), EmpiricalTail(x, n_boot=200), counts, maxima, n_mc=199
    )
    assert fit.gof_pvalue < 0.05
    assert dv.choice == "gpd_tail", dv.reason
    assert "the lognormal is rejected" in dv.reason and "is accepted" in dv.reason
    # the lognormal underestimates this tail's 1-in-1000 load
    e = dv.per_impact[1]
    assert e["models"]["lognormal"]["ci_kN"][1] < e["ci_kN"][0]
    page = "".join(
        _design_values_html({"design_values": dv.to_dict(), "tail_fit": None}, Path("/none"))
    )
    assert "The design values use the GPD tail" in page and "rejected" in page


def test_empirical_bootstrap_covers_the_true_exceedance():
    """Percentile bootstrap of P(X > 3) for 100 seeded exponential samples of 500 (true
    e^-3): coverage above 95 % - 4 binomial SE (false-failure probability about 1e-3, the
    percentile bootstrap of a proportion covering slightly under nominal)."""
    rng = np.random.default_rng(2)
    n_rep, hits = 100, 0
    for i in range(n_rep):
        e = EmpiricalTail(rng.exponential(1.0, 500), n_boot=400, seed=i)
        lo, hi = e.bootstrap([3.0])[0][:, 0]
        hits += lo <= np.exp(-3) <= hi
    assert hits / n_rep > 0.95 - 4 * np.sqrt(0.95 * 0.05 / n_rep)


def test_empirical_refuses_beyond_the_data():
    """Deterministic: the 1-in-n load is the largest peak's neighbourhood; below 1/n no
    load is given."""
    x = np.arange(1.0, 1001.0)
    e = EmpiricalTail(x, n_boot=50)
    assert e.level(1e-2) == 990.0 and e.exceedance(990.0) == pytest.approx(1e-2)
    assert e.level(1e-3) == 999.0
    assert e.level(9e-4) is None and not e.within_data(9e-4)
    assert np.isnan(e.bootstrap(p=[9e-4])[1]).all()


def test_per_field_load_agrees_with_brute_force_field_maxima():
    """The per-field form 1 - mean_k (1 - G(x))^N_k against 200 000 simulated fields (counts
    drawn from the same K, exponential peaks): P(max > x) within 4 SE of p (false-failure
    probability about 6e-5)."""
    rng = np.random.default_rng(4)
    counts = rng.poisson(30.0, 200)
    m = 200_000
    n = rng.choice(counts, m)
    for p in (1e-2, 1e-1):
        x = -np.log(per_impact_equivalent(p, counts))  # exponential(1): G(x) = e^-x
        # the largest of N exponentials exceeds x with 1 - (1 - e^-x)^N
        field_max = -np.log(-np.expm1(np.log(rng.random(m)) / np.maximum(n, 1)))
        field_max[n == 0] = 0.0
        hit = np.mean(field_max > x)
        assert abs(hit - p) < 4 * np.sqrt(p * (1 - p) / m), (p, hit)


def test_tail_fit_does_not_depend_on_its_memory_bound(monkeypatch):
    """Deterministic: the GPD fits, their Anderson-Darling nulls and profile intervals,
    evaluated a few parameter values and samples at a time (bounded memory), give the same
    numbers as all at once."""
    import hailfem.stats.tail as tail

    x = _gpd_tailed(np.random.default_rng(8), 3000)
    whole = fit_tail(x, n_mc=19)
    monkeypatch.setattr(tail, "MAX_ELEMENTS", 1)
    bounded = fit_tail(x, n_mc=19)
    assert bounded.to_dict() == whole.to_dict()
    for p in (1e-2, 1e-3):
        assert bounded.shown.level_ci(p) == whole.shown.level_ci(p)
    assert bounded.shown.exceedance_ci(4000.0) == whole.shown.exceedance_ci(4000.0)


def test_exceedance_interval_far_beyond_the_data_is_found_without_overflow():
    """P(F > F0) for F0 far above every peak (a study's default thresholds against a storm
    of small stones): the profile likelihood tries exceedances down to e^-700, where
    expm1(xi ln r) passes the largest float and the scale it gives vanishes.  Such a shape
    is impossible, not an error: no RuntimeWarning (an error in the tests), and the interval
    still brackets the estimate."""
    rng = np.random.default_rng(3)
    x = 1000.0 + rng.exponential(100.0, 4000)  # a light (exponential) tail: shape 0
    g = fit_tail(x, n_mc=99, seed=1).chosen
    for f0 in (2 * x.max(), 4 * x.max()):
        lo, hi = g.exceedance_ci(f0)
        assert lo <= g.exceedance(f0) <= hi
