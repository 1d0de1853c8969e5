"""The model's note (``Evaluation.note``): its checks (markovsys.evaluation.plugins), its way
through worker processes, the cache (old files without the column included) and retries, the
run's ``states.csv``, ``results.json`` and report, the study's "Why states are lost",
``study.json`` and ``runs.csv``; bad notes through the library and exit 2; and a model
without notes, whose outputs have none of it."""

import csv
import html
import json
import sqlite3
import sys
from pathlib import Path

import pytest
import quick

from markovsys import Evaluation
from markovsys.cli import main
from markovsys.errors import BehaviorError
from markovsys.evaluation.cache import CachedResult, ResultCache, job_key
from markovsys.evaluation.plugins import (NOTE_MAX_CHARS, InvalidNote, InvalidResult,
                                          normalize_note, normalize_result)
from markovsys.reports.study_report import summary_text
from markovsys.workflows.run import run
from markovsys.workflows.study import study
from markovsys.evaluation.execution import Execution

#: Every class is called "noted", version 1, in one module: a study of one class reuses the
#: results of another, so the bad-note classes differ in their version (no shared results).
MODEL = '''
from pathlib import Path

from markovsys import Evaluation, ModelVariable

#: What the model says of each failed mode; a line break, to be folded by markovsys.
MECHANISMS = {"a.failed": "divergent Dutch roll: sideslip > 5 deg, grows 2.1x per cycle",
              "b.failed": "rudder saturated\\n   64 % of the last 10 s"}

#: While this file exists the model fails on a.failed (not a .py file: not in the fingerprint).
FLAKY = Path(__file__).with_name("flaky.flag")


class Noted:
    name = "noted"
    version = "1"
    design_variables = {"x": ModelVariable(1.0)}

    def g(self, failed_modes, design):
        return (10.0 * design["x"] - 6.0 * failed_modes.get("a.failed", 0)
                - 3.0 * failed_modes.get("b.failed", 0))

    def evaluate(self, failed_modes, design, options):
        g = self.g(failed_modes, design)
        if not failed_modes or design["x"] > 1.1:  # nothing to say: a plain mapping
            return {"g": g}
        if FLAKY.exists() and "a.failed" in failed_modes:
            raise RuntimeError("flaky")
        return Evaluation({"g": g}, note="; ".join(MECHANISMS[k] for k in sorted(failed_modes))
                          + f" (x = {design['x']:g})")


class Quiet(Noted):
    def evaluate(self, failed_modes, design, options):
        return {"g": self.g(failed_modes, design)}


class Blank(Noted):
    def evaluate(self, failed_modes, design, options):
        return Evaluation({"g": self.g(failed_modes, design)}, note=" \\n ")


class NotText(Noted):
    version = "not-text"

    def evaluate(self, failed_modes, design, options):
        return Evaluation({"g": self.g(failed_modes, design)},
                          note=42 if failed_modes else None)


class TooLong(Noted):
    version = "too-long"

    def evaluate(self, failed_modes, design, options):
        return Evaluation({"g": self.g(failed_modes, design)},
                          note="yaw " * 76 if failed_modes else None)
'''

SPEC = """
markovsys: 1
name: noted
components:
  - {name: a, modes: [{name: failed, rate: 1.0e-3}]}
  - {name: b, modes: [{name: failed, rate: 5.0e-4}]}
mission: {times: [10, 1000]}
behavior:
  model: noted_model:%s
classes:
  - {name: system_loss, when: {metric: g, below: 2}}
  - {name: mission_loss, when: {metric: g, below: 6}}
  - {name: operational}
study:
  metric: g
  periods: [10]
  variables:
    x: {low: 0.8, baseline: 1.0, high: 1.2}
"""

STATES = ("nominal", "a.failed", "b.failed", "a.failed+b.failed")
FAILED = {"nominal": {}, "a.failed": {"a.failed": 1}, "b.failed": {"b.failed": 1},
          "a.failed+b.failed": {"a.failed": 1, "b.failed": 1}}
DESIGNS = {"baseline": 1.0, "x-low": 0.8, "x-high": 1.2}

