"""Output files written atomically: a reader never sees a half-written file, and a write cut
short (an exception, Ctrl-C, SIGTERM) leaves no temporary file behind."""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
from pathlib import Path

import numpy as np

#: Temporary files being written by this process (removed by ``remove_pending``).
_PENDING: set[str] = set()
#: The signals held while a temporary file is created and registered.
_HELD = {signal.SIGINT, signal.SIGTERM}


def check_writable(path: str | os.PathLike, option: str) -> Path:
    """Raise ``ValueError`` naming ``option`` unless a file can be created at ``path``."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ValueError(f"{option}: expected a file path, received the directory {str(p)!r}")
    if not parent.is_dir():
        raise ValueError(f"{option}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"{option}: directory {str(parent)!r} is not writable")
    return p


def _hold_signals():
    if hasattr(signal, "pthread_sigmask"):
        return signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    return None


def _release_signals(previous) -> None:
    if previous is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ""):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    SIGINT and SIGTERM are held from the creation of the temporary file until the cleanup
    below is in force, so a signal handler that raises (the command line's do) always finds
    the file registered and removes it on the way out.
    """
    p = Path(path)
    held = _hold_signals()
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=suffix, dir=p.parent or ".")
        _PENDING.add(tmp)
        os.close(fd)
    except BaseException:
        _release_signals(held)
        raise
    try:
        _release_signals(held)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as an ordinary new file, not mkstemp's 0600
        yield Path(tmp)
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    finally:
        _PENDING.discard(tmp)


def remove_pending() -> None:
    """Remove the temporary files this process is writing: for a signal handler that ends
    the process at once (``os._exit``), without unwinding the writers."""
    for tmp in list(_PENDING):
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _PENDING.discard(tmp)


def write_npz(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` into ``path``, atomically."""
    with atomic_path(path, suffix=".npz") as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
