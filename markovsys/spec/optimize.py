"""The ``optimize:`` section of a spec: its typed records and the checks a schema cannot make.

The JSON Schema (``$defs/optimize``) checks the keys and types. What refers to the
rest of the spec is checked here, while the spec is loaded
(:func:`markovsys.spec.spec_from_mapping` calls :func:`optimize_from_mapping`):

* a variable named in a list is one of ``study.variables`` (its ``low..high`` is the
  range, its baseline the starting point); a variable given as a mapping has finite
  ``low < high`` and, if given, ``low <= baseline <= high``; without a baseline it
  takes ``behavior.design``'s value, else (at run time) the model's default;
* the objective and each constraint name exactly one measure: ``expected`` (a metric,
  with ``period``), ``class`` (one of the spec's classes, with ``period``), ``nominal``
  (a metric) or ``availability`` (the spec needs ``mission.intervals``);
* each constraint has exactly one of ``at_most`` and ``at_least``: a number,
  ``baseline`` or ``F * baseline``.

Every error is a :class:`~markovsys.errors.SpecError` naming file, line, column and key
path. :mod:`markovsys.workflows.optimize` runs the optimisation.

Examples
--------
>>> import markovsys as ms
>>> spec = ms.loads_spec('''
... markovsys: 1
... name: s
... components: [{name: a, modes: [{name: failed, rate: 0.01}]}]
... behavior: {model: table, options: {default: {g: 1}}}
... classes: [{name: loss, when: {metric: g, below: 1}}, {name: ok}]
... optimize:
...   variables: {x: {low: 0, high: 2, baseline: 1}}
...   objective: {maximize: expected, metric: g, period: 10}
...   constraints: [{class: loss, period: 10, at_most: 0.5 * baseline}]
... ''')
>>> spec.optimize.objective
Measure(kind='expected', name='g', period=10.0)
>>> c = spec.optimize.constraints[0]
>>> c.measure.kind, c.sense, c.factor, c.bound(0.02)
('class', 'at_most', 0.5, 0.01)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

from ..suggest import did_you_mean
from .study import DesignVariable, SectionContext

__all__ = ["MEASURES", "FEASIBILITY_TOLERANCE", "Measure", "Constraint", "OptimizeConfig", "optimize_from_mapping"]

#: The measures of a design an objective or a constraint can name.
MEASURES = ("expected", "class", "nominal", "availability")

#: A constraint holds within this fraction of its bound (:meth:`Constraint.holds`): a design
#: is rounded to 12 significant digits for its cache key, which can move a point an
#: optimiser put on an active constraint by about 1e-12 of it.
FEASIBILITY_TOLERANCE = 1e-9

_RELATIVE = re.compile(r"^\s*(?:(?P<f>[0-9.eE+-]+)\s*\*\s*)?baseline\s*$")


@dataclass(frozen=True)
class Measure:
    """One measure of a design.

    Attributes
    ----------
    kind : {"expected", "class", "nominal", "availability"}
        EG of a metric (eq. 2 of [Agte2010]_), a class probability, a metric of the
        nominal state, or EA (eq. 1).
    name : str or None
        The metric (``expected``, ``nominal``) or the class (``class``).
    period : float or None
        The time of the probabilities (``expected``, ``class``), in the spec's time unit.
    """

    kind: str
    name: str | None = None
    period: float | None = None

    @property
    def title(self) -> str:
        """For tables: ``EG of ps_ft_min at 20000``, ``P(system_loss) at 20000``, ``nominal
        ps_ft_min``, ``EA``.

        >>> Measure("class", "system_loss", 20000.0).title
        'P(system_loss) at 20000'
        """
        if self.kind == "expected":
            return f"EG of {self.name} at {self.period:g}"
        if self.kind == "class":
            return f"P({self.name}) at {self.period:g}"
        if self.kind == "nominal":
            return f"nominal {self.name}"
        return "EA"


@dataclass(frozen=True)
class Constraint:
    """``measure <= bound`` (``at_most``) or ``measure >= bound`` (``at_least``).

    Attributes
    ----------
    measure : Measure
    sense : {"at_most", "at_least"}
    value : float or None
        The bound as a number (``None``: relative to the baseline).
    factor : float or None
        For ``F * baseline``: the bound is ``F`` times the baseline design's measure.
    """

    measure: Measure
    sense: str
    value: float | None = None
    factor: float | None = None

    def bound(self, baseline: float) -> float:
        """The bound, given the measure at the baseline design."""
        if self.factor is not None:
            return self.factor * baseline
        return math.nan if self.value is None else float(self.value)

    def margin(self, value: float, bound: float) -> float:
        """``>= 0`` when the constraint holds (``nan`` counts as violated).

        >>> Constraint(Measure("nominal", "g"), "at_least", 2.0).margin(2.5, 2.0)
        0.5
        """
        if math.isnan(value):
            return -math.inf
        return bound - value if self.sense == "at_most" else value - bound

    def holds(self, value: float, bound: float) -> bool:
        """Whether the constraint holds for ``value``, within :data:`FEASIBILITY_TOLERANCE`
        of ``bound``.

        >>> c = Constraint(Measure("nominal", "h"), "at_most", 2.0)
        >>> c.holds(2.0 + 1e-12, 2.0), c.holds(2.001, 2.0), c.holds(float("nan"), 2.0)
        (True, False, False)
        """
        return self.margin(value, bound) >= -FEASIBILITY_TOLERANCE * abs(bound)

    @property
    def title(self) -> str:
        """``P(system_loss) at 20000 <= baseline``."""
        op = "<=" if self.sense == "at_most" else ">="
        rhs = f"{self.value:g}" if self.factor is None else (
            "baseline" if self.factor == 1 else f"{self.factor:g} x baseline")
        return f"{self.measure.title} {op} {rhs}"


@dataclass(frozen=True)
class OptimizeConfig:
    """The validated ``optimize:`` section (``Spec.optimize``).

    Attributes
    ----------
    variables : tuple of DesignVariable
        ``baseline`` is ``nan`` where the model's default is to be used.
    objective : Measure
    maximize : bool
    constraints : tuple of Constraint
    method : {"surrogate", "direct"}
    budget_evaluations : int
        Behavioural runs at most (cached ones count).
    probabilities : {"end", "average"}
    tolerance : float
        Relative objective change (to ``|baseline objective|``) that confirms an optimum.
    surrogate : {"rbf", "gp"}
    doe_samples : int or None
        Latin hypercube designs of the first round (``None``: ``d + 1``).
    doe_corners : {"axial", "box", "none"}
    seed : int
    algorithm : {"slsqp", "cobyqa", "cobyla"}
        Of ``method: direct``.
    step : float
        Forward-difference step of ``direct``, as a fraction of each range.
    variable_paths : tuple of str
        Where each variable is in the spec (for errors found later).
    """

    variables: tuple[DesignVariable, ...]
    objective: Measure
    maximize: bool
    constraints: tuple[Constraint, ...] = ()
    method: str = "surrogate"
    budget_evaluations: int = 400
    probabilities: str = "end"
    tolerance: float = 1e-3
    surrogate: str = "rbf"
    doe_samples: int | None = None
    doe_corners: str = "axial"
    seed: int = 0
    algorithm: str = "slsqp"
    step: float = 0.01
    variable_paths: tuple[str, ...] = ()

    @property
    def measures(self) -> tuple[Measure, ...]:
        """The objective, then every constraint's measure."""
        return (self.objective,) + tuple(c.measure for c in self.constraints)

    @property
    def periods(self) -> tuple[float, ...]:
        """The distinct periods the measures need, sorted."""
        return tuple(sorted({m.period for m in self.measures if m.period is not None}))


