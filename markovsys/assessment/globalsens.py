"""Global sensitivity: Sobol first-order and total indices over a box of design variables.

The ±10 % study of [Agte2010]_ changes one variable at a time about a baseline. It
cannot see an effect that needs two variables to move together (an interaction) nor
one that happens only inside the box (a design that starts to lose a state between
the low and the high values of two variables). Variance-based indices can: for an
output ``Y = f(X)`` with the variables ``X_i`` independent and uniform over their
ranges,

* the first-order index ``S1_i = Var(E[Y | X_i]) / Var(Y)`` is the share of the
  variance that ``X_i`` explains alone;
* the total index ``ST_i = E[Var(Y | X_~i)] / Var(Y)`` is its share with every
  interaction it takes part in, so ``ST_i - S1_i`` is the share of its interactions.

They are estimated with the Saltelli scheme (a scrambled Sobol' sequence of ``N``
base samples, ``N (d + 2)`` evaluations of ``f`` without the second-order indices)
and Jansen's estimators, with bootstrap confidence intervals, by SALib
(:mod:`SALib.sample.sobol`, :mod:`SALib.analyze.sobol`; the ``optimize`` extra).
``f`` is evaluated once, on all samples together, so a surrogate
(:class:`~markovsys.assessment.surrogate.DesignSurrogate`) predicts them in one call;
every output column of ``f`` gets its own indices from the same samples.

Where the global indices and one-at-a-time changes disagree
-------------------------------------------------------------
:func:`disagreements` compares, for one output, each variable's indices with its
one-at-a-time change ``r_i`` (``Y(high) - Y(low)`` with the other variables at the
baseline); ``spread`` is ``max Y - min Y`` over the Sobol samples. A variable gets

``interactions``
    when ``ST - S1 >= 0.1`` and ``ST - S1`` exceeds the sum of the two confidence
    half-widths: at least a tenth of the variance comes from its interactions, which a
    change of one variable at a time cannot show;
``threshold/nonlinear``
    when ``ST >= 0.1``, ``ST`` exceeds its confidence half-width and
    ``|r_i| < 0.05 spread``: the variable matters globally while the one-at-a-time change sees (almost) nothing -- a threshold crossed only
    inside the box (a state lost when two variables are both high) or an effect that
    cancels between low and high;
``rank vs <other>``
    when the two methods order it and another variable oppositely, each by a clear
    margin: ``ST`` differs by more than the two confidence half-widths and ``|r|``
    by more than ``0.05 spread``.

A constant output (``Var(Y) = 0``, e.g. a class probability that no design changes)
has indices 0 and no flags.

Examples
--------
``Y = x + 2 y`` on the unit square: ``S1 = ST = 1/5, 4/5``:

>>> a = sobol_indices(lambda x: x[:, 0] + 2 * x[:, 1], [0, 0], [1, 1], names=["x", "y"],
...                   samples=256)
>>> [round(i.total, 1) for i in a.outputs[0].indices]
[0.2, 0.8]

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
.. [Saltelli2010] A. Saltelli, P. Annoni, I. Azzini, F. Campolongo, M. Ratto,
   S. Tarantola, "Variance based sensitivity analysis of model output. Design and
   estimator for the total sensitivity index", Computer Physics Communications 181
   (2010) 259-270.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import GlobalSensitivityError

__all__ = ["DEFAULT_SAMPLES", "INTERACTION_MIN", "IMPORTANT_MIN", "ONE_AT_A_TIME_SMALL",
           "GlobalSensitivityError", "SobolIndex", "SobolIndices", "SobolAnalysis",
           "check_samples", "require_salib", "sobol_indices", "disagreements"]

#: Base samples ``N`` of the Saltelli scheme by default (``N (d + 2)`` evaluations).
DEFAULT_SAMPLES = 1024
#: Smallest ``N`` accepted (the bootstrap confidence means little below).
MIN_SAMPLES = 16
#: ``ST - S1`` from which a variable is flagged for its interactions.
INTERACTION_MIN = 0.1
#: ``ST`` from which a variable matters globally.
IMPORTANT_MIN = 0.1
#: A one-at-a-time change below this fraction of the output's spread "sees nothing".
ONE_AT_A_TIME_SMALL = 0.05

#: The flags of :func:`disagreements`.
INTERACTIONS, THRESHOLD, RANK = "interactions", "threshold/nonlinear", "rank vs"


@dataclass(frozen=True)
class SobolIndex:
    """The Sobol indices of one variable for one output.

    Attributes
    ----------
    variable : str
    first_order, first_order_conf : float
        ``S1`` and the half-width of its confidence interval.
    total, total_conf : float
        ``ST`` and the half-width of its confidence interval.
    """

    variable: str
    first_order: float
    first_order_conf: float
    total: float
    total_conf: float

    @property
    def interaction(self) -> float:
        """``ST - S1``: the share of the variance from the variable's interactions."""
        return self.total - self.first_order


