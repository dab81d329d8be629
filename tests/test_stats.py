"""The study's statistics against independent references."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as scipy_stats

from crowdwalk.sims.study.report import _quantile
from crowdwalk.sims.study.stats import mcnemar_exact, wilson


@settings(max_examples=200, deadline=None, derandomize=True)
@given(b=st.integers(0, 400), c=st.integers(0, 400))
def test_mcnemar_exact_is_the_two_sided_binomial_test(b: int, c: int) -> None:
    expected = 1.0 if b + c == 0 else scipy_stats.binomtest(b, b + c, 0.5).pvalue
    assert mcnemar_exact(b, c) == pytest.approx(expected, rel=1e-9, abs=1e-300)


def test_mcnemar_exact_known_values() -> None:
    assert mcnemar_exact(0, 5) == pytest.approx(2 / 32)
    assert mcnemar_exact(7, 7) == 1.0
    assert mcnemar_exact(1144, 53) < 1e-200


@settings(max_examples=100, deadline=None, derandomize=True)
@given(n=st.integers(1, 2000), data=st.data())
def test_wilson_interval_against_scipy(n: int, data) -> None:
    k = data.draw(st.integers(0, n))
    lo, hi = wilson(k, n)
    ref = scipy_stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert lo == pytest.approx(ref.low, abs=1e-6) and hi == pytest.approx(ref.high, abs=1e-6)


@settings(max_examples=100, deadline=None, derandomize=True)
@given(values=st.lists(st.floats(-10, 10), min_size=1, max_size=50),
       q=st.floats(0, 1))
def test_quantile_is_numpys_linear_quantile(values: list[float], q: float) -> None:
    expected = float(np.quantile(values, q))
    assert _quantile(sorted(values), q) == pytest.approx(expected, abs=1e-9)
    assert not math.isnan(_quantile(sorted(values), q))
