"""Test behavioural models: one that fails on demand, and ones that cannot be used.

``Faulty`` computes ``g = g0 - penalty * (failed units)`` and ``spare = units
left``; the options choose states (by label) for which it raises, hangs,
returns NaN or kills its process, and a file to which it appends one line per
evaluation (label and process id), so tests can count evaluations. ``done_log``
gets the label once the evaluation has finished; ``kill_parent_for`` kills the
worker's parent (a Dask worker) once, the first time, leaving ``kill_marker``
(the two process ids).
"""

import math
import os
import signal
import time

__all__ = ["Faulty", "FaultyV2", "NoEvaluate", "Picky", "WithSeries"]


def _label(failed_modes):
    return "+".join(k if n == 1 else f"{k}*{n}" for k, n in sorted(failed_modes.items())) \
        or "nominal"


class Faulty:
    """Raises, hangs, returns NaN or crashes for the states named in the options."""

    name = "faulty"
    version = "1"
    reacts_to = None

    def evaluate(self, failed_modes, design, options):
        label = _label(failed_modes)
        log = options.get("log")
        if log:
            with open(log, "a", encoding="utf-8") as fh:
                fh.write(f"{label} {os.getpid()} {self.version}\n")
        if label in options.get("raise_for", ()):
            raise RuntimeError(f"model blew up for {label}")
        if label in options.get("hang_for", ()):
            time.sleep(3600)
        if label in options.get("crash_for", ()):
            os._exit(3)
        if label in options.get("kill_parent_for", ()) and not os.path.exists(
                options["kill_marker"]):
            with open(options["kill_marker"], "w", encoding="utf-8") as fh:
                fh.write(f"{os.getppid()} {os.getpid()}\n")
            os.kill(os.getppid(), signal.SIGKILL)
            time.sleep(3600)  # this process dies with its parent (PR_SET_PDEATHSIG)
        if options.get("sleep_s"):
            time.sleep(float(options["sleep_s"]))
        units = sum(failed_modes.values())
        if label in options.get("nan_for", ()):
            return {"g": math.nan, "spare": 0.0}
        g = float(design.get("g0", 100.0)) - float(options.get("penalty", 10.0)) * units
        if options.get("done_log"):
            with open(options["done_log"], "a", encoding="utf-8") as fh:
                fh.write(f"{label}\n")
        return {"g": g, "spare": float(options.get("units", 3)) - units}


class FaultyV2(Faulty):
    """The same model under a new version (for cache invalidation)."""

    version = "2"


class NoEvaluate:
    """Breaks the protocol: no evaluate method."""

    name = "no-evaluate"
    version = "1"


class Picky(Faulty):
    """Reacts only to ``a.failed``."""

    name = "picky"
    reacts_to = ("a.failed",)


class WithSeries(Faulty):
    """Returns a time series with a NaN in it (allowed in series, not in metrics)."""

    name = "with-series"

    def evaluate(self, failed_modes, design, options):
        from markovsys.evaluation.plugins import Evaluation

        metrics = super().evaluate(failed_modes, design, options)
        return Evaluation(metrics, {"time_s": [0.0, 1.0, 2.0], "y": [1.0, math.nan, 3.0]})
