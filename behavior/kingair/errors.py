"""Exceptions of the King Air 200 behavioural model [Agte2010]_.

Every error raised on purpose by :mod:`behavior.kingair` derives from
:class:`KingAirError`, so a caller can catch the whole model with one clause;
it is a :class:`markovsys.errors.BehaviorError`, so the engine's single
exception root covers the model too. The errors of the input checks,
:class:`DesignError` and :class:`OptionsError`, are also subclasses of
:class:`ValueError`, as the behavioural-model protocol asks of
``check_design`` and ``check_options``.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

from markovsys.errors import BehaviorError

__all__ = ["KingAirError", "DesignError", "OptionsError", "WeightsError", "AeroError"]


class KingAirError(BehaviorError):
    """Root of the King Air model's exceptions."""


class DesignError(KingAirError, ValueError):
    """A design mapping has unknown names or values outside their valid range."""


class OptionsError(KingAirError, ValueError):
    """The model's options have an unknown key or a bad value.

    Attributes
    ----------
    key : str or None
        The offending option (the engine reports the error at
        ``behavior.options.<key>``).
    """

    key: str | None = None


class WeightsError(KingAirError):
    """The weights build-up cannot produce a consistent mission weight."""


class AeroError(KingAirError):
    """The vortex-lattice (AVL) analysis failed or returned non-finite values."""
