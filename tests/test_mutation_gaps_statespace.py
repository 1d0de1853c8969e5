"""Gaps in the tests of markovsys.chain.statespace found by mutation testing
(``benchmarks/mutation.py``)."""

import pytest

import markovsys as ms

SPEC = """markovsys: 1
name: dormant
components:
  - {name: gen, modes: [{name: failed, rate: 2.0}]}
  - name: pump
    requires: [gen]
    modes: [{name: failed, rate: 3.0, dormant_factor: 0.25}]
"""


@pytest.mark.parametrize("method", ["vectorized", "reference"])
def test_the_dormant_factor_scales_the_rate_while_inoperative(method):
    from markovsys.chain.statespace import enumerate_states

    spec = ms.loads_spec(SPEC)
    space = enumerate_states(spec, method=method)
    modes = [m.key for m in spec.modes]

    def label(row):
        return "+".join(k for k, n in zip(modes, space.counts[row]) if n) or "nominal"

    rates = {(label(r), label(c)): float(q) for r, c, q in zip(space.rows, space.cols, space.rates)}
    assert rates[("nominal", "pump.failed")] == 3.0                   # operative: the full rate
    assert rates[("gen.failed", "gen.failed+pump.failed")] == 0.75    # inoperative: 0.25 x 3
    assert rates[("pump.failed", "gen.failed+pump.failed")] == 2.0
