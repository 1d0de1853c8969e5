"""'Did you mean ...?' for a misspelt key, mode, state label, metric, class, design or
option, in every command that reports one: exit 2, the closest valid names, and the
file, line and key path as before."""

import sys
import textwrap

import pytest

from markovsys.cli import main

BASE = """\
markovsys: 1
name: s
components:
  - name: left_engine
    modes: [{name: failed, rate: 1.0e-3}]
  - name: right_engine
    modes: [{name: failed, rate: 1.0e-3}]
  - name: bus
    modes: [{name: failed, rate: 1.0e-4, repair_rate: 0.5}]
"""

TABLE = """\
behavior:
  model: table
  options:
    states: {nominal: {flow_m3_per_h: 3}, left_engine.failed: {flow_m3_per_h: 1}}
    default: {flow_m3_per_h: 0}
classes:
  - {name: system_loss, when: {metric: flow_m3_per_h, below: 1}}
  - {name: ok}
"""

#: A user model that declares the modes it flies (the contract).
ENGINES_MODEL = '''\
class Engines:
    name, version = "engines", "1"
    modes = {"left_engine.failed": "", "right_engine.failed": "", "bus.failed": ""}
    metrics = ("g",)

    def evaluate(self, failed_modes, design, options):
        return {"g": 2.0 - len(failed_modes)}
'''


@pytest.fixture(autouse=True)
def forget_user_models():
    """The model modules these tests write are imported from their tmp folders: forget them."""
    yield
    for name in ("engines_model", "plant_model"):
        sys.modules.pop(name, None)


def run(tmp_path, capsys, text, *command):
    """Write ``text`` as s.yaml and run ``markovsys COMMAND s.yaml``: (exit code, stderr)."""
    path = tmp_path / "s.yaml"
    path.write_text(text)
    code = main([command[0] if command else "validate", str(path), *command[1:]])
    return code, capsys.readouterr().err, path


def line_of(text, fragment):
    """The 1-based line of the first occurrence of ``fragment``: found from the text alone."""
    return next(i for i, ln in enumerate(text.splitlines(), 1) if fragment in ln)


def check(tmp_path, capsys, text, typo, key_path, suggestion, *command):
    code, err, path = run(tmp_path, capsys, text, *command)
    assert code == 2, err
    assert f"; did you mean {suggestion}?" in err
    assert f"{path}:{line_of(text, typo)}:" in err and f": {key_path}: " in err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("old, new, key_path, suggestion", [
    ("modes: [{name: failed, rate: 1.0e-3}]", "modes: [{name: failed, rat: 1.0e-3}]",
     "components[0].modes[0].rat", "rate"),
    ("repair_rate: 0.5", "repair_rat: 0.5", "components[2].modes[0].repair_rat", "repair_rate"),
    ("  - name: bus\n", "    cont: 2\n  - name: bus\n", "components[1].cont", "count"),
], ids=["rate", "repair_rate", "count"])
def test_unknown_keys(tmp_path, capsys, old, new, key_path, suggestion):
    typo = key_path.rsplit(".", 1)[1]
    err = check(tmp_path, capsys, BASE.replace(old, new, 1), f"{typo}:", key_path, suggestion)
    assert "allowed here:" in err  # the full list stays


def test_a_misspelt_top_level_key_and_a_choice(tmp_path, capsys):
    check(tmp_path, capsys, BASE + "mision: {times: [1]}\n", "mision", "mision", "mission")
    check(tmp_path, capsys, BASE + "state_space: {order: sequense}\n", "sequense",
          "state_space.order", "sequence")


def test_several_unknown_keys_say_which_means_which(tmp_path, capsys):
    text = BASE.replace("{name: failed, rate: 1.0e-4, repair_rate: 0.5}",
                        "{name: failed, rate: 1.0e-4, repair_rat: 0.5, descripton: x}")
    err = check(tmp_path, capsys, text, "descripton", "components[2].modes[0].descripton",
                "description for 'descripton', repair_rate for 'repair_rat'")
    assert "unknown keys 'descripton', 'repair_rat'" in err


def test_a_misspelt_key_of_a_class_rule(tmp_path, capsys):
    text = BASE + TABLE.replace("{metric: flow_m3_per_h, below: 1}",
                                "{metirc: flow_m3_per_h, below: 1}")
    check(tmp_path, capsys, text, "metirc", "classes[0].when", "metric")


@pytest.mark.parametrize("section, typo, key_path", [
    ("cascades: [{on: left_engine.faild, then: [right_engine.failed]}]\n", "left_engine.faild",
     "cascades[0].on"),
    ("cascades: [{on: bus.failed, then: [left_engine.faild]}]\n", "left_engine.faild",
     "cascades[0].then[0]"),
])
def test_misspelt_modes_in_cascades(tmp_path, capsys, section, typo, key_path):
    err = check(tmp_path, capsys, BASE + section, typo, key_path, "left_engine.failed")
    assert "right_engine.failed" not in err.split("did you mean")[1].split("?")[0]


def test_a_misspelt_component_in_requires(tmp_path, capsys):
    text = BASE.replace("  - name: bus\n", "    requires: [buss]\n  - name: bus\n")
    check(tmp_path, capsys, text, "buss", "components[1].requires[0]", "bus")


