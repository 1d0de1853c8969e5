"""Storm (via stormpy) as an independent reference for transient probabilities.

Shared by the tests and the benchmarks: it reads markovsys' PRISM export, lets
Storm build the state space and computes ``P=? [F[t,t] phi]`` for every state.
"""

import os
import tempfile

import numpy as np

from markovsys.export import prism_variable, to_prism


def state_expressions(chain, form):
    """A PRISM expression that holds in exactly each of our states."""
    exprs = []
    for i in range(chain.n_states):
        if form == "explicit":
            exprs.append(f"s={i}")
        elif i == chain.truncated:
            exprs.append("trunc")
        else:
            exprs.append("!trunc & " + " & ".join(
                f"{prism_variable(k)}={int(v)}" for k, v in zip(chain.mode_keys,
                                                               chain.space.counts[i])))
    return exprs


def storm_transient(chain, times, form="auto"):
    """Storm's probability of each of our states at each time, shape (n_times, n_states)."""
    import stormpy

    if form == "auto":
        form = "structured" if (not chain.spec.cascades
                                and chain.spec.state_space.order == "aggregated") else "explicit"
    text = to_prism(chain, form)
    fd, path = tempfile.mkstemp(suffix=".pm")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        prog = stormpy.parse_prism_program(path, prism_compatibility=True)
    finally:
        os.unlink(path)
    exprs = state_expressions(chain, form)
    out = np.empty((len(times), chain.n_states))
    model = None
    for ti, t in enumerate(times):
        props = stormpy.parse_properties(
            ";".join(f"P=? [F[{float(t)!r},{float(t)!r}] {e}]" for e in exprs), prog)
        if model is None:
            model = stormpy.build_model(prog, props)
            assert model.nr_states == chain.n_states, (model.nr_states, chain.n_states)
        init = model.initial_states[0]
        for si, prop in enumerate(props):
            out[ti, si] = stormpy.model_checking(model, prop).get_value(init)
    return out
