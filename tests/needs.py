"""What a test needs from outside Python's standard library, checked in one place.

:func:`require` and :func:`chromium` skip the test locally, with the reason, when
the tool is missing, but fail it in CI (environment variable ``CI`` set to
``true`` or ``1``, as ``.ci/run`` does): there a check that did not run is a
failure, not a silent pass.
"""

import importlib
import os
import shutil

import pytest

__all__ = ["in_ci", "require", "chromium", "missing"]


def in_ci() -> bool:
    """``True`` when the environment variable ``CI`` is ``true`` or ``1``."""
    return os.environ.get("CI", "").strip().lower() in {"true", "1"}


def missing(reason: str):
    """Skip with ``reason`` locally; fail with it in CI."""
    if in_ci():
        pytest.fail(f"CI=true and {reason}", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def require(module: str, why: str = ""):
    """Import and return ``module``; if it cannot be imported, :func:`missing`."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        missing(f"{module} is not installed ({exc}){': ' + why if why else ''}")


def chromium() -> str:
    """The path of headless Chromium (Debian's ``chromium``); if there is none, :func:`missing`."""
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        missing("no chromium on PATH: the HTML reports cannot be checked in a browser "
                "(apt-get install chromium)")
    return path
