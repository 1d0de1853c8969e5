"""A test behavioural model with declared metric bounds, for ``--tolerance`` tests.

``Bounded`` returns ``g`` in [0, 100], an arbitrary but deterministic value of
the failed modes (from a CRC of the state's label, so that neighbouring states
differ), and ``flow = 10 - failed units`` clipped at 0 (declared [0, 10]); the
option ``log`` names a file to which it appends one line per evaluation, so tests
count the runs instead of timing them. ``HalfBounded`` declares only the low
bound of ``g``.
"""

import zlib

from faulty import _label  # this folder is on the path of the tests that load these models

from markovsys.evaluation.contract import ModelMetric

__all__ = ["Bounded", "HalfBounded", "TooTight"]


class Bounded:
    """``g`` in [0, 100] from the state's label; ``flow`` in [0, 10]."""

    name = "bounded"
    version = "1"
    accepts_any_mode = True
    metrics = {"g": ModelMetric("", 0.0, 100.0, "arbitrary, from the label"),
               "flow": ModelMetric("kg/s", 0.0, 10.0, "10 minus the failed units")}

    def evaluate(self, failed_modes, design, options):
        label = _label(failed_modes)
        log = options.get("log")
        if log:
            with open(log, "a", encoding="utf-8") as fh:
                fh.write(label + "\n")
        units = sum(failed_modes.values())
        g = 0.0 if not failed_modes else 100.0 * (zlib.crc32(label.encode()) % 1001) / 1000
        return {"g": 100.0 if units == 0 else g, "flow": max(0.0, 10.0 - units)}


class HalfBounded(Bounded):
    """As :class:`Bounded`, but ``g`` declares no high bound."""

    name = "half-bounded"
    metrics = {"g": ModelMetric("", 0.0, None), "flow": ModelMetric("kg/s", 0.0, 10.0)}


class TooTight(Bounded):
    """As :class:`Bounded`, but declares ``g`` in [0, 50]: a broken contract."""

    name = "too-tight"
    metrics = {"g": ModelMetric("", 0.0, 50.0), "flow": ModelMetric("kg/s", 0.0, 10.0)}
