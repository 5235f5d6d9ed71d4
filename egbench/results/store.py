"""Results store: SQLite in the output directory, one row per finished trial, committed atomically.

Schema history:
  1 — trials (coordinates, outcome, spec and payload JSON), meta key/value, schema_version.
"""

from __future__ import annotations

import datetime
import json
import os
import sqlite3
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from egbench.errors import StoreError
from egbench.trial.types import RERUN_FAILURES, TrialResult, TrialSpec

SCHEMA_VERSION = 1
RESULT_VERSION = 1
FILENAME = "results.sqlite"

_DDL = """
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
    trial_id TEXT PRIMARY KEY,
    suite TEXT NOT NULL,
    simulator TEXT NOT NULL,
    gripper TEXT NOT NULL,
    arm TEXT NOT NULL,
    generator TEXT NOT NULL,
    ik_solver TEXT NOT NULL,
    object_set TEXT NOT NULL,
    object_name TEXT NOT NULL,
    trial_index INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    success INTEGER NOT NULL,
    failure TEXT,
    gqs REAL,
    ik_error_mm REAL,
    recording TEXT,
    spec_json TEXT NOT NULL,
    payload_json TEXT NOT NULL,
    result_version INTEGER NOT NULL,
    finished_at TEXT NOT NULL
);
"""

COLUMNS = (
    "trial_id",
    "suite",
    "simulator",
    "gripper",
    "arm",
    "generator",
    "ik_solver",
    "object_set",
    "object_name",
    "trial_index",
    "seed",
    "success",
    "failure",
    "gqs",
    "ik_error_mm",
    "recording",
    "spec_json",
    "payload_json",
    "result_version",
    "finished_at",
)


TABLES = ("schema_version", "meta", "trials")


def move_aside(directory: Path) -> Path | None:
    """For ``egbench run --fresh``: an output directory that holds a store is renamed to ``<name>.old-<UTC time>``
    beside it (nothing is deleted) and the path returned; None when there was nothing to move."""
    directory = Path(directory)
    if not (directory / FILENAME).exists():
        return None
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
    target = directory.with_name(f"{directory.name}.old-{stamp}")
    n = 1
    while target.exists():
        n += 1
        target = directory.with_name(f"{directory.name}.old-{stamp}-{n}")
    try:
        directory.rename(target)
    except OSError as exc:
        raise StoreError(f"{directory}: cannot move the previous results aside to {target} ({exc.strerror})") from exc
    return target


