"""Tests of markovsys.spec: loading, defaults, and the malformed-spec corpus."""

import pathlib
import subprocess
import sys

import pytest

import markovsys as ms

DATA = pathlib.Path(__file__).parent / "data"
MALFORMED = sorted((DATA / "malformed").glob("*.yaml"))
ROOT = pathlib.Path(__file__).parent.parent


def expected_fragment(path):
    if not path.read_text():
        return "the spec is empty"
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name} lacks an '# expect:' header"
    return first[len("# expect: "):]


def check_like_validate(path):
    """What ``markovsys validate`` checks, through the library verbs."""
    spec = ms.load_spec(path)
    ms.build_chain(spec)
    if spec.behavior is not None:
        from markovsys.evaluation import spec_model

        spec_model(spec)
    if spec.study is not None:
        from markovsys.study import study_config

        study_config(spec)


class TestLoadSpec:
    def test_king_air_spec_has_the_papers_modes_and_periods(self):
        spec = ms.load_spec(ROOT / "specs" / "king-air-200.yaml")
        rates = {m.key: m.rate_per_time_unit for m in spec.modes}
        assert rates == {"left_engine.failed": 1.6e-5, "rudder.stuck": 2.0e-6,
                         "ailerons.stuck": 2.0e-6}
        assert spec.mission.times == (8.0, 20000.0, 43800.0)
        assert spec.time_unit == "h"
        assert spec.state_space.max_events == 3

    def test_mtbf_becomes_rate_and_defaults(self):
        spec = ms.loads_spec("""
markovsys: 1
name: d
components:
  - name: pump
    count: 2
    modes: [{name: failed, mtbf: 400, repair_rate: 0.5}]
""")
        m = spec.modes[0]
        assert m.rate_per_time_unit == pytest.approx(1 / 400)
        assert m.repair_rate_per_time_unit == 0.5
        assert spec.components[0].count == 2
        assert spec.state_space.order == "aggregated"
        assert spec.state_space.max_events is None
        assert spec.time_unit == "h"

    def test_cascade_targets(self):
        spec = ms.loads_spec("""
markovsys: 1
name: d
components:
  - {name: bus, modes: [{name: failed, rate: 1.0e-4}]}
  - {name: pump, count: 3, modes: [{name: failed, rate: 1.0e-3}]}
cascades:
  - {on: bus.failed, then: ['pump.failed*all'], probability: 0.9}
  - {on: pump.failed, then: ['bus.failed']}
""")
        assert spec.cascades[0].then[0].units is None
        assert spec.cascades[0].probability == 0.9
        assert spec.cascades[1].then[0].units == 1
        assert spec.cascades[1].probability == 1.0

    def test_error_carries_line_column_and_path(self):
        with pytest.raises(ms.SpecError) as info:
            ms.loads_spec("markovsys: 1\nname: t\ncomponents:\n  - name: a\n"
                          "    modes: [{name: failed, rate: -1}]\n", source="x.yaml")
        err = info.value
        assert err.file == "x.yaml"
        assert err.key_path == "components[0].modes[0].rate"
        assert err.line == 5
        assert "must be > 0" in str(err)
        assert str(err).startswith("x.yaml:5:")

    def test_with_rates_replaces_only_named_modes(self):
        spec = ms.load_spec(ROOT / "specs" / "king-air-200.yaml")
        new = spec.with_rates({"rudder.stuck": 1e-3})
        assert new.mode("rudder.stuck").rate_per_time_unit == 1e-3
        assert new.mode("ailerons.stuck").rate_per_time_unit == 2e-6
        with pytest.raises(KeyError):
            spec.with_rates({"nope.x": 1.0})


class TestMalformedCorpus:
    @pytest.mark.parametrize("path", MALFORMED, ids=lambda p: p.stem)
    def test_library_error_names_the_problem(self, path):
        with pytest.raises(ms.MarkovsysError) as info:
            check_like_validate(path)
        msg = str(info.value)
        assert expected_fragment(path) in msg
        assert str(path) in msg

    @pytest.mark.parametrize("path", MALFORMED, ids=lambda p: p.stem)
    def test_cli_exit_code_2_without_traceback(self, path, capsys):
        from markovsys.cli import main

        assert main(["validate", str(path)]) == 2
        err = capsys.readouterr().err
        assert expected_fragment(path) in err
        assert "Traceback" not in err

    def test_binary_file(self, tmp_path, capsys):
        from markovsys.cli import main

        path = tmp_path / "spec.yaml"
        path.write_bytes(bytes(range(256)) * 4)
        assert main(["solve", str(path)]) == 2
        assert "not a text file" in capsys.readouterr().err

    def test_missing_file(self, tmp_path, capsys):
        from markovsys.cli import main

        assert main(["states", str(tmp_path / "nope.yaml")]) == 2
        assert "cannot read the spec" in capsys.readouterr().err

    def test_real_entry_point(self, tmp_path):
        path = MALFORMED[0]
        proc = subprocess.run([sys.executable, "-m", "markovsys", "solve", str(path)],
                              capture_output=True, text=True)
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr
        assert expected_fragment(path) in proc.stderr


class TestSchema:
    def test_schema_is_shipped_and_documents_every_key(self):
        from markovsys.spec import spec_schema

        schema = spec_schema()
        readme = (ROOT / "README.md").read_text()
        for key in schema["properties"]:
            assert f"`{key}`" in readme, f"README does not document top-level key {key!r}"
        for key in schema["$defs"]["mode"]["properties"]:
            assert f"`{key}`" in readme, f"README does not document mode key {key!r}"
