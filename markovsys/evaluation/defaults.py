"""The evaluation layer's defaults that the command line shows before it loads anything:
executor names and the per-job timeout (a leaf module, so ``markovsys --help`` and
``markovsys explain`` start without the runner)."""

__all__ = ["EXECUTORS", "DEFAULT_TIMEOUT_S"]

#: Names accepted by :func:`markovsys.evaluation.executors.make_executor`.
EXECUTORS = ("serial", "processes", "dask")

#: Per-job timeout when neither the caller nor ``behavior.timeout_s`` sets one, so that a
#: hung model never hangs a run.
DEFAULT_TIMEOUT_S = 3600.0
