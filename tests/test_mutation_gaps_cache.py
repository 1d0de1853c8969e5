"""Gaps in the tests of markovsys.evaluation.cache found by mutation testing
(``benchmarks/mutation.py``): the canonical form of key values, the summary's total,
the WAL journal, the layout version, the file's own API (``keys``, ``delete``, ``clear``,
``get_many`` of many keys, closing) and the stored time of a result."""

import dataclasses
import datetime
import os
import sqlite3

import numpy as np

from markovsys.errors import EvaluationError
import pytest

from markovsys.evaluation import cache as cache_module
from markovsys.evaluation.cache import CachedResult, ResultCache, canonical_json, job_key


def key_of(value):
    return job_key("table", "1", {}, {"x": value}, {"pump.failed": 1})


def test_non_finite_design_values_have_keys_of_their_own():
    keys = {key_of(v) for v in (float("inf"), float("-inf"), float("nan"), 1e308)}
    assert len(keys) == 4
    assert canonical_json({"x": float("inf")}) == '{"x":{"__float__":"inf"}}'


def test_only_integral_floats_hash_as_ints():
    assert key_of(2.0) == key_of(2)
    assert key_of(2.5) != key_of(2)
    assert canonical_json([2.5, 3.0]) == "[2.5,3]"
    # beyond 2**53 a float is not collapsed to an int (it stays a float in the text)
    assert canonical_json(2.0 ** 60) == repr(2.0 ** 60)


def test_numpy_scalars_are_plain_numbers():
    assert key_of(np.int64(3)) == key_of(3)
    assert key_of(np.float32(0.5)) == key_of(0.5)
    assert canonical_json({"n": np.int32(7), "b": np.bool_(True)}) == '{"b":true,"n":7}'


def test_summary_counts_every_result(tmp_path):
    with ResultCache(tmp_path / "c.sqlite") as cache:
        for i, status in enumerate(["ok", "ok", "ok", "failed"]):
            cache.put(CachedResult(status, {"g": float(i)} if status == "ok" else {},
                                   message="" if status == "ok" else "boom",
                                   key=key_of(i), model="table", version="1"))
        (entry,) = cache.summary()
    assert (entry.n_ok, entry.n_failed) == (3, 1)
    assert entry.n_results == 4


def test_the_file_is_in_wal_mode(tmp_path):
    path = tmp_path / "c.sqlite"
    ResultCache(path).close()
    with sqlite3.connect(path) as db:
        assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_a_locked_or_busy_database_is_retried():
    for message in ("database is locked", "database table is busy"):
        calls = []

        def flaky():
            calls.append(1)
            if len(calls) < 3:
                raise sqlite3.OperationalError(message)
            return "done"

        assert ResultCache._retry(flaky) == "done" and len(calls) == 3


def test_other_errors_are_not_retried():
    calls = []

    def broken():
        calls.append(1)
        raise sqlite3.OperationalError("no such table: results")

    try:
        ResultCache._retry(broken)
    except sqlite3.OperationalError:
        pass
    assert len(calls) == 1


class _Racing(ResultCache):
    """Another process adds the note column between the check and ALTER TABLE."""

    _seen = 0

    def _columns(self):
        self._seen += 1
        return set() if self._seen == 1 else super()._columns()


class _BadColumn(ResultCache):
    _ADDED_COLUMNS = (("1bad", "TEXT"),)   # not an SQL name: ALTER TABLE fails


def test_adding_a_column_tolerates_a_race_but_not_a_real_failure(tmp_path):
    _Racing(tmp_path / "c.sqlite").close()      # ALTER fails: the column exists; no error
    try:
        _BadColumn(tmp_path / "d.sqlite")
    except EvaluationError as exc:
        assert "cannot use" in str(exc)
    else:
        raise AssertionError("a failed ALTER TABLE went unnoticed")


SPEC = """markovsys: 1
name: tiny
components: [{name: a, modes: [{name: failed, rate: 1.0}]}]
"""


def test_default_cache_path(tmp_path, monkeypatch):
    import markovsys as ms
    from markovsys.evaluation.cache import default_cache_path

    monkeypatch.chdir(tmp_path)
    assert default_cache_path(ms.loads_spec(SPEC)) == "tiny.cache.sqlite"
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "plant.yaml").write_text(SPEC)
    spec = ms.load_spec(tmp_path / "sub" / "plant.yaml")
    assert default_cache_path(spec) == str(tmp_path / "sub" / "plant.cache.sqlite")
    (tmp_path / "sub" / "plant.yaml").unlink()   # a source that is no longer a file
    assert default_cache_path(spec) == "tiny.cache.sqlite"


def _result(i, model="table", **kw):
    return CachedResult("ok", {"g": float(i)}, key=f"k{i:04d}", model=model, version="1", **kw)


def test_the_float_integer_boundary_is_where_floats_stop_being_exact():
    # below 2**53 every integral float is one integer: it shares the int's key
    assert canonical_json(float(2**53 - 1)) == str(2**53 - 1)
    assert key_of(float(2**53 - 1)) == key_of(2**53 - 1)
    # from 2**53 on, floats skip integers (2.0**53 is also float(2**53 + 1)): an integral
    # float there may be a rounded neighbour, so it keeps a key of its own
    assert float(2**53) == float(2**53 + 1)
    for n in (2**53, 2**53 + 2, 2**54 - 2):
        assert key_of(float(n)) != key_of(n)
        assert canonical_json(float(n)) == repr(float(n))
    # integers are never rounded, however large
    for n in (2**53 + 1, 2**64 + 1, -(2**70) - 3):
        assert canonical_json(n) == str(n)
    assert key_of(2**53 + 1) != key_of(2**53)


