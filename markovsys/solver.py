"""Numerical solution of the chain: transient, interval-averaged and steady state.

The transient distribution is ``p(t) = p(0) exp(Q t)`` [Agte2010]_. Small chains
use dense scaling and squaring (the Padé ``expm`` of Al-Mohy & Higham (2009) for
the scaled step, each square projected back onto the stochastic matrices, which
keeps stiff chains accurate);
large ones use ``expm_multiply`` (Al-Mohy & Higham, 2011), which never forms
``exp(Q t)``. Interval averages use the augmented-matrix identity

    exp([[Q, I], [0, 0]] T) = [[exp(Q T), ∫_0^T exp(Q s) ds], [0, I]]

(Van Loan, 1978), so the time average of ``p`` over an interval is exact, not
sampled.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
.. [AlMohy2009] A. H. Al-Mohy, N. J. Higham, "A new scaling and squaring
   algorithm for the matrix exponential", SIAM J. Matrix Anal. Appl. 31 (2009).
.. [AlMohy2011] A. H. Al-Mohy, N. J. Higham, "Computing the action of the matrix
   exponential", SIAM J. Sci. Comput. 33 (2011).
.. [VanLoan1978] C. F. Van Loan, "Computing integrals involving the matrix
   exponential", IEEE Trans. Autom. Control 23 (1978).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

from .chain import Chain
from .errors import SolverError

__all__ = ["Solution", "solve", "interval_averages", "steady_state", "expm_generator",
           "expm_and_integral", "DENSE_MAX_STATES"]

#: Chains up to this many states are solved with dense ``expm``.
DENSE_MAX_STATES = 1200

# Rounding in expm leaves probabilities of truly zero states at about -1e-17;
# anything below this is a numerical failure, not rounding.
_NEGATIVE_TOLERANCE = 1e-12


@dataclass(frozen=True, eq=False)
class Solution:
    """State probabilities of a chain at a set of times.

    Attributes
    ----------
    chain : Chain
    times : tuple of float
        In the spec's time unit.
    probabilities : ndarray, shape (n_times, n_states)
    method : str
        ``"dense"`` or ``"sparse"``.
    """

    chain: Chain
    times: tuple[float, ...]
    probabilities: np.ndarray
    method: str

    def _row(self, t: float) -> int:
        for i, ti in enumerate(self.times):
            if ti == t or abs(ti - t) <= 1e-12 * max(1.0, abs(t)):
                return i
        raise KeyError(f"time {t!r} was not solved; solved times: {list(self.times)}")

    def at(self, t: float) -> dict[str, float]:
        """``{state label: probability}`` at time ``t`` (one of ``times``)."""
        row = self.probabilities[self._row(t)]
        return dict(zip(self.chain.labels, map(float, row)))

    def probability(self, label: str) -> np.ndarray:
        """Probability of the state ``label`` at every time."""
        return self.probabilities[:, self.chain.index(label)].copy()

    def to_dict(self) -> dict:
        """The JSON form: ``{"times": [...], "states": [{"label", "failed", "probability"}]}``."""
        states = []
        for i in range(self.chain.n_states):
            st = self.chain.state(i)
            states.append({
                "label": st.label,
                "failed": [k if n == 1 else f"{k}*{n}" for k, n in sorted(st.failed.items())],
                "probability": [float(v) for v in self.probabilities[:, i]],
            })
        return {"times": list(self.times), "time_unit": self.chain.spec.time_unit,
                "method": self.method, "states": states}


def _doublings(q: np.ndarray, t: float) -> int:
    """Number of squarings that bring ``||Q t / 2^s||_1`` to at most 1/2."""
    norm = float(np.abs(q).sum(axis=1).max()) * t
    return max(0, math.ceil(math.log2(norm)) + 1) if norm > 0.5 else 0


def _renormalize(e: np.ndarray, row_sum: float = 1.0) -> np.ndarray:
    e = np.maximum(e, 0.0)
    e *= row_sum / e.sum(axis=1, keepdims=True)
    return e


def expm_generator(q: np.ndarray, t: float) -> np.ndarray:
    """``exp(Q t)`` for a dense generator ``Q``, stable for stiff chains.

    Scaling and squaring in which the scaled exponential (scipy's Padé ``expm``
    [AlMohy2009]_ of ``Q t / 2^s``) and every square are projected back onto
    the stochastic matrices (entries >= 0, rows summing to 1). ``exp(Q t)`` is
    stochastic, so the projection only removes rounding; without it the
    rounding error in the row sums doubles with every squaring, which for
    ``||Q|| t = 1e8`` loses about 1e-8 of probability mass.

    Examples
    --------
    >>> q = np.array([[-1.0, 1.0], [0.0, 0.0]])
    >>> bool(abs(expm_generator(q, 2.0)[0, 0] - np.exp(-2.0)) < 1e-15)
    True
    """
    s = _doublings(q, t)
    e = _renormalize(sla.expm(q * (t / 2.0**s)))
    for _ in range(s):
        e = _renormalize(e @ e)
    return e


def expm_and_integral(q: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``exp(Q t)`` and ``∫_0^t exp(Q s) ds`` for a dense generator, stable for stiff chains.

    The pair for the scaled step ``h = t / 2^s`` comes from the augmented
    exponential ``exp([[Q, I], [0, 0]] h)`` [VanLoan1978]_; doubling uses
    ``E(2h) = E(h)^2`` and ``F(2h) = F(h) + E(h) F(h)``, projecting ``E`` onto
    the stochastic matrices and ``F`` onto the non-negative matrices with rows
    summing to the interval length (both hold exactly).
    """
    n = q.shape[0]
    s = _doublings(q, t)
    h = t / 2.0**s
    aug = np.zeros((2 * n, 2 * n))
    aug[:n, :n] = q
    aug[:n, n:] = np.eye(n)
    big = sla.expm(aug * h)
    e = _renormalize(big[:n, :n])
    f = _renormalize(big[:n, n:], h)
    for _ in range(s):
        h *= 2.0
        f = _renormalize(f + e @ f, h)
        e = _renormalize(e @ e)
    return e, f