#: The mechanisms as the report shows them: on one line.
SAID = {"a.failed": "divergent Dutch roll: sideslip > 5 deg, grows 2.1x per cycle",
        "b.failed": "rudder saturated 64 % of the last 10 s"}


def g(state, x):
    f = FAILED[state]
    return 10.0 * x - 6.0 * f.get("a.failed", 0) - 3.0 * f.get("b.failed", 0)


def klass(state, x):
    v = g(state, x)
    return "system_loss" if v < 2 else "mission_loss" if v < 6 else "operational"


def said(state, x):
    """What ``Noted`` says of a state of a design, worked out here (None: nothing)."""
    if state == "nominal" or x > 1.1:
        return None
    return "; ".join(SAID[k] for k in sorted(FAILED[state])) + f" (x = {x:g})"


@pytest.fixture(autouse=True)
def own_models():
    """Forget the models loaded here (the same module name in every test folder)."""
    from markovsys.evaluation import plugins

    yield
    plugins._LOADED.clear()
    sys.modules.pop("noted_model", None)


def project(folder: Path, cls: str = "Noted") -> Path:
    (folder / "noted_model.py").write_text(MODEL)
    spec = folder / f"{cls}.yaml"
    spec.write_text(SPEC % cls)
    return spec


def read_csv(path: Path) -> list[dict]:
    return list(csv.DictReader(path.open(encoding="utf-8")))


def section(md: str, title: str) -> list[str]:
    return md.split(f"## {title}\n\n", 1)[1].split("\n\n", 1)[0].splitlines()


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """One run and one study of ``Noted`` (the study from the run's cache where it can)."""
    root = tmp_path_factory.mktemp("noted")
    spec = project(root)
    with quick.undrawn_figures():  # the notes are read from text and files, not from PNGs
        r = run(spec, out=root / "run",
                execution=Execution(executor="inprocess", cache=root / "c.sqlite"))
        s = study(spec, out=root / "study",
                  execution=Execution(executor="processes", workers=2, cache=root / "c.sqlite"))
    yield root, r, s
    from markovsys.evaluation import plugins

    plugins._LOADED.clear()
    sys.modules.pop("noted_model", None)


class TestNormalizeNote:
    def test_none_and_blank_are_no_note(self):
        assert normalize_note(None) is None
        assert normalize_note("") is None
        assert normalize_note(" \n\t ") is None

    def test_stripped_and_on_one_line(self):
        assert normalize_note("  rudder saturated \n\n  64 %\r\nof 10 s ") == (
            "rudder saturated 64 % of 10 s")

    def test_the_longest_note(self):
        assert normalize_note("y" * NOTE_MAX_CHARS) == "y" * NOTE_MAX_CHARS
        # the length counts once on one line: the spaces of the line breaks go
        assert normalize_note("y" * 150 + "\n   \n" + "y" * 149) == "y" * 150 + " " + "y" * 149

    @pytest.mark.parametrize("note, says", [
        (42, "the note is 42 (int), expected a string of at most 300 characters"),
        (b"yaw", "the note is b'yaw' (bytes), expected a string"),
        (["yaw"], "the note is ['yaw'] (list)"),
        ("y" * (NOTE_MAX_CHARS + 1), "the note is 301 characters long, at most 300 are allowed"),
    ])
    def test_bad_notes(self, note, says):
        with pytest.raises(InvalidNote) as info:
            normalize_note(note)
        assert says in str(info.value)
        assert isinstance(info.value, InvalidResult)
        assert len(str(info.value)) < 200  # a long note is shown cut

    def test_normalize_result(self):
        ev = normalize_result(Evaluation({"g": 1}, note="a\nb"))
        assert (ev.metrics, ev.series, ev.note) == ({"g": 1.0}, None, "a b")
        assert normalize_result({"g": 1.0}).note is None  # a plain mapping has no note
        with pytest.raises(InvalidNote, match="the note is 1.5 "):
            normalize_result(Evaluation({"g": 1}, note=1.5))


