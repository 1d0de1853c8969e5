"""The behavioural model a spec names, and the check of its inputs before any evaluation.

:func:`spec_model` loads the model of ``behavior.model`` (a :class:`ModelSpecError`
at that key when it cannot be loaded); :func:`model_ref` makes the
:class:`~markovsys.evaluation.plugins.ModelRef` by which workers load it again;
:func:`check_inputs` has the model check its options and every design
(``check_options``, ``check_design``) and holds it to the spec's contract, so a
bad input is a :class:`~markovsys.errors.SpecError` naming its key before a job
runs. :mod:`markovsys.evaluation.runner` re-exports the three.
"""

from __future__ import annotations

import inspect
import os
import re
import sys
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from ..errors import BehaviorError, ModelSpecError
from ..labels import inoperative_key
from .contract import check_contract, full_design
from .plugins import BehaviorModel, ModelRef, check_model, load_model

if TYPE_CHECKING:
    from ..spec.load import Spec

__all__ = ["model_ref", "spec_model", "check_inputs"]


def model_ref(name_or_model: str | BehaviorModel,
              spec: Spec | None = None) -> tuple[BehaviorModel, ModelRef]:
    """Load a model and make the :class:`ModelRef` by which workers load it again.

    Parameters
    ----------
    name_or_model : str or model object
        A name as in ``behavior.model``, or a model object whose class is
        importable (``module:Class``; workers instantiate the class anew).
    spec : Spec, optional
        Its folder is searched first for a ``module:attr`` model.

    Raises
    ------
    BehaviorError
        If the model cannot be loaded, or an object's class cannot be
        re-imported by a worker.
    """
    search: tuple[str, ...] = ()
    if spec is not None and spec.source and os.path.isfile(spec.source):
        search = (os.path.dirname(os.path.abspath(spec.source)),)
    extra = tuple(os.path.abspath(p) for p in sys.path if p and os.path.isdir(p))
    if isinstance(name_or_model, str):
        model = load_model(name_or_model, search_path=search)
        return model, ModelRef(name_or_model, search, extra)
    model = check_model(name_or_model)
    cls = model if isinstance(model, type) else type(model)
    if cls.__module__ in ("__main__", "builtins") or "<locals>" in cls.__qualname__:
        raise BehaviorError(f"behavioural model {model.name!r}: its class "
                            f"{cls.__module__}.{cls.__qualname__} cannot be imported by worker "
                            "processes; define it in a module and name it 'module:attr'")
    return model, ModelRef(f"{cls.__module__}:{cls.__qualname__}", search, extra)


def spec_model(spec: Spec) -> tuple[BehaviorModel, ModelRef]:
    """The model named by ``spec.behavior.model`` (see :func:`model_ref`), with the spec
    held to the model's contract (:func:`~markovsys.evaluation.contract.check_contract`:
    modes, metrics, design variables) and its options and design checked by the model
    (:func:`check_inputs`).

    Raises
    ------
    ModelSpecError
        If it cannot be loaded; the error points at ``behavior.model`` in the spec.
    SpecError
        If the spec has no ``behavior`` section, names a mode, metric or design
        variable the model does not declare, or the model rejects the options or
        the design.
    """
    model, ref = _load_spec_model(spec)
    check_inputs(model, spec)
    return model, ref


def _load_spec_model(spec) -> tuple[BehaviorModel, ModelRef]:
    """The model of ``behavior.model``, loaded but not yet checked."""
    if spec.behavior is None:
        raise spec.error("behavior", "evaluating states needs a 'behavior' section naming "
                                     "the model")
    try:
        return model_ref(spec.behavior.model, spec)
    except BehaviorError as exc:
        line, column = spec.locate("behavior.model")
        raise ModelSpecError(str(exc), file=spec.source, line=line, column=column,
                             key_path="behavior.model") from None


