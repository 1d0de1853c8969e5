"""The exports that carry results: ``model.pm`` / ``model.props`` of a run, checked by
Storm (stormpy) against our class probabilities, and the DRN export."""

import re
from pathlib import Path

import numpy as np
import pytest
import quick
from needs import require

from markovsys.errors import MarkovsysError
from markovsys.evaluation.executors import InProcessExecutor
from markovsys.reports.export import (class_label_names, export, prism_name, prism_properties,
                                      to_prism_results)
from markovsys.workflows.run import run
from markovsys.evaluation.execution import Execution

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "pumping_station"

#: a table model with cascades (explicit PRISM form), truncation (max_events 2), a class
#: named like a label the export has ("nominal"), and states without a table entry
#: (unknown metric)
TABLE_SPEC = """\
markovsys: 1
name: table-cascades
components:
  - {name: pump, count: 2, modes: [{name: failed, rate: 0.002, repair_rate: 0.05}]}
  - {name: bus, modes: [{name: failed, rate: 0.0005}]}
  - {name: valve, modes: [{name: stuck, rate: 0.001}]}
cascades:
  - {on: bus.failed, then: [pump.failed*all], probability: 0.6}
state_space: {max_events: 2}
mission:
  times: [10, 500, 3000]
behavior:
  model: table
  options:
    states:
      nominal: {flow: 10, head: 3.5}
      pump.failed: {flow: 6, head: 2.0}
      valve.stuck: {flow: 4, head: 1.0}
      pump.failed*2: {flow: 0, head: 0.0}
      bus.failed: {flow: 0, head: 0.0}
classes:
  - name: system_loss
    when: {metric: flow, below: 1}
  - name: degraded
    when: {metric: flow, below: 8}
  - name: nominal
"""

TOL = 1e-9


@pytest.fixture(scope="module")
def serial():
    with InProcessExecutor() as ex:  # no worker process: the models here cannot crash
        yield ex


@pytest.fixture(scope="module")
def runs(tmp_path_factory, serial):
    """name -> (RunResult, report folder) of the two runs."""
    tmp = tmp_path_factory.mktemp("export_results")
    spec = tmp / "table.yaml"
    spec.write_text(TABLE_SPEC)
    out = {}
    with quick.undrawn_figures():  # the model files are checked here, not the PNGs
        for name, path in [("pumping-station", EXAMPLE / "station.yaml"), ("table", spec)]:
            folder = tmp / name
            res = run(path, out=folder,
                      execution=Execution(executor=serial, cache=tmp / f"{name}.sqlite"))
            out[name] = (res, folder)
    return out


def storm_class_probabilities(folder):
    """{(label, t): Storm's value} of every property of ``model.props``."""
    from storm_peer import storm_check_properties

    values, model = storm_check_properties(folder / "model.pm", folder / "model.props")
    out = {}
    for text, v in values:
        m = re.fullmatch(r'P=\? \[ F\[([^,]+),\1\] "(\w+)" \]', text)
        assert m, text
        out[(m.group(2), float(m.group(1)))] = v
    return out, model


