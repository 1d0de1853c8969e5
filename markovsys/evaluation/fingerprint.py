"""The fingerprint of a behavioural model's code and data, part of every cache key.

A cached result may be reused only while the model that produced it is the
same. A hand-written ``version`` string cannot promise that -- nobody bumps it
for every edit -- so the key also holds a SHA-256 over what the model is made
of:

* the source of the module that defines the model's class, and of the module
  ``behavior.model`` names when that is another one (``model = Pump(flow=10)``);
  for a module of a package, every ``.py`` file of that package (its folder,
  recursively): the model's physics usually lives in sibling modules (the King
  Air's ``aero.py``, ``weights.py``, ...); for a top-level module (a user's
  ``station_model.py`` beside the spec), every ``.py`` file beside it and in the
  packages (folders with ``__init__.py``) beside it, which it may import (not for
  a top-level module of site-packages or the standard library, which stands for
  itself);
* the user's own modules and packages those sources import, transitively (read
  from the sources, lazy imports inside functions included): a sub-package
  beside a top-level model (``physics/pump.py`` next to ``station_model.py``),
  a helper beside the spec that a package model imports. The standard library,
  site-packages and markovsys itself are left out;
* every data file the model declares in an optional ``data_files`` attribute
  (paths absolute or relative to the module's folder; a folder stands for
  every file in it);
* the installed versions of the distributions the model names in an optional
  ``depends_on`` attribute (the King Air's ``jsbsim`` and ``optvl``: an
  upgraded simulator re-evaluates);
* the model's ``version``, which stays the place for what neither shows.

Files are hashed byte for byte, with their paths relative to the package
folder: **any** edit re-evaluates, a whitespace-only or comment-only edit
included, and two identical copies of a model in two folders share results
(the same code gives the same answers) while two copies that differ in one
byte do not.

Examples
--------
>>> from markovsys.evaluation.table_model import TableModel
>>> fp = model_fingerprint(TableModel())
>>> len(fp), fp == model_fingerprint(TableModel())
(64, True)
"""

from __future__ import annotations

import ast
import hashlib
import os
import sys
import weakref
from importlib import metadata
from pathlib import Path
from typing import Iterable

from ..errors import BehaviorError

__all__ = ["model_fingerprint", "model_files", "installed_versions"]

_SKIP_DIRS = {"__pycache__", ".git", ".hypothesis", ".pytest_cache"}
_MEMO: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _module_file(model) -> Path | None:
    cls = model if isinstance(model, type) else type(model)
    module = sys.modules.get(cls.__module__)
    path = getattr(module, "__file__", None)
    return Path(path).resolve() if path else None


def _package_root(module_file: Path) -> Path | None:
    """The folder of the module's package (``None`` for a top-level module)."""
    folder = module_file.parent
    return folder if (folder / "__init__.py").is_file() else None


def _files_under(folder: Path, suffix: str | None = None) -> list[Path]:
    out = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if d not in _SKIP_DIRS)
        for name in sorted(files):
            if suffix is None or name.endswith(suffix):
                out.append(Path(root) / name)
    return out


def _system_folders() -> set[Path]:
    import site
    import sysconfig

    out = {Path(p).resolve() for p in site.getsitepackages() + [site.getusersitepackages()]}
    for key in ("stdlib", "platstdlib", "purelib", "platlib"):
        path = sysconfig.get_paths().get(key)
        if path:
            out.add(Path(path).resolve())
    return out


def _module_sources(module_file: Path) -> tuple[Path, set[Path]]:
    """The folder and the sources that stand for one module: its package's ``.py`` files,
    or, for a top-level module, every ``.py`` file beside it and in the packages beside it
    (a user's model next to the spec imports its siblings, maybe by a name built at run
    time); a top-level module of site-packages or the standard library stands for itself
    alone."""
    package = _package_root(module_file)
    if package is not None:
        return package, set(_files_under(package, ".py")) | {module_file}
    folder = module_file.parent
    if folder in _system_folders():
        return folder, {module_file}
    beside = {p for p in folder.glob("*.py") if p.is_file()} | {module_file}
    for package in sorted(folder.glob("*/__init__.py")):  # packages beside it (issue 28.2a)
        if package.parent.name not in _SKIP_DIRS:
            beside.update(_files_under(package.parent, ".py"))
    return folder, beside


def _import_root(module_file: Path) -> Path:
    """The folder a module is imported from: above its topmost package (its own folder
    for a top-level module)."""
    folder = module_file.parent
    while (folder / "__init__.py").is_file() and folder.parent != folder:
        folder = folder.parent
    return folder


