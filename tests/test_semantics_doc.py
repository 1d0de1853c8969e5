"""docs/semantics.md: every spec on the page gives exactly the states, levels,
transitions and errors written under it (the convention is at the top of the page)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

import markovsys as ms
from markovsys.errors import SpecError

DOC = Path(__file__).resolve().parents[1] / "docs" / "semantics.md"

_FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
_STATE = re.compile(r"^(\S+)\s+level\s+(-|\d+)$")
_TRANSITION = re.compile(r"^(\S+)\s+->\s+(\S+)\s+rate\s+(\S+)$")
_ERROR = re.compile(r"^error:\s+(.+)$")


def examples(text: str) -> list[tuple[str, str, str]]:
    """(section title, yaml, text) for every yaml block and the text block after it."""
    blocks = [(m.start(), m.group(1), m.group(2)) for m in _FENCE.finditer(text)]
    titles = [(m.start(), m.group(1)) for m in re.finditer(r"^## (.+)$", text, re.M)]
    out = []
    for k, (pos, lang, body) in enumerate(blocks):
        if lang != "yaml":
            continue
        assert k + 1 < len(blocks) and blocks[k + 1][1] == "text", \
            f"the yaml block at offset {pos} of {DOC.name} has no text block after it"
        title = [t for p, t in titles if p < pos][-1]
        out.append((title, body, blocks[k + 1][2]))
    return out


def expected(block: str):
    states, transitions, errors = {}, {}, []
    for line in block.strip().splitlines():
        line = line.strip()
        if m := _STATE.match(line):
            states[m.group(1)] = -1 if m.group(2) == "-" else int(m.group(2))
        elif m := _TRANSITION.match(line):
            transitions.setdefault(m.group(1), {})[m.group(2)] = float(m.group(3))
        elif m := _ERROR.match(line):
            errors.append(m.group(1))
        else:
            raise AssertionError(f"{DOC.name}: cannot read the line {line!r}")
    return states, transitions, errors


def outgoing(chain, label: str) -> dict[str, float]:
    q = chain.generator.tocsr()
    i = chain.index(label)
    row = q.getrow(i)
    return {chain.labels[j]: float(r) for j, r in zip(row.indices, row.data) if j != i and r}


EXAMPLES = examples(DOC.read_text(encoding="utf-8"))


def test_the_page_has_an_example_per_rule():
    sections = re.findall(r"^## (.+)$", DOC.read_text(encoding="utf-8"), re.M)
    assert len(sections) >= 8
    assert {t for t, _, _ in EXAMPLES} == set(sections)


@pytest.mark.parametrize("title, spec_text, block", EXAMPLES,
                         ids=[f"{k}-{t[:40]}" for k, (t, _, _) in enumerate(EXAMPLES)])
def test_example(title, spec_text, block):
    states, transitions, errors = expected(block)
    if errors:
        with pytest.raises(SpecError) as exc:
            ms.build_chain(ms.loads_spec(spec_text))
        for e in errors:
            assert e in str(exc.value)
        return
    chain = ms.build_chain(ms.loads_spec(spec_text))
    got = {st.label: st.events for st in chain.states}
    assert got == states
    for source, targets in transitions.items():
        have = outgoing(chain, source)
        assert set(have) == set(targets), source
        for t, r in targets.items():
            assert math.isclose(have[t], r, rel_tol=1e-12), (source, t)
