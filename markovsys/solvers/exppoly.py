"""The algebra of the closed forms of :mod:`markovsys.solvers.symbolic`: exact exponential
polynomials ``Σ_i c_i t^{n_i} exp(-a_i t)`` whose coefficients and exponents are rational
functions of the rate symbols.

* the rate symbols of a chain and its generator entries as exact rational multiples of them;
* no repair (a DAG): states in topological order by variation of constants
  (:func:`_solve_dag`, SHARPE's closed form [Sahner1996]_);
* with repair: the Laplace resolvent over ``QQ[s, rates]`` block by block and its partial
  fractions by residues (:func:`_solve_laplace`);
* the simplification of the terms into readable sums and products.

The assumptions and methods are stated in the docstring of
:mod:`markovsys.solvers.symbolic`, whose :func:`~markovsys.solvers.symbolic.solve_symbolic`
is the entry point; nothing here is public beyond :class:`SymbolicError` and
:class:`RateSymbol`, both re-exported there.

References
----------
.. [Sahner1996] R. A. Sahner, K. S. Trivedi, A. Puliafito, "Performance and
   Reliability Analysis of Computer Systems: An Example-Based Approach Using the
   SHARPE Software Package", Kluwer, 1996 (exponential polynomials).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Mapping

import numpy as np
import sympy
from sympy import QQ
from sympy.polys.matrices import DomainMatrix

from ..chain.generator import Chain
from ..errors import SymbolicError

__all__ = ["SymbolicError", "RateSymbol"]


@dataclass(frozen=True)
class RateSymbol:
    """A rate symbol and what it stands for.

    Attributes
    ----------
    symbol : sympy.Symbol
        ``lambda_<component>_<mode>`` or ``mu_<component>_<mode>`` (positive).
    mode : str
        The mode key ``component.mode``.
    kind : {"failure", "repair"}
    value : float
        The rate in the spec, per ``Spec.time_unit``.
    """

    symbol: sympy.Symbol
    mode: str
    kind: str
    value: float

    @property
    def latex(self) -> str:
        """LaTeX name, e.g. ``\\lambda_{\\mathrm{rudder.stuck}}``."""
        base = r"\lambda" if self.kind == "failure" else r"\mu"
        return base + r"_{\mathrm{" + self.mode.replace("_", r"\_") + "}}"


# ---------------------------------------------------------------- helpers
def _numeric_form(expr):
    """``expr`` with every ``±(1 - exp(x))`` written as ``∓expm1(x)`` (no cancellation)."""
    from sympy.codegen.cfunctions import expm1

    expr = sympy.sympify(expr)

    def target(e):
        if not e.is_Add or len(e.args) != 2:
            return False
        c, rest = e.as_coeff_Add()
        return abs(c) == 1 and isinstance(-c * rest, sympy.exp)

    def rewrite(e):
        c, rest = e.as_coeff_Add()
        return -c * expm1((-c * rest).args[0])

    return expr.replace(target, rewrite)


def _number(v):
    """A sympy value for a number or expression; ``None`` for unknown (None/nan)."""
    if v is None:
        return None
    if isinstance(v, sympy.Basic):
        return v
    if isinstance(v, (int, np.integer)):
        return sympy.Integer(int(v))
    x = float(v)
    if math.isnan(x):
        return None
    if not math.isfinite(x):
        raise SymbolicError(f"values must be finite, got {v!r}")
    if x.is_integer() and abs(x) < 2 ** 53:
        return sympy.Integer(int(x))
    return sympy.Float(x)


def _exact(x: float) -> sympy.Rational:
    """The rational a float coefficient stands for (``0.6000000000000001`` -> 3/5)."""
    r = Fraction(x).limit_denominator(10 ** 9)
    if abs(float(r) - x) <= 1e-13 * abs(x):
        return sympy.Rational(r.numerator, r.denominator)
    r = Fraction(x)
    return sympy.Rational(r.numerator, r.denominator)


def _symbol_names(spec):
    """``lambda_comp_mode`` names, disambiguated with ``__`` where two would collide."""
    plain = {m.key: f"{m.component}_{m.name}" for m in spec.modes}
    seen: dict[str, int] = {}
    for v in plain.values():
        seen[v] = seen.get(v, 0) + 1
    return {m.key: (plain[m.key] if seen[plain[m.key]] == 1 else f"{m.component}__{m.name}")
            for m in spec.modes}


def _rate_symbols(chain: Chain) -> tuple[RateSymbol, ...]:
    spec = chain.spec
    names = _symbol_names(spec)
    fails, reps = [], []
    for m in spec.modes:
        fails.append(RateSymbol(sympy.Symbol(f"lambda_{names[m.key]}", positive=True),
                                m.key, "failure", m.rate_per_time_unit))
        if m.repair_rate_per_time_unit:
            reps.append(RateSymbol(sympy.Symbol(f"mu_{names[m.key]}", positive=True),
                                   m.key, "repair", m.repair_rate_per_time_unit))
    return tuple(fails + reps)


def _symbolic_transitions(chain: Chain, rates: tuple[RateSymbol, ...]):
    """Off-diagonal generator entries ``{(i, j): coefficient * symbol}`` as sympy exprs."""
    spec = chain.spec
    sym = {(r.mode, r.kind): r.symbol for r in rates}
    edges: dict[tuple[int, int], sympy.Expr] = {}
    # the flow into 'truncated' as one transition per (source, mode, kind)
    for i, j, rate, kind, m in zip(*chain.space.all_transitions()):
        i, j = int(i), int(j)
        if i == j:
            continue
        mode = spec.modes[int(m)]
        if kind == 0:
            base, x = mode.rate_per_time_unit, sym[(mode.key, "failure")]
        else:
            repair = mode.repair_rate_per_time_unit
            assert repair is not None  # a repair transition comes from a repairable mode
            base, x = repair, sym[(mode.key, "repair")]
        edges[(i, j)] = edges.get((i, j), 0) + _exact(float(rate) / base) * x
    return edges


def _topological_order(n, edges):
    """Kahn's algorithm; ``None`` if the graph has a cycle."""
    indeg = [0] * n
    succ: list[list[int]] = [[] for _ in range(n)]
    for i, j in edges:
        succ[i].append(j)
        indeg[j] += 1
    ready = [k for k in range(n) if indeg[k] == 0]
    order = []
    while ready:
        k = ready.pop()
        order.append(k)
        for j in succ[k]:
            indeg[j] -= 1
            if indeg[j] == 0:
                ready.append(j)
    return order if len(order) == n else None


