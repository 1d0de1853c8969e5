"""Surrogates of the behavioural model over the design space, state by state.

A design study, a global sensitivity analysis or an optimisation asks the
behavioural model for many designs. Past the designs that were simulated, a
surrogate predicts, for every Markov state separately,

* the state's **class** -- with a classifier, since a loss is a category and not a
  value to regress (a lost King Air reports a fixed penalty Ps, a jump that a
  regression would smear over the neighbouring designs);
* each **metric**, with one regression per (state, class) fitted on the designs in
  which the state is in that class, so that a penalty value never bends the fit of
  the designs that fly.

The expectation over states stays exact: :meth:`DesignSurrogate.expected` weights
the predicted state metrics with the Markov probabilities, and
:meth:`DesignSurrogate.class_probability` sums the probabilities of the states
predicted in a class. The surrogate replaces behavioural runs, never the Markov
solution ([Agte2010]_ name design of experiments and approximation models as the
way to cut simulation calls in an optimisation loop).

Two kinds of surrogate
----------------------
``rbf`` (default, scipy only)
    :class:`scipy.interpolate.RBFInterpolator` (thin-plate spline with a quadratic
    polynomial tail once there are enough designs, else linear) for the metrics; the classifier interpolates the one-hot class
    indicators with the same kernel and takes the largest.
``gp`` (scikit-learn, the ``optimize`` extra)
    :class:`sklearn.gaussian_process.GaussianProcessRegressor` (constant x Matern
    5/2 kernel with a white-noise term, hyper-parameters by maximum likelihood) and
    :class:`sklearn.gaussian_process.GaussianProcessClassifier`.

Both work in the unit cube of the variables' ranges. A (state, class) with fewer
designs than a fit needs (``d + 2`` for ``d`` variables) predicts the mean of its
designs; a state seen in one class only is predicted in that class everywhere.

Examples
--------
A one-variable system whose only failure state is lost above ``x = 0.6``:

>>> import numpy as np
>>> x = np.linspace(0, 1, 9)[:, None]
>>> classes = np.array([["ok", "ok" if v < 0.6 else "loss"] for v in x[:, 0]])
>>> g = np.column_stack([1 + x[:, 0], np.where(x[:, 0] < 0.6, x[:, 0], -10.0)])
>>> s = DesignSurrogate(x, classes, {"g": g}, [0.0], [1.0])
>>> c, v = s.predict([[0.3], [0.9]])
>>> c.tolist()
[['ok', 'ok'], ['ok', 'loss']]
>>> np.round(v["g"], 6).tolist()
[[1.3, 0.3], [1.9, -10.0]]

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from __future__ import annotations

import contextlib
import warnings
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SurrogateError

__all__ = ["SURROGATE_KINDS", "DesignSurrogate", "SurrogateError"]

#: The kinds of surrogate (``optimize.surrogate``).
SURROGATE_KINDS = ("rbf", "gp")


class _Constant:
    """Predicts one value everywhere (a class seen once, or too few designs to fit)."""

    def __init__(self, value):
        self.value = value

    def __call__(self, u: np.ndarray) -> np.ndarray:
        return np.full(len(u), self.value, dtype=object if isinstance(self.value, str)
                       else float)


def _rbf_degree(n: int, d: int) -> int:
    """The degree of the RBF's polynomial tail: quadratic (which the spline then
    reproduces exactly, as it does a smooth optimum's neighbourhood) once there are
    two more designs than its ``(d + 1)(d + 2) / 2`` terms, else linear."""
    return 2 if n >= (d + 1) * (d + 2) // 2 + 2 else 1


def _rbf_regressor(u: np.ndarray, y: np.ndarray):
    from scipy.interpolate import RBFInterpolator

    fit = RBFInterpolator(u, y, kernel="thin_plate_spline", degree=_rbf_degree(*u.shape))
    return lambda v: fit(v)


@contextlib.contextmanager
def _quiet_fit():
    """Silence scikit-learn's convergence warnings of a hyper-parameter fit: a length scale
    at its bound is a fit, not a fault the user can act on."""
    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        yield


def _gp_regressor(u: np.ndarray, y: np.ndarray):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    scale = float(np.std(y)) or 1.0
    kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * Matern(np.full(u.shape[1], 0.5), (1e-2, 1e2),
                                                        nu=2.5)
              + WhiteKernel(1e-6, (1e-10, 1e-2)))
    with _quiet_fit():
        gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=0,
                                      random_state=0).fit(u, y / scale)
    return lambda v: gp.predict(v) * scale


def _rbf_classifier(u: np.ndarray, labels: np.ndarray, names: Sequence[str]):
    from scipy.interpolate import RBFInterpolator

    onehot = (labels[:, None] == np.asarray(names, dtype=object)[None, :]).astype(float)
    fit = RBFInterpolator(u, onehot, kernel="thin_plate_spline", degree=1)
    table = np.asarray(names, dtype=object)
    return lambda v: table[np.argmax(fit(v), axis=1)]


def _gp_classifier(u: np.ndarray, labels: np.ndarray, names: Sequence[str]):
    from sklearn.gaussian_process import GaussianProcessClassifier
    from sklearn.gaussian_process.kernels import Matern

    with _quiet_fit():
        gp = GaussianProcessClassifier(1.0 * Matern(np.full(u.shape[1], 0.5), (1e-2, 1e2),
                                                    nu=2.5),
                                       random_state=0).fit(u, labels.astype(str))
    return lambda v: gp.predict(v).astype(object)


_FITS = {"rbf": (_rbf_regressor, _rbf_classifier), "gp": (_gp_regressor, _gp_classifier)}


class DesignSurrogate:
    """Per-state classifiers and per-(state, class) regressions over the design space.

    Parameters
    ----------
    designs : array_like, shape (n, d)
        The simulated designs, in the variables' units.
    classes : array_like of str, shape (n, n_states)
        The class of every state in every design (``unknown`` where the run failed).
    metrics : mapping of str to array_like, shape (n, n_states)
        Every metric to predict, per design and state (``nan`` where unknown).
    lower, upper : sequence of float, length d
        The variables' ranges (the fits work in the unit cube of these).
    kind : {"rbf", "gp"}

    Raises
    ------
    SurrogateError
        With no design, shapes that disagree, an unknown ``kind``, or ``gp``
        without scikit-learn.
    """

    def __init__(self, designs: ArrayLike, classes: ArrayLike,
                 metrics: Mapping[str, np.ndarray], lower: ArrayLike, upper: ArrayLike,
                 kind: str = "rbf") -> None:
        if kind not in _FITS:
            raise SurrogateError(f"unknown surrogate {kind!r}; choose one of "
                                 f"{', '.join(SURROGATE_KINDS)}")
        if kind == "gp":
            try:
                import sklearn  # noqa: F401
            except ImportError:
                raise SurrogateError("the 'gp' surrogate needs scikit-learn: pip install "
                                     "'markovsys[optimize]' (or use surrogate: rbf)") from None
        x = np.atleast_2d(np.asarray(designs, dtype=float))
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        labels = np.asarray(classes, dtype=object)
        if x.shape[0] == 0 or labels.shape[0] != x.shape[0] or x.shape[1] != len(self.lower):
            raise SurrogateError(f"a surrogate needs designs of shape (n >= 1, {len(self.lower)})"
                                 f" and classes of shape (n, states); got {x.shape} and "
                                 f"{labels.shape}")
        self.kind = kind
        self.n_designs, self.n_states = labels.shape
        u = self.unit(x)
        regress, classify = _FITS[kind]
        self._classifiers = [self._fit_classes(u, labels[:, s], classify)
                             for s in range(self.n_states)]
        self._regressions = {m: [self._fit_values(u, labels[:, s], np.asarray(v, float)[:, s],
                                                  regress) for s in range(self.n_states)]
                             for m, v in metrics.items()}

    def unit(self, x: ArrayLike) -> np.ndarray:
        """Designs mapped to the unit cube of the ranges."""
        return (np.atleast_2d(np.asarray(x, dtype=float)) - self.lower) / (self.upper - self.lower)

    def _fit_classes(self, u, labels, classify):
        names = sorted(set(labels.tolist()))
        if len(names) == 1:
            return _Constant(names[0])
        return classify(u, labels, names)

    def _fit_values(self, u, labels, y, regress):
        fits = {}
        for name in sorted(set(labels.tolist())):
            rows = (labels == name) & ~np.isnan(y)
            if not rows.any():
                fits[name] = _Constant(float("nan"))
            elif rows.sum() < u.shape[1] + 2 or np.ptp(y[rows]) == 0:
                fits[name] = _Constant(float(y[rows].mean()))
            else:
                fits[name] = regress(u[rows], y[rows])
        return fits

    @property
    def metric_names(self) -> tuple[str, ...]:
        """The metrics the surrogate predicts."""
        return tuple(self._regressions)

    def predict(self, x: ArrayLike) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The class and every metric of every state at the designs ``x``.

        Parameters
        ----------
        x : array_like, shape (m, d)

        Returns
        -------
        classes : ndarray of str, shape (m, n_states)
        metrics : dict of str to ndarray, shape (m, n_states)
            The regression of each state's predicted class (``nan`` for a class whose
            designs all lacked the metric).
        """
        u = self.unit(x)
        classes = np.column_stack([c(u) for c in self._classifiers]).astype(object)
        values = {}
        for m, per_state in self._regressions.items():
            out = np.full(classes.shape, np.nan)
            for s, fits in enumerate(per_state):
                for name, fit in fits.items():
                    rows = classes[:, s] == name
                    if rows.any():
                        out[rows, s] = fit(u[rows])
            values[m] = out
        return classes, values

    @staticmethod
    def expected(values: np.ndarray, probabilities: ArrayLike) -> np.ndarray:
        """EG of predicted metrics: ``values @ p`` (shape (m, n_states) by (n_states,) or
        (n_states, k)); exact over the states, like eq. 2 of [Agte2010]_."""
        return np.asarray(values, dtype=float) @ np.asarray(probabilities, dtype=float)

    @staticmethod
    def class_probability(classes: np.ndarray, name: str, probabilities: ArrayLike
                          ) -> np.ndarray:
        """The probability of class ``name`` for predicted classes (shape (m, n_states))."""
        return (np.asarray(classes) == name).astype(float) @ np.asarray(probabilities,
                                                                         dtype=float)
