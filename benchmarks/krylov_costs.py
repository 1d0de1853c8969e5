"""Where the Krylov solver's time goes (issue 29, item 3): products with ``Q^T``, the
Gram-Schmidt orthogonalisation of the Arnoldi process (``~ m^2 n`` per step) and the small
exponentials of the trials, at the dimension ``m = 30`` (the default) and ``m = 60``, on a
stiff and a non-stiff chain, side by side in one run.

Run from the repository root::

    PYTHONPATH=. python benchmarks/krylov_costs.py [--states-exponent 12] [--repeat 1]

It prints, per chain, ``m`` and BLAS threads (all, as before issue 29, or 1 through
threadpoolctl, as now): the
accepted steps, the trials, the wall time of the solve and its split (products,
Gram-Schmidt, trials and the rest), and the ratio of each time to that of ``m = 30`` with
all BLAS threads (the default before issue 29). Nothing here is a test; the numbers are for the
choice of ``m`` (``KRYLOV_DIMENSION``).
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from ctmc_vs_storm import independent_spec, stiff_spec  # noqa: E402

import markovsys as ms  # noqa: E402
from markovsys.solvers import krylov, uniformization  # noqa: E402


class _Clock:
    """Accumulated wall time of the wrapped calls."""

    def __init__(self):
        self.seconds = 0.0
        self.calls = 0

    def wrap(self, fn):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1
        return timed


def measure(chain: ms.Chain, t_h: float, m: int, blas_threads: int | None = None) -> dict:
    """One Krylov solve of ``chain`` at ``t_h`` with dimension ``m``, its time split;
    ``blas_threads=None`` is the solver before issue 29 (every BLAS thread: its own cap on
    one thread, ``krylov._one_blas_thread``, is switched off), ``1`` the solver as it is."""
    import contextlib

    products, arnoldi, trials, advances = _Clock(), _Clock(), _Clock(), _Clock()
    real = (uniformization._MatVec.__call__, krylov._arnoldi, krylov._krylov_try,
            krylov._krylov_advance, krylov._one_blas_thread)
    if blas_threads is None:
        krylov._one_blas_thread = contextlib.nullcontext
    uniformization._MatVec.__call__ = products.wrap(real[0])
    krylov._arnoldi = arnoldi.wrap(real[1])
    krylov._krylov_try = trials.wrap(real[2])
    krylov._krylov_advance = advances.wrap(real[3])
    try:
        t0 = time.perf_counter()
        p = krylov.krylov_transient(chain.generator.T.tocsr(), chain.initial,
                                    np.array([t_h]), m=m)
        total = time.perf_counter() - t0
    finally:
        (uniformization._MatVec.__call__, krylov._arnoldi, krylov._krylov_try,
         krylov._krylov_advance, krylov._one_blas_thread) = real
    return {"steps": advances.calls, "trials": trials.calls, "total_s": total,
            "products_s": products.seconds, "gram_schmidt_s": arnoldi.seconds - products.seconds,
            "trials_s": trials.seconds,
            "rest_s": total - arnoldi.seconds - trials.seconds, "p": p[0]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--states-exponent", type=int, default=12,
                        help="chains of 2**k states (default 12: 4,096)")
    args = parser.parse_args(argv)
    k = args.states_exponent
    cases = [(f"stiff-{k}", stiff_spec(k), 1000.0), (f"indep-{k}", independent_spec(k), 1000.0)]
    head = (f"{'chain':<10} {'m':>3} {'BLAS':>4} {'Λt':>9} {'steps':>6} {'trials':>6} {'total s':>8} "
            f"{'products':>9} {'Gram-Sch.':>9} {'trials':>8} {'rest':>7} {'ratio':>6}")
    print(head)
    for name, spec, t in cases:
        chain = ms.build_chain(spec)
        lam = float(-chain.generator.diagonal().min())
        rows = {(m, b): measure(chain, t, m, b) for m in (30, 60) for b in (None, 1)}
        base = rows[(30, None)]
        diff = float(np.abs(rows[(30, None)]["p"] - rows[(60, None)]["p"]).sum())
        for (m, b), r in rows.items():
            ratio = f"{r['total_s'] / base['total_s']:6.2f}" if (m, b) != (30, None) else ""
            blas = "all" if b is None else str(b)
            print(f"{name:<10} {m:>3} {blas:>4} {lam * t:>9.3g} {r['steps']:>6} {r['trials']:>6} "
                  f"{r['total_s']:>8.2f} {r['products_s']:>9.2f} {r['gram_schmidt_s']:>9.2f} "
                  f"{r['trials_s']:>8.2f} {r['rest_s']:>7.2f} {ratio:>6}")
        print(f"{'':<10} ||p(m=30) - p(m=60)||_1 = {diff:.2g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
