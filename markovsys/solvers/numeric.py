"""Numerical solution of the chain: transient, interval-averaged and steady state.

The transient distribution is ``p(t) = p(0) exp(Q t)`` [Agte2010]_. :func:`solve`
is the one entry point and picks a method (``method="auto"``):

``dense``
    Chains of at most :data:`DENSE_MAX_STATES` states: dense scaling and
    squaring (the Padé ``expm`` of [AlMohy2009]_ for the scaled step, each
    square projected back onto the stochastic matrices, which keeps stiff
    chains accurate at any ``||Q|| t``).
``product``
    Larger chains that split into independent groups of components (no
    cascade links two groups) and lose nothing to truncation (no
    ``truncated`` state, ``aggregated`` order, start in ``nominal``): the
    transient distribution of independent sub-chains is the product of their
    marginals (the generator is the Kronecker sum of the groups' generators,
    so ``exp(Q t)`` is the Kronecker product of theirs). Each group is solved
    on its own (recursively, with ``auto``) and the probabilities multiplied
    per state; exact up to rounding.
``uniformization``
    Every other large chain: uniformization (Jensen 1953) with Poisson
    weights computed from the mode outwards as in Fox & Glynn (1988), every
    requested time accumulated in one pass over the powers ``p(0) P^k`` of the
    uniformized matrix ``P = I + Q / Λ`` (``Λ`` the largest exit rate), and
    steady-state detection: the remaining Poisson weight goes to the current
    vector once a bound on how far any later iterate can move is below
    :data:`STEADY_STATE_TOLERANCE` (1-norm). Two bounds are tried every fourth
    step, when the iterate is also projected back onto sum 1: the one-step
    change ``||p P^{k+1} - p P^k||_1`` times the remaining number of steps
    (Malhotra, Muppala & Trivedi 1994), and the changes over doubling spans
    of steps times the remaining Poisson mean (:class:`_SpanStop`), which
    certifies a chain settled to rounding although the one-step change stays
    at ~1e-17 and the steps to go are ~1e7. The CSR
    matrix-vector product runs in row blocks on threads (scipy's kernel
    releases the GIL). All terms are non-negative, so it is accurate for
    stiff chains too; its cost grows with ``Λ t`` unless the chain settles.
``krylov``
    Large stiff chains: Krylov subspace projection with adaptive time steps
    (Arnoldi on ``Q^T``, Sidje's local error estimate and step-size control,
    each accepted vector clipped at 0 and rescaled to sum 1; [Sidje1998]_,
    :func:`krylov_transient`). ``auto`` takes it over uniformization beyond
    :data:`DENSE_MAX_STATES` states when ``Λ t`` exceeds
    :data:`KRYLOV_MIN_RATE_TIME`. Its local error estimates sum to at most
    :data:`KRYLOV_TOLERANCE` up to the last time.
``sparse``
    On request only: ``expm_multiply`` [AlMohy2011]_, which never forms
    ``exp(Q t)``.

Interval averages use the augmented-matrix identity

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
.. [Jensen1953] A. Jensen, "Markoff chains as an aid in the study of Markoff
   processes", Skand. Aktuarietidskr. 36 (1953).
.. [FoxGlynn1988] B. L. Fox, P. W. Glynn, "Computing Poisson probabilities",
   Commun. ACM 31 (1988).
.. [Malhotra1994] M. Malhotra, J. K. Muppala, K. S. Trivedi, "Stiffness-tolerant
   methods for transient analysis of stiff Markov chains", Microelectron.
   Reliab. 34 (1994).
.. [Sidje1998] R. B. Sidje, "Expokit: a software package for computing matrix
   exponentials", ACM Trans. Math. Softw. 24 (1998).
.. [Plateau1985] B. Plateau, "On the stochastic structure of parallelism and
   synchronization models for distributed algorithms", SIGMETRICS 1985
   (the generator of independent sub-chains is the Kronecker sum of theirs).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

try:  # scipy's CSR kernel, writing into a given output (the public ``@`` allocates and copies)
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - a scipy without it: the public product
    _csr_matvec = None

from ..chain.generator import Chain, build_chain
from ..chain.statespace import state_codes
from ..errors import SolverError
from ..suggest import did_you_mean
from ..labels import failed_terms
from ..spec.load import Mission, Spec
from ._kernel import (DENSE_MAX_STATES, INTERVAL_METHODS, SOLVE_METHODS, check_method,
                      check_times, doublings, pick_method, stochastic)

__all__ = ["Solution", "IntervalAverages", "solve", "interval_averages", "period_probabilities",
           "steady_state", "check_times",
           "expm_generator", "expm_and_integral", "poisson_weights", "independent_groups",
           "product_obstacle", "product_parts", "DENSE_MAX_STATES", "SOLVE_METHODS",
           "INTERVAL_METHODS", "UNIFORMIZATION_TOLERANCE", "STEADY_STATE_TOLERANCE",
           "PARALLEL_NNZ_PER_BLOCK", "MAX_RATE_TIME", "check_rate_time",
           "krylov_transient", "KRYLOV_TOLERANCE", "KRYLOV_DIMENSION", "KRYLOV_MIN_STATES",
           "KRYLOV_MIN_RATE_TIME"]

#: Probability mass uniformization may leave out per time (the Poisson tails
#: beyond the truncation points).
UNIFORMIZATION_TOLERANCE = 1e-14

#: Bound on the 1-norm error of uniformization's steady-state detection (it moves
#: no mass, so the sum stays exact; rounding keeps ``||v P - v||_1`` near 1e-16,
#: so the bound must allow that times the remaining steps).
STEADY_STATE_TOLERANCE = 1e-12

#: Largest ``Λ t`` (largest exit rate times the last time) each method accepts; beyond, a
#: :class:`SolverError` names the limit (fuzzing found ``Λ t = 1e20`` hanging
#: uniformization and ``expm_multiply`` and breaking Krylov's step control).
#: Uniformization: Fox-Glynn's window alone holds about ``17 sqrt(Λ t)`` weights (1.8 M and
#: 6 s at 1e10), and even a settled chain needs about ``1e-4 Λ t`` products before its
#: steady-state stop is certified (:class:`_SpanStop`). ``sparse``: ``expm_multiply``
#: takes about ``Λ t / 10`` products. Krylov: its error allowed per unit time,
#: ``KRYLOV_TOLERANCE / t``, is ``1e-22 Λ`` at 1e12, far below rounding, so its steps stop
#: growing and the step count grows with ``t``. ``dense`` has no limit (its squarings
#: grow with ``log2(Λ t)``).
MAX_RATE_TIME = {"uniformization": 1e10, "sparse": 1e10, "krylov": 1e12}

#: Non-zeros per row block of uniformization's threaded matrix-vector product:
#: a matrix of ``k`` times this many non-zeros runs in ``k`` blocks on threads
#: (at most the number of cores, and at least 2 once ``k >= 2``); below twice
#: this, one block. Override per call with ``solve(..., parallel_nnz_per_block=)``.
PARALLEL_NNZ_PER_BLOCK = 250_000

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
        The method used: ``"dense"``, ``"sparse"``, ``"uniformization"``,
        ``"krylov"`` or ``"product"`` (see the module docstring).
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
                "failed": failed_terms(st.failed),
                "probability": [float(v) for v in self.probabilities[:, i]],
            })
        return {"times": list(self.times), "time_unit": self.chain.spec.time_unit,
                "method": self.method, "states": states}


@dataclass(frozen=True, eq=False)
class IntervalAverages:
    """Time averages of the state probabilities over consecutive intervals.

    Interval ``m`` spans ``[starts[m], starts[m] + durations[m]]``; row ``m`` of
    :attr:`probabilities` is ``(1 / T_m) ∫ p(t) dt`` over it (the probabilities of
    eq. (1) of [Agte2010]_). Returned by :func:`interval_averages`.

    Attributes
    ----------
    durations : tuple of float
        ``T_m``, in the spec's time unit.
    starts : tuple of float
        Start of each interval: 0 for the first, then the running sum of the durations.
    labels : tuple of str
        State labels, by index (the columns of :attr:`probabilities`).
    probabilities : ndarray, shape (n_intervals, n_states)
        The averaged probabilities.
    """

    durations: tuple[float, ...]
    starts: tuple[float, ...]
    labels: tuple[str, ...]
    probabilities: np.ndarray

    def at(self, m: int) -> dict[str, float]:
        """``{state label: averaged probability}`` over interval ``m`` (0-based)."""
        if not -len(self.durations) <= m < len(self.durations):
            raise IndexError(f"no interval {m}: there are {len(self.durations)} intervals")
        return dict(zip(self.labels, map(float, self.probabilities[m])))

    def probability(self, label: str) -> np.ndarray:
        """Averaged probability of the state ``label`` over every interval."""
        try:
            i = self.labels.index(label)
        except ValueError:

            hint = did_you_mean(label, self.labels)
            raise KeyError(f"no state labelled {label!r}{hint}") from None
        return self.probabilities[:, i].copy()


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
    s = doublings(t, q)
    e = stochastic(sla.expm(q * (t / 2.0**s)))
    for _ in range(s):
        e = stochastic(e @ e)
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
    s = doublings(t, q)
    h = t / 2.0**s
    aug = np.zeros((2 * n, 2 * n))
    aug[:n, :n] = q
    aug[:n, n:] = np.eye(n)
    big = sla.expm(aug * h)
    e = stochastic(big[:n, :n])
    f = stochastic(big[:n, n:], h)
    for _ in range(s):
        h *= 2.0
        f = stochastic(f + e @ f, h)
        e = stochastic(e @ e)
    return e, f


def poisson_weights(rate_time: float, tolerance: float = UNIFORMIZATION_TOLERANCE
                    ) -> tuple[int, np.ndarray]:
    """Poisson probabilities ``e^{-a} a^k / k!`` over the window that holds all but ``tolerance``.

    The weights are computed as in Fox & Glynn [FoxGlynn1988]_: start from 1 at
    the mode ``m = floor(a)``, apply the recurrences ``w_{k+1} = w_k a / (k + 1)``
    and ``w_{k-1} = w_k k / a`` outwards (no factorials, no overflow, no
    underflow of the weights that matter), stop on each side once a geometric
    bound on the rest of the tail (``w_R q / (1 - q)`` with ``q = a / (R + 1)``
    on the right, ``w_L r / (1 - r)`` with ``r = L / a`` on the left) is below
    ``tolerance / 2`` of the mode's weight, and normalise by the sum.

    Parameters
    ----------
    rate_time : float
        ``a = Λ t >= 0``.
    tolerance : float
        Bound on the Poisson mass outside the window.

    Returns
    -------
    left : int
        First ``k`` of the window.
    weights : ndarray
        Normalised weights for ``k = left, left + 1, ...``.

    Examples
    --------
    >>> left, w = poisson_weights(3.0)
    >>> left, bool(abs(w[3 - left] - math.exp(-3.0) * 27 / 6) < 1e-15)
    (0, True)
    """
    a = float(rate_time)
    if not (a >= 0 and math.isfinite(a)):
        raise SolverError(f"the Poisson rate must be finite and >= 0, got {rate_time!r}")
    if a > MAX_RATE_TIME["uniformization"]:
        raise SolverError(f"the Poisson rate {a:.3g} exceeds {MAX_RATE_TIME['uniformization']:.0e}"
                          f": its window would hold about {17 * math.sqrt(a):.2g} weights")
    if a == 0.0:
        return 0, np.ones(1)
    m = int(math.floor(a))
    half = tolerance / 2.0
    right = [1.0]
    k, w = m, 1.0
    while True:
        q = a / (k + 1)
        if q < 1.0 and w * q / (1.0 - q) <= half:
            break
        w *= q
        k += 1
        right.append(w)
    left = []
    k, w = m, 1.0
    while k > 0:
        r = k / a
        if r < 1.0 and w * r / (1.0 - r) <= half:
            break
        w *= r
        k -= 1
        left.append(w)
    weights = np.array(left[::-1] + right)
    return k, weights / weights.sum()


def independent_groups(spec) -> list[tuple[int, ...]]:
    """Groups of components that no cascade or rate coupling links (indices into
    ``spec.components``).

    Two components are in one group when a cascade on a mode of one has a mode
    of the other among its targets, or when one ``requires`` the other with a
    ``dormant_factor`` other than 1 on a mode (so its rates depend on the
    other's state), transitively. ``requires`` with every dormant factor 1 changes
    only what a model sees, never the chain, and links no group. Without truncation the
    groups evolve independently, so their transient distributions multiply.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: three
    ... components:
    ...   - {name: bus, modes: [{name: failed, rate: 1.0e-3}]}
    ...   - {name: pump, modes: [{name: failed, rate: 1.0e-3}]}
    ...   - {name: valve, modes: [{name: stuck, rate: 1.0e-3}]}
    ... cascades: [{on: bus.failed, then: [pump.failed]}]
    ... ''')
    >>> independent_groups(spec)
    [(0, 1), (2,)]
    """
    names = {c.name: i for i, c in enumerate(spec.components)}
    parent = list(range(len(spec.components)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def join(x, y):
        a, b = root(names[x]), root(names[y])
        if a != b:
            parent[max(a, b)] = min(a, b)

    for k in spec.cascades:
        for t in k.then:
            join(k.on.split(".")[0], t.mode.split(".")[0])
    # a dormant factor != 1 makes a dependent's failure rates depend on its requirements
    for dependent, required in spec.rate_couplings():
        join(dependent, required)
    groups: dict[int, list[int]] = {}
    for i in range(len(parent)):
        groups.setdefault(root(i), []).append(i)
    return [tuple(g) for g in groups.values()]


def product_obstacle(chain: Chain) -> str | None:
    """Why the product form does not apply to ``chain`` (``None`` if it does).

    It applies when the chain is in the ``aggregated`` order, has no
    ``truncated`` state, starts in ``nominal`` and its components fall into at
    least two :func:`independent_groups`: then ``p(t)`` is the product of the
    groups' marginals [Plateau1985]_ (used by :func:`solve` and by the closed
    forms of :mod:`markovsys.solvers.symbolic`).
    """
    spec = chain.spec
    if spec.state_space.order != "aggregated":
        return "it is in the 'sequence' order"
    if chain.truncated is not None:
        return "truncation couples the components (the chain has a 'truncated' state)"
    if chain.initial[0] != 1.0:
        return "the chain does not start in 'nominal'"
    if len(independent_groups(spec)) < 2:
        return "cascades link all components into one group"
    return None


def product_parts(chain: Chain) -> list[tuple[Spec, list[int]]]:
    """The independent parts of ``chain`` whose marginals multiply to ``p(t)``.

    One part per group of :func:`independent_groups`: the spec of the group
    alone (its components, the cascades on them, no event limit, no mission;
    named ``spec[comp,...]``) and the columns of ``chain.space.counts`` that are
    its modes, in the order of the part's own counts. Meaningful only when
    :func:`product_obstacle` is ``None``.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: three
    ... components:
    ...   - {name: bus, modes: [{name: failed, rate: 1.0e-3}]}
    ...   - {name: pump, modes: [{name: failed, rate: 1.0e-3}, {name: leak, rate: 1.0e-4}]}
    ...   - {name: valve, modes: [{name: stuck, rate: 1.0e-3}]}
    ... cascades: [{on: valve.stuck, then: [bus.failed]}]
    ... ''')
    >>> [(sub.name, cols) for sub, cols in product_parts(ms.build_chain(spec))]
    [('three[bus,valve]', [0, 3]), ('three[pump]', [1, 2])]
    """
    spec = chain.spec
    first_col, col = [], 0
    for c in spec.components:
        first_col.append(col)
        col += len(c.modes)
    parts = []
    for group in independent_groups(spec):
        comps = tuple(spec.components[i] for i in group)
        names = {c.name for c in comps}
        sub = replace(spec, name=f"{spec.name}[{','.join(c.name for c in comps)}]",
                      components=comps,
                      cascades=tuple(k for k in spec.cascades if k.on.split(".")[0] in names),
                      state_space=replace(spec.state_space, max_events=None), mission=Mission())
        cols = [first_col[i] + j for i in group for j in range(len(spec.components[i].modes))]
        parts.append((sub, cols))
    return parts


def _pick_transient(chain: Chain, method: str, t: np.ndarray | None = None) -> str:
    check_method(method, SOLVE_METHODS)
    if method == "product":
        why = product_obstacle(chain)
        if why is not None:
            raise SolverError(f"method='product' needs independent groups of components and "
                              f"no truncation, but for {chain.spec.name!r} {why}; use 'auto'")
    if method != "auto":
        return method
    if chain.n_states <= DENSE_MAX_STATES:
        return "dense"
    if product_obstacle(chain) is None:
        return "product"
    if t is not None and _krylov_pays(chain, float(t.max()) if t.size else 0.0):
        return "krylov"
    return "uniformization"


def _krylov_pays(chain: Chain, t_max: float) -> bool:
    """Whether ``auto`` takes ``krylov`` over ``uniformization``: more than
    :data:`DENSE_MAX_STATES` states and ``Λ t_max`` above :data:`KRYLOV_MIN_RATE_TIME`
    (``Λ`` the largest exit rate). Uniformization costs about ``Λ t`` products with
    the matrix (fewer once it settles); a Krylov step costs ``m`` products and
    ``m^2`` vector operations but spans many ``1 / Λ``.
    """
    if chain.n_states < KRYLOV_MIN_STATES:
        return False
    lam = float(-chain.generator.diagonal().min()) if chain.n_states else 0.0
    return lam * t_max > KRYLOV_MIN_RATE_TIME


def check_rate_time(chain: Chain, t_max: float, method: str) -> None:
    """A :class:`SolverError` if ``Λ t_max`` exceeds ``method``'s :data:`MAX_RATE_TIME`.

    Examples
    --------
    >>> import markovsys as ms
    >>> chain = ms.build_chain(ms.loads_spec(
    ...     "markovsys: 1\\nname: a\\ncomponents: [{name: a, modes: [{name: f, rate: 1}]}]\\n"))
    >>> check_rate_time(chain, 1e20, "krylov")
    Traceback (most recent call last):
    ...
    markovsys.errors.SolverError: method 'krylov' solves up to Λ t = 1e+12 (largest exit rate times the last time); here Λ = 1 per h and t = 1e+20 h give Λ t = 1e+20. Use method='dense' (no such limit; chains up to a few thousand states) or steady_state() for the long-run probabilities
    """
    limit = MAX_RATE_TIME.get(method)
    lam = float(-chain.generator.diagonal().min()) if chain.n_states else 0.0
    if limit is None or not lam * t_max > limit:
        return
    unit = chain.spec.time_unit
    raise SolverError(f"method {method!r} solves up to Λ t = {limit:.0e} (largest exit rate "
                      f"times the last time); here Λ = {lam:.3g} per {unit} and t = "
                      f"{t_max:.3g} {unit} give Λ t = {lam * t_max:.3g}. Use method='dense' "
                      "(no such limit; chains up to a few thousand states) or steady_state() "
                      "for the long-run probabilities")


def _solve_dense(chain: Chain, t: np.ndarray) -> np.ndarray:
    q = chain.generator.toarray()
    out = np.empty((t.size, chain.n_states))
    for i, ti in enumerate(t):
        out[i] = chain.initial @ expm_generator(q, ti) if ti > 0 else chain.initial
    return out


def _solve_sparse(chain: Chain, t: np.ndarray) -> np.ndarray:
    out = np.empty((t.size, chain.n_states))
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
    return out


def _uniformized_transpose(q: sp.csr_matrix) -> tuple[sp.csr_matrix, float]:
    """``P^T = I + Q^T / Λ`` as CSR (float64, sorted indices) and ``Λ``, the largest exit rate."""
    exit_rates = -q.diagonal()
    lam = float(exit_rates.max()) if exit_rates.size else 0.0
    if lam <= 0.0:
        return sp.identity(q.shape[0], format="csr"), 0.0
    qt = q.T.tocsr()
    qt.data = qt.data / lam
    # the diagonal as 1 - e_i / Λ, which is >= 0 exactly (instead of 1 + (-e_i / Λ))
    rows = np.repeat(np.arange(qt.shape[0], dtype=qt.indices.dtype), np.diff(qt.indptr))
    on = np.flatnonzero(qt.indices == rows)
    if on.size == qt.shape[0]:  # every state leaves: each row holds its diagonal already
        qt.data[on] = 1.0 - exit_rates[rows[on]] / lam
        qt.sort_indices()
        return qt, lam
    pt = (qt + sp.diags(np.ones(q.shape[0]), format="csr")).tocsr()
    pt.setdiag(1.0 - exit_rates / lam)
    pt.sort_indices()
    return pt, lam


class _MatVec:
    """``y = A @ x`` for a CSR matrix, split into row blocks of equal non-zeros run on threads.

    scipy's CSR kernel releases the GIL, so on a machine with several cores the
    blocks run in parallel; a matrix of fewer than ``2 * min_nnz_per_block``
    non-zeros uses one block. The block count is at most ``max_blocks``
    (default: the number of cores, but at least 2, so the threaded path runs on
    every machine). The calling thread computes the first block and a pool the
    others, each written in place into the result (scipy's kernel behind ``@``;
    on the indep-16 matrix, 1.1 M non-zeros, 0.86 ms a product against 1.0 ms
    for ``@`` per block on two threads).
    """

    def __init__(self, a: sp.csr_matrix, min_nnz_per_block: int = PARALLEL_NNZ_PER_BLOCK,
                 max_blocks: int | None = None):
        if max_blocks is None:
            max_blocks = max(2, os.cpu_count() or 1)
        k = int(max(1, min(max_blocks, a.nnz // max(1, int(min_nnz_per_block)))))
        cuts = np.searchsorted(a.indptr, np.linspace(0, a.nnz, k + 1)[1:-1])
        self.bounds = [0, *sorted(set(int(c) for c in cuts)), a.shape[0]]
        self.blocks = [a[lo:hi] for lo, hi in zip(self.bounds[:-1], self.bounds[1:])]
        self.pool = ThreadPoolExecutor(len(self.blocks) - 1) if len(self.blocks) > 1 else None
        self.a = a

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.pool is None:
            return self.a @ x
        x = np.ascontiguousarray(x, dtype=np.float64)
        y = np.zeros(self.a.shape[0])

        def run(i):
            b, lo, hi = self.blocks[i], self.bounds[i], self.bounds[i + 1]
            if _csr_matvec is None or b.dtype != np.float64:
                y[lo:hi] = b @ x
            else:  # y[lo:hi] += b x, in place (y is zero)
                _csr_matvec(b.shape[0], b.shape[1], b.indptr, b.indices, b.data, x, y[lo:hi])

        # the calling thread takes the first block: one hand-over fewer per product
        futures = [self.pool.submit(run, i) for i in range(1, len(self.blocks))]
        run(0)
        for f in futures:
            f.result()
        return y

    def close(self):
        if self.pool is not None:
            self.pool.shutdown()


# uniformization projects its iterate onto sum 1 and tests for the steady state
# every this many steps (the test bounds every later iterate, so a later test only
# stops at most this many steps later; the rounding drift between two projections
# is a few 1e-16)
_CHECK_EVERY = 4

# the span test takes a new anchor once the one-step change has fallen this many times
# below the anchor's (the chain has settled further: a later anchor gives a smaller bound)
_REANCHOR_DROP = 16.0


class _SpanStop:
    """The span test of uniformization's steady-state stop (see :func:`_solve_uniformization`).

    ``P`` is stochastic, so for any vectors ``||(x - y) P||_1 <= ||x - y||_1``: with an
    anchor iterate ``v_A`` and ``D_s = ||v_{A+s} - v_A||_1``, every later pair of iterates
    ``s`` steps apart differs by at most ``D_s``, and ``||v_{x+1} - v_x||_1 <= δ_A`` (the
    one-step change measured at the anchor) for every ``x >= A``. Writing ``i - c = q s + r``
    (``0 <= r < s``, ``r`` in binary over the spans measured before), every iterate after
    the current one ``v_c`` satisfies

        ||v_i - v_c||_1 <= (i - c) / s * D_s + R_s,   R_s = 3 δ_A + Σ_{4 <= σ < s} D_σ,

    so giving the Poisson weight of every ``i > c`` to ``v_c`` moves the result at time
    ``t_j`` by at most ``D_s / s * E_j + R_s * M_j`` (``E_j = Σ_{i>c} w_i (i - c)``,
    ``M_j = Σ_{i>c} w_i``). The spans double (4, 8, 16, ...), so a chain whose iterate
    has settled to rounding (``D_s`` stays at ~1e-16 as ``s`` grows) is certified after
    about ``1e-16 E / tolerance`` steps, where the one-step bound ``δ E`` never is; a chain
    still drifting, however slowly, has ``D_s`` growing with ``s`` and is never stopped.
    """

    def __init__(self, windows: list[tuple[int, int, np.ndarray]], tolerance: float):
        self.windows = windows
        self.tolerance = tolerance
        self.anchor: np.ndarray | None = None
        self.start = 0
        self.delta = 0.0
        self.span = _CHECK_EVERY
        self.total = 0.0  # Σ D_σ over the spans measured since the anchor

    def _anchor(self, c: int, v: np.ndarray, delta: float) -> None:
        self.anchor, self.start, self.delta = v.copy(), c, delta
        self.span, self.total = _CHECK_EVERY, 0.0

    def settled(self, c: int, v: np.ndarray, delta: float, scratch: np.ndarray) -> bool:
        """Whether every later iterate is close enough to ``v = v_c`` (``delta`` is
        ``||v_c - v_{c-1}||_1``); called every :data:`_CHECK_EVERY` steps."""
        if self.anchor is None:
            self._anchor(c, v, delta)
            return False
        s = c - self.start
        if s != self.span:
            return False
        np.subtract(v, self.anchor, out=scratch)
        np.abs(scratch, out=scratch)
        d = float(scratch.sum())
        rest = 3.0 * self.delta + self.total
        if all(d / s * _tail_steps(w, left, c) + rest * _tail_mass(w, left, c)
               <= self.tolerance for left, right, w in self.windows if right > c):
            return True
        self.total += d
        self.span *= 2
        if delta * _REANCHOR_DROP < self.delta:
            self._anchor(c, v, delta)
        return False


def _tail_mass(w: np.ndarray, left: int, c: int) -> float:
    """``Σ_{i > c} w_i`` of a Poisson window starting at ``left``."""
    return float(w[max(c + 1 - left, 0):].sum())


def _tail_steps(w: np.ndarray, left: int, c: int) -> float:
    """``Σ_{i > c} w_i (i - c)`` of a Poisson window starting at ``left``."""
    first = max(c + 1 - left, 0)
    steps = np.arange(left + first - c, left + w.size - c, dtype=np.float64)
    return float(w[first:] @ steps)


def _solve_uniformization(chain: Chain, t: np.ndarray,
                          tolerance: float = UNIFORMIZATION_TOLERANCE,
                          nnz_per_block: int = PARALLEL_NNZ_PER_BLOCK) -> np.ndarray:
    """Uniformization [Jensen1953]_ for all times in one pass (see the module docstring).

    Every :data:`_CHECK_EVERY` steps the iterate is projected onto sum 1 and two
    steady-state stops are tried; either gives the Poisson weight of every later
    step to the current iterate ``v_{k+1}``, moving each result by at most
    :data:`STEADY_STATE_TOLERANCE` in the 1-norm (bounds in exact arithmetic from the
    iterates as computed):

    * one step: ``δ = ||v_{k+1} - v_k||_1`` never grows, so every later iterate is
      within ``(last - k) δ`` of ``v_{k+1}`` [Malhotra1994]_;
    * spans: :class:`_SpanStop`, which stops chains that settle to rounding long
      before the end (``δ`` stays at ~1e-17 there, so the one-step bound fails once
      ``Λ t`` exceeds ~1e5).
    """
    n = chain.n_states
    out = np.zeros((t.size, n))
    pt, lam = _uniformized_transpose(chain.generator)
    if lam == 0.0:
        out[:] = chain.initial
        return out
    windows = []
    for ti in t:
        left, w = poisson_weights(lam * ti, tolerance)
        windows.append((left, left + w.size - 1, w))
    last = max(r for _, r, _ in windows)
    v = chain.initial.astype(np.float64, copy=True)
    scratch = np.empty(n)
    spans = _SpanStop(windows, STEADY_STATE_TOLERANCE)
    matvec = _MatVec(pt, nnz_per_block)
    try:
        for k in range(last + 1):
            for j, (left, right, w) in enumerate(windows):
                if left <= k <= right:
                    out[j] += w[k - left] * v
            if k == last:
                break
            if k % _CHECK_EVERY:
                v = matvec(v)
                continue
            # every _CHECK_EVERY steps (each is a few passes over the vectors, a
            # quarter of a product's time on sparse rows): P is stochastic, so every
            # iterate sums to 1, and projecting back removes the drift of rounding
            # (as in expm_generator). Both vectors are projected first: the tests work
            # near rounding level, where the drift of an unprojected sum would hide
            # the steady state
            v *= 1.0 / v.sum()
            nxt = matvec(v)
            nxt *= 1.0 / nxt.sum()
            np.subtract(nxt, v, out=scratch)
            np.abs(scratch, out=scratch)
            delta = float(scratch.sum())
            v = nxt
            if (delta * (last - k) <= STEADY_STATE_TOLERANCE
                    or spans.settled(k + 1, v, delta, scratch)):
                for j, (left, right, w) in enumerate(windows):
                    if right > k:
                        out[j] += w[max(k + 1 - left, 0):].sum() * v
                break
    finally:
        matvec.close()
    return out


def _marginal_key(sub: Spec) -> tuple:
    """What the marginal of a part depends on: equal keys, equal marginals (names aside)."""
    local = {m.key: j for j, m in enumerate(sub.modes)}
    comps = {c.name: i for i, c in enumerate(sub.components)}
    return (tuple((c.count, tuple((m.rate_per_time_unit, m.repair_rate_per_time_unit,
                                   m.dormant_factor) for m in c.modes),
                   # a requirement outside the part has every dormant factor 1: no effect
                   tuple(comps[r] for r in c.requires if r in comps))
                  for c in sub.components),
            tuple((local[k.on], k.probability, tuple((local[x.mode], x.units) for x in k.then))
                  for k in sub.cascades))


def _solve_product(chain: Chain, t: np.ndarray) -> np.ndarray:
    """Product of the parts' marginals [Plateau1985]_ (see the module docstring)."""
    counts = chain.space.counts
    out = np.ones((t.size, chain.n_states))
    solved = {}  # parts equal up to names share their marginal
    for sub, cols in product_parts(chain):
        key = _marginal_key(sub)
        if key not in solved:
            sub_chain = build_chain(sub)
            sub_p = solve(sub_chain, t).probabilities
            sub_codes = state_codes(sub, sub_chain.space.counts)
            order = np.argsort(sub_codes, kind="stable")
            solved[key] = (sub_codes[order], sub_p[:, order])
        sorted_codes, sorted_p = solved[key]
        out *= sorted_p[:, np.searchsorted(sorted_codes, state_codes(sub, counts[:, cols]))]
    return out


