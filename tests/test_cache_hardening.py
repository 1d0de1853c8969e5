"""The result cache under faults (issue 28, items 6-9): an unwritable cache keeps the run's
results, a file that is not our cache is refused untouched, an environment failure is not
cached, and every cache-side fault is one line with exit 2, never a traceback."""

import hashlib
import json
import sqlite3
import warnings
from pathlib import Path

import pytest

import markovsys as ms
from markovsys.cli import main
from markovsys.errors import EvaluationError
from markovsys.evaluation.cache import CachedResult, CacheWriteWarning, ResultCache

# no test here looks at a figure: the reports' PNGs are not drawn (tests/quick.py)
pytestmark = pytest.mark.usefixtures("undrawn_figures")

SPEC = """\
markovsys: 1
name: t
components: [{name: pump, count: 2, modes: [{name: failed, rate: 0.01}]}]
mission: {times: [10]}
behavior: {model: table, options: {states: {nominal: {flow: 10}}, default: {flow: 0}}}
classes: [{name: down, when: {metric: flow, below: 5}}, {name: up}]
"""

@pytest.fixture
def spec(tmp_path) -> Path:
    path = tmp_path / "t.yaml"
    path.write_text(SPEC)
    return path


def cli(capsys, *argv):
    """Exit code and stderr of one in-process command; never a traceback."""
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


def run_cli(capsys, spec, cache, *more):
    return cli(capsys, "run", spec, "--cache", cache, "--executor", "serial",
               "--out", spec.parent / "out", "-q", *more)


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def p_classes(spec):
    return json.loads((spec.parent / "out" / "results.json").read_text())


@pytest.fixture
def readonly(monkeypatch):
    """Every cache opened from now on refuses writes, as a read-only file does."""
    real = ResultCache.__init__

    def init(self, *a, **kw):
        real(self, *a, **kw)
        self._db.execute("PRAGMA query_only = ON")

    monkeypatch.setattr(ResultCache, "__init__", init)


@pytest.mark.usefixtures("jobs_in_process")  # the cache is the parent's, not the workers'
class TestUnwritableCache:
    """Item 6: a computed result is not lost when the cache cannot take it."""

    def test_a_read_only_cache_keeps_the_run_and_writes_the_reports(self, spec, capsys,
                                                                   readonly):
        cache = spec.parent / "c.sqlite"
        code, err = run_cli(capsys, spec, cache)
        assert code == 0
        warned = [line for line in err.splitlines() if "warning" in line]
        assert len(warned) == 1  # one line, once
        assert warned[0].startswith(f"markovsys run: warning: the result cache {cache} cannot "
                                    "be written (attempt to write a readonly database)")
        with ResultCache(cache) as db:
            assert len(db) == 0
        written = p_classes(spec)
        reference = ms.run(spec, execution="inprocess", out=spec.parent / "ref")
        expected = json.loads((spec.parent / "ref" / "results.json").read_text())
        assert written["times"] == expected["times"] and written["classes"] == expected["classes"]
        assert reference.evaluation.performance("flow").tolist() == [10.0, 0.0, 0.0]

    def test_a_full_disk_warns_once_and_the_results_stay_in_memory(self, spec, tmp_path):
        path = tmp_path / "full.sqlite"
        with ResultCache(path) as db:
            pages = db._db.execute("PRAGMA page_count").fetchone()[0]
            db._db.execute(f"PRAGMA max_page_count = {pages + 2}")  # SQLITE_FULL on growth
            for pad in (900, 0):  # fill the pages there are, with big rows, then small
                with pytest.raises(sqlite3.OperationalError, match="full"):
                    for i in range(1000):
                        db._db.execute(
                            "INSERT INTO results (key, model, version, status, metrics, "
                            "created_utc) VALUES (?, 'filler', '1', 'ok', ?, '')",
                            (f"f{pad}-{i}", "{}" + " " * pad))
            filled = len(db)
            with pytest.warns(CacheWriteWarning, match="disk is full") as seen:
                ev = ms.evaluate(ms.build_chain(ms.load_spec(spec)),
                                 execution=ms.Execution(executor="inprocess", cache=db))
            assert len(seen) == 1
            assert db.write_error and db.n_unsaved == 3 and len(db) == filled
        assert ev.performance("flow").tolist() == [10.0, 0.0, 0.0]
        assert ev.n_evaluated == 3 and ev.n_failed == 0

    def test_a_refused_put_returns_false_and_a_stored_one_true(self, tmp_path):
        with ResultCache(tmp_path / "c.sqlite") as db:
            assert db.put(CachedResult("ok", {"g": 1.0}, key="k1", model="m", version="1"))
            db._db.execute("PRAGMA query_only = ON")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", CacheWriteWarning)
                assert not db.put(CachedResult("ok", {"g": 2.0}, key="k2", model="m",
                                               version="1"))
            assert db.keys() == ["k1"] and db.n_unsaved == 1