def test_dates_are_key_values_of_their_own():
    day = datetime.date(2026, 12, 17)
    moment = datetime.datetime(2026, 12, 17, 6, 30)
    assert canonical_json({"launch": day}) == '{"launch":{"__date__":"2026-12-17"}}'
    assert canonical_json(moment) == '{"__date__":"2026-12-17T06:30:00"}'
    keys = {key_of(v) for v in (day, datetime.date(2026, 12, 18), moment, "2026-12-17", None)}
    assert len(keys) == 5   # neither another day, a time of that day, its text nor nothing


def test_a_file_of_another_layout_version_is_refused(tmp_path, monkeypatch):
    path = tmp_path / "c.sqlite"
    with ResultCache(path) as cache:
        cache.put(_result(1))
    with sqlite3.connect(path) as db:   # the layout is recorded in the file
        assert db.execute("SELECT value FROM meta WHERE name = 'schema'").fetchone() == (
            str(cache_module.SCHEMA_VERSION),)
    monkeypatch.setattr(cache_module, "SCHEMA_VERSION", cache_module.SCHEMA_VERSION + 1)
    with pytest.raises(EvaluationError, match=r"has layout version 1, this markovsys uses 2; "
                                              r"use another --cache file"):
        ResultCache(path)
    ResultCache(tmp_path / "new.sqlite").close()   # a new file takes the running layout


def test_keys_delete_and_get_many(tmp_path):
    with ResultCache(tmp_path / "c.sqlite") as cache:
        for i in (3, 1, 2, 0):
            cache.put(_result(i))
        assert cache.keys() == ["k0000", "k0001", "k0002", "k0003"]
        cache.delete(["k0001", "k0003", "absent"])
        assert cache.keys() == ["k0000", "k0002"] and len(cache) == 2
        assert "k0001" not in cache and cache.get("k0002").metrics == {"g": 2.0}
        assert set(cache.get_many(["k0000", "k0001", "k0002"])) == {"k0000", "k0002"}


def test_get_many_reads_more_keys_than_one_query_takes(tmp_path):
    n = 1003   # two full batches of 500 and a short one
    with ResultCache(tmp_path / "c.sqlite") as cache:
        cache._db.execute("BEGIN")   # one transaction: 0.1 s instead of seconds of commits
        for i in range(n):
            cache.put(_result(i))
        cache._db.execute("COMMIT")
        got = cache.get_many(f"k{i:04d}" for i in range(n + 5))
    assert sorted(got) == [f"k{i:04d}" for i in range(n)]
    assert all(got[f"k{i:04d}"].metrics == {"g": float(i)} for i in range(n))


def test_clear_one_model_or_all(tmp_path):
    with ResultCache(tmp_path / "c.sqlite") as cache:
        for i in range(5):
            cache.put(_result(i, model="pump" if i < 3 else "valve"))
        assert cache.clear(model="absent") == 0 and len(cache) == 5
        assert cache.clear(model="valve") == 2
        assert cache.keys() == ["k0000", "k0001", "k0002"]
        assert {e.model for e in cache.summary()} == {"pump"}
        assert cache.clear() == 3 and len(cache) == 0


def test_closing_releases_the_file(tmp_path):
    path = tmp_path / "c.sqlite"
    with ResultCache(path) as cache:
        cache.put(_result(1))
        assert os.path.exists(f"{path}-wal")
    # the last connection closed: SQLite folds the journal into the file and removes it
    assert not os.path.exists(f"{path}-wal")
    with pytest.raises(sqlite3.ProgrammingError):
        len(cache)
    other = ResultCache(path)
    other.close()
    with pytest.raises(sqlite3.ProgrammingError):
        other.get("k0001")


def test_a_result_is_stamped_with_the_time_it_was_stored(tmp_path):
    with ResultCache(tmp_path / "c.sqlite") as cache:
        before = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
        cache.put(_result(1))
        after = datetime.datetime.now(datetime.timezone.utc)
        cache.put(_result(2, created_utc="2020-01-02T03:04:05+00:00"))
        stamped = datetime.datetime.fromisoformat(cache.get("k0001").created_utc)
        assert stamped.utcoffset() == datetime.timedelta(0) and before <= stamped <= after
        assert cache.get("k0002").created_utc == "2020-01-02T03:04:05+00:00"


def test_a_non_finite_metric_is_not_stored(tmp_path):
    # the metrics column holds standard JSON (no NaN), which any JSON reader can parse
    with ResultCache(tmp_path / "c.sqlite") as cache:
        for bad in (float("nan"), float("inf")):
            with pytest.raises(EvaluationError, match=r"metric 'g' is (nan|inf)"):
                cache.put(CachedResult("ok", {"f": 1.0, "g": bad}, key="k", model="m",
                                       version="1"))
        assert len(cache) == 0


def test_cache_entries_are_frozen():
    entry = cache_module.CacheEntries("m", "1", 1, 0, "", "")
    with pytest.raises(dataclasses.FrozenInstanceError):
        entry.n_ok = 2


def test_a_lock_that_never_goes_is_an_error_after_the_tries():
    calls = []

    def locked():
        calls.append(1)
        raise sqlite3.OperationalError("database is locked")

    with pytest.raises(sqlite3.OperationalError, match="locked"):
        ResultCache._retry(locked, tries=3)
    assert len(calls) == 3
