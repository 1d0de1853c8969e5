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

Prints both wall times and the number of behavioural runs. Targets (issue 5)
on the 2-core development machine: <= 60 s cold, <= 5 s warm. The paper took
11.5 minutes on two cores.

Usage::

    python benchmarks/study_king_air.py [--jobs N] [--keep DIR]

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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default: cores)")
    ap.add_argument("--keep", metavar="DIR", help="keep caches and report in DIR")
    args = ap.parse_args(argv)

    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="study-bench-"))
    if args.keep and work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    os.environ["MARKOVSYS_KINGAIR_CACHE"] = str(work / "aircraft")  # before any worker starts
    from markovsys.workflows.study import study

    cache = work / "results.sqlite"
    times, results = [], []
    try:
        for label in ("cold", "warm"):
            t0 = time.perf_counter()
            r = study(SPEC, out=work / f"report-{label}", cache=cache, workers=args.jobs,
                      progress=False)
            times.append(time.perf_counter() - t0)
            results.append(r)
            print(f"{label}: {times[-1]:6.2f} s   {r.runs.n_evaluated} behavioural runs now, "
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
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    cold, warm = times
    ok = cold <= 60.0 and max(warm, fresh) <= 5.0
    print(f"targets: cold {cold:.1f} s <= 60 s {'ok' if cold <= 60 else 'MISSED'}; "
          f"warm {warm:.2f} s / new process {fresh:.2f} s <= 5 s "
          f"{'ok' if max(warm, fresh) <= 5 else 'MISSED'}; paper: 690 s")
    if args.keep:
        print(f"report: {work / 'report-warm' / 'report.html'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
