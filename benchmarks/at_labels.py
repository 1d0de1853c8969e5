"""Benchmark: ``Solution.at(t)`` against the solve on 65,536-state general-path chains.

Issue 29 item 5: the eager ``at()`` wrote the 65,536 labels of a 65,536-state
chain (one :func:`markovsys.labels.aggregated_label` call per state) and a dict
of them, which took longer than the solve. ``at()`` now returns a lazy mapping
(:class:`markovsys.solvers._states.StateProbabilities`). For each model this
prints, on a fresh chain each time (labels are cached per chain):

* *build*, *solve*: ``build_chain`` and ``solve`` (method forced to the general
  path: ``uniformization`` for ``indep-16``, ``auto`` -- Krylov -- for ``stiff-16``);
* *old at*: the eager code as it was, re-run here (labels one state at a time,
  then ``dict(zip(labels, map(float, row)))``);
* *at*: the new ``at()``; *at+get*: ``at()`` and one lookup by label;
* *to_dict*: ``at(t).to_dict()``, every label written by the bulk writer;
* the ratios of *old at*, *at+get* and *to_dict* to *solve*.

Models are those of ``benchmarks/ctmc_vs_storm.py`` (``indep-16``: 16 independent
repairable components; ``stiff-16``: 16 with chained cascades, no product form).

Measured (2-core machine, shared; 2026-12-22)::

    model  states method         build s solve s old at s  at s     at+get s to_dict s
    indep-16 65536 uniformization  0.118   0.627    0.633  0.000009 0.008386  0.222
    stiff-16 65536 krylov          0.239  61.668    0.406  0.000022 0.005666  0.262

old at / solve = 1.01 on indep-16; at + one lookup / solve = 0.013 (the lookup
builds the code index once per chain, about 8 ms); to_dict / solve = 0.35.
``stiff-16`` is not in the default list (its Krylov solve takes a minute here).

Usage::

    python benchmarks/at_labels.py [--models indep-16 stiff-16]
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))


def old_at(sol, t):
    """The eager ``Solution.at`` before issue 29 item 5 (labels written per state)."""
    from markovsys.labels import TRUNCATED, aggregated_label

    chain, keys = sol.chain, sol.chain.mode_keys
    labels = [TRUNCATED if i == chain.space.truncated
              else aggregated_label(chain.space.counts[i], keys) for i in range(chain.n_states)]
    row = sol.probabilities[sol._row(t)]
    return dict(zip(labels, map(float, row)))


def measure(name: str) -> dict:
    import markovsys as ms
    from ctmc_vs_storm import model_spec

    spec, times = model_spec(name)
    method = "uniformization" if name.startswith("indep-") else "auto"
    t, label = times[-1], None
    out: dict = {}

    def fresh():
        t0 = time.perf_counter()
        chain = ms.build_chain(spec)
        t1 = time.perf_counter()
        sol = ms.solve(chain, times, method=method)
        out["build"], out["solve"] = t1 - t0, time.perf_counter() - t1
        out["method"], out["states"] = sol.method, chain.n_states
        return sol

    sol = fresh()
    label = sol.chain.labels[sol.chain.n_states // 3]
    sol = fresh()
    t0 = time.perf_counter()
    eager = old_at(sol, t)
    out["old_at"] = time.perf_counter() - t0
    sol = fresh()
    t0 = time.perf_counter()
    lazy = sol.at(t)
    out["at"] = time.perf_counter() - t0
    value = lazy[label]
    out["at_get"] = time.perf_counter() - t0
    assert value == eager[label]
    sol = fresh()
    t0 = time.perf_counter()
    full = sol.at(t).to_dict()
    out["to_dict"] = time.perf_counter() - t0
    assert full == eager and list(full) == list(eager)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", nargs="+", default=["indep-16"])
    args = ap.parse_args(argv)
    import markovsys.chain.generator  # noqa: F401  (imports before the clock, as in
    import markovsys.solvers.numeric  # noqa: F401   ctmc_vs_storm.py)

    print(f"{'model':10} {'states':>7} {'method':>14} {'build s':>8} {'solve s':>8} "
          f"{'old at s':>9} {'at s':>9} {'at+get s':>9} {'to_dict s':>9} "
          f"{'old/solve':>9} {'at+get/solve':>12} {'to_dict/solve':>13}")
    for name in args.models:
        r = measure(name)
        print(f"{name:10} {r['states']:>7} {r['method']:>14} {r['build']:8.3f} {r['solve']:8.3f} "
              f"{r['old_at']:9.3f} {r['at']:9.6f} {r['at_get']:9.6f} {r['to_dict']:9.3f} "
              f"{r['old_at'] / r['solve']:9.2f} {r['at_get'] / r['solve']:12.5f} "
              f"{r['to_dict'] / r['solve']:13.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
