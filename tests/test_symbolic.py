"""Tests of markovsys.solvers.symbolic: closed forms against the numerical solver.

References: the numerical solver (:func:`markovsys.solve`, dense ``expm``) and,
for derivatives, the exact Fréchet derivative of the matrix exponential
(``scipy.linalg.expm_frechet``): ``dp(t)/dθ = p0 · L(Q t, t ∂Q/∂θ)``.
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
import sympy

import markovsys as ms
from markovsys.cli import main
from rebuild import spec_with_rates
from markovsys.solvers.exppoly import (_convolution_terms, _monic_factors, _ring,
                                      _series_quotient, _taylor)
from markovsys.solvers.symbolic import SymbolicError, format_symbolic

KING_AIR = Path(__file__).resolve().parents[1] / "specs" / "king-air-200.yaml"
RTOL = 1e-12
TIMES = (0.25, 1.0, 2.7)

CASCADE = """
markovsys: 1
name: cascade
components:
  - {name: bus, modes: [{name: failed, rate: 1.0}]}
  - {name: pump, count: 2, modes: [{name: failed, rate: 1.0}, {name: leak, rate: 0.5}]}
  - {name: valve, modes: [{name: stuck, rate: 1.0}]}
cascades:
  - {on: bus.failed, then: [pump.failed], probability: 0.3}
  - {on: valve.stuck, then: ["pump.leak*all"], probability: 0.5}
"""

SEQUENCE = """
markovsys: 1
name: sequence
components:
  - {name: a, modes: [{name: failed, rate: 1.0}]}
  - {name: b, modes: [{name: failed, rate: 1.0}]}
  - {name: c, modes: [{name: failed, rate: 1.0}]}
state_space: {order: sequence}
"""

TRUNCATED = """
markovsys: 1
name: truncated
components:
""" + "".join(f"  - {{name: c{i}, modes: [{{name: failed, rate: 1.0}}]}}\n" for i in range(5)) + """
state_space: {max_events: 2}
"""

GROUPS = """
markovsys: 1
name: groups
components:
  - {name: bus, modes: [{name: failed, rate: 1.0}]}
  - {name: pump, count: 2, modes: [{name: failed, rate: 1.0}]}
  - {name: valve, modes: [{name: stuck, rate: 1.0, repair_rate: 3.0}]}
cascades: [{on: bus.failed, then: [pump.failed], probability: 0.5}]
"""

UNIT = """
markovsys: 1
name: unit
components: [{name: a, modes: [{name: failed, rate: 1.0e-3, repair_rate: 0.1}]}]
"""

TWO_REPAIRABLE = """
markovsys: 1
name: two
components:
  - {name: a, modes: [{name: failed, rate: 1.0, repair_rate: 3.0}]}
  - {name: b, count: 2, modes: [{name: failed, rate: 1.0, repair_rate: 3.0}]}
"""

STATION = """
markovsys: 1
name: station
components:
  - {name: pump, count: 2, modes: [{name: failed, rate: 1.0}]}
  - {name: bus, modes: [{name: failed, rate: 1.0, repair_rate: 3.0}]}
  - {name: valve, modes: [{name: stuck, rate: 1.0}]}
state_space: {max_events: 2}
"""

REPAIR_TRUNCATED = """
markovsys: 1
name: rt
components:
  - {name: a, modes: [{name: failed, rate: 1.0, repair_rate: 3.0}]}
  - {name: b, modes: [{name: failed, rate: 1.0, repair_rate: 3.0}]}
