"""Failure-rate sensitivities: exact derivatives of p(t), interval averages, EG and EA.

The aim of [Agte2010]_ (their section on sensitivity analysis) is to find which
elements drive system loss and expected performance. For the failure rates
this module gives the *exact* derivatives, with the paper's +10 % forward
difference beside them.

Assumptions
-----------
Every transition rate of the generator is linear in each rate parameter: a
failure transition of mode ``m`` has rate ``w * lambda_m * p`` (``w`` working
units, ``p`` a cascade probability) and a repair transition ``n * mu_m``
(:mod:`markovsys.chain.statespace`). So ``Q = Q_rest + lambda_m E_m`` with
``E_m = dQ/dlambda_m`` independent of ``lambda_m`` (:func:`generator_derivative`),
and ``lambda_m E_m`` is the *partial generator* of mode ``m`` (its transitions
only). The behavioural results ``G_k`` do not depend on the rates.

The derivative
--------------
With ``p(t) = p(0) exp(Q t)``,

    dp(t)/dlambda = p(0) L(Q t, E t),

where ``L(A, E)`` is the Fréchet derivative of the matrix exponential at ``A``
in the direction ``E``. Three ways to compute it are offered (``method``):

``"block"`` (dense; the default for small chains)
    The block identity of Najfeld & Havel (1995) [NajfeldHavel1995]_,
    ``exp([[A, E], [0, A]]) = [[exp(A), L(A, E)], [0, exp(A)]]``, applied to
    the scaled step ``h = t / 2^s`` (``||Q h|| <= 1/2``) and followed by ``s``
    doublings ``L(2h) = e(h) L(h) + L(h) e(h)``, ``e(2h) = e(h)^2`` with
    ``e`` projected back onto the stochastic matrices after every square, as
    :func:`markovsys.solvers.numeric.expm_generator` does; this keeps stiff chains
    (``||Q|| t`` of 1e8, fast repair) exact.
``"frechet"`` (dense)
    :func:`scipy.linalg.expm_frechet`, the algorithm of Al-Mohy & Higham
    (2009) [AlMohyHigham2009]_.
``"sparse"`` (large chains)
    The augmented linear system ``d/dt [p, dp] = [p, dp] [[Q, E], [0, Q]]``
    propagated with :func:`scipy.sparse.linalg.expm_multiply` (Al-Mohy &
    Higham, 2011), which never forms a dense matrix. Its cost grows with
    ``||Q|| t`` (about that many sparse products), so a stiff chain over a long
    time (fast repair, ``||Q|| t`` of 1e6) is far cheaper with a dense method
    when it is small enough.

The scaled direction ``lambda E`` is used internally (it has the norm of the
rates, not of ``1/lambda``), which gives the *logarithmic* derivative
``lambda dp/dlambda`` directly; per-unit derivatives divide by ``lambda``.

Interval averages ``(1/T) ∫ p dt`` (the probabilities of eq. 1) are
differentiated through Van Loan's augmented matrix ``[[Q, I], [0, 0]]``, whose
exponential holds ``exp(Q T)`` and ``∫_0^T exp(Q s) ds``: its Fréchet
derivative in the direction ``[[E, 0], [0, 0]]`` holds their derivatives.

EG (eq. 2) and EA (eq. 1) are linear in the probabilities for fixed ``G_k``
and fixed classes, so their derivatives are ``dp/dlambda . G`` and sums of
``d(avg p)/dlambda`` over the available states.

Importance
----------
:func:`importance_ranking` ranks the failure modes by the change in the
probability of a loss class (and in EG) when the mode's rate is raised by the
perturbation (+10 % by default), computed by re-solving the chain.

Examples
--------
>>> import markovsys as ms
>>> spec = ms.loads_spec('''
... markovsys: 1
... name: unit
... components: [{name: a, modes: [{name: failed, rate: 0.5}]}]
... ''')
>>> s = probability_sensitivity(ms.build_chain(spec), [2.0])
>>> exact = -2.0 * float(np.exp(-1.0))  # d exp(-lambda t)/dlambda = -t exp(-lambda t)
>>> bool(abs(s.derivative("a.failed")[0, 0] - exact) < 1e-14)
True

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
.. [AlMohyHigham2009] A. H. Al-Mohy, N. J. Higham, "Computing the Fréchet
   derivative of the matrix exponential, with an application to condition
   number estimation", SIAM J. Matrix Anal. Appl. 30 (2009) 1639-1657.
.. [AlMohyHigham2011] A. H. Al-Mohy, N. J. Higham, "Computing the action of
   the matrix exponential", SIAM J. Sci. Comput. 33 (2011).
.. [NajfeldHavel1995] I. Najfeld, T. F. Havel, "Derivatives of the matrix
   exponential and their computation", Adv. Appl. Math. 16 (1995) 321-375.
.. [VanLoan1978] C. F. Van Loan, "Computing integrals involving the matrix
   exponential", IEEE Trans. Autom. Control 23 (1978).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..chain.generator import Chain, build_chain
from ..errors import SolverError
from ..assessment.metrics import expected_availability, expected_performance
from .numeric import interval_averages, solve

__all__ = [
    "RateParameter",
    "rate_parameters",
    "generator_derivative",
    "ProbabilitySensitivity",
    "probability_sensitivity",
    "interval_average_sensitivity",
    "RateSensitivity",
    "rate_sensitivities",
    "AvailabilitySensitivity",
    "availability_sensitivities",
    "ModeImportance",
    "importance_ranking",
    "perturbed_chain",
    "DENSE_MAX_STATES",
    "METHODS",
]

#: Chains up to this many states use a dense method under ``method="auto"``
#: (the dense block matrices are 2n or 4n wide).
DENSE_MAX_STATES = 400

#: Accepted ``method`` names.
METHODS = ("auto", "block", "frechet", "sparse")

#: Suffix of the key of a repair-rate parameter (``component.mode:repair``).
REPAIR_SUFFIX = ":repair"


# ------------------------------------------------------------------ parameters
@dataclass(frozen=True)
class RateParameter:
    """A rate the chain is differentiated against.

    Attributes
    ----------
    key : str
        ``component.mode`` for a failure rate, ``component.mode:repair`` for a
        repair rate.
    mode : str
        The mode key ``component.mode``.
    kind : {"failure", "repair"}
    value_per_time_unit : float
        The rate's value in the spec, per ``Spec.time_unit``.
    """

    key: str
    mode: str
    kind: str
    value_per_time_unit: float


def rate_parameters(chain: Chain, include_repair: bool = False,
                    keys: Sequence[str] | None = None) -> tuple[RateParameter, ...]:
    """The rate parameters of a chain: every failure rate, optionally every repair rate.

    Parameters
    ----------
    chain : Chain
    include_repair : bool
        Also the repair rates of repairable modes (keys ``component.mode:repair``).
    keys : sequence of str, optional
        Only these parameters, in this order (overrides ``include_repair``).

    Returns
    -------
    tuple of RateParameter

    Raises
    ------
    KeyError
        For a key that is not a parameter of the chain, naming the valid keys.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: unit
    ... components: [{name: a, modes: [{name: failed, rate: 0.5, repair_rate: 2}]}]
    ... ''')
    >>> [p.key for p in rate_parameters(ms.build_chain(spec), include_repair=True)]
    ['a.failed', 'a.failed:repair']
    """
    every = []
    for m in chain.spec.modes:
        every.append(RateParameter(m.key, m.key, "failure", float(m.rate_per_time_unit)))
    for m in chain.spec.modes:
        if m.repair_rate_per_time_unit:
            every.append(RateParameter(m.key + REPAIR_SUFFIX, m.key, "repair",
                                       float(m.repair_rate_per_time_unit)))
    if keys is None:
        return tuple(p for p in every if include_repair or p.kind == "failure")
    by_key = {p.key: p for p in every}
    out = []
    for k in keys:
        if k not in by_key:
            raise KeyError(f"{k!r} is not a rate parameter of {chain.spec.name!r}; valid: "
                           f"{', '.join(by_key)}")
        out.append(by_key[k])
    return tuple(out)


def _as_parameters(chain, parameters) -> tuple[RateParameter, ...]:
    if parameters is None:
        return rate_parameters(chain)
    out = []
    keys = []
    for p in parameters:
        if isinstance(p, RateParameter):
            out.append(p)
        else:
            keys.append(str(p))
            out.append(None)
    if keys:
        found = iter(rate_parameters(chain, keys=keys))
        out = [p if p is not None else next(found) for p in out]
    return tuple(out)


def _partial_generator(chain: Chain, param: RateParameter) -> sp.csr_matrix:
    """``lambda dQ/dlambda``: the transitions of the parameter's mode, with their diagonal."""
    s = chain.space
    m = chain.mode_keys.index(param.mode)
    kind = 0 if param.kind == "failure" else 1
    sel = (s.mode_of == m) & (s.kinds == kind)
    n = chain.n_states
    off = sp.coo_matrix((s.rates[sel], (s.rows[sel], s.cols[sel])), shape=(n, n)).tocsr()
    off.sum_duplicates()
    diag = np.asarray(off.sum(axis=1)).ravel()
    return (off - sp.diags(diag, format="csr")).tocsr()


def generator_derivative(chain: Chain, parameter: str | RateParameter) -> sp.csr_matrix:
    """``dQ/dlambda``: the derivative of the generator with respect to one rate.

    Rows sum to zero. Exact, because every rate of ``Q`` is linear in each rate
    parameter (see the module notes).

    Parameters
    ----------
    chain : Chain
    parameter : str or RateParameter
        ``component.mode`` or ``component.mode:repair``.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n_states, n_states)

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: pair
    ... components: [{name: a, count: 2, modes: [{name: failed, rate: 0.5}]}]
    ... ''')
    >>> generator_derivative(ms.build_chain(spec), "a.failed").toarray()
    array([[-2.,  2.,  0.],
           [ 0., -1.,  1.],
           [ 0.,  0.,  0.]])
    """
    (param,) = _as_parameters(chain, [parameter])
    return (_partial_generator(chain, param) / param.value_per_time_unit).tocsr()


# ------------------------------------------------------------------ dense kernels
def _stochastic(e: np.ndarray) -> np.ndarray:
    """Project onto the stochastic matrices (entries >= 0, rows summing to one)."""
    e = np.maximum(e, 0.0)
    e /= e.sum(axis=1, keepdims=True)
    return e


def _doublings(norm_t: float) -> int:
    return max(0, math.ceil(math.log2(norm_t)) + 1) if norm_t > 0.5 else 0


def _norm_inf(a: np.ndarray) -> float:
    return float(np.abs(a).sum(axis=1).max()) if a.size else 0.0


def _block_step(q: np.ndarray, d: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``exp(Q t)`` and ``L(Q t, D t)`` by the block identity with scaling and doubling.

    This is the block-triangular identity of [NajfeldHavel1995]_ (their
    section 2) at ``h = t / 2^s``, then ``s`` doublings by the product rule.
    """
    n = q.shape[0]
    s = _doublings((_norm_inf(q) + _norm_inf(d)) * t)
    h = t / 2.0**s
    blk = np.zeros((2 * n, 2 * n))
    blk[:n, :n] = q * h
    blk[n:, n:] = q * h
    blk[:n, n:] = d * h
    big = sla.expm(blk)
    e = _stochastic(big[:n, :n])
    el = big[:n, n:]
    for _ in range(s):
        el = e @ el + el @ e
        e = _stochastic(e @ e)
    return e, el


