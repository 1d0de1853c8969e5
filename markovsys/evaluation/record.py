"""The one record of a behavioural evaluation, and its three contexts.

A behavioural run ends in a :class:`Record`: its status, metrics, optional time
series, why it failed, and the model's note. The same record travels the whole
way, extended with the context of each stage:

* :class:`markovsys.evaluation.executors.Outcome` -- as an executor returns it
  (``job_id``, ``fatal``);
* :class:`markovsys.evaluation.cache.CachedResult` -- as the cache stores it
  (``key``, ``model``, ``version``, ``failed_modes``, ``created_utc``);
* :class:`markovsys.evaluation.runner.StateResult` -- as a state of the chain
  sees it (``index``, ``label``, ``job``, ``cached``).

Each context adds keyword-only fields; the record's fields are defined once, here.

Examples
--------
>>> r = Record("ok", {"flow": 2.0})
>>> r.ok, r.failure
(True, '')
>>> Record("failed", {}, message="boom", failure="error").ok
False
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Mapping, Sequence

__all__ = ["Record", "STATUSES", "FAILURES"]

#: Values of :attr:`Record.status` (``truncated`` only for the state beyond ``max_events``).
STATUSES = ("ok", "failed", "truncated")
#: Values of :attr:`Record.failure`: the model raised, returned a bad or non-finite
#: result, ran past its timeout, or crashed its worker process; ``environment``: it
#: raised an error of its environment, not of the state (never cached).
FAILURES = ("", "error", "invalid", "timeout", "crash", "environment")


@dataclass(frozen=True)
class Record:
    """What one behavioural run gave.

    Attributes
    ----------
    status : {"ok", "failed", "truncated"}
    metrics : mapping of str to float
        Empty unless ``ok``.
    series : mapping of str to sequence of float, or None
        Time series for plots.
    message : str
        Why the run failed (empty when ``ok``).
    failure : str
        Kind of failure, one of :data:`FAILURES`.
    elapsed_s : float
        Wall time of the run (up to the kill, for a timeout).
    note : str or None
        The model's explanation of the run (:attr:`markovsys.Evaluation.note`), one
        line; ``None`` when it gave none.
    """

    status: str
    metrics: Mapping[str, float]
    series: Mapping[str, Sequence[float]] | None = None
    message: str = ""
    failure: str = ""
    elapsed_s: float = 0.0
    note: str | None = None

    @property
    def ok(self) -> bool:
        """Whether the run gave metrics."""
        return self.status == "ok"

    def record(self) -> "Record":
        """The bare record, without the context of a subclass."""
        return Record(**{f.name: getattr(self, f.name) for f in fields(Record)})
