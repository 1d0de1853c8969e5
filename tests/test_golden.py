"""Every command behaves as it did when its outputs were captured.

The files in ``tests/data/golden/`` are written by ``python tests/golden.py
capture``; here the same commands run on the code under test. Numbers agree to
1e-12 (relative, absolute below 1; forward differences to :data:`FD_RTOL`), text,
keys and exit codes exactly. What ``golden.py`` leaves out or rewrites before the
comparison (timings, the executor's description, the package version; cache keys
numbered by first appearance; the temporary folder and the repository written
``<work>`` and ``<root>``) is listed there, each with its reason; nothing else is
allowed to differ.

History: the files were first captured on the commit before the package was
re-laid out (issue 10). The ``king-air`` case is a regression pin, not a re-layout
check: its physics changed on purpose in issue 12, and after each deliberate
change of the King Air model it is captured again with ``python tests/golden.py
capture tests/data/golden king-air`` (say so in the commit). ``random-5`` was
captured again when modes whose changes tie within the accuracy of EG came to
share a rank in ``importance.csv`` (issue 13, item 4). Every case was captured
again in issue 26 (item 7) to drop the allow-lists this comparison had (keys a
file had gained since, the old study's ``cached: true``, cache keys ignored
wherever they appeared): the outputs then agreed with the earlier files everywhere
but in what those lists allowed, to 6.5e-12 in the forward differences and
1.8e-15 elsewhere.
"""

import json
import math
import pathlib

import pytest

import golden

DATA = pathlib.Path(__file__).parent / "data" / "golden"
CASES = golden.cases()


#: Forward-difference derivatives (``*_fd`` columns and keys) divide the difference of two
#: nearly equal results by a 10 % rate step, which turns the last bits of the solver's
#: result (they differ between BLAS builds) into about 1e-11 of the derivative: they agree
#: to 1e-9 relative instead.
FD_RTOL = 1e-9


