"""markovsys as an OpenMDAO component: ``MarkovsysComponent(spec=...)`` (extra ``openmdao``).

For multidisciplinary design optimisation (MDO) users who already have an OpenMDAO
problem: the component puts the behavioural-Markov measures of [Agte2010]_ into it as
an ``ExplicitComponent``.

Inputs
    The design variables (with the model's declared units), and optionally failure
    rates (``rates=("left_engine.failed",)``: an input ``rate:left_engine:failed`` per
    time unit of the spec).
Outputs
    ``EG:<metric>`` (eq. 2), shape ``(n_periods,)``, for every metric the model declares
    (or returns); ``P:<class>``, shape ``(n_periods,)``, for every class of the spec (and
    ``unknown``, ``truncated``, as in ``results.json``); ``EA`` (eq. 1) when the spec has
    ``mission.intervals``. The periods are the spec's ``mission.times`` unless given;
    the probabilities are ``p(T)``.
``compute``
    Simulates the design through the cached runner (:func:`markovsys.evaluate`: a design
    flown once is read from the cache) and assesses it exactly over the Markov states
    (:func:`markovsys.assess`, as ``markovsys run`` does).
``compute_partials``
    Over the design variables, forward differences: the design and its ``d`` steps
    (``fd_step`` relative to each value, backwards at the top of a declared valid range)
    are one batch of runs, so the workers fly them together, and every step flown is
    cached. A class probability is a step function of the design: its difference quotient
    is zero or a jump. Over the rates, exact: the behavioural results do not depend on the
    rates, so the derivatives are the Fréchet derivatives of ``p(T)`` (and of the
    interval averages, for EA) times the state metrics or class indicators
    (:mod:`markovsys.solvers.sensitivity`), with no behavioural run.

A unit OpenMDAO does not know (``-``, ``fraction``) becomes ``None`` (unitless); ``^``
is read as ``**`` (``ft^2`` is ``ft**2``). :class:`DesignMeasures` is the same engine
without OpenMDAO: a thin adapter (inputs, outputs, steps) over the one design problem,
:class:`~markovsys.workflows.problem.DesignProblem`, which simulates, holds, assesses,
measures and counts the jobs of every design, as for ``optimize`` and ``study``.

Examples
--------
>>> import openmdao.api as om                                  # doctest: +SKIP
>>> from markovsys.openmdao import MarkovsysComponent          # doctest: +SKIP
>>> prob = om.Problem()                                        # doctest: +SKIP
>>> prob.model.add_subsystem("ka", MarkovsysComponent(spec="specs/king-air-200.yaml",
...                          variables=["vtail_area_ft2"]))     # doctest: +SKIP

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from __future__ import annotations

import contextlib
import math
import os
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .assessment.classify import class_names
from .chain.generator import build_chain
from .errors import BehaviorError, MarkovsysError, SpecError
from .evaluation.cache import default_cache_path
from .evaluation.contract import model_contract
from .evaluation.execution import Execution
from .evaluation.runner import check_inputs, spec_model
from .solvers.numeric import check_times
from .spec.load import Spec, load_spec
from .suggest import did_you_mean
from .workflows.problem import (DesignProblem, OutputMeasure, Solved, design_mapping,
                                forward_differences, stencil)

__all__ = ["MarkovsysComponent", "DesignMeasures", "InputVariable", "OutputMeasure",
           "openmdao_units", "rate_input_name"]

#: Default relative forward-difference step of the design variables.
FD_STEP = 1e-3

#: The input name of a rate: ``rate:`` and the mode key with ``.`` as ``:`` (OpenMDAO
#: keeps ``.`` for its paths).
RATE_PREFIX = "rate:"


def _openmdao():
    """The ``openmdao`` package (with ``api`` and ``utils.units`` loaded), or a clear error.

    Raises
    ------
    MarkovsysError
        Naming the extra, if OpenMDAO is not installed.
    """
    try:
        import openmdao
        import openmdao.api  # noqa: F401
        import openmdao.utils.units  # noqa: F401
    except ImportError:
        raise MarkovsysError("markovsys.openmdao.MarkovsysComponent needs OpenMDAO: pip install "
                             "'markovsys[openmdao]'") from None
    return openmdao


def rate_input_name(mode: str) -> str:
    """The input name of the failure rate of ``mode``.

    >>> rate_input_name("left_engine.failed")
    'rate:left_engine:failed'
    """
    return RATE_PREFIX + mode.replace(".", ":")


def openmdao_units(unit: str | None) -> str | None:
    """The OpenMDAO spelling of a model's unit, or ``None`` (unitless) if OpenMDAO does
    not know it.

    Parameters
    ----------
    unit : str or None
        As a model declares it (``ft/min``, ``ft^2``, ``-``).

    Returns
    -------
    str or None
        ``unit`` itself, or with ``^`` as ``**``, if :func:`openmdao.utils.units.valid_units`
        accepts it.

    Examples
    --------
    >>> openmdao_units("ft/min"), openmdao_units("ft^2"), openmdao_units("-")
    ('ft/min', 'ft**2', None)
    """
    valid_units = _openmdao().utils.units.valid_units
    text = (unit or "").strip()
    for candidate in dict.fromkeys((text, text.replace("^", "**"))):
        if not candidate:
            continue
        try:
            if valid_units(candidate):
                return candidate
        except Exception:  # valid_units evaluates the text: any syntax may raise
            continue
    return None


@dataclass(frozen=True)
class InputVariable:
    """An input of the component: a design variable or a failure rate.

    Attributes
    ----------
    name : str
        The input's name (the design variable's, or :func:`rate_input_name`).
    value : float
        Its initial value: the spec's baseline (``optimize``, ``study``,
        ``behavior.design``), else the model's declared default; a rate's spec value.
    unit : str
        As the model (or the spec's ``time_unit``) gives it.
    low, high : float or None
        A range for a driver: ``optimize.variables`` or ``study.variables``, else the
        model's declared valid range.
    valid_high : float or None
        The top of the model's declared valid range (a step goes backwards there).
    mode : str
        For a rate, the mode key; ``""`` for a design variable.
    """

    name: str
    value: float
    unit: str = ""
    low: float | None = None
    high: float | None = None
    valid_high: float | None = None
    mode: str = ""


def _ranges(spec: Spec) -> dict:
    """``{name: DesignVariable}`` of ``study.variables`` and then ``optimize.variables``."""
    out = {v.name: v for v in (spec.study.variables if spec.study is not None else ())}
    out.update({v.name: v for v in (spec.optimize.variables if spec.optimize is not None
                                     else ())})
    return out


def _default_names(spec: Spec, declared, model) -> list[str]:
    if spec.optimize is not None:
        return [v.name for v in spec.optimize.variables]
    if spec.study is not None and spec.study.variables:
        return [v.name for v in spec.study.variables]
    if declared:
        return list(declared)
    raise BehaviorError(f"model {model.name!r} declares no design variables and the spec has no "
                        "optimize.variables or study.variables: pass variables=[...]")


def _names(arg) -> list:
    """A name or a sequence of names as a list."""
    return [arg] if isinstance(arg, str) else list(arg)


def _refusal(option: str, name, known, listed, what: str) -> str | None:
    """Why ``name`` cannot be an input (``None`` if it can): listed twice, or unknown."""
    if name in listed:
        return f"MarkovsysComponent {option}: {name!r} is listed twice"
    if not isinstance(name, str) or name not in known:
        return (f"MarkovsysComponent {option}: {name!r} is not {what}"
                f"{did_you_mean(str(name), known)}; valid: {', '.join(known) or 'none'}")
    return None


def _design_inputs(spec: Spec, model, declared, names) -> tuple[InputVariable, ...]:
    """The design-variable inputs (see :class:`InputVariable`), checked against the model."""
    names = _default_names(spec, declared, model) if names is None else _names(names)
    ranges = _ranges(spec)
    design = dict(spec.behavior.design) if spec.behavior is not None else {}
    known = list(declared) if declared is not None else list(dict.fromkeys([*ranges, *design]))
    out: list[InputVariable] = []
    for name in names:
        why = _refusal("variables", name, known, [v.name for v in out],
                       f"a design variable of model {model.name!r}")
        if why:
            raise BehaviorError(why)
        dv, mv = ranges.get(name), (declared or {}).get(name)
        if dv is not None and not math.isnan(dv.baseline):
            value = dv.baseline
        elif name in design:
            value = design[name]
        elif mv is not None:
            value = mv.default
        else:
            raise BehaviorError(f"MarkovsysComponent variables: no value for {name!r}: give it "
                                "in behavior.design or a baseline in study.variables")
        unit = mv.unit if mv is not None else ""
        low, high = (dv.low, dv.high) if dv is not None else (
            (mv.low, mv.high) if mv is not None else (None, None))
        out.append(InputVariable(name, float(value), unit, low, high,
                                 None if mv is None else mv.high))
    return tuple(out)


def _rate_inputs(spec: Spec, rates) -> tuple[InputVariable, ...]:
    modes = {m.key: m for m in spec.modes}
    out: list[InputVariable] = []
    for key in _names(rates):
        why = _refusal("rates", key, list(modes), [r.mode for r in out],
                       f"a failure mode of {spec.name!r}")
        if why:
            raise SpecError(why, file=spec.source)
        unit = f"1/{spec.time_unit}"
        out.append(InputVariable(rate_input_name(key), float(modes[key].rate_per_time_unit),
                                 unit, 0.0, None, None, key))
    return tuple(out)


class DesignMeasures:
    """The measures of designs and their derivatives: the engine of
    :class:`MarkovsysComponent`, usable without OpenMDAO, over a
    :class:`~markovsys.workflows.problem.DesignProblem` (:attr:`problem`).

    Parameters
    ----------
    spec : Spec or path
    variables : sequence of str, optional
        The design variables (inputs). Default: ``optimize.variables``, else
        ``study.variables``, else every design variable the model declares.
    periods : sequence of float, optional
        The times of ``p(T)`` (default: ``mission.times``).
    rates : sequence of str
        Mode keys (``component.mode``) whose failure rates are inputs too.
    execution : Execution, executor name or Executor, optional
        How the behavioural runs are executed
        (:class:`~markovsys.evaluation.execution.Execution`), opened once for every
        design; an Executor object is used as it is and left open. Default: worker
        processes and the spec's default cache
        (:func:`markovsys.workflows.run.default_cache_path`); an Execution given keeps
        its own ``cache`` (``None``: none).
    fd_step : float
        Forward-difference step of the design variables, relative to each value (absolute
        for a value 0).

    Raises
    ------
    BehaviorError
        For a variable the model (or the spec) does not know, or a model that cannot be
        loaded.
    SpecError
        For an unknown mode in ``rates``, a spec without ``behavior``, nothing to output
        (no periods and no intervals), or a design the model rejects.

    Attributes
    ----------
    variables, rates : tuple of InputVariable
        The inputs, in order.
    periods : tuple of float
    outputs : tuple of OutputMeasure
    runs_made : int
        Behavioural runs made (not found in the cache) so far.
    evaluations : int
        Behavioural runs the designs asked for needed so far, cached or not.
    problem : DesignProblem
        The design problem behind every output and partial.

    Examples
    --------
    One pump; its failure rate as the only input. ``dEG/dlambda`` of ``10 exp(-lambda t)``
    is ``-10 t exp(-lambda t)``:

    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: pump
    ... components: [{name: pump, modes: [{name: failed, rate: 0.002}]}]
    ... mission: {times: [50]}
    ... behavior: {model: table, options: {states: {nominal: {flow: 10}}, default: {flow: 0}}}
    ... classes: [{name: loss, when: {metric: flow, below: 5}}, {name: ok}]
    ... ''')
    >>> m = DesignMeasures(spec, variables=[], rates=["pump.failed"],
    ...                    execution=ms.Execution(executor="inprocess", progress=False))
    >>> [o.name for o in m.outputs]
    ['EG:flow', 'P:loss', 'P:ok', 'P:unknown', 'P:truncated']
    >>> round(float(m.measures([], [0.002])["EG:flow"][0]), 6)  # 10 exp(-0.1)
    9.048374
    >>> d = m.partials([], [0.002])
    >>> round(float(d["EG:flow", "rate:pump:failed"][0, 0]), 4)  # -500 exp(-0.1)
    -452.4187
    """

    def __init__(self, spec: Spec | str | os.PathLike, variables: Sequence[str] | None = None,
                 periods: Sequence[float] | None = None, rates: Sequence[str] = (), *,
                 execution: Execution | str | None = None, fd_step: float = FD_STEP) -> None:
        spec = spec if isinstance(spec, Spec) else load_spec(spec)
        if spec.behavior is None:
            raise SpecError("MarkovsysComponent needs a 'behavior' section naming the behavioural "
                            "model", file=spec.source)
        self.spec = spec
        self.model, _ = spec_model(spec)
        contract = model_contract(self.model, spec.behavior.options)
        self.variables = _design_inputs(spec, self.model, contract.design_variables, variables)
        self.rates = _rate_inputs(spec, rates)
        check_inputs(self.model, spec, designs=[design_mapping(
            spec, [v.name for v in self.variables], self._x0())])
        self.periods = tuple(float(t) for t in check_times(
            spec.mission.times if periods is None else periods, "periods"))
        if not self.periods and not spec.mission.intervals:
            raise spec.error("mission", "MarkovsysComponent has nothing to output: give periods "
                                        "(or mission.times) or mission.intervals")
        if not (isinstance(fd_step, (int, float)) and math.isfinite(fd_step) and fd_step > 0):
            raise MarkovsysError(f"fd_step must be a finite number > 0, got {fd_step!r}")
        self.fd_step = float(fd_step)
        execution = Execution(cache=default_cache_path(spec)) if execution is None \
            else Execution.of(execution)
        self._opened = contextlib.ExitStack()
        self.cache = execution.cache
        self.problem = DesignProblem(build_chain(spec), [v.name for v in self.variables],
                                     self._opened.enter_context(execution.open()),
                                     periods=self.periods)
        self.chain = self.problem.chain
        declared = contract.metrics
        self.metric_units = {m: d.unit for m, d in declared.items()} if declared is not None \
            else {m: "" for m in self._evaluate([self._x0()])[0].metric_names}
        self.outputs = self._outputs()

    # ---------------------------------------------------------------- inputs and outputs
    def _x0(self) -> tuple[float, ...]:
        return tuple(v.value for v in self.variables)

    def design(self, values: Sequence[float]) -> dict[str, float]:
        """The design mapping of the model: ``behavior.design`` with the variables set."""
        return self.problem.design(values)

    def _outputs(self) -> tuple[OutputMeasure, ...]:
        n = len(self.periods)
        out = []
        if n:
            out += [OutputMeasure(f"EG:{m}", "expected", m, n, u)
                    for m, u in sorted(self.metric_units.items())]
            out += [OutputMeasure(f"P:{c}", "class", c, n) for c in class_names(self.spec.classes)]
        if self.spec.mission.intervals:
            out.append(OutputMeasure("EA", "availability", "", 1))
        return tuple(out)

    @property
    def runs_made(self) -> int:
        """Behavioural runs made (not found in the cache) so far."""
        return self.problem.runs_made

    @property
    def evaluations(self) -> int:
        """Behavioural runs the designs asked for so far needed (cached or not)."""
        return self.problem.ledger.n_jobs

    # ---------------------------------------------------------------- runs
    def close(self) -> None:
        """Close the executor this object opened (an Executor passed in stays open)."""
        self._opened.close()

    def _evaluate(self, points: Sequence[tuple[float, ...]]) -> list:
        """The evaluations of designs (values), the ones not yet held flown in one batch."""
        return self.problem.evaluate(points, lambda n: f"openmdao: {n} design(s)")

    def _solve(self, rates: tuple[float, ...]) -> Solved:
        """The chain at ``rates`` (in :attr:`rates`' order), solved."""
        return self.problem.at_rates({r.mode: x for r, x in zip(self.rates, rates)})

    # ---------------------------------------------------------------- measures
    def _assess(self, ev, solved: Solved):
        return self.problem.assess(ev, solved, metrics=list(self.metric_units))

    def measures(self, x: Sequence[float], rates: Sequence[float] = ()) -> dict[str, np.ndarray]:
        """Every output at design ``x`` (variables' order) and ``rates`` (``self.rates``' order).

        Returns
        -------
        dict of str to ndarray
            By output name (:attr:`outputs`), each of its size.
        """
        x, r = self._keys(x, rates)
        (ev,) = self._evaluate([x])
        return self.problem.outputs(self._assess(ev, self._solve(r)), ev, self.outputs)

    def _keys(self, x, rates) -> tuple[tuple[float, ...], tuple[float, ...]]:
        x = tuple(float(v) for v in np.ravel(x))
        r = tuple(float(v) for v in np.ravel(rates)) if len(self.rates) else ()
        if len(x) != len(self.variables) or len(r) != len(self.rates):
            raise MarkovsysError(f"expected {len(self.variables)} design value(s) and "
                                 f"{len(self.rates)} rate(s), got {len(x)} and {len(r)}")
        return x, r

    # ---------------------------------------------------------------- derivatives
    def steps(self, x: Sequence[float]) -> np.ndarray:
        """The forward-difference step of every design variable at ``x``: ``fd_step``
        times the value (``fd_step`` at 0), negative where the step would leave the
        model's declared valid range at its top."""
        h = np.array([self.fd_step * (abs(v) if v != 0 else 1.0) for v in x])
        for i, v in enumerate(self.variables):
            if v.valid_high is not None and x[i] + h[i] > v.valid_high:
                h[i] = -h[i]
        return h

    def partials(self, x: Sequence[float], rates: Sequence[float] = ()
                 ) -> dict[tuple[str, str], np.ndarray]:
        """The derivative of every output with respect to every input.

        Forward differences over the design variables (the design and its steps are one
        batch of runs, :meth:`steps`); exact derivatives over the rates.

        Returns
        -------
        dict of (output name, input name) to ndarray, shape (output size, 1)
        """
        x, r = self._keys(x, rates)
        h = self.steps(x)
        solved = self._solve(r)
        evs = self._evaluate([tuple(p) for p in stencil(x, h)])
        assessed = [self._assess(ev, solved) for ev in evs]
        vectors = [self.problem.outputs(a, ev, self.outputs) for a, ev in zip(assessed, evs)]
        out = {}
        for o in self.outputs:
            d = forward_differences(vectors[0][o.name], [f[o.name] for f in vectors[1:]], h)
            for i, v in enumerate(self.variables):
                out[o.name, v.name] = d[:, i][:, None]
        if self.rates:
            rows = self.problem.rate_partials(evs[0], assessed[0], solved,
                                              [rate.mode for rate in self.rates], self.outputs)
            for rate, row in zip(self.rates, rows):
                out.update({(name, rate.name): d[:, None] for name, d in row.items()})
        return out


# -------------------------------------------------------------------- the component
def _component_class():
    """Define :class:`MarkovsysComponent` on OpenMDAO's ``ExplicitComponent`` (the first use
    imports OpenMDAO)."""
    om = _openmdao().api

    class MarkovsysComponent(om.ExplicitComponent):  # type: ignore[name-defined]
        """A markovsys spec as an OpenMDAO ``ExplicitComponent`` (see :mod:`markovsys.openmdao`).

        Options (keyword arguments) are those of :class:`DesignMeasures`: ``spec``,
        ``variables``, ``periods``, ``rates``, ``execution``, ``fd_step``. After ``setup``,
        ``component.measures`` is the :class:`DesignMeasures` (its ``runs_made``,
        ``evaluations``, ``variables`` with their ranges).
        """

        def initialize(self):
            declare = self.options.declare
            declare("spec", recordable=False, desc="the spec (a path or a Spec)")
            declare("variables", default=None, allow_none=True,
                    desc="design variables (default: optimize, study, or the model's)")
            declare("periods", default=None, allow_none=True,
                    desc="times of p(T) (default: mission.times)")
            declare("rates", default=(), desc="mode keys whose failure rates are inputs")
            declare("execution", default=None, allow_none=True, recordable=False,
                    desc="an Execution, an executor name or an Executor (default: worker "
                         "processes and the spec's cache)")
            declare("fd_step", default=FD_STEP, desc="relative step of the design variables")
            self.measures: DesignMeasures | None = None

        def setup(self):
            if self.measures is not None:
                self.measures.close()
            o = self.options
            self.measures = m = DesignMeasures(
                o["spec"], o["variables"], o["periods"], o["rates"],
                execution=o["execution"], fd_step=o["fd_step"])
            for v in m.variables + m.rates:
                self.add_input(v.name, v.value, units=openmdao_units(v.unit), desc=v.unit)
            for out in m.outputs:
                desc = "EA over mission.intervals" if out.kind == "availability" else \
                    f"{out.kind} at the periods {list(m.periods)}"
                self.add_output(out.name, np.zeros(out.size), units=openmdao_units(out.unit),
                                desc=desc)
            self.declare_partials("*", "*")

        def _engine(self) -> DesignMeasures:
            if self.measures is None:
                raise MarkovsysError("MarkovsysComponent: setup() has not run")
            return self.measures

        def _point(self, inputs):
            m = self._engine()
            return ([float(inputs[v.name][0]) for v in m.variables],
                    [float(inputs[r.name][0]) for r in m.rates])

        def compute(self, inputs, outputs):
            for name, value in self._engine().measures(*self._point(inputs)).items():
                outputs[name] = value

        def compute_partials(self, inputs, partials):
            for key, value in self._engine().partials(*self._point(inputs)).items():
                partials[key] = value

        def cleanup(self):
            super().cleanup()
            if self.measures is not None:
                self.measures.close()

    MarkovsysComponent.__qualname__ = "MarkovsysComponent"
    MarkovsysComponent.__module__ = __name__
    return MarkovsysComponent


def __getattr__(name: str) -> Any:
    # PEP 562: OpenMDAO is imported on the first use of the component, not with markovsys
    if name == "MarkovsysComponent":
        cls = _component_class()
        globals()[name] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