def _frechet_step(q, d, t):
    """``exp(Q t)`` and ``L(Q t, D t)`` with scipy's Al-Mohy-Higham algorithm."""
    e, el = sla.expm_frechet(q * t, d * t, compute_expm=True)
    return e, el


def _block_interval(q, d, t):
    """``(e, F, de, dF)`` for one interval of length ``t`` by the block identity.

    ``e = exp(Q t)``, ``F = ∫_0^t exp(Q s) ds`` (Van Loan's augmented matrix
    ``A = [[Q, I], [0, 0]]`` [VanLoan1978]_) and their Fréchet derivatives in
    the direction ``[[D, 0], [0, 0]]``, from the exponential of the 4n-wide
    block ``[[A, dA], [0, A]]`` at ``h = t / 2^s``, then ``s`` doublings:
    ``F(2h) = F + e F``, ``dF(2h) = dF + de F + e dF``,
    ``e(2h) = e e``, ``de(2h) = de e + e de``.
    """
    n = q.shape[0]
    s = _doublings((_norm_inf(q) + _norm_inf(d) + 1e-300) * t)
    h = t / 2.0**s
    a = np.zeros((2 * n, 2 * n))
    a[:n, :n] = q
    a[:n, n:] = np.eye(n)
    da = np.zeros((2 * n, 2 * n))
    da[:n, :n] = d
    blk = np.zeros((4 * n, 4 * n))
    blk[:2 * n, :2 * n] = a * h
    blk[2 * n:, 2 * n:] = a * h
    blk[:2 * n, 2 * n:] = da * h
    big = sla.expm(blk)
    e = _stochastic(big[:n, :n])
    f = big[:n, n:2 * n]
    de = big[:n, 2 * n:3 * n]
    df = big[:n, 3 * n:]
    f = np.maximum(f, 0.0)
    f *= h / f.sum(axis=1, keepdims=True)
    for _ in range(s):
        h *= 2.0
        df = df + de @ f + e @ df
        f = f + e @ f
        f = np.maximum(f, 0.0)
        f *= h / f.sum(axis=1, keepdims=True)
        de = de @ e + e @ de
        e = _stochastic(e @ e)
    return e, f, de, df