def _imported_names(path: Path) -> set[tuple[int, str]]:
    """The imports a source file makes, anywhere in it (a lazy import in a function
    included): ``(level, dotted name)``, level 0 for an absolute import."""
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except (SyntaxError, ValueError):  # the model fails to import anyway; its bytes are hashed
        return set()
    out: set[tuple[int, str]] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update((0, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            out.add((node.level, base))
            # ``from pkg import sub`` may name a submodule
            out.update((node.level, f"{base}.{a.name}" if base else a.name)
                       for a in node.names if a.name != "*")
    return out


def _resolve(folder: Path, dotted: str) -> Path | None:
    """The deepest file or folder ``dotted`` names under ``folder`` (``a.b`` ->
    ``a/b.py``, ``a/b/__init__.py`` or the namespace folder ``a/b``), or ``None``."""
    found = None
    for part in [p for p in dotted.split(".") if p]:
        if (folder / f"{part}.py").is_file():
            return folder / f"{part}.py"
        folder = folder / part
        if not folder.is_dir():
            break
        found = folder / "__init__.py" if (folder / "__init__.py").is_file() else folder
    return found


def _sources_of(target: Path) -> set[Path]:
    """What stands for an imported file or folder: its package's sources (or the
    namespace folder's), or the top-level module alone."""
    if target.is_dir():
        return set(_files_under(target, ".py"))
    package = _package_root(target)
    return set(_files_under(package, ".py")) | {target} if package is not None else {target}


def _imported_sources(files: set[Path], roots: set[Path]) -> set[Path]:
    """The user's own modules and packages the model's sources import, transitively
    (issue 28.2a, b): a sub-package beside a top-level model (``physics/pump.py`` next
    to ``station_model.py``), a helper beside the spec that a package model imports.

    Imports are read from the sources (:mod:`ast`), so the result does not depend on
    what a process happens to have imported. An absolute import is looked up in the
    folders the model is imported from (``roots``); a relative one from its file. The
    standard library, site-packages (``depends_on`` covers installed versions) and
    markovsys itself (the engine, not the model) are left out."""
    system = _system_folders()
    roots = {r for r in roots if r not in system}
    engine = Path(__file__).resolve().parents[1]
    seen: set[Path] = set()
    todo = [p for p in files if p.suffix == ".py"]
    out: set[Path] = set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for level, dotted in _imported_names(path):
            bases: Iterable[Path]
            if level:
                bases = [path.parents[level - 1]] if level <= len(path.parents) else []
            else:
                bases = roots
            for base in bases:
                target = _resolve(base, dotted)
                if target is None or engine in target.parents or target == engine:
                    continue
                new = _sources_of(target) - files - out
                out |= new
                todo.extend(new)
    return out


def _reference_module(reference: str | None) -> Path | None:
    """The source file of the module a ``behavior.model`` reference names (``module:attr``,
    or an entry point's ``module:attr``), if it is imported."""
    if not reference:
        return None
    if ":" not in reference:
        eps = {ep.name: ep.value for ep in metadata.entry_points(group="markovsys.behaviors")}
        reference = eps.get(reference, "")
    name = reference.partition(":")[0].strip()
    path = getattr(sys.modules.get(name), "__file__", None) if name else None
    return Path(path).resolve() if path else None


def model_files(model: object, reference: str | None = None) -> tuple[Path, Path, list[Path]]:
    """The files a model's fingerprint covers.

    Parameters
    ----------
    model : BehaviorModel
    reference : str, optional
        ``behavior.model`` as written (``module:attr`` or an entry point name): its
        module is covered too, when it is not the class's (``model = Pump(flow=10)``
        in a module of its own).

    Returns
    -------
    base : Path
        The folder the paths are taken relative to (the package or the module's folder).
    module : Path
        The module that defines the model's class.
    files : list of Path
        Sorted, unique: the module, its package's sources, the user's modules and
        packages they import (:func:`_imported_sources`) and the declared data files.

    Raises
    ------
    BehaviorError
        If a declared data file does not exist, or the model's module has no file.
    """
    module = _module_file(model)
    if module is None:
        raise BehaviorError(f"behavioural model {getattr(model, 'name', model)!r}: its module "
                            "has no source file, so its results cannot be keyed by its code")
    base, files = _module_sources(module)
    other = _reference_module(reference)
    if other is not None and other != module:
        files |= _module_sources(other)[1]
    files |= _imported_sources(files, {_import_root(module)}
                               | ({_import_root(other)} if other is not None else set()))
    for entry in getattr(model, "data_files", ()) or ():
        path = Path(entry)
        path = (path if path.is_absolute() else module.parent / path).resolve()
        if path.is_dir():
            files.update(_files_under(path))
        elif path.is_file():
            files.add(path)
        else:
            raise BehaviorError(f"behavioural model {getattr(model, 'name', model)!r} declares "
                                f"the data file {str(entry)!r}, which does not exist ({path})")
    return base, module, sorted(files)


def _relative(path: Path, base: Path) -> str:
    try:
        return path.relative_to(base).as_posix()
    except ValueError:  # a data file outside the package: its name and content only
        return "/".join(("<data>", path.name))


def model_fingerprint(model: object, reference: str | None = None) -> str:
    """SHA-256 (64 hex digits) of the model's ``version``, module, package and data files
    (and the module ``reference`` names, see :func:`model_files`).

    Computed once per model object, when it is first asked for (just after the
    model is loaded): a process that keeps a model loaded keeps running the code
    it imported, and its key says so. A new process (every ``markovsys`` command,
    every worker) loads and fingerprints the files anew.

    Raises
    ------
    BehaviorError
        If a declared data file is missing or the model has no source file.
    """
    try:
        return _MEMO[model][reference]
    except (KeyError, TypeError):
        pass
    fp = _fingerprint(model, reference)
    try:
        _MEMO.setdefault(model, {})[reference] = fp
    except TypeError:  # not weak-referenceable: computed each time
        pass
    return fp


def installed_versions(model: object) -> dict[str, str]:
    """``{distribution: installed version}`` of the model's ``depends_on`` (``"missing"``
    for one that is not installed)."""
    out = {}
    for dist in getattr(model, "depends_on", ()) or ():
        try:
            out[str(dist)] = metadata.version(str(dist))
        except metadata.PackageNotFoundError:
            out[str(dist)] = "missing"
    return out


def _fingerprint(model, reference: str | None) -> str:
    base, _, files = model_files(model, reference)
    h = hashlib.sha256()
    h.update(str(getattr(model, "version", "")).encode("utf-8") + b"\0")
    for dist, version in sorted(installed_versions(model).items()):
        h.update(f"{dist}=={version}".encode("utf-8") + b"\0")
    for path in files:
        h.update(_relative(path, base).encode("utf-8") + b"\0")
        h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()
