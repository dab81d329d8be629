"""Progress of a batch of episodes: a live line on a terminal, else log records."""

from __future__ import annotations

import logging
import sys
import time

log = logging.getLogger("crowdwalk.progress")


class Progress:
    """Episodes done, rate and ETA, shown when the ``crowdwalk.progress`` logger is enabled
    for INFO and not ``quiet``: redrawn in place on a terminal ``stream``, else an INFO
    record every ``every_s`` seconds and at the end. ``skipped`` episodes (already in the
    store) count as done but not in the rate, which is that of the episodes run now."""

    def __init__(self, total: int, skipped: int = 0, quiet: bool = False,
                 every_s: float = 5.0, stream=None) -> None:
        self.total, self.every_s = total, every_s
        self.quiet = quiet or not log.isEnabledFor(logging.INFO)
        self.skipped = skipped
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = self.last = time.monotonic()
        self.ran = 0
        self.failed = 0

    @property
    def done(self) -> int:
        return self.skipped + self.ran

    def update(self, ran: int = 1, failed: int = 0) -> None:
        self.ran += ran
        self.failed += failed
        now = time.monotonic()
        if self.quiet:
            return
        if self.tty or now - self.last >= self.every_s or self.done == self.total:
            self.last = now
            if self.tty:
                end = "\r" if self.done < self.total else "\n"
                self.stream.write(self.line(now) + end)
                self.stream.flush()
            else:
                log.info("%s", self.line(now))

    def line(self, now: float) -> str:
        elapsed = max(now - self.start, 1e-9)
        rate = self.ran / elapsed
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "-"
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        bar = "#" * filled + "-" * (width - filled)
        failed = f", {self.failed} failed" if self.failed else ""
        skipped = f" ({self.skipped} already done)" if self.skipped else ""
        return (f"[{bar}] {self.done}/{self.total} episodes{skipped}{failed}, "
                f"{rate:.1f}/s, ETA {eta}")
