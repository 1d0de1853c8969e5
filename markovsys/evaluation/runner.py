"""Evaluation of every state of a chain with a behavioural model [Agte2010]_.

The method runs the behavioural model once per Markov state (and design) to get
the state's performance G_k. This module turns a chain into *jobs*, runs the
jobs that are not already in the cache, and maps the results back to states.

Jobs
----
A job is a unique pair (design, relevant failed modes). The relevant failed
modes of a state are its failed modes filtered by the model's ``reacts_to``;
states with the same relevant modes share one job (e.g. ``bus.failed+pump.failed*3``
and ``pump.failed*3`` when the model reacts only to the pumps), and in the
``sequence`` order all sequences of the same set share one job, since the
model sees counts, not order. The ``truncated`` state is never evaluated.

Each job is keyed by :func:`markovsys.evaluation.cache.job_key` (model name and version,
options, design, relevant failed modes). Results are stored in the cache one
by one as they arrive, so a run that is killed and started again evaluates
only what was missing and gives the same answer.

Failures
--------
A job fails, without stopping the others, when the model raises, returns a
non-finite or non-numeric metric, runs past the timeout (its worker process is
killed) or crashes its worker. Failed jobs are stored with their message and
their states are class ``unknown``. A later run reuses a failure (the model is
deterministic) unless ``retry_failed`` is set; a timed-out job is retried when
the new timeout is longer than the one it ran into.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .cache import CachedResult, ResultCache, job_key
from ..chain.generator import Chain
from ..errors import BehaviorError, EvaluationError, ModelSpecError
from .executors import Executor, Task, make_executor
from .plugins import BehaviorModel, ModelRef, check_model, load_model, relevant_modes
from ..labels import format_failed
from .progress import Progress

__all__ = ["Job", "StateResult", "EvaluationResult", "plan_jobs", "evaluate",
           "evaluate_designs", "model_ref", "spec_model", "DEFAULT_TIMEOUT_S"]

#: Per-job timeout when neither the caller nor ``behavior.timeout_s`` sets one, so that a
#: hung model never hangs a run.
DEFAULT_TIMEOUT_S = 3600.0


@dataclass(frozen=True)
class Job:
    """One behavioural run: the relevant failed modes and the states that share it.

    Attributes
    ----------
    key : str
        Cache key.
    failed_modes : mapping of str to int
        Relevant failed modes (after ``reacts_to``).
    states : tuple of int
        Indices of the states that use this job.
    design : mapping
        The design variables of the job.
    """

    key: str
    failed_modes: Mapping[str, int]
    states: tuple[int, ...]
    design: Mapping[str, Any] = field(default_factory=dict, compare=False)

    @property
    def label(self) -> str:
        """The failed modes as a state label (``nominal`` when none)."""
        return format_failed(self.failed_modes)


@dataclass(frozen=True)
class StateResult:
    """The evaluation of one state.

    Attributes
    ----------
    index : int
    label : str
    status : {"ok", "failed", "truncated"}
    metrics : mapping of str to float
        Empty unless ``ok``.
    series : mapping or None
    message : str
        Why the evaluation failed.
    failure : str
        Kind of failure (see :class:`markovsys.evaluation.executors.Outcome`).
    job : str or None
        Cache key of the job (``None`` for ``truncated``).
    cached : bool
        Whether the result came from the cache.
    elapsed_s : float
    """

    index: int
    label: str
    status: str
    metrics: Mapping[str, float]
    series: Mapping[str, list] | None = None
    message: str = ""
    failure: str = ""
    job: str | None = None
    cached: bool = False
    elapsed_s: float = 0.0

    @property
    def ok(self) -> bool:
        """Whether the state has metrics."""
        return self.status == "ok"


@dataclass(frozen=True)
class EvaluationResult:
    """The evaluation of every state of a chain.

    Attributes
    ----------
    model, version : str
        The model's name and version.
    states : tuple of StateResult
        By state index.
    jobs : tuple of Job
    n_cached : int
        Jobs whose result came from the cache.
    n_evaluated : int
        Jobs run now.
    n_failed : int
        Jobs (cached or run now) that failed.
    elapsed_s : float
        Wall time of the evaluation step.
    executor : str
        Description of the executor (empty if nothing had to run).
    cache_path : str or None
    """

    model: str
    version: str
    states: tuple[StateResult, ...]
    jobs: tuple[Job, ...]
    n_cached: int
    n_evaluated: int
    n_failed: int
    elapsed_s: float
    executor: str = ""
    cache_path: str | None = None

    @property
    def n_jobs(self) -> int:
        """Number of jobs."""
        return len(self.jobs)

    @property
    def metric_names(self) -> tuple[str, ...]:
        """Every metric returned by a successful evaluation, sorted."""
        return tuple(sorted({k for s in self.states if s.ok for k in s.metrics}))

    def performance(self, metric: str) -> np.ndarray:
        """``G`` of ``metric`` per state index (``nan`` where unknown).

        Examples
        --------
        >>> r = EvaluationResult("m", "1", (StateResult(0, "nominal", "ok", {"g": 2.0}),
        ...                                 StateResult(1, "a.x", "failed", {})), (), 0, 0, 1, 0.0)
        >>> r.performance("g")
        array([ 2., nan])
        """
        return np.array([s.metrics.get(metric, np.nan) if s.ok else np.nan for s in self.states],
                        dtype=float)


def _options(chain: Chain) -> tuple[Mapping[str, Any], Mapping[str, Any]]:
    b = chain.spec.behavior
    if b is None:
        return {}, {}
    return dict(b.options), dict(b.design)


def plan_jobs(chain: Chain, model: BehaviorModel, options: Mapping[str, Any] | None = None,
              design: Mapping[str, Any] | None = None) -> list[Job]:
    """The unique jobs of a chain, in order of their first state.

    Parameters
    ----------
    chain : Chain
    model : BehaviorModel
        Gives ``name``, ``version`` and ``reacts_to``.
    options, design : mapping, optional
        Default: the spec's ``behavior.options`` and ``behavior.design``.

    Examples
    --------
    >>> import markovsys as ms
    >>> from markovsys.evaluation.table_model import TableModel
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: two
    ... components:
    ...   - {name: a, modes: [{name: failed, rate: 1.0e-3}]}
    ...   - {name: b, modes: [{name: failed, rate: 2.0e-3}]}
    ... ''')
    >>> class OnlyA(TableModel):
    ...     reacts_to = ("a.failed",)
    >>> [(j.label, j.states) for j in plan_jobs(ms.build_chain(spec), OnlyA())]
    [('nominal', (0, 2)), ('a.failed', (1, 3))]
    """
    o, d = _options(chain)
    options = o if options is None else options
    design = d if design is None else design
    reacts_to = getattr(model, "reacts_to", None)
    by_key: dict[str, tuple[dict, list[int]]] = {}
    for i in range(chain.n_states):
        if i == chain.truncated:
            continue
        rel = relevant_modes(chain.state(i).failed, reacts_to)
        key = job_key(model.name, model.version, options, design, rel)
        if key in by_key:
            by_key[key][1].append(i)
        else:
            by_key[key] = (rel, [i])
    return [Job(k, rel, tuple(states), design) for k, (rel, states) in by_key.items()]


def model_ref(name_or_model, spec=None) -> tuple[BehaviorModel, ModelRef]:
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
    search = ()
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


def spec_model(spec) -> tuple[BehaviorModel, ModelRef]:
    """The model named by ``spec.behavior.model`` (see :func:`model_ref`).

    Raises
    ------
    ModelSpecError
        If it cannot be loaded; the error points at ``behavior.model`` in the spec.
    SpecError
        If the spec has no ``behavior`` section, or the options of the built-in
        ``table`` model do not fit the spec.
    """
    if spec.behavior is None:
        raise spec.error("behavior", "evaluating states needs a 'behavior' section naming "
                                     "the model")
    try:
        model, ref = model_ref(spec.behavior.model, spec)
    except BehaviorError as exc:
        line, column = spec.locate("behavior.model")
        raise ModelSpecError(str(exc), file=spec.source, line=line, column=column,
                             key_path="behavior.model") from None
    from .table_model import TableModel, check_table_options

    if isinstance(model, TableModel):
        check_table_options(spec.behavior.options, spec)
    check_spec_design(model, spec)
    return model, ref


def check_spec_design(model: BehaviorModel, spec, design: Mapping[str, Any] | None = None):
    """Let a model reject a bad design before any job runs.

    A model may define ``check_design(self, design, options)`` that raises on a
    design it cannot evaluate (an unknown variable name, a value out of range).
    Its message becomes a :class:`SpecError` at ``behavior.design``, so a typo
    in the spec is reported once, with its line, instead of failing every state.
    """
    check = getattr(model, "check_design", None)
    if check is None:
        return
    design = dict(spec.behavior.design if design is None else design)
    try:
        check(design, dict(spec.behavior.options))
    except Exception as exc:  # any error of the model's own check is a design error
        key = "behavior.design"
        for name in design:
            if repr(name) in str(exc) or f"'{name}'" in str(exc):
                key = f"behavior.design.{name}"
                break
        raise spec.error(key, f"model {model.name!r} rejects the design: {exc}") from None


def needs_retry(res: CachedResult, timeout_s: float | None, retry_failed: bool) -> bool:
    """Whether a cached result is evaluated again: a failure when ``retry_failed``, or a
    timeout when the timeout now allowed is longer than the time it was given."""
    if res.ok:
        return False
    if retry_failed:
        return True
    if res.failure == "timeout":
        return timeout_s is None or timeout_s > res.elapsed_s * 1.05
    return False


def evaluate(chain: Chain, model: str | BehaviorModel | None = None, *,
             design: Mapping[str, Any] | None = None,
             executor: str | Executor = "processes", workers: int | None = None,
             scheduler: str | None = None, cache: str | os.PathLike | ResultCache | None = None,
             timeout_s: float | None = None, retry_failed: bool = False,
             progress: bool | None = None, stderr=None) -> EvaluationResult:
    """Evaluate every state of ``chain`` with the behavioural model.

    Parameters
    ----------
    chain : Chain
    model : str or model object, optional
        Default: the spec's ``behavior.model``.
    design : mapping, optional
        Design variables (default: the spec's ``behavior.design``).
    executor : {"serial", "processes", "dask"} or Executor
    workers : int, optional
        Worker processes (default: one per core).
    scheduler : str, optional
        Dask scheduler address (implies ``executor="dask"``).
    cache : path or ResultCache, optional
        Where results are kept; ``None`` keeps nothing between runs.
    timeout_s : float, optional
        Per-job timeout in seconds (default: the spec's ``behavior.timeout_s``,
        else :data:`DEFAULT_TIMEOUT_S`). A job past it is killed and fails.
    retry_failed : bool
        Evaluate again the jobs whose cached result is a failure.
    progress : bool, optional
        Show a progress bar on standard error (default: when it is a terminal).
    stderr : file object, optional
        Standard error of the worker processes (the model's prints).

    Returns
    -------
    EvaluationResult

    Raises
    ------
    BehaviorError
        If the model cannot be loaded (here or in a worker); a
        :class:`~markovsys.errors.ModelSpecError` pointing at ``behavior.model``
        when the model comes from the spec.
    SpecError
        If the spec has no ``behavior`` section and no model is given.
    """
    return evaluate_designs(
        chain, [design], model, executor=executor, workers=workers, scheduler=scheduler,
        cache=cache, timeout_s=timeout_s, retry_failed=retry_failed, progress=progress,
        stderr=stderr)[0]


def evaluate_designs(chain: Chain, designs: Sequence[Mapping[str, Any] | None],
                     model: str | BehaviorModel | None = None, *,
                     executor: str | Executor = "processes", workers: int | None = None,
                     scheduler: str | None = None,
                     cache: str | os.PathLike | ResultCache | None = None,
                     timeout_s: float | None = None, retry_failed: bool = False,
                     progress: bool | None = None, stderr=None) -> tuple[EvaluationResult, ...]:
    """Evaluate every state of ``chain`` for several designs in one pass.

    The jobs of all designs (unique pairs of design and relevant failed modes)
    run together, so a design study -- the 23 designs x 8 states of [Agte2010]_
    -- keeps every worker busy instead of waiting at the end of each design.

    Parameters
    ----------
    chain : Chain
    designs : sequence of mapping or None
        Design variables of each design; ``None`` is the spec's ``behavior.design``.
    model, executor, workers, scheduler, cache, timeout_s, retry_failed, progress, stderr
        As for :func:`evaluate`.

    Returns
    -------
    tuple of EvaluationResult
        One per design, in order (``elapsed_s`` is the time of the whole pass).
    """
    spec = chain.spec
    if timeout_s is None and spec.behavior is not None:
        timeout_s = spec.behavior.timeout_s
    if timeout_s is None:
        timeout_s = DEFAULT_TIMEOUT_S
    if timeout_s is not None and not timeout_s > 0:
        raise EvaluationError(f"the timeout must be > 0 s, got {timeout_s!r}")
    m, ref = spec_model(spec) if model is None else model_ref(model, spec)
    options, spec_design = _options(chain)
    plans = [plan_jobs(chain, m, options, spec_design if d is None else dict(d)) for d in designs]
    unique: dict[str, Job] = {}
    for jobs in plans:
        for j in jobs:
            unique.setdefault(j.key, j)
    start = time.monotonic()

    own_cache = cache is not None and not isinstance(cache, ResultCache)
    db = ResultCache(cache) if own_cache else cache
    try:
        known = db.get_many(unique) if db is not None else {}
        todo = [j for j in unique.values()
                if j.key not in known or needs_retry(known[j.key], timeout_s, retry_failed)]
        results: dict[str, tuple[CachedResult, bool]] = {
            k: (r, True) for k, r in known.items()}
        described = ""
        if todo:
            ex = executor if isinstance(executor, Executor) else make_executor(
                executor, workers=workers, scheduler=scheduler, stderr=stderr)
            described = ex.describe()
            tasks = [Task(i, dict(j.failed_modes), dict(j.design), options)
                     for i, j in enumerate(todo)]
            bar = Progress(len(todo), label=f"evaluating {m.name}", enabled=progress)
            try:
                stream = ex.imap(ref, tasks, timeout_s)
                try:
                    for out in stream:
                        job = todo[out.job_id]
                        if out.fatal:
                            raise BehaviorError(f"cannot run the model {m.name!r} in a worker "
                                                f"process: {out.message}")
                        res = CachedResult(job.key, m.name, m.version, out.status,
                                           dict(out.metrics), out.series, out.message,
                                           out.elapsed_s, dict(job.failed_modes),
                                           failure=out.failure)
                        if db is not None:
                            db.put(res)
                        results[job.key] = (res, False)
                        bar.update(failed=not out.ok)
                finally:
                    stream.close()
            finally:
                bar.close()
                if not isinstance(executor, Executor):
                    ex.close()
    finally:
        if own_cache:
            db.close()
    elapsed = time.monotonic() - start
    cache_path = None if db is None else getattr(db, "path", None)
    return tuple(_result(chain, m, jobs, results, elapsed, described, cache_path)
                 for jobs in plans)


def _result(chain, m, jobs, results, elapsed, described, cache_path) -> EvaluationResult:
    states = []
    for job in jobs:
        res, cached = results[job.key]
        for i in job.states:
            states.append(StateResult(i, chain.labels[i], res.status, dict(res.metrics),
                                      res.series, res.message, res.failure, job.key, cached,
                                      res.elapsed_s))
    if chain.truncated is not None:
        states.append(StateResult(chain.truncated, chain.labels[chain.truncated], "truncated",
                                  {}, message="not evaluated: the truncated state space"))
    states.sort(key=lambda s: s.index)
    n_failed = sum(1 for j in jobs if not results[j.key][0].ok)
    n_evaluated = sum(1 for j in jobs if not results[j.key][1])
    return EvaluationResult(m.name, m.version, tuple(states), tuple(jobs),
                            len(jobs) - n_evaluated, n_evaluated, n_failed, elapsed, described,
                            cache_path)
