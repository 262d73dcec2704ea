"""Shared test fixtures: a headless matplotlib backend and figures closed after every test.

Under CI (``CI`` set) hypothesis draws the same examples on every run, so a red build always reproduces;
locally it explores new examples each time.
"""

import os

import matplotlib
from hypothesis import settings

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402 -- the backend must be chosen first
import pytest  # noqa: E402

from ltlplan import scenarios  # noqa: E402

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every matplotlib figure a test opened."""
    yield
    plt.close("all")


@pytest.fixture
def fig1():
    """The built-in reconstruction of [PPFM Fig. 1] (a fresh RegionMap per test)."""
    return scenarios.fig1()