def test_a_mode_the_model_does_not_understand(tmp_path, capsys):
    """The contract: the spec's misspelt mode against the modes the model declares."""
    (tmp_path / "engines_model.py").write_text(ENGINES_MODEL)
    text = BASE.replace("  - name: right_engine\n    modes: [{name: failed",
                        "  - name: right_engine\n    modes: [{name: faild")
    text += "behavior: {model: 'engines_model:Engines'}\n"
    err = check(tmp_path, capsys, text, "faild", "components[1].modes[0].name",
                "right_engine.failed")
    assert "does not understand the mode 'right_engine.faild'" in err


def test_a_misspelt_state_label_in_the_table(tmp_path, capsys):
    text = BASE + TABLE.replace("left_engine.failed: {", "left_engine.faild: {")
    err = check(tmp_path, capsys, text, "left_engine.faild",
                "behavior.options.states.left_engine.faild", "left_engine.failed")
    assert "names the mode 'left_engine.faild', which the spec does not define" in err


def test_a_misspelt_table_option(tmp_path, capsys):
    text = BASE + TABLE.replace("    states:", "    stats:")
    check(tmp_path, capsys, text, "stats:", "behavior.options.stats", "states")


@pytest.mark.parametrize("where", ["classes", "intervals"])
def test_a_misspelt_metric(tmp_path, capsys, where):
    text = BASE + TABLE
    if where == "classes":
        text = text.replace("{metric: flow_m3_per_h, below: 1}", "{metric: flow_m3_per, below: 1}")
        key = "classes[0].when.metric"
    else:
        text += "mission: {intervals: [{duration: 1, metric: flow_m3_per, at_least: 1}]}\n"
        key = "mission.intervals[0].metric"
    err = check(tmp_path, capsys, text, "flow_m3_per,", key, "flow_m3_per_h")
    assert "is not returned by the behavioural model 'table'" in err


STUDY = BASE + TABLE + textwrap.dedent("""\
    study:
      metric: flow_m3_per_h
      periods: [10]
      variables: {x: {low: 1, baseline: 2, high: 3}}
      plots:
        series: {states: [nominal], designs: [baseline]}
    """)


@pytest.mark.parametrize("old, new, typo, key_path, suggestion", [
    ("metric: flow_m3_per_h\n  periods", "metric: flow_m3_pr_h\n  periods", "flow_m3_pr_h",
     "study.metric", "flow_m3_per_h"),
    ("periods: [10]\n", "periods: [10]\n  rates: [bus.faild]\n", "bus.faild", "study.rates[0]",
     "bus.failed"),
    ("periods: [10]\n", "periods: [10]\n  loss_class: sytem_loss\n", "sytem_loss",
     "study.loss_class", "system_loss"),
    ("designs: [baseline]", "designs: [x-hihg]", "x-hihg", "study.plots.series.designs[0]",
     "x-high"),
    ("variables: {x: {low", "variables: {x: {lo", "{lo:", "study.variables.x.lo", "low"),
], ids=["metric", "rate", "class", "design", "key"])
def test_misspelt_names_in_the_study(tmp_path, capsys, old, new, typo, key_path, suggestion):
    assert old in STUDY
    check(tmp_path, capsys, STUDY.replace(old, new, 1), typo, key_path, suggestion)


def test_a_misspelt_state_label_of_the_series_plot(tmp_path, capsys):
    """`markovsys study` looks the labels up in the chain before anything is evaluated."""
    text = STUDY.replace("states: [nominal]", "states: [left_engine.faild]")
    err = check(tmp_path, capsys, text, "left_engine.faild", "study.plots.series.states[0]",
                "left_engine.failed", "study", "--no-cache", "--executor", "serial",
                "--out", str(tmp_path / "out"))
    assert "no state labelled 'left_engine.faild'" in err
    assert not (tmp_path / "out").exists()


def test_validate_checks_the_series_plot_labels_too(tmp_path, capsys):
    text = STUDY.replace("states: [nominal]", "states: [left_engine.faild]")
    check(tmp_path, capsys, text, "left_engine.faild", "study.plots.series.states[0]",
          "left_engine.failed", "validate")


def test_a_far_name_gets_no_suggestion(tmp_path, capsys):
    code, err, _ = run(tmp_path, capsys, BASE + "zzzz: 1\n")
    assert code == 2 and "unknown key 'zzzz'; allowed here:" in err and "did you mean" not in err


def test_a_misspelt_design_variable(tmp_path, capsys, monkeypatch):
    """The contract's design variables, on the starter a user begins with."""
    monkeypatch.chdir(tmp_path)
    assert main(["init", "plant", "--model", "python"]) == 0
    spec = tmp_path / "plant.yaml"
    text = spec.read_text().replace("    pump_capacity_pct: 60", "    pump_capacty_pct: 60")
    spec.write_text(text)
    code = main(["validate", "plant.yaml"])
    err = capsys.readouterr().err
    assert code == 2 and "; did you mean pump_capacity_pct?" in err
    assert f"plant.yaml:{line_of(text, 'pump_capacty_pct')}:" in err
    assert ": behavior.design.pump_capacty_pct: " in err


def test_a_misspelt_model_name(tmp_path, capsys):
    text = BASE + TABLE.replace("  model: table", "  model: tabel")
    err = check(tmp_path, capsys, text, "tabel", "behavior.model", "table")
    assert "no behavioural model 'tabel'" in err


def test_a_misspelt_model_name_in_models(capsys):
    assert main(["models", "tabel"]) == 2
    err = capsys.readouterr().err
    assert "no installed behavioural model 'tabel'; did you mean table?" in err