class _Coef:
    """A coefficient ``num / Π f^e``: a polynomial of the rates over a product of known
    irreducible factors (``den`` maps monic factor -> exponent).

    Sums bring terms to the common denominator by multiplying with the missing
    factors, and :meth:`reduced` divides the known factors out again, so no
    multivariate gcd is ever computed (sympy's heuristic gcd is what makes a
    rational-function field too slow beyond a dozen states).
    """

    __slots__ = ("num", "den")

    def __init__(self, num, den=None):
        self.num = num
        self.den = den or {}

    def __bool__(self):
        return bool(self.num)

    def __add__(self, other):
        if not other.num:
            return self
        if not self.num:
            return other
        den = dict(self.den)
        for f, e in other.den.items():
            den[f] = max(den.get(f, 0), e)
        a, b = self.num, other.num
        for f, e in den.items():
            da, db = e - self.den.get(f, 0), e - other.den.get(f, 0)
            if da:
                a = a * f ** da
            if db:
                b = b * f ** db
        return _Coef(a + b, den)

    def times(self, other):
        """The product with another :class:`_Coef`."""
        den = dict(self.den)
        for f, e in other.den.items():
            den[f] = den.get(f, 0) + e
        return _Coef(self.num * other.num, den)

    def scaled(self, poly):
        """The product with a polynomial."""
        return _Coef(self.num * poly, self.den)

    def reduced(self):
        """Divide the numerator by the denominator's factors wherever it can."""
        num = self.num
        if not num:
            return _Coef(num)
        den = {}
        for f, e in self.den.items():
            while e:
                q, r = num.div(f)
                if r:
                    break
                num, e = q, e - 1
            if e:
                den[f] = e
        return _Coef(num, den)

    def numerator_over(self, den):
        """The numerator over the (larger) denominator ``den``."""
        num = self.num
        for f, e in den.items():
            extra = e - self.den.get(f, 0)
            if extra:
                num = num * f ** extra
        return num

    @classmethod
    def from_fraction(cls, c, ring):
        """From an element of ``QQ(rates)`` (denominator factored once)."""
        num = ring.from_dict(dict(c.numer.terms()))
        den: dict[Any, int] = {}
        if not c.denom.is_ground:
            content, factors = c.denom.factor_list()
            scale = ring(content)
            for f, e in factors:
                f = ring.from_dict(dict(f.terms()))
                scale = scale * ring(f.LC) ** e
                den[f.monic()] = den.get(f.monic(), 0) + e
            num = num.quo_ground(scale.LC)
        else:
            num = num.quo_ground(c.denom.LC)
        return cls(num, den)