@dataclass(frozen=True)
class SobolIndices:
    """The indices of every variable for one output.

    Attributes
    ----------
    output : str
    mean, variance, spread : float
        Of the output over the samples (``spread``: max - min).
    indices : tuple of SobolIndex
        In the variables' order.
    """

    output: str
    mean: float
    variance: float
    spread: float
    indices: tuple[SobolIndex, ...]

    @property
    def constant(self) -> bool:
        """Whether the output does not change over the samples (indices 0)."""
        return self.spread == 0.0

    def index(self, variable: str) -> SobolIndex:
        """The indices of ``variable``."""
        for i in self.indices:
            if i.variable == variable:
                return i
        raise KeyError(f"no variable {variable!r}; variables: "
                       f"{', '.join(i.variable for i in self.indices)}")


@dataclass(frozen=True)
class SobolAnalysis:
    """What :func:`sobol_indices` computed.

    Attributes
    ----------
    samples : int
        Base samples ``N``.
    n_evaluations : int
        Points ``f`` was evaluated at: ``N (d + 2)``.
    conf_level : float
        Of the confidence intervals (bootstrap).
    seed : int
    outputs : tuple of SobolIndices
        One per output column of ``f``.
    """

    samples: int
    n_evaluations: int
    conf_level: float
    seed: int
    outputs: tuple[SobolIndices, ...]


def check_samples(samples: Any, what: str = "samples") -> int:
    """``samples`` as an int if it is a power of two of at least 16.

    Raises
    ------
    GlobalSensitivityError
        Otherwise, naming ``what``.

    Examples
    --------
    >>> check_samples(1024)
    1024
    """
    ok = isinstance(samples, (int, np.integer)) and not isinstance(samples, bool)
    if not ok or samples < MIN_SAMPLES or samples & (samples - 1):
        raise GlobalSensitivityError(
            f"{what} must be a power of two of at least {MIN_SAMPLES} (the Sobol' sequence "
            f"of the Saltelli scheme is balanced only then), e.g. 512, 1024 or 2048; got "
            f"{samples!r}")
    return int(samples)


def require_salib() -> tuple[Any, Any]:
    """SALib's ``sample.sobol`` and ``analyze.sobol`` modules.

    Raises
    ------
    GlobalSensitivityError
        Without SALib (the ``optimize`` extra).
    """
    try:
        from SALib.analyze import sobol as analyze
        from SALib.sample import sobol as sample
    except ImportError:
        raise GlobalSensitivityError("global sensitivity needs SALib: pip install "
                                     "'markovsys[optimize]'") from None
    return sample, analyze


def _problem(lower, upper, names):
    lo = np.asarray(lower, dtype=float).ravel()
    hi = np.asarray(upper, dtype=float).ravel()
    names = [f"x{i + 1}" for i in range(len(lo))] if names is None else [str(n) for n in names]
    if lo.shape != hi.shape or len(names) != len(lo) or not len(lo):
        raise GlobalSensitivityError(f"lower, upper and names must have one entry per "
                                     f"variable; got {len(lo)}, {len(hi)} and {len(names)}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        raise GlobalSensitivityError(f"every range needs finite lower < upper; got lower "
                                     f"{lo.tolist()}, upper {hi.tolist()}")
    return {"num_vars": len(lo), "names": names, "bounds": np.column_stack([lo, hi]).tolist()}


def _one_output(analyze, problem, y, name, conf_level, num_resamples, seed) -> SobolIndices:
    spread = float(np.ptp(y))
    scale = max(1.0, float(np.max(np.abs(y))))
    if spread <= 1e-12 * scale:  # constant: SALib would divide by a zero variance
        zero = tuple(SobolIndex(n, 0.0, 0.0, 0.0, 0.0) for n in problem["names"])
        return SobolIndices(name, float(np.mean(y)), 0.0, 0.0, zero)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = analyze.analyze(problem, y, calc_second_order=False, num_resamples=num_resamples,
                            conf_level=conf_level, seed=seed)
    indices = tuple(SobolIndex(n, float(r["S1"][k]), float(r["S1_conf"][k]), float(r["ST"][k]),
                               float(r["ST_conf"][k]))
                    for k, n in enumerate(problem["names"]))
    return SobolIndices(name, float(np.mean(y)), float(np.var(y)), spread, indices)


