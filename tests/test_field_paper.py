"""The paper's field S0 as shipped data, and the paper's own statistics."""

import numpy as np
import pytest

from hailfem.field import paper_field_s0, summarise_field


def test_s0_intervals_reproduced(paper):
    ref = paper["S0_intervals_ms"]
    s = summarise_field(paper_field_s0(), arrival="centre")
    # the paper prints 0.1 ms; X3/v0 is its convention
    np.testing.assert_allclose(s.intervals * 1e3, ref["value"], atol=0.05)
    assert s.mean_interval * 1e3 == pytest.approx(ref["mean"], abs=0.005)


def test_s0_support_height_changes_intervals_by_less_than_0p1ms(paper):
    s = summarise_field(paper_field_s0(), arrival="support")
    np.testing.assert_allclose(s.intervals * 1e3, paper["S0_intervals_ms"]["value"], atol=0.1)


def test_s0_expected_interval(paper):
    s = summarise_field(paper_field_s0())
    assert s.expected_interval * 1e3 == pytest.approx(
        paper["expected_interval_ms"]["value"], abs=0.005
    )


def test_s0_second_column_is_minor_diameter():
    f = paper_field_s0()
    # read as minor diameter every g2 lies in [0, g1/2]; read as g2 four would not
    assert np.all(f.g2 <= f.g1 / 2)
    assert np.allclose(f.minor_diameter * 1e3, [7.8, 5.0, 9.4, 14.9, 8.5, 10.3])
    np.testing.assert_allclose(np.degrees(f.tilt), [81.1, 65.8, 1.6, 38.3, 13.8, 47.3], atol=0.01)
