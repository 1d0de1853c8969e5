"""Design properties: the optional ``describe_design`` hook of a behavioural model, its checks
(markovsys.evaluation.plugins), the study's ``design_properties`` (StudyResult,
``design_properties.csv``, ``study.json``, the Markdown and HTML report), the errors of a
bad hook (library and command line) and the pumping-station example's properties."""

import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from markovsys.cli import main
from markovsys.errors import BehaviorError, DesignPropertiesError, MarkovsysError
from markovsys.evaluation.contract import full_design
from markovsys.evaluation.plugins import (DesignProperties, check_model, describe_designs,
                                          load_model, normalize_properties)
from markovsys.workflows.study import study
from markovsys.evaluation.execution import Execution

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "pumping_station"

#: Every class is called "desc", version 1, in one module: they share cached evaluations,
#: so a study with a bad hook leaves results that a study with a good one reuses.
MODEL = '''
import math

from markovsys import ModelVariable


class Described:
    name = "desc"
    version = "1"
    design_variables = {"x": ModelVariable(1.0), "y": ModelVariable(2.0),
                        "z": ModelVariable(7.0, "m", description="only the default is used")}

    def evaluate(self, failed_modes, design, options):
        return {"g": 10.0 * design["x"] - 3.0 * sum(failed_modes.values()) * design["y"]}

    def describe_design(self, design):
        # not in alphabetical order: the columns follow the model's order
        return {"wing_mass_kg": 2.5 * design["x"] + 1.0 / 3.0,
                "engine_count": 2,
                "span_m": design["z"] * design["x"] / design["y"]}


class Reordered(Described):
    def describe_design(self, design):
        props = super().describe_design(design)
        return dict(reversed(props.items())) if design["x"] > 1.0 else props


class NoHook(Described):
    describe_design = None


class Raises(Described):
    def describe_design(self, design):
        raise RuntimeError("no weights for this design")


class NotMapping(Described):
    def describe_design(self, design):
        return [1.0, 2.0]


class NonStrKey(Described):
    def describe_design(self, design):
        return {1: 2.0}


class NaN(Described):
    def describe_design(self, design):
        return {"wing_mass_kg": math.nan}


class Inf(Described):
    def describe_design(self, design):
        return {"wing_mass_kg": -math.inf}


class Text(Described):
    def describe_design(self, design):
        return {"wing_mass_kg": "3.0"}


class Bool(Described):
    def describe_design(self, design):
        return {"wing_mass_kg": True}


class Empty(Described):
    def describe_design(self, design):
        return {}


class Reserved(Described):
    def describe_design(self, design):
        return {"design": 1.0}


class Mismatch(Described):
    def describe_design(self, design):
        return {"wing_mass_kg": 1.0, **({"extra_kg": 2.0} if design["x"] > 1.0 else {})}
'''

SPEC = """
markovsys: 1
name: described
components:
  - {name: a, modes: [{name: failed, rate: 1.0e-3}]}
  - {name: b, modes: [{name: failed, rate: 5.0e-4}]}
behavior:
  model: desc_model:%s
classes:
  - {name: system_loss, when: {metric: g, below: 0}}
  - {name: operational}
study:
  metric: g
  periods: [10]
  variables:
    x: {low: 0.9, baseline: 1.0, high: 1.1}
    y: {low: 1.5, baseline: 2.0, high: 2.5}
"""

DESIGNS = {"baseline": (1.0, 2.0), "x-low": (0.9, 2.0), "x-high": (1.1, 2.0),
           "y-low": (1.0, 1.5), "y-high": (1.0, 2.5)}


def expected(x, y):
    """The properties of ``Described``, computed here (z is the model's default, 7)."""
    return {"wing_mass_kg": 2.5 * x + 1.0 / 3.0, "engine_count": 2, "span_m": 7.0 * x / y}