class TestRun:
    def test_states_csv(self, ran):
        root, _, _ = ran
        rows = read_csv(root / "run" / "states.csv")
        assert list(rows[0])[-2:] == ["message", "note"]  # a last column, the others as they were
        assert [r["label"] for r in rows] == list(STATES)
        for r in rows:
            assert r["class"] == klass(r["label"], 1.0)
            assert r["note"] == (said(r["label"], 1.0) or "")

    def test_result(self, ran):
        _, r, _ = ran
        assert [s.note for s in r.evaluation.states] == [said(k, 1.0) for k in STATES]
        assert r.evaluation.has_notes

    def test_results_json(self, ran):
        root, _, _ = ran
        doc = json.loads((root / "run" / "results.json").read_text())
        notes = {j["label"]: j.get("note") for j in doc["jobs"]}
        assert notes == {k: said(k, 1.0) for k in STATES}
        assert "note" not in doc["jobs"][0]  # nominal: nothing said, no key

    def test_markdown_report(self, ran):
        root, r, _ = ran
        rows = section((root / "run" / "report.md").read_text(), "States")
        assert rows[0].startswith("| state | class | note | p(t=10 h) | p(t=1000 h) | g |")
        for k, line in zip(STATES, rows[2:]):
            assert line.startswith(f"| {k} | {klass(k, 1.0)} | {said(k, 1.0) or ''} | ")

    def test_html_report(self, ran):
        root, _, _ = ran
        page = (root / "run" / "report.html").read_text()
        table = page.split("<h2>States</h2>", 1)[1].split("</table>", 1)[0]
        assert "<th>class</th><th>note</th><th>p(t=10 h)</th>" in table
        note = said("a.failed", 1.0)
        assert f"<td>mission_loss</td><td>{html.escape(note)}</td>" in table
        assert "sideslip &gt; 5 deg" in table


class TestStudy:
    def lost(self):
        """The rows of "Why states are lost", worked out here."""
        return [(k, d, klass(k, x), g(k, x), said(k, x)) for k in STATES
                for d, x in DESIGNS.items() if klass(k, x) != "operational"]

    def test_the_rows_are_not_trivial(self):
        rows = self.lost()
        assert {r[0] for r in rows} == {"a.failed", "b.failed", "a.failed+b.failed"}
        assert ("b.failed", "x-low") in {r[:2] for r in rows}  # the other designs are up
        assert not {("b.failed", "baseline"), ("a.failed", "x-high")} & {r[:2] for r in rows}
        assert any(r[4] is None for r in rows)  # x-high says nothing, even where it is lost

    def test_lost_states(self, ran):
        _, _, s = ran
        assert [(x.state, x.design, x.state_class, x.value, x.note)
                for x in s.lost_states] == self.lost()
        assert s.has_notes

    def test_markdown_section(self, ran):
        root, _, _ = ran
        rows = section((root / "study" / "report.md").read_text(), "Why states are lost")
        assert rows[0] == "| state | design | class | g | note |"
        assert rows[2:] == [f"| {k} | {d} | {c} | {v:.6g} | {n or ''} |"
                            for k, d, c, v, n in self.lost()]

    def test_html_and_text_section(self, ran):
        root, _, s = ran
        page = (root / "study" / "report.html").read_text()
        table = page.split("<h2>Why states are lost</h2>", 1)[1].split("</table>", 1)[0]
        for k, d, c, v, n in self.lost():
            assert (f"<tr><td>{k}</td><td>{d}</td><td>{c}</td><td>{v:.6g}</td>"
                    f"<td>{html.escape(n or '')}</td></tr>") in table
        text = summary_text(s)
        assert "Why states are lost" in text and said("b.failed", 0.8) in text

    def test_study_json(self, ran):
        root, _, _ = ran
        doc = json.loads((root / "study" / "study.json").read_text())
        for d in doc["designs"]:
            for st in d["states"]:
                want = said(st["label"], DESIGNS[d["name"]])
                assert st.get("note") == want
                assert ("note" in st) == (want is not None)  # only where the model said one

    def test_runs_csv(self, ran):
        root, _, _ = ran
        rows = read_csv(root / "study" / "runs.csv")
        assert list(rows[0])[-2:] == ["message", "note"]
        assert len(rows) == len(DESIGNS) * len(STATES)
        for r in rows:
            assert r["note"] == (said(r["state"], DESIGNS[r["design"]]) or "")


