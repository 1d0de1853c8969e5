"""Measures of a fault tree's CTMC: unreliability, class probabilities, MTTF.

The chain comes from :func:`markovsys.chain.faulttree.build_tree_chain`. The
transient distribution ``p(t) = p0 exp(Q t)`` is computed with the solver's
dense kernel :func:`markovsys.solvers.numeric.expm_generator` (scaling and
squaring of scipy's Padé ``expm`` [AlMohy2009]_, projected on the stochastic
matrices) up to :data:`DENSE_MAX_STATES` states and with
:func:`scipy.sparse.linalg.expm_multiply` [AlMohy2011]_ above. The mean time to
failure is the expected time to absorption, ``p0_T (-Q_TT)^-1 1`` over the
transient states, and infinite when the top event may never fail (a ``pand``
made fail-safe), as in Storm-dft.

References
----------
.. [AlMohy2009] A. H. Al-Mohy, N. J. Higham, "A new scaling and squaring algorithm
   for the matrix exponential", SIAM J. Matrix Anal. Appl. 31(3), 970-989, 2009.
.. [AlMohy2011] A. H. Al-Mohy, N. J. Higham, "Computing the action of the matrix
   exponential", SIAM J. Sci. Comput. 33(2), 488-511, 2011.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse import csgraph

from ..chain.faulttree import OPERATIONAL, TreeChain
from ..errors import SolverError
from .numeric import expm_generator

__all__ = [
    "DENSE_MAX_STATES",
    "TreeResult",
    "analyze_tree",
    "tree_mttf",
    "tree_transient",
    "tree_unreliability",
]

#: Chains up to this many states are solved with the dense kernel.
DENSE_MAX_STATES = 200


@dataclass(frozen=True)
class TreeResult:
    """What :func:`analyze_tree` computed.

    Attributes
    ----------
    times : tuple of float
    unreliability : tuple of float
        P(top event failed by t), per time.
    class_probabilities : mapping of str to tuple of float
        P(the state is of the class at t), per class (worst first, then ``operational``).
    mttf : float
        Mean time to the top event, in ``time_unit`` (``inf`` if it may never fail).
    n_states, n_transitions : int
    """

    times: tuple[float, ...]
    unreliability: tuple[float, ...]
    class_probabilities: Mapping[str, tuple[float, ...]]
    mttf: float
    n_states: int
    n_transitions: int


def _times(times: Sequence[float]) -> np.ndarray:
    t = np.asarray(list(times), dtype=float)
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(t < 0):
        raise SolverError(f"times must be finite and >= 0, got {list(times)!r}")
    return t


def tree_transient(chain: TreeChain, times: Sequence[float]) -> np.ndarray:
    """State probabilities at each time, shape ``(len(times), n_states)``.

    Examples
    --------
    >>> import markovsys as ms
    >>> from markovsys.chain.faulttree import build_tree_chain
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: one
    ... fault_tree: {top: a, events: [{name: a, rate: 0.5}]}
    ... ''')
    >>> p = tree_transient(build_tree_chain(spec.fault_tree), [2.0])
    >>> bool(abs(p[0, 1] - (1 - np.exp(-1.0))) < 1e-15)
    True
    """
    t = _times(times)
    q, p0 = chain.generator, chain.initial
    out = np.empty((t.size, chain.n_states))
    dense = chain.n_states <= DENSE_MAX_STATES
    q_used = q.toarray() if dense else q.T.tocsr()  # converted once, not per time
    for i, ti in enumerate(t):
        if ti == 0.0:
            out[i] = p0
        elif dense:
            out[i] = p0 @ expm_generator(q_used, float(ti))
        else:
            out[i] = spla.expm_multiply(q_used * float(ti), p0)
    return np.clip(out, 0.0, 1.0)


def tree_unreliability(chain: TreeChain, times: Sequence[float]) -> np.ndarray:
    """P(top event failed by t) at each time."""
    p = tree_transient(chain, times)
    if chain.absorbing is None:
        return np.zeros(p.shape[0])
    return p[:, chain.absorbing].copy()


def tree_mttf(chain: TreeChain) -> float:
    """Mean time to the top event, ``inf`` when it may never fail.

    Examples
    --------
    >>> import markovsys as ms
    >>> from markovsys.chain.faulttree import build_tree_chain
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: pair
    ... fault_tree:
    ...   top: t
    ...   events: [{name: a, rate: 1.0}, {name: b, rate: 1.0}]
    ...   gates: [{name: t, type: and, inputs: [a, b]}]
    ... ''')
    >>> tree_mttf(build_tree_chain(spec.fault_tree))  # 1/2 + 1
    1.5
    """
    a = chain.absorbing
    p0 = chain.initial
    if a is None:
        return math.inf
    n = chain.n_states
    q = chain.generator
    # every state is reachable from an initial one (the generator builds no other):
    # the MTTF is finite iff every state can reach the failed top event
    graph = (q != 0).astype(np.int8)
    back = np.zeros(n, dtype=bool)
    back[csgraph.breadth_first_order(graph.T.tocsr(), a, return_predecessors=False)] = True
    if not back.all():
        return math.inf
    keep = np.flatnonzero(np.arange(n) != a)
    if keep.size == 0 or p0[keep].sum() == 0.0:
        return 0.0
    sub = -q[keep][:, keep]
    tau = spla.spsolve(sp.csc_matrix(sub), np.ones(keep.size))
    return float(p0[keep] @ np.atleast_1d(tau))


def analyze_tree(chain: TreeChain, times: Sequence[float]) -> TreeResult:
    """Unreliability and class probabilities at ``times``, and the MTTF."""
    t = _times(times)
    p = tree_transient(chain, times)
    names = [c.name for c in chain.tree.classes] + [OPERATIONAL]
    probs = {}
    for name in names:
        mask = chain.class_mask(name)
        probs[name] = tuple(float(x) for x in p[:, mask].sum(axis=1))
    unrel = p[:, chain.absorbing] if chain.absorbing is not None else np.zeros(t.size)
    q = chain.generator
    n_tr = int(q.nnz - np.count_nonzero(q.diagonal()))
    return TreeResult(tuple(float(x) for x in t), tuple(float(x) for x in unrel), probs,
                      tree_mttf(chain), chain.n_states, n_tr)
