"""Executors that run behavioural-model jobs: in process, serial, local processes, Dask.

Each job is one behavioural run of [Agte2010]_ (one state, one design). Except with
``inprocess``, jobs run in *worker processes* that markovsys starts itself (``python -m
markovsys.evaluation._worker``, :mod:`markovsys.evaluation.protocol`), never in the
calling process, so that

* a job that runs past its timeout is really stopped: its worker -- and every
  process the model forked, the worker's process group -- is killed (``SIGKILL``)
  and replaced, and the rest of the run goes on;
* a model that crashes the interpreter (a segfault in a simulator, ``os._exit``)
  or writes garbage into the protocol fails that one job, not the run;
* whatever the model prints goes to the worker's standard error (a log file
  when the run gives one, at most
  :data:`~markovsys.evaluation.defaults.LOG_CAP_BYTES` per job), not into the protocol;
* every result says which code computed it (the model's fingerprint, as the worker
  computed it when it imported the model).

The executors differ in where the jobs run:

``inprocess``
    In the calling process, one at a time, without isolation
    (:class:`InProcessExecutor`): for library calls on the table model and
    pure-Python models, and the tests.
``serial``
    One worker process, one job at a time.
``processes`` (the default)
    ``workers`` worker processes (default: one per core) on this machine.
``dask``
    Jobs are Dask ``distributed`` tasks; each task hands its job to a worker
    process owned by the Dask worker thread (so timeouts still kill). Without a
    ``scheduler`` address a ``LocalCluster`` is started; with one, an existing
    cluster is used (its workers need markovsys and the model installed, and
    the spec's folder on a shared file system for a ``module:attr`` model).
    Dask unpickles what its scheduler sends: use only a trusted cluster, over TLS
    across machines (:class:`DaskExecutor`).

The timeout of a job starts when its worker has loaded the model and begins
the evaluation, so interpreter start-up and model import do not count.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import atexit
import contextlib
import ipaddress
import os
import select
import signal
import subprocess
import sys
import threading
import time
import warnings
import weakref
from collections import deque
from typing import IO, Any, Iterable, Iterator
from urllib.parse import urlsplit

from ..errors import EvaluationError, InsecureSchedulerWarning
from .defaults import EXECUTORS
from .plugins import ModelRef
from .protocol import (Outcome, ProtocolError, Task, checked_message, failed as _failed,
                       read_frame as _read_frame, run_task, write_frame as _write_frame)

__all__ = ["Task", "Outcome", "Executor", "InProcessExecutor", "SerialExecutor",
           "ProcessExecutor", "DaskExecutor", "make_executor", "run_task", "EXECUTORS",
           "STARTUP_ALLOWANCE_S", "InsecureSchedulerWarning"]


#: Time a worker may take to start and load the model before its job counts as timed out.
STARTUP_ALLOWANCE_S = 300.0


# ------------------------------------------------------------------ parent side
_ALL_WORKERS: "weakref.WeakSet[_Worker]" = weakref.WeakSet()


def _close_all() -> None:
    for w in list(_ALL_WORKERS):
        w.kill()


atexit.register(_close_all)


def _worker_env() -> dict:
    """This environment, with the folder that holds the ``markovsys`` package on
    PYTHONPATH unless it is site-packages (a source checkout or editable install is
    found either way)."""
    import site

    env = dict(os.environ)
    # this file is <root>/markovsys/evaluation/executors.py
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    sites = {os.path.abspath(p) for p in site.getsitepackages() + [site.getusersitepackages()]}
    if here not in sites:
        env["PYTHONPATH"] = here + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH")
                                    else "")
    return env


def _exited(pid: int) -> bool:
    """Whether process ``pid`` (a child) has exited, without reaping it: while it is a
    zombie its process id, and so its process group id, cannot be reused."""
    try:
        return os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
    except ChildProcessError:
        return True


class _Worker:
    """A worker process and the job it is running.

    The worker leads a process group of its own, so that :meth:`kill` also ends the
    processes a model forked (which would otherwise outlive it).
    """

    def __init__(self, stderr: IO[str] | None = None) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "markovsys.evaluation._worker"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=stderr, bufsize=0, env=_worker_env(), close_fds=True,
            start_new_session=True)
        # both are pipes (stdin=PIPE, stdout=PIPE above), never None
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.stdin: IO[bytes] = self.proc.stdin
        self.stdout: IO[bytes] = self.proc.stdout
        self.task: Task | None = None
        self.jobs_done = 0
        self.deadline: float | None = None
        self.timeout_s: float | None = None
        self.started: float | None = None
        self.fingerprint = ""
        self.garbage = ""
        _ALL_WORKERS.add(self)

    def fileno(self) -> int:
        return self.stdout.fileno()

    def alive(self) -> bool:
        return self.proc.returncode is None and not _exited(self.proc.pid)

    def submit(self, ref: ModelRef, task: Task, timeout_s: float | None) -> bool:
        self.task, self.timeout_s, self.started = task, timeout_s, None
        self.deadline = (time.monotonic() + STARTUP_ALLOWANCE_S + timeout_s
                         if timeout_s is not None else None)
        try:
            _write_frame(self.stdin, (ref, task))
        except (BrokenPipeError, OSError):
            return False
        return True

    def receive(self) -> tuple[str, Any] | None:
        """Read one message; ``None`` if the worker died or wrote something that is not
        the protocol (then :attr:`garbage` says what, and :meth:`died` fails the job)."""
        try:
            msg = _read_frame(self.stdout)
            if msg is not None:
                msg = checked_message(msg, self._job_id)
        except ProtocolError as exc:
            self.garbage = str(exc)
            self.kill()
            return None
        except (OSError, EOFError):
            msg = None
        if msg is not None and msg[0] == "started":
            self.started = time.monotonic()
            self.fingerprint = msg[2]
            if self.timeout_s is not None:
                self.deadline = self.started + self.timeout_s
        return msg

    @property
    def _job_id(self) -> int:
        """The id of the job the worker runs (only asked for while it runs one)."""
        assert self.task is not None, "internal: the worker runs no job"
        return self.task.job_id

    def elapsed(self) -> float:
        return time.monotonic() - self.started if self.started is not None else 0.0

    def _failed(self, failure: str, message: str, elapsed_s: float = 0.0,
                fatal: bool = False) -> Outcome:
        return _failed(self._job_id, failure, message, elapsed_s, fatal, self.fingerprint)

    def died(self) -> Outcome:
        if self.garbage:
            what = (f"the worker process wrote something that is not the protocol to its "
                    f"result pipe ({self.garbage}); it was killed")
            if self.started is None:
                return self._failed("crash", what, fatal=True)
            return self._failed("crash", what, self.elapsed())
        deadline = time.monotonic() + 5
        while not _exited(self.proc.pid) and time.monotonic() < deadline:
            time.sleep(0.01)
        self.kill()
        code = self.proc.returncode
        how = (f"killed by signal {-code}" if code is not None and code < 0
               else f"exit code {code}")
        if self.started is None:
            # before the job began: the interpreter or the model's import is at fault, not
            # the job, so this must stop the run instead of being cached as the job's failure
            return self._failed("crash",
                                f"the worker process ({sys.executable} -m "
                                f"markovsys.evaluation._worker) exited before starting the job "
                                f"({how}); see its standard error", fatal=True)
        return self._failed("crash", f"the worker process died during the evaluation ({how})",
                            self.elapsed())

    def timed_out(self) -> Outcome:
        elapsed = self.elapsed()
        self.kill()
        if self.started is None:
            return self._failed("timeout", f"the worker did not start the job within "
                                f"{STARTUP_ALLOWANCE_S:g} s (model import hung?); killed",
                                fatal=True)
        return self._failed("timeout", f"timed out after {self.timeout_s:g} s; the worker "
                            "process was killed", elapsed)

    def run_one(self, ref: ModelRef, task: Task, timeout_s: float | None) -> Outcome:
        """Run one job to its end (used by Dask tasks)."""
        if not self.submit(ref, task, timeout_s):
            return self.died()
        while True:
            wait = None if self.deadline is None else max(0.0, self.deadline - time.monotonic())
            ready, _, _ = select.select([self], [], [], wait)
            if not ready:
                return self.timed_out()
            msg = self.receive()
            if msg is None:
                return self.died()
            if msg[0] == "done":
                self.task = None
                return msg[1]

    def kill(self) -> None:
        """Kill the worker and every process of its group (a model's children too)."""
        if self.proc.returncode is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)  # not yet reaped: still its group
            except OSError:
                pass
        for fh in (self.stdin, self.stdout):
            try:
                fh.close()
            except OSError:
                pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:  # pragma: no cover - SIGKILL does not hang
            pass
        _ALL_WORKERS.discard(self)

    def close(self) -> None:
        """Let an idle worker exit (end of input), then kill what is left of its group."""
        try:
            self.stdin.close()
        except OSError:
            pass
        deadline = time.monotonic() + 2
        while not _exited(self.proc.pid) and time.monotonic() < deadline:
            time.sleep(0.01)
        self.kill()


