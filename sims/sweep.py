"""Sweeps: many episodes over a grid, on any ``concurrent.futures.Executor``, into the store.

The driver alone writes the database; workers only compute. Episodes are sent in small
batches (fewer round trips), and each result is committed as soon as it arrives, so a sweep
interrupted at any point (Ctrl-C, SIGKILL, a crash) resumes where it stopped: finished
episodes are skipped, failed ones retried, none duplicated (the primary key is the
episode's configuration hash).
"""

from __future__ import annotations

import itertools
import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path

import planner
from sims.episode import EpisodeConfig, run_episode
from sims.store import Store, done_row, episode_id, failed_row

#: Grids as data. ``crowds`` seeds 0..crowds-1 are shared by every M and uncertainty.
PRESETS: dict[str, dict] = {
    "paper": {"M": [1, 4, 8], "Z": [8, 16, 32], "pos_unc": [0.0, 0.15, 0.30],
              "vel_unc": [0.0, 0.05, 0.10], "phase": [0], "crowds": 100},
    "smoke": {"M": [1, 8], "Z": [8, 32], "pos_unc": [0.0, 0.3], "vel_unc": [0.0],
              "phase": [0], "crowds": 2},
}


@dataclass(frozen=True)
class Grid:
    M: Sequence[int]
    Z: Sequence[int]
    pos_unc: Sequence[float]
    vel_unc: Sequence[float]
    phase: Sequence[int]
    crowds: int
    duration: float = 20.0
    profile: str = "paper"

    def __post_init__(self) -> None:
        if self.crowds < 1:
            raise ValueError(f"crowds: expected an integer >= 1, received {self.crowds!r}")
        for name in ("M", "Z", "pos_unc", "vel_unc", "phase"):
            if not getattr(self, name):
                raise ValueError(f"{name}: expected a non-empty list")
        self.configs()  # every combination validated once, here

    def configs(self) -> list[EpisodeConfig]:
        """Every episode, seeds innermost-but-one so that early results span the grid."""
        return [
            EpisodeConfig(M=m, Z=z, seed=seed, pos_unc=p, vel_unc=v, phase=ph,
                          duration=self.duration, profile=self.profile)
            for seed, m, z, p, v, ph in itertools.product(
                range(self.crowds), self.M, self.Z, self.pos_unc, self.vel_unc, self.phase)
        ]


def grid_from_preset(name: str, **overrides) -> Grid:
    try:
        values = dict(PRESETS[name])
    except KeyError:
        raise ValueError(f"preset: expected one of {sorted(PRESETS)}, received {name!r}") from None
    values.update({k: v for k, v in overrides.items() if v is not None})
    return Grid(**values)


def _config_key(config: EpisodeConfig) -> str:
    return config.to_json()


def run_batch(configs: list[dict]) -> list[dict]:
    """Worker side: run episodes given as dicts of ``EpisodeConfig`` fields; never raises.

    A payload may carry ``rerun_every`` K, ``index`` and ``recordings_dir``: every K-th
    episode, and every one that collided, is then recorded to ``recordings_dir/ID.rrd``.
    """
    out = []
    for payload in configs:
        fields = {k: v for k, v in payload.items()
                  if k not in ("rerun_every", "index", "recordings_dir")}
        config = EpisodeConfig(**fields)
        cj = config.to_json()
        eid = episode_id(cj)
        try:
            every = payload.get("rerun_every")
            recorder = None
            if every:
                from sims.recording import EpisodeRecorder

                recorder = EpisodeRecorder()
            result = run_episode(config, observer=recorder)
            summary = result.summary
            if every and (payload["index"] % every == 0 or summary["collided"]):
                from sims.recording import write

                path = Path(payload["recordings_dir"]) / f"{eid}.rrd"
                path.parent.mkdir(parents=True, exist_ok=True)
                write(path, result, recorder, None, config.settings.sample_s,
                      config.settings.perception_range_m)
                summary = {**summary, "recording": str(path)}
            region = json.dumps(asdict(planner.profile(config.profile).step_region),
                                sort_keys=True)
            out.append(done_row(eid, summary, cj, region))
        except Exception as e:  # one failing episode must not stop the sweep
            scenario = {k: fields[k] for k in ("M", "Z", "seed", "pos_unc", "vel_unc", "phase",
                                               "profile", "duration")}
            tb = traceback.format_exc(limit=3)
            out.append(failed_row(eid, scenario, f"{type(e).__name__}: {e}\n{tb}", cj))
    return out