#: Bad hooks: (class, what the message says). Mismatch fails at x-high, the others at once.
BAD = {"Raises": ("baseline", "raised RuntimeError: no weights for this design"),
       "NotMapping": ("baseline", "returned list, expected a mapping"),
       "NonStrKey": ("baseline", "property name 1 is not a non-empty string"),
       "NaN": ("baseline", "'wing_mass_kg' is nan"),
       "Inf": ("baseline", "'wing_mass_kg' is -inf"),
       "Text": ("baseline", "'wing_mass_kg' is '3.0' (str), expected a number"),
       "Bool": ("baseline", "'wing_mass_kg' is True (bool), expected a number"),
       "Empty": ("baseline", "returned no properties"),
       "Reserved": ("baseline", "'design' is not a valid property name"),
       "Mismatch": ("x-high", "other names than for design 'baseline'; not returned for "
                              "'baseline': extra_kg")}


@pytest.fixture(autouse=True)
def own_models():
    """Forget the models loaded here (the same module name in every test folder)."""
    from markovsys.evaluation import plugins

    yield
    plugins._LOADED.clear()
    for name in ("desc_model", "station_model"):
        sys.modules.pop(name, None)


def project(folder: Path, cls: str = "Described") -> Path:
    (folder / "desc_model.py").write_text(MODEL)
    spec = folder / f"{cls}.yaml"
    spec.write_text(SPEC % cls)
    return spec


def read_csv(path: Path) -> list[list[str]]:
    return list(csv.reader(path.open(encoding="utf-8")))


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """One study of the good model, written with its report."""
    root = tmp_path_factory.mktemp("described")
    spec = project(root)
    result = study(spec, out=root / "out", execution="inprocess")
    yield root, result
    from markovsys.evaluation import plugins

    plugins._LOADED.clear()
    sys.modules.pop("desc_model", None)


class TestNormalizeProperties:
    def test_numbers_kept_ints_stay_ints(self):
        import numpy as np

        got = normalize_properties({"a": 1, "b": 2.5, "c": np.float32(0.5), "d": np.int64(3)})
        assert got == {"a": 1, "b": 2.5, "c": 0.5, "d": 3}
        assert [type(v) for v in got.values()] == [int, float, float, int]

    @pytest.mark.parametrize("raw, says", [
        ([1.0], "returned list"), (None, "returned NoneType"), ({}, "no properties"),
        ({"": 1.0}, "name ''"), ({2: 1.0}, "name 2"), ({"a": math.nan}, "'a' is nan"),
        ({"a": math.inf}, "'a' is inf"), ({"a": "1"}, "'a' is '1'"), ({"a": False}, "bool"),
        ({"a": None}, "'a' is None"), ({"a": [1.0]}, "'a' is [1.0]"),
        ({"design": 1.0}, "'design' is not a valid")])
    def test_bad_returns(self, raw, says):
        from markovsys.evaluation.plugins import InvalidResult

        with pytest.raises(InvalidResult) as info:
            normalize_properties(raw)
        assert says in str(info.value)


class TestDescribeDesigns:
    def test_without_the_hook(self):
        class Plain:
            name, version = "plain", "1"

        assert describe_designs(Plain(), [("baseline", {"x": 1.0})]) is None

    def test_defaults_filled_in_and_order_kept(self, tmp_path):
        project(tmp_path)
        model = load_model("desc_model:Reordered", search_path=[str(tmp_path)])
        got = describe_designs(model, [(n, {"x": x, "y": y}) for n, (x, y) in DESIGNS.items()])
        assert got.names == ("wing_mass_kg", "engine_count", "span_m")
        assert got.designs == tuple(DESIGNS)
        for name, (x, y) in DESIGNS.items():
            assert got.row(name) == expected(x, y)
        assert got.column("engine_count") == (2,) * len(DESIGNS)
        with pytest.raises(KeyError, match="no design 'nope'"):
            got.row("nope")

    def test_a_hook_that_is_not_a_method(self):
        class Odd:
            name, version = "odd", "1"
            describe_design = 3.0

            def evaluate(self, failed_modes, design, options):
                return {"g": 1.0}

        with pytest.raises(BehaviorError, match="'describe_design' must be a method"):
            check_model(Odd())

    def test_progress_on_a_log(self, capsys):
        class One:
            name, version = "one", "1"

            def describe_design(self, design):
                return {"m": 1.0}

        describe_designs(One(), [(f"d{i}", {}) for i in range(4)], progress=True)
        assert "describing the designs for one: 4/4 (100 %)" in capsys.readouterr().err
        describe_designs(One(), [(f"d{i}", {}) for i in range(4)], progress=False)
        assert capsys.readouterr().err == ""