# ---------------------------------------------------------------- Krylov (Sidje 1998)
#: Bound on the sum of the Krylov solver's local error estimates up to the last
#: requested time (each step's estimate is for the 2-norm of its error, as in
#: [Sidje1998]_; negative entries clipped are counted in it).
KRYLOV_TOLERANCE = 1e-10

#: Dimension ``m`` of the Krylov subspaces of :func:`krylov_transient`.
KRYLOV_DIMENSION = 30

#: ``auto`` picks ``krylov`` over ``uniformization`` from this many states ...
KRYLOV_MIN_STATES = DENSE_MAX_STATES + 1

#: ... when ``Λ t`` (largest exit rate times the last time) exceeds this (see
#: :func:`_krylov_pays`; measured: a 4,096-state stiff repairable chain at
#: ``Λ t = 3.3e5``, uniformization 111 s, Krylov 9.5 s).
KRYLOV_MIN_RATE_TIME = 1e5

# step control of [Sidje1998]_: safety factor and the most rejections of one step
_KRYLOV_GAMMA = 0.9
_KRYLOV_MAX_REJECTIONS = 20
# clipped negative mass below this is rounding, not counted as error
_KRYLOV_ROUNDING = 1e-12
# a step's error estimate at this level is rounding (accepted whatever the step)
_KRYLOV_STEP_ROUNDING = 1e-15