state_space: {max_events: 1}
"""


def random_chain(text_or_spec, seed):
    """The chain of a spec with failure rates drawn in [0.2, 1.5] (repair in [0.5, 3])."""
    spec = text_or_spec if isinstance(text_or_spec, ms.Spec) else ms.loads_spec(text_or_spec)
    rng = np.random.default_rng(seed)
    spec = spec_with_rates(spec, {m.key: float(rng.uniform(0.2, 1.5)) for m in spec.modes})
    from dataclasses import replace

    comps = tuple(replace(c, modes=tuple(
        replace(m, repair_rate_per_time_unit=float(rng.uniform(0.5, 3.0)))
        if m.repair_rate_per_time_unit else m for m in c.modes)) for c in spec.components)
    return ms.build_chain(replace(spec, components=comps))


_SOLVED = {}


def solved(text, seed):
    """``(chain, symbolic solution)`` for a spec with random rates, computed once per test run."""
    key = (str(text), seed)
    if key not in _SOLVED:
        spec = ms.load_spec(text) if isinstance(text, Path) else ms.loads_spec(text)
        chain = random_chain(spec, seed)
        _SOLVED[key] = chain, ms.solve_symbolic(chain)
    return _SOLVED[key]


def assert_rel(actual, desired, rtol=RTOL):
    actual, desired = np.asarray(actual, float), np.asarray(desired, float)
    err = np.max(np.abs(actual - desired) / np.abs(desired))
    assert err <= rtol, f"max relative error {err:.3g} > {rtol:.1g}"


def dq(chain, mode_index, kind):
    """∂Q/∂rate of one mode, exactly: Q is linear in each rate."""
    rows, cols, rates, kinds, mode_of = chain.space.all_transitions()
    n = chain.n_states
    mode = chain.spec.modes[mode_index]
    base = mode.rate_per_time_unit if kind == 0 else mode.repair_rate_per_time_unit
    out = np.zeros((n, n))
    sel = (mode_of == mode_index) & (kinds == kind)
    for i, j, r in zip(rows[sel], cols[sel], rates[sel]):
        out[i, j] += r / base
        out[i, i] -= r / base
    return out


def frechet_sensitivity(chain, mode_index, kind, t):
    q = chain.generator.toarray()
    _, l = sla.expm_frechet(q * t, dq(chain, mode_index, kind) * t)
    return chain.initial @ l


class TestSolveSymbolic:
    def test_king_air_closed_forms(self):
        sol = ms.solve_symbolic(ms.build_chain(ms.load_spec(KING_AIR)))
        t = sol.t
        le, ru, ai = (sol.symbol(k) for k in ("left_engine.failed", "rudder.stuck",
                                              "ailerons.stuck"))
        assert {s.name for s in sol.symbols} == {"lambda_left_engine_failed",
                                                 "lambda_rudder_stuck", "lambda_ailerons_stuck"}
        assert sol.modes[le] == "left_engine.failed"
        assert sol.values[le] == 1.6e-5
        expected = {
            "nominal": sympy.exp(-(le + ru + ai) * t),
            "left_engine.failed": (1 - sympy.exp(-le * t)) * sympy.exp(-(ru + ai) * t),
            "ailerons.stuck+left_engine.failed+rudder.stuck":
                (1 - sympy.exp(-le * t)) * (1 - sympy.exp(-ru * t)) * (1 - sympy.exp(-ai * t)),
        }
        for label, want in expected.items():
            got = sol.probability(label)
            assert sympy.expand(got - want, power_exp=True) == 0, (label, got)
        # independent components: each state is a product, one factor per component
        assert sol.probability("ailerons.stuck+left_engine.failed+rudder.stuck").is_Mul

    @pytest.mark.parametrize("text,seed", [(KING_AIR, 1), (CASCADE, 2), (SEQUENCE, 3),
                                           (TRUNCATED, 4), (TWO_REPAIRABLE, 5), (UNIT, 6),
                                           (STATION, 7)])
    def test_agrees_with_numerical_solver(self, text, seed):
        # STATION: repair with truncation, no product form; the Laplace solution of
        # cycles of two states ({x, x + bus}) in one-way order (it took 28 s as one
        # fraction-free solve of the 9 x 9 resolvent, now about 1 s)
        chain, sol = solved(text, seed)
        num = ms.solve(chain, times=TIMES).probabilities
        sym = np.array([sol.evaluate(list(sol.probabilities), t) for t in TIMES])
        assert_rel(sym, num)
        assert_rel(sym.sum(axis=1), np.ones(len(TIMES)))

    def test_king_air_at_spec_rates(self):
        # regression: at t = 8 h, λt ~ 1e-5 and 1 - exp(-λt) in floating point lost
        # 4 digits (7e-12 relative); evaluate() writes it as -expm1(-λt)
        chain = ms.build_chain(ms.load_spec(KING_AIR))
        sol = ms.solve_symbolic(chain)
        times = [8.0, 20000.0, 43800.0]
        num = ms.solve(chain, times=times).probabilities
        sym = sol.evaluate(list(sol.probabilities), np.array(times)).T
        assert_rel(sym, num)

    def test_repairable_unit_closed_form(self):
        sol = ms.solve_symbolic(ms.build_chain(ms.loads_spec(UNIT)))
        lam, mu = sol.symbol("a.failed"), sol.symbol("a.failed", "repair")
        assert mu.name == "mu_a_failed" and sol.values[mu] == 0.1
        t = sol.t
        want = mu / (lam + mu) + lam / (lam + mu) * sympy.exp(-(lam + mu) * t)
        assert sympy.simplify(1 - sol.probability("a.failed") - want) == 0
        assert sol.method == "laplace"

    def test_method_names(self):
        assert solved(CASCADE, 2)[1].method == "dag"
        assert solved(TWO_REPAIRABLE, 5)[1].method == "product/laplace"
        assert solved(KING_AIR, 1)[1].method == "product/dag"
        assert solved(STATION, 7)[1].method == "laplace"

    def test_product_of_groups_linked_inside_by_cascades(self):
        # the numerical solver's split: a cascade links bus and pump, the valve is apart
        chain, sol = solved(GROUPS, 7)
        assert sol.method == "product/laplace"
        num = ms.solve(chain, times=TIMES).probabilities
        assert_rel(np.array([sol.evaluate(list(sol.probabilities), t) for t in TIMES]), num)

    def test_too_large_chain(self):
        text = "markovsys: 1\nname: big\ncomponents:\n" + "".join(
            f"  - {{name: c{i}, modes: [{{name: failed, rate: 1.0}}]}}\n" for i in range(6))
        chain = ms.build_chain(ms.loads_spec(text))
        with pytest.raises(SymbolicError, match="64 states, more than max_states = 40"):
            ms.solve_symbolic(chain)
        assert isinstance(SymbolicError("x"), ms.SolverError)

    def test_repair_chain_too_large(self):
        chain = ms.build_chain(ms.loads_spec(UNIT))
        with pytest.raises(SymbolicError, match="max_repair_states = 1"):
            ms.solve_symbolic(chain, max_repair_states=1)

    def test_repair_without_rational_poles(self):
        chain = ms.build_chain(ms.loads_spec(REPAIR_TRUNCATED))
        with pytest.raises(SymbolicError, match="no closed form.*degree 3"):
            ms.solve_symbolic(chain)

    def test_wrong_input(self):
        with pytest.raises(TypeError, match="Chain"):
            ms.solve_symbolic("spec.yaml")
        chain = ms.build_chain(ms.loads_spec(UNIT))
        with pytest.raises(SymbolicError, match="max_states must be a positive integer"):
            ms.solve_symbolic(chain, max_states=0)

    def test_unsimplified_is_equal(self):
        chain, b = solved(CASCADE, 2)
        a = ms.solve_symbolic(chain, simplify=False)
        assert_rel(a.evaluate(list(a.probabilities), 1.3), b.evaluate(list(b.probabilities), 1.3))


class TestConvolution:
    """Regression: equal exit rates (resonance) give t^n e^{-q t} terms."""

    def test_resonance(self):
        ring, x = _ring([sympy.Symbol("x")])
        out = _convolution_terms(x, 0, x)  # ∫_0^t e^{-x (t-s)} e^{-x s} ds = t e^{-x t}
        assert list(out) == [(x, 1)]
        assert out[(x, 1)].num == ring.one and not out[(x, 1)].den
        out = _convolution_terms(x, 2, x)  # ∫ s^2 ... = t^3/3 e^{-x t}
        assert out[(x, 3)].num == ring(sympy.Rational(1, 3))

    def test_distinct_rates(self):
        ring, x, y = _ring([sympy.Symbol("x"), sympy.Symbol("y")])
        out = _convolution_terms(x, 1, y)  # s e^{-x s}: e^{-x t}(t/d - 1/d^2), d = y - x
        assert set(out) == {(x, 1), (x, 0)}
        # 1/(y - x)^2 is kept as 1/(x - y)^2 over the monic factor x - y
        assert out[(x, 0)].num == -ring.one and out[(x, 0)].den == {x - y: 2}


class TestResidues:
    """The Taylor coefficients behind the residues of the Laplace solution, against
    sympy's series expansion (the poles of order 2 and 3 no test chain has)."""

    def test_factors_keep_their_constant(self):
        # factor_list's factors need not be monic (2a + b): the constant takes their
        # leading coefficients, so that the product is the polynomial again
        from sympy import QQ

        s, a, b = sympy.symbols("s a b")
        R = QQ[(s, a, b)]
        poly = R.from_sympy(6 * (2 * a + b) * (s + a) ** 2 * (3 * s + a))
        factors = [R.from_sympy(s + a)]
        coeff, powers = _monic_factors(poly, factors)
        assert powers[0] == 2 and len(factors) == 3 and all(f.LC == 1 for f in factors)
        back = R.one * coeff
        for k, m in powers.items():
            back = back * factors[k] ** m
        assert back == poly

    def test_taylor_and_quotient_at_a_repeated_root(self):
        from sympy import QQ

        s, a, b = sympy.symbols("s a b")
        R, K = QQ[(s, a, b)], QQ.frac_field(a, b)
        num = (s + 2 * b) * (s - a + 1)
        den = (s + a) ** 3 * (s + b)  # a pole of order 3 at s = -a
        rest = sympy.cancel(den / (s + a) ** 3)
        top = _taylor(R.from_sympy(num), R.from_sympy(-a), 3, K)
        bottom = _taylor(R.from_sympy(rest), R.from_sympy(-a), 3, K)
        e = sympy.Symbol("e")
        for poly, got in ((num, top), (rest, bottom)):
            want = sympy.Poly(sympy.expand(poly.subs(s, -a + e)), e).all_coeffs()[::-1] + [0] * 3
            assert [K.to_sympy(g) for g in got] == [sympy.expand(w) for w in want[:3]]
        quotient = _series_quotient(top, bottom)
        assert len(quotient) == 3
        for i, g in enumerate(quotient):
            c = sympy.diff(num / rest, s, i).subs(s, -a) / sympy.factorial(i)
            assert sympy.simplify(K.to_sympy(g) - c) == 0


