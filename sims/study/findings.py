"""The paper's findings against this study's: each claim, the paper's figure, this study's
figure with a 95 % bootstrap interval, and whether they agree (docs/method.md, section 9).

The study is paired: every planning period M, crowd size Z and uncertainty pair sees the same
crowds (seeds). The bootstrap therefore resamples *crowds*: one resample draws S seeds with
replacement out of the S of the study and keeps every episode of each drawn seed, so that
paired episodes stay paired. With ``C[s, c]`` the collisions and ``E[s, c]`` the episodes of
seed s in cell c = (M, Z, uncertainty), a resample of multiplicities ``w (S,)`` has the cell
rates ``(w @ C) / (w @ E)``; each claim is a function of those rates.

"Worse by" is the paper's measure for two collision counts a > b of the same episodes:
``(a - b) / a``. Claims with a figure agree when the figure lies inside the interval; claims of
a direction agree when the whole interval lies on the claimed side (above 0), contradict when
it lies on the other, and are inconclusive otherwise. A claim whose statistic is undefined
(a zero denominator: no collisions in the cells compared) in more than 5 % of the resamples
is undefined; otherwise the interval is over the resamples where it is defined.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: Resamples of the bootstrap.
BOOTSTRAP_RESAMPLES = 2000


class Rates:
    """Collision rates of every cell, for the observed study ``(1,)`` or its resamples
    ``(B,)``: ``rate(M=..., Z=..., unc=...)`` pools the named cells (all when not named)."""

    def __init__(self, collisions: np.ndarray, episodes: np.ndarray, ms: list[int],
                 zs: list[int], uncs: list[tuple[float, float]]) -> None:
        self.collisions = collisions  # (B, M, Z, U)
        self.episodes = episodes  # (B, M, Z, U)
        self.ms, self.zs, self.uncs = ms, zs, uncs

    def has(self, M=None, Z=None, unc=None) -> bool:
        """Whether the study has every named cell."""
        return (all(m in self.ms for m in M or []) and all(z in self.zs for z in Z or [])
                and all(u in self.uncs for u in unc or []))

    def rate(self, M=None, Z=None, unc=None) -> np.ndarray:
        im = [self.ms.index(m) for m in M] if M else slice(None)
        iz = [self.zs.index(z) for z in Z] if Z else slice(None)
        iu = [self.uncs.index(u) for u in unc] if unc else slice(None)

        def pooled(a: np.ndarray) -> np.ndarray:
            return a[:, im][:, :, iz][:, :, :, iu].sum(axis=(1, 2, 3))

        with np.errstate(divide="ignore", invalid="ignore"):
            return pooled(self.collisions) / pooled(self.episodes)


def worse_by(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The paper's "a is worse than b by": ``(a - b) / a`` [-], element-wise over the
    resamples ``(B,)`` of the two collision rates (or counts of the same episodes)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return (a - b) / a


@dataclass(frozen=True)
class Claim:
    """One of the paper's findings, and the statistic of this study that tests it."""

    text: str
    paper: str  # the paper's figure, as it states it
    figure: float | None  # that figure as a number, or None for a direction (> 0)
    needs: dict  # the cells the statistic reads: {"M": [...], "Z": [...], "unc": [...]}
    statistic: Callable[[Rates], np.ndarray]


@dataclass(frozen=True)
class Finding:
    """A claim tested: this study's ``estimate`` and its interval ``[low, high]``, as
    fractions [-] (0.45 is 45 %), and the verdict."""

    claim: str
    paper: str
    estimate: float
    low: float
    high: float
    verdict: str  # agrees, differs (here higher / lower), contradicts, inconclusive

    def figure(self) -> str:
        """This study's figure and its interval, in per cent ("-" where undefined)."""
        if not (np.isfinite(self.estimate) and np.isfinite(self.low)
                and np.isfinite(self.high)):
            return "-"
        return f"{100 * self.estimate:.0f} % [{100 * self.low:.0f}, {100 * self.high:.0f}]"