class Executor:
    """Runs :class:`Task` objects and yields their :class:`Outcome` as they finish.

    Use as a context manager, or call :meth:`close`.
    """

    name = "executor"
    workers = 1

    def imap(self, ref: ModelRef, tasks: Iterable[Task],
             timeout_s: float | None = None) -> Iterator[Outcome]:
        """Yield the outcome of every task, in order of completion."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the executor's resources."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def describe(self) -> str:
        """A short description, e.g. ``processes (2 workers)``."""
        return f"{self.name} ({self.workers} worker{'s' if self.workers != 1 else ''})"


class InProcessExecutor(Executor):
    """Jobs run in this process, one at a time, without isolation.

    No process starts (a job of the table model takes about 60 us here against 0.66 s
    for a worker process to start), so this is the executor for library calls on the
    built-in ``table`` model and on pure-Python models that cannot crash the interpreter
    or hang -- the tests' default. It gives the same results as the process executors
    but not their protection: a model that segfaults or calls ``os._exit`` takes this
    process with it, and a job that runs past its timeout is not stopped (it fails with
    ``timeout`` once it returns, as it would have with a worker process). The model's
    prints go to ``stderr`` (the run's log), not to standard output.

    Parameters
    ----------
    stderr : file object, optional
        Where the model's prints go (default: ``sys.stderr``).
    """

    name = "inprocess"

    def __init__(self, stderr: IO[str] | None = None) -> None:
        self._stderr = stderr

    def describe(self) -> str:
        return "inprocess (no worker process)"

    def imap(self, ref: ModelRef, tasks: Iterable[Task],
             timeout_s: float | None = None) -> Iterator[Outcome]:
        from .fingerprint import model_fingerprint

        tasks = list(tasks)
        try:
            model = ref.load()
            fp = model_fingerprint(model, ref.name)
        except Exception as exc:  # noqa: BLE001 - as a worker reports a model it cannot load
            if tasks:
                yield _failed(tasks[0].job_id, "error", f"{type(exc).__name__}: {exc}",
                              fatal=True)
            return
        target = self._stderr if self._stderr is not None else sys.stderr
        for task in tasks:
            with contextlib.redirect_stdout(target):
                out = run_task(model, task)
            if timeout_s is not None and out.elapsed_s > timeout_s and not out.fatal:
                out = _failed(task.job_id, "timeout", f"timed out after {timeout_s:g} s "
                              "(in process: the job ran to its end)", out.elapsed_s)
            yield Outcome(out.status, out.metrics, out.series, out.message, out.failure,
                          out.elapsed_s, out.note, job_id=out.job_id, fatal=out.fatal,
                          fingerprint=fp)


class ProcessExecutor(Executor):
    """``workers`` local worker processes (default: one per core).

    Idle workers are kept between calls of :meth:`imap` (so one executor can
    serve many evaluations, e.g. one per design of a study) until :meth:`close`.

    Parameters
    ----------
    workers : int, optional
    stderr : file object or None
        Where the workers' standard error (and the model's prints) go;
        ``None`` inherits this process's.
    """

    name = "processes"

    def __init__(self, workers: int | None = None, stderr: IO[str] | None = None) -> None:
        n = (os.cpu_count() or 1) if workers is None else int(workers)
        if n < 1:
            raise EvaluationError(f"workers must be >= 1, got {workers!r}")
        self.workers = n
        self._stderr = stderr
        self._idle: list[_Worker] = []

    def _take(self) -> _Worker:
        while self._idle:
            w = self._idle.pop()
            if w.alive():
                return w
            w.kill()
        return _Worker(self._stderr)

    def imap(self, ref: ModelRef, tasks: Iterable[Task],
             timeout_s: float | None = None) -> Iterator[Outcome]:
        pending = deque(tasks)
        busy: list[_Worker] = []
        try:
            while pending or busy:
                while pending and len(busy) < self.workers:
                    w = self._take()
                    task = pending.popleft()
                    if w.submit(ref, task, timeout_s):
                        busy.append(w)
                    elif w.jobs_done:
                        # an idle worker that died meanwhile: give the job to a fresh one
                        w.kill()
                        pending.appendleft(task)
                    else:
                        yield w.died()
                        w.kill()
                deadlines = [w.deadline for w in busy if w.deadline is not None]
                wait = max(0.0, min(deadlines) - time.monotonic()) if deadlines else None
                ready, _, _ = select.select(busy, [], [], wait)
                for w in ready:
                    msg = w.receive()
                    if msg is None:
                        busy.remove(w)
                        yield w.died()
                        w.kill()
                    elif msg[0] == "done":
                        busy.remove(w)
                        w.task = None
                        w.jobs_done += 1
                        self._idle.append(w)
                        yield msg[1]
                now = time.monotonic()
                for w in [w for w in busy if w not in ready and w.deadline is not None
                          and w.deadline <= now]:
                    busy.remove(w)
                    yield w.timed_out()
        finally:
            # a worker still busy (the caller stopped early) is killed; idle ones are kept
            for w in busy:
                w.kill()

    def close(self) -> None:
        idle, self._idle = self._idle, []
        for w in idle:
            try:
                w.stdin.close()
            except OSError:
                pass
        for w in idle:
            w.close()


class SerialExecutor(ProcessExecutor):
    """One worker process, one job at a time (still killable on timeout)."""

    name = "serial"

    def __init__(self, stderr: IO[str] | None = None) -> None:
        super().__init__(1, stderr)


_LOCAL = threading.local()


def _dask_task(ref: ModelRef, task: Task, timeout_s: float | None) -> Outcome:
    """A Dask task: run ``task`` in this thread's own worker process."""
    w = getattr(_LOCAL, "worker", None)
    if w is None or not w.alive():
        w = _LOCAL.worker = _Worker()
    out = w.run_one(ref, task, timeout_s)
    if not w.alive():
        _LOCAL.worker = None
    return out


