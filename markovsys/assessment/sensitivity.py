"""Rate sensitivities of what the system delivers: EG, EA and the class probabilities,
and the importance ranking of the failure modes.

The aim of [Agte2010]_ (their section on sensitivity analysis) is to find which
elements drive system loss and expected performance. This module gives, for
every failure (or repair) rate, the *exact* derivatives of the expected
performance EG (eq. 2), of the expected availability EA (eq. 1) and of the
class probabilities, with the paper's +10 % forward difference beside them,
and ranks the failure modes by their effect on system loss.

The exact derivatives of the state probabilities come from
:mod:`markovsys.solvers.sensitivity` (Fréchet derivatives of the matrix
exponential); the forward differences re-solve the chain with one rate perturbed
(:func:`markovsys.solvers.sensitivity.perturbed_chain`, the chain at other rates of
:meth:`markovsys.chain.generator.Chain.at_rates`).

EG and EA
---------
EG (eq. 2) and EA (eq. 1) are linear in the probabilities for fixed ``G_k``
and fixed classes (the behavioural results do not depend on the rates), so
their derivatives are ``dp/dlambda . G`` and sums of ``d(avg p)/dlambda`` over
the available states.

Importance
----------
:func:`importance_ranking` ranks the failure modes by the change in the
probability of a loss class (and in EG) when the mode's rate is raised by the
perturbation (+10 % by default), computed by re-solving the chain. A change
below the accuracy (:mod:`markovsys.assessment.accuracy`) counts as 0 in the
order, and modes whose changes are equal within it share a rank
(:func:`shared_ranks`).

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..chain.generator import Chain
from ..errors import SolverError
from ..solvers.numeric import check_times, interval_averages, period_probabilities
from ..solvers.sensitivity import (RateParameter, interval_average_sensitivity, perturbed_chain,
                                   probability_sensitivity, resolve_parameters)
from .accuracy import ACCURACY, competition_ranks, resolved
from .metrics import expected_availability, expected_performance

__all__ = [
    "RateSensitivity",
    "rate_sensitivities",
    "AvailabilitySensitivity",
    "availability_sensitivities",
    "ModeImportance",
    "importance_ranking",
    "shared_ranks",
]


# ------------------------------------------------------------------ perturbation
def _check_perturbation(perturbation: float) -> float:
    """The relative rate change of a forward difference, checked (finite, non-zero, > -1)."""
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
    """``{class: Σ vec over its states}`` for every class of ``names`` (``{}`` without classes)."""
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
    t = check_times(times, nonempty=True)
    params = resolve_parameters(chain, parameters)
    names = []
    if state_classes is not None:
        names = list(dict.fromkeys(list(class_names or ()) + list(state_classes)))
    if averaged and np.any(t <= 0):
        raise SolverError(f"period lengths must be > 0, got {t.tolist()}")
    p, dp = _exact_derivatives(chain, t, params, averaged, method)
    eg = expected_performance(p, g)
    out = []
    for k, par in enumerate(params):
        pf = _probabilities(perturbed_chain(chain, par, 1.0 + delta), t, averaged)
        egf = expected_performance(pf, g)
        for i, ti in enumerate(t):
            out.append(_rate_row(par, float(ti), delta, g, eg[i], egf[i], p[i], dp[k, i], pf[i],
                                 state_classes, names))
    return tuple(out)


def _probabilities(chain: Chain, t: np.ndarray, averaged: bool) -> np.ndarray:
    """``p(t)``, or (``averaged``) the average of ``p`` over ``[0, T]`` for each ``T`` in ``t``."""
    return period_probabilities(chain, t, averaged).probabilities

def _exact_derivatives(chain: Chain, t: np.ndarray, params, averaged: bool, method: str
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The probabilities, shape (n_times, n_states), and their exact derivatives, shape
    (n_parameters, n_times, n_states), at the times or (``averaged``) over ``[0, T]``."""
    if not averaged:
        s = probability_sensitivity(chain, t, params, method)
        return s.probabilities, s.derivatives
    rows_p, rows_d = [], []
    for T in t:
        s = interval_average_sensitivity(chain, [T], params, method)
        rows_p.append(s.probabilities[0])
        rows_d.append(s.derivatives[:, 0, :])
    dp = np.stack(rows_d, axis=1) if params else np.zeros((0, t.size, chain.n_states))
    return np.vstack(rows_p), dp


def _rate_row(par: RateParameter, time: float, delta: float, g: np.ndarray, eg: float,
              egf: float, p: np.ndarray, dp: np.ndarray, pf: np.ndarray, state_classes,
              names) -> RateSensitivity:
    """One :class:`RateSensitivity` from the nominal and perturbed probabilities at one time."""
    deg = float(dp @ np.where(np.isnan(g), 0.0, g))
    dfd = float(egf - eg)
    nominal = _class_sums(p, state_classes, names)
    return RateSensitivity(
        par.key, par.kind, par.value_per_time_unit, time, float(eg), deg,
        deg * par.value_per_time_unit, delta, dfd, dfd / (delta * par.value_per_time_unit),
        nominal, _class_sums(dp, state_classes, names),
        {c: v - nominal[c] for c, v in _class_sums(pf, state_classes, names).items()})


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
    d = check_times(durations, "interval durations", nonempty=True)
    w = np.asarray(list(at_least), dtype=float)
    delta = _check_perturbation(perturbation)
    params = resolve_parameters(chain, parameters)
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
        eaf = expected_availability(interval_averages(ch, d).probabilities, d, gm, w)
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
        1 for the mode whose rate change moves the loss probability most; modes that
        tie (:func:`shared_ranks`) share the rank of the first of them.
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
    """``v`` rounded to ``digits`` significant digits (``nan`` and infinities as they are)."""
    return float(f"{v:.{digits - 1}e}") if math.isfinite(v) else v


