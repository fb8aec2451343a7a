"""The size distribution against its closed forms, SPEC's numbers and sampling tests."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, stats

from hailfem.errors import UsageError
from hailfem.field import SizeDistribution


@pytest.fixture(scope="module")
def ziegler() -> SizeDistribution:
    return SizeDistribution.preset()


def test_number_density_matches_spec(ziegler, spec):
    # SPEC prints 4 significant figures
    assert ziegler.number_density == pytest.approx(spec["number_density_per_m3"]["value"], abs=5e-6)


def test_number_density_is_integral_of_N(ziegler):
    val, _ = integrate.quad(ziegler.number_per_mm, ziegler.d_min_mm, 80.0, limit=200)
    assert val == pytest.approx(ziegler.number_density, rel=1e-9)


def test_mean_matches_spec_and_quadrature(ziegler, spec):
    assert ziegler.mean_mm == pytest.approx(spec["expected_g1_mm"]["value"], abs=0.005)
    m, _ = integrate.quad(lambda d: d * ziegler.pdf(d), ziegler.d_min_mm, 80.0, limit=200)
    assert ziegler.mean_mm == pytest.approx(m, rel=1e-9)


def test_paper_printed_mean_is_not_reproduced(ziegler, paper):
    # the paper prints 12.12 mm; its own parameters give 12.06 mm (SPEC section 1)
    assert abs(ziegler.mean_mm - paper["expected_g1_mm_printed"]["value"]) > 0.04


@given(
    eta=st.floats(0.0, 15.0),
    lam=st.floats(0.2, 3.0),
    dmin=st.floats(0.5, 20.0),
    u=st.floats(1e-9, 1 - 1e-9),
)
@settings(max_examples=150, deadline=None)
def test_ppf_inverts_cdf(eta, lam, dmin, u):
    d = SizeDistribution(1.0, eta, lam, dmin)
    x = d.ppf(u)
    assert x >= dmin * (1 - 1e-12)
    assert d.cdf(x) == pytest.approx(u, abs=1e-8)


def test_ks_sample_against_truncated_gamma(ziegler):
    """KS test of 20,000 draws; false-failure probability 1e-3 (the p-value threshold)."""
    g = ziegler.sample(np.random.default_rng(7), 20_000)
    assert g.min() >= ziegler.d_min_mm
    assert stats.kstest(g, ziegler.cdf).pvalue > 1e-3


def test_ks_detects_untruncated_gamma(ziegler):
    # the test has power: untruncated gamma draws with a high D_min must be rejected
    high = SizeDistribution(1e-8, 9.757, 0.897, 11.0)
    g = np.random.default_rng(7).gamma(high.shape, 1 / high.lambda_per_mm, 20_000)
    assert stats.kstest(g, high.cdf).pvalue < 1e-6


def test_sample_mean_against_expectation(ziegler, spec):
    """Mean of 50,000 draws within 4 standard errors (false-failure probability 6e-5)."""
    g = ziegler.sample(np.random.default_rng(11), 50_000)
    se = g.std(ddof=1) / np.sqrt(g.size)
    assert abs(g.mean() - spec["expected_g1_mm"]["value"]) < 4 * se + 0.005


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(n0_per_m3_per_mm=0), "N0"),
        (dict(eta=-1.5), "eta"),
        (dict(lambda_per_mm=-1), "lambda"),
        (dict(d_min_mm=0), "D_min"),
        (dict(d_min_mm=float("nan")), "D_min"),
    ],
)
def test_bad_parameters_name_the_value(kwargs, word):
    base = dict(n0_per_m3_per_mm=1e-8, eta=9.757, lambda_per_mm=0.897, d_min_mm=5.0)
    base.update(kwargs)
    with pytest.raises(UsageError, match=word):
        SizeDistribution(**base)
