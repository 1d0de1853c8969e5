"""The one report protocol: what every result offers, and the one writer of any of them.

Every result of a workflow (:class:`~markovsys.workflows.run.RunResult`,
:class:`~markovsys.workflows.study.StudyResult`,
:class:`~markovsys.workflows.optimize.OptimizeResult`,
:class:`~markovsys.workflows.uncertainty.UncertaintyResult`,
:class:`~markovsys.workflows.explain.Explanation`) offers the same surface, the
:class:`Report` protocol:

``to_dict()``
    The JSON document (every number; ``nan`` as ``null`` where the format asks).
``tables()``
    The tables of the report, formatted for display
    (:class:`~markovsys.reports.formatting.Table`: title, headers, rows, note).
``figures()``
    The plots (:class:`Figure`: a name, a heading, a caption and the PNG).
``summary()``
    The text the command line prints.

A result names its report with ``report()``: an object of this layer (one per
kind: :class:`~markovsys.reports.run_report.RunReport`, ...) with the same four
methods and ``outputs()``, every file of the report by name. :func:`write`
writes any of them, as one set (:func:`markovsys.reports.fileset.write_set`):
each file whole, the folder's previous set untouched when anything fails.

The result types live in the layer above (workflows); this layer never imports
them. It formats what a result carries and computes nothing
(:mod:`markovsys.reports`).

Examples
--------
>>> import markovsys as ms, tempfile, os
>>> spec = ms.loads_spec('''
... markovsys: 1
... name: a-valve
... components: [{name: valve, modes: [{name: stuck, rate: 0.002}]}]
... behavior: {model: table, options: {states: {nominal: {open: 1}}, default: {open: 0}}}
... classes: [{name: shut, when: {metric: open, below: 0.5}}, {name: ok}]
... mission: {times: [10, 100]}
... ''')
>>> result = ms.run(spec, execution=ms.Execution(executor="inprocess", progress=False))
>>> isinstance(result, Report), [t.title for t in result.tables()][:1]
(True, ['Class probabilities'])
>>> folder = tempfile.mkdtemp()
>>> sorted(write(result, folder))
['model.pm', 'model.props', 'report.html', 'report.md', 'results.json', 'states.csv']
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import (TYPE_CHECKING, Any, Callable, ClassVar, Mapping, NamedTuple, Protocol,
                    runtime_checkable)

from .fileset import write_set

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from ..assessment.assess import Assessment, Bounds, IntervalResult
    from ..assessment.curves import ClassCurves, ClosedForm
    from ..assessment.importance import ImportanceMeasures
    from ..assessment.reliability import SteadyState
    from ..assessment.sensitivity import AvailabilitySensitivity, ModeImportance, RateSensitivity
    from ..chain.explain import StateExplanation
    from ..chain.generator import Chain
    from ..evaluation.plugins import DesignProperties
    from ..evaluation.runner import EvaluationResult
    from ..solvers.numeric import Solution
    from ..spec.load import Spec
    from ..spec.optimize import OptimizeConfig
    from ..spec.study import DesignVariable, StudyConfig
    from .formatting import Table

__all__ = ["Figure", "Report", "ReportWriter", "Reported", "BaseReport", "ReportKind", "write",
           "RunResultLike", "StudyResultLike", "OptimizeResultLike", "UncertaintyResultLike",
           "ExplanationLike"]

# The result each report draws, named by the class that defines it. Those classes live
# in markovsys.workflows, the layer above, which this layer does not import (not even for
# type checking: no import runs back up), so a report reads its result by the attributes
# it uses: these Protocols name them, with the types of the lower layers (a part whose
# type is defined in workflows is Any here).


class RunResultLike(Protocol):
    """What the run report reads of a :class:`markovsys.workflows.run.RunResult`: its
    parts and the :class:`~markovsys.assessment.assess.Assessment` fields it forwards."""

    @property
    def spec(self) -> Spec: ...
    @property
    def chain(self) -> Chain: ...
    @property
    def solution(self) -> Solution: ...
    @property
    def evaluation(self) -> EvaluationResult: ...
    @property
    def curves(self) -> ClassCurves | None: ...
    @property
    def closed_form(self) -> ClosedForm | None: ...
    @property
    def files(self) -> Mapping[str, str]: ...
    @property
    def times(self) -> tuple[float, ...]: ...
    @property
    def state_classes(self) -> tuple[str, ...]: ...
    @property
    def class_notes(self) -> tuple[str, ...]: ...
    @property
    def class_names(self) -> tuple[str, ...]: ...
    @property
    def class_probabilities(self) -> Mapping[str, np.ndarray]: ...
    @property
    def unknown_probability(self) -> np.ndarray: ...
    @property
    def truncated_probability(self) -> np.ndarray: ...
    @property
    def expected_performance(self) -> Mapping[str, np.ndarray]: ...
    @property
    def performance_unknown_probability(self) -> Mapping[str, np.ndarray]: ...
    @property
    def expected_availability(self) -> float | None: ...
    @property
    def intervals(self) -> tuple[IntervalResult, ...]: ...
    @property
    def mean_time_to(self) -> Mapping[str, float | None]: ...
    @property
    def steady_state(self) -> SteadyState | None: ...
    @property
    def importance(self) -> tuple[ImportanceMeasures, ...]: ...
    @property
    def bounds(self) -> Bounds | None: ...
    @property
    def importance_note(self) -> str | None: ...




class StudyResultLike(Protocol):
    """What the study report reads of a :class:`markovsys.workflows.study.StudyResult`
    (its parts of types defined in workflows -- designs, one-at-a-time changes, series,
    run counts, lost states, the global study -- typed ``Any`` here)."""

    @property
    def spec(self) -> Spec: ...
    @property
    def config(self) -> StudyConfig: ...
    @property
    def chain(self) -> Chain: ...
    @property
    def designs(self) -> tuple[Any, ...]: ...
    @property
    def evaluations(self) -> Mapping[str, EvaluationResult]: ...
    @property
    def assessments(self) -> Mapping[str, Assessment]: ...
    @property
    def solution(self) -> Solution: ...
    @property
    def design_sensitivities(self) -> tuple[Any, ...]: ...
    @property
    def rate_sensitivities(self) -> tuple[RateSensitivity, ...]: ...
    @property
    def availability_sensitivities(self) -> tuple[AvailabilitySensitivity, ...]: ...
    @property
    def importance(self) -> Mapping[float, tuple[ModeImportance, ...]]: ...
    @property
    def series(self) -> tuple[Any, ...]: ...
    @property
    def runs(self) -> Any: ...
    @property
    def design_properties(self) -> DesignProperties | None: ...
    @property
    def lost_states(self) -> tuple[Any, ...]: ...
    @property
    def warnings(self) -> tuple[str, ...]: ...
    @property
    def global_sensitivity(self) -> Any: ...
    @property
    def files(self) -> Mapping[str, str]: ...
    @property
    def tolerance(self) -> float | None: ...
    @property
    def bounds(self) -> dict[str, Bounds | None]: ...
    @property
    def periods(self) -> tuple[float, ...]: ...
    @property
    def has_notes(self) -> bool: ...
    @property
    def probabilities(self) -> np.ndarray: ...
    @property
    def class_names(self) -> tuple[str, ...]: ...
    @property
    def state_classes(self) -> dict[str, tuple[str, ...]]: ...
    @property
    def performance(self) -> dict[str, np.ndarray]: ...
    @property
    def expected_performance(self) -> dict[str, np.ndarray]: ...
    @property
    def unknown_probability(self) -> dict[str, np.ndarray]: ...
    @property
    def class_probabilities(self) -> dict[str, Mapping[str, np.ndarray]]: ...
    @property
    def expected_availability(self) -> dict[str, float] | None: ...
    def design(self, name: str) -> Any: ...
    def metric(self, design: str, metric: str) -> np.ndarray: ...


class OptimizeResultLike(Protocol):
    """What the optimisation report reads of a
    :class:`markovsys.workflows.optimize.OptimizeResult` (its designs and history, of
    types defined in workflows, typed ``Any`` here)."""

    @property
    def spec(self) -> Spec: ...
    @property
    def config(self) -> OptimizeConfig: ...
    @property
    def chain(self) -> Chain: ...
    @property
    def variables(self) -> tuple[DesignVariable, ...]: ...
    @property
    def baseline(self) -> Any: ...
    @property
    def optimum(self) -> Any: ...
    @property
    def history(self) -> tuple[Any, ...]: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def runs_made(self) -> int: ...
    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def files(self) -> Mapping[str, str]: ...
    @property
    def elapsed_s(self) -> float: ...
    @property
    def design(self) -> dict[str, float]: ...


class UncertaintyResultLike(Protocol):
    """What the uncertainty report reads of a
    :class:`markovsys.workflows.uncertainty.UncertaintyResult` (its rates and quantity
    summaries, of types defined in workflows, typed ``Any`` here)."""

    @property
    def spec(self) -> Spec: ...
    @property
    def rates(self) -> tuple[Any, ...]: ...
    @property
    def times(self) -> tuple[float, ...]: ...
    @property
    def samples(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def values(self) -> Mapping[str, np.ndarray]: ...
    @property
    def quantities(self) -> tuple[Any, ...]: ...
    @property
    def elapsed_s(self) -> float: ...
    @property
    def sampling_s(self) -> float: ...
    @property
    def files(self) -> Mapping[str, str]: ...
    @property
    def evaluation(self) -> EvaluationResult | None: ...
    def quantity(self, name: str, time: float | None = None) -> Any: ...


class ExplanationLike(Protocol):
    """What the explain report reads of a :class:`markovsys.workflows.explain.Explanation`
    (its class verdict, defined in workflows, typed ``Any`` here)."""

    @property
    def spec_name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def state(self) -> StateExplanation: ...
    @property
    def verdict(self) -> Any: ...


class Figure(NamedTuple):
    """One plot of a report.

    Attributes
    ----------
    name : str
        Its file name where the report writes it beside the pages (``scatter.png``), else
        a short key (``class-probabilities``).
    title : str
        The heading it goes under in a page (``""``: under the previous one).
    caption : str
        What it shows (the caption, and the ``alt`` text of the embedded image).
    png : bytes
    """

    name: str
    title: str
    caption: str
    png: bytes


@runtime_checkable
class Report(Protocol):
    """What every result offers: a dict for JSON, tables, figures and a text summary."""

    def to_dict(self) -> dict:
        """The JSON document."""

    def tables(self) -> list[Table]:
        """The report's tables, formatted for display."""

    def figures(self) -> list[Figure]:
        """The report's plots."""

    def summary(self) -> str:
        """The text the command line prints."""


