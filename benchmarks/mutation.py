"""Mutation testing of markovsys's core modules (issue 17, item 7).

Each mutant is one small change of one core module (a classic operator, see
:func:`mutants`) written into a *temporary copy* of the worktree -- the worktree
itself is never written. The tests that cover the module (:data:`TESTS`, plus
the module's own doctests) then run against the copy; a mutant is

* ``killed``    -- the tests fail;
* ``timeout``   -- the tests take more than ``--timeout-factor`` times the clean
  run (counted as killed: the mutant changed the behaviour);
* ``survived``  -- the tests pass: a gap in the tests or an equivalent mutant;
* ``error``     -- the mutant does not compile (incompetent; not counted).

score = (killed + timeout) / (killed + timeout + survived).

Usage::

    python benchmarks/mutation.py                      # every mutant of every core module
    python benchmarks/mutation.py --sample 30 --seed 17 --list
    python benchmarks/mutation.py --modules cache classify --json out.json
    python benchmarks/mutation.py --modules cache --only cache.py:120   # mutants on one line

Runs are sequential (one test process at a time) under ``nice -n 19``. To save the
1-2 s of importing numpy/scipy per mutant, the script imports the heavy third-party
libraries once and forks one child per mutant; the child puts the copy first on
``sys.path`` and runs pytest in process (``--no-fork``: a fresh interpreter per mutant).
Not part of ``.ci/run``.
"""

from __future__ import annotations

import argparse
import ast
import datetime
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, asdict

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: module -> (source files, test files). The test files are the ones that exercise the
#: module directly; the module's own doctests run too.
CORE = {
    "spec": (["markovsys/spec/load.py"],
             ["tests/test_spec.py", "tests/test_uncertainty.py::TestSpecKeys"]),   # + the rate distributions
    "statespace": (["markovsys/chain/statespace.py", "markovsys/chain/_levels.py",
                    "markovsys/chain/_model.py", "markovsys/chain/_index.py",
                    "markovsys/chain/space.py"],
                   ["tests/test_statespace.py",   # + the vectorised generator against the reference
                    "tests/test_fastpaths.py::TestVectorizedEnumeration",
                    "tests/test_explain.py"]),    # + the traced cascade draws (outcomes(trace=True))
    "solver": (["markovsys/solvers/numeric.py", "markovsys/solvers/_kernel.py",
                "markovsys/solvers/uniformization.py", "markovsys/solvers/krylov.py",
                "markovsys/solvers/product.py"],
               ["tests/test_solver.py", "tests/test_krylov_steps.py"]   # + the Krylov step control,
               # the fast paths: product form, uniformization, threads
               + [f"tests/test_fastpaths.py::{c}" for c in
                  ("TestProductForm", "TestUniformization", "TestThreadedProduct", "TestMethodChoice")]
               + [f"tests/test_krylov.py::{t}" for t in   # + Krylov, its fast tests (~9 s of 37 s)
                  ("test_small_stiff_chains_match_dense_expm", "test_several_times_in_any_order",
                   "test_matches_storm", "test_zero_time_and_no_transitions")]),
    "metrics": (["markovsys/assessment/metrics.py"], ["tests/test_metrics.py"]),
    "classify": (["markovsys/assessment/classify.py"], ["tests/test_classify.py"]),
    "sensitivity": (["markovsys/assessment/sensitivity.py", "markovsys/solvers/sensitivity.py"],
                    ["tests/test_sensitivity.py"]),
    "evaluation": (["markovsys/evaluation/runner.py"],
                   ["tests/test_evaluation.py", "tests/test_contract.py",   # + the contract checks,
                    # the message of a model that broke the protocol, and evaluate_within
                    "tests/test_notes.py::TestBadNotes::test_library_error_names_model_and_state"]
                   + [f"tests/test_tolerance.py::{t}" for t in
                      ("test_no_tolerance_no_bounds", "test_unknown_may_gain_the_unevaluated_probability",
                       "test_a_metric_without_bounds_warns",
                       "test_a_value_outside_the_declared_bounds_is_refused")]),
    "cache": (["markovsys/evaluation/cache.py"],
              ["tests/test_cache.py",   # + the migration of files written before the note column
               "tests/test_notes.py::TestCache::test_a_cache_written_before_notes"]),
}
#: Extra pytest arguments per module: the slowest tests of a file, left out of every mutant's
#: run when the rest of the file covers the same code (documented in benchmarks/README.md).
EXTRA_ARGS: dict[str, list[str]] = {
    # 13 s of the file's 25 s: a run killed by SIGKILL and resumed (the resume is the cache's
    # and the run workflow's; the runner's scheduling is covered by the rest of the file)
    "evaluation": ["--deselect", "tests/test_evaluation.py::TestResume::test_sigkill_then_rerun"],
}
#: The gap tests written from this script's survivors, in the module's test file (so they
#: run with it); --no-gaps deselects them.
GAP_TESTS = "tests/test_{module}.py::TestMutationGaps"

