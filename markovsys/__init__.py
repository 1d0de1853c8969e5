"""markovsys: reliability-first behavioural-Markov modelling [Agte2010]_.

The flow is a chain of verbs, each callable on its own:
``load_spec -> build_chain -> solve -> (evaluate) -> metrics -> report``.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from .chain.generator import Chain, State, build_chain
from .errors import (BehaviorError, ChainError, EvaluationError, MarkovsysError, MetricsError,
                     SolverError, SpecError)
from .assessment.metrics import (availability, class_probabilities, expected_availability,
                      expected_performance, performance_vector, reliability, unknown_probability)
from .solvers.numeric import Solution, interval_averages, solve, steady_state
from .spec.load import Spec, load_spec, loads_spec, spec_from_mapping

from ._version import __version__  # noqa: E402

# sympy takes a while to import: the symbolic verbs load on first use, so that the
# CLI and every evaluation worker start without it.
_LAZY = {"SymbolicError": "solvers.symbolic", "SymbolicSolution": "solvers.symbolic",
         "format_symbolic": "solvers.symbolic", "solve_symbolic": "solvers.symbolic"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "Chain", "State", "build_chain",
    "MarkovsysError", "SpecError", "ChainError", "SolverError", "MetricsError",
    "BehaviorError", "EvaluationError",
    "availability", "class_probabilities", "expected_availability", "expected_performance",
    "performance_vector", "reliability", "unknown_probability",
    "Solution", "solve", "interval_averages", "steady_state",
    "Spec", "load_spec", "loads_spec", "spec_from_mapping",
    "SymbolicError", "SymbolicSolution", "format_symbolic", "solve_symbolic",
]
