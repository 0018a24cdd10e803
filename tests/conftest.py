"""Shared fixtures: the note's examples and their data (computed once per session)."""

import numpy as np
import pytest

import hlddc_opt as ho


@pytest.fixture(scope="session")
def dc():
    return ho.examples.dc_motor()


@pytest.fixture(scope="session")
def flex():
    return ho.examples.flexible_transmission()


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