_CMP_SWAP = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
             ast.Eq: ast.NotEq, ast.NotEq: ast.Eq, ast.Is: ast.IsNot, ast.IsNot: ast.Is,
             ast.In: ast.NotIn, ast.NotIn: ast.In}
_BIN_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
             ast.FloorDiv: ast.Mult, ast.Mod: ast.FloorDiv}
_LOGGERS = {"logger", "log", "_log", "logging", "_logger", "LOG"}


@dataclass
class Mutant:
    """One mutation: replace ``source[start:end]`` (offsets in the file's text) by ``new``."""

    module: str
    path: str
    line: int
    op: str
    old: str
    new: str
    start: int
    end: int
    status: str = ""
    seconds: float = 0.0

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


def _offsets(text: str) -> list[int]:
    """Offset of the start of every line (index 0 is line 1)."""
    out, pos = [], 0
    for line in text.splitlines(keepends=True):
        out.append(pos)
        pos += len(line.encode("utf-8"))
    return out


def _skipped_spans(tree: ast.AST) -> list[tuple[int, int]]:
    """Line ranges never mutated: docstrings, logging calls, ``__repr__``, raise messages,
    annotations, f-strings, ``__all__``."""
    spans = []

    def span(n):
        spans.append((n.lineno, n.end_lineno))

    for n in ast.walk(tree):
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Module)):
            body = n.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                span(body[0])
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if n.name in ("__repr__", "__str__"):
                    span(n)
                if n.returns is not None:
                    span(n.returns)
                for a in n.args.args + n.args.kwonlyargs + n.args.posonlyargs:
                    if a.annotation is not None:
                        span(a.annotation)
        elif isinstance(n, ast.Call):
            f = n.func
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id in _LOGGERS:
                span(n)
        elif isinstance(n, ast.Raise) and n.exc is not None:
            span(n)   # the exception type is kept; mutating its message text is noise
        elif isinstance(n, ast.AnnAssign):
            span(n.annotation)
        elif isinstance(n, ast.JoinedStr):
            span(n)
        elif isinstance(n, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                               for t in n.targets):
            span(n)
    return spans


def _segment(text_b: bytes, lines: list[int], n: ast.AST) -> tuple[int, int]:
    start = lines[n.lineno - 1] + n.col_offset
    end = lines[n.end_lineno - 1] + n.end_col_offset
    return start, end


def _expr_mutations(n: ast.AST):
    """(operator name, replacement node or text) for one expression node."""
    if isinstance(n, ast.Compare):
        for i, op in enumerate(n.ops):
            swap = _CMP_SWAP.get(type(op))
            if swap:
                m = ast.Compare(n.left, list(n.ops), n.comparators)
                m.ops[i] = swap()
                yield "compare", ast.unparse(m)
    elif isinstance(n, ast.BinOp) and type(n.op) in _BIN_SWAP:
        yield "arith", ast.unparse(ast.BinOp(n.left, _BIN_SWAP[type(n.op)](), n.right))
    elif isinstance(n, ast.BoolOp):
        other = ast.Or() if isinstance(n.op, ast.And) else ast.And()
        yield "bool", ast.unparse(ast.BoolOp(other, n.values))
    elif isinstance(n, ast.UnaryOp) and isinstance(n.op, ast.Not):
        yield "not", "(" + ast.unparse(n.operand) + ")"
    elif isinstance(n, ast.Constant) and not isinstance(n.value, (str, bytes)) and n.value is not None \
            and n.value is not Ellipsis:
        v = n.value
        if isinstance(v, bool):
            yield "const", repr(not v)
        elif isinstance(v, int):
            yield "const", repr({0: 1, 1: 0}.get(v, v + 1))
        elif isinstance(v, float):
            yield "const", repr({0.0: 1.0, 1.0: 0.0}.get(v, v * 2))
    elif isinstance(n, ast.Slice):
        for part in ("lower", "upper"):
            b = getattr(n, part)
            if b is not None and not isinstance(b, ast.Constant):
                yield "slice", (part, "(" + ast.unparse(b) + ") + 1")


