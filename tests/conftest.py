"""Shared fixtures: the paper problems (built once per session) and a seeded RNG."""

from __future__ import annotations

import numpy as np
import pytest

from gaitbench.problems import PAPER_SCENARIOS, paper_problem
from gaitbench.problems.model import full_model


@pytest.fixture(scope="session")
def full():
    """The 6-joint BIP model."""
    return full_model()


@pytest.fixture(scope="session")
def table1():
    """The problem of the paper's Table I."""
    return paper_problem("table1")


@pytest.fixture(params=PAPER_SCENARIOS)
def paper(request):
    """Each of the six paper problems in turn."""
    return paper_problem(request.param)


@pytest.fixture
def rng():
    """A seeded generator, so that every run draws the same 'random' configurations."""
    return np.random.default_rng(20001)
