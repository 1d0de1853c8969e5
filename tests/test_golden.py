"""Every command behaves as it did before the package was re-laid out (issue 10).

The files in ``tests/data/golden/`` were written by ``python tests/golden.py
capture`` on the commit before the re-layout; here the same commands run on the
code under test. Numbers agree to 1e-12 (relative, absolute below 1), text and
exit codes exactly.

The ``king-air`` case is a regression pin, not a re-layout check: its physics
changed on purpose in issue 12 (the fin read from Table 1 as a two-sided area,
the named corrections in place of a constant fin factor, CLmax from a method,
a propeller map without the stall plateau, the engine failing at 10 s of the
scenario clock), so it was captured again after those changes with
``python tests/golden.py capture tests/data/golden king-air``. Recapture it the
same way after a deliberate change to the King Air model, and say so in the
commit. ``random-5`` was captured again when modes whose changes tie within the
accuracy of EG came to share a rank in ``importance.csv`` (issue 13, item 4).
"""

import json
import math
import pathlib

import pytest

import golden

DATA = pathlib.Path(__file__).parent / "data" / "golden"
CASES = golden.cases()


#: Differences that are fixes, not regressions. The old study flew every design into a
#: temporary cache and then read it back, so its study.json said ``cached: true`` for
#: every state even on a cold run; it now says where each result came from.
FIXED = ("study.json.designs",)
#: Cache keys: their recipe now holds the fingerprint of the model's code (issue 11), so
#: every key differs by design; what they key is compared everywhere else.
KEYS = ("key", "job")
#: Keys a file may have gained since (new measures, issue 13), by the name of the mapping:
#: everything that was there must still be there and agree.
ADDED = {"results.json": ("mean_time_to", "steady_state", "importance",
                         "importance_note"),  # issue 28.4: why importance is skipped
         # the study's tolerance (issue 15): null without one
         "study.json.study": ("tolerance",)}


#: Forward-difference derivatives (``*_fd`` columns and keys) divide the difference of two
#: nearly equal results by a 10 % rate step, which turns the last bits of the solver's
#: result (they differ between BLAS builds) into about 1e-11 of the derivative: they agree
#: to 1e-9 relative instead.
FD_RTOL = 1e-9


def _diff(want, got, path="$"):
    """The first difference between two JSON values, or None."""
    if isinstance(want, dict) and isinstance(got, dict):
        added = [k for suffix, keys in ADDED.items() if path.endswith(suffix) for k in keys]
        extra = {k for k in set(got) - set(want) if k in added}
        if set(want) != set(got) - extra:
            return f"{path}: keys {sorted(set(want) ^ (set(got) - extra))} differ"
        for k in want:
            if k == "cached" and any(f in path for f in FIXED) or k in KEYS:
                continue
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


def test_diff_allows_only_the_listed_new_keys():
    assert _diff({"a": 1}, {"a": 1, "mean_time_to": 2}, "x:run.files.results.json") is None
    assert _diff({"a": 1}, {"a": 1, "other": 2}, "x:run.files.results.json") is not None
    assert _diff({"a": 1, "b": 2}, {"a": 1, "mean_time_to": 2},
                 "x:run.files.results.json") is not None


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
    """``golden.quick`` (jobs in process, figures not drawn) leaves the compared outputs as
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