def optimize_from_mapping(raw: Mapping[str, Any], spec: SectionContext) -> OptimizeConfig:
    """Build the :class:`OptimizeConfig` of a schema-valid ``optimize:`` mapping.

    ``spec`` holds what the section needs of the rest of the spec
    (:meth:`markovsys.spec.Spec.section_context`, with ``study.variables``).

    Raises
    ------
    SpecError
        At the file, line and key path of the first value that breaks a rule of the
        module notes.
    """
    variables = _variables(spec, raw["variables"])
    sense = "maximize" if "maximize" in raw["objective"] else "minimize"
    objective = _objective(spec, raw["objective"])
    constraints = tuple(_constraint(spec, c, f"optimize.constraints[{i}]")
                        for i, c in enumerate(raw.get("constraints") or ()))
    doe, direct = raw.get("doe") or {}, raw.get("direct") or {}
    return OptimizeConfig(
        variables, objective, sense == "maximize", constraints, raw.get("method", "surrogate"),
        int((raw.get("budget") or {}).get("evaluations", 400)), raw.get("probabilities", "end"),
        float(raw.get("tolerance", 1e-3)), raw.get("surrogate", "rbf"), doe.get("samples"),
        doe.get("corners", "axial"), int(doe.get("seed", 0)), direct.get("algorithm", "slsqp"),
        float(direct.get("step", 0.01)),
        tuple(f"optimize.variables[{i}]" if isinstance(raw["variables"], list) else
              f"optimize.variables.{v.name}" for i, v in enumerate(variables)))


def _finite(spec: SectionContext, path: str, value: Any) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise spec.error(path, f"expected a finite number, got {value!r}")
    return v