_BLOCKS = ("body", "orelse", "finalbody")


def mutants(module: str, path: str) -> list[Mutant]:
    """Every mutant of one source file, in file order."""
    with open(os.path.join(ROOT, path), encoding="utf-8") as fh:
        text = fh.read()
    raw = text.encode("utf-8")
    tree = ast.parse(text)
    lines = _offsets(text)
    skip = _skipped_spans(tree)

    def skipped(n):
        return any(a <= n.lineno and n.end_lineno <= b for a, b in skip)

    out = []

    def add(n, op, new, seg=None):
        s, e = seg if seg else _segment(raw, lines, n)
        out.append(Mutant(module, path, n.lineno, op, raw[s:e].decode("utf-8"), new, s, e))

    for n in ast.walk(tree):
        if not hasattr(n, "lineno") or skipped(n):
            continue
        if isinstance(n, ast.Return) and n.value is not None and not (
                isinstance(n.value, ast.Constant) and n.value.value is None):
            add(n.value, "return-None", "None")
        if isinstance(n, ast.AugAssign) and type(n.op) in _BIN_SWAP:
            s, e = _segment(raw, lines, n)
            if b"\n" not in raw[s:e]:
                add(n, "arith", ast.unparse(ast.AugAssign(n.target, _BIN_SWAP[type(n.op)](), n.value)))
        for op, new in _expr_mutations(n):
            if op == "slice":
                part, txt = new
                add(getattr(n, part), "slice", txt)
            elif op in ("compare", "bool", "arith"):
                add(n, op, f"({new})")
            else:
                add(n, op, new)
    # statement removal: every statement of a block that is not a def, class, import,
    # docstring, pass or a logging call, replaced by ``pass``
    for n in ast.walk(tree):
        for field in _BLOCKS:
            block = getattr(n, field, None)
            if not isinstance(block, list) or not block or not isinstance(block[0], ast.stmt):
                continue
            for st in block:
                if isinstance(st, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Import,
                                   ast.ImportFrom, ast.Pass, ast.Global, ast.Nonlocal)) or skipped(st):
                    continue
                if isinstance(st, ast.Expr) and isinstance(st.value, ast.Constant):
                    continue
                if isinstance(n, ast.Module):
                    continue   # module-level statements: removing one breaks the import, trivially killed
                add(st, "remove-stmt", "pass")
    out.sort(key=lambda m: (m.start, m.op, m.new))
    return out


def apply(text_b: bytes, m: Mutant) -> bytes:
    return text_b[:m.start] + m.new.encode("utf-8") + text_b[m.end:]


_HEAVY = ["numpy", "scipy.sparse", "scipy.linalg", "scipy.sparse.linalg", "scipy.stats", "scipy.special",
          "networkx", "yaml", "jsonschema", "sqlite3", "pytest", "hypothesis", "_pytest.doctest"]


def _preload():
    import importlib
    for name in _HEAVY:
        try:
            importlib.import_module(name)
        except ImportError:
            pass


