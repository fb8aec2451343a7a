"""Shared fixtures. Statistical tests use fixed seeds; each states the probability that
it would fail for a correct implementation with a random seed (its false-failure rate)."""

from __future__ import annotations

import numpy as np
import pytest

from hailfem.data import load_json


@pytest.fixture(scope="session")
def paper() -> dict:
    """Numbers printed in Liu, Li & Wang (2021), from the shipped data file."""
    return load_json("liu2021_reference.json")


@pytest.fixture(scope="session")
def spec() -> dict:
    """Values SPEC.md recomputed from the paper's parameters."""
    return load_json("spec_recomputed.json")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)