class TestStudy:
    def test_result_field(self, done):
        _, result = done
        p = result.design_properties
        assert isinstance(p, DesignProperties)
        assert p.designs == tuple(d.name for d in result.designs) == tuple(DESIGNS)
        assert p.names == ("wing_mass_kg", "engine_count", "span_m")
        assert p.values == tuple(tuple(expected(*DESIGNS[d]).values()) for d in DESIGNS)

    def test_the_hook_sees_the_design_evaluate_sees(self, done):
        _, result = done
        for d in result.designs:
            design = result.evaluations[d.name].design
            assert design["z"] == 7.0  # the declared default, not in the spec
            assert result.design_properties.row(d.name)["span_m"] == (
                design["z"] * design["x"] / design["y"])

    def test_csv(self, done):
        root, _ = done
        rows = read_csv(root / "out" / "design_properties.csv")
        assert rows[0] == ["design", "wing_mass_kg", "engine_count", "span_m"]
        assert [r[0] for r in rows[1:]] == list(DESIGNS)
        for r in rows[1:]:
            want = expected(*DESIGNS[r[0]])
            # full precision: the shortest text that reads back as the same float
            assert r[1:] == [repr(want["wing_mass_kg"]), "2", repr(want["span_m"])]
            assert float(r[1]) == want["wing_mass_kg"] and float(r[3]) == want["span_m"]
        assert rows[2][1] == "2.5833333333333335"  # 2.5 * 0.9 + 1/3, not rounded

    def test_json(self, done):
        root, _ = done
        doc = json.loads((root / "out" / "study.json").read_text())
        assert doc["design_properties"] == [{"design": d, **expected(*DESIGNS[d])}
                                            for d in DESIGNS]
        assert list(doc["design_properties"][0]) == ["design", "wing_mass_kg", "engine_count",
                                                     "span_m"]

    def test_markdown_report(self, done):
        root, _ = done
        md = (root / "out" / "report.md").read_text()
        section = md.split("## Design properties\n\n", 1)[1].split("\n\n", 1)[0].splitlines()
        assert section[0] == "| design | wing_mass_kg | engine_count | span_m |"
        assert section[1] == "|---|---:|---:|---:|"  # numbers right-aligned
        # x-low: 2.5 * 0.9 + 1/3 and 7 * 0.9 / 2 to six significant digits
        assert section[3] == "| x-low | 2.58333 | 2 | 3.15 |"
        assert len(section) == 2 + len(DESIGNS)

    def test_html_report(self, done):
        root, _ = done
        page = (root / "out" / "report.html").read_text()
        table = page.split("<h2>Design properties</h2>", 1)[1].split("</table>", 1)[0]
        assert ("<tr><td>y-high</td><td class=\"n\">2.83333</td><td class=\"n\">2</td>"
                "<td class=\"n\">2.8</td></tr>") in table
        assert "td.n{text-align:right" in page

    def test_no_hook_no_properties(self, tmp_path):
        spec = project(tmp_path, "NoHook")
        result = study(spec, out=tmp_path / "out", execution="inprocess")
        assert result.design_properties is None
        assert not (tmp_path / "out" / "design_properties.csv").exists()
        assert "design_properties" not in json.loads((tmp_path / "out" / "study.json")
                                                     .read_text())
        assert "Design properties" not in (tmp_path / "out" / "report.md").read_text()
        assert "Design properties" not in (tmp_path / "out" / "report.html").read_text()


