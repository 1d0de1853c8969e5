"""Types (issue 26 item 6): the public API is annotated, mypy is clean on ``markovsys/``,
and every public exception sits in the one hierarchy of :mod:`markovsys.errors`.

The public API is every function and class a module of markovsys names in its
``__all__`` (the package's, the subpackages' and each module's), plus the public
methods (and ``__init__``, ``__call__``) of those classes, counted once each; the
stubs of a ``typing.Protocol`` are an interface, not counted. A
function is *fully annotated* when every parameter but ``self``/``cls`` and the
return (``__init__`` aside) carry an annotation. Only code written in markovsys counts:
methods that ``dataclasses`` generates, or that are inherited from elsewhere, do not.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import markovsys
from markovsys import errors
from needs import require

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(markovsys.__file__).resolve().parent

#: The share of the public functions that must be fully annotated (issue 26 item 6).
MIN_ANNOTATED = 0.90

#: Modules not imported by the walk: running them starts a program.
NOT_IMPORTED = ("markovsys.__main__", "markovsys.evaluation._worker")


@functools.lru_cache(maxsize=None)
def package_modules() -> tuple:
    """Every module of markovsys, imported (optional libraries missing: skipped)."""
    out = [markovsys]
    for info in pkgutil.walk_packages(markovsys.__path__, "markovsys."):
        if info.name in NOT_IMPORTED:
            continue
        try:
            out.append(importlib.import_module(info.name))
        except ImportError as exc:  # an optional dependency (openmdao, ...) not installed
            if not getattr(exc, "name", "") or exc.name.startswith("markovsys"):
                raise
    return tuple(out)


def _ours(fn) -> bool:
    """Whether ``fn`` is code written in a markovsys source file."""
    fn = inspect.unwrap(fn)
    code = getattr(fn, "__code__", None)
    if code is None:
        return False
    try:
        return Path(code.co_filename).resolve().is_relative_to(PACKAGE)
    except (OSError, ValueError):
        return False


def _methods(cls) -> list[tuple[str, object]]:
    """``(name, function)`` of the public methods ``cls`` itself defines."""
    out = []
    for name, attr in vars(cls).items():
        if name.startswith("_") and name not in ("__init__", "__call__"):
            continue
        if isinstance(attr, property):
            attr = attr.fget
        elif isinstance(attr, (classmethod, staticmethod)):
            attr = attr.__func__
        elif hasattr(attr, "func") and callable(getattr(attr, "func")):  # cached_property
            attr = attr.func
        if inspect.isfunction(attr) and _ours(attr):
            out.append((name, attr))
    return out


def public_functions() -> dict[str, object]:
    """``"module.qualname"``: every public function and public method of markovsys."""
    found: dict[str, object] = {}
    for module in package_modules():
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name, None)
            if inspect.isclass(obj) and getattr(obj, "_is_protocol", False):
                continue  # an interface: its stubs declare what others implement
            if inspect.isclass(obj) and obj.__module__.startswith("markovsys"):
                for _, fn in _methods(obj):
                    found.setdefault(f"{fn.__module__}.{fn.__qualname__}", fn)
            elif callable(obj) and inspect.isfunction(inspect.unwrap(obj)) and _ours(obj):
                fn = inspect.unwrap(obj)
                found.setdefault(f"{fn.__module__}.{fn.__qualname__}", fn)
    return found


def missing_annotations(fn) -> list[str]:
    """What of ``fn``'s signature is not annotated (empty when it is fully annotated)."""
    sig = inspect.signature(fn)
    params = list(sig.parameters.values())
    if params and params[0].name in ("self", "cls") and "." in fn.__qualname__:
        params = params[1:]
    missing = [p.name for p in params if p.annotation is inspect.Parameter.empty]
    if sig.return_annotation is inspect.Signature.empty and fn.__name__ != "__init__":
        missing.append("return")
    return missing


def annotation_share() -> tuple[float, dict[str, list[str]], int]:
    """The share of fully annotated public functions, the others with what they lack,
    and the number counted."""
    functions = public_functions()
    lacking = {k: m for k, fn in sorted(functions.items()) if (m := missing_annotations(fn))}
    return 1.0 - len(lacking) / len(functions), lacking, len(functions)