def _loss_key(change: float) -> float:
    """What orders a change of the loss probability: 0 below :data:`ACCURACY` (noise, which
    must not decide an order), else its magnitude to 3 significant digits."""
    return _significant(abs(resolved(change, ACCURACY)))


def _rank_keys(rows, loss: bool, eg_accuracy: float) -> list[tuple[float, float]]:
    """The ``(loss key, |ΔEG|)`` of each ranked row (``rows`` of ``(ΔP, ΔEG)``)."""
    return [(_loss_key(dpl) if loss else 0.0, abs(resolved(deg, eg_accuracy)))
            for dpl, deg in rows]


def shared_ranks(ranking: Sequence[ModeImportance], eg_accuracy: float = 0.0
                 ) -> tuple[int, ...]:
    """The ranks of a ranking with ties shared: ``1, 2, 2, 4``.

    Two modes tie when their changes of the loss probability agree to 3
    significant digits or within :data:`~markovsys.assessment.accuracy.ACCURACY`
    (both below it included), and their changes of EG agree within
    ``eg_accuracy`` (:func:`~markovsys.assessment.accuracy.expectation_accuracy`
    of the metric; ``0``: only equal changes tie).

    Parameters
    ----------
    ranking : sequence of ModeImportance
        One time's ranking, best first (a value of :func:`importance_ranking`).
    eg_accuracy : float

    Returns
    -------
    tuple of int
        The rank of each mode, in the ranking's order.

    Examples
    --------
    >>> rows = [ModeImportance(i + 1, m, 8.0, 0.1, "loss", 1e-13, dp, 0.0, deg, 0.0)
    ...         for i, (m, dp, deg) in enumerate([("a", 3.276e-15, -2e-16),
    ...                                           ("b", 3.277e-15, 1e-16),
    ...                                           ("c", 3.277e-15, -1e-5)])]
    >>> shared_ranks(rows, eg_accuracy=1e-9)  # noise in both: a and b tie
    (1, 1, 3)
    """
    loss = bool(ranking) and ranking[0].loss_class is not None
    keys = _rank_keys([(m.delta_loss_probability, m.delta_eg) for m in ranking], loss,
                      eg_accuracy)
    return competition_ranks(keys, (ACCURACY, eg_accuracy))


def importance_ranking(sensitivities: Sequence[RateSensitivity],
                       loss_class: str | None = None, *, eg_accuracy: float = 0.0
                       ) -> dict[float, tuple[ModeImportance, ...]]:
    """Rank the failure modes by their effect on system loss and on EG, per time.

    Modes are ordered by ``|delta_loss_probability|`` (the change in the
    probability of ``loss_class`` for the rate perturbation), then by
    ``|delta_eg|``; without a loss class, by ``|delta_eg|`` only. Changes
    that agree to 3 significant digits count as equal, so that a difference in
    the fourth digit (higher-order terms, rounding) does not decide the order,
    and so do changes below the solvers' accuracy
    (:data:`~markovsys.assessment.accuracy.ACCURACY` for the loss probability,
    ``eg_accuracy`` for EG): noise decides no order. Modes that tie share a rank
    (:func:`shared_ranks`).

    Parameters
    ----------
    sensitivities : sequence of RateSensitivity
        From :func:`rate_sensitivities` (with ``state_classes`` if a loss
        class is given).
    loss_class : str, optional
        The class counted as system loss.
    eg_accuracy : float
        The accuracy of EG (:func:`~markovsys.assessment.accuracy.expectation_accuracy`
        of the metric); default 0: only equal changes of EG tie.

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
    loss = loss_class is not None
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
            deg = abs(resolved(s.delta_eg_fd, eg_accuracy))
            # changes equal to 3 significant digits are a tie (e.g. a loss state that needs
            # every mode: +10 % of any rate raises its probability by about the same 10 %),
            # which the change of EG breaks
            primary = _loss_key(dpl) if loss else _significant(deg)
            return (-primary, -deg, s.parameter)

        rows.sort(key=order)
        ranks = competition_ranks(_rank_keys([(dpl, s.delta_eg_fd) for s, _, dpl, _ in rows],
                                             loss, eg_accuracy), (ACCURACY, eg_accuracy))
        out[t] = tuple(ModeImportance(rank, s.parameter, t, s.perturbation, loss_class, pl, dpl,
                                      lin, s.delta_eg_fd, s.deg_dlograte)
                       for rank, (s, pl, dpl, lin) in zip(ranks, rows))
    return out