class TestModelFiles:
    @pytest.mark.parametrize("name", ["pumping-station", "table"])
    def test_written_and_listed(self, runs, name):
        res, folder = runs[name]
        assert res.files["model.pm"] == str(folder / "model.pm")
        assert res.files["model.props"] == str(folder / "model.props")
        pm = (folder / "model.pm").read_text()
        assert pm.count("\nrewards \"") == len(res.evaluation.metric_names)
        props = (folder / "model.props").read_text()
        assert props.count("P=? [ F[") == len(res.class_names) * len(res.times)

    def test_labels_rewards_and_unknown(self, runs):
        res, folder = runs["table"]
        pm = (folder / "model.pm").read_text()
        # "nominal" is already the export's label of state 0
        assert 'label "system_loss" = ' in pm and 'label "class_nominal" = ' in pm
        assert 'rewards "flow"' in pm and 'rewards "head"' in pm
        # states without a table entry: unknown, reward 0 and listed
        unknown = [i for i, c in enumerate(res.state_classes) if c == "unknown"]
        assert unknown and 'label "unknown_flow" = ' in pm
        assert "  s=0 : 10.0;" in pm

    @pytest.mark.parametrize("name", ["pumping-station", "table"])
    def test_storm_matches_class_probabilities(self, runs, name):
        stormpy = require("stormpy")  # noqa: F841
        res, folder = runs[name]
        theirs, model = storm_class_probabilities(folder)
        assert model.nr_states == res.chain.n_states
        labels = class_label_names(res.class_names, ["nominal", "truncated"])
        worst = 0.0
        for cname in res.class_names:
            for ti, t in enumerate(res.times):
                ours = res.class_probabilities[cname][ti]
                worst = max(worst, abs(theirs[(labels[cname], float(t))] - ours))
        print(f"{name}: max |Storm - markovsys| = {worst:.3e}")
        assert worst <= TOL

    def test_storm_reward_labels_match_unknown(self, runs):
        # the 'unknown_<metric>' label holds where EG leaves the state out
        stormpy = require("stormpy")
        res, folder = runs["table"]
        prog = stormpy.parse_prism_program(str(folder / "model.pm"), prism_compatibility=True)
        t = res.times[-1]
        props = stormpy.parse_properties(f'P=? [ F[{t!r},{t!r}] "unknown_flow" ]', prog)
        model = stormpy.build_model(prog, props)
        v = stormpy.model_checking(model, props[0]).get_value(model.initial_states[0])
        assert abs(v - res.performance_unknown_probability["flow"][-1]) <= TOL

    def test_a_wrong_state_in_a_label_is_caught(self, runs):
        # the planted bug the Storm check must see: one state moved to another class
        require("stormpy")
        from storm_peer import storm_check_properties

        res, folder = runs["table"]
        classes = list(res.state_classes)
        p_end = res.solution.probabilities[-1]
        moved = max((i for i, c in enumerate(classes) if c == "degraded"), key=p_end.__getitem__)
        classes[moved] = "system_loss"
        metrics = {m: res.evaluation.performance(m) for m in res.evaluation.metric_names}
        pm, labels = to_prism_results(res.chain, classes, res.class_names, metrics)
        bad = folder.parent / "bad"
        bad.mkdir(exist_ok=True)
        (bad / "model.pm").write_text(pm)
        (bad / "model.props").write_text(prism_properties(labels, res.times))
        values, _ = storm_check_properties(bad / "model.pm", bad / "model.props")
        theirs = np.array([v for _, v in values]).reshape(len(labels), len(res.times))
        ours = np.array([res.class_probabilities[c] for c in labels])
        assert np.abs(theirs - ours).max() > 1e-6


class TestNames:
    def test_prism_names(self):
        assert prism_name("system_loss") == "system_loss"
        assert prism_name("a b.c") == "a_b_c"
        assert prism_name("9lives") == "class_9lives"
        assert prism_name("rate") == "class_rate"  # a keyword
        assert prism_name("init") == "class_init"  # built-in label

    def test_clash_is_an_error(self):
        with pytest.raises(MarkovsysError, match="both become the PRISM label 'a_b'"):
            class_label_names(["a-b", "a_b"])


class TestDrn:
    @pytest.mark.parametrize("spec", ["table", "pumping-station"])
    def test_storm_reads_our_drn(self, runs, spec):
        require("stormpy")
        from storm_peer import storm_build_drn, storm_drn_label_probability, storm_transient_all

        res, _ = runs[spec]
        assert export(res.chain, "drn").startswith("// ")
        model, ours, _ = storm_build_drn(res.chain)
        p, _ = storm_transient_all(model, ours, res.times)
        worst = np.abs(p - res.solution.probabilities).max()
        print(f"{spec} DRN: max |Storm - markovsys| over states = {worst:.3e}")
        assert worst <= TOL
        if res.chain.truncated is not None:
            v = storm_drn_label_probability(res.chain, "truncated", res.times)
            assert np.abs(v - res.truncated_probability).max() <= TOL
        v = storm_drn_label_probability(res.chain, "nominal", res.times)
        assert np.abs(v - res.solution.probabilities[:, 0]).max() <= TOL
