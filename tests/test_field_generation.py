"""Field generation: placement properties, counts, reproducibility and seeded statistics."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import spatial, stats

from hailfem.errors import UsageError
from hailfem.field import (
    Domain,
    FieldParameters,
    SizeDistribution,
    cells_per_axis,
    generate_ensemble,
    generate_field,
    grid_centres,
    sequential_centres,
    summarise_ensemble,
)


def _min_distance(c: np.ndarray) -> float:
    if len(c) < 2:
        return np.inf
    return float(spatial.cKDTree(c).query(c, k=2)[0][:, 1].min())


@given(
    length=st.floats(0.3, 6.0),
    width=st.floats(0.3, 6.0),
    height=st.floats(0.3, 30.0),
    eta=st.floats(2.0, 12.0),
    lam=st.floats(0.5, 1.5),
    dmin=st.floats(2.0, 10.0),
    n0_scale=st.floats(-2.0, 2.0),
    law=st.sampled_from(["ceil", "poisson"]),
    seed=st.integers(0, 2**32 - 1),
)
@settings(max_examples=120, deadline=None)
def test_placement_properties(length, width, height, eta, lam, dmin, n0_scale, law, seed):
    dist = SizeDistribution(1.0, eta, lam, dmin)
    # scale N0 so that n_V spans 0.01 .. 100 stones per m^3 around 1
    dist = SizeDistribution(10**n0_scale / dist.number_density, eta, lam, dmin)
    p = FieldParameters(Domain(length, width, height), dist, (0, 0, -50.0), law)
    try:
        f = generate_field(p, seed=seed)
    except UsageError as e:
        # only a domain too small for the drawn stones may refuse, and it says so
        assert "enlarge the domain" in str(e)
        return
    if law == "ceil":
        assert f.n_stones == math.ceil(p.expected_count - 1e-9)
    if f.n_stones == 0:
        return
    delta = f.g1.max()
    assert _min_distance(f.centre) >= delta * (1 - 1e-12)
    # every stone, as a ball of diameter delta, lies inside the domain
    assert np.all(f.centre - delta / 2 >= -1e-12)
    assert np.all(f.centre + delta / 2 <= p.domain.extent + 1e-12)
    assert np.all((f.g2 >= 0) & (f.g2 <= 0.5 * f.g1))
    assert np.all((f.psi2 >= 0) & (f.psi2 <= np.pi)) and np.all(f.psi1 < 2 * np.pi)


def test_too_small_domain_is_an_error_not_a_hang():
    p = FieldParameters(Domain(0.05, 0.05, 0.05), SizeDistribution(1e3, 9.757, 0.897, 5.0))
    with pytest.raises(UsageError, match="enlarge the domain"):
        generate_field(p)


def test_field_k_independent_of_ensemble_size():
    a = list(generate_ensemble(seed=5, count=3))
    b = list(generate_ensemble(seed=5, count=12))
    for fa, fb in zip(a, b[:3], strict=True):
        np.testing.assert_array_equal(fa.g1, fb.g1)
        np.testing.assert_array_equal(fa.centre, fb.centre)
        np.testing.assert_array_equal(fa.psi2, fb.psi2)
    assert not np.array_equal(b[0].g1, b[1].g1)


def test_same_seed_same_field_other_seed_other_field():
    assert np.array_equal(generate_field(seed=3).centre, generate_field(seed=3).centre)
    assert not np.array_equal(generate_field(seed=3).centre, generate_field(seed=4).centre)


def test_cells_are_used_uniformly():
    """Chi-square over 64 cells, 4,000 draws of 8; false-failure probability 1e-3."""
    rng = np.random.default_rng(3)
    extent, delta = np.array([0.4, 0.4, 0.4]), 0.1
    n_cells = int(np.prod(cells_per_axis(extent, delta)))
    counts = np.zeros(n_cells)
    for _ in range(4000):
        c = grid_centres(rng, 8, extent, delta)
        j = np.floor(c / delta).astype(int)
        counts += np.bincount(np.ravel_multi_index(j.T, (4, 4, 4)), minlength=n_cells)
        assert len(np.unique(np.ravel_multi_index(j.T, (4, 4, 4)))) == 8
    assert stats.chisquare(counts).pvalue > 1e-3


def test_exact_multiple_keeps_last_cube():
    assert list(cells_per_axis(np.array([2.0, 2.0, 20.0]), 0.5)) == [4, 4, 40]


def test_mean_interval_against_expectation():
    """2,000 fields of the paper's scene; the pooled mean interval within 4 standard errors of
    E(dt) = C_H/((N+1) v0) (false-failure probability 6e-5; the grid's discretisation bias,
    about delta/C_H = 0.1 %, is far inside the 0.5 % standard error)."""
    s = summarise_ensemble(list(generate_ensemble(seed=2, count=2000)))
    per_field = np.array([f.mean_interval for f in s.fields])
    se = per_field.std(ddof=1) / np.sqrt(per_field.size)
    assert abs(s.pooled_mean_interval - s.pooled_expected_interval) < 4 * se


def test_poisson_count_law_mean_and_dispersion():
    """Counts of 3,000 Poisson fields: mean within 4 SE of n_V V, variance/mean near 1."""
    p = FieldParameters(count_law="poisson")
    n = np.array([generate_field(p, seed=9, index=k).n_stones for k in range(3000)])
    lam = p.expected_count
    assert abs(n.mean() - lam) < 4 * np.sqrt(lam / n.size)
    assert n.var(ddof=1) / n.mean() == pytest.approx(1.0, abs=0.12)


def test_conventional_method_respects_the_same_constraint():
    rng = np.random.default_rng(1)
    extent, delta = np.array([1.0, 1.0, 1.0]), 0.05
    c = sequential_centres(rng, 500, extent, delta)
    assert _min_distance(c) >= delta
    assert np.all((c >= delta / 2) & (c <= extent - delta / 2))


def test_oblique_velocity_is_kept_and_arrival_uses_vertical_component():
    p = FieldParameters(velocity=(30.0, -10.0, -80.0))
    f = generate_field(p, seed=1)
    assert np.allclose(f.velocity, [30.0, -10.0, -80.0])
    assert np.allclose(f.contact_time, (f.centre[:, 2] - f.half_extent) / 80.0)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(velocity=(0, 0, 5.0)), "v_z"),
        (dict(count_law="round"), "count law"),
        (dict(g2_max_fraction=1.0), "g2"),
    ],
)
def test_bad_parameters(kwargs, word):
    with pytest.raises(UsageError, match=word):
        FieldParameters(**kwargs)