class TestDerivatives:
    @pytest.mark.parametrize("text,seed", [(KING_AIR, 1), (CASCADE, 2), (TWO_REPAIRABLE, 5)])
    def test_agree_with_frechet_derivative(self, text, seed):
        chain, sol = solved(text, seed)
        index = {m.key: i for i, m in enumerate(chain.spec.modes)}
        t = 1.7
        # every state of the small chains; of the 24-state cascade chain the first, the
        # last and six drawn at random (each symbolic derivative costs about a second)
        states = np.arange(chain.n_states)
        if chain.n_states > 12:
            rng = np.random.default_rng(seed)
            states = np.unique(np.r_[0, chain.n_states - 1,
                                     rng.choice(chain.n_states, 6, replace=False)])
        derivs = [sol.derivatives(sol.probabilities[k]) for k in states]
        got = sol.evaluate([d[r.symbol] for r in sol.rates for d in derivs], t)
        got = got.reshape(len(sol.rates), len(states))
        for rate, row in zip(sol.rates, got):
            want = frechet_sensitivity(chain, index[rate.mode],
                                       0 if rate.kind == "failure" else 1, t)
            np.testing.assert_allclose(row, want[states], rtol=1e-10, atol=1e-14)

    def test_derivative_of_reliability(self):
        chain, sol = solved(CASCADE, 2)
        classes = ["up" if st.events <= 1 else "down" for st in chain.states]
        r = sol.reliability(classes, up=["up"])
        dr = sol.derivatives(r)
        i = 0
        want = frechet_sensitivity(chain, i, 0, 2.0)[[k for k, c in enumerate(classes)
                                                     if c == "up"]].sum()
        got = float(sol.evaluate(dr[sol.symbol(chain.spec.modes[i].key)], 2.0))
        assert abs(got - want) <= 1e-10 * abs(want)