def _diff(want, got, path="$"):
    """The first difference between two JSON values, or None."""
    if isinstance(want, dict) and isinstance(got, dict):
        if set(want) != set(got):
            return f"{path}: keys {sorted(set(want) ^ set(got))} differ"
        for k in want:
            d = _diff(want[k], got[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(want, list) and isinstance(got, list):
        if len(want) != len(got):
            return f"{path}: length {len(want)} != {len(got)}"
        if path.endswith(".csv") and want and isinstance(want[0], list):
            header = [str(h) for h in want[0]]  # cells are named by their column
            for i, (ra, rb) in enumerate(zip(want, got)):
                if not isinstance(ra, list) or not isinstance(rb, list) or len(ra) != len(rb):
                    return f"{path}[{i}]: row {ra!r} != {rb!r}"
                for j, (a, b) in enumerate(zip(ra, rb)):
                    name = header[j] if j < len(header) else str(j)
                    d = _diff(a, b, f"{path}[{i}].{name}")
                    if d:
                        return d
            return None
        for i, (a, b) in enumerate(zip(want, got)):
            d = _diff(a, b, f"{path}[{i}]")
            if d:
                return d
        return None
    if isinstance(want, str) and isinstance(got, str):
        try:  # CSV cells carry numbers as text
            a, b = float(want), float(got)
        except ValueError:
            return None if want == got else f"{path}: {want!r} != {got!r}"
        return _diff(a, b, path)
    if (isinstance(want, (int, float)) and isinstance(got, (int, float))
            and not isinstance(want, bool) and not isinstance(got, bool)):
        if math.isnan(want) and math.isnan(got):
            return None
        rtol = FD_RTOL if "_fd" in path else 1e-12
        if want == got or abs(want - got) <= rtol * max(1.0, abs(want)):
            return None
        return f"{path}: {want!r} != {got!r}"
    return None if want == got else f"{path}: {want!r} != {got!r}"


def test_diff_allows_no_new_or_missing_key():
    assert _diff({"a": 1}, {"a": 1, "mean_time_to": 2}, "x:run.files.results.json") is not None
    assert _diff({"a": 1, "b": 2}, {"a": 1}, "x:run.files.results.json") is not None
    assert _diff({"cached": True}, {"cached": False}, "x:study.files.study.json.designs") \
        is not None
    assert _diff({"key": "key-0"}, {"key": "key-1"}) is not None


def test_cache_keys_are_compared_by_their_order_of_first_appearance():
    a, b = "ab" * 32, "cd" * 32
    doc = {"jobs": [{"key": a}, {"key": b}], "states": [{"job": a}, {"job": b}, {"job": a}]}
    assert golden._strip(doc, {}, {}) == {
        "jobs": [{"key": "key-0"}, {"key": "key-1"}],
        "states": [{"job": "key-0"}, {"job": "key-1"}, {"job": "key-0"}]}
    shared = {"jobs": [{"key": a}, {"key": b}], "states": [{"job": a}, {"job": a}, {"job": a}]}
    assert golden._strip(shared, {}, {}) != golden._strip(doc, {}, {})
    assert golden._strip({"key": "not a key"}, {}, {}) == {"key": "not a key"}


def test_diff_finds_a_planted_change():
    assert _diff({"a": [1.0, "x"]}, {"a": [1.0 + 1e-9, "x"]}) is not None
    assert _diff({"a": [1.0, "2.5"]}, {"a": [1.0, "2.5000001"]}) is not None
    assert _diff({"a": [1.0, "x"]}, {"a": [1.0, "x"], "b": 1}) is not None
    assert _diff({"a": [1.0, "x"]}, {"a": [1.0 + 1e-14, "x"]}) is None


def test_diff_gives_forward_differences_their_own_tolerance():
    want = [["mode", "deg_drate_fd", "deg_drate"], ["a", "-0.3611660275695", "-0.36"]]
    near = [["mode", "deg_drate_fd", "deg_drate"], ["a", "-0.3611660275699", "-0.36"]]
    assert _diff(want, near, "x.csv") is None
    far = [["mode", "deg_drate_fd", "deg_drate"], ["a", "-0.3611660275695", "-0.36000000001"]]
    assert _diff(want, far, "x.csv") is not None
    assert _diff(want, [["mode", "deg_drate_fd", "deg_drate"], ["a", "-0.3612", "-0.36"]],
                 "x.csv") is not None


@pytest.fixture
def own_models():
    """Forget the user models a case loaded (the frozen station_model is not the example's)."""
    import sys

    from markovsys.evaluation import plugins

    yield
    plugins._LOADED.clear()
    sys.modules.pop("station_model", None)


@pytest.mark.parametrize("name", sorted(CASES))
def test_commands_match_the_golden_outputs(name, tmp_path, own_models):
    spec, commands = CASES[name]
    want = json.loads((DATA / f"{name}.json").read_text())
    got = json.loads(json.dumps(golden.run_case(name, spec, commands, tmp_path)))
    assert set(got) == set(want)
    for cmd in commands:
        assert _diff(want[cmd], got[cmd], f"{name}:{cmd}") is None, _diff(want[cmd], got[cmd],
                                                                          f"{name}:{cmd}")


def test_the_quick_route_changes_no_output(tmp_path, own_models):
    """``golden.shortcuts`` (jobs in process, figures not drawn) leaves the compared outputs as
    they are: a seeded random case's ``run`` with worker processes and drawn figures gives
    the golden outputs too."""
    name = "random-2"
    assert name not in golden.IN_WORKERS + golden.DRAWN
    spec, _ = CASES[name]
    want = json.loads((DATA / f"{name}.json").read_text())["run"]
    got = json.loads(json.dumps(golden.run_case(name, spec, ["run"], tmp_path, fast=False)))
    assert _diff(want, got["run"], f"{name}:run") is None, _diff(want, got["run"], name)
    html = (tmp_path / f"{name}-run" / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 2  # drawn figures are embedded
