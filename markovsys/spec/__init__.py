"""Layer 1, the spec: the YAML format, its JSON Schema and loading with file/line/key errors.

The ``study:`` section is validated here too, into a :class:`StudyConfig`
(``Spec.study``); :mod:`markovsys.workflows.study` runs it.

Imports only :mod:`markovsys.errors` and :mod:`markovsys.labels`.
"""

from .load import (BehaviorSpec, Cascade, CascadeTarget, ClassSpec, Component, Interval, Mission,
                   Mode, Spec, StateSpaceOptions, load_spec, loads_spec, spec_from_mapping,
                   spec_schema)
from .study import (BASELINE, DesignVariable, SectionContext, SeriesPlot, StudyConfig,
                    design_names,
                    study_config, study_from_mapping)

__all__ = ["BehaviorSpec", "Cascade", "CascadeTarget", "ClassSpec", "Component", "Interval",
           "Mission", "Mode", "Spec", "StateSpaceOptions", "load_spec", "loads_spec",
           "spec_from_mapping", "spec_schema",
           "BASELINE", "DesignVariable", "SectionContext", "SeriesPlot", "StudyConfig",
           "design_names",
           "study_config", "study_from_mapping"]
