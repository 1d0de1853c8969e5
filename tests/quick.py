"""Two ways to make a test quicker without changing what it checks (issue 26, item 7).

* :func:`jobs_in_process`: every executor the code makes from a name, the command line's
  ``serial`` and ``processes`` too, runs its jobs in this process (the ``inprocess``
  executor). For the ``table`` model and pure-Python models where the worker processes
  are not the subject: a worker takes about 0.3 s of CPU and up to a second to start, a
  job of the table model 60 us. A result does not depend on where it was computed
  (``tests/test_evaluation.py`` compares the executors); tests of isolation, timeouts,
  crashes, the workers' environment and the executors themselves keep real workers.
* :func:`undrawn_figures`: figures are made but not rasterised; ``Figure.savefig`` writes
  the 8-byte PNG signature (:data:`PNG_SIGNATURE`). For tests that check no PNG: drawing
  is most of the time of a small run or study. The tests of the reports' figures draw.

``tests/conftest.py`` offers both as fixtures of the same names; ``tests/golden.py`` uses
them for its cases.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

#: what :func:`undrawn_figures` writes for a figure
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@contextlib.contextmanager
def jobs_in_process() -> Iterator[None]:
    """Executors made by name run their jobs in process (a Dask one is left alone)."""
    from markovsys.evaluation import executors

    make = executors.make_executor

    def in_process(name: str = "processes", *, stderr: Any = None,
                   scheduler: str | None = None, **kwargs: Any) -> executors.Executor:
        if scheduler or name == "dask":
            return make(name, stderr=stderr, scheduler=scheduler, **kwargs)
        return make("inprocess", stderr=stderr)

    executors.make_executor = in_process
    try:
        yield
    finally:
        executors.make_executor = make


@contextlib.contextmanager
def undrawn_figures() -> Iterator[None]:
    """``Figure.savefig`` writes :data:`PNG_SIGNATURE` instead of drawing."""
    from matplotlib.figure import Figure

    savefig = Figure.savefig

    def signature_only(fig: Figure, fname: Any, **_ignored: Any) -> None:
        if hasattr(fname, "write"):
            fname.write(PNG_SIGNATURE)
        else:
            with open(fname, "wb") as f:
                f.write(PNG_SIGNATURE)

    Figure.savefig = signature_only  # type: ignore[method-assign, assignment]
    try:
        yield
    finally:
        Figure.savefig = savefig  # type: ignore[method-assign]
