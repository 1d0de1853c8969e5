"""How behavioural runs are executed: one frozen :class:`Execution`, passed as ``execution=``.

Every verb that runs the behavioural model (:func:`~markovsys.evaluate`,
:func:`~markovsys.run`, :func:`~markovsys.study`, :func:`~markovsys.optimize`,
:func:`~markovsys.workflows.uncertainty.uncertainty`, the OpenMDAO component) takes the
same one argument instead of seven keywords: where the jobs run (executor, workers,
scheduler and its TLS options), the result cache, the per-job timeout, whether failures
are retried, the progress display and the log of the models' output.

A workflow opens the execution once (:meth:`Execution.open`): one executor serves all of
its evaluations (every design, the series runs, the surrogate's training designs) and
is closed at its end; an :class:`~markovsys.evaluation.executors.Executor` object given
as ``executor`` is used as it is and left open.

Examples
--------
>>> import markovsys as ms
>>> ex = ms.Execution(executor="inprocess", timeout_s=60.0)
>>> ex.executor, ex.timeout_s, ms.Execution.of("serial").executor
('inprocess', 60.0, 'serial')
>>> try:
...     ms.Execution(executor="threads")
... except ms.EvaluationError as exc:
...     print(exc)
unknown executor 'threads'; expected one of inprocess, serial, processes, dask
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, replace
from typing import IO, Any, Iterator

from ..errors import EvaluationError
from .defaults import EXECUTORS

__all__ = ["Execution", "INPROCESS"]


@dataclass(frozen=True)
class Execution:
    """Where and how the behavioural runs are executed.

    Attributes
    ----------
    executor : {"inprocess", "serial", "processes", "dask"} or Executor
        ``processes`` (the default, and the command line's): worker processes, so
        that a timeout kills and a crash fails one state; ``inprocess``: in this
        process, without isolation (for the table model and pure-Python models);
        an :class:`~markovsys.evaluation.executors.Executor` object is used as it is
        and left open.
    workers : int, optional
        Worker processes, or workers of a local Dask cluster (default: one per core).
    scheduler : str, optional
        Address of a Dask scheduler (implies ``executor="dask"``). Dask unpickles what
        the scheduler sends: use only a trusted cluster, over TLS across machines.
    security : distributed.security.Security or mapping, optional
        Dask's TLS options (``tls_ca_file``, ``tls_client_cert``, ``tls_client_key``,
        ``require_encryption``).
    cache : path or ResultCache, optional
        Where results are kept (``None``: nothing is kept between runs).
    timeout_s : float, optional
        Per-job timeout in seconds (default: the spec's ``behavior.timeout_s``, else
        :data:`~markovsys.evaluation.defaults.DEFAULT_TIMEOUT_S`).
    retry_failed : bool
        Evaluate again the jobs whose cached result is a failure.
    progress : bool, optional
        A progress bar on standard error (default: when it is a terminal).
    log : file object, optional
        Where the models' output goes (the workers' standard error); a workflow
        with an ``out`` folder writes it to ``out/evaluation.log`` instead.
    """

    executor: Any = "processes"
    workers: int | None = None
    scheduler: str | None = None
    security: Any = None
    cache: Any = None
    timeout_s: float | None = None
    retry_failed: bool = False
    progress: bool | None = None
    log: Any = None

    def __post_init__(self):
        if isinstance(self.executor, str) and self.executor not in EXECUTORS:
            raise EvaluationError(f"unknown executor {self.executor!r}; expected one of "
                                  f"{', '.join(EXECUTORS)}")
        if self.workers is not None and (isinstance(self.workers, bool)
                                         or not isinstance(self.workers, int)
                                         or self.workers < 1):
            raise EvaluationError(f"workers must be >= 1, got {self.workers!r}")
        if self.timeout_s is not None and not (isinstance(self.timeout_s, (int, float))
                                               and 0 < self.timeout_s < math.inf):
            raise EvaluationError(f"the timeout must be > 0 s and finite, got "
                                  f"{self.timeout_s!r}")

    @classmethod
    def of(cls, execution: "Execution | str | None") -> "Execution":
        """``execution`` as an :class:`Execution`: ``None`` is the default, a name or an
        :class:`~markovsys.evaluation.executors.Executor` object the executor."""
        if execution is None:
            return cls()
        if isinstance(execution, cls):
            return execution
        from .executors import Executor

        if isinstance(execution, (str, Executor)):
            return cls(executor=execution)
        raise EvaluationError(f"execution must be an Execution, an executor name or an "
                              f"Executor, got {type(execution).__name__}")

    def replace(self, **changes: Any) -> "Execution":
        """A copy with ``changes``."""
        return replace(self, **changes)

    @contextlib.contextmanager
    def open(self, log: IO[str] | None = None) -> Iterator["Execution"]:
        """This execution with one executor for all its evaluations, closed at the end.

        The executor starts when the first job needs it (nothing starts when every
        result is in the cache). An executor object given stays open.

        Parameters
        ----------
        log : file object, optional
            The models' output (default: :attr:`log`).
        """
        from .executors import Executor

        log = self.log if log is None else log
        if isinstance(self.executor, Executor):
            yield replace(self, log=log)
            return
        ex = _Deferred(self, log)
        try:
            yield replace(self, executor=ex, log=log)
        finally:
            ex.close()


def _make(execution: Execution, log):
    from .executors import make_executor

    return make_executor(execution.executor, workers=execution.workers,
                         scheduler=execution.scheduler, stderr=log,
                         security=execution.security)


class _Deferred:
    """An executor made on first use (see :meth:`Execution.open`)."""

    def __init__(self, execution: Execution, log):
        self._execution, self._log, self._ex = execution, log, None

    def _get(self):
        if self._ex is None:
            self._ex = _make(self._execution, self._log)
        return self._ex

    def imap(self, ref, tasks, timeout_s=None):
        return self._get().imap(ref, tasks, timeout_s)

    def describe(self) -> str:
        return self._get().describe()

    def close(self) -> None:
        if self._ex is not None:
            self._ex.close()
            self._ex = None


def executor_of(execution: Execution, log=None):
    """``(executor, owned)``: the executor of ``execution`` (made from its name when it is
    not open, then ``owned`` is true and the caller closes it)."""
    from .executors import Executor

    ex = execution.executor
    if isinstance(ex, (Executor, _Deferred)):
        return ex, False
    return _make(execution, execution.log if log is None else log), True


#: Jobs in this process (:class:`~markovsys.evaluation.executors.InProcessExecutor`).
INPROCESS = Execution(executor="inprocess")
