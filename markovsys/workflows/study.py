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
  of the class probabilities and of EA (:mod:`markovsys.assessment.sensitivity`) with the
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
``study`` is :func:`markovsys.evaluate` of every design in one pass, then
:func:`markovsys.assess` of each design, then the sensitivities. Every
(design, state) pair is a job keyed by the model, its options, the design and
the relevant failed modes, so runs are deduplicated across designs and states,
cached in the SQLite result cache and resumed after an interruption; all
missing jobs of all designs go to one executor queue (the first job of every
design first, so that parallel workers build different designs' models instead
of the same one twice). The time series of ``plots.series`` are a second,
small evaluation with the series options.

With a tolerance
----------------
``study --tolerance EPS`` (or ``evaluation.tolerance``) evaluates the baseline in every
state, so that its rate sensitivities and importance measures stay exact, and every
other design with :func:`~markovsys.evaluation.runner.evaluate_within`: its states in
decreasing order of probability until the unevaluated probability times the study
metric's declared range is at most ``EPS``. Those designs' EG, class probabilities and
EA are intervals (:attr:`StudyResult.bounds`); the design sensitivities use their
midpoints, and ``deg_range_lower`` / ``deg_range_upper`` bound each EG range. A metric
without declared bounds, or ``--global``, is refused with a tolerance.

Design properties
-----------------
A model with the optional ``describe_design(design)`` hook
(:mod:`markovsys.evaluation.plugins`) is asked, after the evaluations, once
per design in the study's order, for the properties of the design that do not
depend on the failure state (weights, stability derivatives, ...):
:attr:`StudyResult.design_properties`, ``design_properties.csv`` and a table of
the report. A hook that fails or returns something else raises a
:class:`~markovsys.errors.DesignPropertiesError` once everything else is kept:
the evaluations are cached and the report is written without the table.

Why states are lost
-------------------
A model may explain a run in a note (:attr:`markovsys.Evaluation.note`: "divergent
Dutch roll: ..."). :attr:`StudyResult.lost_states` lists every design in every
state whose class, in that design's assessment, is not the up class (the last of
``classes``; ``unknown`` and ``unclassified`` count as not up, ``truncated`` is
never evaluated and is left out), with its study metric and the model's note; the
report shows them, and ``study.json`` and ``runs.csv`` carry every note, when the
model gave some note.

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
>>> [d.name for d in study_designs(spec, spec.study)]
['baseline', 'x-low', 'x-high']

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..assessment.accuracy import expectation_accuracy
from ..assessment.assess import Assessment, Bounds, assess, mission_averages
from ..assessment.sensitivity import (AvailabilitySensitivity, ModeImportance, RateSensitivity,
                                     availability_sensitivities, importance_ranking,
                                     rate_sensitivities)
from ..chain.generator import Chain, build_chain
from ..errors import DesignPropertiesError, EvaluationError, SpecError
from ..evaluation.execution import Execution
from ..evaluation.plugins import DesignProperties, describe_designs
from ..evaluation.runner import (UNEVALUATED, EvaluationResult, check_inputs, evaluate,
                                evaluate_within, spec_model)
from ..reports.protocol import Reported
from ..solvers.numeric import Solution, period_probabilities
from ..solvers.sensitivity import rate_parameters
from ..spec.load import Spec, load_spec
from ..spec.study import (BASELINE, DesignVariable, SeriesPlot, StudyConfig, design_name,
                          study_config)
from ..spec.uses import check_named_metrics
from ..suggest import did_you_mean
from .run import open_log

if TYPE_CHECKING:
    from .globalstudy import GlobalSensitivity

