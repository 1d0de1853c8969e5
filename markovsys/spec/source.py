"""The text of a spec: reading it, parsing its YAML, and the rules every value obeys.

One owner for what a spec file may contain before its sections are read
(:mod:`markovsys.spec.load` then checks the sections):

* at most :data:`MAX_SPEC_BYTES` of UTF-8 text, without NUL bytes;
* YAML parsed by a ``yaml.SafeLoader`` with YAML 1.2 booleans and floats
  (:class:`_SpecLoader`), nested at most :data:`MAX_DEPTH` mappings and lists
  deep; no alias of a mapping or a list (they let a small file expand without
  bound); merge keys ``<<:`` with a mapping written in place;
* every key a string (``null:``, ``1:`` and ``? [a, b]`` are refused: YAML
  would make them ``None``, ``1`` and a list);
* only strings, numbers, booleans, ``null``, lists and mappings as values
  (a timestamp such as ``2024-01-01`` must be quoted);
* every number finite and below :data:`MAX_MAGNITUDE` in magnitude
  (:func:`check_values`), wherever it is, ``behavior.options`` and
  ``behavior.design`` included: NaN compares false with everything, so a NaN
  bound or probability would silently change what a rule or a cascade does.

Every refusal is a :class:`~markovsys.errors.SpecError` with the file, the line
and column, and the key path (:func:`parse` records the position of every key).

Examples
--------
>>> data, marks = parse("markovsys: 1\\nname: d\\n", "d.yaml")
>>> data, marks["name"]
({'markovsys': 1, 'name': 'd'}, (2, 1))
>>> parse("a: .nan\\n", "d.yaml")[0]["a"]
nan
>>> check_values({"a": [1, float("nan")]}, lambda path, message: print(path, message))
a[1] must be a finite number below 1e100, got nan (every number of a spec is finite, \
|x| < 1e100)
"""

from __future__ import annotations

import datetime
import math
import os
import re
from typing import Any, Callable, NoReturn

import yaml

from ..errors import SpecError

__all__ = ["MAX_SPEC_BYTES", "MAX_DEPTH", "MAX_MAGNITUDE", "read_text", "parse", "check_values",
           "join_path", "parent_path"]

#: The largest spec file read, in bytes (16 MiB; the largest shipped spec is below 20 kB,
#: a table of 100,000 states about 5 MB). Beyond, reading and parsing would take
#: gigabytes (``validate /dev/zero``).
MAX_SPEC_BYTES = 16 * 2**20
#: The deepest nesting of mappings and lists (a rule's ``all:`` or ``any:`` counts two:
#: the mapping and its list). Python's recursion limit would stop deeper input with a
#: RecursionError somewhere in PyYAML or jsonschema, without a line.
MAX_DEPTH = 64
#: Every number of a spec is below this in magnitude (and finite); the messages write it 1e100.
MAX_MAGNITUDE = 1e100

_MERGE = "tag:yaml.org,2002:merge"
_STR = "tag:yaml.org,2002:str"
_YAML_NAMES = {"tag:yaml.org,2002:null": "null", "tag:yaml.org,2002:bool": "a boolean",
               "tag:yaml.org,2002:int": "an integer", "tag:yaml.org,2002:float": "a number",
               "tag:yaml.org,2002:timestamp": "a date"}


class _TooDeep(yaml.YAMLError):
    """The YAML nests deeper than :data:`MAX_DEPTH` at ``mark``, below ``path``."""

    def __init__(self, mark, path):
        super().__init__("nested too deeply")
        self.mark, self.path = mark, path


