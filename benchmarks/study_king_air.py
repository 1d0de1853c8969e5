"""Benchmark: the full ±10 % King Air study of [Agte2010]_, cold and warm.

Runs ``markovsys.workflows.study.study`` on ``specs/king-air-200.yaml`` (23 designs x 8
states = 184 behavioural runs, plus the few runs of the time-series plots)
twice:

* **cold**: an empty result cache *and* an empty aircraft cache
  (``MARKOVSYS_KINGAIR_CACHE`` points to a new folder), so every design's
  weights, AVL aerodynamics and JSBSim files are built and every state flown;
* **warm**: the same study again with both caches full: no behavioural run,
  only cache look-ups, the Markov solution, the sensitivities and the report
  (in the same process, imports done);
* **warm, new process**: ``markovsys study`` as a command, so interpreter
  start-up and every import count too.

* **bare** (side by side, same run): the same 184 (design, state) pairs flown
  by :func:`behavior.kingair.model.simulate` in a plain two-process pool from
  an empty aircraft cache of its own -- the behavioural work alone (AVL, XML,
  JSBSim), with no engine, cache, report or fault isolation.

Prints the wall times, the number of behavioural runs and the ratio cold /
bare. Targets on the 2-core development machine: <= 20 s cold (issue 27; 30 s
in issue 12, 60 s in issue 5), <= 5 s warm. The paper took 11.5 minutes on two
cores.

``--stages`` prints instead the CPU seconds of each stage of the behavioural
work (geometry, weights, AVL, the rest of the aerodynamics, JSBSim files,
design properties, trim, flights), serially in one process; ``--only cold``
and ``--only bare`` run one side each, for a timer that pairs two commands.

Usage::

    python benchmarks/study_king_air.py [--jobs N] [--keep DIR] [--stages] [--only cold|bare]

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SPEC = Path(__file__).resolve().parents[1] / "specs" / "king-air-200.yaml"


def _bare_job(args):
    design, modes = args
    from behavior.kingair import model

    return model.simulate(modes, design).ps_ft_min


def bare(folder: Path, workers: int) -> float:
    """Seconds for the 184 pairs through ``simulate`` in a plain process pool."""
    import itertools
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from behavior.kingair.designs import table1_designs
    from behavior.kingair.scenario import PAPER_MODES

    # the spec's three modes (FAILURE_MODES also holds the extended model's ten,
    # which made this 4,048 pairs instead of 184)
    states = [c for k in range(4) for c in itertools.combinations(PAPER_MODES, k)]
    os.environ["MARKOVSYS_KINGAIR_CACHE"] = str(folder)
    jobs = [(d, m) for d in table1_designs().values() for m in states]  # design-major
    t0 = time.perf_counter()
    # new interpreters, as the study's workers are
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        list(pool.map(_bare_job, jobs, chunksize=8))
    return time.perf_counter() - t0


def stages(folder: Path) -> dict[str, float]:
    """CPU seconds of each stage of the cold study's behavioural work, serially in this
    process: every Table 1 design built stage by stage (geometry, weights, AVL, the rest
    of the aerodynamics, JSBSim files, design properties) and its 8 states flown (trim
    and flights apart), each flight through the plugin's ``evaluate`` as the study's
    workers call it ("run look-ups and notes": what it adds to the flight). Each stage runs on an empty in-process cache, so its first call
    does the work and the later stages find its result."""
    import itertools

    from behavior.kingair import aero, model
    from behavior.kingair import propulsion as prop
    from behavior.kingair import scenario as sc
    from behavior.kingair.designs import table1_designs
    from behavior.kingair.geometry import geometry
    from behavior.kingair.scenario import PAPER_MODES
    from behavior.kingair.weights import mass_properties

    states = [c for k in range(4) for c in itertools.combinations(PAPER_MODES, k)]
    totals: dict[str, float] = {}

    def timed(stage: str, func, *args, **kwargs):
        t0 = time.process_time()
        out = func(*args, **kwargs)
        totals[stage] = totals.get(stage, 0.0) + time.process_time() - t0
        return out

    real_avl, real_props, real_fly = aero._run_avl, model._write_properties, model.run_scenario
    aero._run_avl = lambda *a, **k: timed("AVL (optvl)", real_avl, *a, **k)
    model._write_properties = lambda *a, **k: timed("design properties", real_props, *a, **k)
    model.run_scenario = lambda *a, **k: timed("flights (184)", real_fly, *a, **k)
    plugin, options = model.KingAirClimbingTurn(), {"cache_dir": str(folder)}
    try:
        timed("imports (optvl, jsbsim)", lambda: (aero._ovl_solver_class(), sc._Sim))
        timed("propeller BEM (once a process)", prop.propeller_tables)
        for design in table1_designs().values():
            timed("geometry", geometry, design)
            mass = timed("weights", mass_properties, design)
            timed("aero (AVL + corrections)", aero.aero_data, design, mass)
            aircraft = timed("JSBSim files", model.build_aircraft, design, folder)
            timed("trim", sc.trim_aircraft, aircraft)
            for modes in states:
                timed("run look-ups and notes", plugin.evaluate, modes, design.to_mapping(),
                      options)
    finally:
        aero._run_avl, model._write_properties, model.run_scenario = (real_avl, real_props,
                                                                       real_fly)
    totals["aero (AVL + corrections)"] -= totals["AVL (optvl)"]
    totals["JSBSim files"] -= totals["design properties"]
    totals["run look-ups and notes"] -= totals["flights (184)"]
    return totals


def _cpu_s() -> float:
    """CPU seconds of this process and of its children that have ended (the
    study's workers end with it): a figure the other jobs on a shared machine
    do not inflate as much as the wall time."""
    import resource

    return sum(resource.getrusage(who).ru_utime + resource.getrusage(who).ru_stime
               for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    ap.add_argument("--keep", metavar="DIR", help="keep caches and report in DIR")
    ap.add_argument("--no-bare", action="store_true", help="skip the bare process pool")
    ap.add_argument("--stages", action="store_true",
                    help="only the CPU seconds of each stage, serially in one process")
    ap.add_argument("--only", choices=("cold", "bare"),
                    help="one side only, for an outside timer that pairs the two commands: "
                         "the cold study, or the bare pool (each from empty caches)")
    args = ap.parse_args(argv)
    if args.only:
        with tempfile.TemporaryDirectory(prefix="study-only-") as tmp:
            os.environ["MARKOVSYS_KINGAIR_CACHE"] = str(Path(tmp) / "aircraft")
            t0 = time.perf_counter()
            if args.only == "bare":
                bare(Path(tmp) / "aircraft", args.jobs or os.cpu_count() or 1)
            else:
                from markovsys.evaluation.execution import Execution
                from markovsys.workflows.study import study

                study(SPEC, out=Path(tmp) / "report", execution=Execution(
                    cache=Path(tmp) / "results.sqlite", workers=args.jobs, progress=False))
            print(f"{args.only}: {time.perf_counter() - t0:.2f} s")
        return 0
    if args.stages:
        with tempfile.TemporaryDirectory(prefix="study-stages-") as tmp:
            totals = stages(Path(tmp))
        for stage, cpu in totals.items():
            print(f"{stage:32s} {cpu:7.2f} CPU-s")
        print(f"{'total':32s} {sum(totals.values()):7.2f} CPU-s (one process, serial)")
        return 0

    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="study-bench-"))
    if args.keep and work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    os.environ["MARKOVSYS_KINGAIR_CACHE"] = str(work / "aircraft")  # before any worker starts
    from markovsys.evaluation.execution import Execution
    from markovsys.workflows.study import study

    cache = work / "results.sqlite"
    times, results = [], []
    try:
        for label in ("cold", "warm"):
            t0, cpu0 = time.perf_counter(), _cpu_s()
            r = study(SPEC, out=work / f"report-{label}",
                      execution=Execution(cache=cache, workers=args.jobs, progress=False))
            times.append(time.perf_counter() - t0)
            results.append(r)
            print(f"{label}: {times[-1]:6.2f} s, {_cpu_s() - cpu0:6.2f} CPU-s (this process "
                  f"and its finished workers), load {os.getloadavg()[0]:.1f}")
            print(f"   {r.runs.n_evaluated} behavioural runs now, "
                  f"{r.runs.n_cached} from the cache, {r.runs.n_failed} failed "
                  f"({len(r.designs)} designs x {r.chain.n_states} states = {r.runs.n_pairs} "
                  f"pairs; {r.runs.n_jobs} unique runs incl. time series; evaluation "
                  f"{r.runs.elapsed_s:.2f} s; {r.runs.executor or 'no executor'})")
        cmd = [sys.executable, "-m", "markovsys", "study", str(SPEC), "--cache", str(cache),
               "--out", str(work / "report-cli"), "-q"]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, env=dict(os.environ))
        fresh = time.perf_counter() - t0
        print(f"warm, new process (markovsys study): {fresh:6.2f} s")
        t_bare = (float("nan") if args.no_bare else
                  bare(work / "aircraft-bare", args.jobs or os.cpu_count() or 1))
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    cold, warm = times
    print(f"bare (simulate in a process pool, 184 pairs, cold aircraft cache): {t_bare:6.2f} s; "
          f"cold study / bare = {cold / t_bare:.2f}")
    ok = cold <= 20.0 and max(warm, fresh) <= 5.0
    print(f"targets: cold {cold:.1f} s <= 20 s {'ok' if cold <= 20 else 'MISSED'}; "
          f"warm {warm:.2f} s / new process {fresh:.2f} s <= 5 s "
          f"{'ok' if max(warm, fresh) <= 5 else 'MISSED'}; paper: 690 s")
    if args.keep:
        print(f"report: {work / 'report-warm' / 'report.html'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
