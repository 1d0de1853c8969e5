"""Layer 5, assessing the system: classification of the states, class probabilities,
expected performance EG (eq. 2), expected availability EA (eq. 1) [Agte2010]_.

Imports the layers below (spec, chain, solvers, evaluation).

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from .classify import check_metrics, class_names, classify
from .metrics import (availability, class_probabilities, expected_availability,
                      expected_performance, performance_vector, reliability, unknown_probability)

__all__ = ["check_metrics", "class_names", "classify", "availability", "class_probabilities",
           "expected_availability", "expected_performance", "performance_vector", "reliability",
           "unknown_probability"]