class ResultStore:
    """One writer (the parent process); readers may open the same file at any time (WAL).

    ``create=False`` opens an existing store to read it, in SQLite's read-only mode: nothing is written, and a file
    that is not an egbench store (empty, another program's database, damaged) is refused with one line.
    """

    def __init__(self, directory: Path, create: bool = True):
        self.path = Path(directory) / FILENAME
        self.read_only = not create
        if self.read_only and not self.path.is_file():
            raise StoreError(f"{directory}: no results store ({FILENAME}); run a suite into it first")
        if self.read_only and self.path.stat().st_size == 0:
            raise StoreError(f"{self.path}: an empty file, not an egbench results store (a run stopped as it began?)")
        if not self.read_only:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise StoreError(f"{self.path.parent}: cannot create the output directory ({exc.strerror})") from exc
            if not os.access(self.path.parent, os.W_OK) or (self.path.exists() and not os.access(self.path, os.W_OK)):
                raise StoreError(f"{self.path}: cannot write the results store here (read-only); pick another --out")
        self._db = self._connect("ro" if self.read_only else None)
        try:
            try:
                self._check()
            except sqlite3.OperationalError as exc:
                # A WAL store in a folder this process cannot write (a read-only mount): SQLite cannot make the
                # shared-memory file a reader needs; nobody can be writing there, so read the file as it is.
                if not (self.read_only and "unable to open" in str(exc) and not os.access(self.path.parent, os.W_OK)):
                    raise
                self._db.close()
                self._db = self._connect("ro&immutable=1")
                self._check()
            if not self.read_only:
                self._open()
        except sqlite3.Error as exc:
            self._db.close()
            if not self.read_only and "readonly" in str(exc):
                raise StoreError(f"{self.path}: cannot write the results store ({exc})") from exc
            raise StoreError(f"{self.path}: not a readable egbench results store ({exc})") from exc
        except StoreError:
            self._db.close()
            raise

    def _connect(self, mode: str | None) -> sqlite3.Connection:
        try:
            if mode is None:
                return sqlite3.connect(self.path, timeout=30)
            return sqlite3.connect(f"{self.path.resolve().as_uri()}?mode={mode}", uri=True, timeout=30)
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot open the results store ({exc})") from exc

    def _check(self) -> None:
        """Refuse a database that is not an egbench store, or is damaged, before reading or writing it."""
        tables = {row[0] for row in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if tables and not set(TABLES) <= tables:
            raise StoreError(
                f"{self.path}: not an egbench results store (an SQLite database with tables "
                f"{', '.join(sorted(tables))})" + ("" if self.read_only else "; pick another output directory")
            )
        if not tables and self.read_only:
            raise StoreError(f"{self.path}: not an egbench results store (an SQLite database without tables)")
        problems = [row[0] for row in self._db.execute("PRAGMA quick_check")]
        if problems != ["ok"]:
            raise StoreError(
                f"{self.path}: damaged results store ({problems[0]}); restore a copy or run into a new directory"
            )
        if tables:
            row = self._db.execute("SELECT version FROM schema_version").fetchone()
            if row is not None and row[0] != SCHEMA_VERSION:
                raise StoreError(f"{self.path}: results schema version {row[0]}, this egbench reads {SCHEMA_VERSION}")

    def _open(self) -> None:
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        with self._db:
            self._db.executescript(_DDL)
            if self._db.execute("SELECT version FROM schema_version").fetchone() is None:
                self._db.execute("INSERT INTO schema_version VALUES (?)", (SCHEMA_VERSION,))

    def set_meta(self, values: dict[str, Any]) -> None:
        with self._db:
            self._db.executemany(
                "INSERT INTO meta VALUES (?, ?) ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                [(k, json.dumps(v, sort_keys=True)) for k, v in values.items()],
            )

    def meta(self) -> dict[str, Any]:
        return {k: json.loads(v) for k, v in self._db.execute("SELECT key, value FROM meta")}

    def finished_ids(self) -> set[str]:
        """Trials with an outcome. Trials that ended in an error (a bug, a missing library, a broken folder) are
        not finished, nor are those that ran past a call budget (``RERUN_FAILURES``): the next run of the suite tries
        them again and replaces their row."""
        rerun = ", ".join(f"'{f}'" for f in RERUN_FAILURES)
        rows = self._db.execute(
            "SELECT trial_id FROM trials WHERE failure IS NULL OR "
            f"(failure NOT LIKE 'error:%' AND failure NOT IN ({rerun}))"
        )
        return {row[0] for row in rows}

    def finished_plugins(self) -> dict[str, dict[str, Any] | None]:
        """The finished trials (as ``finished_ids``) with the plugin fingerprints stored with each (None: a row
        written before egbench stored them)."""
        done = self.finished_ids()
        rows = self._db.execute("SELECT trial_id, json_extract(payload_json, '$.plugins') FROM trials")
        return {tid: (json.loads(fp) if fp else None) for tid, fp in rows if tid in done}

    def add(self, result: TrialResult) -> None:
        spec = result.spec
        row = (
            result.trial_id,
            spec.suite,
            spec.simulator,
            spec.gripper,
            spec.arm,
            spec.generator,
            spec.ik_solver,
            spec.object_set,
            spec.object_name,
            spec.trial_index,
            spec.seed,
            int(result.success),
            result.failure,
            result.gqs,
            result.ik_error_mm,
            result.recording,
            spec.canonical_json(),
            result.payload_json(),
            RESULT_VERSION,
            datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        )
        with self._db:  # one transaction per trial: a crash loses at most the trial in flight
            self._db.execute(
                f"INSERT OR REPLACE INTO trials ({', '.join(COLUMNS)}) VALUES ({', '.join('?' * len(COLUMNS))})", row
            )

    def rows(self) -> Iterator[dict[str, Any]]:
        try:
            cursor = self._db.execute(f"SELECT {', '.join(COLUMNS)} FROM trials ORDER BY trial_id")
            for values in cursor:
                yield dict(zip(COLUMNS, values, strict=True))
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: cannot read the results store ({exc})") from exc

    def spec(self, trial_id: str) -> TrialSpec:
        row = self._db.execute("SELECT spec_json FROM trials WHERE trial_id = ?", (trial_id,)).fetchone()
        if row is None:
            raise StoreError(f"{self.path}: no trial {trial_id!r}")
        return TrialSpec.from_json(row[0])

    def close(self) -> None:
        self._db.close()
