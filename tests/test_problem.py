"""The one design problem (markovsys.workflows.problem): its measures against the closed
form of a one-component chain, its forward differences against the closed form of a
quadratic, its exact rate partials against the derivative of exp(-lambda t), its memo
and its job ledger (made now, cached, failed).

One component ``a`` (rate lambda, no repair): ``p(nominal, T) = exp(-lambda T)``. The
model ``g = 10 - (x - c)^2`` with ``c = 2`` nominally and ``c = 3`` with ``a`` failed,
so ``EG(x) = e (10 - (x - 2)^2) + (1 - e) (10 - (x - 3)^2)`` with ``e = exp(-lambda T)``.
A tiny Python model in tmp_path, run in process."""

import math
import sys

import numpy as np
import pytest

import markovsys as ms
from markovsys.chain.generator import build_chain
from markovsys.evaluation.execution import Execution
from markovsys.workflows.problem import (DesignProblem, OutputMeasure, forward_differences,
                                         measure, stencil)

MODEL = '''
class Quad:
    name = "pquad"
    version = "1"

    def evaluate(self, failed_modes, design, options):
        c = 2.0 + failed_modes.get("a.failed", 0)
        x = design["x"]
        if x < 0:
            raise RuntimeError("x < 0 cannot fly")
        return {"g": 10.0 - (x - c) ** 2}
'''

RATE, T = 0.1, 10.0
SPEC = f'''
markovsys: 1
name: pquad
components: [{{name: a, modes: [{{name: failed, rate: {RATE}}}]}}]
mission: {{times: [{T}]}}
behavior: {{model: "pquad_model:Quad", design: {{x: 1.0, other: 7}}}}
classes: [{{name: loss, when: {{metric: g, below: 9.5}}}}, {{name: ok}}]
'''


@pytest.fixture(autouse=True)
def own_models():
    from markovsys.evaluation import plugins

    yield
    plugins._LOADED.clear()
    sys.modules.pop("pquad_model", None)


@pytest.fixture
def chain(tmp_path):
    (tmp_path / "pquad_model.py").write_text(MODEL)
    path = tmp_path / "pquad.yaml"
    path.write_text(SPEC)
    return build_chain(ms.load_spec(path))


def eg(x):
    e = math.exp(-RATE * T)
    return e * (10 - (x - 2) ** 2) + (1 - e) * (10 - (x - 3) ** 2)


def with_problem(chain, fn, cache=None, **kw):
    with Execution(executor="inprocess", progress=False, cache=cache).open() as ex:
        return fn(DesignProblem(chain, ["x"], ex, periods=[T], **kw))


class TestDesign:
    def test_the_variables_are_set_in_behavior_design(self, chain):
        d = with_problem(chain, lambda p: p.design([2.5]))
        assert d == {"x": 2.5, "other": 7}


class TestMeasures:
    def test_eg_and_the_class_probability_match_the_closed_form(self, chain):
        def run(p):
            (ev,) = p.evaluate([(1.5,)], "test")
            a = p.assess(ev)
            return (measure(a, ev, "expected", "g"), measure(a, ev, "class", "loss"),
                    measure(a, ev, "nominal", "g"))

        e_g, p_loss, g0 = with_problem(chain, run)
        assert e_g == pytest.approx([eg(1.5)], rel=1e-12)
        # x = 1.5: nominal g = 9.75 (ok), failed g = 7.75 (loss)
        assert p_loss == pytest.approx([1 - math.exp(-RATE * T)], rel=1e-12)
        assert g0.tolist() == [9.75]

    def test_a_metric_the_design_lacks_is_nan(self, chain):
        def run(p):
            (ev,) = p.evaluate([(1.5,)], "test")
            return measure(p.assess(ev), ev, "expected", "nope")

        assert np.isnan(with_problem(chain, run)).all()

    def test_an_unknown_side_is_refused(self, chain):
        def run(p):
            (ev,) = p.evaluate([(1.5,)], "test")
            return measure(p.assess(ev), ev, "expected", "g", "middle")

        with pytest.raises(ValueError, match="side must be one of"):
            with_problem(chain, run)


class TestPartials:
    def test_the_forward_difference_of_a_quadratic(self, chain):
        x, h = 1.2, 0.05

        def run(p):
            evs = p.evaluate([tuple(v) for v in stencil([x], [h])], "test")
            f = [measure(p.assess(ev), ev, "expected", "g") for ev in evs]
            return forward_differences(f[0], f[1:], [h])

        e = math.exp(-RATE * T)
        exact = -2 * e * (x - 2) - 2 * (1 - e) * (x - 3)  # EG'(x); EG'' = -2
        assert with_problem(chain, run)[0, 0] == pytest.approx(exact - h, rel=1e-9)

    def test_the_exact_rate_partial(self, chain):
        def run(p):
            (ev,) = p.evaluate([(1.0,)], "test")
            solved = p.at_rates({"a.failed": RATE})
            a = p.assess(ev, solved)
            out = [OutputMeasure("EG:g", "expected", "g", 1)]
            return p.rate_partials(ev, a, solved, ["a.failed"], out)[0]["EG:g"]

        # dEG/dlambda = T exp(-lambda T) (g_failed - g_nominal) = T e (6 - 9)
        assert with_problem(chain, run) == pytest.approx(
            [T * math.exp(-RATE * T) * (6.0 - 9.0)], rel=1e-9)

    def test_a_rate_must_be_positive(self, chain):
        with pytest.raises(ms.errors.SolverError, match="finite and > 0"):
            with_problem(chain, lambda p: p.at_rates({"a.failed": 0.0}))


class TestJobs:
    def test_a_design_asked_for_again_is_not_flown_again(self, chain, monkeypatch):
        import markovsys.workflows.problem as problem

        calls = []
        real = problem.evaluate

        def counting(chain, **kw):
            calls.append(len(kw["designs"]))
            return real(chain, **kw)

        monkeypatch.setattr(problem, "evaluate", counting)

        def run(p):
            p.evaluate([(1.0,), (2.0,)], "test")
            p.evaluate([(2.0,), (3.0,), (3.0,)], "test")
            return p.ledger.n_jobs, p.runs_made, p.ledger.per_design

        assert with_problem(chain, run) == (6, 6, 2)  # 3 designs x 2 states
        assert calls == [2, 1]

    def test_the_cache_serves_a_second_problem(self, chain, tmp_path):
        cache = str(tmp_path / "c.sqlite")
        first = with_problem(chain, lambda p: (p.evaluate([(1.0,)], "t"), p.ledger)[1], cache)
        again = with_problem(chain, lambda p: (p.evaluate([(1.0,)], "t"), p.ledger)[1], cache)
        assert (first.n_jobs, first.runs_made, first.n_cached) == (2, 2, 0)
        assert (again.n_jobs, again.runs_made, again.n_cached) == (2, 0, 2)
        assert again.cache_path == cache

    def test_failed_runs_are_counted(self, chain):
        ledger = with_problem(chain, lambda p: (p.evaluate([(-1.0,)], "t"), p.ledger)[1])
        assert (ledger.n_jobs, ledger.n_failed) == (2, 2)
