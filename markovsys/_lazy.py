"""Lazy package exports (PEP 562): a package names what it exports and from where, and a
module loads on the first use of one of its names.

So ``import markovsys`` (and every evaluation worker, and every command line start)
costs only the modules it uses: the command line's ``explain`` never loads the
solvers, and nothing loads sympy, matplotlib or networkx until asked. A base module:
it imports nothing of markovsys.

Examples
--------
>>> import markovsys
>>> markovsys.build_chain.__module__
'markovsys.chain.generator'
"""

from __future__ import annotations

import importlib
from typing import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(package: str, where: Mapping[str, str], namespace: dict,
                 renamed: Mapping[str, str] | None = None
                 ) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for a package whose names load on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    where : mapping of str to str
        Exported name -> module relative to the package (``"chain.generator"``).
    namespace : dict
        The package's ``globals()``: a loaded name is stored there, so the next
        use does not come back here.
    renamed : mapping of str to str, optional
        Exported name -> the name in its module, where they differ.

    Returns
    -------
    __getattr__, __dir__ : callable
    """
    renamed = dict(renamed or {})

    def __getattr__(name: str):
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(f".{where[name]}", package)
        value = getattr(module, renamed.get(name, name))
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