class TestCache:
    def test_second_study_evaluates_nothing_and_keeps_the_notes(self, ran):
        root, _, first = ran
        again = study(root / "Noted.yaml", out=root / "again",
                      execution=Execution(executor="inprocess", cache=root / "c.sqlite"))
        assert again.runs.n_evaluated == 0 and again.runs.n_cached == again.runs.n_jobs
        assert again.lost_states == first.lost_states
        md = (root / "again" / "report.md").read_text()
        assert section(md, "Why states are lost") == section(
            (root / "study" / "report.md").read_text(), "Why states are lost")

    def test_run_and_study_share_the_baseline_notes(self, ran):
        _, r, s = ran
        assert all(x.cached for x in s.evaluations["baseline"].states)
        assert [x.note for x in s.evaluations["baseline"].states] == [
            x.note for x in r.evaluation.states]

    def test_stored_and_read_back(self, tmp_path):
        k = job_key("m", "1", {}, {}, {"a.failed": 1})
        with ResultCache(tmp_path / "c.sqlite") as c:
            c.put(CachedResult("ok", {"g": 1.0}, None, "", "", 0.5, "yaw", key=k, model="m",
                               version="1"))
            assert c.get(k).note == "yaw" and c.get_many([k])[k].note == "yaw"

    def test_a_cache_written_before_notes(self, tmp_path):
        """A file of layout 1 without the note column still loads, its rows without a note,
        and its keys still match (nothing re-evaluated)."""
        path = tmp_path / "old.sqlite"
        db = sqlite3.connect(path)
        db.executescript("""
            CREATE TABLE results (key TEXT PRIMARY KEY, model TEXT NOT NULL,
                version TEXT NOT NULL, status TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
                metrics TEXT NOT NULL, series TEXT, message TEXT NOT NULL DEFAULT '',
                elapsed_s REAL NOT NULL DEFAULT 0, failed_modes TEXT, created_utc TEXT NOT NULL,
                failure TEXT NOT NULL DEFAULT '');
            CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
            INSERT INTO meta VALUES ('schema', '1');""")
        k = job_key("m", "1", {}, {}, {"a.failed": 1})
        db.execute("INSERT INTO results VALUES (?, 'm', '1', 'ok', '{\"g\": 2.0}', NULL, '', "
                   "0.1, '{\"a.failed\": 1}', '2026-01-01T00:00:00+00:00', '')", (k,))
        db.commit()
        db.close()
        with ResultCache(path) as c:
            old = c.get(k)
            assert (old.metrics, old.note, old.failed_modes) == ({"g": 2.0}, None,
                                                                 {"a.failed": 1})
            k2 = job_key("m", "1", {}, {}, {})
            c.put(CachedResult("ok", {"g": 3.0}, note="nominal", key=k2, model="m",
                               version="1"))
        with ResultCache(path) as c:  # opened again: the column is there once
            assert (len(c), c.get(k2).note, c.get(k).note) == (2, "nominal", None)

    def test_a_note_survives_a_retry(self, tmp_path):
        spec = project(tmp_path)
        cache = tmp_path / "c.sqlite"
        (tmp_path / "flaky.flag").write_text("")
        first = run(spec, execution=Execution(executor="inprocess", cache=cache))
        assert first.evaluation.state("a.failed").status == "failed"
        assert first.evaluation.state("a.failed").note is None
        (tmp_path / "flaky.flag").unlink()
        # a failure is reused ...
        kept = run(spec, execution=Execution(executor="inprocess", cache=cache))
        assert kept.evaluation.n_evaluated == 0
        assert kept.evaluation.state("a.failed").status == "failed"
        # ... unless retried
        retried = run(spec, execution=Execution(executor="inprocess", cache=cache,
                                                retry_failed=True))
        assert retried.evaluation.n_evaluated == 2  # a.failed and a.failed+b.failed
        assert retried.evaluation.state("a.failed").note == said("a.failed", 1.0)
        last = run(spec, execution=Execution(executor="inprocess", cache=cache))
        assert last.evaluation.n_evaluated == 0
        assert [s.note for s in last.evaluation.states] == [said(k, 1.0) for k in STATES]