def _check_times(times) -> np.ndarray:
    t = np.asarray(list(times), dtype=float)
    if t.ndim != 1:
        raise SolverError(f"times must be a flat list of numbers, got {times!r}")
    bad = t[~np.isfinite(t) | (t < 0)]
    if bad.size:
        raise SolverError(f"times must be finite and >= 0; offending values: {bad.tolist()}")
    return t


def _pick(chain: Chain, method: str) -> str:
    if method not in ("auto", "dense", "sparse"):
        raise SolverError(f"unknown method {method!r}; expected 'auto', 'dense' or 'sparse'")
    if method == "auto":
        return "dense" if chain.n_states <= DENSE_MAX_STATES else "sparse"
    return method


def _clean(p: np.ndarray, what: str) -> np.ndarray:
    low = p.min() if p.size else 0.0
    if low < -_NEGATIVE_TOLERANCE:
        raise SolverError(f"the {what} has a probability of {low:.3g} < 0: the solver lost "
                          "accuracy (report this with the spec)")
    return np.maximum(p, 0.0)


def solve(chain: Chain, times: Sequence[float] | None = None, method: str = "auto") -> Solution:
    """Transient state probabilities ``p(t) = p(0) exp(Q t)``.

    Parameters
    ----------
    chain : Chain
    times : sequence of float, optional
        Times in the spec's time unit; default: the spec's ``mission.times``.
    method : {"auto", "dense", "sparse"}
        ``auto`` uses dense ``expm`` up to :data:`DENSE_MAX_STATES` states and
        ``expm_multiply`` beyond.

    Returns
    -------
    Solution

    Raises
    ------
    SolverError
        For negative or non-finite times, an unknown method, or no times.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: one
    ... components: [{name: a, modes: [{name: failed, rate: 0.5}]}]
    ... ''')
    >>> sol = ms.solve(ms.build_chain(spec), times=[2.0])
    >>> round(sol.at(2.0)["nominal"], 12) == round(float(np.exp(-1.0)), 12)
    True
    """
    if times is None:
        times = chain.spec.mission.times
    t = _check_times(times)
    if t.size == 0:
        raise SolverError("no times to solve at: pass times or set mission.times in the spec")
    how = _pick(chain, method)
    n = chain.n_states
    out = np.empty((t.size, n))
    if how == "dense":
        q = chain.generator.toarray()
        for i, ti in enumerate(t):
            out[i] = chain.initial @ expm_generator(q, ti) if ti > 0 else chain.initial
    else:
        qt = chain.generator.T.tocsr()
        order = np.argsort(t, kind="stable")
        v = chain.initial.copy()
        last = 0.0
        for i in order:
            dt = t[i] - last
            if dt > 0:
                v = spla.expm_multiply(qt * dt, v, traceA=float(qt.diagonal().sum() * dt))
                last = t[i]
            out[i] = v
    return Solution(chain, tuple(float(x) for x in t), _clean(out, "transient solution"), how)


