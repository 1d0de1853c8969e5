"""The JSON Schema of the spec format and its errors in words.

:func:`check_schema` holds a spec's plain data to the rules of every value
(:func:`markovsys.spec.source.check_values`: finite numbers, string keys, bounded depth)
and then to ``schema/spec-v1.json``; the first, shallowest error becomes a
:class:`~markovsys.errors.SpecError` at its key, worded from the schema (its
``x-expected`` says in words what a value must be).
"""

from __future__ import annotations

import json
from importlib import resources
from typing import Any, Callable, NoReturn

import jsonschema

from ..suggest import closest, did_you_mean
from .source import check_values, join_path

__all__ = ["spec_schema", "check_schema"]

_join = join_path

def spec_schema() -> dict:
    """The JSON Schema of spec format version 1 (a fresh copy)."""
    text = resources.files("markovsys.spec").joinpath("schema/spec-v1.json").read_text("utf-8")
    return json.loads(text)


_VALIDATOR = None


def _validator():
    global _VALIDATOR
    if _VALIDATOR is None:
        _VALIDATOR = jsonschema.Draft202012Validator(spec_schema())
    return _VALIDATOR


def check_schema(data: Any, fail: Callable[[str, str], NoReturn]) -> None:
    """The JSON Schema, and the format version (the schema's ``1`` also accepts ``1.0``)."""
    if not isinstance(data, dict):
        fail("", f"expected a mapping at the top level, got {type(data).__name__}")
    check_values(data, fail)  # every number finite, every key a string, bounded depth
    errors = sorted(_validator().iter_errors(data),
                    key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path))))
    if errors:
        # report the shallowest, first error: the others often follow from it
        err = errors[0]
        if err.validator == "oneOf" and err.context:
            sub = min(err.context, key=lambda e: len(e.absolute_path))
            if sub.validator not in ("additionalProperties", "required", "minProperties",
                                     "maxProperties"):
                err = sub
        fail(_schema_error_path(err), _describe_schema_error(err))
    if type(data["markovsys"]) is not int:
        fail("markovsys", f"must be the integer 1, got {data['markovsys']!r}")


def _path_str(parts) -> str:
    path = ""
    for p in parts:
        path = _join(path, p)
    return path

def _unknown_keys(err) -> list:
    """The keys an ``additionalProperties: false`` error is about, in a stable order."""
    allowed = set(err.schema.get("properties", {}))
    if not isinstance(err.instance, dict):
        return []
    return sorted((k for k in err.instance if k not in allowed), key=str)


def _schema_error_path(err) -> str:
    """The key path an error is reported at: an unknown key's own path, else the value's."""
    path = _path_str(err.absolute_path)
    if err.validator == "additionalProperties" and _unknown_keys(err):
        return _join(path, str(_unknown_keys(err)[0]))
    return path


def _describe_schema_error(err) -> str:
    v = err.validator
    # a schema may say in words what a value must be ("x-expected"): that beats
    # the generic wording for a wrong type, an empty value or a value not allowed
    hint = err.schema.get("x-expected") if isinstance(err.schema, dict) else None
    near = (did_you_mean(err.instance, map(str, err.validator_value))
            if v == "enum" and isinstance(err.instance, str) else "")
    if hint and v in ("type", "minItems", "minLength", "enum", "minProperties",
                      "maxProperties", "pattern"):
        return f"expected {hint}, got {err.instance!r}{near}"
    if v == "additionalProperties":
        allowed = sorted(err.schema.get("properties", {}))
        extra = _unknown_keys(err)
        return (f"unknown key{'s' if len(extra) > 1 else ''} {', '.join(map(repr, extra))}"
                f"{_key_hint(extra, allowed)}; allowed here: {', '.join(allowed)}")
    if v == "required":
        return err.message.replace("is a required property", "is required but missing")
    if v == "exclusiveMinimum":
        return f"must be > {err.validator_value}, got {err.instance!r}"
    if v == "minimum":
        return f"must be >= {err.validator_value}, got {err.instance!r}"
    if v == "maximum":
        return f"must be <= {err.validator_value}, got {err.instance!r}"
    if v == "type":
        expected = err.validator_value
        expected = " or ".join(expected) if isinstance(expected, list) else expected
        return f"expected {expected}, got {type(err.instance).__name__} {err.instance!r}"
    if v == "enum":
        return (f"must be one of {', '.join(map(str, err.validator_value))}, got "
                f"{err.instance!r}{near}")
    if v == "const":
        return f"must be {err.validator_value!r}, got {err.instance!r}"
    if v == "pattern":
        if "then" in list(err.absolute_path):
            return (f"expected 'component.mode', optionally with '*N' or '*all', got "
                    f"{err.instance!r}")
        if list(err.absolute_path)[-1:] == ["on"]:
            return f"expected a reference 'component.mode', got {err.instance!r}"
        if list(err.absolute_path) == ["name"]:
            return (f"{err.instance!r} is not a valid spec name (ASCII letters, digits, '_', "
                    "'.' and '-', starting with a letter or digit)")
        return (f"{err.instance!r} is not a valid name (letters, digits and '_', not starting "
                "with a digit)")
    if v == "minItems":
        return f"needs at least {err.validator_value} item(s)"
    if v == "minLength":
        return f"expected a non-empty string, got {err.instance!r}"
    if v == "oneOf":
        keys = sorted({k for branch in err.schema["oneOf"] for k in branch["properties"]})
        extra = [k for k in err.instance if k not in keys] if isinstance(err.instance, dict) \
            else []
        return ("expected a rule {metric: NAME, below|above|at_least|at_most: NUMBER}, "
                f"or {{all: [rules]}}, or {{any: [rules]}}; got {err.instance!r}"
                + _key_hint(extra, keys))
    if v in ("minProperties", "maxProperties"):
        return f"expected a non-empty mapping of the documented form, got {err.instance!r}"
    return err.message


def _key_hint(unknown, allowed) -> str:
    """``"; did you mean rate?"`` for one unknown key; for several, which key means which.

    Examples
    --------
    >>> _key_hint(["rat"], ["rate", "mtbf"]), _key_hint(["rat", "mtbff"], ["rate", "mtbf"])
    ('; did you mean rate?', "; did you mean rate for 'rat', mtbf for 'mtbff'?")
    """
    unknown = [str(k) for k in unknown]
    if len(unknown) == 1:
        return did_you_mean(unknown[0], allowed)
    pairs = [(k, closest(k, allowed, n=1)) for k in unknown]
    named = [f"{near[0]} for {k!r}" for k, near in pairs if near]
    return f"; did you mean {', '.join(named)}?" if named else ""
