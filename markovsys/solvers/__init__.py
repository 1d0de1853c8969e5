"""Layer 3, solving the chain: numerical transient and steady-state solutions, closed forms
(sympy) and exact rate sensitivities, on one private matrix-exponential kernel.

Imports the chain and spec layers. The symbolic solver loads sympy on first use.
"""

from .._lazy import lazy_exports
from ..errors import SymbolicError  # noqa: F401 (defined with every error, no sympy needed)

_WHERE = {
    **dict.fromkeys(["IntervalAverages", "Solution", "interval_averages", "solve",
                     "steady_state"], "numeric"),
    **dict.fromkeys(["BatchSolution", "solve_batch"], "batch"),
    **dict.fromkeys(["SymbolicSolution", "format_symbolic", "solve_symbolic"], "symbolic"),
}
__getattr__, __dir__ = lazy_exports(__name__, _WHERE, globals())

__all__ = ["IntervalAverages", "Solution", "interval_averages", "solve", "steady_state",
           "BatchSolution", "solve_batch",
           "SymbolicError", "SymbolicSolution", "format_symbolic", "solve_symbolic"]