def claims(uncs: list[tuple[float, float]]) -> list[Claim]:
    """The paper's claims, given the study's uncertainty pairs ``uncs`` (position [m],
    velocity [m/s]). Each claim's statistic maps ``Rates`` of B resamples to ``(B,)``."""
    zero = [u for u in uncs if u == (0.0, 0.0)]
    some = [u for u in uncs if u != (0.0, 0.0)]
    pos_only = [u for u in uncs if u[0] > 0 and u[1] == 0]
    vel_only = [u for u in uncs if u[0] == 0 and u[1] > 0]
    dense = [16, 32]

    def m_vs(a: int, b: int, zs=None) -> Callable[[Rates], np.ndarray]:
        return lambda r: worse_by(r.rate(M=[a], Z=zs), r.rate(M=[b], Z=zs))

    def reduction(r: Rates, cells: list) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return 1 - r.rate(unc=cells) / r.rate(unc=zero)

    out = [
        Claim("re-planning twice per footstep (M = 4) reduces collisions against once (M = 8)",
              "significantly", None, {"M": [4, 8]}, m_vs(8, 4)),
        Claim("re-planning 8 times per footstep (M = 1) reduces collisions against once "
              "(M = 8)", "significantly", None, {"M": [1, 8]}, m_vs(8, 1)),
        Claim("Z = 8: M = 8 worse than M = 4 by", "77 %", 0.77, {"M": [4, 8], "Z": [8]},
              m_vs(8, 4, [8])),
        Claim("Z = 8: M = 4 worse than M = 1 by", "38 %", 0.38, {"M": [1, 4], "Z": [8]},
              m_vs(4, 1, [8])),
        Claim("Z = 16 and 32: M = 8 worse than M = 4 by", "53 %", 0.53,
              {"M": [4, 8], "Z": dense}, m_vs(8, 4, dense)),
        Claim("Z = 16 and 32: M = 4 worse than M = 1 by", "20 %", 0.20,
              {"M": [1, 4], "Z": dense}, m_vs(4, 1, dense)),
    ]
    if zero and some:
        out.append(Claim("collisions decrease in the presence of uncertainty (relative "
                         "decrease of the rate)", "a decrease", None, {"unc": zero + some},
                         lambda r: reduction(r, some)))
    if zero and pos_only and vel_only:
        out.append(Claim("velocity uncertainty has a higher impact than position "
                         "uncertainty (its decrease minus position's)", "higher", None,
                         {"unc": zero + pos_only + vel_only},
                         lambda r: reduction(r, vel_only) - reduction(r, pos_only)))
    return out


def rates_of(rows: list[dict], rng: np.random.Generator | None,
             resamples: int = BOOTSTRAP_RESAMPLES) -> Rates:
    """The observed rates (``rng`` None) or ``resamples`` bootstrap resamples over the
    crowds, drawn from ``rng``. ``rows``: the study's episodes, each with ``M``, ``Z``,
    ``seed``, ``pos_unc`` [m], ``vel_unc`` [m/s] and ``collided``."""
    ms = sorted({r["M"] for r in rows})
    zs = sorted({r["Z"] for r in rows})
    uncs = sorted({(float(r["pos_unc"]), float(r["vel_unc"])) for r in rows})
    seeds = sorted({r["seed"] for r in rows})
    s_index = {s: i for i, s in enumerate(seeds)}
    shape = (len(seeds), len(ms), len(zs), len(uncs))
    collisions, episodes = np.zeros(shape), np.zeros(shape)
    for r in rows:
        at = (s_index[r["seed"]], ms.index(r["M"]), zs.index(r["Z"]),
              uncs.index((float(r["pos_unc"]), float(r["vel_unc"]))))
        episodes[at] += 1
        collisions[at] += bool(r["collided"])
    if rng is None:
        weights = np.ones((1, len(seeds)))
    else:
        weights = rng.multinomial(len(seeds), np.full(len(seeds), 1 / len(seeds)),
                                  size=resamples).astype(float)
    flat = (len(seeds), -1)
    c = (weights @ collisions.reshape(flat)).reshape(-1, *shape[1:])
    e = (weights @ episodes.reshape(flat)).reshape(-1, *shape[1:])
    return Rates(c, e, ms, zs, uncs)


def _verdict(claim: Claim, low: float, high: float) -> str:
    if not (np.isfinite(low) and np.isfinite(high)):
        return "undefined (no collisions to compare)"
    if claim.figure is not None:
        if low <= claim.figure <= high:
            return "agrees"
        return "differs: here lower" if high < claim.figure else "differs: here higher"
    if low > 0:
        return "agrees"
    return "contradicts" if high < 0 else "inconclusive"


def findings(rows: list[dict], seed: int = 0,
             resamples: int = BOOTSTRAP_RESAMPLES) -> list[Finding]:
    """Every claim the study's cells can test, with its 95 % percentile interval from
    ``resamples`` bootstrap resamples of the crowds drawn with ``seed``."""
    if not rows:
        return []
    observed = rates_of(rows, None)
    boot = rates_of(rows, np.random.default_rng(seed), resamples)
    out = []
    for claim in claims(observed.uncs):
        if not observed.has(**claim.needs):
            continue
        estimate = float(claim.statistic(observed)[0])
        values = claim.statistic(boot)
        defined = values[np.isfinite(values)]
        low, high = ((float(np.quantile(defined, 0.025)), float(np.quantile(defined, 0.975)))
                     if len(defined) >= 0.95 * len(values) else (math.nan, math.nan))
        out.append(Finding(claim.text, claim.paper, estimate, low, high,
                           _verdict(claim, low, high)))
    return out


def findings_lines(found: list[Finding]) -> list[str]:
    """The findings table in Markdown (no lines when no claim could be tested)."""
    if not found:
        return []
    lines = ["### The paper's findings", "",
             f"This study's figure with its 95 % interval from {BOOTSTRAP_RESAMPLES} bootstrap "
             "resamples of the crowds (every episode of a drawn crowd kept, so that paired "
             "episodes stay paired). \"Worse by\" is (a - b) / a over the collision counts.",
             "", "| the paper's claim | paper | here [95 % interval] | verdict |",
             "| --- | --- | --- | --- |"]
    for f in found:
        lines.append(f"| {f.claim} | {f.paper} | {f.figure()} | {f.verdict} |")
    return [*lines, ""]