def _round_up_2_digits(x: float) -> float:
    """``x > 0`` rounded up to two significant digits (the step sizes of [Sidje1998]_)."""
    s = 10.0 ** (math.floor(math.log10(x)) - 1)
    return math.ceil(x / s) * s


def _arnoldi(matvec, w: np.ndarray, beta: float, m: int, breakdown: float):
    """Arnoldi process on ``A`` (``matvec``) from ``w / beta``.

    Returns ``(V, H, k, happy)``: the orthonormal basis as rows of ``V`` (``k + 1``
    rows, or ``k`` after a happy breakdown), the augmented Hessenberg matrix of
    [Sidje1998]_ (``(m + 2) x (m + 2)``: ``H[m + 1, m] = 1`` and ``||A v_{m+1}||``
    in ``H[m + 1, m + 1]`` for the error estimate, which does not enter ``exp``
    because it is cleared before use) and whether the space became invariant.
    Classical Gram-Schmidt, repeated once when it cancels more than 30 % of the
    norm (the "twice is enough" rule), as BLAS-2 products.
    """
    n = w.size
    v = np.empty((m + 1, n))
    h = np.zeros((m + 2, m + 2))
    v[0] = w / beta
    for j in range(m):
        p = matvec(v[j])
        before = float(np.linalg.norm(p))
        c = v[:j + 1] @ p
        p -= c @ v[:j + 1]
        s = float(np.linalg.norm(p))
        if s < 0.7 * before:
            c2 = v[:j + 1] @ p
            p -= c2 @ v[:j + 1]
            c += c2
            s = float(np.linalg.norm(p))
        h[:j + 1, j] = c
        if s <= breakdown:
            return v[:j + 1], h[:j + 1, :j + 1], j + 1, True
        h[j + 1, j] = s
        v[j + 1] = p / s
    h[m + 1, m] = 1.0
    h[m + 1, m + 1] = float(np.linalg.norm(matvec(v[m])))
    return v, h, m, False


