"""The results store: one SQLite database, one row per episode.

Table ``episodes``: primary key ``episode_id`` (a hash of the episode's full configuration
and seed), a column per field of the episode summary, plus ``status`` (``done`` or
``failed``), ``error`` and ``finished_at``. Each row is committed on its own transaction
(WAL journal), so a sweep killed at any instant keeps every finished episode and no half-row.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import time
from collections.abc import Iterable
from pathlib import Path

#: Summary fields and their SQLite types (INTERFACES.md); new fields may be added, never renamed.
SUMMARY_COLUMNS: dict[str, str] = {
    "M": "INTEGER", "Z": "INTEGER", "seed": "INTEGER", "pos_unc": "REAL", "vel_unc": "REAL",
    "phase": "INTEGER", "profile": "TEXT", "duration": "REAL", "collided": "INTEGER",
    "collision_time": "REAL", "at_rest_at_collision": "INTEGER", "speed_at_collision": "REAL",
    "min_distance": "REAL", "distance_travelled": "REAL", "replans": "INTEGER",
    "infeasible_replans": "INTEGER", "fallback_samples": "INTEGER", "qp_solves": "INTEGER",
    "newton_iterations_mean": "REAL", "replan_ms_median": "REAL", "replan_ms_max": "REAL",
    "wall_s": "REAL", "version": "TEXT",
}
EXTRA_COLUMNS: dict[str, str] = {
    "status": "TEXT NOT NULL", "error": "TEXT", "finished_at": "REAL", "config": "TEXT",
    "step_region": "TEXT", "recording": "TEXT",
}


def episode_id(config_json: str) -> str:
    """Stable identifier of an episode: SHA-256 of its full configuration (seed included)."""
    return hashlib.sha256(config_json.encode()).hexdigest()[:20]


class Store:
    """An SQLite results database opened for one writer (the sweep's driver)."""

    def __init__(self, path: str | Path, table: str = "episodes",
                 columns: dict[str, str] | None = None) -> None:
        self.path = Path(path)
        self.table = table
        self.columns = {**(columns or SUMMARY_COLUMNS), **EXTRA_COLUMNS}
        self.db = sqlite3.connect(self.path, timeout=30)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        cols = ", ".join(f'"{k}" {v}' for k, v in self.columns.items())
        self.db.execute(f'CREATE TABLE IF NOT EXISTS "{table}" '
                        f"(episode_id TEXT PRIMARY KEY, {cols})")
        present = {r[1] for r in self.db.execute(f'PRAGMA table_info("{table}")')}
        for k, v in self.columns.items():  # fields added since the database was created
            if k not in present:
                self.db.execute(f'ALTER TABLE "{table}" ADD COLUMN "{k}" {v.split()[0]}')
        self.db.commit()

    def finished_ids(self) -> set[str]:
        """Episodes already done (failed ones are retried by a resumed sweep)."""
        rows = self.db.execute(f'SELECT episode_id FROM "{self.table}" WHERE status = ?',
                               ("done",))
        return {r[0] for r in rows}

    def write(self, row: dict) -> None:
        """Insert or replace one episode's row, in its own transaction."""
        names = ["episode_id", *[k for k in self.columns if k in row]]
        values = [row["episode_id"], *[_sql(row[k]) for k in names[1:]]]
        marks = ", ".join("?" for _ in names)
        cols = ", ".join(f'"{n}"' for n in names)
        with self.db:
            self.db.execute(f'INSERT OR REPLACE INTO "{self.table}" ({cols}) VALUES ({marks})',
                            values)

    def rows(self, status: str | None = "done") -> list[dict]:
        cur = self.db.execute(f'SELECT * FROM "{self.table}"'
                              + (" WHERE status = ?" if status else ""),
                              (status,) if status else ())
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur]

    def count(self) -> int:
        return self.db.execute(f'SELECT COUNT(*) FROM "{self.table}"').fetchone()[0]

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _sql(value):
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return value


def done_row(eid: str, summary: dict, config_json: str, step_region: str) -> dict:
    return {"episode_id": eid, **summary, "status": "done", "error": None,
            "finished_at": time.time(), "config": config_json, "step_region": step_region}


def failed_row(eid: str, scenario: dict, error: str, config_json: str) -> dict:
    return {"episode_id": eid, **scenario, "status": "failed", "error": error,
            "finished_at": time.time(), "config": config_json}


def tables(path: str | Path) -> Iterable[str]:
    db = sqlite3.connect(path)
    try:
        return [r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")]
    finally:
        db.close()
