"""Layer 1, the spec: the YAML format, its JSON Schema and loading with file/line/key errors.

Imports only :mod:`markovsys.errors` and :mod:`markovsys.labels`.
"""

from .load import (BehaviorSpec, Cascade, CascadeTarget, ClassSpec, Component, Interval, Mission,
                   Mode, Spec, StateSpaceOptions, load_spec, loads_spec, spec_from_mapping,
                   spec_schema)

__all__ = ["BehaviorSpec", "Cascade", "CascadeTarget", "ClassSpec", "Component", "Interval",
           "Mission", "Mode", "Spec", "StateSpaceOptions", "load_spec", "loads_spec",
           "spec_from_mapping", "spec_schema"]