class TestBadNotes:
    @pytest.mark.parametrize("cls, says", [
        ("NotText", "invalid note: the note is 42 (int), expected a string of at most 300 "
                    "characters"),
        ("TooLong", "invalid note: the note is 303 characters long, at most 300 are allowed: "
                    "'yaw yaw")])
    def test_library_error_names_model_and_state(self, cls, says, tmp_path):
        spec = project(tmp_path, cls)
        cache = tmp_path / "c.sqlite"
        with pytest.raises(BehaviorError) as info:
            run(spec, out=tmp_path / "out", execution=Execution(executor="inprocess", cache=cache))
        msg = str(info.value)
        assert msg.startswith(f"behavioural model 'noted' returned an {says}")
        assert "(state a.failed, design x=1.0)" in msg
        assert f"the results that came before it are in the cache {cache}" in msg
        with ResultCache(cache) as c:  # nominal came first and is kept; the bad note is not
            assert [c.get(k).status for k in c.keys()] == ["ok"]
            assert all(c.get(k).failed_modes == {} for k in c.keys())

    @pytest.mark.parametrize("command", ["run", "study"])
    @pytest.mark.parametrize("cls", ["NotText", "TooLong"])
    def test_cli_exit_2(self, command, cls, tmp_path, capsys):
        spec = project(tmp_path, cls)
        code = main([command, str(spec), "--out", str(tmp_path / "out"), "--cache",
                     str(tmp_path / "c.sqlite"), "--executor", "serial", "-q", "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2
        assert err.startswith(f"markovsys {command}: error: behavioural model 'noted' "
                              "returned an invalid note: the note is ")
        assert "Traceback" not in err


@pytest.fixture(scope="class", params=["Quiet", "Blank"])
def quiet(request, tmp_path_factory):
    """A run and a study of a model that never says anything."""
    root = tmp_path_factory.mktemp(request.param)
    spec = project(root, request.param)
    with quick.undrawn_figures():  # the tests read text and files, not PNGs
        r = run(spec, out=root / "run", execution="inprocess")
        s = study(spec, out=root / "study", execution="inprocess")
    yield root, r, s
    from markovsys.evaluation import plugins

    plugins._LOADED.clear()
    sys.modules.pop("noted_model", None)


class TestWithoutNotes:
    """A model that says nothing: the outputs have no trace of notes."""

    def test_run(self, quiet):
        root, r, _ = quiet
        assert not r.evaluation.has_notes
        assert all(s.note is None for s in r.evaluation.states)
        with (root / "run" / "states.csv").open() as fh:
            assert next(csv.reader(fh)) == ["index", "label", "events", "class", "status",
                                            "p(t=10 h)", "p(t=1000 h)", "g", "message"]
        doc = json.loads((root / "run" / "results.json").read_text())
        assert all("note" not in j for j in doc["jobs"])
        rows = section((root / "run" / "report.md").read_text(), "States")
        assert rows[0] == "| state | class | p(t=10 h) | p(t=1000 h) | g |"
        assert "<th>note</th>" not in (root / "run" / "report.html").read_text()

    def test_study(self, quiet):
        root, _, s = quiet
        assert not s.has_notes
        assert s.lost_states and all(x.note is None for x in s.lost_states)
        for name in ("report.md", "report.html"):
            assert "Why states are lost" not in (root / "study" / name).read_text()
        assert "Why states are lost" not in summary_text(s)
        doc = json.loads((root / "study" / "study.json").read_text())
        assert {k for d in doc["designs"] for st in d["states"] for k in st} == {
            "label", "class", "status", "message", "cached", "metrics"}
        with (root / "study" / "runs.csv").open() as fh:
            assert next(csv.reader(fh))[-2:] == ["g", "message"]
