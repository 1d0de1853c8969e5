"""Which states a tolerance leaves out: the most probable jobs first, until the
probability of the rest, times the declared metric ranges, is within the tolerance
(used by :func:`markovsys.evaluation.runner.evaluate_within`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..errors import EvaluationError
from .contract import model_contract

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .plugins import BehaviorModel

__all__ = ["Selection", "metric_ranges", "select_jobs"]


@dataclass(frozen=True)
class Selection:
    """The jobs a tolerance keeps (:func:`select_jobs`).

    Attributes
    ----------
    evaluate : tuple of Job
        In decreasing order of their largest state probability.
    skip : tuple of Job
        The rest: their states are :data:`UNEVALUATED`.
    unevaluated_probability : ndarray
        Per row of the weights (mission times, then interval averages), the
        probability of the skipped states.
    scale : float
        What the unevaluated probability is multiplied by before it is held to
        the tolerance: the largest declared metric range, and at least 1 (class
        probabilities and EA stop on the probability itself).
    """

    evaluate: tuple
    skip: tuple
    unevaluated_probability: np.ndarray
    scale: float


def metric_ranges(model: BehaviorModel, options: Mapping[str, Any] | None = None
                  ) -> tuple[dict[str, tuple[float, float]], dict[str, float | None]]:
    """The declared ``(low, high)`` of each metric of the model's contract
    (:class:`~markovsys.evaluation.contract.ModelMetric`) and its range ``high - low``
    (``None`` where a bound is not declared).

    Examples
    --------
    >>> from markovsys.evaluation.contract import ModelMetric
    >>> m = type("M", (), {"metrics": {"g": ModelMetric(low=0.0, high=5.0),
    ...                                "h": ModelMetric(low=0.0)}})()
    >>> metric_ranges(m)
    ({'g': (0.0, 5.0), 'h': (0.0, inf)}, {'g': 5.0, 'h': None})
    """
    metrics = model_contract(model, options).metrics or {}
    bounds, ranges = {}, {}
    for name, mm in metrics.items():
        low = -np.inf if mm.low is None else float(mm.low)
        high = np.inf if mm.high is None else float(mm.high)
        bounds[name] = (low, high)
        ranges[name] = high - low if np.isfinite(high - low) else None
    return bounds, ranges


def select_jobs(jobs: Sequence, weights: ArrayLike, tolerance: float,
                ranges: Mapping[str, float | None] | None = None) -> Selection:
    """The fewest jobs, by decreasing probability, that leave at most ``tolerance``.

    A job's order is the largest probability of its states over the rows of
    ``weights`` (the mission times and, for EA, the interval averages). Jobs
    are kept until, on every row, the probability of the states left out,
    times ``max(1, largest finite range)``, is at most ``tolerance``. The rule
    depends only on probabilities and declared ranges, not on results: the
    whole selection is known before any run, and it runs as one batch that
    keeps every worker busy.

    Parameters
    ----------
    jobs : sequence of Job
    weights : array, shape (n_rows, n_states)
    tolerance : float
        ``>= 0``.
    ranges : mapping of str to float or None, optional
        Declared metric ranges (:func:`metric_ranges`); ``None`` entries (no
        bounds) stop on the probability alone.

    Returns
    -------
    Selection

    Examples
    --------
    >>> from markovsys.evaluation.runner import Job
    >>> jobs = [Job(k, {}, (i,)) for i, k in enumerate("abc")]
    >>> sel = select_jobs(jobs, [[0.9, 0.099, 0.001]], 0.01)
    >>> [j.key for j in sel.evaluate], sel.unevaluated_probability
    (['a', 'b'], array([0.001]))
    """
    if not tolerance >= 0:
        raise EvaluationError(f"the tolerance must be >= 0, got {tolerance!r}")
    w = np.atleast_2d(np.asarray(weights, dtype=float))
    mass = np.array([w[:, list(j.states)].sum(axis=1) for j in jobs]).reshape(len(jobs), -1)
    peak = np.array([w[:, list(j.states)].max() for j in jobs])
    order = np.argsort(-peak, kind="stable")
    # left[n]: the mass of the jobs after the first n, per row (summed from the small end)
    left = np.zeros((len(jobs) + 1, w.shape[0]))
    left[:-1] = np.cumsum(mass[order][::-1], axis=0)[::-1]
    scale = max([1.0] + [r for r in (ranges or {}).values() if r is not None])
    n = int(np.argmax(left.max(axis=1) * scale <= tolerance))  # left[-1] = 0 always holds
    return Selection(tuple(jobs[k] for k in order[:n]), tuple(jobs[k] for k in order[n:]),
                     left[n], scale)