def _is_loopback(address: str) -> bool:
    """Whether a scheduler address names this machine (``localhost``, 127/8, ``::1``)."""
    host = urlsplit(address if "://" in address else f"tcp://{address}").hostname or ""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _security(security):
    """A ``distributed.security.Security`` from ``None``, a Security or its keywords."""
    if security is None or not isinstance(security, dict):
        return security
    from distributed.security import Security

    return Security(**security)


def check_scheduler(scheduler: str, security=None) -> None:
    """Warn (:class:`InsecureSchedulerWarning`) for a scheduler on another host that is
    reached without TLS: Dask workers and the client unpickle what the scheduler sends,
    so whoever can talk to it (or sit between) runs code here."""
    tls = scheduler.startswith("tls://") or security is not None
    if not tls and not _is_loopback(scheduler):
        warnings.warn(f"the Dask scheduler {scheduler} is on another host and is reached "
                      "without TLS: Dask unpickles what the scheduler sends, so use only a "
                      "cluster you trust, over tls:// with --tls-ca-file, --tls-cert and "
                      "--tls-key", InsecureSchedulerWarning, stacklevel=3)


class DaskExecutor(Executor):
    """Jobs as Dask ``distributed`` tasks.

    Dask moves tasks and results as pickles, and a pickle runs code when it is loaded:
    the client and every worker trust the scheduler and each other. Use only a cluster
    you trust; across machines, reach it over TLS (a ``tls://`` address and
    ``security``). A scheduler on another host without TLS gives an
    :class:`InsecureSchedulerWarning`.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``, ``tls://host:8786``);
        without it a ``LocalCluster`` with ``workers`` single-threaded workers is
        started and closed again by :meth:`close`.
    workers : int, optional
        Workers of the local cluster (default: one per core).
    processes : bool
        Whether the local cluster's workers are processes (``False``: threads
        of this process; each still runs its jobs in a worker process).
    security : distributed.security.Security or mapping, optional
        Dask's TLS options, e.g. ``{"tls_ca_file": ..., "tls_client_cert": ...,
        "tls_client_key": ..., "require_encryption": True}`` (default: Dask's
        configuration, ``distributed.comm.tls``).

    Raises
    ------
    EvaluationError
        If ``distributed`` is not installed, the scheduler cannot be reached, or what
        answers at its address is not a Dask scheduler.
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 processes: bool = True, security: Any = None) -> None:
        try:
            import distributed
        except ImportError:
            raise EvaluationError("the dask executor needs the 'distributed' package: "
                                  "pip install 'markovsys[dask]'") from None
        self._cluster = None
        try:
            if scheduler:
                check_scheduler(scheduler, security)
                kw = {} if security is None else {"security": _security(security)}
                self._client = distributed.Client(scheduler, timeout="30s", **kw)
            else:
                n = (os.cpu_count() or 1) if workers is None else int(workers)
                self._cluster = distributed.LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=processes,
                    dashboard_address=None)
                self._client = distributed.Client(self._cluster)
        except Exception as exc:  # noqa: BLE001 - a non-Dask server gives anything at all
            if self._cluster is not None:
                self._cluster.close()
            raise EvaluationError(f"cannot connect to the Dask scheduler {scheduler!r}: "
                                  f"{_connect_error(exc)}") from None
        info = self._client.scheduler_info()
        self.workers = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()) or 1
        rpc = self._client.scheduler
        assert rpc is not None  # a client that gave scheduler_info is connected
        self.address = rpc.address
        self._as_completed = distributed.as_completed

    def describe(self) -> str:
        where = "local cluster" if self._cluster is not None else self.address
        return f"dask ({where}, {self.workers} thread{'s' if self.workers != 1 else ''})"

    def imap(self, ref: ModelRef, tasks: Iterable[Task],
             timeout_s: float | None = None) -> Iterator[Outcome]:
        futures = {}
        for task in tasks:
            fut = self._client.submit(_dask_task, ref, task, timeout_s, pure=False,
                                      key=f"markovsys-job-{task.job_id}-{os.urandom(4).hex()}")
            futures[fut] = task.job_id
        try:
            for fut in self._as_completed(list(futures)):
                try:
                    yield fut.result()
                except Exception as exc:  # noqa: BLE001 - a dead Dask worker fails one job
                    yield _failed(futures[fut], "crash",
                                  f"the Dask task failed: {type(exc).__name__}: {exc}")
        finally:
            for fut in futures:
                if not fut.done():
                    fut.cancel()

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def _connect_error(exc: Exception) -> str:
    """Why connecting failed, in words: a server that is not a Dask scheduler breaks
    Dask's framing (``struct.error``, a frame length of exabytes), not the connection."""
    if isinstance(exc, (OSError, TimeoutError)):
        return f"{type(exc).__name__}: {exc}"
    return (f"what answers there does not speak Dask's protocol ({type(exc).__name__}: "
            f"{str(exc)[:200]}); is it a Dask scheduler, and does it use TLS "
            "(tls:// and the --tls-* options)?")


