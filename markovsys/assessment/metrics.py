"""System metrics from state probabilities and per-state performance [Agte2010]_.

These functions take plain arrays, so they serve a behavioural model, a static
table or a user's own numbers alike:

* :func:`performance_vector` turns ``{state label: value}`` into one value per
  state index (``nan`` where unknown);
* :func:`class_probabilities` sums probabilities per class (:func:`class_probability_rows`
  always gives arrays);
* :func:`reliability` is the probability of the classes counted as up;
* :func:`expected_performance` is EG, eq. (2): ``EG = Σ_k p_k G_k``;
* :func:`expected_availability` is EA, eq. (1), after Levitin & Lisnianski:
  ``EA = Σ_m A(W_m) T_m / T`` with ``A(W_m) = Σ_{k: G_k >= W_m} p_k`` and
  ``p_k`` the time average over interval ``m`` (see
  :func:`markovsys.interval_averages`).

States whose performance is unknown (``nan``: evaluation failed, or the
``truncated`` state) never count as available, and their probability is
reported by :func:`unknown_probability` so that the user sees how much of the
answer is uncertain.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
.. [Levitin2003] G. Levitin, A. Lisnianski, "Multi-State System Reliability",
   World Scientific, 2003.
"""

from __future__ import annotations

from typing import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..chain.generator import Chain
from ..errors import MetricsError

__all__ = [
    "performance_vector",
    "class_probabilities",
    "class_probability_rows",
    "reliability",
    "unknown_probability",
    "expected_performance",
    "availability",
    "expected_availability",
]


def performance_vector(chain: Chain, values: Mapping[str, float],
                       default: float = float("nan")) -> np.ndarray:
    """One performance value per state index, from ``{label: value}``.

    Parameters
    ----------
    chain : Chain
    values : mapping of str to float
        Values by state label; labels that are not states of the chain are an error.
    default : float
        Value for states not in ``values`` (``nan``: unknown).

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: one
    ... components: [{name: a, modes: [{name: failed, rate: 1.0}]}]
    ... ''')
    >>> performance_vector(ms.build_chain(spec), {"nominal": 10.0}, default=0.0)
    array([10.,  0.])
    """
    g = np.full(chain.n_states, float(default))
    for label, v in values.items():
        try:
            g[chain.index(label)] = float(v)
        except KeyError as exc:
            raise MetricsError(str(exc.args[0])) from None
    return g


def _as2d(probabilities: ArrayLike) -> tuple[np.ndarray, bool]:
    p = np.asarray(probabilities, dtype=float)
    if p.ndim == 1:
        return p[None, :], True
    if p.ndim != 2:
        raise MetricsError(f"probabilities must be 1-D or 2-D, got shape {p.shape}")
    return p, False


def class_probabilities(probabilities: ArrayLike, state_classes: Sequence[str],
                        class_names: Iterable[str] | None = None) -> dict[str, float | np.ndarray]:
    """Probability of each class: the sum of ``p_k`` over its states.

    Parameters
    ----------
    probabilities : array, shape (n_states,) or (n_times, n_states)
    state_classes : sequence of str
        Class of each state, by index.
    class_names : iterable of str, optional
        Classes to report (in this order), including those with no state.

    Returns
    -------
    dict of str to ndarray (or float for 1-D input)

    Examples
    --------
    >>> class_probabilities([0.5, 0.3, 0.2], ["ok", "loss", "ok"])
    {'ok': 0.7, 'loss': 0.3}
    """
    rows = class_probability_rows(probabilities, state_classes, class_names)
    if np.ndim(probabilities) == 1:
        return {name: float(v[0]) for name, v in rows.items()}
    return dict(rows)


def class_probability_rows(probabilities: ArrayLike, state_classes: Sequence[str],
                           class_names: Iterable[str] | None = None) -> dict[str, np.ndarray]:
    """Probability of each class at each time: :func:`class_probabilities` (the same
    parameters), always as arrays.

    Returns
    -------
    dict of str to ndarray
        One value per row of ``probabilities`` (one for 1-D input).

    Examples
    --------
    >>> class_probability_rows([[0.5, 0.5], [0.2, 0.8]], ["ok", "loss"])
    {'ok': array([0.5, 0.2]), 'loss': array([0.5, 0.8])}
    """
    p, _ = _as2d(probabilities)
    if len(state_classes) != p.shape[1]:
        raise MetricsError(f"{len(state_classes)} classes given for {p.shape[1]} states")
    names = list(dict.fromkeys(class_names if class_names is not None else state_classes))
    cls = np.asarray(state_classes, dtype=object)
    return {name: p[:, cls == name].sum(axis=1) for name in names}


