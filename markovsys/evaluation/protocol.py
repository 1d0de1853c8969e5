"""The worker protocol: what a job is, what becomes of it, how both travel between the
client and a worker process, and the worker's loop.

A worker process (``python -m markovsys.evaluation._worker``) reads ``(ModelRef, Task)``
frames on its standard input and answers on a pipe of its own (the model's prints
never reach it):

* ``("started", job_id, fingerprint)`` once it has loaded the model and begins the job;
* ``("done", Outcome)`` when the job has ended, the outcome carrying the fingerprint
  (:func:`~markovsys.evaluation.fingerprint.model_fingerprint`) of the code that ran it.

The fingerprint is computed by the worker when it imports the model, so a worker
started after the model's files were edited reports the new code's fingerprint and the
client can refuse to store its result under the old one (issue 28, item 2 (c)).

A frame is an 8-byte big-endian length and a pickle. The client reads at most
:data:`MAX_FRAME_BYTES` and accepts only the two message shapes above: anything else on
the pipe (a model that wrote to it) fails that job and its worker is killed.

Whatever the model writes to its standard output or error (Python or C level) goes
through a pipe that the worker copies to its own standard error, at most
:data:`~markovsys.evaluation.defaults.LOG_CAP_BYTES` per job, so that a chatty model
cannot grow ``evaluation.log`` without bound.
"""

from __future__ import annotations

import os
import pickle
import signal
import struct
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field, replace
from typing import IO, Any, Mapping

from ..errors import BehaviorError, ProtocolError
from .defaults import LOG_CAP_BYTES
from .plugins import (BehaviorModel, InvalidNote, InvalidResult, is_environment_error,
                      normalize_result)
from .record import Record

__all__ = ["Task", "Outcome", "run_task", "read_frame", "write_frame", "ProtocolError",
           "MAX_FRAME_BYTES", "worker_main"]

#: The largest frame the client reads (a result with its time series is far smaller).
MAX_FRAME_BYTES = 1 << 30

_HEADER = struct.Struct(">Q")


@dataclass(frozen=True)
class Task:
    """One job as sent to a worker: the relevant failed modes, the design and the options."""

    job_id: int
    failed_modes: Mapping[str, int]
    design: Mapping[str, Any]
    options: Mapping[str, Any]


@dataclass(frozen=True)
class Outcome(Record):
    """What became of one job: its :class:`~markovsys.evaluation.record.Record` and
    which job it was.

    Attributes
    ----------
    job_id : int
        Keyword-only.
    fatal : bool
        The run must stop, and such outcomes are never cached: the job never
        started (the model could not be loaded in the worker, or the worker died
        or hung before the job began), or the model broke the protocol in a way
        every run would repeat (an invalid note, failure ``invalid``).
    fingerprint : str
        The fingerprint of the model code that ran the job, as the process that ran
        it computed it (empty when no model was loaded).
    """

    job_id: int = field(kw_only=True)
    fatal: bool = field(default=False, kw_only=True)
    fingerprint: str = field(default="", kw_only=True)


def failed(job_id, failure, message, elapsed_s=0.0, fatal=False, fingerprint="") -> Outcome:
    """A failed :class:`Outcome`."""
    return Outcome("failed", {}, None, message, failure, elapsed_s, job_id=job_id, fatal=fatal,
                   fingerprint=fingerprint)


def _where(tb) -> str:
    frames = traceback.extract_tb(tb)
    if not frames:
        return ""
    f = frames[-1]
    return f" (at {os.path.basename(f.filename)}:{f.lineno} in {f.name})"


def run_task(model: BehaviorModel, task: Task) -> Outcome:
    """Evaluate ``task`` with ``model`` in this process, catching every failure.

    Parameters
    ----------
    model : BehaviorModel
    task : Task

    Returns
    -------
    Outcome
        ``failed`` with the exception (type, message, where it was raised) or
        the reason the result is invalid, ``fatal`` for an invalid note
        (:class:`~markovsys.evaluation.plugins.InvalidNote`); never raises.

    Examples
    --------
    >>> from markovsys.evaluation.table_model import TableModel
    >>> run_task(TableModel(), Task(0, {}, {}, {"default": {"g": 1.0}})).metrics
    {'g': 1.0}
    >>> run_task(TableModel(), Task(1, {}, {}, {})).failure
    'error'
    """
    start = time.perf_counter()
    try:
        raw = model.evaluate(dict(task.failed_modes), dict(task.design), dict(task.options))
    except Exception as exc:  # noqa: BLE001 - fault isolation: any failure is one job's
        return failed(task.job_id, "environment" if is_environment_error(exc) else "error",
                      f"{type(exc).__name__}: {exc}{_where(exc.__traceback__)}",
                      time.perf_counter() - start)
    elapsed = time.perf_counter() - start
    try:
        ev = normalize_result(raw)
    except InvalidNote as exc:
        return failed(task.job_id, "invalid", f"invalid note: {exc}", elapsed, fatal=True)
    except InvalidResult as exc:
        return failed(task.job_id, "invalid", f"invalid result: {exc}", elapsed)
    return Outcome("ok", ev.metrics, ev.series, "", "", elapsed, ev.note, job_id=task.job_id)