def make_executor(name: str = "processes", *, workers: int | None = None,
                  scheduler: str | None = None, stderr: IO[str] | None = None,
                  dask_processes: bool = True, security: Any = None) -> Executor:
    """The executor called ``name``.

    Parameters
    ----------
    name : {"inprocess", "serial", "processes", "dask"}
        A ``scheduler`` address implies ``dask``.
    workers : int, optional
        Worker processes (``processes``) or local-cluster workers (``dask``).
    scheduler : str, optional
        Dask scheduler address.
    stderr : file object, optional
        Standard error of local worker processes (the model's prints).
    dask_processes : bool
        Process (``True``) or thread workers for the local Dask cluster.
    security : distributed.security.Security or mapping, optional
        Dask's TLS options (:class:`DaskExecutor`).

    Raises
    ------
    EvaluationError
        For an unknown name, or a scheduler with another executor than dask.

    Examples
    --------
    >>> make_executor("inprocess").describe()
    'inprocess (no worker process)'
    """
    if scheduler:
        if name in ("serial", "inprocess"):
            raise EvaluationError(f"a Dask scheduler ({scheduler}) needs the dask executor, "
                                  f"not {name}")
        name = "dask"
    if name == "inprocess":
        return InProcessExecutor(stderr)
    if name == "serial":
        return SerialExecutor(stderr)
    if name == "processes":
        return ProcessExecutor(workers, stderr)
    if name == "dask":
        return DaskExecutor(scheduler, workers, dask_processes, security)
    raise EvaluationError(f"unknown executor {name!r}; expected one of {', '.join(EXECUTORS)}")
