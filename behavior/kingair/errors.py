"""Exceptions of the King Air 200 behavioural model [Agte2010]_.

Every error raised on purpose by :mod:`behavior.kingair` derives from
:class:`KingAirError`, so a caller can catch the whole model with one clause;
it is a :class:`markovsys.errors.BehaviorError`, so the engine's single
exception root covers the model too.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

from markovsys.errors import BehaviorError

__all__ = ["KingAirError", "DesignError", "WeightsError", "AeroError"]


class KingAirError(BehaviorError):
    """Root of the King Air model's exceptions."""


class DesignError(KingAirError):
    """A design mapping has unknown names or values outside their valid range."""


class WeightsError(KingAirError):
    """The weights build-up cannot produce a consistent mission weight."""


class AeroError(KingAirError):
    """The vortex-lattice (AVL) analysis failed or returned non-finite values."""
