"""Design studies: every design x every state, design and failure-rate sensitivities.

The ±10 % study of [Agte2010]_ (their Table 1 and section on sensitivity
analysis): a baseline design and, for each design variable, a low and a high
design that change that variable only; every design is flown in every Markov
state; then, for each period of interest,

* design sensitivities: central differences of EG (eq. 2) and of every class
  probability over the low and high values, with the *nominal-state-only*
  sensitivity ``dG_nominal/dx`` beside them, so that the variables that matter
  only in expectation (insensitive nominally, sensitive over a lifetime) stand
  out -- where robustness is cheap;
* failure-rate sensitivities at the baseline design: exact derivatives of EG,
  of the class probabilities and of EA (:mod:`markovsys.solvers.sensitivity`) with the
  paper's +10 % forward difference beside them, and the importance ranking of
  the failure modes by their effect on the loss probability.

The ``study:`` section
----------------------
::

    study:
      metric: ps_ft_min            # the metric of EG (required)
      periods: [8, 20000]          # in the spec's time unit (required)
      probabilities: end           # end: p(T); average: mean of p over [0, T]
      rate_perturbation: 0.10      # relative forward difference of the rates
      rates: [left_engine.failed]  # default: every failure rate
      loss_class: system_loss      # default: 'system_loss' if defined, else the first class
      variables:                   # design variables (may be empty: a rates-only study)
        wing_area_ft2: {low: 272.7, baseline: 303.0, high: 333.3, label: "wing area [ft^2]"}
      plots:
        scatter_x: bank_deg        # x of the per-state scatter (y is the metric)
        series:                    # time series of chosen states and designs
          states: [nominal, left_engine.failed]
          designs: [baseline]
          x: time_s
          y: [sideslip_deg, bank_deg]
          options: {series: true}  # merged into behavior.options for these runs only

Designs are named ``baseline``, ``<variable>-low`` and ``<variable>-high``;
the design a model receives is ``behavior.design`` updated with the baseline
value of every study variable and the changed one.

Normalisation of the design sensitivities
-----------------------------------------
For a variable ``x`` with values ``x_lo < x_0 < x_hi``:

* ``deg_dx = (EG(x_hi) - EG(x_lo)) / (x_hi - x_lo)`` per unit of ``x`` (the
  central difference; a secant when the table is not symmetric about ``x_0``,
  as for the King Air wing sweep 0/4/15 deg);
* ``deg_per_10pct = deg_dx * 0.1 * |x_0|``: the change of EG for +10 % of the
  baseline value, comparable across variables of different units and with the
  rates' ``delta_eg`` for +10 % (this is what the tornado chart shows);
* ``deg_range = EG(x_hi) - EG(x_lo)``: the change over the studied range;

and the same for ``G`` of the nominal state (``dgn_*``) and for each class
probability (``dclass_dx``, ``dclass_range``).

How the runs are executed
-------------------------
Every (design, state) pair is a job of :mod:`markovsys.evaluation.runner`, keyed by
the model, its options, the design and the relevant failed modes, so runs are
deduplicated across designs and states, cached in the SQLite result cache and
resumed after an interruption. All missing jobs of all designs go to one
executor queue (the first job of every design first, so that parallel workers
build different designs' models instead of the same one twice); then each
design is assembled by :func:`markovsys.evaluation.runner.evaluate`, which finds
every result in the cache.

Examples
--------
>>> import markovsys as ms
>>> spec = ms.loads_spec('''
... markovsys: 1
... name: s
... components: [{name: a, modes: [{name: failed, rate: 0.01}]}]
... behavior: {model: table, options: {default: {g: 1}}}
... study:
...   metric: g
...   periods: [10]
...   variables: {x: {low: 0.9, baseline: 1.0, high: 1.1}}
... ''')
>>> config = study_config(spec)
>>> [d.name for d in study_designs(spec, config)]
['baseline', 'x-low', 'x-high']

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .evaluation.cache import CachedResult, ResultCache, job_key
from .chain.generator import Chain, build_chain
from .assessment.classify import TRUNCATED, check_metrics, class_names, classify
from .errors import BehaviorError, EvaluationError, MarkovsysError, SpecError
from .run import _USE_DEFAULT  # one sentinel for "the default cache beside the spec"
from .evaluation.runner import EvaluationResult, evaluate, model_ref, needs_retry, plan_jobs
from .evaluation.executors import Executor, Task, make_executor
from .assessment.metrics import class_probabilities, expected_availability, expected_performance
from .evaluation.plugins import relevant_modes
from .evaluation.progress import Progress
from .solvers.sensitivity import (AvailabilitySensitivity, ModeImportance, RateSensitivity,
                          availability_sensitivities, importance_ranking, rate_parameters,
                          rate_sensitivities)
from .solvers.numeric import interval_averages, solve
from .spec.load import Spec, load_spec

__all__ = [
    "DesignVariable",
    "SeriesPlot",
    "StudyConfig",
    "DesignPoint",
    "DesignSensitivity",
    "SeriesRun",
    "RunCounts",
    "StudyResult",
    "study_config",
    "study_designs",
    "design_sensitivities",
    "study",
    "default_study_dir",
]

BASELINE = "baseline"


# ------------------------------------------------------------------ configuration
@dataclass(frozen=True)
class DesignVariable:
    """One design variable of the study: its low, baseline and high values.

    Attributes
    ----------
    name : str
        The key the behavioural model reads in ``design`` (with its unit, e.g.
        ``wing_area_ft2``).
    low, baseline, high : float
        ``low < high`` and ``low <= baseline <= high``.
    label : str
        For tables and plots (default: the name).
    """

    name: str
    low: float
    baseline: float
    high: float
    label: str = ""

    @property
    def title(self) -> str:
        """The label, or the name."""
        return self.label or self.name


@dataclass(frozen=True)
class SeriesPlot:
    """Which behavioural time series to plot (``study.plots.series``)."""

    states: tuple[str, ...]
    designs: tuple[str, ...]
    x: str | None = None
    y: tuple[str, ...] | None = None
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class StudyConfig:
    """The validated ``study:`` section of a spec (see the module notes).

    Attributes
    ----------
    metric : str
    periods : tuple of float
    variables : tuple of DesignVariable
    probabilities : {"end", "average"}
    rate_perturbation : float
    rates : tuple of str or None
    loss_class : str or None
    scatter_x : str or None
    series : SeriesPlot or None
    """

    metric: str
    periods: tuple[float, ...]
    variables: tuple[DesignVariable, ...] = ()
    probabilities: str = "end"
    rate_perturbation: float = 0.10
    rates: tuple[str, ...] | None = None
    loss_class: str | None = None
    scatter_x: str | None = None
    series: SeriesPlot | None = None


_KEYS = {"metric", "periods", "probabilities", "rate_perturbation", "rates", "loss_class",
         "variables", "plots"}
_VAR_KEYS = {"low", "baseline", "high", "label"}
_PLOT_KEYS = {"scatter_x", "series"}
_SERIES_KEYS = {"states", "designs", "x", "y", "options"}


def _number(spec, path, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise spec.error(path, f"expected a finite number, got {v!r}")
    return float(v)


def _mapping(spec, path, v, allowed) -> dict:
    if not isinstance(v, dict):
        raise spec.error(path, f"expected a mapping, got {type(v).__name__} {v!r}")
    extra = sorted(set(v) - allowed)
    if extra:
        raise spec.error(f"{path}.{extra[0]}", f"unknown key{'s' if len(extra) > 1 else ''} "
                                               f"{', '.join(map(repr, extra))}; allowed here: "
                                               f"{', '.join(sorted(allowed))}")
    return v


def _strings(spec, path, v, what) -> tuple[str, ...]:
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not v or not all(isinstance(x, str) and x for x in v):
        raise spec.error(path, f"expected a non-empty list of {what}, got {v!r}")
    return tuple(v)


def study_config(spec: Spec) -> StudyConfig:
    """Validate and interpret the ``study:`` section of ``spec``.

    Parameters
    ----------
    spec : Spec

    Returns
    -------
    StudyConfig

    Raises
    ------
    SpecError
        At the file and line of the offending key, saying what is expected.
    """
    raw = spec.study
    if raw is None:
        raise SpecError("the spec has no 'study' section; add one with at least 'metric' and "
                        "'periods' (see markovsys.study)", file=spec.source)
    raw = _mapping(spec, "study", raw, _KEYS)
    for key in ("metric", "periods"):
        if key not in raw:
            raise spec.error("study", f"'{key}' is required but missing")
    metric = raw["metric"]
    if not isinstance(metric, str) or not metric:
        raise spec.error("study.metric", f"expected a metric name, got {metric!r}")
    periods = raw["periods"]
    if not isinstance(periods, list) or not periods:
        raise spec.error("study.periods", f"expected a non-empty list of times in "
                                          f"{spec.time_unit}, got {periods!r}")
    pts = []
    for i, t in enumerate(periods):
        v = _number(spec, f"study.periods[{i}]", t)
        if not v > 0:
            raise spec.error(f"study.periods[{i}]", f"a period must be > 0 {spec.time_unit}, "
                                                    f"got {t!r}")
        pts.append(v)
    if len(set(pts)) != len(pts):
        raise spec.error("study.periods", f"periods must be distinct, got {periods!r}")
    how = raw.get("probabilities", "end")
    if how not in ("end", "average"):
        raise spec.error("study.probabilities", f"must be 'end' (p at the end of the period) or "
                                                f"'average' (mean of p over it), got {how!r}")
    delta = _number(spec, "study.rate_perturbation", raw.get("rate_perturbation", 0.10))
    if not (delta != 0 and delta > -1):
        raise spec.error("study.rate_perturbation", f"must be non-zero and > -1 (0.1 for +10 %), "
                                                    f"got {delta!r}")
    rates = None
    if "rates" in raw:
        rates = _strings(spec, "study.rates", raw["rates"], "mode keys 'component.mode'")
        valid = [m.key for m in spec.modes] + [m.key + ":repair" for m in spec.modes
                                                 if m.repair_rate_per_time_unit]
        for i, r in enumerate(rates):
            if r not in valid:
                raise spec.error(f"study.rates[{i}]", f"{r!r} is not a rate of the spec; valid: "
                                                      f"{', '.join(valid)}")
    names = [c.name for c in spec.classes]
    loss = raw.get("loss_class")
    if loss is not None:
        if loss not in names:
            raise spec.error("study.loss_class", f"no class {loss!r}; classes: "
                                                 f"{', '.join(names) or 'none (add classes:)'}")
    elif "system_loss" in names:
        loss = "system_loss"
    elif names:
        loss = names[0]
    variables = []
    vraw = raw.get("variables", {}) or {}
    if not isinstance(vraw, dict):
        raise spec.error("study.variables", "expected a mapping of design variable names to "
                                            "{low, baseline, high}")
    for name, v in vraw.items():
        path = f"study.variables.{name}"
        if not isinstance(name, str) or not name:
            raise spec.error("study.variables", f"a variable name must be a string, got {name!r}")
        v = _mapping(spec, path, v, _VAR_KEYS)
        for key in ("low", "baseline", "high"):
            if key not in v:
                raise spec.error(path, f"'{key}' is required but missing (give low, baseline "
                                       "and high)")
        lo, mid, hi = (_number(spec, f"{path}.{k}", v[k]) for k in ("low", "baseline", "high"))
        if not lo < hi:
            raise spec.error(f"{path}.high", f"high ({hi:g}) must be greater than low ({lo:g})")
        if not lo <= mid <= hi:
            raise spec.error(f"{path}.baseline", f"baseline ({mid:g}) must lie between low "
                                                 f"({lo:g}) and high ({hi:g})")
        label = v.get("label", "")
        if not isinstance(label, str):
            raise spec.error(f"{path}.label", f"expected a string, got {label!r}")
        variables.append(DesignVariable(name, lo, mid, hi, label))
    plots = _mapping(spec, "study.plots", raw.get("plots", {}) or {}, _PLOT_KEYS)
    scatter_x = plots.get("scatter_x")
    if scatter_x is not None and (not isinstance(scatter_x, str) or not scatter_x):
        raise spec.error("study.plots.scatter_x", f"expected a metric name, got {scatter_x!r}")
    series = None
    if plots.get("series") is not None:
        sraw = _mapping(spec, "study.plots.series", plots["series"], _SERIES_KEYS)
        if "states" not in sraw:
            raise spec.error("study.plots.series", "'states' is required but missing")
        states = _strings(spec, "study.plots.series.states", sraw["states"], "state labels")
        designs = _strings(spec, "study.plots.series.designs",
                           sraw.get("designs", [BASELINE]), "design names")
        known = [BASELINE] + [f"{v.name}-{lvl}" for v in variables for lvl in ("low", "high")]
        for i, d in enumerate(designs):
            if d not in known:
                raise spec.error(f"study.plots.series.designs[{i}]",
                                 f"no design {d!r}; designs: {', '.join(known)}")
        x = sraw.get("x")
        if x is not None and not isinstance(x, str):
            raise spec.error("study.plots.series.x", f"expected a series name, got {x!r}")
        y = None
        if "y" in sraw:
            y = _strings(spec, "study.plots.series.y", sraw["y"], "series names")
        opts = sraw.get("options", {}) or {}
        if not isinstance(opts, dict):
            raise spec.error("study.plots.series.options", f"expected a mapping, got {opts!r}")
        series = SeriesPlot(states, designs, x, y, dict(opts))
    return StudyConfig(metric, tuple(pts), tuple(variables), how, delta, rates, loss,
                       scatter_x, series)


# ------------------------------------------------------------------ designs
@dataclass(frozen=True)
class DesignPoint:
    """One design of the study.

    Attributes
    ----------
    name : str
        ``baseline``, ``<variable>-low`` or ``<variable>-high``.
    variable : str or None
        The changed variable (``None`` for the baseline).
    level : {"baseline", "low", "high"}
    value : float or None
        The changed variable's value.
    design : mapping of str to float
        The full design mapping handed to the behavioural model.
    """

    name: str
    variable: str | None
    level: str
    value: float | None
    design: Mapping[str, Any]


def study_designs(spec: Spec, config: StudyConfig) -> tuple[DesignPoint, ...]:
    """The baseline and the low and high design of each variable, in that order.

    Parameters
    ----------
    spec : Spec
        Its ``behavior.design`` is the starting point of every design.
    config : StudyConfig

    Returns
    -------
    tuple of DesignPoint
        ``baseline``, then ``<variable>-low`` and ``<variable>-high`` per variable; each
        design holds the baseline value of every study variable except the changed one.
    """
    base = dict(spec.behavior.design) if spec.behavior is not None else {}
    base.update({v.name: v.baseline for v in config.variables})
    out = [DesignPoint(BASELINE, None, BASELINE, None, dict(base))]
    for v in config.variables:
        for level, value in (("low", v.low), ("high", v.high)):
            d = dict(base)
            d[v.name] = value
            out.append(DesignPoint(f"{v.name}-{level}", v.name, level, value, d))
    return tuple(out)


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class DesignSensitivity:
    """Central-difference sensitivity of EG to one design variable over one period.

    Attributes
    ----------
    variable : str
    period : float
    x_low, x_baseline, x_high : float
    eg_low, eg_baseline, eg_high : float
        EG (eq. 2) of the three designs.
    deg_dx : float
        ``(eg_high - eg_low) / (x_high - x_low)``, per unit of ``x``.
    deg_per_10pct : float
        ``deg_dx * 0.1 * |x_baseline|``: change of EG for +10 % of the baseline.
    deg_range : float
        ``eg_high - eg_low``.
    gn_low, gn_baseline, gn_high : float
        The metric of the nominal state (``nan`` if its evaluation failed).
    dgn_dx, dgn_per_10pct, dgn_range : float
        The same for the nominal state only (the classic design sensitivity).
    dclass_dx, dclass_range : mapping of str to float
        The same for each class probability.
    unknown_probability : float
        Largest probability, over the three designs, of states left out of EG.
    """

    variable: str
    period: float
    x_low: float
    x_baseline: float
    x_high: float
    eg_low: float
    eg_baseline: float
    eg_high: float
    deg_dx: float
    deg_per_10pct: float
    deg_range: float
    gn_low: float
    gn_baseline: float
    gn_high: float
    dgn_dx: float
    dgn_per_10pct: float
    dgn_range: float
    dclass_dx: Mapping[str, float]
    dclass_range: Mapping[str, float]
    unknown_probability: float = 0.0

    @property
    def expectation_ratio(self) -> float:
        """``|deg_range| / |dgn_range|``: how much more the variable matters in expectation
        than nominally (``inf`` when it does not matter nominally at all)."""
        if self.dgn_range == 0:
            return math.inf if self.deg_range != 0 else math.nan
        return abs(self.deg_range) / abs(self.dgn_range)


def design_sensitivities(variables: Sequence[DesignVariable], periods: Sequence[float],
                         eg: Mapping[str, np.ndarray], nominal: Mapping[str, float],
                         classes: Mapping[str, Mapping[str, np.ndarray]] | None = None,
                         unknown: Mapping[str, np.ndarray] | None = None
                         ) -> tuple[DesignSensitivity, ...]:
    """Central differences of EG, the nominal metric and the class probabilities.

    Parameters
    ----------
    variables : sequence of DesignVariable
    periods : sequence of float
    eg : mapping of design name to array
        EG of each design at each period.
    nominal : mapping of design name to float
        The metric of the nominal state of each design.
    classes : mapping of design name to {class: array}, optional
        Class probabilities of each design at each period.
    unknown : mapping of design name to array, optional
        Probability left out of EG, per period.

    Returns
    -------
    tuple of DesignSensitivity
        Variable-major.

    Examples
    --------
    >>> v = DesignVariable("x", 1.0, 2.0, 4.0)
    >>> (s,) = design_sensitivities([v], [8.0], {"baseline": [10.0], "x-low": [9.0],
    ...                                          "x-high": [15.0]},
    ...                             {"baseline": 10.0, "x-low": 10.0, "x-high": 10.0})
    >>> s.deg_dx, s.deg_per_10pct, s.deg_range, s.dgn_range, s.expectation_ratio
    (2.0, 0.4, 6.0, 0.0, inf)
    """
    out = []
    for v in variables:
        lo, hi = f"{v.name}-low", f"{v.name}-high"
        dx = v.high - v.low
        for i, t in enumerate(periods):
            el, eb, eh = (float(np.asarray(eg[n], dtype=float)[i]) for n in (lo, BASELINE, hi))
            gl, gb, gh = (float(nominal[n]) for n in (lo, BASELINE, hi))
            dcx, dcr = {}, {}
            if classes is not None:
                for c in classes[BASELINE]:
                    r = float(classes[hi][c][i] - classes[lo][c][i])
                    dcx[c], dcr[c] = r / dx, r
            unk = 0.0
            if unknown is not None:
                unk = max(float(unknown[n][i]) for n in (lo, BASELINE, hi))
            scale = 0.1 * abs(v.baseline)
            out.append(DesignSensitivity(
                v.name, float(t), v.low, v.baseline, v.high, el, eb, eh, (eh - el) / dx,
                (eh - el) / dx * scale, eh - el, gl, gb, gh, (gh - gl) / dx,
                (gh - gl) / dx * scale, gh - gl, dcx, dcr, unk))
    return tuple(out)


@dataclass(frozen=True)
class SeriesRun:
    """The behavioural time series of one state of one design (for the plots)."""

    design: str
    state: str
    status: str
    series: Mapping[str, list] | None
    message: str = ""


@dataclass(frozen=True)
class RunCounts:
    """What the evaluation of a study cost.

    Attributes
    ----------
    n_pairs : int
        Design x state pairs (``truncated`` not counted).
    n_jobs : int
        Unique behavioural runs they need (plus the series runs).
    n_evaluated : int
        Runs made now.
    n_cached : int
        Runs found in the cache.
    n_failed : int
        Runs that failed (now or in the cache).
    elapsed_s : float
        Wall time of the evaluation step.
    executor : str
    cache_path : str or None
    """

    n_pairs: int
    n_jobs: int
    n_evaluated: int
    n_cached: int
    n_failed: int
    elapsed_s: float
    executor: str = ""
    cache_path: str | None = None


@dataclass(frozen=True, eq=False)
class StudyResult:
    """Everything a study computed.

    Attributes
    ----------
    spec : Spec
    config : StudyConfig
    chain : Chain
    designs : tuple of DesignPoint
    evaluations : mapping of design name to EvaluationResult
    state_classes : mapping of design name to tuple of str
    class_names : tuple of str
    periods : tuple of float
    probabilities : ndarray, shape (n_periods, n_states)
        ``p(T)`` or the period averages (``config.probabilities``).
    performance : mapping of design name to ndarray
        The study metric of every state (``nan`` where unknown).
    expected_performance : mapping of design name to ndarray
        EG at each period.
    unknown_probability : mapping of design name to ndarray
        Probability left out of EG at each period.
    class_probabilities : mapping of design name to {class: ndarray}
    expected_availability : mapping of design name to float, or None
        EA (eq. 1) over ``mission.intervals``.
    design_sensitivities : tuple of DesignSensitivity
    rate_sensitivities : tuple of RateSensitivity
        At the baseline design.
    availability_sensitivities : tuple of AvailabilitySensitivity
    importance : mapping of period to tuple of ModeImportance
    series : tuple of SeriesRun
    runs : RunCounts
    warnings : tuple of str
    files : mapping of str to str
    elapsed_s : float
    """

    spec: Spec
    config: StudyConfig
    chain: Chain
    designs: tuple[DesignPoint, ...]
    evaluations: Mapping[str, EvaluationResult]
    state_classes: Mapping[str, tuple[str, ...]]
    class_names: tuple[str, ...]
    periods: tuple[float, ...]
    probabilities: np.ndarray
    performance: Mapping[str, np.ndarray]
    expected_performance: Mapping[str, np.ndarray]
    unknown_probability: Mapping[str, np.ndarray]
    class_probabilities: Mapping[str, Mapping[str, np.ndarray]]
    expected_availability: Mapping[str, float] | None
    design_sensitivities: tuple[DesignSensitivity, ...]
    rate_sensitivities: tuple[RateSensitivity, ...]
    availability_sensitivities: tuple[AvailabilitySensitivity, ...]
    importance: Mapping[float, tuple[ModeImportance, ...]]
    series: tuple[SeriesRun, ...]
    runs: RunCounts
    warnings: tuple[str, ...] = ()
    files: Mapping[str, str] = field(default_factory=dict)
    elapsed_s: float = 0.0

    def design(self, name: str) -> DesignPoint:
        """The design called ``name``."""
        for d in self.designs:
            if d.name == name:
                return d
        raise KeyError(f"no design {name!r}; designs: {', '.join(d.name for d in self.designs)}")

    def metric(self, design: str, metric: str) -> np.ndarray:
        """Any metric of every state of one design (``nan`` where unknown)."""
        return self.evaluations[design].performance(metric)


# ------------------------------------------------------------------ running
def default_study_dir(spec: Spec) -> str:
    """``results/<spec name>/study`` in the working directory."""
    return os.path.join("results", spec.name, "study")


def _prefetch(model, ref, work, db, executor, workers, scheduler, timeout_s, retry_failed,
              progress, stderr):
    """Run every missing job of ``work`` (ordered key -> Task fields) through one executor.

    Returns (n_evaluated, n_cached, executor description, executor or None).
    """
    known = db.get_many(work)
    todo = [k for k in work
            if k not in known or needs_retry(known[k], timeout_s, retry_failed)]
    if not todo:
        return 0, len(work), "", None
    ex = executor if isinstance(executor, Executor) else make_executor(
        executor, workers=workers, scheduler=scheduler, stderr=stderr)
    tasks = [Task(i, *work[k]) for i, k in enumerate(todo)]
    bar = Progress(len(todo), label=f"study {model.name}", enabled=progress)
    try:
        stream = ex.imap(ref, tasks, timeout_s)
        try:
            for out in stream:
                key = todo[out.job_id]
                if out.fatal:
                    raise BehaviorError(f"a worker process cannot load the model: {out.message}")
                db.put(CachedResult(key, model.name, model.version, out.status,
                                    dict(out.metrics), out.series, out.message, out.elapsed_s,
                                    dict(work[key][0]), failure=out.failure))
                bar.update(failed=not out.ok)
        finally:
            stream.close()
    except BaseException:
        if not isinstance(executor, Executor):
            ex.close()
        raise
    finally:
        bar.close()
    return len(todo), len(work) - len(todo), ex.describe(), ex


def _classify(spec, ev):
    out = []
    for s in ev.states:
        if s.status == "truncated":
            out.append(TRUNCATED)
        else:
            out.append(classify(s.metrics if s.ok else None, spec.classes)[0])
    return tuple(out)


def study(spec_or_path: Spec | str | os.PathLike, *, out_dir: str | os.PathLike | None = None,
          executor: str | Executor = "processes", workers: int | None = None,
          scheduler: str | None = None, cache=_USE_DEFAULT, timeout_s: float | None = None,
          retry_failed: bool = False, progress: bool | None = None,
          write: bool = True) -> StudyResult:
    """Run the design study of a spec: every design x every state, then the sensitivities.

    Parameters
    ----------
    spec_or_path : Spec or path
        A spec with ``behavior`` and ``study`` sections.
    out_dir : path, optional
        Where the report goes (default :func:`default_study_dir`).
    executor : {"serial", "processes", "dask"} or Executor
    workers : int, optional
        Worker processes (default: one per core).
    scheduler : str, optional
        Dask scheduler address (implies ``executor="dask"``).
    cache : path, ResultCache or None
        Result cache (default: :func:`markovsys.run.default_cache_path`, shared
        with ``markovsys run``); ``None`` keeps nothing between runs.
    timeout_s : float, optional
        Per-run timeout (default ``behavior.timeout_s``).
    retry_failed : bool
        Run again the jobs whose cached result is a failure.
    progress : bool, optional
        Progress bar on standard error (default: when it is a terminal).
    write : bool
        Write the tables, plots and reports (:mod:`markovsys.reports.study_report`).

    Returns
    -------
    StudyResult

    Raises
    ------
    SpecError
        For a missing or malformed ``study`` or ``behavior`` section, or a
        study metric the model does not return.
    BehaviorError
        If the model cannot be loaded.
    EvaluationError
        If every behavioural run failed (naming one failure).
    """
    start = time.monotonic()
    spec = spec_or_path if isinstance(spec_or_path, Spec) else load_spec(spec_or_path)
    config = study_config(spec)
    if spec.behavior is None:
        raise SpecError("markovsys study needs a 'behavior' section naming the behavioural model",
                        file=spec.source)
    if timeout_s is None:
        timeout_s = spec.behavior.timeout_s
    if timeout_s is not None and not timeout_s > 0:
        raise MarkovsysError(f"the timeout must be > 0 s, got {timeout_s!r}")
    model, ref = model_ref(spec.behavior.model, spec)
    from .evaluation.table_model import TableModel, check_table_options

    if isinstance(model, TableModel):
        check_table_options(spec.behavior.options, spec)
    chain = build_chain(spec)
    designs = study_designs(spec, config)
    if config.series is not None:
        for i, label in enumerate(config.series.states):
            try:
                chain.index(label)
            except KeyError as exc:
                raise spec.error(f"study.plots.series.states[{i}]", str(exc.args[0])) from None

    # the jobs of every design, the first job of each design first
    options = dict(spec.behavior.options)
    planned = {}
    first, rest = {}, {}
    for d in designs:
        sd = dataclasses.replace(spec, behavior=dataclasses.replace(spec.behavior,
                                                                     design=dict(d.design)))
        cd = dataclasses.replace(chain, spec=sd, _cache={})
        jobs = plan_jobs(cd, model, options, d.design)
        planned[d.name] = cd
        for i, j in enumerate(jobs):
            if j.key not in first and j.key not in rest:
                (first if i == 0 else rest)[j.key] = (dict(j.failed_modes), dict(d.design),
                                                      options)
    work = {**first, **rest}
    series_keys = []
    if config.series is not None:
        sopts = {**options, **config.series.options}
        by_name = {d.name: d for d in designs}
        for dname in config.series.designs:
            d = by_name[dname]
            for label in config.series.states:
                rel = relevant_modes(chain.state(chain.index(label)).failed,
                                     getattr(model, "reacts_to", None))
                key = job_key(model.name, model.version, sopts, d.design, rel)
                series_keys.append((dname, label, key))
                work.setdefault(key, (rel, dict(d.design), sopts))

    out = os.fspath(out_dir) if out_dir is not None else default_study_dir(spec)
    tmp = None
    if cache is _USE_DEFAULT:
        from .run import default_cache_path

        cache = default_cache_path(spec)
    if cache is None:
        tmp = tempfile.mkdtemp(prefix="markovsys-study-")
        cache = os.path.join(tmp, "cache.sqlite")
    own_cache = not isinstance(cache, ResultCache)
    db = ResultCache(cache) if own_cache else cache
    log = None
    ex = None
    eval_start = time.monotonic()
    try:
        if write:
            try:
                os.makedirs(out, exist_ok=True)
                log = open(os.path.join(out, "evaluation.log"), "a", encoding="utf-8")
            except OSError as exc:
                raise MarkovsysError(f"cannot write to {out}: {exc.strerror or exc}") from None
        n_eval, n_cached, described, ex = _prefetch(
            model, ref, work, db, executor, workers, scheduler, timeout_s, retry_failed,
            progress, log)
        evaluations = {}
        for d in designs:
            evaluations[d.name] = evaluate(
                planned[d.name], spec.behavior.model,
                executor=ex if ex is not None else "serial", cache=db, timeout_s=timeout_s,
                retry_failed=False, progress=False, stderr=log)
        stored = db.get_many(k for _, _, k in series_keys)
        n_failed = sum(1 for r in db.get_many(work).values() if not r.ok)
    finally:
        if ex is not None and not isinstance(executor, Executor):
            ex.close()
        if log is not None:
            log.close()
        if own_cache:
            db.close()
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    eval_elapsed = time.monotonic() - eval_start
    series = tuple(SeriesRun(dn, label, stored[k].status if k in stored else "missing",
                             stored[k].series if k in stored else None,
                             stored[k].message if k in stored else "not evaluated")
                   for dn, label, k in series_keys)

    returned = set()
    for ev in evaluations.values():
        returned |= set(ev.metric_names)
    if not returned:
        first = next((d.name, s) for d in designs for s in evaluations[d.name].states
                     if s.status == "failed")
        raise EvaluationError(f"every behavioural run of the study failed, for example state "
                              f"{first[1].label} of design {first[0]}: {first[1].message}")
    check_metrics(spec, returned, model.name)
    if returned and config.metric not in returned:
        raise spec.error("study.metric", f"metric {config.metric!r} is not returned by the "
                                         f"behavioural model {model.name!r}; it returns: "
                                         f"{', '.join(sorted(returned))}")
    if returned and config.scatter_x is not None and config.scatter_x not in returned:
        raise spec.error("study.plots.scatter_x", f"metric {config.scatter_x!r} is not returned "
                                                  f"by the model; it returns: "
                                                  f"{', '.join(sorted(returned))}")

    names = tuple(class_names(spec.classes))
    periods = config.periods
    if config.probabilities == "end":
        p = solve(chain, periods).probabilities
    else:
        p = np.vstack([interval_averages(chain, [T])[0] for T in periods])
    state_classes, perf, eg, unknown, cps, nominal = {}, {}, {}, {}, {}, {}
    ea = {} if spec.mission.intervals else None
    warnings = []
    for d in designs:
        ev = evaluations[d.name]
        state_classes[d.name] = _classify(spec, ev)
        g = ev.performance(config.metric)
        perf[d.name] = g
        eg[d.name] = expected_performance(p, g)
        unknown[d.name] = p[:, np.isnan(g)].sum(axis=1)
        cps[d.name] = class_probabilities(p, state_classes[d.name], names)
        nominal[d.name] = float(g[0])
        if ea is not None:
            durations = [iv.duration for iv in spec.mission.intervals]
            gm = np.vstack([ev.performance(iv.metric) for iv in spec.mission.intervals])
            ea[d.name] = expected_availability(interval_averages(chain, durations), durations, gm,
                                               [iv.at_least for iv in spec.mission.intervals])
        bad = [s.label for s in ev.states if s.status == "failed"]
        if bad:
            warnings.append(f"design {d.name}: {len(bad)} state(s) failed to evaluate "
                            f"({', '.join(bad[:4])}{', ...' if len(bad) > 4 else ''}); they are "
                            "left out of EG")

    dsens = design_sensitivities(config.variables, periods, eg, nominal, cps, unknown)
    params = rate_parameters(chain, keys=config.rates) if config.rates else None
    base_g = perf[BASELINE]
    rsens = rate_sensitivities(chain, base_g, periods, state_classes=state_classes[BASELINE],
                               class_names=names, parameters=params,
                               perturbation=config.rate_perturbation,
                               averaged=config.probabilities == "average")
    asens = ()
    if spec.mission.intervals:
        durations = [iv.duration for iv in spec.mission.intervals]
        gm = np.vstack([evaluations[BASELINE].performance(iv.metric)
                        for iv in spec.mission.intervals])
        asens = availability_sensitivities(chain, durations, gm,
                                           [iv.at_least for iv in spec.mission.intervals],
                                           parameters=params,
                                           perturbation=config.rate_perturbation)
    importance = importance_ranking(rsens, config.loss_class)
    n_pairs = len(designs) * (chain.n_states - (chain.truncated is not None))
    runs = RunCounts(n_pairs, len(work), n_eval, n_cached, n_failed, eval_elapsed, described,
                     None if tmp is not None else getattr(db, "path", None))
    result = StudyResult(spec, config, chain, designs, evaluations, state_classes, names,
                         periods, p, perf, eg, unknown, cps, ea, dsens, rsens, asens, importance,
                         series, runs, tuple(warnings))
    files = {}
    if write:
        from .reports.study_report import write_study_report

        files = write_study_report(result, out)
    return dataclasses.replace(result, files=files, elapsed_s=time.monotonic() - start)


# ------------------------------------------------------------------ the CLI command
def _add(p) -> None:
    from .run import add_evaluation_arguments

    p.add_argument("spec", help="path of the YAML system spec (with 'behavior' and 'study')")
    p.add_argument("--out", metavar="DIR",
                   help="folder for the tables, plots and reports (default: "
                        "results/<spec name>/study)")
    add_evaluation_arguments(p)


def _run(args) -> int:
    from .run import evaluation_options

    result = study(args.spec, **evaluation_options(args))
    if not args.quiet:
        from .reports.study_report import summary_text

        print(summary_text(result))
    if args.strict and result.runs.n_failed:
        return 1
    return 0


def _register() -> None:
    from . import cli

    cli.command("study", "design study: every design x every state, design and failure-rate "
                         "sensitivities, report", _add, _run)


_register()