def sobol_indices(func: Callable[[np.ndarray], np.ndarray], lower: Sequence[float],
                  upper: Sequence[float], *, names: Sequence[str] | None = None,
                  outputs: Sequence[str] | None = None, samples: int = DEFAULT_SAMPLES,
                  seed: int = 0, conf_level: float = 0.95,
                  num_resamples: int = 100) -> SobolAnalysis:
    """First-order and total Sobol indices of ``func`` over the box ``lower..upper``.

    Parameters
    ----------
    func : callable
        Vectorised: an array of shape (m, d) of points to an array of shape (m,) or
        (m, k), one column per output; called once.
    lower, upper : sequence of float, length d
        The ranges (the variables are uniform and independent over them).
    names : sequence of str, optional
        The variables (default ``x1 .. xd``).
    outputs : sequence of str, optional
        The output columns (default ``y1 .. yk``).
    samples : int
        Base samples ``N``, a power of two >= 16; ``func`` sees ``N (d + 2)`` points.
    seed : int
        Of the scrambled Sobol' sequence and of the bootstrap.
    conf_level : float
        Of the confidence intervals.
    num_resamples : int
        Bootstrap resamples.

    Returns
    -------
    SobolAnalysis

    Raises
    ------
    GlobalSensitivityError
        For bad samples or ranges, without SALib, or if ``func`` returns another shape
        or a value that is not finite.

    References
    ----------
    [Saltelli2010]_; [Agte2010]_ for the one-at-a-time study they complement.
    """
    n = check_samples(samples)
    sample, analyze = require_salib()
    problem = _problem(lower, upper, names)
    x = sample.sample(problem, n, calc_second_order=False, seed=seed)
    y = np.asarray(func(x), dtype=float)
    y = y[:, None] if y.ndim == 1 else y
    if y.ndim != 2 or y.shape[0] != len(x):
        raise GlobalSensitivityError(f"the function returned shape {y.shape} for {len(x)} "
                                     f"points; expected ({len(x)},) or ({len(x)}, k)")
    if not np.all(np.isfinite(y)):
        raise GlobalSensitivityError("the function returned values that are not finite")
    outputs = [f"y{k + 1}" for k in range(y.shape[1])] if outputs is None else list(outputs)
    if len(outputs) != y.shape[1]:
        raise GlobalSensitivityError(f"{len(outputs)} output names for {y.shape[1]} outputs")
    result = tuple(_one_output(analyze, problem, y[:, k], outputs[k], conf_level, num_resamples,
                               seed) for k in range(y.shape[1]))
    return SobolAnalysis(n, len(x), conf_level, seed, result)


def disagreements(indices: SobolIndices, one_at_a_time: Sequence[float]
                  ) -> tuple[tuple[str, ...], ...]:
    """Where the Sobol indices and the one-at-a-time changes of one output disagree.

    Parameters
    ----------
    indices : SobolIndices
    one_at_a_time : sequence of float
        ``Y(high) - Y(low)`` of each variable, in the order of ``indices.indices``.

    Returns
    -------
    tuple of tuple of str
        The flags of each variable (the rules are in the module's docstring).

    Examples
    --------
    ``x y`` about a baseline at 0: the one-at-a-time changes are 0, ``S1 = 0, ST = 1``:

    >>> s = SobolIndices("g", 0.0, 1 / 9, 2.0, (SobolIndex("x", 0.0, 0.01, 1.0, 0.02),
    ...                                         SobolIndex("y", 0.0, 0.01, 1.0, 0.02)))
    >>> disagreements(s, [0.0, 0.0])
    (('interactions', 'threshold/nonlinear'), ('interactions', 'threshold/nonlinear'))
    """
    idx = indices.indices
    r = [abs(float(v)) if math.isfinite(v) else 0.0 for v in one_at_a_time]
    if len(r) != len(idx):
        raise GlobalSensitivityError(f"{len(r)} one-at-a-time changes for {len(idx)} variables")
    if indices.constant:
        return tuple(() for _ in idx)
    small = ONE_AT_A_TIME_SMALL * indices.spread
    out = []
    for i, s in enumerate(idx):
        flags = []
        if s.interaction >= INTERACTION_MIN and s.interaction > s.first_order_conf + s.total_conf:
            flags.append(INTERACTIONS)
        if s.total >= IMPORTANT_MIN and s.total > s.total_conf and r[i] < small:
            flags.append(THRESHOLD)
        for j, o in enumerate(idx):
            clear_st = abs(s.total - o.total) > s.total_conf + o.total_conf
            clear_r = abs(r[i] - r[j]) > small
            if j != i and clear_st and clear_r and (s.total > o.total) != (r[i] > r[j]):
                flags.append(f"{RANK} {o.variable}")
        out.append(tuple(flags))
    return tuple(out)
