"""The ``markovsys`` command line: a thin layer over the library verbs, on top of every layer.

Every library error (:class:`markovsys.MarkovsysError`) becomes a one-paragraph
message on standard error and exit code 2 (exit 1 when every evaluation failed:
:mod:`markovsys.cli_outcome`); nothing prints a traceback for bad input. All argument parsing lives here. The commands are listed in
:data:`COMMANDS`, each with an ``add`` (arguments) and a ``run`` (action)
function; the library modules know nothing of the command line. Heavy modules
(the workflows, sympy, matplotlib) are imported by the command that needs them.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
import warnings
from typing import Callable, Sequence

from ._version import __version__
from .cli_outcome import every_evaluation_failed
from .errors import AllEvaluationsFailed, MarkovsysError
from .evaluation.defaults import DEFAULT_TIMEOUT_S, EXECUTORS
from .labels import failed_terms
from .reports.export import EXPORT_FORMATS
from .solvers._kernel import DENSE_MAX_STATES, SOLVE_METHODS

__all__ = ["main", "build_parser", "COMMANDS"]

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2

def _spec_arg(p):
    p.add_argument("spec", help="path of the YAML system spec")


def _load(path):
    from .spec.load import load_spec

    return load_spec(path)


def _chain(args):
    from .chain.generator import build_chain

    return build_chain(_load(args.spec))


# ---------------------------------------------------------------- validate
def _validate_add(p):
    _spec_arg(p)
    p.add_argument("--no-import", action="store_true",
                   help="do not import the behavioural model (a 'module:attr' model runs its "
                        "code when imported): check everything but the model's contract, "
                        "options and design")


def _validate(args):
    spec = _load(args.spec)
    from .chain.generator import build_chain

    chain = build_chain(spec)
    checked, model = [], None
    if spec.behavior is not None and args.no_import:
        # importing 'module:attr' runs its code: check everything but the model's contract
        checked.append(f"model {spec.behavior.model!r} not imported (--no-import): its "
                       "contract, options and design are not checked")
    elif spec.behavior is not None:
        # load the model and let it check its options and design, as `run` does
        from .evaluation.runner import spec_model

        model, _ = spec_model(spec)
        checked.append(f"model {model.name!r} version {model.version} loads")
    if spec.study is not None and spec.behavior is not None:
        # every design the study will fly, checked by the model, as `study` does
        from .evaluation.runner import check_inputs
        from .workflows.study import check_series_options, check_series_states, study_designs

        check_series_states(spec, chain, spec.study)
        if model is not None:
            designs = study_designs(spec, spec.study)
            check_inputs(model, spec, designs=[d.design for d in designs])
            check_series_options(model, spec, spec.study)
    if spec.study is not None:
        checked.append("study section valid")
    if spec.optimize is not None and model is not None:
        # the variables against the model, and the corners of their box checked by it
        from .workflows.optimize import check_optimize

        check_optimize(spec, model)
    if spec.optimize is not None:
        checked.append("optimize section valid")
    print(f"{args.spec}: valid markovsys spec {spec.name!r}: {len(spec.components)} components, "
          f"{len(spec.modes)} failure modes, {len(spec.cascades)} cascades; "
          f"{chain.n_states} states, {chain.n_transitions} transitions"
          + (" (with 'truncated')" if chain.truncated is not None else "")
          + "".join(f"; {c}" for c in checked))
    return EXIT_OK


# ---------------------------------------------------------------- states
def _states(args):
    chain = _chain(args)
    if args.tree:
        return _states_tree(chain, args.format)
    views = bool(chain.spec.dependents)  # requires: show what a model sees beside the label
    rows = []
    for i in range(chain.n_states):
        st = chain.state(i)
        row = {"index": i, "label": st.label, "events": st.events,
               "failed": failed_terms(st.failed)}
        if views:
            row["inoperative"] = failed_terms({k: n for k, n in st.effective.items()
                                               if k not in st.failed})
        rows.append(row)
    if args.format == "json":
        print(json.dumps({"states": rows}, indent=2))
        return EXIT_OK
    extra = ["inoperative"] if views else []
    table = [[r["index"], r["label"], r["events"]] + ["+".join(r["inoperative"]) or "-"
                                                      for _ in extra] for r in rows]
    if args.format == "csv":
        w = csv.writer(sys.stdout, lineterminator="\n")
        w.writerow(["index", "label", "events"] + extra)
        w.writerows(table)
        return EXIT_OK
    width = max(len(r["label"]) for r in rows)
    print(f"{'index':>6}  {'label':<{width}}  events" + "".join(f"  {e}" for e in extra))
    for index, label, events, *rest in table:
        shown = events if events >= 0 else "-"
        print(f"{index:>6}  {label:<{width}}  " + (f"{shown:<6}" if rest else f"{shown}")
              + "".join(f"  {x}" for x in rest))
    return EXIT_OK


def _states_tree(chain, fmt):
    from .chain.explain import state_tree

    tree = state_tree(chain)
    if fmt == "json":
        print(json.dumps({"tree": [{"index": n.index, "label": n.label, "level": n.level,
                                    "depth": n.depth, "parent": n.parent, "via": n.via}
                                   for n in tree.nodes], "more": tree.n_more}, indent=2))
        return EXIT_OK
    if fmt == "csv":
        raise MarkovsysError("--tree prints a table or json, not csv")
    for n in tree.nodes:
        level = n.level if n.level >= 0 else "-"
        via = f", by {n.via}" if n.via else ""
        print(f"{'  ' * n.depth}{n.label}  (level {level}{via})")
    if tree.n_more:
        print(f"... and {tree.n_more:,} more states")
    return EXIT_OK


def _states_add(p):
    _spec_arg(p)
    p.add_argument("--format", choices=["table", "json", "csv"], default="table")
    p.add_argument("--tree", action="store_true",
                   help="the states as a tree of shortest paths from nominal, indented by "
                        "depth, the first 200 (json: the same nodes)")


# ---------------------------------------------------------------- explain
def _explain(args):
    from .workflows.explain import explain

    x = explain(args.spec, args.state, cache=args.cache)
    if args.format == "json":
        print(json.dumps(x.to_dict(), indent=2))
    else:
        print(x.summary())
    return EXIT_OK


def _explain_add(p):
    _spec_arg(p)
    p.add_argument("state", help="a state label, e.g. 'bus.failed+pump.failed*2' (modes in any "
                                 "order)")
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("--cache", metavar="PATH",
                   help="result cache to read the class from (default: <spec>.cache.sqlite "
                        "beside the spec)")


# ---------------------------------------------------------------- solve
def _solve(args):
    chain = _chain(args)
    if args.symbolic:
        from .solvers.symbolic import format_symbolic, solve_symbolic

        fmt = {"table": "text", "text": "text", "latex": "latex", "markdown": "markdown"}.get(
            args.format)
        if fmt is None:
            raise MarkovsysError(f"--symbolic prints text, latex or markdown, not "
                                 f"{args.format}; use --format text|latex|markdown")
        limits = {k: v for k, v in (("max_states", args.max_states),
                                    ("max_repair_states", args.max_repair_states)) if v}
        print(format_symbolic(solve_symbolic(chain, **limits), fmt=fmt))
        return EXIT_OK
    from .solvers.numeric import solve

    if args.format in ("latex", "markdown"):
        raise MarkovsysError(f"--format {args.format} needs --symbolic")
    times = args.times if args.times else None
    sol = solve(chain, times=times, method=args.method)
    data = sol.to_dict()
    if args.format == "json":
        print(json.dumps(data, indent=2))
    elif args.format == "csv":
        w = csv.writer(sys.stdout, lineterminator="\n")
        w.writerow(["label"] + [f"p(t={t:g})" for t in sol.times])
        for st in data["states"]:
            w.writerow([st["label"]] + [repr(v) for v in st["probability"]])
    else:
        print(_table(data, chain.spec.time_unit))
    return EXIT_OK


def _table(data, unit):
    """The ``solve`` table: every probability with its distance from 0 or 1 visible."""
    from .reports.formatting import probability_text

    heads = [f"t={t:g} {unit}" for t in data["times"]]
    width = max(len("state"), *(len(s["label"]) for s in data["states"]))
    rows = [[probability_text(v, by_magnitude=False) for v in s["probability"]]
            for s in data["states"]]
    total = [sum(s["probability"][i] for s in data["states"]) for i in range(len(heads))]
    rows.append([probability_text(v, by_magnitude=False) for v in total])
    cell = max(12, *(len(h) for h in heads), *(len(c) for r in rows for c in r))
    out = io.StringIO()
    out.write(f"{'state':<{width}}  " + "  ".join(f"{h:>{cell}}" for h in heads) + "\n")
    labels = [s["label"] for s in data["states"]] + ["(total)"]
    out.write("\n".join(f"{lab:<{width}}  " + "  ".join(f"{c:>{cell}}" for c in r)
                        for lab, r in zip(labels, rows)))
    return out.getvalue()


def _solve_add(p):
    _spec_arg(p)
    p.add_argument("--times", type=float, nargs="+", metavar="T",
                   help="times in the spec's time unit (default: mission.times)")
    p.add_argument("--format", choices=["table", "text", "json", "csv", "latex", "markdown"],
                   default="table",
                   help="table/text, json, csv; with --symbolic: text, latex or markdown")
    p.add_argument("--method", default="auto", choices=SOLVE_METHODS,
                   help=f"solver (default auto: dense expm up to {DENSE_MAX_STATES:,} states, "
                        "product form for independent groups, else uniformization)")
    p.add_argument("--symbolic", action="store_true",
                   help="print closed-form p_k(t) (small chains only; no numerical solve)")
    p.add_argument("--max-states", type=int, metavar="N",
                   help="with --symbolic: largest chain solved in closed form (default 40)")
    p.add_argument("--max-repair-states", type=int, metavar="N",
                   help="with --symbolic: largest chain with repair solved in closed form "
                        "(default 16; the partial fractions grow quickly)")


# ---------------------------------------------------------------- export
def _write(text: str, output) -> None:
    """``text`` to the file ``output``, or to standard output for none or ``-``."""
    if not output or output == "-":
        sys.stdout.write(text)
        return
    try:
        with open(output, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise MarkovsysError(f"cannot write {output}: {exc.strerror or exc}") from None


def _export(args):
    from .reports.export import export
    from .spec.galileo import to_galileo

    _write(to_galileo(_load(args.spec)) if args.to == "galileo" else export(_chain(args), args.to),
           args.output)
    return EXIT_OK


def _export_add(p):
    _spec_arg(p)
    p.add_argument("--to", choices=(*EXPORT_FORMATS, "galileo"), required=True,
                   help="galileo: the spec's fault tree as a .dft (docs/fault-trees.md)")
    p.add_argument("-o", "--output", help="file to write (default: standard output)")


# ---------------------------------------------------------------- run and study
def _evaluation_arguments(p) -> None:
    """The options of every command that evaluates behavioural models (run, study)."""
    p.add_argument("--executor", choices=[e for e in EXECUTORS if e != "inprocess"],
                   default="processes",
                   help="how behavioural runs are executed (default: processes, one per core; "
                        "dask starts a local cluster unless --scheduler is given)")
    p.add_argument("--workers", "--jobs", "-j", dest="workers", type=int, metavar="N",
                   help="worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running Dask scheduler (implies --executor dask); Dask "
                        "unpickles what the scheduler sends, so use only a cluster you trust, "
                        "over tls:// across machines")
    p.add_argument("--tls-ca-file", metavar="PATH",
                   help="with --scheduler: CA certificate of the cluster's TLS")
    p.add_argument("--tls-cert", metavar="PATH",
                   help="with --scheduler: this client's TLS certificate")
    p.add_argument("--tls-key", metavar="PATH",
                   help="with --scheduler: this client's TLS private key (default: in "
                        "--tls-cert)")
    p.add_argument("--cache", metavar="PATH",
                   help="SQLite result cache (default: <spec>.cache.sqlite beside the spec)")
    p.add_argument("--no-cache", action="store_true", help="keep no results between runs")
    p.add_argument("--timeout", type=float, metavar="S",
                   help=f"per-job timeout in seconds (default: behavior.timeout_s, else "
                        f"{DEFAULT_TIMEOUT_S:g})")
    p.add_argument("--retry-failed", action="store_true",
                   help="evaluate again the jobs whose cached result is a failure")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress: a live bar on a terminal, else a plain line at every 10 %% "
                        "or 30 s (default); --no-progress: none")
    p.add_argument("--strict", action="store_true",
                   help="exit with 1 if any evaluation failed")
    p.add_argument("-q", "--quiet", action="store_true", help="print no summary")


def _security(args, command: str) -> dict | None:
    """Dask's TLS options of ``--tls-*`` (checked), and the warning for a scheduler on
    another host reached without TLS (printed once, here, instead of by the executor)."""
    given = {k: v for k, v in (("tls_ca_file", args.tls_ca_file),
                                ("tls_client_cert", args.tls_cert),
                                ("tls_client_key", args.tls_key)) if v}
    if given and not args.scheduler:
        raise MarkovsysError("--tls-ca-file, --tls-cert and --tls-key are for a Dask cluster "
                             "of your own: add --scheduler tls://HOST:PORT")
    for key, path in given.items():
        if not os.path.isfile(path):
            flag = {"tls_ca_file": "--tls-ca-file", "tls_client_cert": "--tls-cert",
                    "tls_client_key": "--tls-key"}[key]
            raise MarkovsysError(f"{flag} {path}: no such file")
    security = dict(given, require_encryption=True) if given else None
    if args.scheduler:
        from .evaluation.executors import InsecureSchedulerWarning, check_scheduler

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", InsecureSchedulerWarning)
            check_scheduler(args.scheduler, security)
        for w in caught:
            print(f"markovsys {command}: warning: {w.message}", file=sys.stderr)
        warnings.filterwarnings("ignore", category=InsecureSchedulerWarning)
    return security


def _evaluation_options(args, spec, default_out) -> dict:
    """Keyword arguments of :func:`markovsys.workflows.run.run` and
    :func:`markovsys.workflows.study.study` (``out`` and ``execution``, an
    :class:`~markovsys.evaluation.execution.Execution`) from the options of
    :func:`_evaluation_arguments`, checked, with the CLI's defaults (worker processes,
    the cache beside the spec, the results folder).

    Raises
    ------
    MarkovsysError
        For a timeout that is not > 0, a cache folder that does not exist,
        fewer than one worker, or a TLS file that does not exist.
    """
    from .evaluation.execution import Execution
    from .workflows.run import default_cache_path

    if args.timeout is not None and not 0 < args.timeout < 1e9:
        raise MarkovsysError(f"--timeout must be > 0 s and finite, got "
                             f"{args.timeout!r}")
    if args.cache and not args.no_cache:
        folder = os.path.dirname(os.path.abspath(args.cache))
        if not os.path.isdir(folder):
            raise MarkovsysError(f"--cache {args.cache}: the folder {folder} does not exist")
    if args.workers is not None and args.workers < 1:
        raise MarkovsysError(f"--workers must be >= 1 (--jobs is the same), got {args.workers!r}")
    execution = Execution(
        executor=args.executor, workers=args.workers, scheduler=args.scheduler,
        security=_security(args, args.command),
        cache=None if args.no_cache else (args.cache or default_cache_path(spec)),
        timeout_s=args.timeout, retry_failed=args.retry_failed, progress=args.progress)
    return dict(out=args.out or default_out(spec), execution=execution)


def _run_add(p) -> None:
    _spec_arg(p)
    p.add_argument("--out", metavar="DIR",
                   help="folder for results.json, states.csv, report.md, report.html "
                        "(default: results/<spec name>)")
    p.add_argument("--times", type=float, nargs="+", metavar="T",
                   help="report times in the spec's time unit (default: mission.times)")
    p.add_argument("--tolerance", type=float, metavar="EPS",
                   help="evaluate states by decreasing probability until the unevaluated "
                        "probability times each metric's declared range is at most EPS; "
                        "results become bounds (default: evaluation.tolerance, else every "
                        "state)")
    _evaluation_arguments(p)


def _run(args) -> int:
    from .workflows.run import default_out_dir, run

    spec = _load(args.spec)
    _check_tolerance_arg(args.tolerance)
    options = _evaluation_options(args, spec, default_out_dir)
    result = run(spec, times=args.times, tolerance=args.tolerance, **options)
    if not args.quiet:
        print(result.summary())
    if every_evaluation_failed("run", result.evaluation, options["out"]):
        return EXIT_FAILURE  # issue 28.8: no class probability is the model's
    return EXIT_FAILURE if args.strict and result.evaluation.n_failed else EXIT_OK


def _uncertainty_add(p) -> None:
    _spec_arg(p)
    p.add_argument("--samples", type=int, default=1000, metavar="N",
                   help="Latin hypercube samples of the uncertain rates (default: 1000)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the sampler (default: 0; equal seeds, equal results)")
    p.add_argument("--out", metavar="DIR",
                   help="folder for uncertainty.json and uncertainty.png "
                        "(default: results/<spec name>/uncertainty)")
    _evaluation_arguments(p)


#: The most samples ``uncertainty --samples`` and ``study --global --samples`` take (2**20):
#: each is a solve of the chain, and the sampler holds every sample at once.
MAX_SAMPLES = 2**20


def _check_samples_arg(samples, least: int) -> None:
    """``--samples``: an integer in ``[least, MAX_SAMPLES]``."""
    if not least <= samples <= MAX_SAMPLES:
        raise MarkovsysError(f"--samples must be an integer in [{least}, {MAX_SAMPLES}], got "
                             f"{samples}")


def _check_tolerance_arg(tolerance) -> None:
    """``--tolerance``: a finite number >= 0, or not given."""
    if tolerance is not None and not 0 <= tolerance < float("inf"):
        raise MarkovsysError(f"--tolerance must be a finite number >= 0, got {tolerance!r}")


def _note_tolerance_ignored(spec, command: str) -> None:
    """Say that ``evaluation.tolerance`` is not used here (every state is evaluated, so
    the results are exact, not bounds), rather than leave the user to think it was."""
    if spec.evaluation.tolerance is not None:
        print(f"markovsys {command}: note: evaluation.tolerance applies to 'run', 'study' and "
              f"'optimize' only; "
              f"{command} evaluates every state", file=sys.stderr)


def _uncertainty(args) -> int:
    from .workflows.run import default_out_dir
    from .workflows.uncertainty import uncertainty

    _check_samples_arg(args.samples, 2)
    if not 0 <= args.seed < 2**63:
        raise MarkovsysError(f"--seed must be an integer in [0, 2**63), got {args.seed}")
    spec = _load(args.spec)
    _note_tolerance_ignored(spec, "uncertainty")
    options = _evaluation_options(
        args, spec, lambda s: os.path.join(default_out_dir(s), "uncertainty"))
    result = uncertainty(spec, samples=args.samples, seed=args.seed, **options)
    if not args.quiet:
        print(result.summary())
    if every_evaluation_failed("uncertainty", result.evaluation, options["out"]):
        return EXIT_FAILURE
    failed = result.evaluation is not None and result.evaluation.n_failed > 0
    return EXIT_FAILURE if args.strict and failed else EXIT_OK


def _study_add(p) -> None:
    p.add_argument("spec", help="path of the YAML system spec (with 'behavior' and 'study')")
    p.add_argument("--out", metavar="DIR",
                   help="folder for the tables, plots and reports (default: "
                        "results/<spec name>/study)")
    p.add_argument("--global", dest="global_", action="store_true",
                   help="also Sobol indices (first order and total) of EG and P(loss) over the "
                        "variables' ranges, on a surrogate of simulated designs")
    p.add_argument("--samples", type=int, metavar="N",
                   help="base samples of the Saltelli scheme of --global, a power of two "
                        "(default 1024; N (d + 2) designs are predicted)")
    p.add_argument("--designs", type=int, metavar="M",
                   help="Latin-hypercube designs simulated to train the surrogate of --global "
                        "(default 4 per variable)")
    p.add_argument("--tolerance", type=float, metavar="EPS",
                   help="the baseline in every state, every other design by decreasing state "
                        "probability within EPS, as run --tolerance; its measures become "
                        "bounds (default: evaluation.tolerance, else every state)")
    _evaluation_arguments(p)


def _study(args) -> int:
    from .workflows.globalstudy import DEFAULT_SAMPLES
    from .workflows.study import default_study_dir, study

    if not args.global_ and (args.samples is not None or args.designs is not None):
        raise MarkovsysError("--samples and --designs are options of --global; add --global")
    samples = DEFAULT_SAMPLES if args.samples is None else args.samples
    if args.global_ and samples > MAX_SAMPLES:
        # only the cap here: check_global names the power of two >= 16 it wants
        _check_samples_arg(samples, 1)
    spec = _load(args.spec)
    _check_tolerance_arg(args.tolerance)
    result = study(spec, global_samples=samples if args.global_ else None,
                   global_designs=args.designs, tolerance=args.tolerance,
                   **_evaluation_options(args, spec, default_study_dir))
    if not args.quiet:
        print(result.summary())
    return EXIT_FAILURE if args.strict and result.runs.n_failed else EXIT_OK


# ---------------------------------------------------------------- optimize
def _optimize_add(p) -> None:
    p.add_argument("spec", help="path of the YAML system spec (with 'behavior' and 'optimize')")
    p.add_argument("--out", metavar="DIR",
                   help="folder for optimize.json, the plots and the report (default: "
                        "results/<spec name>/optimize)")
    p.add_argument("--method", choices=["surrogate", "direct"],
                   help="override optimize.method")
    p.add_argument("--budget", type=int, metavar="N",
                   help="override optimize.budget.evaluations (behavioural runs at most)")
    p.add_argument("--tolerance", type=float, metavar="EPS",
                   help="evaluate each design's states by decreasing probability, as run "
                        "--tolerance does, and judge it by the conservative side of its "
                        "bounds (default: evaluation.tolerance, else every state)")
    _evaluation_arguments(p)


def _optimize(args) -> int:
    from .workflows.optimize import default_optimize_dir, optimize

    if args.budget is not None and args.budget < 1:
        raise MarkovsysError(f"--budget must be at least 1, got {args.budget}")
    spec = _load(args.spec)
    _check_tolerance_arg(args.tolerance)
    result = optimize(spec, method=args.method, budget=args.budget, tolerance=args.tolerance,
                      **_evaluation_options(args, spec, default_optimize_dir))
    if not args.quiet:
        print(result.summary())
    failed = any(math.isnan(h.objective) for h in result.history)
    return EXIT_FAILURE if args.strict and failed else EXIT_OK


# ---------------------------------------------------------------- cache
def _cache_path(target: str) -> str:
    """A cache file, or the default cache beside a spec."""
    if target.endswith((".yaml", ".yml")):
        from .workflows.run import default_cache_path

        return default_cache_path(_load(target))
    return target


def _cache(args) -> int:
    from .evaluation.cache import ResultCache

    path = _cache_path(args.target)
    if not os.path.isfile(path):
        print(f"{path}: no result cache here (nothing cached yet)")
        return EXIT_OK
    with ResultCache(path) as db:
        if args.action == "clear":
            n = db.clear(args.model)
            what = f"results of model {args.model!r}" if args.model else "results"
            print(f"{path}: removed {n} {what}; {len(db)} left")
            return EXIT_OK
        entries = [e for e in db.summary() if args.model is None or e.model == args.model]
    print(f"{path}: {sum(e.n_results for e in entries)} results")
    if entries:
        rows = [[e.model, e.version, str(e.n_ok), str(e.n_failed), e.first_utc, e.last_utc]
                for e in entries]
        from .reports.formatting import text_table

        print(text_table(["model", "version", "ok", "failed", "first", "last"], rows))
    return EXIT_OK


def _cache_add(p) -> None:
    p.add_argument("action", choices=["info", "clear"],
                   help="info: what the cache holds, per model; clear: remove results")
    p.add_argument("target", help="a spec (its cache beside it, <spec>.cache.sqlite) or a "
                                  "cache file")
    p.add_argument("--model", metavar="M", help="only the results of the model called M")


# ---------------------------------------------------------------- models
def _contract_lines(name: str, model) -> list[str]:
    from .evaluation.contract import model_contract

    c = model_contract(model)
    lines = [f"{name}: {model.name!r} version {model.version}"]
    deps = getattr(model, "depends_on", ()) or ()
    if deps:
        from .evaluation.fingerprint import installed_versions

        lines.append("  depends on: " + ", ".join(f"{d} {v}" for d, v in
                                                  installed_versions(model).items()))
    if c.modes is None:
        lines.append("  modes: any (the model sees every failed mode)")
    else:
        tail = " (and ignores any other)" if c.accepts_any_mode else ""
        lines.append(f"  modes{tail}:")
        lines += [f"    {k}" + (f": {v}" if v else "") for k, v in sorted(c.modes.items())]
    if c.metrics is None:
        lines.append("  metrics: not declared (known after a run)")
    else:
        lines.append("  metrics:" if c.metrics else "  metrics: from its options")
        for k, m in c.metrics.items():
            bounds = "" if m.low is None and m.high is None else (
                f" in [{'-inf' if m.low is None else f'{m.low:g}'}, "
                f"{'inf' if m.high is None else f'{m.high:g}'}]")
            lines.append(f"    {k} [{m.unit or '-'}]{bounds}" + (f": {m.description}"
                                                                 if m.description else ""))
    if c.design_variables is not None:
        lines.append(f"  design variables ({len(c.design_variables)}):")
        lines += [f"    {k} = {v.default:g} {v.unit}, valid {v.range_text()}"
                  for k, v in c.design_variables.items()]
    return lines


def _models(args) -> int:
    from .evaluation.plugins import available_models, load_model

    failed = False
    for name, ref in sorted(available_models().items()):
        if args.name and name != args.name:
            continue
        try:
            print("\n".join(_contract_lines(name, load_model(name))))
        except MarkovsysError as exc:
            failed = True
            print(f"{name}: {ref}: cannot be loaded: {exc}")
    if args.name and args.name not in available_models():
        from .suggest import did_you_mean

        raise MarkovsysError(f"no installed behavioural model {args.name!r}"
                             f"{did_you_mean(args.name, available_models())}; installed: "
                             f"{', '.join(sorted(available_models()))}")
    return EXIT_FAILURE if failed else EXIT_OK


def _models_add(p) -> None:
    p.add_argument("name", nargs="?", help="only this model")


# ---------------------------------------------------------------- fault trees
def _tree_add(p) -> None:
    _spec_arg(p)
    p.add_argument("--times", type=float, nargs="+", metavar="T",
                   help="report times (default: mission.times)")
    p.add_argument("--no-prune", action="store_true", help="keep the don't-care events")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--states", action="store_true",
                   help="also list every state: label, class and failed gates")


def _tree(args) -> int:
    from .workflows.faulttree import analyze_tree_spec

    report = analyze_tree_spec(_load(args.spec), args.times, prune=not args.no_prune,
                               states=args.states)
    sys.stdout.write(json.dumps(report.to_dict(), indent=2) + "\n" if args.json
                     else report.text())
    return EXIT_OK


def _import_add(p) -> None:
    p.add_argument("tree", help="a Galileo fault tree (.dft)")
    p.add_argument("-o", "--output", help="spec file to write (default: standard output)")
    p.add_argument("--time-unit", default="h", help="the unit of the rates (default: h)")


def _import(args) -> int:
    from .workflows.faulttree import import_galileo

    _write(import_galileo(args.tree, time_unit=args.time_unit), args.output)
    return EXIT_OK


# ---------------------------------------------------------------- schema and init
def _schema(args) -> int:
    from .spec.load import spec_schema

    print(json.dumps(spec_schema(), indent=2, ensure_ascii=False))
    return EXIT_OK


def _init_add(p) -> None:
    from .spec.starter import STARTER_MODELS

    p.add_argument("name", help="name of the system: writes NAME.yaml (a valid spec name)")
    p.add_argument("--model", choices=STARTER_MODELS, default="table",
                   help="table: metrics per state written in the spec (default); python: a "
                        "model module NAME_model.py beside the spec")
    p.add_argument("--dir", default=".", metavar="DIR",
                   help="folder to write to (default: the current one; created if missing)")


def _init(args) -> int:
    from .spec.starter import write_starter

    for path in write_starter(args.name, model=args.model, folder=args.dir):
        print(f"wrote {path}")
    return EXIT_OK


# ---------------------------------------------------------------- main
#: name -> (help, add_arguments, run): every command, in the order ``--help`` lists them.
COMMANDS: dict[str, tuple[str, Callable, Callable]] = {
    "validate": ("check a spec and report its size", _validate_add, _validate),
    "states": ("list the generated states", _states_add, _states),
    "explain": ("how one state arises: shortest event paths, level, transitions, class",
                _explain_add, _explain),
    "solve": ("state probabilities at the mission times", _solve_add, _solve),
    "export": ("write the chain as PRISM, Storm DRN, GraphML or dot", _export_add, _export),
    "tree": ("a fault tree's unreliability, class probabilities, MTTF", _tree_add, _tree),
    "import": ("read a Galileo fault tree (.dft) into a spec", _import_add, _import),
    "run": ("evaluate every state with the behavioural model, classify, report", _run_add,
            _run),
    "study": ("design study: every design x every state, design and failure-rate "
              "sensitivities, report", _study_add, _study),
    "optimize": ("design optimisation under failures: surrogate rounds or scipy.optimize "
                 "on the simulator, optimize.json and report", _optimize_add, _optimize),
    "uncertainty": ("sample the uncertain rates: P(class), EG and EA with percentiles",
                    _uncertainty_add, _uncertainty),
    "cache": ("show or clear the result cache of a spec", _cache_add, _cache),
    "models": ("list the installed behavioural models with their contracts", _models_add,
               _models),
    "schema": ("print the JSON Schema of the spec format (for editors)", lambda p: None,
               _schema),
    "init": ("write a commented starter spec (and for --model python a model module)",
             _init_add, _init),
}


def _one_line_warning(command: str):
    """Show a warning as one line on standard error, named by the command."""
    def show(message, category, filename, lineno, file=None, line=None):
        print(f"markovsys {command}: warning: {message}", file=sys.stderr)
    return show


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command."""
    parser = _Parser(prog="markovsys",
                     description="Behavioural-Markov reliability modelling of multi-state systems.")
    parser.add_argument("--version", action="version", version=f"markovsys {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (help_text, add, _) in COMMANDS.items():
        add(sub.add_parser(name, help=help_text, description=help_text))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``markovsys`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    run = COMMANDS[args.command][2]
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning(args.command)
            return run(args)
    except MarkovsysError as exc:
        print(f"markovsys {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE if isinstance(exc, AllEvaluationsFailed) else EXIT_BAD_INPUT
    except (MemoryError, RecursionError, OverflowError) as exc:
        print(f"markovsys {args.command}: error: the input is too large or too deep to "
              f"handle ({type(exc).__name__}: {exc}); nothing was written", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"markovsys {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