def _krylov_try(v, h, k, happy, beta, step, rate_tol, breakdown):
    """One trial step of length ``step`` on the Arnoldi factorisation.

    Returns ``(w, error)``: the candidate ``exp(step A) w_0`` made non-negative
    and summing to 1, and the error estimate of [Sidje1998]_ plus the mass of
    the negative entries clipped (beyond rounding, :data:`_KRYLOV_ROUNDING`).
    """
    if happy:
        f = sla.expm(step * h)
        w, err = beta * (f[:, 0] @ v), breakdown
        xm = 1.0 / k
    else:
        avnorm = h[k + 1, k + 1]
        hh = h.copy()
        hh[k + 1, k + 1] = 0.0
        f = sla.expm(step * hh)
        w = beta * (f[:k + 1, 0] @ v)
        p1 = abs(beta * f[k, 0])
        p2 = abs(beta * f[k + 1, 0] * avnorm)
        if p1 > 10.0 * p2:
            err, xm = p2, 1.0 / k
        elif p1 > p2:
            err, xm = p1 * p2 / (p1 - p2), 1.0 / k
        else:
            err, xm = p1, 1.0 / max(k - 1, 1)
    negative = float(-w[w < 0].sum())
    w = np.maximum(w, 0.0)
    total = w.sum()
    if not total > 0:
        return None, math.inf, xm
    w *= 1.0 / total
    # negative entries of rounding size are no approximation error
    return w, err + (negative if negative > _KRYLOV_ROUNDING else 0.0), xm


