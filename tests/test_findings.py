"""The findings table: its statistics from the counts, the crowd bootstrap against a slow
reference that copies rows, its coverage, and its verdicts."""

import itertools

import numpy as np
import pytest

from crowdwalk.sims.study.findings import Claim, _verdict, findings, rates_of, worse_by

UNCS = [(0.0, 0.0), (0.0, 0.1), (0.3, 0.0), (0.3, 0.1)]


def _study(p: dict, seeds: int, rng: np.random.Generator) -> list[dict]:
    """Rows of a made-up study: collision probability ``p[(M, Z)]``, the same crowds for
    every cell."""
    rows = []
    for seed, (m, z), unc in itertools.product(range(seeds), p, UNCS):
        rows.append({"M": m, "Z": z, "seed": seed, "pos_unc": unc[0], "vel_unc": unc[1],
                     "collided": bool(rng.uniform() < p[(m, z)])})
    return rows


def _count(rows, **where) -> int:
    return sum(r["collided"] for r in rows if all(r[k] in v for k, v in where.items()))


def test_the_estimates_are_the_papers_measures_of_the_counts() -> None:
    rows = _study({(m, z): 0.1 * i + 0.05 for i, (m, z) in enumerate(
        itertools.product([1, 4, 8], [8, 16, 32]))}, 60, np.random.default_rng(3))
    got = {f.claim: f.estimate for f in findings(rows, resamples=50)}
    c8, c4 = _count(rows, M=[8], Z=[8]), _count(rows, M=[4], Z=[8])
    assert got["Z = 8: M = 8 worse than M = 4 by"] == pytest.approx((c8 - c4) / c8)
    d4, d1 = _count(rows, M=[4], Z=[16, 32]), _count(rows, M=[1], Z=[16, 32])
    assert got["Z = 16 and 32: M = 4 worse than M = 1 by"] == pytest.approx((d4 - d1) / d4)
    zero = _count(rows, pos_unc=[0.0], vel_unc=[0.0])
    some = len(rows) // len(UNCS) * (len(UNCS) - 1)
    rate_some = (sum(r["collided"] for r in rows) - zero) / some
    key = next(k for k in got if k.startswith("collisions decrease"))
    assert got[key] == pytest.approx(1 - rate_some / (zero / (len(rows) // len(UNCS))))
    assert len(got) == 8


def test_the_bootstrap_resamples_whole_crowds() -> None:
    """Rates of a resample against the study rebuilt by copying each drawn crowd's rows."""
    rows = _study({(1, 8): 0.3, (8, 8): 0.5}, 25, np.random.default_rng(5))
    boot = rates_of(rows, np.random.default_rng(11), resamples=4)
    weights = np.random.default_rng(11).multinomial(25, np.full(25, 1 / 25), size=4)
    for b, w in enumerate(weights):
        copied = [r for r in rows for _ in range(w[r["seed"]])]
        for m in (1, 8):
            mine = [r for r in copied if r["M"] == m]
            assert boot.rate(M=[m])[b] == pytest.approx(
                sum(r["collided"] for r in mine) / len(mine))


def test_the_interval_covers_the_true_figure_about_95_percent_of_the_time() -> None:
    """Crowds with collision probabilities 0.3 (M = 8) and 0.1 (M = 4) at Z = 8: M = 8 is
    worse by 2/3. Over 120 made-up studies, the 95 % interval covers 2/3 in 88 to 99 %."""
    rng = np.random.default_rng(7)
    covered = 0
    for i in range(120):
        rows = _study({(4, 8): 0.1, (8, 8): 0.3}, 100, rng)
        f = next(f for f in findings(rows, seed=i, resamples=400)
                 if f.claim.startswith("Z = 8: M = 8"))
        covered += f.low <= 2 / 3 <= f.high
    assert 0.88 * 120 <= covered <= 0.99 * 120


def test_only_the_claims_the_cells_can_test() -> None:
    rows = _study({(1, 8): 0.2, (4, 8): 0.3}, 10, np.random.default_rng(1))
    claims = [f.claim for f in findings(rows, resamples=20)]
    assert claims[0] == "Z = 8: M = 4 worse than M = 1 by"
    assert not any("M = 8" in c for c in claims)


@pytest.mark.parametrize(("figure", "low", "high", "verdict"), [
    (0.5, 0.4, 0.6, "agrees"), (0.5, 0.1, 0.3, "differs: here lower"),
    (0.5, 0.6, 0.9, "differs: here higher"), (None, 0.01, 0.2, "agrees"),
    (None, -0.3, -0.01, "contradicts"), (None, -0.1, 0.1, "inconclusive"),
    (None, float("nan"), float("nan"), "undefined (no collisions to compare)")])
def test_verdicts(figure, low, high, verdict) -> None:
    claim = Claim("c", "p", figure, {}, lambda r: r)
    assert _verdict(claim, low, high) == verdict


def test_worse_by_is_relative_to_the_worse() -> None:
    assert worse_by(np.array([10.0]), np.array([4.0]))[0] == pytest.approx(0.6)