def _variables(spec: SectionContext, raw: Any) -> tuple[DesignVariable, ...]:
    study = {v.name: v for v in spec.study_variables}
    if isinstance(raw, list):
        out: list[DesignVariable] = []
        for i, name in enumerate(raw):
            if name not in study:
                known = ", ".join(study) or "none (the spec has no study.variables)"
                raise spec.error(f"optimize.variables[{i}]",
                                 f"{name!r} is not a variable of study.variables"
                                 f"{did_you_mean(name, study)}; give its range as "
                                 f"{{{name}: {{low, high}}}} or choose one of: {known}")
            if name in (v.name for v in out):
                raise spec.error(f"optimize.variables[{i}]", f"{name!r} is listed twice")
            out.append(study[name])
        return tuple(out)
    design = spec.design
    mapped: list[DesignVariable] = []
    for name, v in raw.items():
        path = f"optimize.variables.{name}"
        lo, hi = (_finite(spec, f"{path}.{k}", v[k]) for k in ("low", "high"))
        if not lo < hi:
            raise spec.error(f"{path}.high", f"high ({hi:g}) must be greater than low ({lo:g})")
        base = v.get("baseline", study[name].baseline if name in study else design.get(name))
        where = f"{path}.baseline" if "baseline" in v else path
        base = math.nan if base is None else _finite(spec, where, base)
        if not math.isnan(base) and not lo <= base <= hi:
            raise spec.error(where, f"the baseline ({base:g}) must lie between low ({lo:g}) "
                                    f"and high ({hi:g})")
        mapped.append(DesignVariable(name, lo, base, hi, v.get("label", "")))
    return tuple(mapped)


def _objective(spec: SectionContext, raw: Any) -> Measure:
    path = "optimize.objective"
    key = "maximize" if "maximize" in raw else "minimize"
    if ("maximize" in raw) == ("minimize" in raw):
        raise spec.error(path, "give exactly one of 'maximize' and 'minimize'")
    what = raw[key]
    if isinstance(what, Mapping):
        extra = sorted(set(raw) - {key})
        if extra:
            raise spec.error(f"{path}.{extra[0]}", f"with {key}: {{...}} the measure is in the "
                                                   f"mapping; remove {extra[0]!r}")
        return _measure(spec, what, f"{path}.{key}")
    if what not in MEASURES:
        raise spec.error(f"{path}.{key}", f"{what!r} is not a measure"
                                          f"{did_you_mean(str(what), MEASURES)}; choose one of "
                                          f"{', '.join(MEASURES)}")
    mapping = {what: True if what == "availability" else raw.get("class" if what == "class"
                                                               else "metric")}
    if what in ("expected", "nominal", "class") and mapping[what] is None:
        needs = "class" if what == "class" else "metric"
        raise spec.error(path, f"{key}: {what} needs '{needs}'")
    if "period" in raw:
        mapping["period"] = raw["period"]
    return _measure(spec, mapping, path)


def _measure(spec: SectionContext, raw: Any, path: str) -> Measure:
    kinds = [k for k in MEASURES if k in raw]
    if len(kinds) != 1:
        raise spec.error(path, f"name exactly one measure of {', '.join(MEASURES)}; got "
                               f"{', '.join(kinds) or 'none'}")
    kind = kinds[0]
    period = raw.get("period")
    if kind in ("expected", "class"):
        if period is None:
            raise spec.error(path, f"a '{kind}' measure needs 'period' (in {spec.time_unit})")
        period = _finite(spec, f"{path}.period", period)
    elif period is not None:
        raise spec.error(f"{path}.period", f"a '{kind}' measure has no period; remove it")
    name = None if kind == "availability" else raw[kind]
    if kind == "class":
        name = str(name)
        names = list(spec.classes)
        if name not in names:
            raise spec.error(f"{path}.class" if "class" in raw else path,
                             f"no class {name!r}{did_you_mean(name, names)}; classes: "
                             f"{', '.join(names) or 'none (add classes:)'}")
    if kind == "availability" and not spec.has_intervals:
        raise spec.error(path, "EA needs mission.intervals; the spec has none")
    return Measure(kind, name, period)


def _constraint(spec: SectionContext, raw: Any, path: str) -> Constraint:
    senses = [k for k in ("at_most", "at_least") if k in raw]
    if len(senses) != 1:
        raise spec.error(path, "give exactly one of 'at_most' and 'at_least'")
    sense = senses[0]
    measure = _measure(spec, {k: v for k, v in raw.items() if k != sense}, path)
    value = raw[sense]
    if isinstance(value, str):
        m = _RELATIVE.match(value)
        try:
            factor = math.nan if m is None else 1.0 if m.group("f") is None else float(
                m.group("f"))
        except ValueError:
            factor = math.nan
        if not math.isfinite(factor):
            raise spec.error(f"{path}.{sense}", f"expected a number, 'baseline' or 'F * "
                                                f"baseline', got {value!r}")
        return Constraint(measure, sense, None, factor)
    return Constraint(measure, sense, _finite(spec, f"{path}.{sense}", value))