def _fields(config: EpisodeConfig) -> dict:
    return {k: getattr(config, k) for k in ("M", "Z", "seed", "pos_unc", "vel_unc", "duration",
                                            "phase", "profile")}


class Progress:
    """Episodes done, rate and ETA on stderr: a live line on a terminal, else a line every
    ``every_s`` seconds; nothing when quiet."""

    def __init__(self, total: int, quiet: bool = False, every_s: float = 5.0,
                 stream=None) -> None:
        self.total, self.quiet, self.every_s = total, quiet, every_s
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = self.last = time.monotonic()
        self.done = 0
        self.failed = 0

    def update(self, done: int = 1, failed: int = 0) -> None:
        self.done += done
        self.failed += failed
        now = time.monotonic()
        if self.quiet:
            return
        if self.tty or now - self.last >= self.every_s or self.done == self.total:
            self.last = now
            self._print(now, end="\r" if self.tty and self.done < self.total else "\n")

    def _print(self, now: float, end: str) -> None:
        elapsed = max(now - self.start, 1e-9)
        rate = self.done / elapsed
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        bar = "#" * filled + "-" * (width - filled)
        failed = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"[{bar}] {self.done}/{self.total} episodes{failed}, "
                          f"{rate:.1f}/s, ETA {eta:.0f} s{end}")
        self.stream.flush()


def local_executor(workers: int | None) -> Executor:
    """A process pool with the spawn context (no fork of a threaded parent)."""
    return ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1,
                               mp_context=get_context("spawn"))


def run_jobs(jobs: list[tuple[str, dict]], store: Store, worker: Callable[[list[dict]], list[dict]],
             executor_factory: Callable[[], Executor], batch_size: int = 8,
             quiet: bool = False) -> dict:
    """Run the jobs ``(row id, payload)`` not yet done in ``store`` with ``worker`` (a
    module-level function from a batch of payloads to rows), committing rows as they come."""
    start = time.monotonic()
    finished = store.finished_ids()
    todo = [payload for jid, payload in jobs if jid not in finished]
    progress = Progress(len(jobs), quiet=quiet)
    progress.done = len(jobs) - len(todo)
    batches = [todo[i:i + batch_size] for i in range(0, len(todo), batch_size)]
    failed = 0
    if batches:
        with executor_factory() as executor:
            futures: list[Future] = [executor.submit(worker, b) for b in batches]
            try:
                for fut in as_completed(futures):
                    rows = fut.result()
                    for row in rows:
                        store.write(row)
                    n_failed = sum(r["status"] == "failed" for r in rows)
                    failed += n_failed
                    progress.update(len(rows), n_failed)
            except BaseException:
                for fut in futures:
                    fut.cancel()
                raise
    return {"total": len(jobs), "ran": len(todo), "failed": failed,
            "skipped": len(jobs) - len(todo), "wall_s": time.monotonic() - start,
            "rows": store.count()}


def run_sweep(grid_configs: list[EpisodeConfig], db: str | Path,
              executor_factory: Callable[[], Executor], batch_size: int = 8,
              quiet: bool = False, rerun_every: int | None = None,
              recordings_dir: str | Path = "logs/recordings") -> dict:
    """Run every episode not yet done in ``db``; returns counts."""
    extra = ({"rerun_every": rerun_every, "recordings_dir": str(recordings_dir)}
             if rerun_every else {})
    jobs = [(episode_id(_config_key(c)), {**_fields(c), **extra, "index": i} if extra
             else _fields(c)) for i, c in enumerate(grid_configs)]
    with Store(db) as store:
        return run_jobs(jobs, store, run_batch, executor_factory, batch_size, quiet)
