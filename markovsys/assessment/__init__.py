"""Layer 5, assessing the system: classification of the states, class probabilities,
expected performance EG (eq. 2), expected availability EA (eq. 1), their rate
sensitivities and the importance of the failure modes [Agte2010]_; reliability
measures (MTTF, first-passage reliability, steady-state availability and failure
frequency) and importance measures (Birnbaum, Fussell-Vesely, RAW, RRW,
criticality) on the chain; and what
reports draw (class curves, closed forms).

Imports the layers below (spec, chain, solvers, evaluation).

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from .._lazy import lazy_exports

_WHERE = {
    **dict.fromkeys(["Assessment", "IntervalResult", "assess", "classify_states",
                     "mission_averages"], "assess"),
    **dict.fromkeys(["check_metrics", "class_names", "classify"], "classify"),
    **dict.fromkeys(["availability", "class_probabilities", "expected_availability",
                     "expected_performance", "performance_vector", "reliability",
                     "unknown_probability"], "metrics"),
    **dict.fromkeys(["ImportanceMeasures", "importance_measures", "loss_class_of"],
                    "importance"),
    **dict.fromkeys(["SteadyState", "first_passage_probability", "mean_time_to",
                     "steady_state_measures"], "reliability"),
    **dict.fromkeys(["AvailabilitySensitivity", "ModeImportance", "RateSensitivity",
                     "availability_sensitivities", "importance_ranking",
                     "rate_sensitivities"], "sensitivity"),
}
__getattr__, __dir__ = lazy_exports(__name__, _WHERE, globals())

__all__ = ["Assessment", "IntervalResult", "assess", "classify_states", "mission_averages",
           "check_metrics", "class_names", "classify", "availability", "class_probabilities",
           "expected_availability", "expected_performance", "performance_vector", "reliability",
           "unknown_probability", "AvailabilitySensitivity", "ModeImportance", "RateSensitivity",
           "availability_sensitivities", "importance_ranking", "rate_sensitivities",
           "ImportanceMeasures", "importance_measures", "loss_class_of", "SteadyState",
           "first_passage_probability", "mean_time_to", "steady_state_measures"]