def _run_tests(copy: str, tests: list[str], timeout: float | None, fork: bool) -> tuple[str, float]:
    """Run ``tests`` against ``copy``: ("pass" | "fail" | "timeout", seconds)."""
    args = ["-x", "-q", "-p", "no:cacheprovider", "--no-header", "-p", "no:randomly"] + tests
    t0 = time.monotonic()
    env = dict(os.environ, PYTHONPATH=copy, PYTHONDONTWRITEBYTECODE="1")
    if not fork:
        cmd = [sys.executable, "-m", "pytest"] + args
        p = subprocess.Popen(cmd, cwd=copy, env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            rc = p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
            return "timeout", time.monotonic() - t0
        return ("pass" if rc == 0 else "fail"), time.monotonic() - t0
    pid = os.fork()
    if pid == 0:   # child: the copy first on the path, pytest in process
        try:
            os.setsid()
            os.chdir(copy)
            os.environ.update(env)
            sys.path.insert(0, copy)
            sys.dont_write_bytecode = True
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            import pytest
            rc = pytest.main(args)
            os._exit(0 if rc == 0 else 1)
        except BaseException:
            os._exit(3)
    deadline = None if timeout is None else t0 + timeout
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            rc = os.waitstatus_to_exitcode(status)
            return ("pass" if rc == 0 else "fail"), time.monotonic() - t0
        if deadline is not None and time.monotonic() > deadline:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
            return "timeout", time.monotonic() - t0
        time.sleep(0.02)


def _copy_tree(dst: str) -> None:
    ignore = shutil.ignore_patterns(".git", "__pycache__", ".hypothesis", ".pytest_cache", "*.egg-info",
                                    "results", "*.sqlite")
    shutil.copytree(ROOT, dst, ignore=ignore, dirs_exist_ok=True)


def _imports_copy(copy: str) -> bool:
    """The copy, not the editable install, is what ``import markovsys`` finds."""
    out = subprocess.run([sys.executable, "-c", "import markovsys; print(markovsys.__file__)"], cwd=copy,
                         env=dict(os.environ, PYTHONPATH=copy), capture_output=True, text=True)
    return out.stdout.strip().startswith(os.path.realpath(copy)) or out.stdout.strip().startswith(copy)


def run_module(module, ms, copy, fork, factor, log, gaps=True):
    sources, tests = CORE[module]
    tests = list(tests) + list(sources)    # the module's doctests
    if not gaps:
        tests += ["--deselect", GAP_TESTS.format(module=module)]
    tests += EXTRA_ARGS.get(module, [])
    clean, base = _run_tests(copy, tests, None, fork)
    if clean != "pass":
        raise SystemExit(f"{module}: the clean run fails ({clean}); fix that first")
    timeout = max(factor * base, 10.0)
    log(f"{module}: clean run {base:.1f} s, timeout {timeout:.0f} s, {len(ms)} mutants")
    originals = {}
    for m in ms:
        target = os.path.join(copy, m.path)
        if m.path not in originals:
            with open(os.path.join(ROOT, m.path), "rb") as fh:
                originals[m.path] = fh.read()
        mutated = apply(originals[m.path], m)
        try:
            compile(mutated, m.path, "exec")
        except SyntaxError:
            m.status = "error"
            continue
        with open(target, "wb") as fh:
            fh.write(mutated)
        try:
            res, m.seconds = _run_tests(copy, tests, timeout, fork)
        finally:
            with open(target, "wb") as fh:
                fh.write(originals[m.path])
        m.status = {"pass": "survived", "fail": "killed", "timeout": "timeout"}[res]
        log(f"  {m.status:8s} {m.seconds:5.1f} s  {m.where} [{m.op}] {m.old[:60]!r} -> {m.new[:60]!r}")
    return base


def _survivors_now(ms: list[Mutant], prev: list[dict]) -> list[Mutant]:
    """The mutants of ``ms`` that are the survivors of an earlier run ``prev``.

    Matched by file, operator and text (old and new), the same offsets first, else the
    nearest line (then offset) winning: an edit of the module since the earlier run moves
    the offsets and lines, not the text. Twins on one line (``h[k + 1, k + 1]``'s two
    ``1 -> 0``) are told apart by their offsets only while the file is unchanged.
    """
    out = {}
    for p in prev:
        if p["status"] != "survived":
            continue
        same = [m for m in ms if (m.path, m.op, m.old, m.new) == (p["path"], p["op"], p["old"], p["new"])]
        if same:
            m = min(same, key=lambda m: (abs(m.line - p["line"]), abs(m.start - p["start"])))
            out[(m.path, m.start, m.end, m.new)] = m
    return sorted(out.values(), key=lambda m: (m.path, m.start))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modules", nargs="+", choices=sorted(CORE), default=list(CORE))
    ap.add_argument("--sample", type=int, default=None, help="a seeded random sample of N mutants per module")
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--only", nargs="+", default=None, metavar="FILE:LINE",
                    help="only the mutants on these lines (file name or path, e.g. cache.py:120)")
    ap.add_argument("--rerun", default=None, metavar="JSON",
                    help="only the survivors of an earlier --json run (of the modules given)")
    ap.add_argument("--list", action="store_true", help="list the survivors with file:line and the mutation")
    ap.add_argument("--count", action="store_true", help="only count the mutants per module; run nothing")
    ap.add_argument("--json", default=None, metavar="OUT")
    ap.add_argument("--timeout-factor", type=float, default=3.0)
    ap.add_argument("--no-gaps", action="store_true",
                    help="leave out tests/test_<module>.py::TestMutationGaps (the score before them)")
    ap.add_argument("--no-fork", action="store_true", help="a fresh interpreter per mutant")
    a = ap.parse_args(argv)
    try:
        os.nice(19 - os.nice(0))
    except OSError:
        pass
    per = {}
    for mod in a.modules:
        ms = [m for p in CORE[mod][0] for m in mutants(mod, p)]
        if a.rerun:   # matched among all the mutants, then --only (a survivor's twin elsewhere
            with open(a.rerun) as fh:       # must not stand in for it)
                prev = json.load(fh)["modules"].get(mod, {"mutants": []})["mutants"]
            rerun = _survivors_now(ms, prev)
        if a.only:
            ms = [m for m in ms if any(m.where.endswith(o) or m.where == o for o in a.only)]
        total = len(ms)
        if a.rerun:
            ms = [m for m in rerun if m in ms]
        if a.sample is not None and a.sample < len(ms) and not a.rerun:
            ms = sorted(random.Random(f"{a.seed}:{mod}").sample(ms, a.sample), key=lambda m: (m.path, m.start))
        per[mod] = (total, ms)
    if a.count:
        for mod, (total, ms) in per.items():
            print(f"{mod:12s} {total:5d} mutants")
        return 0
    fork = not a.no_fork
    if fork:
        _preload()
    t0 = time.monotonic()
    results = {}
    with tempfile.TemporaryDirectory(prefix="markovsys-mutation-") as copy:
        _copy_tree(copy)
        if not _imports_copy(copy):
            raise SystemExit("the copy is not what `import markovsys` finds; check PYTHONPATH")
        for mod, (total, ms) in per.items():
            if a.rerun and not ms:
                continue
            base = run_module(mod, ms, copy, fork, a.timeout_factor, lambda s: print(s, flush=True),
                              gaps=not a.no_gaps)
            results[mod] = dict(total=total, clean_s=base, mutants=[asdict(m) for m in ms])
    wall = time.monotonic() - t0
    print()
    print(f"{'module':12s} {'total':>6s} {'run':>5s} {'killed':>7s} {'timeout':>8s} {'survived':>9s} "
          f"{'error':>6s} {'score':>7s}")
    for mod, r in results.items():
        st = [m["status"] for m in r["mutants"]]
        k, t, s, e = (st.count(x) for x in ("killed", "timeout", "survived", "error"))
        score = (k + t) / (k + t + s) if k + t + s else float("nan")
        r["score"] = score
        print(f"{mod:12s} {r['total']:6d} {len(st):5d} {k:7d} {t:8d} {s:9d} {e:6d} {100 * score:6.1f}%")
    print(f"\nwall time {wall:.0f} s; sample {a.sample}, seed {a.seed}; timeout = "
          f"{a.timeout_factor:g} x the clean run (a timeout counts as killed)")
    if a.list:
        print("\nsurvivors:")
        for r in results.values():
            for m in r["mutants"]:
                if m["status"] == "survived":
                    print(f"  {m['path']}:{m['line']} [{m['op']}] {m['old']!r} -> {m['new']!r}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(dict(date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                           sample=a.sample, seed=a.seed, wall_s=wall, modules=results), fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