def interval_averages(chain: Chain, durations: Sequence[float], method: str = "auto",
                      start: np.ndarray | None = None) -> np.ndarray:
    """Time averages of ``p(t)`` over consecutive intervals starting at ``t = 0``.

    Interval ``m`` spans ``[D_{m-1}, D_m]`` with ``D_m`` the sum of the first
    ``m`` durations; its average is ``(1/T_m) ∫ p(t) dt`` over it, computed
    exactly with the augmented matrix exponential [VanLoan1978]_. These are the
    probabilities of eq. (1) of [Agte2010]_.

    Parameters
    ----------
    chain : Chain
    durations : sequence of float
        Interval lengths ``T_m`` (> 0), in the spec's time unit.
    method : {"auto", "dense", "sparse"}
    start : ndarray, optional
        Distribution at ``t = 0`` (default: the chain's initial distribution).

    Returns
    -------
    ndarray, shape (M, n_states)

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: one
    ... components: [{name: a, modes: [{name: failed, rate: 1.0}]}]
    ... ''')
    >>> avg = ms.interval_averages(ms.build_chain(spec), [1.0])
    >>> bool(abs(avg[0, 0] - (1 - np.exp(-1.0))) < 1e-14)
    True
    """
    d = _check_times(durations)
    if d.size == 0 or np.any(d <= 0):
        raise SolverError(f"interval durations must be > 0, got {list(map(float, d))}")
    how = _pick(chain, method)
    n = chain.n_states
    p = (chain.initial if start is None else np.asarray(start, dtype=float)).copy()
    out = np.empty((d.size, n))
    if how == "dense":
        q = chain.generator.toarray()
        for m, T in enumerate(d):
            e, f = expm_and_integral(q, T)
            out[m] = p @ f / T
            p = p @ e
    else:
        qt = chain.generator.T.tocsr()
        aug = sp.bmat([[qt, None], [sp.identity(n, format="csr"), sp.csr_matrix((n, n))]],
                      format="csr")
        for m, T in enumerate(d):
            v = spla.expm_multiply(aug * T, np.concatenate([p, np.zeros(n)]))
            out[m] = v[n:] / T
            p = v[:n]
    return _clean(out, "interval average")


def steady_state(chain: Chain) -> dict[str, float]:
    """Long-run probabilities ``π`` with ``π Q = 0``, ``Σ π = 1``.

    Defined when the chain has exactly one closed class of states (e.g. a
    repairable system fully enumerated, or with ``truncated`` unreachable).

    Returns
    -------
    dict
        ``{label: probability}``; states outside the closed class get 0.

    Raises
    ------
    SolverError
        If there are several closed classes (for example, several absorbing
        states in a chain without repair), naming some of them.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: unit
    ... components: [{name: a, modes: [{name: failed, rate: 1.0, repair_rate: 3.0}]}]
    ... ''')
    >>> pi = ms.steady_state(ms.build_chain(spec))
    >>> round(pi["nominal"], 12), round(pi["a.failed"], 12)
    (0.75, 0.25)
    """
    q = chain.generator
    n = chain.n_states
    ncomp, lab = connected_components(q, directed=True, connection="strong")
    # a class is closed if no edge leaves it
    coo = q.tocoo()
    off = (coo.row != coo.col) & (coo.data > 0)
    leaving = np.zeros(ncomp, dtype=bool)
    src, dst = lab[coo.row[off]], lab[coo.col[off]]
    leaving[src[src != dst]] = True
    closed = np.flatnonzero(~leaving)
    if closed.size != 1:
        names = []
        for c in closed[:4]:
            names.append(chain.labels[int(np.flatnonzero(lab == c)[0])])
        raise SolverError(
            f"the chain has {closed.size} closed classes of states (for example "
            f"{', '.join(names)}), so the steady state depends on the start; steady state needs "
            "a repairable chain with one closed class (raise max_events so that 'truncated' is "
            "not reached, or add repair_rate to the modes)")
    members = np.flatnonzero(lab == closed[0])
    pi = np.zeros(n)
    if members.size == 1:
        pi[members[0]] = 1.0
    else:
        sub = q[members][:, members].T.tolil()
        sub[0, :] = np.ones(members.size)
        rhs = np.zeros(members.size)
        rhs[0] = 1.0
        sol = spla.spsolve(sub.tocsc(), rhs)
        pi[members] = _clean(np.atleast_1d(sol), "steady state")
        pi /= pi.sum()
    return dict(zip(chain.labels, map(float, pi)))
