"""What a behavioural model declares about itself, and the checks that hold a spec to it.

A model may declare, as optional attributes (see :mod:`markovsys.evaluation.plugins`):

``modes : mapping of str to str``
    The failure modes it understands (``component.mode``, and
    ``component.inoperative`` for a component that ``requires`` another), each
    with its meaning; its ``reacts_to`` defaults to these keys. ``reacts_to``
    alone declares the keys without meanings.
``accepts_any_mode : bool``
    ``True`` when modes outside ``modes``/``reacts_to`` are deliberately
    ignored (the model does not care about them). Without it, a spec mode the
    model would silently drop is an error: a misspelt mode would otherwise be
    flown as the nominal state.
``metrics : mapping of str to ModelMetric``
    The metrics it returns, with units and, where known, bounds. A model whose
    metrics depend on its options defines ``metrics_for(self, options)`` instead.
``design_variables : mapping of str to ModelVariable``
    Its design variables, with units, defaults and valid ranges. The cache key
    uses the design with these defaults filled in, so a design that spells out
    a default value shares its results with one that leaves it out.

:func:`check_contract` holds a spec to what its model declares, before any
evaluation: every spec mode is understood, every metric that ``classes``,
``mission.intervals`` and ``study`` name is returned, every design variable
of ``behavior.design`` and ``study.variables`` exists and lies in its range.
Each violation is a :class:`~markovsys.errors.SpecError` at the file, line
and key that names it.

Examples
--------
>>> contract = model_contract(type("M", (), {"name": "m", "reacts_to": ("a.x",)})())
>>> contract.understood_modes, contract.metrics is None
(('a.x',), True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

from ..labels import inoperative_key
from ..spec.uses import check_named_metrics
from ..suggest import did_you_mean

if TYPE_CHECKING:
    from ..spec.load import Spec

__all__ = ["ModelMetric", "ModelVariable", "Contract", "model_contract", "check_contract",
           "full_design", "reacting_modes"]


@dataclass(frozen=True)
class ModelMetric:
    """A metric a model returns.

    Attributes
    ----------
    unit : str
        E.g. ``"ft/min"`` (``""`` for a dimensionless metric).
    low, high : float or None
        Bounds every value lies within, where known.
    description : str
    """

    unit: str = ""
    low: float | None = None
    high: float | None = None
    description: str = ""


@dataclass(frozen=True)
class ModelVariable:
    """A design variable a model reads.

    Attributes
    ----------
    default : float
        The value when the design does not give one.
    unit : str
    low, high : float or None
        The valid range (inclusive), where there is one.
    description : str
    """

    default: float
    unit: str = ""
    low: float | None = None
    high: float | None = None
    description: str = ""

    def admits(self, value: float) -> bool:
        """Whether ``value`` is a finite number in the valid range."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        v = float(value)
        return (math.isfinite(v) and (self.low is None or v >= self.low)
                and (self.high is None or v <= self.high))

    def range_text(self) -> str:
        """``[low, high] unit`` as text."""
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return f"[{lo}, {hi}]" + (f" {self.unit}" if self.unit else "")


@dataclass(frozen=True)
class Contract:
    """What a model declares (``None``: not declared, not checked).

    Attributes
    ----------
    modes : mapping of str to str or None
        Understood mode keys and their meanings (empty meanings for ``reacts_to``).
    accepts_any_mode : bool
    metrics : mapping of str to ModelMetric or None
    design_variables : mapping of str to ModelVariable or None
    """

    modes: Mapping[str, str] | None
    accepts_any_mode: bool
    metrics: Mapping[str, ModelMetric] | None
    design_variables: Mapping[str, ModelVariable] | None

    @property
    def understood_modes(self) -> tuple[str, ...] | None:
        """The understood mode keys, sorted (``None``: every mode)."""
        return None if self.modes is None else tuple(sorted(self.modes))


def model_contract(model: Any, options: Mapping[str, Any] | None = None) -> Contract:
    """The contract a model declares (its optional attributes, see the module notes)."""
    modes = getattr(model, "modes", None)
    if getattr(model, "reacts_to", None) is not None:
        modes = {**{k: "" for k in model.reacts_to}, **(modes or {})}
    metrics_for = getattr(model, "metrics_for", None)
    metrics = metrics_for(dict(options or {})) if callable(metrics_for) else getattr(
        model, "metrics", None)
    if metrics is not None and not isinstance(metrics, Mapping):
        metrics = {name: ModelMetric() for name in metrics}
    return Contract(None if modes is None else dict(modes),
                    bool(getattr(model, "accepts_any_mode", False)),
                    None if metrics is None else dict(metrics),
                    getattr(model, "design_variables", None))


