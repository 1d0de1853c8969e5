"""Behavioural models shipped with markovsys.

Each sub-package is one model that the engine calls once per Markov state; the
King Air 200 climbing-turn model lives in :mod:`behavior.kingair` [Agte2010]_.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997, 51st AIAA/ASME/ASCE/AHS/ASC Structures, Structural Dynamics,
   and Materials Conference, 2010.
"""