# the hook runs in the parent and no test here looks at a figure: the command line's jobs
# run in process, the PNGs are not drawn (tests/quick.py); the subprocess test is as it was
@pytest.mark.usefixtures("jobs_in_process", "undrawn_figures")
class TestBadHook:
    @pytest.mark.parametrize("cls", sorted(BAD))
    def test_library_error_names_model_and_design(self, cls, tmp_path):
        design, says = BAD[cls]
        spec = project(tmp_path, cls)
        with pytest.raises(DesignPropertiesError) as info:
            study(spec, out=tmp_path / "out",
                  execution=Execution(executor="inprocess", cache=tmp_path / "c.sqlite"))
        exc = info.value
        assert isinstance(exc, BehaviorError) and isinstance(exc, MarkovsysError)
        assert (exc.model, exc.design) == ("desc", design)
        assert str(exc).startswith(f"behavioural model 'desc': describe_design of design "
                                   f"{design!r}")
        assert says in str(exc)
        # nothing computed is lost: the result, the report without the table, the cache
        assert exc.result.design_properties is None
        assert set(exc.result.evaluations) == set(DESIGNS)
        assert "the rest of the study is written to" in str(exc)
        assert (tmp_path / "out" / "runs.csv").exists()
        assert (tmp_path / "out" / "report.html").exists()
        assert not (tmp_path / "out" / "design_properties.csv").exists()
        again = study(project(tmp_path, "Described"),
                      execution=Execution(executor="inprocess", cache=tmp_path / "c.sqlite"))
        assert again.runs.n_evaluated == 0 and again.runs.n_cached == again.runs.n_jobs > 0
        assert again.design_properties is not None

    def test_without_out_or_cache_the_result_is_on_the_error(self, tmp_path):
        with pytest.raises(DesignPropertiesError, match="nothing was written") as info:
            study(project(tmp_path, "NaN"), execution="inprocess")
        assert info.value.result.assessments["baseline"] is not None

    @pytest.mark.parametrize("cls", sorted(BAD))
    def test_cli_exit_2(self, cls, tmp_path, capsys):
        design, says = BAD[cls]
        spec = project(tmp_path, cls)
        code = main(["study", str(spec), "--out", str(tmp_path / "out"), "--cache",
                     str(tmp_path / "c.sqlite"), "--executor", "serial", "-q",
                     "--no-progress"])
        err = capsys.readouterr().err
        assert code == 2
        assert err.startswith(f"markovsys study: error: behavioural model 'desc': "
                              f"describe_design of design {design!r}")
        assert says in err and "Traceback" not in err
        assert f"the evaluations are in the cache {tmp_path / 'c.sqlite'}" in err
        assert (tmp_path / "out" / "study.json").exists()

    def test_cli_process_no_traceback(self, tmp_path):
        spec = project(tmp_path, "Raises")
        proc = subprocess.run([sys.executable, "-m", "markovsys", "study", str(spec), "--out",
                               str(tmp_path / "out"), "--no-cache", "--executor", "serial",
                               "-q", "--no-progress"], capture_output=True, text=True,
                              cwd=tmp_path, timeout=120)
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr
        assert "describe_design of design 'baseline' raised RuntimeError" in proc.stderr


class TestPumpingStationExample:
    def test_properties_of_the_design(self):
        model = load_model("station_model:PumpingStation", search_path=[str(EXAMPLE)])
        spec = yaml.safe_load((EXAMPLE / "station.yaml").read_text())
        design = {**spec["behavior"]["design"], "pipe_diameter_m": 0.25}
        got = normalize_properties(model.describe_design(full_design(model, design)))
        area = math.pi * 0.25 ** 2 / 4.0
        assert got == pytest.approx({"installed_flow_m3_per_h": 3 * 250.0,
                                     "lift_margin_m": 60.0 - 25.0,
                                     "pipe_volume_m3": area * 2000.0,
                                     "water_column_inertia_s2_per_m2":
                                         2000.0 / (9.80665 * area)}, rel=1e-12)

    def test_study_writes_them(self, tmp_path):
        shutil.copy(EXAMPLE / "station_model.py", tmp_path)
        spec = yaml.safe_load((EXAMPLE / "station.yaml").read_text())
        spec["study"] = {"metric": "flow_m3_per_h", "periods": [8760],
                         "variables": {"pump_count": {"low": 2, "baseline": 3, "high": 4}}}
        path = tmp_path / "station.yaml"
        path.write_text(yaml.safe_dump(spec, sort_keys=False))
        study(path, out=tmp_path / "out", execution="inprocess")
        rows = read_csv(tmp_path / "out" / "design_properties.csv")
        assert rows[0] == ["design", "installed_flow_m3_per_h", "lift_margin_m",
                           "pipe_volume_m3", "water_column_inertia_s2_per_m2"]
        assert [(r[0], float(r[1])) for r in rows[1:]] == [
            ("baseline", 750.0), ("pump_count-low", 500.0), ("pump_count-high", 1000.0)]
        assert len({r[3] for r in rows[1:]}) == 1  # the pipe is the same in every design