def _convolution_terms(a, n, q):
    """Terms of ``∫_0^t e^{-q (t-s)} s^n e^{-a s} ds`` except the one in ``e^{-q t}``.

    With ``d = q - a ≠ 0``, integrating by parts n times gives
    ``e^{-a t} Σ_{i=0}^{n} (-1)^i n!/(n-i)! t^{n-i} / d^{i+1} - (-1)^n n!/d^{n+1} e^{-q t}``;
    with ``a = q`` (resonance) the integral is ``t^{n+1}/(n+1) e^{-q t}``
    ([Sahner1996]_: exponential polynomials are closed under convolution). The
    ``e^{-q t}`` term (``t^0``) is left out: :func:`_solve_dag` gets it from the
    initial condition, after the other coefficients have been reduced.

    Returns
    -------
    dict of (exponent, power) to _Coef
    """
    ring = q.ring
    if a == q:
        return {(q, n + 1): _Coef(ring(QQ(1, n + 1)))}
    d = q - a
    lead = d.LC
    f = None if d.is_ground else d.monic()
    out = {}
    fact_n = math.factorial(n)
    for i in range(n + 1):
        c = ring(QQ((-1) ** i * (fact_n // math.factorial(n - i))) / lead ** (i + 1))
        out[(a, n - i)] = _Coef(c) if f is None else _Coef(c, {f: i + 1})
    return out


def _solve_dag(order, n, edges, p0, ring):
    """Exponential-polynomial terms of each state, in topological order (no repair).

    ``p_k(t) = δ_k0 e^{-q_k t} + Σ_j r_jk ∫_0^t e^{-q_k (t-s)} p_j(s) ds``. The
    coefficients of every exponent but ``q_k`` follow from the convolution; the
    coefficient of ``e^{-q_k t}`` is then ``p_k(0)`` minus the others at ``t = 0``.
    Done this way, it is a sum of already reduced coefficients (for independent
    components ``±1``), not a sum over every ancestor with distinct denominators.

    ``edges`` maps ``(i, j)`` to the rate (a polynomial of the rates); ``p0`` are
    the initial probabilities (ground polynomials).
    """
    exit_rate = [ring.zero] * n
    preds: list[list] = [[] for _ in range(n)]
    for (i, j), r in edges.items():
        exit_rate[i] = exit_rate[i] + r
        preds[j].append((i, r))
    terms: list[dict] = [dict() for _ in range(n)]
    cache: dict = {}
    for k in order:
        q = exit_rate[k]
        acc: dict = {}
        for j, r in preds[k]:
            for (a, m), c in terms[j].items():
                key = (a, m, q)
                conv = cache.get(key)
                if conv is None:
                    conv = cache[key] = _convolution_terms(a, m, q)
                rc = c.scaled(r)
                for tk, cc in conv.items():
                    add = rc.times(cc)
                    acc[tk] = acc[tk] + add if tk in acc else add
        out = {tk: c.reduced() for tk, c in acc.items()}
        tail = _Coef(p0[k])
        for (a, m), c in out.items():
            if m == 0 and a != q:
                tail = tail + _Coef(-c.num, c.den)
        out[(q, 0)] = tail.reduced()
        terms[k] = {tk: c for tk, c in out.items() if c}
    return terms


def _monic_factors(poly, factors: list) -> tuple:
    """``poly = constant * prod(factors[k] ** power)``: ``(constant, {k: power})``, every
    factor made monic and added to ``factors`` if it is new there."""
    coeff, found = poly.factor_list()
    out: dict = {}
    for f, m in found:
        coeff = coeff * f.LC ** m
        f = f.monic()
        if f not in factors:
            factors.append(f)
        out[factors.index(f)] = out.get(factors.index(f), 0) + m
    return coeff, out


def _resolvent(rows, edges, p0, R):
    """``x = p(0) (sI - Q)^{-1}`` as ``(numerator, denominator)`` pairs in ``R``, and the
    distinct irreducible factors (in ``s``) of the denominators.

    ``rows`` is ``(sI - Q)^T`` over ``R``. The system is solved block by block: the
    strongly connected components of the transition graph in topological order, each
    from the inflow of the components before it. A block's denominator is its own
    determinant, and every denominator is kept as a product of known irreducible
    factors, so that fractions add without polynomial gcds: a chain whose cycles are
    small (repair of a few modes, the rest one-way) never meets the expression swell
    of one fraction-free solve of the whole matrix (a chain that is one component is
    that one solve).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(rows)
    ij = np.array(list(edges), dtype=np.int64).reshape(-1, 2)
    n_comp, label = connected_components(
        coo_matrix((np.ones(len(ij)), (ij[:, 0], ij[:, 1])), shape=(n, n)),
        directed=True, connection="strong")
    order = _topological_order(n_comp, {(label[i], label[j]) for i, j in ij
                                        if label[i] != label[j]})
    members: list[list[int]] = [[] for _ in range(n_comp)]
    for k in range(n):
        members[label[k]].append(k)
    inflow: list[list] = [[] for _ in range(n)]
    for (i, j), r in edges.items():
        if label[i] != label[j]:
            inflow[j].append((i, R.from_sympy(r)))
    factors: list = []  # distinct monic irreducible factors; a denominator is {index: power}

    def times(e: dict):
        out = R.one
        for k, m in e.items():
            out = out * factors[k] ** m
        return out

    def over(e: dict, common: dict):
        return times({k: m - e.get(k, 0) for k, m in common.items() if m > e.get(k, 0)})

    x: list = [None] * n
    for c in order:
        block = members[c]
        terms = [[(R.from_sympy(p0[j]), {})] + [(r * x[i][0], x[i][1]) for i, r in inflow[j]]
                 for j in block]
        common: dict = {}
        for t in terms:
            for _, e in t:
                for k, m in e.items():
                    common[k] = max(common.get(k, 0), m)
        rhs = [sum((num * over(e, common) for num, e in t), R.zero) for t in terms]
        a = DomainMatrix([[rows[j][i] for i in block] for j in block], (len(block),) * 2, R)
        num, den = a.solve_den(DomainMatrix([[v] for v in rhs], (len(block), 1), R))
        coeff, e = _monic_factors(den, factors)
        for k, m in common.items():
            e[k] = e.get(k, 0) + m
        for j, row in zip(block, num.to_list()):
            x[j] = (row[0].quo_ground(coeff), e)
    return ([(v, times(e)) for v, e in x],
            [f for f in factors if f.degree(0) > 0])


def _taylor(poly, root, m: int, K) -> list:
    """The Taylor coefficients of orders ``0 ... m-1`` at ``s = root`` of ``poly`` (in
    ``QQ[s, rates]``, ``s`` its first generator; ``root`` a polynomial of the rates), in
    ``K = QQ(rates)``: ``m`` rounds of Horner's synthetic division by ``s - root``,
    polynomial arithmetic only."""
    coeffs = [poly.coeff_wrt(0, k) for k in range(max(poly.degree(0), 0) + 1)]
    ring = K.field.ring
    out = []
    for _ in range(m):
        acc, quotient = poly.ring.zero, []
        for c in reversed(coeffs):
            acc = acc * root + c
            quotient.append(acc)
        value = quotient.pop() if quotient else acc  # past the degree: 0
        out.append(K.field.new(ring.from_dict({mon[1:]: c for mon, c in value.terms()})))
        coeffs = quotient[::-1]
    return out


def _series_quotient(top: list, bottom: list) -> list:
    """The first ``len(top)`` Taylor coefficients of ``top / bottom`` (``bottom[0] != 0``)."""
    out: list = []
    for i, t in enumerate(top):
        for j in range(i):
            t = t - out[j] * bottom[i - j]
        out.append(t / bottom[0])
    return out


def _solve_laplace(n, edges, p0, syms, ring):
    """Exponential-polynomial terms by residues of ``p(0) (sI - Q)^{-1}`` (with repair).

    The system ``(sI - Q)^T x = p(0)^T`` is solved over ``QQ[s, rates]`` by
    :func:`_resolvent`; for each state, ``x_k = N_k / D_k`` is expanded at each root ``r`` of ``D_k``
    (of multiplicity ``m``): with ``x_k = G / (s - r)^m``, the inverse transform is
    ``Σ_i G^{(i)}(r) / i! · t^{m-1-i} / (m-1-i)! · e^{r t}``.
    """
    s = sympy.Dummy("s")
    R = QQ[(s, *syms)]
    K = QQ.frac_field(*syms)
    exit_rate = [sympy.Integer(0)] * n
    for (i, _), r in edges.items():
        exit_rate[i] += r
    rows = [[R.zero] * n for _ in range(n)]
    for k in range(n):
        rows[k][k] = R.from_sympy(s + exit_rate[k])
    for (i, j), r in edges.items():
        rows[j][i] = rows[j][i] - R.from_sympy(r)
    fractions, s_factors = _resolvent(rows, edges, p0, R)
    for f in s_factors:
        if f.degree(0) > 1:
            raise SymbolicError(
                "no closed form with rational exponents: the characteristic polynomial of the "
                f"generator has an irreducible factor of degree {f.degree(0)} in s, so some "
                "eigenvalues are not rational functions of the rates (typical when repair is "
                "combined with truncation, cascades or an unrepaired mode of the same "
                "component); use the numerical solver markovsys.solve")
    terms: list[dict] = []
    for k in range(n):
        num, q = fractions[k]
        acc: dict = {}
        rest = q
        for f in s_factors if num else ():
            m = 0
            while True:
                quo, rem = rest.div(f)
                if rem:
                    break
                rest, m = quo, m + 1
            if m == 0:
                continue
            # f = alpha s + beta has the root r = -beta/alpha
            alpha = K.from_sympy(R.to_sympy(f.coeff_wrt(0, 1)))
            beta = K.from_sympy(R.to_sympy(f.coeff_wrt(0, 0)))
            root = -beta / alpha
            if not root.denom.is_ground:
                raise SymbolicError(f"internal: the pole {K.to_sympy(root)} is not a "
                                    "polynomial of the rates")
            a = ring.from_dict(dict((-root).numer.terms())).quo_ground((-root).denom.LC)
            # the Taylor coefficients at the root of num and of q / f^m
            r = R.from_sympy(K.to_sympy(root))
            top, bottom = _taylor(num, r, m, K), _taylor(q.exquo(f ** m), r, m, K)
            for i, g_i in enumerate(_series_quotient(top, bottom)):
                coeff = g_i / alpha ** m / math.factorial(m - 1 - i)
                key = (a, m - 1 - i)
                c = _Coef.from_fraction(coeff, ring)
                acc[key] = (acc[key] + c).reduced() if key in acc else c
        if num and rest.degree(0) > 0:
            raise SymbolicError("internal: a pole of the resolvent was not found among the "
                                "factors of its denominator")
        terms.append({tk: c for tk, c in acc.items() if c})
    return terms


def _as_ring(poly, R):
    """A polynomial of ``QQ(s, rates)``'s ring as an element of ``R = QQ[s, rates]``."""
    return R.ring.from_dict(dict(poly.terms()))


def _linear_exponent(a, n_syms):
    """Integer coefficients ``c`` with ``a = Σ c_i x_i``, ``c_i >= 0``; ``None`` otherwise.

    ``exp(-a t)`` is then the monomial ``Π E_i^{c_i}`` in ``E_i = exp(-x_i t)``.
    """
    out = [0] * n_syms
    for monom, coeff in a.terms():
        if sum(monom) != 1 or coeff <= 0 or coeff != int(coeff):
            return None
        out[monom.index(1)] = int(coeff)
    return out


#: Polynomials with more terms are not factored (multivariate factorisation grows fast).
FACTOR_MAX_TERMS = 64


def _factored(poly):
    """A polynomial of the rates as a sympy product of its irreducible factors."""
    if poly.is_ground:
        return QQ.to_sympy(poly.LC) if poly else sympy.Integer(0)
    if len(poly) > FACTOR_MAX_TERMS:
        return poly.as_expr()
    content, factors = poly.factor_list()
    return sympy.Mul(QQ.to_sympy(content), *[f.as_expr() ** e for f, e in factors])


def _den_expr(den):
    return sympy.Mul(*[f.as_expr() ** e for f, e in den.items()])


def _coefficient(c):
    """A :class:`_Coef` as a sympy expression, numerator factored."""
    return _factored(c.num) / _den_expr(c.den)


def _sum_form(raw, t):
    return sympy.Add(*[_coefficient(c) * t ** n * sympy.exp(-(t * a.as_expr()))
                       for (a, n), c in raw.items()])


def _simplify_terms(raw, ring, t, groups: Mapping[sympy.Symbol, str]):
    """The shorter of the factored form and the sum of factored terms.

    The factored form writes ``exp(-x t)`` as a generator ``E_x`` so that the
    exponential polynomial becomes a polynomial in ``t``, the ``E_x`` and the
    rates, multiplied by the common denominator of its coefficients, and
    factors it over QQ (for independent components the result is a product of
    one factor per component); the exponentials of one component are then
    merged back into one.
    """
    if not raw:
        return sympy.Integer(0)
    simple = _sum_form(raw, t)
    syms = list(ring.symbols)
    ns = len(syms)
    exps = {a: _linear_exponent(a, ns) for a, _ in raw}
    others = [a for a, v in exps.items() if v is None]
    e_syms = [sympy.Dummy(f"E_{x}") for x in syms]
    f_syms = [sympy.Dummy("F") for _ in others]
    P, *_ = _ring([t, *e_syms, *f_syms, *syms])
    den: dict = {}
    for c in raw.values():
        for f, e in c.den.items():
            den[f] = max(den.get(f, 0), e)
    coeffs: dict = {}
    for (a, n), c in raw.items():
        part = exps[a]
        if part is None:
            part = [0] * ns
            hot = [1 if o == a else 0 for o in others]
        else:
            hot = [0] * len(others)
        for monom, coeff in c.numerator_over(den).terms():
            key = (n, *part, *hot, *monom)
            coeffs[key] = coeffs.get(key, 0) + coeff
    poly = P.from_dict({k: v for k, v in coeffs.items() if v})
    if len(poly) > FACTOR_MAX_TERMS:
        return simple
    content, factors = poly.factor_list()
    back = {e: sympy.exp(-(t * x)) for x, e in zip(syms, e_syms)}
    back.update({f: sympy.exp(-(t * a.as_expr())) for a, f in zip(others, f_syms)})
    fac = sympy.Mul(QQ.to_sympy(content), *[f.as_expr().xreplace(back) ** e
                                           for f, e in factors]) / _den_expr(den)
    fac = _positive_factors(_group_exponentials(fac, t, groups))
    # products of exponentials count as one exponential: exp(-a t) exp(-b t) is the
    # readable form for independent components
    size = sympy.count_ops(sympy.powsimp(fac, combine="exp"))
    return fac if size <= sympy.count_ops(simple) + 1 else simple


def _ring(symbols):
    from sympy.polys.rings import ring

    return ring(symbols, QQ)


def _positive_factors(expr):
    """``-(-1 + e)`` -> ``(1 - e)``: flip the factors of a product whose constant is negative."""
    if expr.is_Pow:
        expr = sympy.Mul(1, expr, evaluate=False)
    if not expr.is_Mul:
        return expr
    sign, args = 1, []
    for a in expr.args:
        base, power = a.as_base_exp()
        if base.is_Add and power.is_Integer and power > 0:
            const, _ = base.as_coeff_Add()
            if const.is_negative:
                a = (-base) ** power
                sign = sign * (-1) ** int(power)
        args.append(a)
    return sympy.Mul(sign, *args) if sign == 1 else -sympy.Mul(*args)


def _group_exponentials(expr, t, groups):
    """Merge the ``exp`` factors of each product that belong to the same component."""
    if not expr.args:
        return expr
    args = [_group_exponentials(a, t, groups) for a in expr.args]
    if not expr.is_Mul:
        return expr.func(*args)
    keep: list[sympy.Expr] = []
    by_group: dict[Any, list[sympy.Expr]] = {}
    for a in args:
        base, ex = a.as_base_exp()
        if isinstance(a, sympy.exp) or (base == sympy.E):
            arg = a.exp if isinstance(a, sympy.exp) else ex
            comps = {groups.get(x, x) for x in arg.free_symbols - {t}}
            if len(comps) == 1:
                by_group.setdefault(next(iter(comps)), []).append(arg)
                continue
        keep.append(a)
    for args_ in by_group.values():
        keep.append(sympy.exp(sympy.factor(sympy.Add(*args_))))
    return sympy.Mul(*keep)


def _integrate(terms, lo, hi):
    """``∫_lo^hi Σ c t^n e^{-a t} dt`` exactly (antiderivative of each term)."""

    def anti(a, n, x):
        if a == 0:
            return x ** (n + 1) / (n + 1)
        fact_n = math.factorial(n)
        poly = sympy.Add(*[sympy.Integer(fact_n // math.factorial(n - i)) * x ** (n - i)
                           / a ** (i + 1) for i in range(n + 1)])
        return -sympy.exp(-a * x) * poly

    return sympy.Add(*[c * (anti(a, n, hi) - anti(a, n, lo)) for a, n, c in terms])


def _conditions(all_coeffs):
    """Denominator factors that can vanish at positive rates (mixed-sign coefficients)."""
    seen = {}
    for c in all_coeffs:
        for f in c.den:
            coeffs = [float(x) for x in f.coeffs()]
            if all(x > 0 for x in coeffs) or all(x < 0 for x in coeffs):
                continue
            seen[f] = True
    return tuple(f.as_expr() for f in seen)