class TestNotOurCache:
    """Item 7: an unrelated SQLite file, or one without the layout record, is refused
    untouched."""

    def test_an_unrelated_database(self, spec, capsys):
        other = spec.parent / "shop.sqlite"
        with sqlite3.connect(other) as db:
            db.execute("CREATE TABLE customers (id INTEGER PRIMARY KEY, name TEXT)")
            db.execute("INSERT INTO customers VALUES (1, 'Ada')")
        before = digest(other)
        code, err = run_cli(capsys, spec, other)
        assert code == 2
        assert "is not a markovsys result cache" in err and "customers" in err
        assert digest(other) == before
        with sqlite3.connect(other) as db:
            tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master")}
        assert tables == {"customers"}
        assert not (spec.parent / "out" / "results.json").exists()

    def test_a_cache_without_its_layout_record(self, spec, capsys, tmp_path):
        path = tmp_path / "c.sqlite"
        ResultCache(path).close()
        with sqlite3.connect(path) as db:
            db.execute("DELETE FROM meta")
        before = digest(path)
        code, err = run_cli(capsys, spec, path)
        assert code == 2 and "no layout record" in err
        assert digest(path) == before

    def test_a_cache_of_a_missing_table(self, tmp_path):
        path = tmp_path / "c.sqlite"
        with sqlite3.connect(path) as db:
            db.execute("CREATE TABLE results (key TEXT)")
        with pytest.raises(EvaluationError, match="no table meta"):
            ResultCache(path)

    def test_an_empty_file_becomes_a_cache(self, tmp_path):
        path = tmp_path / "c.sqlite"
        path.write_bytes(b"")
        with ResultCache(path) as db:
            db.put(CachedResult("ok", {"g": 1.0}, key="k", model="m", version="1"))
        with ResultCache(path) as db:
            assert db.get("k").metrics == {"g": 1.0}


ENV_MODEL = '''
class Env:
    name = "env-model"
    version = "1"
    reacts_to = None

    def evaluate(self, failed_modes, design, options):
        n = sum(failed_modes.values())
        if n == 2:
            raise ValueError("the pump cannot prime")  # the model's verdict on the state
        if n == 1 or options.get("always"):
          try:
            open(options["folder"] + "/x/y.txt", "w").close()
          except OSError as exc:
            raise RuntimeError("cannot write the work folder") from exc
        return {"flow": 10.0 - 5 * n}
'''


class TestEnvironmentFailures:
    """Item 8: an error of the environment is not the model's verdict on the state."""

    def project(self, tmp_path, folder, always=False):
        (tmp_path / "envmodel.py").write_text(ENV_MODEL)
        spec = tmp_path / "e.yaml"
        spec.write_text(SPEC.replace(
            "{model: table, options: {states: {nominal: {flow: 10}}, default: {flow: 0}}}",
            f"{{model: 'envmodel:Env', options: {{folder: '{folder}', always: {always}}}}}"))
        return spec

    def test_not_cached_and_evaluated_again(self, tmp_path, capsys):
        blocker = tmp_path / "afile"
        blocker.write_text("")
        spec = self.project(tmp_path, blocker)  # afile/x/y.txt: NotADirectoryError
        cache = tmp_path / "c.sqlite"
        code, err = run_cli(capsys, spec, cache)
        assert code == 0  # one state got the model's verdict: not every evaluation failed
        with ResultCache(cache) as db:
            kept = [db.get(k) for k in db.keys()]
        assert sorted((r.status, r.failure) for r in kept) == [("failed", "error"), ("ok", "")]
        assert "cannot prime" in [r for r in kept if not r.ok][0].message
        ev = ms.evaluate(ms.build_chain(ms.load_spec(spec)),
                         execution=ms.Execution(executor="inprocess", cache=cache))
        assert [s.failure for s in ev.states] == ["", "environment", "error"]
        assert ev.n_evaluated == 1 and ev.n_cached == 2

    def test_run_exits_1_when_every_evaluation_failed(self, tmp_path, capsys):
        blocker = tmp_path / "afile"
        blocker.write_text("")
        spec = self.project(tmp_path, blocker, always=True)
        spec.write_text(spec.read_text().replace("count: 2", "count: 1"))
        code, err = run_cli(capsys, spec, tmp_path / "c.sqlite")
        assert code == 1
        assert "every evaluation failed (2 of 2)" in err
        assert "cannot write the work folder" in err
        assert (tmp_path / "out" / "results.json").is_file()  # the reports are written

    def test_the_fixed_environment_gives_results(self, tmp_path, capsys):
        (tmp_path / "work" / "x").mkdir(parents=True)
        spec = self.project(tmp_path, tmp_path / "work")
        code, _ = run_cli(capsys, spec, tmp_path / "c.sqlite")
        assert code == 0


