"""Running a list of jobs on an executor into a store, resumably.

The driver alone writes the database; workers only compute. Jobs are sent in small batches
(fewer round trips), and each result is committed as soon as it arrives, so a run interrupted
at any point (Ctrl-C, SIGKILL, a crash) resumes where it stopped: finished jobs are skipped,
failed ones retried, none duplicated (the primary key is the job's id). When the driver is
interrupted, the batches not yet returned are dropped (the workers of a local pool stopped,
other executors' futures cancelled): their episodes are run by the next run.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass

from crowdwalk.sims.study.progress import Progress
from crowdwalk.sims.study.store import Store

log = logging.getLogger("crowdwalk.study")


@dataclass(frozen=True)
class RunCounts:
    """What a run did."""

    total: int  # jobs asked for
    ran: int  # run now
    failed: int  # of those, failed (retried by the next run)
    skipped: int  # already done in the store
    wall_s: float
    rows: int  # rows in the store's table afterwards
    failed_ids: tuple[str, ...] = ()


def run_jobs(jobs: list[tuple[str, dict]], store: Store, worker: Callable[[list[dict]], list[dict]],
             executor_factory: Callable[[], Executor], batch_size: int = 8,
             quiet: bool = False) -> RunCounts:
    """Run the jobs ``(row id, payload)`` not yet done in ``store`` with ``worker`` (a
    module-level function from a batch of payloads to rows), committing rows as they come."""
    start = time.monotonic()
    finished = store.finished_ids()
    todo = [payload for jid, payload in jobs if jid not in finished]
    progress = Progress(len(jobs), skipped=len(jobs) - len(todo), quiet=quiet)
    batches = [todo[i:i + batch_size] for i in range(0, len(todo), batch_size)]
    log.debug("%d jobs: %d already done, %d to run in %d batches", len(jobs),
              len(jobs) - len(todo), len(todo), len(batches))
    failed: list[str] = []
    if batches:
        with executor_factory() as executor:
            futures: list[Future] = []
            try:
                for b in batches:
                    futures.append(executor.submit(worker, b))
                for fut in as_completed(futures):
                    rows = fut.result()
                    for row in rows:
                        store.write(row)
                    bad = [r for r in rows if r["status"] == "failed"]
                    for r in bad:
                        log.debug("episode %s failed: %s", r["episode_id"], r["error"])
                    failed += [r["episode_id"] for r in bad]
                    progress.update(len(rows), len(bad))
            except BaseException:
                stop = getattr(executor, "terminate_workers", None)
                if stop is not None:
                    # The pool fails the batches left by itself once its workers are gone
                    # (cancelling them as well makes Python 3.11's pool raise in its thread).
                    stop()
                else:
                    for fut in futures:
                        fut.cancel()
                raise
    return RunCounts(total=len(jobs), ran=len(todo), failed=len(failed),
                     skipped=len(jobs) - len(todo), wall_s=time.monotonic() - start,
                     rows=store.count(), failed_ids=tuple(failed))
