"""Gaps in the tests of markovsys.evaluation.cache found by mutation testing
(``benchmarks/mutation.py``): the canonical form of key values, the summary's total and
the WAL journal."""

import sqlite3

import numpy as np

from markovsys.errors import EvaluationError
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