class TestClassesAndMetrics:
    def setup_method(self):
        self.chain, self.sol = solved(CASCADE, 2)
        self.classes = ["operational" if st.events == 0 else
                        "degraded" if st.events == 1 else "loss" for st in self.chain.states]
        self.g = np.array([100.0 - 30.0 * st.events + 0.5 * i
                           for i, st in enumerate(self.chain.states)])

    def test_class_probabilities(self):
        got = self.sol.class_probabilities(self.classes, class_names=["operational",
                                                                      "degraded", "loss", "x"])
        assert got["x"] == 0
        p = ms.solve(self.chain, times=TIMES).probabilities
        want = ms.class_probabilities(p, self.classes)
        for name in ("operational", "degraded", "loss"):
            assert_rel([self.sol.evaluate(got[name], t) for t in TIMES], want[name])

    def test_reliability(self):
        r = self.sol.reliability(self.classes, up=["operational", "degraded"])
        p = ms.solve(self.chain, times=TIMES).probabilities
        assert_rel(self.sol.evaluate(r, np.array(TIMES)),
                   ms.reliability(p, self.classes, up=["operational", "degraded"]))

    def test_wrong_number_of_classes(self):
        with pytest.raises(SymbolicError, match="classes given"):
            self.sol.reliability(["up"], up=["up"])

    def test_expected_performance(self):
        eg = self.sol.expected_performance(list(self.g))
        p = ms.solve(self.chain, times=TIMES).probabilities
        assert_rel(self.sol.evaluate(eg, np.array(TIMES)), ms.expected_performance(p, self.g))

    def test_expected_performance_with_symbols_and_unknown(self):
        chain = ms.build_chain(ms.load_spec(KING_AIR))
        sol = ms.solve_symbolic(chain)
        ps = sympy.Symbol("Ps_nominal")
        eg = sol.expected_performance({"nominal": ps, "left_engine.failed": float("nan")})
        assert eg == ps * sol.probability("nominal")
        with pytest.raises(SymbolicError, match="no state labelled"):
            sol.expected_performance({"nominl": 1.0})

    def test_interval_averages(self):
        durations = [0.5, 2.0]
        avg = self.sol.interval_averages(durations)
        want = ms.interval_averages(self.chain, durations).probabilities
        got = np.array([[float(self.sol.evaluate(e)) for e in row] for row in avg])
        assert_rel(got, want)

    def test_expected_availability(self):
        durations, at_least = [0.5, 2.0], [80.0, 50.0]
        ea = self.sol.expected_availability(durations, list(self.g), at_least)
        assert ea.free_symbols <= set(self.sol.symbols)
        want = ms.expected_availability(ms.interval_averages(self.chain, durations).probabilities,
                                        durations, self.g, at_least)
        assert_rel(float(self.sol.evaluate(ea)), want)
        # its derivatives are closed forms too
        d = self.sol.derivatives(ea)
        assert set(d) == set(self.sol.symbols)

    def test_expected_availability_needs_numbers(self):
        g = [sympy.Symbol(f"G{k}") for k in range(self.chain.n_states)]
        with pytest.raises(SymbolicError, match="numeric performance"):
            self.sol.expected_availability([1.0], g, [0.0])

    def test_bad_durations(self):
        with pytest.raises(SymbolicError, match="durations must be > 0"):
            self.sol.interval_averages([1.0, 0.0])


