"""Thin ``concurrent.futures.Executor`` adapters for the sweep: local processes and Ray.

Each backend only has to run ``fn(*args)`` somewhere and hand back a ``Future``; gathering,
writing and resuming stay in ``crowdwalk.sims.study.jobs``.
"""

from __future__ import annotations

import os
import signal
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from multiprocessing import get_context

from crowdwalk.sims.output.files import remove_pending

INSTALL_CLUSTER = "pip install 'crowdwalk[cluster]'"


def _worker_signals() -> None:
    """In a local worker: Ctrl-C is the driver's to handle (the terminal sends it to the
    whole process group), and SIGTERM, which the driver sends to stop its workers, removes
    the temporary file of a recording being written and ends the process at once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _end_worker)


def _end_worker(signum, frame) -> None:
    remove_pending()
    os._exit(128 + signum)


class LocalExecutor(ProcessPoolExecutor):
    """A process pool with the spawn context (no fork of a threaded parent) whose workers
    leave interrupts to the driver, and which the driver can stop at once."""

    def __init__(self, workers: int | None) -> None:
        super().__init__(max_workers=workers or os.cpu_count() or 1,
                         mp_context=get_context("spawn"), initializer=_worker_signals)

    def terminate_workers(self) -> None:
        """SIGTERM to every worker: their running batches are abandoned (re-run later).

        The workers are those of the pool's own table (``ProcessPoolExecutor._processes``);
        the pool then fails the batches not yet returned."""
        for process in list((self._processes or {}).values()):
            if process.is_alive():
                process.terminate()


def local_executor(workers: int | None) -> Executor:
    """The local backend: ``LocalExecutor``."""
    return LocalExecutor(workers)


class RayExecutor(Executor):
    """Runs tasks as Ray tasks; ``ObjectRef.future()`` is already a concurrent Future.

    With no ``address`` it starts a local Ray (files under ``$RAY_TMPDIR``, default /tmp)
    and stops it on shutdown; with an address it joins that cluster and leaves it running.
    Workers must be able to import ``crowdwalk`` (install it on every node, or pass a
    ``runtime_env``).
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None,
                 runtime_env: dict | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ValueError(f"--backend ray: Ray is not installed; {INSTALL_CLUSTER}") from None
        self._ray = ray
        self._owns = not ray.is_initialized()
        if self._owns:
            kwargs = {"include_dashboard": False, "log_to_driver": False,
                      "runtime_env": runtime_env}
            if address:
                ray.init(address=address, **kwargs)
            else:
                ray.init(num_cpus=num_cpus or os.cpu_count(), **kwargs)
        self._remote: dict = {}

    def submit(self, fn, /, *args, **kwargs) -> Future:
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._remote[fn] = self._ray.remote(fn)
        return remote.remote(*args, **kwargs).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()


def executor_factory(backend: str, workers: int | None, address: str | None):
    """A zero-argument factory for the named backend (validated now, opened later)."""
    if backend == "local":
        if workers is not None and workers < 1:
            raise ValueError(f"--workers: expected an integer >= 1, received {workers!r}")
        return lambda: local_executor(workers)
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError(f"--backend ray: Ray is not installed; {INSTALL_CLUSTER}") from None
        return lambda: RayExecutor(address, num_cpus=workers)
    raise ValueError(f"--backend: expected one of ['local', 'ray'], received {backend!r}")