class TestAnnotations:
    def test_the_walk_finds_the_public_api(self):
        functions = public_functions()
        # the verbs of the flow and a method of a public class are all counted
        for name in ("markovsys.spec.load.load_spec", "markovsys.chain.generator.build_chain",
                     "markovsys.solvers.numeric.solve", "markovsys.workflows.run.run",
                     "markovsys.solvers.numeric.Solution.at"):
            assert name in functions, name
        assert len(functions) > 200

    def test_the_check_sees_a_missing_annotation(self):
        def typed(a: int, *, b: str = "") -> float:
            return 1.0

        def untyped(a, b: int = 0):
            return a

        class Thing:
            def __init__(self, n: int):
                self.n = n

            def size(self) -> int:
                return self.n

        assert missing_annotations(typed) == []
        assert missing_annotations(untyped) == ["a", "return"]
        assert missing_annotations(Thing.__init__) == []
        assert missing_annotations(Thing.size) == []

    def test_nine_in_ten_public_functions_are_fully_annotated(self):
        share, lacking, n = annotation_share()
        listing = "\n".join(f"  {k}: {', '.join(m)}" for k, m in lacking.items())
        assert share >= MIN_ANNOTATED, (
            f"{share:.1%} of {n} public functions fully annotated, at least "
            f"{MIN_ANNOTATED:.0%} needed; not annotated:\n{listing}")


class TestMypy:
    def test_markovsys_is_clean(self):
        require("mypy", "the test extra installs it (pip install -e '.[test]')")
        # the configuration is pyproject.toml's [tool.mypy]; the cache is .mypy_cache
        proc = subprocess.run([sys.executable, "-m", "mypy", "markovsys"], cwd=ROOT,
                              capture_output=True, text=True, timeout=900)
        errors_found = [line for line in proc.stdout.splitlines() if ": error:" in line]
        assert proc.returncode == 0 and not errors_found, (
            f"mypy markovsys (config in pyproject.toml) exited {proc.returncode} with "
            f"{len(errors_found)} error(s):\n" + "\n".join(errors_found or
                                                          [proc.stdout, proc.stderr]))


def public_exceptions() -> dict[str, type]:
    """``"module.qualname"``: every exception (and warning) class the modules of
    markovsys name in their ``__all__`` or define without a leading underscore."""
    found: dict[str, type] = {}
    for module in package_modules():
        names = set(getattr(module, "__all__", ())) | {
            n for n, v in vars(module).items()
            if inspect.isclass(v) and v.__module__ == module.__name__}
        for name in names:
            obj = getattr(module, name, None)
            if (not name.startswith("_") and inspect.isclass(obj)
                    and issubclass(obj, BaseException) and obj.__module__.startswith("markovsys")):
                found[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return found


class TestExceptionHierarchy:
    def test_every_public_exception_is_defined_in_errors_and_derives_from_the_root(self):
        found = public_exceptions()
        assert {"markovsys.errors.InvalidResult", "markovsys.errors.TableOptionError",
                "markovsys.errors.SymbolicError"} <= set(found)
        elsewhere = sorted(k for k, c in found.items() if c.__module__ != errors.__name__)
        assert not elsewhere, f"exception classes defined outside markovsys/errors.py: {elsewhere}"
        outside = sorted(k for k, c in found.items()
                         if not issubclass(c, (errors.MarkovsysError, errors.MarkovsysWarning)))
        assert not outside, f"outside MarkovsysError/MarkovsysWarning: {outside}"

    def test_errors_lists_every_class_it_defines(self):
        defined = {n for n, v in vars(errors).items()
                   if inspect.isclass(v) and v.__module__ == errors.__name__}
        assert defined == set(errors.__all__)

    def test_warnings_are_warnings_and_errors_are_not(self):
        for cls in public_exceptions().values():
            assert issubclass(cls, Warning) == issubclass(cls, errors.MarkovsysWarning), cls

    @pytest.mark.parametrize("module, name", [
        ("markovsys.evaluation.plugins", "InvalidResult"),
        ("markovsys.evaluation.plugins", "InvalidNote"),
        ("markovsys.evaluation.table_model", "TableOptionError"),
        ("markovsys.evaluation.protocol", "ProtocolError"),
        ("markovsys.evaluation.cache", "CacheWriteWarning"),
        ("markovsys.evaluation.executors", "InsecureSchedulerWarning"),
        ("markovsys.workflows.run", "UnboundedMetricWarning"),
        ("markovsys.assessment.surrogate", "SurrogateError"),
        ("markovsys.assessment.globalsens", "GlobalSensitivityError"),
        ("markovsys.solvers.symbolic", "SymbolicError"),
        ("markovsys", "SymbolicError"),
    ])
    def test_the_old_import_paths_still_work(self, module, name):
        mod = importlib.import_module(module)
        assert getattr(mod, name) is getattr(errors, name)
        assert name in mod.__all__

    def test_bad_model_results_are_value_errors_and_behaviour_errors(self):
        from markovsys.evaluation.plugins import normalize_properties, normalize_result

        with pytest.raises(ValueError, match="is nan"):
            normalize_result({"flow": float("nan")})
        with pytest.raises(errors.BehaviorError, match="is inf"):
            normalize_properties({"mass_kg": float("inf")})


def test_py_typed_ships_with_the_package():
    import tomllib

    assert (PACKAGE / "py.typed").is_file()
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "py.typed" in config["tool"]["setuptools"]["package-data"]["markovsys"]