class _SpecLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with YAML 1.2 booleans and floats, and a nesting limit.

    PyYAML follows YAML 1.1, where ``on``, ``off``, ``yes`` and ``no`` are
    booleans (the spec's cascade key ``on`` must stay a string) and ``1e-5``
    or ``1.0e3`` are strings (rates are written that way). Here only ``true``
    and ``false`` are booleans and every YAML 1.2 number is a number. It
    constructs plain data only, exactly as ``yaml.safe_load`` does. Composing a
    collection deeper than :data:`MAX_DEPTH` raises (PyYAML's composer recurses
    once per level).
    """

    def compose_node(self, parent, index):
        if not self.check_event(yaml.MappingStartEvent, yaml.SequenceStartEvent):
            return super().compose_node(parent, index)
        path = self.__dict__.setdefault("_spec_path", [])
        if len(path) >= MAX_DEPTH:
            raise _TooDeep(self.peek_event().start_mark, list(path))
        path.append(index.value if isinstance(index, yaml.ScalarNode) else index)
        try:
            return super().compose_node(parent, index)
        finally:
            path.pop()


_SpecLoader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in resolvers
         if tag not in ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:float")]
    for ch, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_SpecLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
    list("tTfF"))
_SpecLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def read_text(path: str | os.PathLike) -> str:
    """The text of the spec file ``path``, at most :data:`MAX_SPEC_BYTES` of UTF-8.

    Raises
    ------
    SpecError
        If the file cannot be read, is larger, or is not UTF-8 text.
    """
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_SPEC_BYTES + 1)
    except OSError as exc:
        raise SpecError(f"cannot read the spec: {exc.strerror or exc}", file=path) from None
    if len(raw) > MAX_SPEC_BYTES:
        raise SpecError(f"the spec is larger than {MAX_SPEC_BYTES // 2**20} MiB "
                        f"({MAX_SPEC_BYTES} bytes), the most markovsys reads; a spec is a "
                        "YAML text file", file=path)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(
            f"not a text file (byte {exc.start} is not UTF-8); a spec is a YAML text file",
            file=path,
        ) from None


def parse(text: str, source: str) -> tuple[object, dict[str, tuple[int, int]]]:
    """The plain data of the YAML ``text`` and the line and column of every key path.

    Raises
    ------
    SpecError
        For text that is too large, not YAML, or breaks a rule of the module
        docstring; with the line, column and key path where known.
    """
    if len(text) > MAX_SPEC_BYTES:
        raise SpecError(f"the spec is larger than {MAX_SPEC_BYTES} characters, the most "
                        "markovsys reads", file=source)
    if "\x00" in text:
        raise SpecError("not a text file (it contains NUL bytes); a spec is a YAML text file",
                        file=source)
    loader = _SpecLoader(text)
    try:
        node = loader.get_single_node()
        marks: dict[str, tuple[int, int]] = {}
        if node is None:
            return None, marks
        _collect_marks(node, "", marks, source, set())
        return loader.construct_document(node), marks  # a SafeLoader: plain data only
    except _TooDeep as exc:
        raise SpecError(f"nested too deeply: more than {MAX_DEPTH} levels of mappings and "
                        "lists (a rule's all/any counts two); a spec needs far fewer",
                        file=source, line=exc.mark.line + 1, column=exc.mark.column + 1,
                        key_path=_path_of(exc.path) or None) from None
    except RecursionError:
        raise SpecError("the YAML is nested too deeply to be a spec", file=source) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        context = getattr(exc, "context", None)
        msg = f"invalid YAML: {problem}" + (f" ({context})" if context else "")
        raise SpecError(msg, file=source, line=mark.line + 1 if mark else None,
                        column=mark.column + 1 if mark else None) from None
    finally:
        loader.dispose()


def _path_of(parts) -> str:
    path = ""
    for p in parts:
        if p is not None:
            path = join_path(path, p)
    return path


def parent_path(path: str) -> str:
    """The key path one level up: ``a.b[2]`` -> ``a.b`` -> ``a`` -> ``""``."""
    if path.endswith("]"):
        return path[: path.rindex("[")]
    if "." in path:
        return path[: path.rindex(".")]
    return ""


def join_path(path: str, key: str | int) -> str:
    """``path[key]`` for a list index, else ``path.key``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def _fail_at(node, message, source, path):
    raise SpecError(message, file=source, line=node.start_mark.line + 1,
                    column=node.start_mark.column + 1, key_path=path or None)


def _key_of(knode, path, source) -> str:
    """The string a key node stands for; anything but a plain string is refused."""
    if not isinstance(knode, yaml.ScalarNode):
        _fail_at(knode, "a key must be a string, got a "
                 f"{'list' if isinstance(knode, yaml.SequenceNode) else 'mapping'} "
                 "(a complex key '? ...'); write the key as a plain word", source, path)
    if knode.tag != _STR:
        what = _YAML_NAMES.get(knode.tag, f"a {knode.tag.rsplit(':', 1)[-1]}")
        _fail_at(knode, f"a key must be a string, got {what} (YAML reads {knode.value!r} as "
                 f"{what}); put it in quotes ('{knode.value}') if the word is meant", source,
                 join_path(path, knode.value))
    return knode.value


def _collect_marks(node, path, marks, source, seen_nodes):
    """Record the position of ``node`` and every key below it; refuse aliases of
    collections, keys that are not strings and duplicate keys."""
    if id(node) in seen_nodes and isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        # an alias to a collection: specs need none, and following them lets a
        # small file expand without bound ("billion laughs")
        _fail_at(node, "YAML aliases of mappings or lists (*name) are not supported in a "
                       "spec; write the values out", source, path)
    seen_nodes.add(id(node))
    marks[path] = (node.start_mark.line + 1, node.start_mark.column + 1)
    if isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _collect_marks(item, join_path(path, i), marks, source, seen_nodes)
    if not isinstance(node, yaml.MappingNode):
        return
    own = marks[path]
    merged = [v for k, v in node.value if k.tag == _MERGE]
    for vnode in merged:  # '<<: {...}' or '<<: [{...}, ...]': the earlier mapping wins
        parts = vnode.value if isinstance(vnode, yaml.SequenceNode) else [vnode]
        for part in reversed(parts):
            if isinstance(part, yaml.MappingNode):
                _collect_marks(part, path, marks, source, seen_nodes)
    marks[path] = own
    seen: dict[str, int] = {}
    for knode, vnode in node.value:
        if knode.tag == _MERGE:
            continue
        key = _key_of(knode, path, source)
        sub = join_path(path, key)
        if key in seen:
            _fail_at(knode, f"duplicate key '{key}' (first at line {seen[key]}); each key may "
                            "appear once", source, sub)
        seen[key] = knode.start_mark.line + 1
        _collect_marks(vnode, sub, marks, source, seen_nodes)
        marks[sub] = (knode.start_mark.line + 1, knode.start_mark.column + 1)


def _short(value) -> str:
    text = str(value)
    return text if len(text) <= 40 else text[:40] + "..."


def check_values(data: Any, fail: Callable[[str, str], NoReturn], path: str = "",
                 depth: int = 0) -> None:
    """Hold every value of ``data`` to the rules of the module docstring.

    Parameters
    ----------
    data : object
        The spec as plain data.
    fail : callable
        ``fail(key_path, message)``, which raises.
    path : str
        The key path of ``data``.
    depth : int
        How many mappings and lists ``data`` is inside.
    """
    if isinstance(data, bool) or data is None or isinstance(data, str):
        return
    if isinstance(data, (int, float)):
        try:
            ok = math.isfinite(data) and abs(data) < MAX_MAGNITUDE
        except OverflowError:  # an integer beyond a float
            ok = False
        if not ok:
            fail(path, f"must be a finite number below 1e100, got {_short(data)} (every "
                       "number of a spec is finite, |x| < 1e100)")
        return
    if not isinstance(data, (dict, list)):
        hint = ("YAML reads an unquoted date as a date: put it in quotes"
                if isinstance(data, (datetime.date, datetime.datetime)) else
                "YAML tags such as !!binary, !!set, !!omap and !!pairs have no place in a spec")
        fail(path, f"expected a string, number, boolean, list or mapping, got "
                   f"{type(data).__name__} {_short(data)!r} ({hint})")
    if depth >= MAX_DEPTH:
        fail(path, f"nested too deeply: more than {MAX_DEPTH} levels of mappings and lists "
                   "(a rule's all/any counts two); a spec needs far fewer")
    if isinstance(data, list):
        for i, item in enumerate(data):
            check_values(item, fail, join_path(path, i), depth + 1)
        return
    for key, value in data.items():
        if not isinstance(key, str):
            fail(path, f"a key must be a string, got {type(key).__name__} {_short(key)!r}")
        check_values(value, fail, join_path(path, key), depth + 1)