@runtime_checkable
class ReportWriter(Report, Protocol):
    """A report of this layer: the :class:`Report` surface and every file it writes.

    Attributes
    ----------
    kind : str
        The name of the set (its manifest is ``<kind>.sha256``).
    what : str
        What it is, for messages (``"the study report"``).
    """

    @property
    def kind(self) -> str:
        """The name of the set of files."""

    @property
    def what(self) -> str:
        """What it is, for messages."""

    def outputs(self) -> dict[str, str | bytes]:
        """Every file of the report: name -> text or bytes, in writing order."""


def _nothing(result) -> list:
    return []


class ReportKind(NamedTuple):
    """The functions of one kind of report, each of the result.

    Attributes
    ----------
    kind : str
        The name of its set of files (the manifest ``<kind>.sha256``).
    what : str
        What it is, for messages (``"the study report"``).
    to_dict, summary, outputs : callable
        The JSON document, the printed text, every file (name -> text or bytes).
    tables, figures : callable
        The display tables and the plots (none by default).
    """

    kind: str
    what: str
    to_dict: Callable[[Any], dict]
    summary: Callable[[Any], str]
    outputs: Callable[[Any], dict[str, str | bytes]]
    tables: Callable[[Any], list] = _nothing
    figures: Callable[[Any], list] = _nothing