def _frechet_interval(q, d, t):
    n = q.shape[0]
    a = np.zeros((2 * n, 2 * n))
    a[:n, :n] = q
    a[:n, n:] = np.eye(n)
    da = np.zeros((2 * n, 2 * n))
    da[:n, :n] = d
    ea, la = sla.expm_frechet(a * t, da * t, compute_expm=True)
    return ea[:n, :n], ea[:n, n:], la[:n, :n], la[:n, n:]


# ------------------------------------------------------------------ results
@dataclass(frozen=True, eq=False)
class ProbabilitySensitivity:
    """State probabilities and their exact derivatives with respect to rates.

    Attributes
    ----------
    chain : Chain
    times : tuple of float
        For point probabilities, the times ``t``; for interval averages, the
        end of each interval. In the spec's time unit.
    parameters : tuple of RateParameter
    probabilities : ndarray, shape (n_times, n_states)
        ``p(t)`` or the interval averages.
    derivatives : ndarray, shape (n_parameters, n_times, n_states)
        ``dp/dlambda`` per unit of rate (unit: time unit).
    method : str
        ``"block"``, ``"frechet"`` or ``"sparse"``.
    kind : {"point", "average"}
    """

    chain: Chain
    times: tuple[float, ...]
    parameters: tuple[RateParameter, ...]
    probabilities: np.ndarray
    derivatives: np.ndarray
    method: str
    kind: str = "point"

    @property
    def keys(self) -> tuple[str, ...]:
        """The parameter keys, in order."""
        return tuple(p.key for p in self.parameters)

    def _k(self, key) -> int:
        try:
            return self.keys.index(key)
        except ValueError:
            raise KeyError(f"no parameter {key!r}; parameters: {', '.join(self.keys)}") from None

    def derivative(self, key: str) -> np.ndarray:
        """``dp/dlambda`` of one parameter, shape (n_times, n_states)."""
        return self.derivatives[self._k(key)].copy()

    def logarithmic(self, key: str) -> np.ndarray:
        """``lambda dp/dlambda`` (the change of ``p`` per relative change of the rate)."""
        k = self._k(key)
        return self.derivatives[k] * self.parameters[k].value_per_time_unit


