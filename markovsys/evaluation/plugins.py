"""The behavioural-model protocol and the registry that finds models by name.

A behavioural model is run once per Markov state (and design) and returns the
state's performance metrics G_k [Agte2010]_. markovsys knows nothing about the
physics; any object that follows the protocol below can be plugged in.

The protocol
------------
A model is an object -- or a class that is instantiated with no arguments --
with these attributes:

``name : str``
    The model's name (part of every cache key).
``version : str``
    The model's version (part of every cache key). Change it whenever the
    model's results change, so that cached results are not reused.
``reacts_to : tuple of str or None`` (optional, default ``None``)
    The mode keys (``component.mode``) the model reacts to; ``None`` means
    all. Failed modes outside ``reacts_to`` are dropped before evaluation, so
    states that differ only in other modes share one evaluation.
``evaluate(self, failed_modes, design, options)``
    ``failed_modes`` maps mode key to the number of failed units (only modes
    with at least one failed unit, filtered by ``reacts_to``; ``{}`` is the
    nominal state), and ``component.inoperative`` to the number of working
    units of a component made inoperative because a component it ``requires``
    is down (the effective view; a model that understands it declares it in
    ``modes``); ``design`` is the spec's ``behavior.design`` mapping of
    design variables; ``options`` is the spec's ``behavior.options``. It
    returns a mapping of metric name to a finite float, or an
    :class:`Evaluation`: metrics plus optional time series for plots and an
    optional ``note``, a short plain-text explanation of the run (the
    mechanism of a loss: "divergent Dutch roll: sideslip oscillation grows 2.1x
    per cycle"), at most :data:`NOTE_MAX_CHARS` characters on one line (line
    breaks become spaces). The reports show it beside the state's class. A bad
    note is a protocol error, not a result: it stops the evaluation (the
    results that came before it stay cached), see :func:`normalize_result`.

``check_options(self, options[, modes])`` (optional)
    Raises on options the model cannot use (an unknown key, a bad value);
    ``modes`` maps every mode key of the spec to its unit count, for a model
    whose options name states. An exception with a ``key`` attribute names the
    offending option. Called once per options mapping before any job runs; its
    message is reported at ``behavior.options`` in the spec.
``check_design(self, design)`` (optional)
    Raises on a design the model cannot evaluate (an unknown variable, a value
    out of range). Called once per design before any job runs; its message is
    reported at ``behavior.design`` (or at the ``study.variables`` entry that
    set the value) in the spec.
``describe_design(self, design)`` or ``describe_design(self, design, options)`` (optional)
    The properties of a design that do not depend on the failure state (a
    weight, a stability derivative, an installed capacity): a mapping of
    property name (str) to a finite number (an ``int`` stays an ``int``,
    other numbers become ``float``). ``design`` is the full design, as
    ``evaluate`` receives it: the design with the model's declared defaults
    filled in (:func:`~markovsys.evaluation.contract.full_design`). ``markovsys
    study`` calls it once per design, in the main process, after the
    evaluations, and writes the table to ``design_properties.csv`` and its
    report. Every design must return the same names (their order is that of
    the first design); ``design`` is not a valid name. Anything else, or an
    exception, is a :class:`~markovsys.errors.DesignPropertiesError` naming the
    model and the design (:func:`describe_designs`). A hook that takes
    ``options`` receives ``behavior.options`` (a cache folder, a data source).

The ``truncated`` state is never evaluated. A model that raises, returns a
non-finite metric or runs past the timeout fails that one evaluation only. An
exception that comes from the model's environment rather than from the state (an
``OSError``, ``ImportError`` or ``MemoryError``, raised or wrapped:
:func:`is_environment_error`) fails it with the kind ``environment``, which is not
cached: the next run evaluates the state again.

Finding a model
---------------
``behavior.model`` in a spec is either

* the name of an entry point in the group ``markovsys.behaviors`` (the
  built-in ``table`` model registers there exactly as third parties do), or
* ``module:attr`` (``attr`` may be dotted), imported with the spec's folder
  searched first, so a user's own ``station_model.py`` beside the spec works
  without installing anything.

Loading is lazy: nothing is imported until a model is asked for, and a missing
or broken model raises :class:`~markovsys.errors.BehaviorError` naming it.

Examples
--------
>>> from markovsys.evaluation.plugins import load_model, Evaluation
>>> model = load_model("table")
>>> model.name
'table'
>>> class Doubler:
...     name, version, reacts_to = "doubler", "1", None
...     def evaluate(self, failed_modes, design, options):
...         return {"x": 2.0 * design["x"]}
>>> check_model(Doubler()).evaluate({}, {"x": 1.5}, {})
{'x': 3.0}

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import math
import numbers
import os
import sys
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, Mapping, Protocol, Sequence, cast, runtime_checkable

from ..errors import BehaviorError, DesignPropertiesError, InvalidNote, InvalidResult
from ..suggest import did_you_mean
from .contract import full_design
from .progress import Progress

__all__ = [
    "ENTRY_POINT_GROUP",
    "BehaviorModel",
    "Evaluation",
    "ModelRef",
    "InvalidResult",
    "available_models",
    "load_model",
    "check_model",
    "relevant_modes",
    "normalize_result",
    "NOTE_MAX_CHARS",
    "InvalidNote",
    "normalize_note",
    "DESIGN_COLUMN",
    "DesignProperties",
    "normalize_properties",
    "describe_designs",
    "ENVIRONMENT_ERRORS",
    "is_environment_error",
]

#: Entry-point group in which behavioural models register.
ENTRY_POINT_GROUP = "markovsys.behaviors"


@runtime_checkable
class BehaviorModel(Protocol):
    """What markovsys needs of a behavioural model (see the module docstring)."""

    name: str
    version: str

    def evaluate(self, failed_modes: Mapping[str, int], design: Mapping[str, Any],
                 options: Mapping[str, Any]) -> "Mapping[str, float] | Evaluation":
        """Performance metrics of the system with ``failed_modes`` failed."""


@dataclass(frozen=True)
class Evaluation:
    """The result of one behavioural run.

    Attributes
    ----------
    metrics : mapping of str to float
        Named performance metrics (G_k of [Agte2010]_); names should carry
        their unit, e.g. ``flow_m3_per_h``.
    series : mapping of str to sequence of float, optional
        Time series for plots (e.g. ``{"time_s": [...], "bank_deg": [...]}``).
    note : str, optional
        What the model has to say about this run, in plain text: why the state
        is lost or degraded ("divergent Dutch roll: sideslip oscillation grows
        2.1x per cycle; rudder saturated 64 % of the last 10 s"). One line of at
        most :data:`NOTE_MAX_CHARS` characters (:func:`normalize_note`).
    """

    metrics: Mapping[str, float]
    series: Mapping[str, Sequence[float]] | None = None
    note: str | None = None


@dataclass(frozen=True)
class ModelRef:
    """How a worker process finds the same model again (picklable).

    Attributes
    ----------
    name : str
        ``behavior.model`` as written in the spec.
    search_path : tuple of str
        Folders searched first for ``module:attr`` (the spec's folder).
    extra_path : tuple of str
        Further folders of the loading process's ``sys.path``, appended in a
        worker if missing there.
    """

    name: str
    search_path: tuple[str, ...] = ()
    extra_path: tuple[str, ...] = field(default=(), compare=False)

    def load(self) -> BehaviorModel:
        """Load the model (cached per process)."""
        for p in self.extra_path:
            if p not in sys.path:
                sys.path.append(p)
        return load_model(self.name, search_path=self.search_path)


def available_models() -> dict[str, str]:
    """Registered models: ``{entry point name: "module:attr"}`` (nothing is imported).

    Examples
    --------
    >>> available_models()["table"]
    'markovsys.evaluation.table_model:TableModel'
    """
    return {ep.name: ep.value for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


_LOADED: dict[tuple[str, tuple[str, ...]], BehaviorModel] = {}


def load_model(name: str, *, search_path: Sequence[str] = ()) -> BehaviorModel:
    """Find, import and check the behavioural model called ``name``.

    Parameters
    ----------
    name : str
        An entry point of the group ``markovsys.behaviors``, or ``module:attr``.
    search_path : sequence of str
        Folders searched before ``sys.path`` when importing ``module:attr``
        (typically the spec's folder).

    Returns
    -------
    BehaviorModel
        The model object (a class is instantiated with no arguments). Loaded
        models are cached per process.

    Raises
    ------
    BehaviorError
        If no such model is registered or importable, importing it fails, or
        the object does not follow the protocol; the message names the model.
    """
    if not isinstance(name, str) or not name.strip():
        raise BehaviorError(f"behavior.model must be a model name, got {name!r}")
    key = (name, tuple(os.path.abspath(p) for p in search_path))
    if key in _LOADED:
        return _LOADED[key]
    eps = {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}
    if name in eps:
        ep = eps[name]
        where = f"behavioural model {name!r} (entry point {ep.value!r} in {ENTRY_POINT_GROUP})"
        try:
            obj = ep.load()
        except Exception as exc:  # noqa: BLE001 - any import failure is the plugin's fault
            raise BehaviorError(f"{where} cannot be loaded: {type(exc).__name__}: {exc}") from exc
    elif ":" in name:
        obj = _import_ref(name, key[1])
        where = f"behavioural model {name!r}"
    else:
        known = ", ".join(sorted(eps)) or "none"
        raise BehaviorError(
            f"no behavioural model {name!r}{did_you_mean(name, eps)}: it is neither an entry "
            f"point of the group {ENTRY_POINT_GROUP!r} (registered: {known}) nor a "
            "'module:attr' reference")
    model = check_model(obj, where=where)
    _LOADED[key] = model
    return model


def _forget_shadowed(top: str, search_path: tuple[str, ...]) -> None:
    """Drop ``top`` (and its submodules) from ``sys.modules`` when the first folder of
    ``search_path`` that holds a module or package of that name holds another file than
    the one imported: a second spec's ``station_model.py`` beside it must not be served
    the first spec's module of the same name from the import cache."""
    cached = sys.modules.get(top)
    if cached is None:
        return
    for folder in search_path:
        for candidate in (os.path.join(folder, top + ".py"),
                          os.path.join(folder, top, "__init__.py")):
            if os.path.isfile(candidate):
                origin = getattr(cached, "__file__", None)
                if origin is None or os.path.realpath(origin) != os.path.realpath(candidate):
                    for name in [n for n in sys.modules if n == top or n.startswith(top + ".")]:
                        del sys.modules[name]
                    importlib.invalidate_caches()
                return


def _import_ref(ref: str, search_path: tuple[str, ...]):
    module_name, _, attr = ref.partition(":")
    if not module_name or not attr:
        raise BehaviorError(f"behavioural model {ref!r}: expected 'module:attr'")
    # the spec's folder stays on sys.path, so the user's module can import its siblings later;
    # first, even when already further down (a worker appends its client's sys.path), so that
    # a module of the same name elsewhere on the path does not shadow the spec's
    sys.path[:] = list(search_path) + [p for p in sys.path if p not in search_path]
    _forget_shadowed(module_name.partition(".")[0], search_path)
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and module_name.startswith(exc.name):
            looked = f"{', '.join(search_path)} and sys.path" if search_path else "sys.path"
            raise BehaviorError(
                f"behavioural model {ref!r}: no module {module_name!r} (looked in {looked}; put "
                "the module beside the spec or on PYTHONPATH)") from None
        raise BehaviorError(f"behavioural model {ref!r} cannot be imported: "
                            f"{type(exc).__name__}: {exc}") from exc
    except Exception as exc:  # noqa: BLE001
        raise BehaviorError(f"behavioural model {ref!r} cannot be imported: "
                            f"{type(exc).__name__}: {exc}") from exc
    obj = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise BehaviorError(f"behavioural model {ref!r}: module {module_name!r} has no "
                                f"attribute {attr!r}") from None
    return obj


def check_model(obj: object, where: str | None = None) -> BehaviorModel:
    """Instantiate ``obj`` if it is a class and check that it follows the protocol.

    Raises
    ------
    BehaviorError
        Naming the model and what is missing or wrong.
    """
    where = where or f"behavioural model {getattr(obj, 'name', obj)!r}"
    if isinstance(obj, type):
        try:
            obj = obj()
        except Exception as exc:  # noqa: BLE001
            raise BehaviorError(f"{where} cannot be instantiated with no arguments: "
                                f"{type(exc).__name__}: {exc}") from exc
    problems = []
    for attr in ("name", "version"):
        v = getattr(obj, attr, None)
        if not isinstance(v, str) or not v:
            problems.append(f"'{attr}' must be a non-empty string (got {v!r})")
    if not callable(getattr(obj, "evaluate", None)):
        problems.append("it has no method evaluate(failed_modes, design, options)")
    for hook in ("check_options", "check_design", "describe_design"):
        if getattr(obj, hook, None) is not None and not callable(getattr(obj, hook)):
            problems.append(f"'{hook}' must be a method (got {getattr(obj, hook)!r})")
    rt = getattr(obj, "reacts_to", None)
    if rt is not None and (isinstance(rt, str) or not all(isinstance(k, str) for k in rt)):
        problems.append(f"'reacts_to' must be None or a tuple of mode keys (got {rt!r})")
    if problems:
        raise BehaviorError(f"{where} does not follow the markovsys model protocol: "
                            + "; ".join(problems))
    return cast(BehaviorModel, obj)  # its members checked one by one above


def relevant_modes(failed: Mapping[str, int], reacts_to: Sequence[str] | None) -> dict[str, int]:
    """The failed modes a model reacts to, sorted by key.

    Examples
    --------
    >>> relevant_modes({"pump.failed": 3, "bus.failed": 1}, ("pump.failed",))
    {'pump.failed': 3}
    >>> relevant_modes({"b.x": 1, "a.y": 2}, None)
    {'a.y': 2, 'b.x': 1}
    """
    keep = None if reacts_to is None else set(reacts_to)
    return {k: int(n) for k, n in sorted(failed.items()) if n > 0 and (keep is None or k in keep)}


#: Exceptions that say something about the machine a model ran on, not about the state:
#: a file or folder that cannot be used (``OSError``: a cache path that is a file, a full
#: disk, no permission), a library that cannot be imported, memory exhausted.
ENVIRONMENT_ERRORS = (OSError, ImportError, MemoryError)


def is_environment_error(exc: BaseException) -> bool:
    """Whether ``exc`` is not the model's verdict on the state but a failure of its
    environment: one of :data:`ENVIRONMENT_ERRORS`, itself or anywhere in the chain of
    exceptions it was raised from or while handling (a model that wraps the ``OSError``
    of an unwritable folder in its own error). Such a failure (kind ``environment``) fails
    the state for this run only: it is not cached (issue 28.8).

    Examples
    --------
    >>> is_environment_error(ValueError("the trim diverged"))
    False
    >>> try:
    ...     try:
    ...         open("/nonexistent/folder/file")
    ...     except OSError as exc:
    ...         raise RuntimeError("cannot write the aircraft") from exc
    ... except RuntimeError as exc:
    ...     is_environment_error(exc)
    True
    """
    seen: set[int] = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        if isinstance(link, ENVIRONMENT_ERRORS):
            return True
        seen.add(id(link))
        link = link.__cause__ or link.__context__
    return False


#: The longest note (:attr:`Evaluation.note`) a model may return, in characters.
NOTE_MAX_CHARS = 300


def normalize_note(note: object) -> str | None:
    """Check a model's note and put it on one line.

    Line breaks (and the spaces around them) become one space and the text is
    stripped; an empty note is no note (``None``).

    Raises
    ------
    InvalidNote
        If the note is not a string, or longer than :data:`NOTE_MAX_CHARS`
        characters once on one line.

    Examples
    --------
    >>> normalize_note("  yaw divergence:\\n   rudder saturated ")
    'yaw divergence: rudder saturated'
    >>> normalize_note(" ") is None and normalize_note(None) is None
    True
    >>> try:
    ...     normalize_note(3)
    ... except InvalidNote as exc:
    ...     print(exc)
    the note is 3 (int), expected a string of at most 300 characters
    """
    if note is None:
        return None
    if not isinstance(note, str):
        raise InvalidNote(f"the note is {_preview(note)} ({type(note).__name__}), expected a "
                          f"string of at most {NOTE_MAX_CHARS} characters")
    text = " ".join(line.strip() for line in note.splitlines() if line.strip())
    if len(text) > NOTE_MAX_CHARS:
        raise InvalidNote(f"the note is {len(text)} characters long, at most {NOTE_MAX_CHARS} "
                          f"are allowed: {_preview(text)}")
    return text or None


def _preview(value, width: int = 60) -> str:
    """``repr(value)``, cut to about ``width`` characters."""
    text = repr(value)
    return text if len(text) <= width else text[:width - 4] + " ..."


def normalize_result(raw: object) -> Evaluation:
    """Check a model's return value and turn it into an :class:`Evaluation`.

    Raises
    ------
    InvalidResult
        If it is not a mapping of metric names to finite numbers (or an
        Evaluation holding one), naming the offending metric.
    InvalidNote
        If it is an Evaluation whose note is not a string of at most
        :data:`NOTE_MAX_CHARS` characters (:func:`normalize_note`).

    Examples
    --------
    >>> normalize_result({"flow": 3}).metrics
    {'flow': 3.0}
    >>> normalize_result({"flow": float("nan")})
    Traceback (most recent call last):
    ...
    markovsys.errors.InvalidResult: metric 'flow' is nan (metrics must be finite numbers)
    """
    series, note = None, None
    metrics: object
    if isinstance(raw, Evaluation):
        metrics, series, note = raw.metrics, raw.series, raw.note
    else:
        metrics = raw
    if not isinstance(metrics, Mapping):
        raise InvalidResult(f"the model returned {type(metrics).__name__}, expected a mapping "
                            "of metric names to numbers or an Evaluation")
    if not metrics:
        raise InvalidResult("the model returned no metrics")
    out = {}
    for k, v in metrics.items():
        if not isinstance(k, str):
            raise InvalidResult(f"metric name {k!r} is not a string")
        if isinstance(v, bool):
            raise InvalidResult(f"metric {k!r} is a bool, expected a number")
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise InvalidResult(f"metric {k!r} is {v!r}, expected a number") from None
        if not math.isfinite(f):
            raise InvalidResult(f"metric {k!r} is {f} (metrics must be finite numbers)")
        out[k] = f
    if series is not None:
        if not isinstance(series, Mapping):
            raise InvalidResult("series must be a mapping of names to sequences of numbers")
        clean = {}
        for k, seq in series.items():
            try:
                clean[str(k)] = [float(x) for x in seq]
            except (TypeError, ValueError):
                raise InvalidResult(f"series {k!r} is not a sequence of numbers") from None
        series = clean
    return Evaluation(out, series, normalize_note(note))


#: The name of the first column of the design-properties table; no property may take it.
DESIGN_COLUMN = "design"


@dataclass(frozen=True)
class DesignProperties:
    """The properties of every design, from the model's ``describe_design``.

    Attributes
    ----------
    names : tuple of str
        The property names, in the order the model returned them for the first design.
    designs : tuple of str
        The design names, in the order of the study (``baseline`` first).
    values : tuple of tuple of float or int
        One row per design, one value per name.

    Examples
    --------
    >>> p = DesignProperties(("mass_kg",), ("baseline", "x-low"), ((10.0,), (9.5,)))
    >>> p.row("x-low"), p.column("mass_kg")
    ({'mass_kg': 9.5}, (10.0, 9.5))
    """

    names: tuple[str, ...]
    designs: tuple[str, ...]
    values: tuple[tuple[float | int, ...], ...]

    def row(self, design: str) -> dict[str, float | int]:
        """``{name: value}`` of one design."""
        try:
            i = self.designs.index(design)
        except ValueError:
            raise KeyError(f"no design {design!r}; designs: {', '.join(self.designs)}") from None
        return dict(zip(self.names, self.values[i]))

    def column(self, name: str) -> tuple[float | int, ...]:
        """The value of one property for every design, in design order."""
        try:
            j = self.names.index(name)
        except ValueError:
            raise KeyError(f"no design property {name!r}; properties: "
                           f"{', '.join(self.names)}") from None
        return tuple(row[j] for row in self.values)


def normalize_properties(raw: object) -> dict[str, float | int]:
    """Check what ``describe_design`` returned: a non-empty mapping of str to finite numbers.

    Integers stay integers, other real numbers become floats; a bool, a string or
    any other object is not a number.

    Raises
    ------
    InvalidResult
        Naming the offending property and value.

    Examples
    --------
    >>> normalize_properties({"mass_kg": 5, "cl_alpha": 5.7})
    {'mass_kg': 5, 'cl_alpha': 5.7}
    >>> normalize_properties({"mass_kg": float("inf")})
    Traceback (most recent call last):
    ...
    markovsys.errors.InvalidResult: property 'mass_kg' is inf (properties must be finite numbers)
    """
    if not isinstance(raw, Mapping):
        raise InvalidResult(f"it returned {type(raw).__name__}, expected a mapping of property "
                            "names to numbers")
    if not raw:
        raise InvalidResult("it returned no properties")
    out: dict[str, float | int] = {}
    for k, v in raw.items():
        if not isinstance(k, str) or not k:
            raise InvalidResult(f"property name {k!r} is not a non-empty string")
        if k == DESIGN_COLUMN:
            raise InvalidResult(f"{DESIGN_COLUMN!r} is not a valid property name (it names the "
                                "designs' column)")
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise InvalidResult(f"property {k!r} is {v!r} ({type(v).__name__}), expected a "
                                "number")
        if isinstance(v, numbers.Integral):
            out[k] = int(v)
            continue
        f = float(v)
        if not math.isfinite(f):
            raise InvalidResult(f"property {k!r} is {f} (properties must be finite numbers)")
        out[k] = f
    return out


def _takes_options(hook) -> bool:
    """Whether ``describe_design`` takes ``options`` after the design."""
    try:
        params = list(inspect.signature(hook).parameters.values())
    except (TypeError, ValueError):
        return False
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    return len(positional) >= 2 or any(p.kind is p.VAR_POSITIONAL for p in params)


def _call_with_options(hook, options, design):
    return hook(design, options)


def describe_designs(model: BehaviorModel, designs: Sequence[tuple[str, Mapping[str, Any]]], *,
                     progress: bool | None = False,
                     options: Mapping[str, Any] | None = None) -> DesignProperties | None:
    """Call the model's ``describe_design`` on every design and check what it returns.

    Parameters
    ----------
    model : BehaviorModel
    designs : sequence of (name, design)
        The designs in order; each is given to the model with its declared defaults
        filled in (:func:`~markovsys.evaluation.contract.full_design`), as ``evaluate``
        receives it.
    progress : bool, optional
        Progress on standard error (:class:`~markovsys.evaluation.progress.Progress`;
        ``None``: a bar on a terminal, plain lines in a log).
    options : mapping, optional
        ``behavior.options``, passed as a second argument to a hook that takes one
        (``describe_design(self, design, options)``).

    Returns
    -------
    DesignProperties or None
        ``None`` when the model has no ``describe_design``.

    Raises
    ------
    DesignPropertiesError
        If the hook raises, returns anything but a non-empty mapping of str to
        finite numbers, or returns other names for one design than for the first;
        the message names the model and the design.

    Examples
    --------
    >>> class Bar:
    ...     name, version = "bar", "1"
    ...     def evaluate(self, failed_modes, design, options):
    ...         return {"g": 1.0}
    ...     def describe_design(self, design):
    ...         return {"mass_kg": 2.0 * design["length_m"]}
    >>> describe_designs(Bar(), [("baseline", {"length_m": 1.0}), ("long", {"length_m": 1.5})])
    DesignProperties(names=('mass_kg',), designs=('baseline', 'long'), values=((2.0,), (3.0,)))
    >>> describe_designs(object(), [("baseline", {})]) is None
    True
    """
    hook = getattr(model, "describe_design", None)
    if hook is None:
        return None
    label = getattr(model, "name", type(model).__name__)
    if _takes_options(hook):
        hook = functools.partial(_call_with_options, hook, dict(options or {}))
    names: tuple[str, ...] | None = None
    rows = []
    with Progress(len(designs), label=f"describing the designs for {label}",
                  enabled=progress) as bar:
        for design_name, design in designs:
            where = f"behavioural model {label!r}: describe_design of design {design_name!r}"
            try:
                raw = hook(full_design(model, design))
            except Exception as exc:  # noqa: BLE001 - any error of the hook is the model's
                raise DesignPropertiesError(f"{where} raised {type(exc).__name__}: {exc}",
                                            model=label, design=design_name) from exc
            try:
                props = normalize_properties(raw)
            except InvalidResult as exc:
                raise DesignPropertiesError(f"{where}: {exc}", model=label,
                                            design=design_name) from None
            if names is None:
                names = tuple(props)
            elif set(props) != set(names):
                first = designs[0][0]
                missing, extra = sorted(set(names) - set(props)), sorted(set(props) - set(names))
                raise DesignPropertiesError(
                    f"{where} returned other names than for design {first!r}"
                    + (f"; missing: {', '.join(missing)}" if missing else "")
                    + (f"; not returned for {first!r}: {', '.join(extra)}" if extra else ""),
                    model=label, design=design_name)
            rows.append(tuple(props[n] for n in names))
            bar.update()
    return DesignProperties(names or (), tuple(n for n, _ in designs), tuple(rows))
