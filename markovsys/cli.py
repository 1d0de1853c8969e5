"""The ``markovsys`` command line: a thin layer over the library verbs.

Every library error (:class:`markovsys.MarkovsysError`) becomes a one-paragraph
message on standard error and exit code 2; nothing prints a traceback for bad
input. Commands are registered in :data:`COMMANDS`; each has an ``add``
(arguments) and a ``run`` (action) function, so later modules add their own.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from typing import Callable

from . import __version__
from .errors import MarkovsysError
from .labels import failed_terms

__all__ = ["main", "COMMANDS", "command"]

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2

#: name -> (help, add_arguments, run)
COMMANDS: dict[str, tuple[str, Callable, Callable]] = {}


def command(name: str, help: str, add: Callable, run: Callable) -> None:
    """Register a subcommand: ``add(parser)`` declares its arguments, ``run(args)`` returns
    the exit code."""
    COMMANDS[name] = (help, add, run)


def _spec_arg(p):
    p.add_argument("spec", help="path of the YAML system spec")


def _load(path):
    from .spec.load import load_spec

    return load_spec(path)


def _chain(args):
    from .chain.generator import build_chain

    return build_chain(_load(args.spec))


# ---------------------------------------------------------------- validate
def _validate(args):
    spec = _load(args.spec)
    from .chain.generator import build_chain

    chain = build_chain(spec)
    checked = []
    if spec.behavior is not None:
        # load the model and let it check its options and design, as `run` does
        from .evaluation.runner import spec_model

        model, _ = spec_model(spec)
        checked.append(f"model {model.name!r} version {model.version} loads")
    if spec.study is not None:
        from .study import study_config

        study_config(spec)
        checked.append("study section valid")
    print(f"{args.spec}: valid markovsys spec {spec.name!r}: {len(spec.components)} components, "
          f"{len(spec.modes)} failure modes, {len(spec.cascades)} cascades; "
          f"{chain.n_states} states, {chain.n_transitions} transitions"
          + (" (with 'truncated')" if chain.truncated is not None else "")
          + "".join(f"; {c}" for c in checked))
    return EXIT_OK


command("validate", "check a spec and report its size", _spec_arg, _validate)


# ---------------------------------------------------------------- states
def _states(args):
    chain = _chain(args)
    rows = []
    for i in range(chain.n_states):
        st = chain.state(i)
        rows.append({"index": i, "label": st.label, "events": st.events,
                     "failed": failed_terms(st.failed)})
    if args.format == "json":
        print(json.dumps({"states": rows}, indent=2))
    elif args.format == "csv":
        w = csv.writer(sys.stdout, lineterminator="\n")
        w.writerow(["index", "label", "events"])
        for r in rows:
            w.writerow([r["index"], r["label"], r["events"]])
    else:
        width = max(len(r["label"]) for r in rows)
        print(f"{'index':>6}  {'label':<{width}}  events")
        for r in rows:
            print(f"{r['index']:>6}  {r['label']:<{width}}  {r['events'] if r['events'] >= 0 else '-'}")
    return EXIT_OK


def _states_add(p):
    _spec_arg(p)
    p.add_argument("--format", choices=["table", "json", "csv"], default="table")


command("states", "list the generated states", _states_add, _states)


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
        print(format_symbolic(solve_symbolic(chain), fmt=fmt))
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
    heads = [f"t={t:g} {unit}" for t in data["times"]]
    width = max(len("state"), *(len(s["label"]) for s in data["states"]))
    out = io.StringIO()
    out.write(f"{'state':<{width}}  " + "  ".join(f"{h:>12}" for h in heads) + "\n")
    for s in data["states"]:
        out.write(f"{s['label']:<{width}}  " + "  ".join(f"{v:12.4e}" for v in s["probability"])
                  + "\n")
    total = [sum(s["probability"][i] for s in data["states"]) for i in range(len(heads))]
    out.write(f"{'(total)':<{width}}  " + "  ".join(f"{v:12.10f}" for v in total))
    return out.getvalue()


def _solve_add(p):
    _spec_arg(p)
    p.add_argument("--times", type=float, nargs="+", metavar="T",
                   help="times in the spec's time unit (default: mission.times)")
    p.add_argument("--format", choices=["table", "text", "json", "csv", "latex", "markdown"],
                   default="table",
                   help="table/text, json, csv; with --symbolic: text, latex or markdown")
    p.add_argument("--method", default="auto",
                   choices=["auto", "dense", "product", "uniformization", "sparse"],
                   help="solver (default auto: dense expm up to 1,200 states, product form "
                        "for independent groups, else uniformization)")
    p.add_argument("--symbolic", action="store_true",
                   help="print closed-form p_k(t) (small chains only; no numerical solve)")


command("solve", "state probabilities at the mission times", _solve_add, _solve)


# ---------------------------------------------------------------- export
def _export(args):
    from .reports.export import export

    text = export(_chain(args), args.to)
    if args.output and args.output != "-":
        try:
            with open(args.output, "w", encoding="utf-8") as fh:
                fh.write(text)
        except OSError as exc:
            raise MarkovsysError(f"cannot write {args.output}: {exc.strerror or exc}") from None
    else:
        sys.stdout.write(text)
    return EXIT_OK


def _export_add(p):
    _spec_arg(p)
    p.add_argument("--to", choices=["prism", "graphml", "dot"], required=True)
    p.add_argument("-o", "--output", help="file to write (default: standard output)")


command("export", "write the chain as PRISM, GraphML or dot", _export_add, _export)


# ---------------------------------------------------------------- main
def _load_extra_commands():
    """Import modules that register further commands (run, study), if present."""
    import importlib

    for mod in ("markovsys.run", "markovsys.study"):
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered command."""
    _load_extra_commands()
    parser = _Parser(prog="markovsys",
                     description="Behavioural-Markov reliability modelling of multi-state systems.")
    parser.add_argument("--version", action="version", version=f"markovsys {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (help_text, add, _) in COMMANDS.items():
        add(sub.add_parser(name, help=help_text, description=help_text))
    return parser


def main(argv=None) -> int:
    """Entry point of the ``markovsys`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    run = COMMANDS[args.command][2]
    try:
        return run(args)
    except MarkovsysError as exc:
        print(f"markovsys {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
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