class TestEvaluate:
    def test_vectorised_and_overrides(self):
        sol = ms.solve_symbolic(ms.build_chain(ms.loads_spec(UNIT)))
        p = sol.probability("nominal")
        v = sol.evaluate(p, np.array([0.0, 1.0, 10.0]))
        assert v.shape == (3,) and v[0] == 1.0
        v2 = sol.evaluate(p, 10.0, rates={"a.failed": 0.5, "mu_a_failed": 0.5})
        assert abs(float(v2) - (0.5 + 0.5 * np.exp(-10.0))) < 1e-15
        f = sol.lambdify(p)
        assert abs(f(10.0, 0.5, 0.5) - float(v2)) < 1e-15
        with pytest.raises(SymbolicError, match="unknown rate"):
            sol.evaluate(p, 1.0, rates={"nope": 1.0})


class TestFormatSymbolic:
    def setup_method(self):
        self.sol = ms.solve_symbolic(ms.build_chain(ms.load_spec(KING_AIR)))

    def test_text(self):
        text = format_symbolic(self.sol)
        assert "lambda_left_engine_failed = 1.6e-05 /h  (left_engine.failed, failure)" in text
        assert "p[nominal](t) = exp(-" in text
        assert text.count("\np[") == 8

    def test_latex(self):
        tex = format_symbolic(self.sol, fmt="latex")
        assert r"\begin{align*}" in tex and r"\end{align*}" in tex
        assert r"\lambda_{\mathrm{left\_engine.failed}}" in tex
        assert r"p_{\mathrm{nominal}}(t) &= e^{" in tex

    def test_markdown_with_extra(self):
        classes = ["ok"] * 7 + ["loss"]
        r = self.sol.reliability(classes, up=["ok"])
        md = format_symbolic(self.sol, fmt="markdown", expressions={"R(t)": r})
        assert "| `nominal` | $p(t) = " in md
        assert "| R(t) | $" in md
        assert "| $\\lambda_{\\mathrm{rudder.stuck}}$ | `rudder.stuck` | failure | 2e-06 |" in md

    def test_unknown_format(self):
        with pytest.raises(SymbolicError, match="unknown format 'html'"):
            format_symbolic(self.sol, fmt="html")