# ------------------------------------------------------------------ framing
def write_frame(fh: IO[bytes], obj: object) -> None:
    """Write ``obj`` as one frame."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    fh.write(_HEADER.pack(len(data)) + data)
    fh.flush()


def _read_exact(fh, n: int) -> bytes | None:
    chunks = []
    while n:
        b = fh.read(min(n, 1 << 20))
        if not b:
            return None
        chunks.append(b)
        n -= len(b)
    return b"".join(chunks)


def read_frame(fh: IO[bytes]) -> Any:
    """The next object on ``fh``; ``None`` at the end of the stream.

    Raises
    ------
    ProtocolError
        For a length over :data:`MAX_FRAME_BYTES` or a body that does not unpickle.
    """
    head = _read_exact(fh, _HEADER.size)
    if head is None:
        return None
    (n,) = _HEADER.unpack(head)
    if n > MAX_FRAME_BYTES:
        raise ProtocolError(f"a frame of {n} bytes announced (at most {MAX_FRAME_BYTES})")
    body = _read_exact(fh, n)
    if body is None:
        return None
    try:
        return pickle.loads(body)
    except Exception as exc:  # noqa: BLE001 - any garbage is a protocol error
        raise ProtocolError(f"a frame that does not unpickle ({type(exc).__name__}: "
                            f"{exc})") from None


def checked_message(msg, job_id: int):
    """``msg`` if it is a message of the protocol about job ``job_id``.

    Raises
    ------
    ProtocolError
    """
    if isinstance(msg, tuple) and len(msg) == 3 and msg[0] == "started" \
            and msg[1] == job_id and isinstance(msg[2], str):
        return msg
    if isinstance(msg, tuple) and len(msg) == 2 and msg[0] == "done" \
            and isinstance(msg[1], Outcome) and msg[1].job_id == job_id:
        return msg
    raise ProtocolError(f"a message that is not of the protocol ({type(msg).__name__})")


# ------------------------------------------------------------------ worker side
class _CappedLog(threading.Thread):
    """Copies the model's output from a pipe to ``fd``, at most ``cap`` bytes per job."""

    def __init__(self, read_fd: int, fd: int, cap: int):
        super().__init__(daemon=True)
        self._read_fd, self._fd, self._cap = read_fd, fd, cap
        self._lock = threading.Lock()
        self._count = 0
        self._dropped = 0

    def new_job(self) -> None:
        """Start counting for the next job (saying how much of the last one was dropped)."""
        with self._lock:
            if self._dropped:
                self._write(f"[markovsys: {self._dropped} more bytes of the model's output "
                            f"for that job dropped]\n".encode())
            self._count = self._dropped = 0

    def _write(self, data: bytes) -> None:
        try:
            os.write(self._fd, data)
        except OSError:
            pass

    def run(self) -> None:
        while True:
            try:
                data = os.read(self._read_fd, 1 << 16)
            except OSError:
                return
            if not data:
                return
            with self._lock:
                room = max(0, self._cap - self._count)
                if room:
                    self._write(data[:room])
                if len(data) > room:
                    if not self._dropped:
                        self._write(f"\n[markovsys: the model's output for this job passed "
                                    f"{self._cap} bytes; the rest is dropped]\n".encode())
                    self._dropped += len(data) - room
                self._count += len(data)


def _die_with_parent() -> None:
    """Ask Linux to kill this worker when its parent dies (no-op elsewhere)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


def _capture_output() -> tuple[Any, _CappedLog]:
    """The protocol's pipe (the original standard output), and the thread that copies
    the model's output (file descriptors 1 and 2) to the original standard error."""
    out = os.fdopen(os.dup(1), "wb", buffering=0)
    log_fd = os.dup(2)
    r, w = os.pipe()
    os.dup2(w, 1)
    os.dup2(w, 2)
    os.close(w)
    cap = int(os.environ.get("MARKOVSYS_LOG_CAP_BYTES", LOG_CAP_BYTES))
    capper = _CappedLog(r, log_fd, cap)
    capper.start()
    return out, capper


def _load(ref, models: dict):
    """``(model, fingerprint)`` of ``ref``, loaded once per worker."""
    from .fingerprint import model_fingerprint

    if ref not in models:
        model = ref.load()
        models[ref] = (model, model_fingerprint(model, ref.name))
    return models[ref]


def worker_main() -> None:
    """The loop of a worker process: read (ref, task); write ("started", id, fingerprint)
    and ("done", outcome)."""
    parent = os.getppid()
    _die_with_parent()
    if os.getppid() != parent:  # parent died before prctl took effect
        return
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    out, capper = _capture_output()
    try:
        _loop(out, capper)
    except BaseException:
        traceback.print_exc()
        raise
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)  # the pipe's last write ends: the copying thread sees its end
        os.dup2(null, 2)
        capper.join(1.0)  # the model's last output reaches the log before the worker exits


def _loop(out, capper: _CappedLog) -> None:
    inp = sys.stdin.buffer
    models: dict = {}
    while True:
        msg = read_frame(inp)
        if msg is None:
            return
        ref, task = msg
        capper.new_job()
        try:
            model, fp = _load(ref, models)
        except BehaviorError as exc:
            write_frame(out, ("done", failed(task.job_id, "error", str(exc), fatal=True)))
            continue
        except Exception as exc:  # noqa: BLE001
            write_frame(out, ("done", failed(task.job_id, "error",
                                             f"{type(exc).__name__}: {exc}", fatal=True)))
            continue
        write_frame(out, ("started", task.job_id, fp))
        outcome = run_task(model, task)
        sys.stdout.flush()
        sys.stderr.flush()
        write_frame(out, ("done", replace(outcome, fingerprint=fp)))