@pytest.mark.usefixtures("jobs_in_process")  # the cache is the parent's, not the workers'
class TestCacheSideErrors:
    """Item 9: a damaged cache is one line and exit 2 in run, explain and cache clear."""

    @pytest.fixture
    def cached(self, spec, capsys):
        cache = spec.parent / "c.sqlite"
        assert run_cli(capsys, spec, cache)[0] == 0
        return cache

    @pytest.mark.parametrize("column, value", [
        ("metrics", "{bad"), ("metrics", "[1, 2]"), ("metrics", '{"flow": "x"}'),
        ("failed_modes", "{"), ("elapsed_s", "'soon'"), ("series", "nan-ish")])
    def test_a_corrupt_row(self, spec, cached, capsys, column, value):
        with sqlite3.connect(cached) as db:
            db.execute(f"UPDATE results SET {column} = ?", (value,))
        code, err = run_cli(capsys, spec, cached)
        assert code == 2 and "corrupt result" in err and str(cached) in err
        code, err = cli(capsys, "explain", spec, "pump.failed", "--cache", cached)
        assert code == 2 and "corrupt result" in err

    def test_a_results_table_with_other_columns(self, spec, tmp_path, capsys):
        path = tmp_path / "c.sqlite"
        ResultCache(path).close()
        with sqlite3.connect(path) as db:
            db.execute("DROP TABLE results")
            db.execute("CREATE TABLE results (key TEXT PRIMARY KEY, payload TEXT)")
        before = digest(path)
        code, err = run_cli(capsys, spec, path)
        assert code == 2 and "lacks the column(s) model" in err
        code, err = cli(capsys, "explain", spec, "pump.failed", "--cache", path)
        assert code == 2 and "lacks the column(s)" in err
        assert digest(path) == before

    def test_cache_clear_on_a_read_only_cache(self, cached, capsys, readonly):
        code, err = cli(capsys, "cache", "clear", cached)
        assert code == 2 and "cannot clear the result cache" in err and "nothing was" in err
        assert err.count("\n") == 1
        with sqlite3.connect(cached) as db:
            assert db.execute("SELECT COUNT(*) FROM results").fetchone()[0] == 3

    @pytest.mark.parametrize("page", [1, 2])  # the schema; the results table's first page
    def test_a_damaged_file(self, spec, cached, capsys, page):
        with sqlite3.connect(cached) as db:
            size = db.execute("PRAGMA page_size").fetchone()[0]
            assert db.execute("SELECT rootpage FROM sqlite_master WHERE name = 'results'"
                              ).fetchone()[0] == 2
        data = bytearray(cached.read_bytes())
        start = 100 if page == 1 else size
        data[start:page * size] = b"\xff" * (page * size - start)
        cached.write_bytes(bytes(data))
        code, err = run_cli(capsys, spec, cached)
        assert code == 2 and str(cached) in err and err.count("\n") == 1
        code, err = cli(capsys, "cache", "info", cached)
        assert code == 2 and str(cached) in err


BAD_NOTE_MODEL = ENV_MODEL + '''
from markovsys import Evaluation


class BadNote(Env):
    """Breaks the protocol (a note that is not text) in every state but nominal."""
    name = "bad-note"

    def evaluate(self, failed_modes, design, options):
        return Evaluation({"flow": 10.0}, note=42 if failed_modes else None)
'''


@pytest.mark.usefixtures("jobs_in_process")  # the cache is the parent's, not the workers'
class TestFatalMessageOfTheCache:
    """A run stopped by a broken protocol says where its finished results are: in the cache
    when they were stored, not cached when the cache could not take them."""

    def project(self, tmp_path):
        (tmp_path / "badnote.py").write_text(BAD_NOTE_MODEL)
        spec = tmp_path / "b.yaml"
        spec.write_text(SPEC.replace(
            "{model: table, options: {states: {nominal: {flow: 10}}, default: {flow: 0}}}",
            "{model: 'badnote:BadNote'}"))
        return spec

    def stopped(self, tmp_path, capsys, monkeypatch):
        monkeypatch.syspath_prepend(str(tmp_path))
        cache = tmp_path / "c.sqlite"
        code, err = run_cli(capsys, self.project(tmp_path), cache)
        assert code == 2 and "returned an invalid note" in err
        return cache, err

    def test_a_writable_cache_holds_the_results_before_it(self, tmp_path, capsys, monkeypatch):
        cache, err = self.stopped(tmp_path, capsys, monkeypatch)
        assert f"the results that came before it are in the cache {cache}" in err
        with ResultCache(cache) as db:
            assert [db.get(k).status for k in db.keys()] == ["ok"]  # nominal

    def test_an_unwritable_cache_says_they_were_not_cached(self, tmp_path, capsys, monkeypatch,
                                                           readonly):
        cache, err = self.stopped(tmp_path, capsys, monkeypatch)
        assert "are in the cache" not in err
        assert (f"the results that came before it were not cached: the result cache {cache} "
                "cannot be written (attempt to write a readonly database)") in err
        with ResultCache(cache) as db:
            assert len(db) == 0
