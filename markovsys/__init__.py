"""markovsys: reliability-first behavioural-Markov modelling [Agte2010]_.

The flow is a chain of verbs, each callable on its own:
``load_spec -> build_chain -> solve -> evaluate -> assess -> report``; ``run``
does all of them for one design and ``study`` for every design of a study.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, "A Simulation-based Design
   Model for Analysis and Optimization of Multi-State Aircraft Performance",
   AIAA 2010-2997.
"""

from ._version import __version__
from .assessment.assess import Assessment, IntervalResult, assess
from .assessment.importance import importance_measures
from .assessment.reliability import mean_time_to, steady_state_measures
from .assessment.metrics import (availability, class_probabilities, expected_availability,
                                 expected_performance, performance_vector, reliability,
                                 unknown_probability)
from .chain.generator import Chain, State, build_chain
from .errors import (BehaviorError, ChainError, EvaluationError, MarkovsysError, MetricsError,
                     SolverError, SpecError)
from .evaluation.contract import ModelMetric, ModelVariable
from .evaluation.plugins import Evaluation
from .evaluation.runner import EvaluationResult, evaluate
from .solvers.numeric import IntervalAverages, Solution, interval_averages, solve, steady_state
from .spec.load import Spec, load_spec, loads_spec, spec_from_mapping

# sympy, matplotlib and the workflows take a while to import: these load on first use,
# so that the CLI and every evaluation worker start without them.
_LAZY = {"SymbolicError": "solvers.symbolic", "SymbolicSolution": "solvers.symbolic",
         "format_symbolic": "solvers.symbolic", "solve_symbolic": "solvers.symbolic",
         "run": "workflows.run", "RunResult": "workflows.run", "study": "workflows.study",
         "StudyResult": "workflows.study",
         "report": "reports.run_report", "study_report": "reports.study_report"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        value = getattr(module, {"report": "write_report",
                                 "study_report": "write_study_report"}.get(name, name))
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "__version__",
    "load_spec", "loads_spec", "spec_from_mapping", "Spec",
    "build_chain", "Chain", "State",
    "solve", "Solution", "interval_averages", "IntervalAverages", "steady_state",
    "SymbolicError", "SymbolicSolution", "format_symbolic", "solve_symbolic",
    "evaluate", "EvaluationResult", "Evaluation", "ModelMetric", "ModelVariable",
    "assess", "Assessment", "IntervalResult", "mean_time_to", "steady_state_measures",
    "importance_measures",
    "availability", "class_probabilities", "expected_availability", "expected_performance",
    "performance_vector", "reliability", "unknown_probability",
    "report", "study_report", "run", "RunResult", "study", "StudyResult",
    "MarkovsysError", "SpecError", "ChainError", "SolverError", "MetricsError",
    "BehaviorError", "EvaluationError",
]
