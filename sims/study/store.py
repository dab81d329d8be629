"""The results store: one SQLite database, one row per episode.

Table ``episodes`` (a study) and ``fullbody`` (its full-body validation): primary key
``episode_id`` (a hash of the episode's full configuration and seed), a column per field of
the episode's summary (``EpisodeSummary.columns``), plus ``status`` (``done`` or ``failed``),
``error``, ``finished_at``, ``config`` (the configuration as JSON), ``step_region`` and
``recording``. Each row is committed on its own transaction (WAL journal), so a sweep killed
at any instant keeps every finished episode and no half-row.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import time
from pathlib import Path

EXTRA_COLUMNS: dict[str, str] = {
    "status": "TEXT NOT NULL", "error": "TEXT", "finished_at": "REAL", "config": "TEXT",
    "step_region": "TEXT", "recording": "TEXT",
}


def episode_id(config_json: str) -> str:
    """Stable identifier of an episode: SHA-256 of its full configuration (seed included)."""
    return hashlib.sha256(config_json.encode()).hexdigest()[:20]


class StoreError(ValueError):
    """The database cannot be used: one line naming the file and what is wrong."""


class Store:
    """An SQLite results database: opened for one writer (the sweep's driver), or read-only.

    Every problem with the file (not a database, a directory, not writable, no such table
    when read-only) is a ``StoreError`` raised here, before any work is done.
    """

    def __init__(self, path: str | Path, columns: dict[str, str], table: str = "episodes",
                 readonly: bool = False) -> None:
        self.path = Path(path)
        self.table = table
        self.columns = {**columns, **EXTRA_COLUMNS}
        if self.path.is_dir():
            raise StoreError(f"--db: {str(path)!r} is a directory, expected a database file")
        if readonly and not self.path.is_file():
            raise StoreError(f"--db: no database at {str(path)!r}")
        try:
            if readonly:
                self.db = sqlite3.connect(f"{self.path.resolve().as_uri()}?mode=ro", uri=True)
                present = self._present()
                if not present:
                    raise StoreError(f"--db: {str(path)!r} has no table {table!r}")
            else:
                self.db = sqlite3.connect(self.path, timeout=30)
                self._create()
        except sqlite3.DatabaseError as e:
            raise StoreError(f"--db: {str(path)!r} is not a writable SQLite results database "
                             f"({e})" if not readonly else
                             f"--db: {str(path)!r} is not an SQLite results database ({e})"
                             ) from None

    def _present(self) -> set[str]:
        return {r[1] for r in self.db.execute(f'PRAGMA table_info("{self.table}")')}

    def _create(self) -> None:
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        cols = ", ".join(f'"{k}" {v}' for k, v in self.columns.items())
        self.db.execute(f'CREATE TABLE IF NOT EXISTS "{self.table}" '
                        f"(episode_id TEXT PRIMARY KEY, {cols})")
        present = self._present()
        for k, v in self.columns.items():  # fields added since the database was created
            if k not in present:
                self.db.execute(f'ALTER TABLE "{self.table}" ADD COLUMN "{k}" {v.split()[0]}')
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


def has_table(path: str | Path, table: str) -> bool:
    """Whether the database at ``path`` (opened read-only) has ``table``."""
    db = sqlite3.connect(f"{Path(path).resolve().as_uri()}?mode=ro", uri=True)
    try:
        return db.execute("SELECT 1 FROM sqlite_master WHERE type='table' AND name=?",
                          (table,)).fetchone() is not None
    finally:
        db.close()


def _sql(value):
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return value


def done_row(eid: str, summary: dict, config_json: str, step_region: str) -> dict:
    return {"episode_id": eid, **summary, "status": "done", "error": None,
            "finished_at": time.time(), "config": config_json, "step_region": step_region}


def failed_row(eid: str, scenario: dict, error: str, config_json: str) -> dict:
    return {"episode_id": eid, **scenario, "status": "failed", "error": error,
            "finished_at": time.time(), "config": config_json}