def krylov_transient(a, v0: np.ndarray, times: np.ndarray, tolerance: float = KRYLOV_TOLERANCE,
                     m: int = KRYLOV_DIMENSION) -> np.ndarray:
    """``exp(t A) v0`` at each time for a transposed generator ``A = Q^T`` (probability
    vectors), by Krylov subspace projection with adaptive time steps [Sidje1998]_.

    Each step builds an Arnoldi basis of ``span{w, A w, ..., A^{m-1} w}``, takes
    ``exp(τ A) w ≈ β V exp(τ H) e_1`` with the ``(m + 2)``-wide augmented ``H``
    (whose last row gives the local error estimate), accepts the step when the
    estimate is at most ``τ x tolerance / t_max`` and otherwise shrinks ``τ`` by
    ``0.9 (τ ε / err)^{1/m}`` (at least by half); after an accepted step the next
    ``τ`` grows by the same rule. The Markov variant: every accepted vector is clipped at 0 and
    rescaled to sum 1 (``exp(t Q)`` is stochastic), and the clipped mass counts as
    error (beyond 1e-12, rounding). The local estimates sum to at most ``tolerance``
    up to the last time, plus 1e-15 per step whose estimate is at rounding level
    (shorter steps would not lower it).

    Parameters
    ----------
    a : sparse matrix, shape (n, n)
        ``Q^T`` (columns sum to 0, off-diagonal entries >= 0).
    v0 : ndarray, shape (n,)
        The distribution at ``t = 0`` (sums to 1).
    times : ndarray
        Times ``>= 0``, any order.
    tolerance : float
    m : int
        Krylov dimension.

    Returns
    -------
    ndarray, shape (len(times), n)

    Raises
    ------
    SolverError
        If a step is rejected more than 20 times in a row.

    References
    ----------
    [Sidje1998]_ (see the module docstring).

    Examples
    --------
    >>> q = sp.csr_matrix(np.array([[-2.0, 2.0], [1.0, -1.0]]))
    >>> p = krylov_transient(q.T.tocsr(), np.array([1.0, 0.0]), np.array([0.5]))
    >>> exact = sla.expm(q.toarray() * 0.5)[0]
    >>> bool(np.abs(p[0] - exact).max() < 1e-12)
    True
    """
    n = v0.size
    out = np.empty((times.size, n))
    t_max = float(times.max()) if times.size else 0.0
    anorm = float(abs(a).sum(axis=0).max()) if a.nnz else 0.0
    w = np.asarray(v0, dtype=np.float64).copy()
    if t_max == 0.0 or anorm == 0.0:
        out[:] = w
        return out
    m = max(1, min(m, n))  # m = n: the space is invariant, a happy breakdown
    rate_tol = tolerance / t_max
    # a residual below this ends the basis: its error over any step tau is below tau x rate_tol
    breakdown = rate_tol
    beta = float(np.linalg.norm(w))
    fact = ((m + 1) / math.e) ** (m + 1) * math.sqrt(2.0 * math.pi * (m + 1))
    step = _round_up_2_digits((1.0 / anorm) * (fact * rate_tol / (4.0 * beta * anorm)) ** (1.0 / m))
    matvec = _MatVec(a.tocsr())
    now = 0.0
    try:
        for i in np.argsort(times, kind="stable"):
            while now < times[i]:
                w, now, step = _krylov_advance(matvec, w, now, float(times[i]), step, m,
                                               rate_tol, breakdown)
            out[i] = w
    finally:
        matvec.close()
    return out