def _named_key(exc: Exception, names, prefix: str, default: str) -> str:
    """``prefix.NAME`` for the first of ``names`` that the message quotes (else names as a
    word), or ``default``."""
    text = str(exc)
    names = [str(n) for n in names]
    for name in names:
        if repr(name) in text or f"'{name}'" in text:
            return f"{prefix}.{name}"
    for name in names:
        if re.search(rf"(?<![\w.]){re.escape(name)}(?![\w])", text):
            return f"{prefix}.{name}"
    return default


def _design_key(exc: Exception, spec, design: Mapping[str, Any]) -> str:
    """Where a rejected design variable is set in the spec: the study variable that changes
    it, else ``behavior.design``."""
    study = getattr(spec, "study", None)
    variables = [v.name for v in getattr(study, "variables", ())] if study is not None else []
    key = _named_key(exc, [n for n in design if n in variables], "study.variables", "")
    return key or _named_key(exc, design, "behavior.design", "behavior.design")


def _call_check_options(check, options, spec) -> None:
    modes = {m.key: c.count for c in spec.components for m in c.modes}
    modes.update({inoperative_key(c.name): c.count for c in spec.components
                  if getattr(c, "requires", ())})
    try:
        positional = [p for p in inspect.signature(check).parameters.values()
                      if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
        takes_modes = len(positional) >= 2 or any(
            p.kind == p.VAR_POSITIONAL for p in inspect.signature(check).parameters.values())
    except (TypeError, ValueError):
        takes_modes = False
    if takes_modes:
        check(options, modes)
    else:
        check(options)


def check_inputs(model: BehaviorModel, spec: Spec, options: Mapping[str, Any] | None = None,
                 designs: Sequence[Mapping[str, Any]] | None = None,
                 options_key: str = "behavior.options") -> None:
    """Hold the spec to the model, and let the model reject bad options or designs, before
    any job runs: the model's ``check_options``, then its contract
    (:func:`~markovsys.evaluation.contract.check_contract`: modes, metrics, design
    variables), then its ``check_design`` on every design with its defaults filled in.

    A model may define ``check_options(self, options[, modes])`` (``modes`` maps
    each mode key of the spec, and ``component.inoperative`` of each component
    with ``requires``, to its unit count) and ``check_design(self, design)``,
    each raising on input it cannot evaluate (an unknown name, a value out of
    range). An exception with a ``key`` attribute names the offending option
    (relative to ``options``, e.g. ``states.a.failed``). They are called once per
    options mapping and once per design, and their message becomes a :class:`~markovsys.errors.SpecError` at the key of
    the spec that set the value (``behavior.options``, ``behavior.design`` or
    ``study.variables``), so a typo is reported once, with its line, instead of
    failing every state in the workers.

    Parameters
    ----------
    model : BehaviorModel
    spec : Spec
    options : mapping, optional
        Default: ``behavior.options``.
    designs : sequence of mapping, optional
        Default: ``[behavior.design]``.
    options_key : str
        Where ``options`` come from, for the error (``study.plots.series.options`` for
        the series runs of a study).

    Raises
    ------
    SpecError
    """
    b = spec.behavior
    options = dict(b.options if b is not None else {}) if options is None else dict(options)
    designs = [dict(b.design if b is not None else {})] if designs is None else designs
    check = getattr(model, "check_options", None)
    if check is not None:
        try:
            _call_check_options(check, options, spec)
        except Exception as exc:  # any error of the model's own check is an options error
            key = getattr(exc, "key", None)
            if key:  # the model says which option, relative to options
                raise spec.error(f"{options_key}.{key}", str(exc)) from None
            raise spec.error(_named_key(exc, options, options_key, options_key),
                             f"model {model.name!r} rejects the options: {exc}") from None
    check_contract(model, spec, options)
    check = getattr(model, "check_design", None)
    if check is None:
        return
    for design in designs:
        try:
            check(full_design(model, design))
        except Exception as exc:  # any error of the model's own check is a design error
            raise spec.error(_design_key(exc, spec, design),
                             f"model {model.name!r} rejects the design: {exc}") from None