@dataclass(frozen=True, eq=False)
class BaseReport:
    """A :class:`ReportWriter` made of the functions of its module: each kind of report
    names them in its :class:`ReportKind` (``functions``)."""

    result: Any
    functions: ClassVar[ReportKind]

    @property
    def kind(self) -> str:
        """The name of the set of files (its manifest is ``<kind>.sha256``)."""
        return self.functions.kind

    @property
    def what(self) -> str:
        """What it is, for messages."""
        return self.functions.what

    def to_dict(self) -> dict:
        """The JSON document."""
        return self.functions.to_dict(self.result)

    def tables(self) -> list[Table]:
        """The report's tables, formatted for display."""
        return self.functions.tables(self.result)

    def figures(self) -> list[Figure]:
        """The report's plots."""
        return self.functions.figures(self.result)

    def summary(self) -> str:
        """The text the command line prints."""
        return self.functions.summary(self.result)

    def outputs(self) -> dict[str, str | bytes]:
        """Every file of the report: name -> text or bytes, in writing order."""
        return self.functions.outputs(self.result)


class Reported:
    """The :class:`Report` surface of a result, delegated to the report its ``report()``
    gives (a mixin of the result types of the workflows)."""

    __slots__ = ()

    #: The module of this layer and the class in it that reports this kind of result.
    report_class: ClassVar[tuple[str, str]] = ("", "")

    def report(self) -> ReportWriter:
        """The report of this result (:class:`ReportWriter`)."""
        import importlib

        module, name = self.report_class
        return getattr(importlib.import_module(module, __package__), name)(self)

    def to_dict(self) -> dict:
        """The JSON document of the result (:meth:`Report.to_dict`)."""
        return self.report().to_dict()

    def tables(self) -> list[Table]:
        """The tables of its report (:meth:`Report.tables`)."""
        return self.report().tables()

    def figures(self) -> list[Figure]:
        """The plots of its report (:meth:`Report.figures`)."""
        return self.report().figures()

    def summary(self) -> str:
        """The text the command line prints (:meth:`Report.summary`)."""
        return self.report().summary()


def write(result: Any, out: str | os.PathLike) -> dict[str, str]:
    """Write the report of ``result`` (any result, or a :class:`ReportWriter`) into ``out``.

    Every file is made first, then written to a temporary name in ``out`` and
    renamed over its name, and the set's manifest last
    (:func:`~markovsys.reports.fileset.write_set`): a failure anywhere leaves the
    previous report in ``out`` as it was, and no file is written through a link.

    Parameters
    ----------
    result : RunResult, StudyResult, OptimizeResult, UncertaintyResult or Explanation
        Or the report itself (what ``result.report()`` gives).
    out : path
        The folder (created if needed).

    Returns
    -------
    dict
        File name -> path of every file written.

    Raises
    ------
    MarkovsysError
        If the folder or a file cannot be written.
    """
    report = result.report() if isinstance(result, Reported) else result
    return write_set(report.what, out, report.kind, report.outputs())