class TestCli:
    def write(self, tmp_path, text):
        path = tmp_path / "spec.yaml"
        path.write_text(text)
        return str(path)

    def test_symbolic_text_without_numerical_solve(self, tmp_path, capsys):
        # no mission.times: a numerical solve would fail, so --symbolic must not do one
        spec = self.write(tmp_path, UNIT)
        assert main(["solve", spec, "--symbolic"]) == 0
        out = capsys.readouterr().out
        assert "p[nominal](t) = (lambda_a_failed*exp(-t*(lambda_a_failed + mu_a_failed))" in out
        assert main(["solve", spec, "--symbolic", "--format", "text"]) == 0

    def test_symbolic_latex(self, capsys):
        assert main(["solve", str(KING_AIR), "--symbolic", "--format", "latex"]) == 0
        out = capsys.readouterr().out
        assert r"\begin{align*}" in out and r"\lambda_{\mathrm{rudder.stuck}}" in out

    def test_symbolic_markdown(self, capsys):
        assert main(["solve", str(KING_AIR), "--symbolic", "--format", "markdown"]) == 0
        assert "| state | closed form |" in capsys.readouterr().out

    def test_errors(self, tmp_path, capsys):
        assert main(["solve", str(KING_AIR), "--symbolic", "--format", "json"]) == 2
        assert "--symbolic prints text, latex or markdown" in capsys.readouterr().err
        assert main(["solve", str(KING_AIR), "--format", "latex"]) == 2
        assert "needs --symbolic" in capsys.readouterr().err
        spec = self.write(tmp_path, REPAIR_TRUNCATED)
        assert main(["solve", spec, "--symbolic"]) == 2
        assert "no closed form" in capsys.readouterr().err

    def test_numerical_text_is_table(self, capsys):
        assert main(["solve", str(KING_AIR), "--format", "text"]) == 0
        assert "(total)" in capsys.readouterr().out
