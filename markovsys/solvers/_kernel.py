"""The private matrix-exponential kernel the solvers share: limits, method names, scaling and
squaring, the stochastic projection and the checks of times and methods.

:mod:`markovsys.solvers.numeric` (``exp(Q t)``, interval averages) and
:mod:`markovsys.solvers.sensitivity` (Fréchet derivatives of ``exp``) both compute
exponentials of generators by scaling and squaring [AlMohy2009]_: the step ``t`` is
halved ``s`` times (:func:`doublings`) until the scaled matrix has a norm of at most
1/2, exponentiated there with scipy's Padé ``expm``, and squared back ``s`` times.
After every square the result is projected back onto the set it is known to lie in
(:func:`stochastic`): ``exp(Q t)`` is a stochastic matrix, and the integral
``∫_0^t exp(Q s) ds`` of Van Loan's augmented matrix [VanLoan1978]_ is non-negative
with rows summing to ``t``. The projection only removes rounding; without it the
rounding error of the row sums doubles with every square, which for ``||Q|| t = 1e8``
loses about 1e-8 of probability mass.

Private to :mod:`markovsys`: the solvers and :mod:`markovsys.assessment.sensitivity`
(for the same checks of times) import from here; the public names are re-exported by
the solver modules.

References
----------
.. [AlMohy2009] A. H. Al-Mohy, N. J. Higham, "A new scaling and squaring
   algorithm for the matrix exponential", SIAM J. Matrix Anal. Appl. 31 (2009).
.. [VanLoan1978] C. F. Van Loan, "Computing integrals involving the matrix
   exponential", IEEE Trans. Autom. Control 23 (1978).
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from ..errors import SolverError

# ---------------------------------------------------------------- dense-size limits
# Both limits bound the cost of a dense exponential, which grows with the cube of the
# width of the matrix exponentiated, but the matrices differ in width and number.

#: Chains up to this many states are solved with dense ``expm``
#: (:func:`markovsys.solvers.numeric.solve`, ``interval_averages``): one ``n``-wide
#: matrix per time (``2n`` wide for an interval average).
DENSE_MAX_STATES = 1200

#: Chains up to this many states get a dense *sensitivity* method under
#: ``method="auto"`` (:mod:`markovsys.solvers.sensitivity`). Lower than
#: :data:`DENSE_MAX_STATES` because the Fréchet block matrices are ``2n`` wide for
#: ``p(t)`` and ``4n`` wide for interval averages, and one is exponentiated per rate
#: parameter and per time: at 400 states the widest, 1,600, is of the order of the
#: 2,400-wide interval-average matrix of the largest dense chain.
DENSE_BLOCK_MAX_STATES = 400

# ---------------------------------------------------------------- method names
#: Values of ``method`` for :func:`markovsys.solvers.numeric.solve`.
SOLVE_METHODS = ("auto", "dense", "sparse", "uniformization", "product", "krylov")

#: Values of ``method`` for :func:`markovsys.solvers.numeric.interval_averages`.
INTERVAL_METHODS = ("auto", "dense", "sparse")

#: Values of ``method`` for the sensitivities of :mod:`markovsys.solvers.sensitivity`.
SENSITIVITY_METHODS = ("auto", "block", "frechet", "sparse")


# ---------------------------------------------------------------- scaling and squaring
def norm_inf(a: np.ndarray) -> float:
    """``||A||_∞``, the largest absolute row sum (0 for an empty matrix); of a stack of
    matrices ``(..., n, n)``, the largest of theirs."""
    return float(np.abs(a).sum(axis=-1).max()) if a.size else 0.0


def doublings(t: float, *matrices: np.ndarray) -> int:
    """Number of squarings ``s`` of the scaling and squaring of ``exp(M t)``.

    ``s`` is the least with ``(Σ_i ||M_i||_∞) t / 2^s <= 1/2``, where the ``M_i``
    are the blocks of the matrix exponentiated (the generator, and a direction of
    differentiation for the Fréchet blocks): their norms bound its norm.

    Parameters
    ----------
    t : float
        The step, ``>= 0``.
    *matrices : ndarray
        Dense square matrices, or stacks of them (``(B, n, n)``: the largest norm of
        the stack counts, so one ``s`` serves the whole batch).

    Returns
    -------
    int

    Examples
    --------
    >>> q = np.array([[-3.0, 3.0], [0.0, 0.0]])  # ||Q||_inf = 6
    >>> doublings(1.0, q), doublings(0.05, q), doublings(1.0, q, q)
    (4, 0, 5)
    """
    norm_t = sum(norm_inf(m) for m in matrices) * t
    return max(0, math.ceil(math.log2(norm_t)) + 1) if norm_t > 0.5 else 0


def stochastic(e: np.ndarray, row_sum: float = 1.0, divide: bool = False) -> np.ndarray:
    """Project ``e`` onto the non-negative matrices with rows summing to ``row_sum``.

    Negative entries (rounding) become 0 and every row is rescaled: with
    ``row_sum=1`` onto the stochastic matrices (where ``exp(Q t)`` lies); with
    ``row_sum=t`` onto the set ``∫_0^t exp(Q s) ds`` lies in. Returns a new array
    (``e`` is left as it is).

    Parameters
    ----------
    e : ndarray, shape (n, n) or (B, n, n)
    row_sum : float
    divide : bool
        Divide each row by its sum (``row_sum`` must be 1) instead of multiplying it
        by ``row_sum / sum``. The two differ by at most one unit in the last place
        per entry; the sensitivity kernels divide and the transient solver
        multiplies, as they always have, because the golden outputs of
        ``tests/test_golden.py`` (forward-difference quotients amplify the last
        place) pin each rounding to 1e-12.

    Examples
    --------
    >>> stochastic(np.array([[1.0, 3.0], [-1e-17, 2.0]])).tolist()
    [[0.25, 0.75], [0.0, 1.0]]
    >>> stochastic(np.array([[1.0, 3.0]]), row_sum=2.0).tolist()
    [[0.5, 1.5]]
    """
    e = np.maximum(e, 0.0)
    if divide:
        if row_sum != 1.0:
            raise ValueError(f"divide=True projects onto row sums of 1, not {row_sum!r}")
        e /= e.sum(axis=-1, keepdims=True)
    else:
        e *= row_sum / e.sum(axis=-1, keepdims=True)
    return e


#: Degree of the Taylor polynomial of :func:`expm_taylor`: for ``||A|| <= 1/2`` the
#: remainder is below ``0.5^19 / 19! < 2e-23``, far below the rounding of the sum.
TAYLOR_DEGREE = 18


def expm_taylor(a: np.ndarray) -> np.ndarray:
    """``exp(A)`` of each matrix of a stack ``(B, n, n)`` with ``||A||_∞ <= 1/2``
    (the scaled step of scaling and squaring; Taylor polynomial of degree
    :data:`TAYLOR_DEGREE` in Horner form).

    scipy's Padé ``expm`` treats a stack one matrix at a time and each small product
    goes through the threaded BLAS; a batched ``matmul`` of the whole stack is an
    order of magnitude faster for small chains.

    Examples
    --------
    >>> a = np.array([[[-0.5, 0.5], [0.0, 0.0]]])
    >>> bool(abs(expm_taylor(a)[0, 0, 0] - np.exp(-0.5)) < 1e-16)
    True
    """
    eye = np.eye(a.shape[-1])
    r = eye + a / TAYLOR_DEGREE
    for k in range(TAYLOR_DEGREE - 1, 0, -1):
        r = eye + (a @ r) / k
    return r


# ---------------------------------------------------------------- checks
def check_times(times: Iterable[float] | np.ndarray, what: str = "times", nonempty: bool = False) -> np.ndarray:
    """``times`` as a flat float array, each finite and ``>= 0``.

    Parameters
    ----------
    times : iterable of float
    what : str
        What the values are, for the messages (``"interval durations"``).
    nonempty : bool
        Refuse an empty list too.

    Raises
    ------
    SolverError
        Naming the offending values.

    Examples
    --------
    >>> check_times([0, 2.5]).tolist()
    [0.0, 2.5]
    >>> check_times([1.0, -2.0])
    Traceback (most recent call last):
    ...
    markovsys.errors.SolverError: times must be finite and >= 0; offending values: [-2.0]
    """
    t = np.asarray(list(times), dtype=float)
    if t.ndim != 1 or (nonempty and t.size == 0):
        need = "a non-empty" if nonempty else "a"
        raise SolverError(f"{what} must be {need} flat list of numbers, got {times!r}")
    bad = t[~np.isfinite(t) | (t < 0)]
    if bad.size:
        raise SolverError(f"{what} must be finite and >= 0; offending values: {bad.tolist()}")
    return t


def check_method(method: str, methods: tuple[str, ...], what: str = "method") -> str:
    """``method`` if it is one of ``methods``, else a :class:`SolverError` listing them."""
    if method not in methods:
        raise SolverError(f"unknown {what} {method!r}; expected one of "
                          f"{', '.join(repr(m) for m in methods)}")
    return method


def pick_method(n_states: int, method: str, methods: tuple[str, ...], dense: str,
                limit: int, what: str = "method") -> str:
    """The method to use: ``method``, or for ``"auto"`` ``dense`` up to ``limit`` states
    and ``"sparse"`` beyond.

    Examples
    --------
    >>> pick_method(10, "auto", SENSITIVITY_METHODS, "block", DENSE_BLOCK_MAX_STATES)
    'block'
    >>> pick_method(10**4, "auto", INTERVAL_METHODS, "dense", DENSE_MAX_STATES)
    'sparse'
    """
    check_method(method, methods, what)
    if method == "auto":
        return dense if n_states <= limit else "sparse"
    return method
