"""Layer 3, solving the chain: numerical transient and steady-state solutions, closed forms
(sympy) and exact rate sensitivities, on one private matrix-exponential kernel.

Imports the chain and spec layers. The symbolic solver loads sympy on first use.
"""

from .numeric import IntervalAverages, Solution, interval_averages, solve, steady_state

_LAZY = {"SymbolicError": "symbolic", "SymbolicSolution": "symbolic",
         "format_symbolic": "symbolic", "solve_symbolic": "symbolic"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["IntervalAverages", "Solution", "interval_averages", "solve", "steady_state",
           "SymbolicError", "SymbolicSolution", "format_symbolic", "solve_symbolic"]
