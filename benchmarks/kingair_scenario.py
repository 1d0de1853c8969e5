"""Benchmark: one King Air climbing-turn run against bare JSBSim stepping.

Both sides fly the same aircraft folder (the baseline design; AVL and the XML
build are cached, so they are not timed) for the same 90 s at the scenario's
rate (``DEFAULT_SETTINGS.rate_hz``):

* **scenario**: :func:`behavior.kingair.scenario.run_scenario` for one state
  -- model load, trimmed start (the trim itself is cached per process and
  timed separately), propeller spin-up, 90 s of steps with the controllers in
  JSBSim, 10 Hz sampling and loss checks, metrics;
* **bare**: a new ``FGFDMExec``, ``load_model``, ``run_ic`` and as many
  ``fdm.run()`` calls with no controller checks or Python work.

Targets: scenario <= 1.5 x bare and <= 0.5 s per run (issue 4), <= 1.2 x bare
(issue 12).

Usage::

    python benchmarks/kingair_scenario.py [--repeat 5] [--state left_engine.failed ...]
"""

from __future__ import annotations

import argparse
import statistics
import time

import jsbsim

from behavior.kingair import model
from behavior.kingair import scenario as sc
from behavior.kingair.aircraft_xml import AIRCRAFT_NAME


def bare_run(folder, steps: int, rate_hz: float) -> float:
    """Seconds for load + run_ic + ``steps`` plain ``fdm.run()`` calls."""
    t0 = time.perf_counter()
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(folder))
    fdm.set_debug_level(0)
    fdm.set_dt(1.0 / rate_hz)  # before the load, as the scenario does
    fdm.load_model(AIRCRAFT_NAME)
    fdm["ic/h-sl-ft"] = 5000.0
    fdm["ic/vc-kts"] = 140.0
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    run = fdm.run
    for _ in range(steps):
        run()
    return time.perf_counter() - t0


def scenario_run(folder, modes) -> float:
    t0 = time.perf_counter()
    sc.run_scenario(folder, modes)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--state", nargs="*", default=[], help="failed modes (default: none)")
    ap.add_argument("--cache-dir", default=None)
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    folder = model.build_aircraft(None, args.cache_dir)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    sc.trim_aircraft(folder)
    t_trim = time.perf_counter() - t0
    rate_hz = sc.DEFAULT_SETTINGS.rate_hz
    steps = int(round(sc.DEFAULT_SETTINGS.duration_s * rate_hz))

    scen, bare = [], []
    for _ in range(args.repeat):  # interleaved so both see the same machine state
        scen.append(scenario_run(folder, args.state))
        bare.append(bare_run(folder, steps, rate_hz))
    s_med, b_med = statistics.median(scen), statistics.median(bare)
    print(f"aircraft folder      : {folder}")
    print(f"build (cached?)      : {t_build:.3f} s   trim (once per design): {t_trim:.3f} s")
    print(f"state                : {args.state or 'nominal'}, {steps} steps at {rate_hz:g} Hz, "
          f"{args.repeat} repeats (median)")
    print(f"scenario run         : {s_med:.3f} s  (min {min(scen):.3f})")
    print(f"bare JSBSim stepping : {b_med:.3f} s  (min {min(bare):.3f})")
    print(f"ratio scenario/bare  : {s_med / b_med:.2f}  (targets <= 1.5, issue 12 <= 1.2; run <= 0.5 s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