def reliability(probabilities: ArrayLike, state_classes: Sequence[str],
                up: Iterable[str]) -> float | np.ndarray:
    """Probability of being in one of the ``up`` classes (reliability or mission success).

    Examples
    --------
    >>> round(reliability([0.9, 0.07, 0.03], ["operational", "mission_loss", "system_loss"],
    ...                   up=["operational", "mission_loss"]), 12)
    0.97
    """
    p, flat = _as2d(probabilities)
    if len(state_classes) != p.shape[1]:
        raise MetricsError(f"{len(state_classes)} classes given for {p.shape[1]} states")
    mask = np.isin(np.asarray(state_classes, dtype=object), list(set(up)))
    v = p[:, mask].sum(axis=1)
    return float(v[0]) if flat else v


def unknown_probability(probabilities: ArrayLike, g: ArrayLike) -> float | np.ndarray:
    """Total probability of states whose performance is ``nan``."""
    p, flat = _as2d(probabilities)
    g = np.asarray(g, dtype=float)
    v = p[:, np.isnan(g)].sum(axis=1)
    return float(v[0]) if flat else v


def expected_performance(probabilities: ArrayLike, g: ArrayLike, unknown: str = "exclude"):
    # returns float | ndarray (1-D or 2-D probabilities); not annotated so long as
    # assessment/sensitivity.py indexes the result without np.asarray
    """Expected performance EG, eq. (2) of [Agte2010]_: ``Σ_k p_k G_k``.

    Parameters
    ----------
    probabilities : array, shape (n_states,) or (n_times, n_states)
    g : array, shape (n_states,)
        Performance of each state; ``nan`` where unknown.
    unknown : {"exclude", "error"}
        ``exclude`` leaves unknown states out of the sum (report their mass with
        :func:`unknown_probability`); ``error`` raises if any has probability > 0.

    Examples
    --------
    >>> expected_performance([0.9, 0.1], [2000.0, -1000.0])
    1700.0
    """
    p, flat = _as2d(probabilities)
    g = np.asarray(g, dtype=float)
    if g.shape != (p.shape[1],):
        raise MetricsError(f"performance has shape {g.shape}, expected ({p.shape[1]},)")
    if unknown not in ("exclude", "error"):
        raise MetricsError(f"unknown must be 'exclude' or 'error', got {unknown!r}")
    known = ~np.isnan(g)
    if unknown == "error" and np.any(p[:, ~known] > 0):
        raise MetricsError("some states with probability > 0 have unknown performance")
    v = p[:, known] @ g[known]
    return float(v[0]) if flat else v


def availability(probabilities: ArrayLike, g: ArrayLike, at_least: float) -> float | np.ndarray:
    """``A(W) = Σ_{k: G_k >= W} p_k`` (unknown states are not available)."""
    p, flat = _as2d(probabilities)
    g = np.asarray(g, dtype=float)
    ok = np.zeros(g.shape, dtype=bool)
    np.greater_equal(g, at_least, out=ok, where=~np.isnan(g))
    v = p[:, ok].sum(axis=1)
    return float(v[0]) if flat else v


def expected_availability(interval_probabilities: ArrayLike, durations: ArrayLike,
                          g: ArrayLike, at_least: ArrayLike) -> float:
    """Expected availability EA, eq. (1) of [Agte2010]_.

    Parameters
    ----------
    interval_probabilities : array, shape (M, n_states)
        Time-averaged state probabilities of each interval
        (:func:`markovsys.interval_averages`).
    durations : sequence of float, length M
        ``T_m``.
    g : array, shape (n_states,) or (M, n_states)
        Performance of each state (per interval if the intervals test
        different metrics); ``nan`` where unknown.
    at_least : sequence of float, length M
        Requirement ``W_m`` of each interval.

    Returns
    -------
    float
        ``Σ_m A(W_m) T_m / T``.

    Examples
    --------
    >>> expected_availability([[0.9, 0.1], [0.5, 0.5]], [1.0, 3.0], [10.0, 0.0], [5.0, 5.0])
    0.6
    """
    p = np.asarray(interval_probabilities, dtype=float)
    d = np.asarray(durations, dtype=float)
    w = np.asarray(at_least, dtype=float)
    if p.ndim != 2 or p.shape[0] != d.size or w.size != d.size:
        raise MetricsError(f"need one row of probabilities, one duration and one requirement per "
                           f"interval; got {p.shape}, {d.size}, {w.size}")
    g = np.asarray(g, dtype=float)
    gm = np.broadcast_to(g, p.shape)
    a = np.array([availability(p[m], gm[m], w[m]) for m in range(d.size)])
    return float((a * d).sum() / d.sum())
