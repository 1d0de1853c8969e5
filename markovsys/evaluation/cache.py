"""The SQLite cache of behavioural-model results.

One behavioural run per (design, state) is the expensive part of the method
[Agte2010]_ (about 7 s per run in the paper), so every result is stored as soon
as it arrives and reused by later runs. A result is keyed by a content hash of
everything it depends on: the model's name and version, the fingerprint of its
code and data files (:mod:`markovsys.evaluation.fingerprint`), the options,
the design and the relevant failed modes (:func:`job_key`). Changing any of
them -- an edit of the model's source included -- gives a new key, so a stale
result is never reused; timeouts and executors are not part of the key.

A stored result is the whole :class:`~markovsys.evaluation.record.Record`: status,
metrics, time series, failure message and the model's note.

Every :meth:`ResultCache.put` is its own transaction, so a run killed at any
point loses at most the results still in flight. A cache that cannot be written
(read-only, a full disk) does not stop a run: :meth:`ResultCache.put` warns once
(:class:`CacheWriteWarning`) and the results stay in memory and in the reports.
A failure that is not the model's verdict on the state (kind ``environment``: an
unwritable folder, a missing library) is never stored.

Only a markovsys cache is used: an SQLite file with other tables, without the
layout record, or with a results table of other columns is refused untouched;
a corrupt stored row or a damaged file is an :class:`~markovsys.errors.EvaluationError`
naming the file, never a traceback. The database is in WAL mode
with a busy timeout, so several processes (two runs, or a run and a reader) can
use one cache file at the same time.

Examples
--------
>>> import tempfile, os
>>> from markovsys.evaluation.cache import ResultCache, CachedResult, job_key
>>> k = job_key("table", "1", {}, {"x": 1.0}, {"pump.failed": 2})
>>> len(k)
64
>>> with tempfile.TemporaryDirectory() as d:
...     with ResultCache(os.path.join(d, "c.sqlite")) as cache:
...         cache.put(CachedResult("ok", {"flow": 1.0}, key=k, model="table", version="1"))
...         cache.get(k).metrics
True
{'flow': 1.0}

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
import sqlite3
import time
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

from ..errors import CacheWriteWarning, EvaluationError
from .record import Record

if TYPE_CHECKING:
    from ..spec.load import Spec

__all__ = ["CachedResult", "default_cache_path", "CacheEntries", "ResultCache", "job_key", "canonical_json",
           "SCHEMA_VERSION", "CacheWriteWarning", "UNCACHED_FAILURES"]

#: Bumped when the table layout changes incompatibly (a file of another layout is refused;
#: the number is also part of every key). A new key recipe needs no bump: old rows never
#: match a new key (``markovsys cache clear`` removes them). Nor does a new nullable column:
#: ``note`` was added to files of layout 1 in place (:meth:`ResultCache._add_columns`), so
#: their results stay valid and read back without a note.
SCHEMA_VERSION = 1

#: Failure kinds (:data:`~markovsys.evaluation.record.FAILURES`) that are not the model's
#: verdict on the state but on the machine it ran on: :meth:`ResultCache.put` does not
#: store them, so the next run evaluates the state again.
UNCACHED_FAILURES = ("environment",)


def _canonical(obj, path="value"):
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        if not math.isfinite(obj):
            return {"__float__": repr(obj)}
        # integral floats and ints hash alike: 2 and 2.0 are the same design value
        return int(obj) if obj.is_integer() and abs(obj) < 2**53 else obj
    if isinstance(obj, Mapping):
        return {str(k): _canonical(v, f"{path}.{k}") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v, f"{path}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, (datetime.date, datetime.datetime)):
        return {"__date__": obj.isoformat()}
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalars
        return _canonical(obj.item(), path)
    raise EvaluationError(f"{path} is a {type(obj).__name__}, which cannot be part of a cache "
                          "key; use numbers, strings, lists and mappings")


def canonical_json(obj: Any) -> str:
    """A canonical JSON text of ``obj`` (sorted keys, no spaces; ``2.0`` written as ``2``).

    Examples
    --------
    >>> canonical_json({"b": 2.0, "a": [1, "x"]})
    '{"a":[1,"x"],"b":2}'
    """
    return json.dumps(_canonical(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def job_key(model: str, version: str, options: Mapping[str, Any], design: Mapping[str, Any],
            failed: Mapping[str, int], code: str = "") -> str:
    """The cache key of one evaluation: SHA-256 of its canonical ingredients.

    Parameters
    ----------
    model, version : str
        The model's ``name`` and ``version``.
    options, design : mapping
        ``behavior.options`` and the design (with the model's declared defaults
        filled in, so that a design that spells out a default shares its results).
    failed : mapping of str to int
        The relevant failed modes (after ``reacts_to``).
    code : str
        The fingerprint of the model's code and data
        (:func:`markovsys.evaluation.fingerprint.model_fingerprint`).

    Returns
    -------
    str
        64 hexadecimal digits.

    Raises
    ------
    EvaluationError
        If an option or design value is not plain data (numbers, strings,
        booleans, dates, lists, mappings), naming its key.
    """
    data = {"schema": SCHEMA_VERSION, "model": model, "version": version, "code": code,
            "options": _canonical(options, "behavior.options"),
            "design": _canonical(design, "behavior.design"),
            "failed": {k: int(n) for k, n in failed.items() if n > 0}}
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class CachedResult(Record):
    """One stored evaluation: a :class:`~markovsys.evaluation.record.Record` with its key.

    Attributes
    ----------
    key : str
        Keyword-only, as every field below.
    model, version : str
    failed_modes : mapping of str to int
        The relevant failed modes that were evaluated.
    created_utc : str
        ISO time the result was stored.
    """

    key: str = field(kw_only=True)
    model: str = field(kw_only=True)
    version: str = field(kw_only=True)
    failed_modes: Mapping[str, int] | None = field(default=None, kw_only=True)
    created_utc: str = field(default="", kw_only=True)


_DDL = """
CREATE TABLE results (
    key TEXT PRIMARY KEY,
    model TEXT NOT NULL,
    version TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    metrics TEXT NOT NULL,
    series TEXT,
    message TEXT NOT NULL DEFAULT '',
    elapsed_s REAL NOT NULL DEFAULT 0,
    failed_modes TEXT,
    created_utc TEXT NOT NULL,
    failure TEXT NOT NULL DEFAULT '',
    note TEXT
);
CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT NOT NULL)
"""

#: The tables of a markovsys cache; a file holding any other is not one.
_TABLES = frozenset({"results", "meta"})


@dataclass(frozen=True)
class CacheEntries:
    """What a cache holds for one model name and version (:meth:`ResultCache.summary`).

    Attributes
    ----------
    model, version : str
    n_ok, n_failed : int
        Stored results that succeeded and failed.
    first_utc, last_utc : str
        ISO times of the oldest and newest result.
    """

    model: str
    version: str
    n_ok: int
    n_failed: int
    first_utc: str
    last_utc: str

    @property
    def n_results(self) -> int:
        """Every stored result."""
        return self.n_ok + self.n_failed


class ResultCache:
    """An SQLite file of :class:`CachedResult`, safe to share between processes.

    Parameters
    ----------
    path : str or path-like
        The database file (created with its folder if missing).
    timeout_s : float
        How long to wait for a lock held by another process.

    Raises
    ------
    EvaluationError
        If the file cannot be opened or is not a markovsys cache (other tables, no
        layout record, a results table of other columns): such a file is left as it was.
    """

    def __init__(self, path: str | os.PathLike, timeout_s: float = 60.0) -> None:
        self.path = os.fspath(path)
        self.write_error: str | None = None  # why a put failed (the first time), if one did
        self.n_unsaved = 0  # results put since then that are not stored
        folder = os.path.dirname(os.path.abspath(self.path))
        db: sqlite3.Connection | None = None
        try:
            os.makedirs(folder, exist_ok=True)
            db = sqlite3.connect(self.path, timeout=timeout_s, isolation_level=None)
            self._db: sqlite3.Connection = db
            self._db.execute(f"PRAGMA busy_timeout = {int(timeout_s * 1000)}")
            if not self._tables():  # a new (empty) file: make it a cache, in one transaction
                self._retry(lambda: self._db.execute("PRAGMA journal_mode = WAL"))
                self._retry(self._create)
            self._check_layout()
            self._add_columns()
        except (sqlite3.DatabaseError, OSError, EvaluationError) as exc:
            if db is not None:
                db.close()
            if isinstance(exc, EvaluationError):
                raise
            raise EvaluationError(f"cannot use {self.path} as a result cache: {exc}") from None

    def _tables(self) -> set[str]:
        return {r[0] for r in self._db.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")}

    def _create(self) -> None:
        """The tables and the layout record of a new cache; another process may be creating
        them at the same moment (the second finds them made)."""
        self._db.execute("BEGIN IMMEDIATE")  # outside the try: a busy lock is retried
        try:
            if not self._tables():
                for statement in _DDL.split(";"):
                    self._db.execute(statement)
                self._db.execute("INSERT INTO meta VALUES ('schema', ?)", (str(SCHEMA_VERSION),))
            self._db.execute("COMMIT")
        except BaseException:
            self._db.execute("ROLLBACK")
            raise

    def _check_layout(self) -> None:
        """Refuse, untouched, a file that is not a markovsys cache of this layout."""
        def refuse(why):
            raise EvaluationError(f"{self.path} is not a markovsys result cache ({why}); it was "
                                  "left as it was: give --cache a new file name")

        tables = self._tables()
        if tables - _TABLES:
            refuse(f"it holds the table(s) {', '.join(sorted(tables - _TABLES))}")
        if tables != _TABLES:
            refuse(f"it has no table {', '.join(sorted(_TABLES - tables))}")
        try:
            row = self._db.execute("SELECT value FROM meta WHERE name = 'schema'").fetchone()
        except sqlite3.OperationalError as exc:
            refuse(f"its meta table cannot be read: {exc}")
        if row is None:
            refuse("it has no layout record, meta 'schema'")
        if row[0] != str(SCHEMA_VERSION):
            raise EvaluationError(f"cache {self.path} has layout version {row[0]}, this "
                                  f"markovsys uses {SCHEMA_VERSION}; use another --cache file")
        added = {name for name, _ in self._ADDED_COLUMNS}
        have = {r[1] for r in self._db.execute("PRAGMA table_info(results)")} | added
        missing = [c for c in self._COLUMNS.split(", ") if c not in have]
        if missing:
            refuse(f"its results table lacks the column(s) {', '.join(missing)}")

    #: Columns added to the results table since layout 1 was first written, with their type.
    _ADDED_COLUMNS = (("note", "TEXT"),)

    def _add_columns(self) -> None:
        """Add to a file written before them the nullable columns of :data:`_ADDED_COLUMNS`
        (its old rows read back as ``None`` there); another process may add them first."""
        for name, kind in self._ADDED_COLUMNS:
            if name in self._columns():
                continue
            try:
                self._retry(lambda: self._db.execute(
                    f"ALTER TABLE results ADD COLUMN {name} {kind}"))
            except sqlite3.OperationalError:
                if name not in self._columns():  # not a race with another process
                    raise

    def _columns(self) -> set[str]:
        return {r[1] for r in self._db.execute("PRAGMA table_info(results)")}

    @staticmethod
    def _retry(fn, tries: int = 50):
        for i in range(tries):
            try:
                return fn()
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) and "busy" not in str(exc) or i == tries - 1:
                    raise
                time.sleep(0.05 * (i + 1))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        """Close the connection."""
        self._db.close()

    def _read(self, sql: str, args=()) -> list:
        """The rows of a query; a damaged file is an :class:`EvaluationError` naming it."""
        try:
            return self._db.execute(sql, args).fetchall()
        except sqlite3.ProgrammingError:  # a closed cache: the caller's mistake
            raise
        except sqlite3.DatabaseError as exc:
            raise EvaluationError(f"cannot read the result cache {self.path}: {exc}; remove "
                                  "the file or give --cache another one") from None

    def __len__(self) -> int:
        return self._read("SELECT COUNT(*) FROM results")[0][0]

    def __contains__(self, key: str) -> bool:
        return bool(self._read("SELECT 1 FROM results WHERE key = ?", (key,)))

    def _row(self, row) -> CachedResult:
        """A stored row as a result; a corrupt one is an :class:`EvaluationError` naming the
        file and the key (``markovsys cache clear`` removes it)."""
        (key, model, version, status, metrics, series, message, elapsed, failed, created, kind,
         note) = row
        try:
            out = CachedResult(str(status), dict(json.loads(metrics)),
                               json.loads(series) if series else None, str(message), str(kind),
                               float(elapsed), note, key=str(key), model=str(model),
                               version=str(version),
                               failed_modes=json.loads(failed) if failed else None,
                               created_utc=str(created))
            if out.status not in ("ok", "failed") or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool)
                    for v in out.metrics.values()):
                raise ValueError(f"status {out.status!r}, metrics {metrics!r}")
        except (TypeError, ValueError) as exc:  # json.JSONDecodeError is a ValueError
            raise EvaluationError(f"the result cache {self.path} holds a corrupt result (key "
                                  f"{str(key)[:16]}...: {exc}); clear it with `markovsys cache "
                                  "clear` or give --cache another file") from None
        return out

    _COLUMNS = ("key, model, version, status, metrics, series, message, elapsed_s, "
                "failed_modes, created_utc, failure, note")

    def get(self, key: str) -> CachedResult | None:
        """The stored result of ``key``, or ``None``."""
        rows = self._read(f"SELECT {self._COLUMNS} FROM results WHERE key = ?", (key,))
        return self._row(rows[0]) if rows else None

    def get_many(self, keys: Iterable[str]) -> dict[str, CachedResult]:
        """The stored results of those ``keys`` that are present."""
        keys = list(keys)
        out = {}
        for i in range(0, len(keys), 500):
            chunk = keys[i:i + 500]
            marks = ",".join("?" * len(chunk))
            for row in self._read(
                    f"SELECT {self._COLUMNS} FROM results WHERE key IN ({marks})", chunk):
                out[row[0]] = self._row(row)
        return out

    def put(self, result: CachedResult) -> bool:
        """Store ``result`` (replacing any result of the same key) and commit.

        A failure of a kind in :data:`UNCACHED_FAILURES` is not stored. Nor is anything
        once the file could not be written (read-only, disk full, an I/O error): the
        first such put warns with a :class:`CacheWriteWarning` naming the file and why,
        and the caller keeps its results (:attr:`write_error`, :attr:`n_unsaved`).

        Returns
        -------
        bool
            Whether the result is stored.

        Raises
        ------
        EvaluationError
            If a metric is not a finite number (the column holds standard JSON).
        """
        if not result.ok and result.failure in UNCACHED_FAILURES:
            return False
        bad = [k for k, v in result.metrics.items()
               if isinstance(v, float) and not math.isfinite(v)]
        if bad:
            raise EvaluationError(f"result {result.key!r} of model {result.model!r}: metric "
                                  f"{bad[0]!r} is {result.metrics[bad[0]]!r}; the cache stores "
                                  "finite numbers only")
        created = result.created_utc or datetime.datetime.now(datetime.timezone.utc).isoformat(
            timespec="seconds")
        args = (result.key, result.model, result.version, result.status,
                json.dumps(dict(result.metrics), allow_nan=False),
                None if result.series is None else json.dumps(result.series),
                result.message, float(result.elapsed_s),
                None if result.failed_modes is None else json.dumps(dict(result.failed_modes)),
                created, result.failure, result.note)
        if self.write_error is None:
            try:
                self._retry(lambda: self._db.execute(
                    f"INSERT OR REPLACE INTO results ({self._COLUMNS}) "
                    "VALUES (?,?,?,?,?,?,?,?,?,?,?,?)", args))
                return True
            except sqlite3.ProgrammingError:
                raise
            except sqlite3.DatabaseError as exc:
                self.write_error = str(exc)
                warnings.warn(f"the result cache {self.path} cannot be written ({exc}): the "
                              "results of this run are kept in memory and in its reports, "
                              "not in the cache; later runs evaluate them again",
                              CacheWriteWarning, stacklevel=2)
        self.n_unsaved += 1
        return False

    def keys(self) -> list[str]:
        """Every stored key."""
        return [r[0] for r in self._read("SELECT key FROM results ORDER BY key")]

    def _write(self, what: str, fn) -> None:
        """Run a change the user asked for; one that cannot be made is an EvaluationError."""
        try:
            self._retry(fn)
        except sqlite3.ProgrammingError:  # a closed cache: the caller's mistake
            raise
        except sqlite3.DatabaseError as exc:
            raise EvaluationError(f"cannot {what} the result cache {self.path}: {exc}; nothing "
                                  "was removed") from None

    def delete(self, keys: Sequence[str]) -> None:
        """Forget the results of ``keys``.

        Raises
        ------
        EvaluationError
            If the file cannot be written (read-only, an I/O error).
        """
        self._write("change", lambda: self._db.executemany("DELETE FROM results WHERE key = ?",
                                                           [(k,) for k in keys]))

    def summary(self) -> list[CacheEntries]:
        """The stored results grouped by model name and version, sorted."""
        rows = self._read(
            "SELECT model, version, SUM(status = 'ok'), SUM(status != 'ok'), MIN(created_utc), "
            "MAX(created_utc) FROM results GROUP BY model, version ORDER BY model, version")
        return [CacheEntries(m, v, int(ok), int(bad), first, last)
                for m, v, ok, bad, first, last in rows]

    def clear(self, model: str | None = None) -> int:
        """Forget every result (of the model called ``model`` only, if given).

        Returns
        -------
        int
            How many results were removed.

        Raises
        ------
        EvaluationError
            If the file cannot be written (read-only, an I/O error).
        """
        where, args = ("WHERE model = ?", (model,)) if model is not None else ("", ())
        n = self._read(f"SELECT COUNT(*) FROM results {where}", args)[0][0]
        self._write("clear", lambda: self._db.execute(f"DELETE FROM results {where}", args))
        return int(n)


def default_cache_path(spec: Spec) -> str:
    """The cache beside the spec file: ``<spec stem>.cache.sqlite`` (or in the working
    directory for a spec that is not a file); the CLI's default ``--cache``."""
    if spec.source and os.path.isfile(spec.source):
        stem = os.path.splitext(os.path.basename(spec.source))[0]
        return os.path.join(os.path.dirname(os.path.abspath(spec.source)), f"{stem}.cache.sqlite")
    return f"{spec.name}.cache.sqlite"