def _krylov_advance(matvec, w, now, target, step, m, rate_tol, breakdown):
    """One accepted Krylov step from ``now`` towards ``target``: ``(w, now, next step)``."""
    beta = float(np.linalg.norm(w))
    v, h, k, happy = _arnoldi(matvec, w, beta, m, breakdown)
    tau = target - now if happy else min(step, target - now)
    for _ in range(_KRYLOV_MAX_REJECTIONS):
        cand, err, xm = _krylov_try(v, h, k, happy, beta, tau, rate_tol, breakdown)
        # an estimate at rounding level passes: shorter steps would not lower it; a trial
        # whose exponential overflowed has no candidate, even in an invariant space
        if cand is not None and (happy or err <= max(tau * rate_tol, _KRYLOV_STEP_ROUNDING)):
            grow = _KRYLOV_GAMMA * tau * (tau * rate_tol / max(err, 1e-300)) ** xm
            # the last step lands on the target exactly (now + (target - now) may not)
            done = target if tau >= target - now else now + tau
            return cand, done, _round_up_2_digits(min(grow, 1e300))
        # the rule assumes err ~ tau^(m + 1); near rounding it falls far slower, so
        # a rejected step is at least halved (and exactly halved after an overflow)
        tau = _round_up_2_digits(0.5 * tau if not math.isfinite(err) else
                                 min(_KRYLOV_GAMMA * tau * (tau * rate_tol / err) ** xm,
                                     0.5 * tau))
    raise SolverError(f"the Krylov solver rejected {_KRYLOV_MAX_REJECTIONS} steps in a row at "
                      f"t = {now:.6g} (error estimate {err:.3g}); use method='uniformization'")