__all__ = [
    "check_series_states",
    "DesignVariable",
    "SeriesPlot",
    "StudyConfig",
    "DesignPoint",
    "DesignSensitivity",
    "SeriesRun",
    "RunCounts",
    "LostState",
    "StudyResult",
    "DesignProperties",
    "study_config",
    "study_designs",
    "design_sensitivities",
    "lost_states",
    "study",
    "default_study_dir",
]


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
        The design mapping of the study (``behavior.design`` with the study
        variables' values); :func:`markovsys.evaluate` fills in the model's declared
        defaults before the model sees it.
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
            out.append(DesignPoint(design_name(v.name, level), v.name, level, value, d))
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
    deg_range_lower, deg_range_upper : float
        With a tolerance: the interval of ``deg_range`` over the states the low and high
        designs left unevaluated (``nan`` without one; ``deg_range`` is then the
        difference of the two EG midpoints).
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
    deg_range_lower: float = math.nan
    deg_range_upper: float = math.nan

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
                         unknown: Mapping[str, np.ndarray] | None = None,
                         eg_bounds: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None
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
    eg_bounds : mapping of design name to (lower, upper) arrays, optional
        With a tolerance: the bounds of each design's EG at each period.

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
        lo, hi = design_name(v.name, "low"), design_name(v.name, "high")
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
            rl = ru = math.nan
            if eg_bounds is not None:
                (ll, lu), (hl, hu) = eg_bounds[lo], eg_bounds[hi]
                rl, ru = float(hl[i] - lu[i]), float(hu[i] - ll[i])
            out.append(DesignSensitivity(
                v.name, float(t), v.low, v.baseline, v.high, el, eb, eh, (eh - el) / dx,
                (eh - el) / dx * scale, eh - el, gl, gb, gh, (gh - gl) / dx,
                (gh - gl) / dx * scale, gh - gl, dcx, dcr, unk, rl, ru))
    return tuple(out)


@dataclass(frozen=True)
class SeriesRun:
    """The behavioural time series of one state of one design (for the plots)."""

    design: str
    state: str
    status: str
    series: Mapping[str, Sequence[float]] | None
    message: str = ""


@dataclass(frozen=True)
class LostState:
    """One design in one state that is not in the up class, and what the model said of it.

    Attributes
    ----------
    state : str
        The state's label.
    index : int
        The state's index.
    design : str
        The design's name.
    state_class : str
        The state's class in that design's assessment: a class worse than the last,
        ``unknown`` or ``unclassified``.
    value : float
        The study metric of the state (``nan`` where unknown).
    note : str or None
        The model's note of the run (``None``: it gave none).
    """

    state: str
    index: int
    design: str
    state_class: str
    value: float
    note: str | None = None


def lost_states(chain: Chain, designs: Sequence[DesignPoint],
                evaluations: Mapping[str, EvaluationResult],
                assessments: Mapping[str, Assessment], metric: str) -> tuple[LostState, ...]:
    """Every (state, design) whose class is not the up class, state-major, designs in order.

    The up class is the last of the spec's ``classes`` (a spec without classes loses
    nothing); ``unknown`` and ``unclassified`` states count as not up (as the
    reliability measures count them), the never-evaluated ``truncated`` state is left out.

    Parameters
    ----------
    chain : Chain
    designs : sequence of DesignPoint
    evaluations, assessments : mapping of design name to EvaluationResult, Assessment
    metric : str
        The metric shown (the study's).

    Returns
    -------
    tuple of LostState
    """
    classes = chain.spec.classes
    if not classes:
        return ()
    up = classes[-1].name
    values = {d.name: evaluations[d.name].performance(metric) for d in designs}
    out = []
    for k, label in enumerate(chain.labels):
        if k == chain.truncated:
            continue
        for d in designs:
            name = assessments[d.name].state_classes[k]
            if name not in (up, UNEVALUATED):  # a skipped state is not known to be lost
                out.append(LostState(label, k, d.name, name, float(values[d.name][k]),
                                     evaluations[d.name].states[k].note))
    return tuple(out)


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
class StudyResult(Reported):
    """Everything a study computed.

    Attributes
    ----------
    spec : Spec
    config : StudyConfig
    chain : Chain
    designs : tuple of DesignPoint
    evaluations : mapping of design name to EvaluationResult
    assessments : mapping of design name to Assessment
        Classes, class probabilities, EG and EA of each design at the periods
        (also read through the properties ``state_classes``,
        ``class_probabilities``, ``expected_performance``, ...).
    solution : Solution
        ``p(T)`` at the periods, or the period averages (``config.probabilities``).
    design_sensitivities : tuple of DesignSensitivity
    rate_sensitivities : tuple of RateSensitivity
        At the baseline design.
    availability_sensitivities : tuple of AvailabilitySensitivity
    importance : mapping of period to tuple of ModeImportance
    series : tuple of SeriesRun
    runs : RunCounts
    design_properties : DesignProperties or None
        What the model's ``describe_design`` says of every design, in design order
        (``None``: the model has no ``describe_design``).
    lost_states : tuple of LostState
        Every design in every state not in the up class, with the model's note
        (:func:`lost_states`).
    global_sensitivity : GlobalSensitivity or None
        The Sobol indices on a surrogate (``study(..., global_samples=N)``,
        :mod:`markovsys.workflows.globalstudy`); ``None`` without.
    warnings : tuple of str
    files : mapping of str to str
    elapsed_s : float
    tolerance : float or None
        With a tolerance, every design but the baseline was evaluated in probability order
        (:func:`~markovsys.evaluation.runner.evaluate_within`); its EG, class probabilities
        and EA are then the midpoints of its bounds (:attr:`bounds`).
    """

    spec: Spec
    config: StudyConfig
    chain: Chain
    designs: tuple[DesignPoint, ...]
    evaluations: Mapping[str, EvaluationResult]
    assessments: Mapping[str, Assessment]
    solution: Solution
    design_sensitivities: tuple[DesignSensitivity, ...]
    rate_sensitivities: tuple[RateSensitivity, ...]
    availability_sensitivities: tuple[AvailabilitySensitivity, ...]
    importance: Mapping[float, tuple[ModeImportance, ...]]
    series: tuple[SeriesRun, ...]
    runs: RunCounts
    design_properties: DesignProperties | None = None
    lost_states: tuple[LostState, ...] = ()
    warnings: tuple[str, ...] = ()
    global_sensitivity: GlobalSensitivity | None = None
    files: Mapping[str, str] = field(default_factory=dict)
    elapsed_s: float = 0.0
    tolerance: float | None = None

    report_class = (".study_report", "StudyReport")

    @property
    def bounds(self) -> dict[str, Bounds | None]:
        """The bounds of every design's measures (``None`` for a design evaluated in every
        state: always the baseline)."""
        return {d: a.bounds for d, a in self.assessments.items()}

    @property
    def periods(self) -> tuple[float, ...]:
        """The periods analysed."""
        return self.config.periods

    @property
    def has_notes(self) -> bool:
        """Whether the model gave a note for some state of some design."""
        return any(ev.has_notes for ev in self.evaluations.values())

    @property
    def probabilities(self) -> np.ndarray:
        """``p(T)`` or the period averages, shape (n_periods, n_states)."""
        return self.solution.probabilities

    @property
    def class_names(self) -> tuple[str, ...]:
        """Classes in report order."""
        return self.assessments[BASELINE].class_names

    @property
    def state_classes(self) -> dict[str, tuple[str, ...]]:
        """Class of every state, per design."""
        return {d: a.state_classes for d, a in self.assessments.items()}

    @property
    def performance(self) -> dict[str, np.ndarray]:
        """The study metric of every state (``nan`` where unknown), per design."""
        return {d: ev.performance(self.config.metric) for d, ev in self.evaluations.items()}

    @property
    def expected_performance(self) -> dict[str, np.ndarray]:
        """EG of the study metric at each period, per design (with a tolerance, the
        midpoint of the bounds)."""
        return {d: _eg(a, self.config.metric) for d, a in self.assessments.items()}

    @property
    def unknown_probability(self) -> dict[str, np.ndarray]:
        """Probability left out of EG at each period, per design."""
        return {d: a.performance_unknown_probability[self.config.metric]
                for d, a in self.assessments.items()}

    @property
    def class_probabilities(self) -> dict[str, Mapping[str, np.ndarray]]:
        """Class probabilities at each period, per design (with a tolerance, the midpoints
        of the bounds)."""
        return {d: _class_probabilities(a) for d, a in self.assessments.items()}

    @property
    def expected_availability(self) -> dict[str, float] | None:
        """EA (eq. 1) over ``mission.intervals`` per design, or ``None`` without intervals."""
        if not self.spec.mission.intervals:
            return None
        return {d: _availability(a) for d, a in self.assessments.items()}

    def design(self, name: str) -> DesignPoint:
        """The design called ``name``."""
        for d in self.designs:
            if d.name == name:
                return d
        names = [d.name for d in self.designs]
        raise KeyError(f"no design {name!r}{did_you_mean(name, names)}; designs: "
                       f"{', '.join(names)}")

    def metric(self, design: str, metric: str) -> np.ndarray:
        """Any metric of every state of one design (``nan`` where unknown)."""
        return self.evaluations[design].performance(metric)


def _eg(a: Assessment, metric: str) -> np.ndarray:
    """EG of one design: with a tolerance, the midpoint of its bounds."""
    if a.bounds is not None and metric in a.bounds.expected_performance:
        return np.asarray(a.bounds.expected_performance[metric].value, dtype=float)
    return a.expected_performance[metric]


def _eg_bounds(a: Assessment, metric: str) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of EG of one design (equal for a design evaluated in every state)."""
    if a.bounds is not None and metric in a.bounds.expected_performance:
        b = a.bounds.expected_performance[metric]
        return np.asarray(b.lower, dtype=float), np.asarray(b.upper, dtype=float)
    eg = np.asarray(a.expected_performance[metric], dtype=float)
    return eg, eg


def _class_probabilities(a: Assessment) -> Mapping[str, np.ndarray]:
    if a.bounds is None:
        return a.class_probabilities
    return {c: np.asarray(b.value, dtype=float) for c, b in a.bounds.classes.items()}


def _availability(a: Assessment) -> float | None:
    if a.bounds is not None and a.bounds.expected_availability is not None:
        return float(a.bounds.expected_availability.value)
    return a.expected_availability


# ------------------------------------------------------------------ running
def default_study_dir(spec: Spec) -> str:
    """``results/<spec name>/study`` in the working directory (the CLI's default ``--out``)."""
    return os.path.join("results", spec.name, "study")


def check_series_states(spec: Spec, chain: Chain, config: StudyConfig) -> None:
    """Every state label of ``study.plots.series.states`` names a state of ``chain``.

    Raises
    ------
    SpecError
        At ``study.plots.series.states[i]``, with the closest labels.
    """
    if config.series is None:
        return
    for i, label in enumerate(config.series.states):
        try:
            chain.index(label)
        except KeyError as exc:
            raise spec.error(f"study.plots.series.states[{i}]", str(exc.args[0])) from None


def check_series_options(model, spec, config: StudyConfig) -> None:
    """Let the model check the options of the series runs (``behavior.options`` with
    ``study.plots.series.options`` merged in) before anything is evaluated."""
    if config.series is None or not config.series.options:
        return
    check_inputs(model, spec, {**spec.behavior.options, **config.series.options},
                 options_key="study.plots.series.options")


def _evaluate_series(chain, config, designs, execution) -> tuple[tuple[SeriesRun, ...],
                                                                 tuple[EvaluationResult, ...]]:
    """The time series of ``plots.series``: the chosen states of the chosen designs, with
    the series options merged into ``behavior.options``."""
    if config.series is None:
        return (), ()
    by_name = {d.name: d for d in designs}
    options = {**chain.spec.behavior.options, **config.series.options}
    evs = evaluate(chain, designs=[by_name[n].design for n in config.series.designs],
                   options=options, states=config.series.states,
                   label="study series", execution=execution)
    runs = tuple(SeriesRun(name, s.label, s.status, s.series, s.message)
                 for name, ev in zip(config.series.designs, evs) for s in ev.states)
    return runs, evs


def _run_counts(chain, designs, evaluations, elapsed_s) -> RunCounts:
    jobs: dict[str, tuple[bool, bool]] = {}
    for ev in evaluations:
        for s in ev.states:
            if s.job is not None and s.status != UNEVALUATED:  # skipped: no run
                jobs[s.job] = (s.ok, s.cached)
    described = next((ev.executor for ev in evaluations if ev.executor), "")
    n_pairs = len(designs) * (chain.n_states - (chain.truncated is not None))
    cache_path = next((ev.cache_path for ev in evaluations if ev.cache_path), None)
    return RunCounts(n_pairs, len(jobs), sum(not c for _, c in jobs.values()),
                     sum(c for _, c in jobs.values()), sum(not ok for ok, _ in jobs.values()),
                     elapsed_s, described, cache_path)


def _check_returned(spec, config, model_name, designs, evaluations) -> None:
    """Every metric the study names is returned by the model (some run must have worked)."""
    returned = set()
    for ev in evaluations.values():
        returned |= set(ev.metric_names)
    if not returned:
        name, bad = next((d.name, s) for d in designs for s in evaluations[d.name].states
                         if s.status == "failed")
        raise EvaluationError(f"every behavioural run of the study failed, for example state "
                              f"{bad.label} of design {name}: {bad.message}")
    check_named_metrics(spec, returned, model_name)


def _warnings(designs, evaluations) -> tuple[str, ...]:
    out = []
    for d in designs:
        bad = [s.label for s in evaluations[d.name].states if s.status == "failed"]
        if bad:
            out.append(f"design {d.name}: {len(bad)} state(s) failed to evaluate "
                       f"({', '.join(bad[:4])}{', ...' if len(bad) > 4 else ''}); they are "
                       "left out of EG")
    return tuple(out)


def _rate_sensitivities(chain, config, baseline_ev, baseline_classes, names):
    """Exact rate derivatives of EG, the class probabilities and EA at the baseline design."""
    spec = chain.spec
    params = rate_parameters(chain, keys=config.rates) if config.rates else None
    rsens = rate_sensitivities(chain, baseline_ev.performance(config.metric), config.periods,
                               state_classes=baseline_classes, class_names=names,
                               parameters=params, perturbation=config.rate_perturbation,
                               averaged=config.probabilities == "average")
    asens = ()
    if spec.mission.intervals:
        ivs = spec.mission.intervals
        gm = np.vstack([baseline_ev.performance(iv.metric) for iv in ivs])
        asens = availability_sensitivities(chain, [iv.duration for iv in ivs], gm,
                                           [iv.at_least for iv in ivs], parameters=params,
                                           perturbation=config.rate_perturbation)
    return rsens, asens


def study(spec_or_path: Spec | str | os.PathLike, *, out: str | os.PathLike | None = None,
          execution: Execution | str | None = None, global_samples: int | None = None,
          global_designs: int | None = None, tolerance: float | None = None) -> StudyResult:
    """Run the design study of a spec: every design x every state, then the sensitivities.

    ``study`` is :func:`~markovsys.evaluate` (all designs in one pass) +
    :func:`~markovsys.assess` per design + the design and rate sensitivities.

    Parameters
    ----------
    spec_or_path : Spec or path
        A spec with ``behavior`` and ``study`` sections.
    out : path, optional
        Folder for the tables, plots and reports (:mod:`markovsys.reports.study_report`);
        nothing is written without it.
    execution : Execution, executor name or Executor, optional
        How the behavioural runs are executed, as for :func:`markovsys.run` (the CLI's
        cache is :func:`markovsys.workflows.run.default_cache_path`, shared with
        ``markovsys run``); one executor serves every design, the series runs and the
        surrogate's training designs.
    tolerance : float, optional
        Default ``evaluation.tolerance``: the baseline in every state (its rate
        sensitivities stay exact), every other design within the tolerance
        (:func:`~markovsys.evaluation.runner.evaluate_within`); their measures are then
        intervals (:attr:`StudyResult.bounds`, midpoints in the tables).
    global_samples, global_designs : int, optional
        Also Sobol indices of EG and P(loss) on a surrogate, with this many base samples
        and training designs (:mod:`markovsys.workflows.globalstudy`; default: none).

    Returns
    -------
    StudyResult

    Raises
    ------
    SpecError
        For a missing or malformed ``study`` or ``behavior`` section, a design
        the model rejects, or a study metric the model does not return.
    GlobalSensitivityError
        For ``global_samples`` or ``global_designs`` out of range, before any run.
    BehaviorError
        If the model cannot be loaded.
    EvaluationError
        If every behavioural run failed (naming one failure).
    DesignPropertiesError
        If the model's ``describe_design`` fails or returns something else than
        design properties (naming the model and the design). It is raised last:
        the evaluations are in the cache, the report without the design properties
        is written to ``out``, and the exception's ``result`` holds the
        :class:`StudyResult`.
    """
    start = time.monotonic()
    spec = spec_or_path if isinstance(spec_or_path, Spec) else load_spec(spec_or_path)
    config = study_config(spec)
    if spec.behavior is None:
        raise SpecError("markovsys study needs a 'behavior' section naming the behavioural model",
                        file=spec.source)
    global_designs = _check_global(spec, config, global_samples, global_designs)
    model, _ = spec_model(spec)
    tolerance = _study_tolerance(spec, config, model, tolerance, global_samples)
    check_series_options(model, spec, config)
    chain = build_chain(spec)
    designs = study_designs(spec, config)
    check_series_states(spec, chain, config)
    execution = Execution.of(execution)
    solution = period_probabilities(chain, config.periods, config.probabilities == "average")
    averages = mission_averages(chain)
    log = open_log(out)
    try:
        with execution.open(log) as ex:
            evaluations, series, runs = _evaluate_all(
                chain, config, designs, model.name, ex,
                None if tolerance is None else (_weights(solution, averages), tolerance))
            _check_returned(spec, config, model.name, designs, evaluations)
            # the baseline also gets the reliability and importance measures of a run
            # (issue 13)
            assessments = {name: assess(chain, solution, ev, averages=averages,
                                        reliability=name == BASELINE,
                                        importance=name == BASELINE)
                           for name, ev in evaluations.items()}
            dsens, rsens, asens, ranking = _sensitivities(chain, config, evaluations,
                                                          assessments)
            gsens = _global(chain, config, designs, evaluations, solution, dsens, ex,
                            global_samples, global_designs)
    finally:
        if log is not None:
            log.close()
    properties, failure = _properties(model, designs, execution.progress,
                                      spec.behavior.options)
    result = StudyResult(spec, config, chain, designs, evaluations, assessments, solution, dsens,
                         rsens, asens, ranking, series, runs,
                         properties, lost_states(chain, designs, evaluations, assessments,
                                                 config.metric),
                         _warnings(designs, evaluations), gsens, tolerance=tolerance)
    result = _written(result, out, start)
    if failure is not None:
        raise _kept(failure, result, out) from failure.__cause__
    return result


def _written(result: StudyResult, out, start: float) -> StudyResult:
    """The result with its report written into ``out`` (if given) and its elapsed time."""
    files = {}
    if out is not None:
        from ..reports.protocol import write

        files = write(result, out)
    return replace(result, files=files, elapsed_s=time.monotonic() - start)


def _weights(solution, averages) -> np.ndarray:
    """What orders the states for a tolerance: the probabilities assessed and, for EA,
    the interval averages."""
    p = solution.probabilities
    return p if averages is None else np.vstack([p, averages.probabilities])


def _study_tolerance(spec, config, model, tolerance, global_samples) -> float | None:
    """The tolerance of the study (``tolerance``, else ``evaluation.tolerance``), checked:
    the study metric needs declared bounds, and the global sensitivity every state."""
    from ..evaluation.runner import metric_ranges
    from .run import checked_tolerance

    tol = spec.evaluation.tolerance if tolerance is None else checked_tolerance(tolerance)
    if tol is None:
        return None
    if global_samples is not None:
        raise SpecError("study --global fits its surrogates on every state of every design; "
                        "it cannot be combined with a tolerance (drop --tolerance or "
                        "evaluation.tolerance)", file=spec.source)
    if metric_ranges(model, spec.behavior.options)[1].get(config.metric) is None:
        raise spec.error("study.metric", f"with a tolerance, EG of {config.metric!r} is bounded "
                                         f"by the metric's declared range, and model "
                                         f"{model.name!r} declares none for it: the bounds "
                                         "would be infinite; run the study without a tolerance")
    return tol


def _properties(model, designs, progress, options=None):
    """``(design properties, None)``, or ``(None, the error)`` to raise once everything else
    is kept."""
    try:
        return describe_designs(model, [(d.name, d.design) for d in designs],
                                progress=progress, options=options), None
    except DesignPropertiesError as exc:
        return None, exc


def _check_global(spec, config, samples, designs):
    """The training designs of the global sensitivity, once checked (``None`` without)."""
    if samples is None:
        return None
    from .globalstudy import check_global

    return check_global(spec, config, samples, designs)


def _global(chain, config, designs, evaluations, solution, dsens, execution, samples,
            n_designs):
    """The global sensitivity (:mod:`markovsys.workflows.globalstudy`), or ``None``."""
    if samples is None:
        return None
    from .globalstudy import global_sensitivity

    return global_sensitivity(chain, config, designs, evaluations, solution, dsens,
                              execution, samples=samples, n_designs=n_designs)


def _evaluate_all(chain, config, designs, model_name, execution, within=None):
    """Every design's evaluation in one pass, then the series runs, through the open
    ``execution``. ``within = (weights, tolerance)``: the baseline in every state, each
    other design in probability order within the tolerance."""
    eval_start = time.monotonic()
    if within is None:
        evs = evaluate(chain, designs=[d.design for d in designs],
                       label=f"study {model_name}", execution=execution)
    else:
        evs = (evaluate(chain, design=designs[0].design, label=f"study {model_name}: "
                        f"baseline", execution=execution),) + tuple(
            evaluate_within(chain, *within, design=d.design,
                            label=f"study {model_name}: {d.name}", execution=execution)
            for d in designs[1:])
    series, series_evs = _evaluate_series(chain, config, designs, execution)
    evaluations = {d.name: ev for d, ev in zip(designs, evs)}
    runs = _run_counts(chain, designs, evs + series_evs, time.monotonic() - eval_start)
    return evaluations, series, runs


def _sensitivities(chain, config, evaluations, assessments):
    """Design sensitivities, rate and availability sensitivities at the baseline, and the
    importance ranking (modes whose changes of EG tie within its accuracy, over every
    design, share a rank)."""
    base = assessments[BASELINE]
    nominal = {name: float(ev.performance(config.metric)[0]) for name, ev in evaluations.items()}
    bounded = any(a.bounds is not None for a in assessments.values())
    dsens = design_sensitivities(
        config.variables, config.periods,
        {n: _eg(a, config.metric) for n, a in assessments.items()}, nominal,
        {n: _class_probabilities(a) for n, a in assessments.items()},
        {n: a.performance_unknown_probability[config.metric] for n, a in assessments.items()},
        {n: _eg_bounds(a, config.metric) for n, a in assessments.items()} if bounded else None)
    rsens, asens = _rate_sensitivities(chain, config, evaluations[BASELINE], base.state_classes,
                                       base.class_names)
    eg_acc = expectation_accuracy(np.concatenate(
        [np.asarray(ev.performance(config.metric), dtype=float).ravel()
         for ev in evaluations.values()]))
    return dsens, rsens, asens, importance_ranking(rsens, config.loss_class, eg_accuracy=eg_acc)


def _kept(exc: DesignPropertiesError, result: StudyResult, out) -> DesignPropertiesError:
    """``exc`` with what was kept of the study: the report folder, the cache, the result."""
    kept = []
    if out is not None:
        kept.append(f"the rest of the study is written to {os.fspath(out)} (without "
                    "design_properties.csv)")
    if result.runs.cache_path:
        kept.append(f"the evaluations are in the cache {result.runs.cache_path}")
    note = "; ".join(kept) or "nothing was written (the StudyResult is the error's 'result')"
    return DesignPropertiesError(f"{exc}; {note}", model=exc.model, design=exc.design,
                                 result=result)
