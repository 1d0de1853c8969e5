"""Benchmark: ``markovsys explain`` against ``markovsys validate`` on the same spec (issue 16).

The target: explain answers within 1 s for a state of the King Air spec and of
a 65,536-state spec. The bare baseline is ``markovsys validate`` on the same
spec: loading the spec and building its chain (and, for a spec with a
``behavior`` section, loading the model), the cost every command pays. Both
commands run as fresh processes, back to back, ``--repeat`` times each (best
time kept), and the ratio explain / validate is printed. In process, the
build and the chain part of explain (:func:`markovsys.chain.explain.explain_state`)
are timed separately.

Cases:

* ``king-air``: ``specs/king-air-200.yaml`` (8 states), the three-failure state,
  with ``--cache`` pointing at an empty result cache, so that explain also
  loads the JSBSim model, fingerprints its code and looks the state's result
  up (the whole class path, without a run);
* ``indep-16``: 16 independent repairable single-unit components,
  ``max_events: null``: 65,536 states, 1,048,576 transitions; the state of
  all 16 failed (16! = 2.1e13 shortest paths, every state on them) and a
  state of three failed.

Usage::

    python benchmarks/explain_speed.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)

KING_AIR = os.path.join(ROOT, "specs", "king-air-200.yaml")
KING_AIR_STATE = "rudder.stuck+left_engine.failed+ailerons.stuck"


def indep_spec(n: int) -> str:
    comps = "\n".join(f"  - {{name: c{i}, modes: [{{name: failed, rate: {1e-4 * (1 + i % 3)}, "
                      f"repair_rate: 0.1}}]}}" for i in range(n))
    return (f"markovsys: 1\nname: indep-{n}\ntime_unit: h\ncomponents:\n{comps}\n"
            "state_space: {max_events: null}\n")


def wall(argv: list[str], repeat: int) -> float:
    """Best wall time of ``python -m markovsys ARGV`` in a fresh process."""
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "markovsys", *argv], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t)
    return best


def in_process(path: str, label: str) -> tuple[int, float, float]:
    """States, build time and explain_state time (best of three) in this process."""
    import markovsys as ms
    from markovsys.chain.explain import explain_state

    t = time.perf_counter()
    chain = ms.build_chain(ms.load_spec(path))
    build = time.perf_counter() - t
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        explain_state(chain, label)
        best = min(best, time.perf_counter() - t)
    return chain.n_states, build, best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each command (best kept)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        from markovsys.evaluation.cache import ResultCache

        empty = os.path.join(tmp, "empty.cache.sqlite")
        ResultCache(empty).close()
        big = os.path.join(tmp, "indep-16.yaml")
        with open(big, "w", encoding="utf-8") as fh:
            fh.write(indep_spec(16))
        cases = [("king-air", KING_AIR, KING_AIR_STATE, ["--cache", empty]),
                 ("indep-16 all", big, "+".join(f"c{i}.failed" for i in range(16)), []),
                 ("indep-16 three", big, "c3.failed+c7.failed+c11.failed", [])]
        print(f"{'case':<16} {'states':>7} {'build':>7} {'explain':>8} | {'validate':>9} "
              f"{'explain':>8} {'ratio':>6}")
        print("-" * 72)
        for name, path, label, extra in cases:
            n, build, chain_part = in_process(path, label)
            base = wall(["validate", path], args.repeat)
            ours = wall(["explain", path, label, *extra], args.repeat)
            print(f"{name:<16} {n:>7} {build:>7.3f} {chain_part:>8.3f} | {base:>9.3f} "
                  f"{ours:>8.3f} {ours / base:>6.2f}")
    print("in process: build = build_chain, explain = explain_state (s); "
          "commands: wall time of a fresh process (s), best of", args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
