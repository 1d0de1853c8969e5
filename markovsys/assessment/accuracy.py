"""How accurate the assessed numbers are, and when two of them count as equal.

Every report shows a number below the accuracy of its quantity as ``< noise``
(never as a number with a sign) and ranks numbers that are equal within it as
ties. This module owns both rules, so that the run report, the study report
and the tornado charts apply the same ones.

The accuracy
------------
:data:`ACCURACY` (``1e-12``) is the absolute accuracy of the solvers on a
probability, on a sum of probabilities (a class probability, EA) and on a
change of one (a forward difference ``P(λ(1 + δ)) - P(λ)``, or ``λ dP/dλ``
from the exact Fréchet derivative). It is the loosest bound the solvers state
(:data:`markovsys.solvers.numeric.STEADY_STATE_TOLERANCE`, a 1-norm bound on
the whole vector ``p``, so on every sum of its entries; uniformization leaves
out at most :data:`~markovsys.solvers.numeric.UNIFORMIZATION_TOLERANCE` of the
mass, and the dense scaling and squaring rounds at about ``1e-16`` per
squaring).

From it, each quantity's accuracy:

* a probability, a class probability, EA, and any change of one: ``ACCURACY``;
* EG (eq. 2) of a metric ``G``, and any change of it:
  ``ACCURACY max_k |G_k|`` (:func:`expectation_accuracy`; ``EG = Σ p_k G_k``,
  so its error is at most ``||δp||_1 max_k |G_k|``);
* an exact rate derivative ``df/dλ`` is noise when the change it stands for,
  ``λ df/dλ``, is below the accuracy of ``f``: ``|df/dλ| < accuracy / λ``;
* a forward difference ``(f(λ(1 + δ)) - f(λ)) / (δ λ)`` is noise when the
  change ``f(λ(1 + δ)) - f(λ)`` is: ``accuracy / (δ λ)``;
* a design sensitivity (a central difference over ``low..high``) is noise when
  ``f(high) - f(low)`` is.

A value that is exactly 0 is not noise: it is shown as ``0``.

Examples
--------
>>> is_noise(-9.1e-16 * 2.0e-6, ACCURACY)  # ailerons.stuck: λ dEA/dλ
True
>>> is_noise(3.3e-10, ACCURACY), is_noise(0.0, ACCURACY)
(False, False)
>>> competition_ranks([(3.277e-15,), (3.276e-15,), (1e-9,)], (ACCURACY,))
(1, 1, 3)
"""

from __future__ import annotations

import math
from typing import Sequence, SupportsFloat

import numpy as np
from numpy.typing import ArrayLike

from ..solvers.numeric import STEADY_STATE_TOLERANCE

__all__ = ["ACCURACY", "expectation_accuracy", "is_noise", "resolved", "competition_ranks"]

#: Absolute accuracy of the solvers on probabilities, on their sums and on their changes
#: (the solvers' loosest stated bound, :data:`STEADY_STATE_TOLERANCE`): a measure computed
#: from numbers below it is ``None`` or shown as ``< noise``.
ACCURACY = STEADY_STATE_TOLERANCE


def expectation_accuracy(performance: ArrayLike, accuracy: float = ACCURACY) -> float:
    """The absolute accuracy of EG (and of a change of EG) for the metric values ``G_k``.

    ``accuracy · max_k |G_k|`` over the known (finite) values; ``0`` when there are none
    or all are 0 (EG is then exactly 0).

    Examples
    --------
    >>> expectation_accuracy([-1000.0, 250.0, float("nan")])
    1e-09
    """
    g = np.asarray(performance, dtype=float).ravel()
    g = np.abs(g[np.isfinite(g)])
    return float(accuracy * g.max()) if g.size else 0.0


def is_noise(value: SupportsFloat | None, accuracy: float) -> bool:
    """Whether ``value`` is non-zero but smaller in magnitude than ``accuracy``.

    ``None`` and ``nan`` are not noise (they are shown as missing).

    Examples
    --------
    >>> is_noise(-3e-15, 1e-12), is_noise(2e-12, 1e-12), is_noise(0.0, 1e-12)
    (True, False, False)
    """
    if value is None:
        return False
    v = abs(float(value))
    return 0.0 < v < accuracy


def resolved(value: float, accuracy: float) -> float:
    """``value``, or 0 where it is below ``accuracy`` (what can be told apart from 0).

    Examples
    --------
    >>> resolved(-3.2e-15, 1e-12), resolved(-2.5e-9, 1e-12)
    (0.0, -2.5e-09)
    """
    v = float(value)
    return 0.0 if abs(v) < accuracy else v


def competition_ranks(keys: Sequence[Sequence[float]], tolerances: Sequence[float]
                      ) -> tuple[int, ...]:
    """Ranks of rows already in ranked order, ties sharing a rank ("1, 2, 2, 4").

    A row ties with the first row of the current group when every component of its
    key is within the component's tolerance of that row's (the tolerance of a
    component is the accuracy of the quantity it holds); it then has that row's rank.
    A ``nan`` component ties only with ``nan``.

    Parameters
    ----------
    keys : sequence of sequence of float
        One key per row, in the order of the ranking.
    tolerances : sequence of float
        One per component of a key.

    Examples
    --------
    >>> competition_ranks([(5e-3, 1.0), (5e-3, 1.0 + 1e-13), (5e-3, 0.5), (1e-3, 0.5)],
    ...                   (1e-12, 1e-12))
    (1, 1, 3, 4)
    """
    ranks: list[int] = []
    leader = None
    for i, key in enumerate(keys):
        if leader is None or not all(_within(a, b, tol)
                                     for a, b, tol in zip(key, keys[leader], tolerances)):
            leader = i
        ranks.append(leader + 1)
    return tuple(ranks)


def _within(a: float, b: float, tolerance: float) -> bool:
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b or abs(a - b) <= tolerance
