"""What the run report shows beyond the mission times: class curves and the closed form.

:func:`class_curves` solves the chain on a logarithmic time grid and sums the
state probabilities per class (the report's plot of the class probabilities
over time); given the spec's classes it also gives, on the same grid, the
first-passage probability ``1 - R_C(t)`` of each class worse than the last
(:func:`markovsys.assessment.reliability.first_passage_probability`) and the
unavailability ``U(t)``, the probability of not being in the last (up) class;
:func:`closed_form_of` gives the closed-form state and class
probabilities of a small chain (:mod:`markovsys.solvers.symbolic`), or the
reason there is none. The run workflow computes both and the report only
formats them [Agte2010]_.

Examples
--------
>>> import markovsys as ms
>>> chain = ms.build_chain(ms.loads_spec('''
... markovsys: 1
... name: one
... components: [{name: a, modes: [{name: failed, rate: 0.001}]}]
... '''))
>>> curves = class_curves(chain, ("ok", "loss"), ("ok", "loss"), (100.0,), points=5)
>>> curves.times
array([1.e-02, 1.e-01, 1.e+00, 1.e+01, 1.e+02])
>>> round(float(curves.class_probabilities["loss"][-1]), 6)  # 1 - exp(-0.1)
0.095163
>>> curves = class_curves(chain, ("ok", "loss"), ("loss", "ok"), (100.0,), points=5,
...                       ordered=("loss", "ok"))
>>> round(float(curves.unreliability["loss"][-1]), 6), round(float(curves.unavailability[-1]), 6)
(0.095163, 0.095163)
>>> cf = closed_form_of(chain, ("ok", "loss"))
>>> cf.expressions["P[loss](t)"]
1 - exp(-lambda_a_failed*t)

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..chain.generator import Chain
from ..solvers.numeric import DENSE_MAX_STATES, solve
from .metrics import class_probability_rows
from .reliability import failure_sets, first_passage_probability

if TYPE_CHECKING:  # sympy loads only when a closed form is asked for
    from ..solvers.symbolic import SymbolicSolution

__all__ = ["ClassCurves", "ClosedForm", "class_curves", "closed_form_of",
           "CLOSED_FORM_MAX_STATES"]

#: Chains up to this many states get their closed-form solution (chains with
#: repair up to half as many: their partial fractions grow fast).
CLOSED_FORM_MAX_STATES = 16


@dataclass(frozen=True, eq=False)
class ClassCurves:
    """The class probabilities on a time grid.

    Attributes
    ----------
    times : ndarray
        The grid, increasing, in the spec's time unit.
    class_probabilities : mapping of str to ndarray
        Probability of each class at each time of ``times``, in report order.
    unreliability : mapping of str to ndarray
        For each class ``C`` worse than the last, ``1 - R_C(t)``: the probability
        of having entered ``C`` or a worse class by each time (unknown and
        truncated states count as failed); empty without the spec's classes.
    unavailability : ndarray or None
        ``U(t)``: the probability of not being in the last (up) class.
    """

    times: np.ndarray
    class_probabilities: Mapping[str, np.ndarray]
    unreliability: Mapping[str, np.ndarray] = field(default_factory=dict)
    unavailability: np.ndarray | None = None

    def reliability(self, name: str) -> np.ndarray:
        """``R_C(t) = 1 - unreliability[C]``."""
        return 1.0 - np.asarray(self.unreliability[name])


@dataclass(frozen=True, eq=False)
class ClosedForm:
    """The closed-form solution of a chain, or why there is none.

    Attributes
    ----------
    solution : SymbolicSolution or None
        ``None`` when the chain has no closed form.
    expressions : mapping of str to sympy.Expr
        The class probabilities, named ``P[<class>](t)`` (empty without a solution).
    reason : str
        Why there is no closed form (empty with a solution).
    """

    solution: SymbolicSolution | None
    expressions: Mapping[str, Any] = field(default_factory=dict)
    reason: str = ""


def curve_times(times: Sequence[float], n_states: int, points: int = 60) -> np.ndarray:
    """The grid of :func:`class_curves`: logarithmic up to the last time, with every time.

    ``points`` times from ``1e-4`` of the largest time to it (a third as many,
    at least 10, for chains beyond
    :data:`markovsys.solvers.numeric.DENSE_MAX_STATES`), together with every
    time of ``times`` above 0, sorted and without repeats. Without a time above
    0 the grid ends at 1.

    Examples
    --------
    >>> curve_times([8.0, 2.0], n_states=4, points=3)
    array([8.e-04, 8.e-02, 2.e+00, 8.e+00])
    """
    tmax = max(times)
    if tmax <= 0:
        tmax = 1.0
    n = points if n_states <= DENSE_MAX_STATES else max(10, points // 3)
    return np.unique(np.concatenate([np.geomspace(tmax * 1e-4, tmax, n),
                                     [t for t in times if t > 0]]))


def class_curves(chain: Chain, state_classes: Sequence[str], class_names: Sequence[str],
                 times: Sequence[float], points: int = 60,
                 ordered: Sequence[str] | None = None) -> ClassCurves:
    """The class probabilities over time, on the grid of :func:`curve_times`.

    Parameters
    ----------
    chain : Chain
    state_classes : sequence of str
        Class of each state, by index.
    class_names : sequence of str
        Classes in report order (those without states get 0).
    times : sequence of float
        The mission times: the grid ends at the largest and holds each.
    points : int
        Points of the logarithmic grid.
    ordered : sequence of str, optional
        The spec's classes, worst first: adds the unreliability of each class
        worse than the last and the unavailability.

    Returns
    -------
    ClassCurves
    """
    grid = curve_times(times, chain.n_states, points)
    sol = solve(chain, grid)
    cp = class_probability_rows(sol.probabilities, state_classes, class_names)
    curves = {name: np.asarray(cp[name], dtype=float) for name in class_names}
    if not ordered:
        return ClassCurves(grid, curves)
    up = np.asarray(state_classes, dtype=object) == list(ordered)[-1]
    unavailability = sol.probabilities[:, ~up].sum(axis=1)
    unreliability = {name: first_passage_probability(chain, w, grid)
                     for name, w in failure_sets(state_classes, ordered).items()}
    return ClassCurves(grid, curves, unreliability, unavailability)


def closed_form_of(chain: Chain, state_classes: Sequence[str],
                   max_states: int = CLOSED_FORM_MAX_STATES) -> ClosedForm | None:
    """The closed-form state and class probabilities of a small chain.

    Parameters
    ----------
    chain : Chain
    state_classes : sequence of str
        Class of each state, by index.
    max_states : int
        Larger chains get none (``None``); chains with repair are solved up to
        ``max_states // 2`` states.

    Returns
    -------
    ClosedForm or None
        ``None`` for a chain of more than ``max_states`` states; a ClosedForm
        without a solution, with the reason, when
        :func:`markovsys.solvers.symbolic.solve_symbolic` finds none.
    """
    if chain.n_states > max_states:
        return None
    from ..solvers.symbolic import SymbolicError, solve_symbolic

    try:
        sol = solve_symbolic(chain, max_states=max_states,
                             max_repair_states=max(1, max_states // 2))
        classes = sol.class_probabilities(state_classes)
    except SymbolicError as exc:
        return ClosedForm(None, {}, str(exc))
    return ClosedForm(sol, {f"P[{name}](t)": expr for name, expr in classes.items()})