def _solve_krylov(chain: Chain, t: np.ndarray) -> np.ndarray:
    """:func:`krylov_transient` on ``Q^T`` from the chain's initial distribution."""
    return krylov_transient(chain.generator.T.tocsr(), chain.initial, t)


def _clean(p: np.ndarray, what: str) -> np.ndarray:
    low = p.min() if p.size else 0.0
    if low < -_NEGATIVE_TOLERANCE:
        raise SolverError(f"the {what} has a probability of {low:.3g} < 0: the solver lost "
                          "accuracy (report this with the spec)")
    return np.maximum(p, 0.0)


def solve(chain: Chain, times: Sequence[float] | None = None, method: str = "auto", *,
          parallel_nnz_per_block: int | None = None) -> Solution:
    """Transient state probabilities ``p(t) = p(0) exp(Q t)``.

    Parameters
    ----------
    chain : Chain
    times : sequence of float, optional
        Times in the spec's time unit; default: the spec's ``mission.times``.
    method : {"auto", "dense", "product", "uniformization", "krylov", "sparse"}
        ``auto`` uses ``dense`` up to :data:`DENSE_MAX_STATES` states; beyond,
        ``product`` when the chain splits into independent groups of
        components without truncation, else ``krylov`` when ``Λ t`` exceeds
        :data:`KRYLOV_MIN_RATE_TIME`, else ``uniformization``. ``sparse``
        (``expm_multiply``) is used only when asked for. See the module
        docstring for each method.
    parallel_nnz_per_block : int, optional
        Uniformization only: non-zeros per row block of its threaded
        matrix-vector product (default :data:`PARALLEL_NNZ_PER_BLOCK`); a
        matrix with at least twice this many runs on threads. The result does
        not depend on it (up to rounding).

    Returns
    -------
    Solution
        ``Solution.method`` names the method used.

    Raises
    ------
    SolverError
        For negative or non-finite times, an unknown method, ``product`` on a
        chain it does not apply to, or no times.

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
    t = check_times(times)
    if t.size == 0:
        line, _ = chain.spec.locate("mission.times")
        where = f"{chain.spec.source}:{line}: mission.times: " if line else f"{chain.spec.source}: "
        raise SolverError(f"{where}no times to solve at: pass times or set mission.times in "
                          "the spec")
    how = _pick_transient(chain, method, t)
    check_rate_time(chain, float(t.max()), how)
    if how == "uniformization":
        block = PARALLEL_NNZ_PER_BLOCK if parallel_nnz_per_block is None else parallel_nnz_per_block
        if int(block) < 1:
            raise SolverError(f"parallel_nnz_per_block must be >= 1, got {block}")
        out = _solve_uniformization(chain, t, nnz_per_block=int(block))
    else:
        worker = {"dense": _solve_dense, "sparse": _solve_sparse, "product": _solve_product,
                  "krylov": _solve_krylov}[how]
        out = worker(chain, t)
    return Solution(chain, tuple(float(x) for x in t), _clean(out, "transient solution"), how)


def _averages_dense(chain: Chain, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Interval averages from ``p`` at ``t = 0`` with :func:`expm_and_integral`."""
    out = np.empty((d.size, chain.n_states))
    q = chain.generator.toarray()
    for m, T in enumerate(d):
        e, f = expm_and_integral(q, T)
        out[m] = p @ f / T
        p = p @ e
    return out


