"""Beechcraft Super King Air 200 behavioural model [Agte2010]_.

The integrated aircraft model of [Agte2010]_ (their Figure 2) as a chain of
disciplines, each a function of typed inputs to typed outputs:

``design`` (Table 1 variables) -> ``geometry`` (derived dimensions) ->
``weights`` (component weights, c.g., inertias) -> ``aero`` (AVL derivatives
and drag polar) -> ``propulsion`` (PT6A-41 + feathering propeller) ->
``aircraft_xml`` (JSBSim aircraft folder) -> ``scenario`` (the 90 s climbing
turn, metrics).

The typed hand-over objects between disciplines are in :mod:`behavior.kingair.data`.
"""