def _pick(chain: Chain, method: str) -> str:
    if method not in METHODS:
        raise SolverError(f"unknown sensitivity method {method!r}; expected one of "
                          f"{', '.join(METHODS)}")
    if method == "auto":
        return "block" if chain.n_states <= DENSE_MAX_STATES else "sparse"
    return method


def _check_times(times, what="times") -> np.ndarray:
    t = np.asarray(list(times), dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise SolverError(f"{what} must be a non-empty flat list of numbers, got {times!r}")
    bad = t[~np.isfinite(t) | (t < 0)]
    if bad.size:
        raise SolverError(f"{what} must be finite and >= 0; offending values: {bad.tolist()}")
    return t


def probability_sensitivity(chain: Chain, times: Sequence[float],
                            parameters: Sequence[str | RateParameter] | None = None,
                            method: str = "auto") -> ProbabilitySensitivity:
    """Exact derivatives of ``p(t)`` with respect to rates (Fréchet derivative of ``exp``).

    Parameters
    ----------
    chain : Chain
    times : sequence of float
        Times ``>= 0`` in the spec's time unit.
    parameters : sequence of str or RateParameter, optional
        Default: every failure rate (:func:`rate_parameters`).
    method : {"auto", "block", "frechet", "sparse"}
        See the module notes; ``auto`` is ``block`` up to
        :data:`DENSE_MAX_STATES` states and ``sparse`` beyond.

    Returns
    -------
    ProbabilitySensitivity

    Raises
    ------
    SolverError
        For negative or non-finite times or an unknown method.
    KeyError
        For an unknown parameter.
    """
    t = _check_times(times)
    how = _pick(chain, method)
    params = _as_parameters(chain, parameters)
    n = chain.n_states
    p0 = chain.initial
    probs = np.empty((t.size, n))
    out = np.empty((len(params), t.size, n))
    order = np.argsort(t, kind="stable")
    if how == "sparse":
        qt = chain.generator.T.tocsr()
        for k, par in enumerate(params):
            dt_ = _partial_generator(chain, par).T.tocsr()
            aug = sp.bmat([[qt, None], [dt_, qt]], format="csr")
            z = np.concatenate([p0, np.zeros(n)])
            last = 0.0
            for i in order:
                step = t[i] - last
                if step > 0:
                    z = spla.expm_multiply(aug * step, z, traceA=float(aug.diagonal().sum() * step))
                    last = t[i]
                probs[i] = z[:n]
                out[k, i] = z[n:] / par.value_per_time_unit
    else:
        q = chain.generator.toarray()
        kernel = _block_step if how == "block" else _frechet_step
        for k, par in enumerate(params):
            d = _partial_generator(chain, par).toarray()
            p, dp = p0.copy(), np.zeros(n)
            last = 0.0
            for i in order:
                step = t[i] - last
                if step > 0:
                    e, el = kernel(q, d, step)
                    p, dp = p @ e, dp @ e + p @ el
                    last = t[i]
                probs[i] = p
                out[k, i] = dp / par.value_per_time_unit
    if not params:
        probs = solve(chain, t).probabilities
    return ProbabilitySensitivity(chain, tuple(map(float, t)), params,
                                  np.maximum(probs, 0.0), out, how, "point")


def interval_average_sensitivity(chain: Chain, durations: Sequence[float],
                                 parameters: Sequence[str | RateParameter] | None = None,
                                 method: str = "auto") -> ProbabilitySensitivity:
    """Exact derivatives of the interval averages of ``p`` with respect to rates.

    Intervals are consecutive from ``t = 0`` as in
    :func:`markovsys.solvers.numeric.interval_averages`; interval ``m`` averages ``p``
    over ``[D_{m-1}, D_m]`` (the probabilities of eq. 1 of [Agte2010]_).

    Parameters
    ----------
    chain : Chain
    durations : sequence of float
        Interval lengths ``> 0``.
    parameters : sequence, optional
        Default: every failure rate.
    method : {"auto", "block", "frechet", "sparse"}

    Returns
    -------
    ProbabilitySensitivity
        ``kind="average"``; ``times`` are the interval ends.
    """
    d = _check_times(durations, "interval durations")
    if np.any(d <= 0):
        raise SolverError(f"interval durations must be > 0, got {d.tolist()}")
    how = _pick(chain, method)
    params = _as_parameters(chain, parameters)
    n = chain.n_states
    avg = np.empty((d.size, n))
    out = np.empty((len(params), d.size, n))
    if how == "sparse":
        qt = chain.generator.T.tocsr()
        eye = sp.identity(n, format="csr")
        zero = sp.csr_matrix((n, n))
        for k, par in enumerate(params):
            dt_ = _partial_generator(chain, par).T.tocsr()
            # column form of z = [p, ∫p, dp, d∫p]: d/dt z^T = M z^T
            m = sp.bmat([[qt, zero, zero, zero],
                         [eye, zero, zero, zero],
                         [dt_, zero, qt, zero],
                         [zero, zero, eye, zero]], format="csr")
            p, dp = chain.initial.copy(), np.zeros(n)
            for i, length in enumerate(d):
                z = np.concatenate([p, np.zeros(n), dp, np.zeros(n)])
                z = spla.expm_multiply(m * length, z)
                p, dp = z[:n], z[2 * n:3 * n]
                avg[i] = z[n:2 * n] / length
                out[k, i] = z[3 * n:] / length / par.value_per_time_unit
    else:
        q = chain.generator.toarray()
        kernel = _block_interval if how == "block" else _frechet_interval
        for k, par in enumerate(params):
            dd = _partial_generator(chain, par).toarray()
            p, dp = chain.initial.copy(), np.zeros(n)
            for i, length in enumerate(d):
                e, f, de, df = kernel(q, dd, float(length))
                avg[i] = p @ f / length
                out[k, i] = (dp @ f + p @ df) / length / par.value_per_time_unit
                p, dp = p @ e, dp @ e + p @ de
    if not params:
        avg = interval_averages(chain, d)
    return ProbabilitySensitivity(chain, tuple(map(float, np.cumsum(d))), params,
                                  np.maximum(avg, 0.0), out, how, "average")


# ------------------------------------------------------------------ finite differences
def perturbed_chain(chain: Chain, parameter: str | RateParameter, factor: float) -> Chain:
    """The chain rebuilt from its spec with one rate multiplied by ``factor``.

    Used for the forward differences: it goes through the spec and
    :func:`markovsys.build_chain` again, so it is independent of
    :func:`generator_derivative`.

    Raises
    ------
    SolverError
        If the perturbed spec enumerates different states (it must not: rates
        do not change which states exist).
    """
    (par,) = _as_parameters(chain, [parameter])
    if not factor > 0:
        raise SolverError(f"the perturbation factor must be > 0, got {factor!r}")
    spec = chain.spec
    comps = []
    for c in spec.components:
        modes = []
        for m in c.modes:
            if m.key == par.mode and par.kind == "failure":
                m = dataclasses.replace(m, rate_per_time_unit=m.rate_per_time_unit * factor)
            elif m.key == par.mode and par.kind == "repair":
                m = dataclasses.replace(
                    m, repair_rate_per_time_unit=m.repair_rate_per_time_unit * factor)
            modes.append(m)
        comps.append(dataclasses.replace(c, modes=tuple(modes)))
    new = build_chain(dataclasses.replace(spec, components=tuple(comps)))
    if new.labels != chain.labels:
        raise SolverError("the perturbed spec enumerates other states than the original")
    return new


def _check_perturbation(perturbation: float) -> float:
    v = float(perturbation)
    if not (math.isfinite(v) and v != 0 and v > -1):
        raise SolverError(f"the relative rate perturbation must be finite, non-zero and > -1 "
                          f"(0.1 for +10 %), got {perturbation!r}")
    return v


# ------------------------------------------------------------------ EG and classes
@dataclass(frozen=True)
class RateSensitivity:
    """Sensitivity of EG and of the class probabilities to one rate at one time.

    Attributes
    ----------
    parameter : str
        ``component.mode`` (or ``component.mode:repair``).
    kind : {"failure", "repair"}
    rate_per_time_unit : float
    time : float
        The time (or the end of the averaging interval).
    expected_performance : float
        EG (eq. 2) at the nominal rates.
    deg_drate : float
        Exact ``dEG/dlambda`` (metric units times the time unit).
    deg_dlograte : float
        ``lambda dEG/dlambda``: the change of EG per relative change of the rate.
    perturbation : float
        Relative rate change of the forward difference (0.1: +10 %).
    delta_eg_fd : float
        ``EG(lambda (1 + perturbation)) - EG(lambda)``, by re-solving the chain.
    deg_drate_fd : float
        The forward difference quotient, ``delta_eg_fd / (perturbation lambda)``.
    class_probabilities : mapping of str to float
    dclass_drate : mapping of str to float
        Exact derivative of each class probability.
    delta_class_fd : mapping of str to float
        Forward-difference change of each class probability.
    """

    parameter: str
    kind: str
    rate_per_time_unit: float
    time: float
    expected_performance: float
    deg_drate: float
    deg_dlograte: float
    perturbation: float
    delta_eg_fd: float
    deg_drate_fd: float
    class_probabilities: Mapping[str, float]
    dclass_drate: Mapping[str, float]
    delta_class_fd: Mapping[str, float]

    @property
    def delta_eg_linear(self) -> float:
        """The change of EG the exact derivative predicts for the perturbation."""
        return self.deg_dlograte * self.perturbation


def _class_sums(vec: np.ndarray, classes: Sequence[str] | None, names) -> dict[str, float]:
    if classes is None:
        return {}
    cls = np.asarray(classes, dtype=object)
    return {c: float(vec[cls == c].sum()) for c in names}


def rate_sensitivities(chain: Chain, performance, times: Sequence[float], *,
                       state_classes: Sequence[str] | None = None,
                       class_names: Sequence[str] | None = None,
                       parameters: Sequence[str | RateParameter] | None = None,
                       perturbation: float = 0.10, averaged: bool = False,
                       method: str = "auto") -> tuple[RateSensitivity, ...]:
    """Exact and +10 % forward-difference sensitivities of EG and class probabilities.

    Parameters
    ----------
    chain : Chain
    performance : array, shape (n_states,)
        ``G_k`` of the metric (``nan`` where unknown; left out of EG as in
        :func:`markovsys.expected_performance`).
    times : sequence of float
        Times ``t`` (``averaged=False``: ``p(t)``) or period lengths ``T``
        (``averaged=True``: the average of ``p`` over ``[0, T]``).
    state_classes : sequence of str, optional
        Class of each state; adds class probabilities and their derivatives.
    class_names : sequence of str, optional
        The classes to report, including those no state is in (default: the
        classes of ``state_classes`` in order of appearance).
    parameters : sequence, optional
        Default: every failure rate.
    perturbation : float
        Relative rate change of the forward difference (default 0.10, the
        paper's +10 %).
    averaged : bool
        Use period averages instead of point probabilities.
    method : {"auto", "block", "frechet", "sparse"}

    Returns
    -------
    tuple of RateSensitivity
        Parameter-major: all times of the first parameter, then the next.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: unit
    ... components: [{name: a, modes: [{name: failed, rate: 0.01}]}]
    ... ''')
    >>> (s,) = rate_sensitivities(ms.build_chain(spec), [100.0, 0.0], [10.0])
    >>> round(s.deg_drate, 6)  # d(100 exp(-10 lambda))/dlambda = -1000 exp(-0.1)
    -904.837418
    """
    g = np.asarray(performance, dtype=float)
    if g.shape != (chain.n_states,):
        raise SolverError(f"performance has shape {g.shape}, expected ({chain.n_states},)")
    if state_classes is not None and len(state_classes) != chain.n_states:
        raise SolverError(f"{len(state_classes)} classes for {chain.n_states} states")
    delta = _check_perturbation(perturbation)
    t = _check_times(times)
    params = _as_parameters(chain, parameters)
    names = []
    if state_classes is not None:
        names = list(dict.fromkeys(list(class_names or ()) + list(state_classes)))

    def probs_of(ch):
        if averaged:
            return np.vstack([interval_averages(ch, [T])[0] if T > 0 else ch.initial
                              for T in t])
        return solve(ch, t).probabilities

    if averaged:
        if np.any(t <= 0):
            raise SolverError(f"period lengths must be > 0, got {t.tolist()}")
        rows_p, rows_d = [], []
        for T in t:
            s = interval_average_sensitivity(chain, [T], params, method)
            rows_p.append(s.probabilities[0])
            rows_d.append(s.derivatives[:, 0, :])
        p = np.vstack(rows_p)
        dp = np.stack(rows_d, axis=1) if params else np.zeros((0, t.size, chain.n_states))
    else:
        s = probability_sensitivity(chain, t, params, method)
        p, dp = s.probabilities, s.derivatives
    known = ~np.isnan(g)
    gz = np.where(known, g, 0.0)
    eg = expected_performance(p, g)
    out = []
    for k, par in enumerate(params):
        pf = probs_of(perturbed_chain(chain, par, 1.0 + delta))
        egf = expected_performance(pf, g)
        for i, ti in enumerate(t):
            deg = float(dp[k, i] @ gz)
            dfd = float(egf[i] - eg[i])
            out.append(RateSensitivity(
                par.key, par.kind, par.value_per_time_unit, float(ti), float(eg[i]), deg,
                deg * par.value_per_time_unit, delta, dfd,
                dfd / (delta * par.value_per_time_unit),
                _class_sums(p[i], state_classes, names),
                _class_sums(dp[k, i], state_classes, names),
                {c: v - _class_sums(p[i], state_classes, names)[c]
                 for c, v in _class_sums(pf[i], state_classes, names).items()}))
    return tuple(out)


# ------------------------------------------------------------------ EA
@dataclass(frozen=True)
class AvailabilitySensitivity:
    """Sensitivity of the expected availability EA (eq. 1) to one rate.

    Attributes
    ----------
    parameter, kind : str
    rate_per_time_unit : float
    expected_availability : float
    dea_drate : float
        Exact ``dEA/dlambda`` (time unit).
    dea_dlograte : float
        ``lambda dEA/dlambda``.
    perturbation : float
    delta_ea_fd : float
        ``EA(lambda (1 + perturbation)) - EA(lambda)``.
    dea_drate_fd : float
    """

    parameter: str
    kind: str
    rate_per_time_unit: float
    expected_availability: float
    dea_drate: float
    dea_dlograte: float
    perturbation: float
    delta_ea_fd: float
    dea_drate_fd: float


def availability_sensitivities(chain: Chain, durations: Sequence[float], performance,
                               at_least: Sequence[float], *,
                               parameters: Sequence[str | RateParameter] | None = None,
                               perturbation: float = 0.10,
                               method: str = "auto") -> tuple[AvailabilitySensitivity, ...]:
    """Exact and forward-difference derivatives of EA (eq. 1 of [Agte2010]_).

    With the classes fixed (``G_k`` does not depend on the rates), ``EA`` is
    linear in the interval-averaged probabilities, so
    ``dEA/dlambda = Σ_m Σ_{k: G_mk >= W_m} d(avg p_mk)/dlambda T_m / T``.

    Parameters
    ----------
    chain : Chain
    durations : sequence of float
        ``T_m`` of the consecutive intervals.
    performance : array, shape (n_states,) or (M, n_states)
        ``G_k`` (per interval if the intervals test different metrics).
    at_least : sequence of float
        ``W_m``.
    parameters, perturbation, method
        As in :func:`rate_sensitivities`.

    Returns
    -------
    tuple of AvailabilitySensitivity
    """
    d = _check_times(durations, "interval durations")
    w = np.asarray(list(at_least), dtype=float)
    delta = _check_perturbation(perturbation)
    params = _as_parameters(chain, parameters)
    s = interval_average_sensitivity(chain, d, params, method)
    gm = np.broadcast_to(np.asarray(performance, dtype=float), s.probabilities.shape)
    if w.shape != (d.size,):
        raise SolverError(f"need one requirement per interval, got {w.size} for {d.size}")
    ok = np.zeros(gm.shape, dtype=bool)
    np.greater_equal(gm, w[:, None], out=ok, where=~np.isnan(gm))
    weights = d / d.sum()
    ea = expected_availability(s.probabilities, d, gm, w)
    out = []
    for k, par in enumerate(params):
        dea = float(sum(weights[m] * s.derivatives[k, m, ok[m]].sum() for m in range(d.size)))
        ch = perturbed_chain(chain, par, 1.0 + delta)
        eaf = expected_availability(interval_averages(ch, d), d, gm, w)
        out.append(AvailabilitySensitivity(
            par.key, par.kind, par.value_per_time_unit, ea, dea, dea * par.value_per_time_unit,
            delta, eaf - ea, (eaf - ea) / (delta * par.value_per_time_unit)))
    return tuple(out)


# ------------------------------------------------------------------ importance
@dataclass(frozen=True)
class ModeImportance:
    """The importance of one failure mode at one time.

    Attributes
    ----------
    rank : int
        1 for the mode whose rate change moves the loss probability most.
    parameter : str
    time : float
    perturbation : float
    loss_class : str or None
    loss_probability : float
        Probability of the loss class at the nominal rates (``nan`` without one).
    delta_loss_probability : float
        Change of the loss probability when the rate is raised by the
        perturbation (re-solved chain).
    dloss_dlograte : float
        Exact ``lambda dP_loss/dlambda``.
    delta_eg : float
        Change of EG for the same perturbation.
    deg_dlograte : float
        Exact ``lambda dEG/dlambda``.
    """

    rank: int
    parameter: str
    time: float
    perturbation: float
    loss_class: str | None
    loss_probability: float
    delta_loss_probability: float
    dloss_dlograte: float
    delta_eg: float
    deg_dlograte: float


def _significant(v: float, digits: int = 3) -> float:
    return float(f"{v:.{digits - 1}e}") if math.isfinite(v) else v


def importance_ranking(sensitivities: Sequence[RateSensitivity],
                       loss_class: str | None = None) -> dict[float, tuple[ModeImportance, ...]]:
    """Rank the failure modes by their effect on system loss and on EG, per time.

    Modes are ordered by ``|delta_loss_probability|`` (the change in the
    probability of ``loss_class`` for the rate perturbation), then by
    ``|delta_eg|``; without a loss class, by ``|delta_eg|`` only. Changes
    that agree to 3 significant digits count as equal, so that a difference in
    the fourth digit (higher-order terms, rounding) does not decide the order.

    Parameters
    ----------
    sensitivities : sequence of RateSensitivity
        From :func:`rate_sensitivities` (with ``state_classes`` if a loss
        class is given).
    loss_class : str, optional
        The class counted as system loss.

    Returns
    -------
    dict of float to tuple of ModeImportance
        By time, best-ranked first.

    Raises
    ------
    KeyError
        If ``loss_class`` is not among the classes of the sensitivities.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: series
    ... components:
    ...   - {name: a, modes: [{name: failed, rate: 1.0e-3}]}
    ...   - {name: b, modes: [{name: failed, rate: 3.0e-3}]}
    ... ''')
    >>> chain = ms.build_chain(spec)
    >>> classes = ["up", "loss", "loss", "loss"]
    >>> sens = rate_sensitivities(chain, [1.0, 0.0, 0.0, 0.0], [100.0], state_classes=classes)
    >>> [m.parameter for m in importance_ranking(sens, "loss")[100.0]]
    ['b.failed', 'a.failed']
    """
    by_time: dict[float, list[RateSensitivity]] = {}
    for s in sensitivities:
        by_time.setdefault(s.time, []).append(s)
    out = {}
    for t, group in by_time.items():
        rows = []
        for s in group:
            if loss_class is not None:
                if loss_class not in s.class_probabilities:
                    raise KeyError(f"no class {loss_class!r}; classes: "
                                   f"{', '.join(s.class_probabilities) or 'none given'}")
                pl = s.class_probabilities[loss_class]
                dpl = s.delta_class_fd[loss_class]
                lin = s.dclass_drate[loss_class] * s.rate_per_time_unit
            else:
                pl = dpl = lin = float("nan")
            rows.append((s, pl, dpl, lin))

        def order(r):
            s, _, dpl, _ = r
            primary = abs(dpl) if loss_class is not None else abs(s.delta_eg_fd)
            # changes equal to 3 significant digits are a tie (e.g. a loss state that needs
            # every mode: +10 % of any rate raises its probability by about the same 10 %),
            # which the change of EG breaks
            return (-_significant(primary), -abs(s.delta_eg_fd), s.parameter)

        rows.sort(key=order)
        out[t] = tuple(ModeImportance(i + 1, s.parameter, t, s.perturbation, loss_class, pl, dpl,
                                      lin, s.delta_eg_fd, s.deg_dlograte)
                       for i, (s, pl, dpl, lin) in enumerate(rows))
    return out
