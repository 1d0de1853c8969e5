"""``run``: the whole behavioural-Markov analysis of one spec, and the ``markovsys run`` command.

The verbs of [Agte2010]_ in order: load the spec, build the chain, solve it at
the mission times, evaluate every state with the behavioural model (cached,
in parallel, fault-isolated; :mod:`markovsys.evaluation.runner`), classify the states
(:mod:`markovsys.assessment.classify`), and compute the system metrics -- class
probabilities, expected performance EG (eq. 2) for every metric, expected
availability EA (eq. 1) over ``mission.intervals`` with interval-averaged
probabilities -- and write the report (:mod:`markovsys.reports.run_report`).

States whose evaluation failed are class ``unknown`` and the ``truncated``
state is class ``truncated``; EG leaves both out and their probabilities are
reported beside it, so the uncertain part of the answer is always visible.

Examples
--------
>>> import markovsys as ms
>>> from markovsys.run import run
>>> spec = ms.loads_spec('''
... markovsys: 1
... name: one-pump
... components: [{name: pump, modes: [{name: failed, rate: 0.001}]}]
... mission: {times: [100]}
... behavior:
...   model: table
...   options: {states: {nominal: {flow: 10}}, default: {flow: 0}}
... classes:
...   - {name: loss, when: {metric: flow, below: 5}}
...   - {name: ok}
... ''')
>>> result = run(spec, write=False, executor="serial", cache=None)
>>> result.state_classes
('ok', 'loss')
>>> round(float(result.expected_performance["flow"][0]), 6)  # 10 exp(-0.1)
9.048374

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .chain.generator import Chain, build_chain
from .assessment.classify import (TRUNCATED, UNKNOWN, check_metrics, class_names, classify)
from .errors import MarkovsysError, SpecError
from .evaluation.runner import EvaluationResult, evaluate, spec_model
from .assessment.metrics import class_probabilities, expected_availability, expected_performance
from .solvers.numeric import Solution, interval_averages, solve
from .spec.load import Spec, load_spec

__all__ = ["IntervalResult", "RunResult", "run", "default_cache_path", "default_out_dir"]

_USE_DEFAULT = object()


@dataclass(frozen=True)
class IntervalResult:
    """Availability in one mission interval (a term of eq. 1 of [Agte2010]_).

    Attributes
    ----------
    name : str
    start, duration : float
        In the spec's time unit.
    metric : str
    at_least : float
        The requirement ``W_m``.
    availability : float
        ``A(W_m)`` with the interval-averaged state probabilities.
    unknown_probability : float
        Interval-averaged probability of states whose ``metric`` is unknown
        (failed evaluations and ``truncated``); they count as unavailable.
    """

    name: str
    start: float
    duration: float
    metric: str
    at_least: float
    availability: float
    unknown_probability: float


@dataclass(frozen=True, eq=False)
class RunResult:
    """Everything a run computed.

    Attributes
    ----------
    spec : Spec
    chain : Chain
    solution : Solution
        State probabilities at the mission times.
    evaluation : EvaluationResult
    state_classes : tuple of str
        Class of each state, by index.
    class_notes : tuple of str
        Why a state is ``unknown`` (failed evaluation or missing metric); empty otherwise.
    class_names : tuple of str
        Classes in report order (the spec's, then the reserved ones).
    class_probabilities : mapping of str to ndarray
        Probability of each class at each mission time.
    unknown_probability, truncated_probability : ndarray
        Probability of the ``unknown`` and ``truncated`` classes at each time.
    expected_performance : mapping of str to ndarray
        EG (eq. 2) of every metric at each time, over the states where it is known.
    performance_unknown_probability : mapping of str to ndarray
        For each metric, the probability of the states left out of its EG.
    expected_availability : float or None
        EA (eq. 1); ``None`` without ``mission.intervals``.
    intervals : tuple of IntervalResult
    files : mapping of str to str
        The files written (``results.json``, ...), by name.
    elapsed_s : float
    """

    spec: Spec
    chain: Chain
    solution: Solution
    evaluation: EvaluationResult
    state_classes: tuple[str, ...]
    class_notes: tuple[str, ...]
    class_names: tuple[str, ...]
    class_probabilities: Mapping[str, np.ndarray]
    unknown_probability: np.ndarray
    truncated_probability: np.ndarray
    expected_performance: Mapping[str, np.ndarray]
    performance_unknown_probability: Mapping[str, np.ndarray]
    expected_availability: float | None
    intervals: tuple[IntervalResult, ...] = ()
    files: Mapping[str, str] = field(default_factory=dict)
    elapsed_s: float = 0.0

    @property
    def times(self) -> tuple[float, ...]:
        """The mission times."""
        return self.solution.times


def default_out_dir(spec: Spec) -> str:
    """``results/<spec name>`` in the working directory."""
    return os.path.join("results", spec.name)


def default_cache_path(spec: Spec) -> str:
    """The cache beside the spec file: ``<spec stem>.cache.sqlite`` (or in the working
    directory for a spec that is not a file)."""
    if spec.source and os.path.isfile(spec.source):
        stem = os.path.splitext(os.path.basename(spec.source))[0]
        return os.path.join(os.path.dirname(os.path.abspath(spec.source)), f"{stem}.cache.sqlite")
    return f"{spec.name}.cache.sqlite"


def _classify_all(spec, chain, ev):
    classes, notes = [], []
    for s in ev.states:
        if s.status == "truncated":
            classes.append(TRUNCATED)
            notes.append("")
            continue
        name, why = classify(s.metrics if s.ok else None, spec.classes)
        classes.append(name)
        notes.append(why or (s.message if not s.ok else ""))
    return tuple(classes), tuple(notes)


def run(spec_or_path: Spec | str | os.PathLike, *, out_dir: str | os.PathLike | None = None,
        executor="processes", workers: int | None = None, scheduler: str | None = None,
        cache=_USE_DEFAULT, timeout_s: float | None = None, retry_failed: bool = False,
        times: Sequence[float] | None = None, progress: bool | None = None,
        write: bool = True) -> RunResult:
    """Build, solve, evaluate, classify and report one spec.

    Parameters
    ----------
    spec_or_path : Spec or path
    out_dir : path, optional
        Where the report goes (default ``results/<spec name>``).
    executor : {"serial", "processes", "dask"} or Executor
        How the behavioural runs are executed (default: local processes).
    workers : int, optional
        Worker processes (default: one per core).
    scheduler : str, optional
        Address of a Dask scheduler (implies ``executor="dask"``).
    cache : path, ResultCache or None
        The result cache (default: :func:`default_cache_path`); ``None`` for none.
    timeout_s : float, optional
        Per-job timeout in seconds; default ``behavior.timeout_s`` of the spec,
        else one hour (:data:`markovsys.evaluation.runner.DEFAULT_TIMEOUT_S`).
    retry_failed : bool
        Evaluate again the jobs whose cached result is a failure.
    times : sequence of float, optional
        Report times (default ``mission.times``).
    progress : bool, optional
        Progress bar on standard error (default: when it is a terminal).
    write : bool
        Write ``results.json``, ``states.csv``, ``report.md`` and ``report.html``.

    Returns
    -------
    RunResult

    Raises
    ------
    SpecError
        If the spec has no ``behavior`` or no times, or a class rule or a
        mission interval tests a metric the model does not return.
    ModelSpecError
        If the model is missing or broken (a BehaviorError and a SpecError, at
        ``behavior.model``).
    """
    start = time.monotonic()
    spec = spec_or_path if isinstance(spec_or_path, Spec) else load_spec(spec_or_path)
    if spec.behavior is None:
        raise SpecError("markovsys run needs a 'behavior' section naming the behavioural model "
                        "(for example 'behavior: {model: table, options: {...}}')",
                        file=spec.source)
    times = spec.mission.times if times is None else tuple(times)
    if not times:
        raise spec.error("mission", "markovsys run needs report times: set mission.times "
                                    "(or pass times)")
    spec_model(spec)  # fail early, before solving, if the model cannot be loaded
    chain = build_chain(spec)
    solution = solve(chain, times)

    out = os.fspath(out_dir) if out_dir is not None else default_out_dir(spec)
    if cache is _USE_DEFAULT:
        cache = default_cache_path(spec)
    log = None
    if write:
        try:
            os.makedirs(out, exist_ok=True)
            log = open(os.path.join(out, "evaluation.log"), "a", encoding="utf-8")
        except OSError as exc:
            raise MarkovsysError(f"cannot write to {out}: {exc.strerror or exc}") from None
    try:
        ev = evaluate(chain, executor=executor, workers=workers,
                      scheduler=scheduler, cache=cache, timeout_s=timeout_s,
                      retry_failed=retry_failed, progress=progress, stderr=log)
    finally:
        if log is not None:
            log.close()
    check_metrics(spec, set(ev.metric_names), ev.model)

    state_classes, notes = _classify_all(spec, chain, ev)
    names = tuple(class_names(spec.classes))
    p = solution.probabilities
    cp = class_probabilities(p, state_classes, names)
    eg, eg_unknown = {}, {}
    for metric in ev.metric_names:
        g = ev.performance(metric)
        eg[metric] = expected_performance(p, g)
        eg_unknown[metric] = p[:, np.isnan(g)].sum(axis=1)

    intervals, ea = [], None
    if spec.mission.intervals:
        durations = [iv.duration for iv in spec.mission.intervals]
        avg = interval_averages(chain, durations)
        gm = np.vstack([ev.performance(iv.metric) for iv in spec.mission.intervals])
        ea = expected_availability(avg, durations, gm, [iv.at_least for iv in
                                                        spec.mission.intervals])
        t0 = 0.0
        for m, iv in enumerate(spec.mission.intervals):
            ok = np.zeros(chain.n_states, dtype=bool)
            np.greater_equal(gm[m], iv.at_least, out=ok, where=~np.isnan(gm[m]))
            intervals.append(IntervalResult(
                iv.name or f"interval {m + 1}", t0, iv.duration, iv.metric, iv.at_least,
                float(avg[m, ok].sum()), float(avg[m, np.isnan(gm[m])].sum())))
            t0 += iv.duration

    result = RunResult(spec, chain, solution, ev, state_classes, notes, names, cp,
                       cp[UNKNOWN], cp[TRUNCATED], eg, eg_unknown, ea, tuple(intervals))
    files = {}
    if write:
        from .reports.run_report import write_report

        files = write_report(result, out)
    from dataclasses import replace

    return replace(result, files=files, elapsed_s=time.monotonic() - start)


# ------------------------------------------------------------------ the CLI command
def add_evaluation_arguments(p) -> None:
    """Add the options shared by every command that evaluates behavioural models.

    ``run`` and ``study`` take the same executor, cache, timeout and output
    options; :func:`evaluation_options` turns them into keyword arguments.
    """
    p.add_argument("--executor", choices=["serial", "processes", "dask"], default="processes",
                   help="how behavioural runs are executed (default: processes, one per core; "
                        "dask starts a local cluster unless --scheduler is given)")
    p.add_argument("--workers", "--jobs", "-j", dest="workers", type=int, metavar="N",
                   help="worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running Dask scheduler (implies --executor dask)")
    p.add_argument("--cache", metavar="PATH",
                   help="SQLite result cache (default: <spec>.cache.sqlite beside the spec)")
    p.add_argument("--no-cache", action="store_true", help="keep no results between runs")
    p.add_argument("--timeout", type=float, metavar="S",
                   help="per-job timeout in seconds (default: behavior.timeout_s, else 3600)")
    p.add_argument("--retry-failed", action="store_true",
                   help="evaluate again the jobs whose cached result is a failure")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: on a terminal)")
    p.add_argument("--strict", action="store_true",
                   help="exit with 1 if any evaluation failed")
    p.add_argument("-q", "--quiet", action="store_true", help="print no summary")


def evaluation_options(args) -> dict:
    """Keyword arguments for :func:`run` or :func:`markovsys.study.study` from the options
    of :func:`add_evaluation_arguments`, checked.

    Raises
    ------
    MarkovsysError
        For a timeout that is not > 0 or fewer than one worker.
    """
    if args.timeout is not None and not 0 < args.timeout < 1e9:
        raise MarkovsysError(f"--timeout must be > 0 s and finite, got "
                             f"{args.timeout!r}")
    if args.cache and not args.no_cache:
        folder = os.path.dirname(os.path.abspath(args.cache))
        if not os.path.isdir(folder):
            raise MarkovsysError(f"--cache {args.cache}: the folder {folder} does not exist")
    if args.workers is not None and args.workers < 1:
        raise MarkovsysError(f"--workers must be >= 1 (--jobs is the same), got {args.workers!r}")
    return dict(out_dir=args.out, executor=args.executor, workers=args.workers,
                scheduler=args.scheduler,
                cache=None if args.no_cache else (args.cache or _USE_DEFAULT),
                timeout_s=args.timeout, retry_failed=args.retry_failed, progress=args.progress)


def _add(p) -> None:
    p.add_argument("spec", help="path of the YAML system spec")
    p.add_argument("--out", metavar="DIR",
                   help="folder for results.json, states.csv, report.md, report.html "
                        "(default: results/<spec name>)")
    p.add_argument("--times", type=float, nargs="+", metavar="T",
                   help="report times in the spec's time unit (default: mission.times)")
    add_evaluation_arguments(p)


def _run(args) -> int:
    result = run(args.spec, times=args.times, **evaluation_options(args))
    if not args.quiet:
        from .reports.run_report import summary_text

        print(summary_text(result))
    if args.strict and result.evaluation.n_failed:
        return 1
    return 0


def _register() -> None:
    from . import cli

    cli.command("run", "evaluate every state with the behavioural model, classify, report",
                _add, _run)


_register()