def reacting_modes(model: Any) -> tuple[str, ...] | None:
    """The modes a model's evaluations depend on: ``reacts_to``, else the keys of its
    declared ``modes``, else ``None`` (every mode)."""
    reacts_to = getattr(model, "reacts_to", None)
    if reacts_to is not None:
        return tuple(reacts_to)
    modes = getattr(model, "modes", None)
    return None if modes is None else tuple(modes)


def full_design(model: Any, design: Mapping[str, Any]) -> dict[str, Any]:
    """``design`` with the model's declared defaults filled in (unchanged without any)."""
    declared = getattr(model, "design_variables", None)
    if not declared:
        return dict(design)
    out = {name: v.default for name, v in declared.items()}
    out.update(design)
    return out


def _check_modes(model, contract: Contract, spec) -> None:
    understood = contract.understood_modes
    if understood is None or contract.accepts_any_mode:
        return
    for i, comp in enumerate(spec.components):
        if getattr(comp, "requires", ()) and inoperative_key(comp.name) not in understood:
            raise spec.error(
                f"components[{i}].requires",
                f"the behavioural model {model.name!r} does not understand "
                f"{inoperative_key(comp.name)!r}, so it would fly the states in which "
                f"{comp.name} is inoperative as if it worked; it understands: "
                f"{', '.join(understood) or 'no modes'}")
        for j, mode in enumerate(comp.modes):
            if mode.key not in understood:
                raise spec.error(
                    f"components[{i}].modes[{j}].name",
                    f"the behavioural model {model.name!r} does not understand the mode "
                    f"{mode.key!r}{did_you_mean(mode.key, understood)}, so it would fly that "
                    f"state as if nothing had failed; it understands: "
                    f"{', '.join(understood) or 'no modes'}")


def _check_metrics(model, contract: Contract, spec) -> None:
    if contract.metrics is not None:
        check_named_metrics(spec, contract.metrics, model.name)


def _check_variables(model, contract: Contract, spec) -> None:
    declared = contract.design_variables
    if declared is None:
        return
    names = ", ".join(sorted(declared))
    b = spec.behavior
    for name, value in (b.design if b is not None else {}).items():
        if name not in declared:
            raise spec.error(f"behavior.design.{name}", f"the behavioural model {model.name!r} "
                                                        f"has no design variable {name!r}"
                                                        f"{did_you_mean(name, declared)}; it "
                                                        f"has: {names}")
        if not declared[name].admits(value):
            raise spec.error(f"behavior.design.{name}", f"{name} = {value!r} is outside its valid "
                                                        f"range {declared[name].range_text()}")
    study = spec.study
    for v in (study.variables if study is not None else ()):
        if v.name not in declared:
            raise spec.error(f"study.variables.{v.name}", f"the behavioural model "
                                                          f"{model.name!r} has no design variable "
                                                          f"{v.name!r}"
                                                          f"{did_you_mean(v.name, declared)}; it "
                                                          f"has: {names}")
        for level in ("low", "baseline", "high"):
            value = getattr(v, level)
            if not declared[v.name].admits(value):
                raise spec.error(f"study.variables.{v.name}.{level}",
                                 f"{v.name} = {value!r} is outside its valid range "
                                 f"{declared[v.name].range_text()}")


def check_contract(model: Any, spec: Spec, options: Mapping[str, Any] | None = None) -> Contract:
    """Hold ``spec`` to what its model declares, before any evaluation.

    Parameters
    ----------
    model : BehaviorModel
    spec : Spec
    options : mapping, optional
        The options the model will run with (default ``behavior.options``): a model's
        metrics may depend on them (``metrics_for``).

    Returns
    -------
    Contract

    Raises
    ------
    SpecError
        At the first mode, metric or design variable the model does not declare,
        or a design value outside its declared range.
    """
    b = spec.behavior
    if options is None:
        options = b.options if b is not None else {}
    contract = model_contract(model, options)
    _check_modes(model, contract, spec)
    _check_metrics(model, contract, spec)
    _check_variables(model, contract, spec)
    return contract
