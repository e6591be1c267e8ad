"""The sweep store: one SQLite file, one row per finished (scenario, controller) run.

A row is committed as soon as its run finishes, so a sweep killed at any moment (SIGKILL
included) loses at most the runs that were in flight; they have no row and run again on
the next invocation, while every committed run is skipped. The key is the resolved
scenario's hash and the controller: a case is identified by what is simulated, not by its
position in a file, so an edited sweep reuses every run it shares with an earlier one.

Table ``runs``: scenario_hash, controller, sweep, case_index, params (JSON), status
(``ok``, ``diverged`` or ``failed``), message, record (JSON: the fields of ``run --json``),
wall_s (the run's wall time in its worker), loop_s (the compiled loop's), worker
(host:pid), finished_at (UTC). SQLite's json_extract() reads the record's fields in SQL.
The journal is in WAL mode with synchronous=NORMAL: a commit survives the process being
killed (not a power failure of the machine).
"""

from __future__ import annotations

import json
import os
import sqlite3
import stat
import time
from pathlib import Path

from ..files import json_safe
from . import SweepError

FORMAT = "linmotor-sweep-store"
VERSION = "1"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    scenario_hash TEXT NOT NULL,
    controller    TEXT NOT NULL,
    sweep         TEXT,
    case_index    INTEGER,
    params        TEXT,
    status        TEXT NOT NULL,
    message       TEXT,
    record        TEXT,
    wall_s        REAL,
    loop_s        REAL,
    worker        TEXT,
    finished_at   TEXT,
    PRIMARY KEY (scenario_hash, controller)
);
"""

_COLUMNS = ("scenario_hash", "controller", "sweep", "case_index", "params", "status", "message", "record",
            "wall_s", "loop_s", "worker", "finished_at")


def _json(v) -> str:
    return json.dumps(json_safe(v), allow_nan=False)


def check_sqlite_path(path: str, option: str, what: str) -> None:
    """SweepError (option, path, reason) unless ``path`` is a writable SQLite file or can be made one;
    ``what`` says which SQLite file is accepted (a sweep store, an Optuna storage)."""
    label = f"{option} {path}"
    if path == "":
        raise SweepError(f"{option} '': is an empty path; accepted is an SQLite file path")
    p = Path(path)
    if p.is_dir():
        raise SweepError(f"{label}: is a directory, accepted is an SQLite file path")
    if p.exists() and not p.is_file():
        raise SweepError(f"{label}: is not a regular file (a device, FIFO or socket), accepted is an "
                         "SQLite file path")
    if p.exists():
        with open(p, "rb") as f:
            head = f.read(16)
        if head and head != b"SQLite format 3\x00":
            raise SweepError(f"{label}: is not an SQLite database (accepted is {what}, or a new file)")
        if not (p.stat().st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)) or not os.access(p, os.W_OK):
            raise SweepError(f"{label}: is read-only: accepted is a writable file (results are "
                             "committed run by run)")
    elif not p.parent.exists() and str(p.parent) not in ("", "."):
        raise SweepError(f"{label}: directory {p.parent} does not exist")
    if not os.access(p.parent if str(p.parent) else Path("."), os.W_OK):
        raise SweepError(f"{label}: directory {p.parent} is not writable (SQLite keeps its "
                         "journal beside the file)")


class Store:
    """A sweep store (``:memory:`` for a throw-away one)."""

    def __init__(self, path: str | Path, option: str = "--store"):
        self.path = str(path)
        label = f"{option} {self.path}"
        if self.path != ":memory:":
            check_sqlite_path(self.path, option, "a store written by linmotor sweep")
        try:
            self.db = sqlite3.connect(self.path, timeout=30.0)
            tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if tables and "meta" not in tables:
                raise SweepError(f"{label}: is an SQLite database but not a linmotor sweep store "
                                 f"(its tables: {', '.join(sorted(tables))})")
            if "meta" in tables:
                fmt = dict(self.db.execute("SELECT key, value FROM meta"))
                if fmt.get("format") != FORMAT:
                    raise SweepError(f"{label}: is an SQLite database but not a linmotor sweep store")
                if fmt.get("version") != VERSION:
                    raise SweepError(f"{label}: sweep store version {fmt.get('version')!r}: accepted is "
                                     f"version {VERSION}")
            if self.path != ":memory:":
                self.db.execute("PRAGMA journal_mode = WAL")
                self.db.execute("PRAGMA synchronous = NORMAL")
            with self.db:
                self.db.executescript(_SCHEMA)
                self.db.execute("INSERT OR IGNORE INTO meta VALUES ('format', ?), ('version', ?)",
                                (FORMAT, VERSION))
        except sqlite3.DatabaseError as exc:
            raise SweepError(f"{label}: cannot be used as a sweep store: {exc}") from None

    def close(self) -> None:
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- reading ----------------------------------------------------------------------
    def done(self) -> set:
        """Keys (scenario_hash, controller) of every finished run."""
        return set(self.db.execute("SELECT scenario_hash, controller FROM runs"))

    def rows(self, keys=None) -> dict:
        """Finished runs by key, as dicts (params and record decoded)."""
        cur = self.db.execute(f"SELECT {', '.join(_COLUMNS)} FROM runs")
        out = {}
        for r in cur:
            d = dict(zip(_COLUMNS, r))
            key = (d["scenario_hash"], d["controller"])
            if keys is not None and key not in keys:
                continue
            d["params"] = json.loads(d["params"]) if d["params"] else {}
            d["record"] = json.loads(d["record"]) if d["record"] else None
            out[key] = d
        return out

    def count(self) -> int:
        return int(self.db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    # -- writing ----------------------------------------------------------------------
    def add(self, row: dict) -> bool:
        """Commit one finished run; False if its key was already there (nothing changed)."""
        values = dict(row)
        values["params"] = _json(values.get("params") or {})
        values["record"] = None if values.get("record") is None else _json(values["record"])
        values.setdefault("finished_at", time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        try:
            with self.db:
                cur = self.db.execute(
                    f"INSERT OR IGNORE INTO runs ({', '.join(_COLUMNS)}) VALUES ({', '.join('?' * len(_COLUMNS))})",
                    [values.get(c) for c in _COLUMNS])
        except sqlite3.OperationalError as exc:
            raise SweepError(f"--store {self.path}: cannot be written: {exc}") from None
        return cur.rowcount == 1
