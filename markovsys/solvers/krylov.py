"""Krylov subspace projection of ``exp(t Q^T) p(0)`` with adaptive time steps (Sidje 1998).

:func:`krylov_transient` (Arnoldi on ``Q^T``, Sidje's local error estimate and step-size
control, each accepted vector clipped at 0 and rescaled to sum 1). Called through
:func:`markovsys.solvers.numeric.solve` (``method="krylov"``, which ``auto`` picks for
large stiff chains).

References
----------
.. [Sidje1998] R. B. Sidje, "Expokit: a software package for computing matrix
   exponentials", ACM Trans. Math. Softw. 24 (1998).
"""

from __future__ import annotations

import contextlib
import math
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..errors import SolverError
from .uniformization import _MatVec

__all__ = ["krylov_transient", "KRYLOV_TOLERANCE", "KRYLOV_DIMENSION", "KRYLOV_MAX_RATE_TIME"]

#: Bound on the sum of the Krylov solver's local error estimates up to the last
#: requested time (each step's estimate is for the 2-norm of its error, as in
#: [Sidje1998]_; negative entries clipped are counted in it).
KRYLOV_TOLERANCE = 1e-10

#: Dimension ``m`` of the Krylov subspaces of :func:`krylov_transient`.
KRYLOV_DIMENSION = 30

#: Largest ``Λ t`` the Krylov solver accepts (see
#: :data:`markovsys.solvers.numeric.MAX_RATE_TIME`): its error allowed per unit time,
#: ``KRYLOV_TOLERANCE / t``, is far below rounding there, and the local error estimates
#: stay at their rounding floor (1e-17 .. 1e-15), so the steps stop growing even on a
#: settled chain. Measured on a 256-state stiff repairable chain: 0.7 s at 1e11, 24 s at
#: 3e11 (9,000 steps of about 10 h), no end within 300 s at 9e11.
KRYLOV_MAX_RATE_TIME = 1e11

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


def krylov_transient(a: sp.spmatrix | sp.sparray, v0: np.ndarray, times: np.ndarray,
                     tolerance: float = KRYLOV_TOLERANCE, m: int = KRYLOV_DIMENSION) -> np.ndarray:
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
    with _one_blas_thread():
        try:
            for i in np.argsort(times, kind="stable"):
                while now < times[i]:
                    w, now, step = _krylov_advance(matvec, w, now, float(times[i]), step, m,
                                                   rate_tol, breakdown)
                out[i] = w
        finally:
            matvec.close()
    return out


def _one_blas_thread() -> Any:
    """A context in which the BLAS libraries use one thread (threadpoolctl, if installed).

    Krylov's BLAS work is small: the ``(m + 2)``-wide exponentials of the trials and the
    Gram-Schmidt products with ``m`` vectors. OpenBLAS threads spun against each other and
    against the row-block threads of the CSR product on them; measured on a 4,096-state
    stiff chain on this 2-core machine under load (``benchmarks/krylov_costs.py``): the
    trials 7.5 s -> 0.43 s, Gram-Schmidt 4.3 s -> 2.8 s, the solve 14.9 s -> 5.5 s.
    """
    try:
        from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]
    except ImportError:  # pragma: no cover - without it, the BLAS keeps its threads
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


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