def _averages_sparse(chain: Chain, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Interval averages with ``expm_multiply`` [AlMohy2011]_ on Van Loan's augmented matrix."""
    n = chain.n_states
    out = np.empty((d.size, n))
    qt = chain.generator.T.tocsr()
    aug = sp.bmat([[qt, None], [sp.identity(n, format="csr"), sp.csr_matrix((n, n))]],
                  format="csr")
    for m, T in enumerate(d):
        v = spla.expm_multiply(aug * T, np.concatenate([p, np.zeros(n)]))
        out[m] = v[n:] / T
        p = v[:n]
    return out


def interval_averages(chain: Chain, durations: Sequence[float], method: str = "auto",
                      start: np.ndarray | None = None) -> IntervalAverages:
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
        ``auto`` is ``dense`` (:func:`expm_and_integral`) up to
        :data:`DENSE_MAX_STATES` states and ``sparse`` (``expm_multiply`` on the
        augmented matrix) beyond.
    start : ndarray, optional
        Distribution at ``t = 0`` (default: the chain's initial distribution).

    Returns
    -------
    IntervalAverages
        ``probabilities`` has shape (M, n_states).

    Raises
    ------
    SolverError
        For no durations, a duration that is not finite and > 0, or an unknown method.

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: one
    ... components: [{name: a, modes: [{name: failed, rate: 1.0}]}]
    ... ''')
    >>> avg = ms.interval_averages(ms.build_chain(spec), [1.0, 2.0])
    >>> avg.starts, avg.labels
    ((0.0, 1.0), ('nominal', 'a.failed'))
    >>> bool(abs(avg.at(0)["a.failed"] - np.exp(-1.0)) < 1e-14)  # 1 - (1 - e^-1) / 1
    True
    """
    d = check_times(durations)
    if d.size == 0 or np.any(d <= 0):
        raise SolverError(f"interval durations must be > 0, got {list(map(float, d))}")
    how = pick_method(chain.n_states, method, INTERVAL_METHODS, "dense", DENSE_MAX_STATES)
    p = (chain.initial if start is None else np.asarray(start, dtype=float)).copy()
    check_rate_time(chain, float(d.max()), how)
    worker = _averages_dense if how == "dense" else _averages_sparse
    out = _clean(worker(chain, d, p), "interval average")
    starts = np.concatenate([[0.0], np.cumsum(d)[:-1]])
    return IntervalAverages(tuple(map(float, d)), tuple(map(float, starts)), chain.labels, out)


def period_probabilities(chain: Chain, periods: Sequence[float],
                         averaged: bool = False) -> Solution:
    """``p(T)`` at each period ``T`` or, with ``averaged``, the mean of ``p`` over ``[0, T]``
    (the initial distribution for ``T = 0``).

    The two readings of "the probability over a period" in a design study
    ([Agte2010]_ uses ``p(T)``).

    Examples
    --------
    >>> import markovsys as ms
    >>> chain = ms.build_chain(ms.loads_spec(
    ...     "markovsys: 1\\nname: a\\ncomponents: [{name: a, modes: [{name: f, rate: 1}]}]\\n"))
    >>> p = period_probabilities(chain, [1.0], averaged=True).probabilities[0]
    >>> round(float(p[0]), 12)  # (1 - exp(-1)) / 1
    0.632120558829
    """
    t = check_times(periods)
    if not averaged:
        return solve(chain, t)
    p = np.vstack([interval_averages(chain, [T]).probabilities[0] if T > 0 else chain.initial
                   for T in t])
    return Solution(chain, tuple(float(x) for x in t), p, "average")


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
