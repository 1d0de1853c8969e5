"""``markovsys explain``: how one state arises, where it leads, and the class the last run gave it.

:func:`explain` joins the chain's answer (:func:`markovsys.chain.explain.explain_state`:
shortest event paths, level, outgoing transitions) with the class: when the
spec has a ``behavior`` section and the result cache holds the state's result
for the spec's current model, options, design and model code (the same key a
run uses, :func:`markovsys.evaluation.runner.plan_jobs`), the class, the
metrics and the class rule that matched
(:func:`markovsys.assessment.classify.matching_class`). It never runs the
behavioural model: a state not in the cache is reported as such, with the
command that evaluates it.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..assessment.classify import TRUNCATED, matching_class, rule_holds
from ..chain.explain import MAX_PATHS, StateExplanation, explain_state
from ..chain.generator import Chain, build_chain
from ..spec.load import Spec, load_spec
from ..evaluation.cache import default_cache_path

__all__ = ["ClassVerdict", "Explanation", "explain", "explanation_text", "rule_text"]

_OPS = {"below": "<", "above": ">", "at_least": ">=", "at_most": "<="}


@dataclass(frozen=True)
class ClassVerdict:
    """The class of a state as the last run assigned it (from the result cache).

    Attributes
    ----------
    status : {"cached", "not_cached", "no_behavior", "truncated"}
        Whether the cache held the state's result (``truncated`` is never
        evaluated; ``no_behavior``: the spec names no behavioural model).
    message : str
        One sentence: what was found, or how to get it (``markovsys run``).
    class_name : str or None
    why : str or None
        Why the class is ``unknown``, when it is.
    matched : str or None
        The class whose rule decided (``None`` for ``unknown``,
        ``unclassified`` and ``evaluated``).
    rule : Mapping or None
        Its ``when`` (``None`` for a default class).
    checks : tuple of (str, str, bool)
        Each class tried, worst first, up to the one that decided: its name,
        its rule as text and whether it held.
    metrics : Mapping[str, float]
    evaluation : str or None
        The cached status (``ok`` or ``failed``) and, for a failure, its message.
    cache : str or None
        The cache file read.
    """

    status: str
    message: str
    class_name: str | None = None
    why: str | None = None
    matched: str | None = None
    rule: Mapping[str, Any] | None = None
    checks: tuple = ()
    metrics: Mapping[str, float] = field(default_factory=dict)
    evaluation: str | None = None
    cache: str | None = None

    def to_dict(self) -> dict:
        """A JSON-ready dict (the ``class`` part of ``markovsys explain --format json``)."""
        return {"status": self.status, "message": self.message, "class": self.class_name,
                "why": self.why, "matched": self.matched,
                "rule": None if self.rule is None else dict(self.rule),
                "checks": [{"class": c, "rule": r, "holds": h} for c, r, h in self.checks],
                "metrics": dict(self.metrics), "evaluation": self.evaluation,
                "cache": self.cache}


@dataclass(frozen=True)
class Explanation:
    """What :func:`explain` finds: the spec, the state's paths and transitions, its class."""

    spec_name: str
    source: str
    state: StateExplanation
    verdict: ClassVerdict

    def to_dict(self) -> dict:
        """The structure ``markovsys explain --format json`` prints (see the README)."""
        return {"spec": self.spec_name, "source": self.source, "state": self.state.to_dict(),
                "class": self.verdict.to_dict()}


def rule_text(rule: Mapping[str, Any]) -> str:
    """A class rule as text.

    Examples
    --------
    >>> rule_text({"any": [{"metric": "flow", "below": 10}, {"metric": "head", "at_most": 5}]})
    '(flow < 10 or head <= 5)'
    """
    if "all" in rule:
        return "(" + " and ".join(rule_text(r) for r in rule["all"]) + ")"
    if "any" in rule:
        return "(" + " or ".join(rule_text(r) for r in rule["any"]) + ")"
    (op, bound), = ((k, v) for k, v in rule.items() if k != "metric")
    return f"{rule['metric']} {_OPS[op]} {bound:g}"


def _checks(metrics, classes) -> tuple:
    out = []
    for c in classes:
        if c.when is None:
            out.append((c.name, "default", True))
            break
        try:
            holds = rule_holds(c.when, metrics)
        except KeyError:
            out.append((c.name, rule_text(c.when), False))
            break
        out.append((c.name, rule_text(c.when), holds))
        if holds:
            break
    return tuple(out)


def _verdict(chain: Chain, i: int, cache) -> ClassVerdict:
    """The class of state ``i`` from the cache, without running the model."""
    spec = chain.spec
    if i == chain.truncated:
        return ClassVerdict("truncated", "never evaluated: it stands for every state beyond "
                            "state_space.max_events", class_name=TRUNCATED)
    if spec.behavior is None:
        return ClassVerdict("no_behavior", "the spec has no 'behavior' section, so its states "
                            "are not evaluated or classified")
    path = str(cache) if cache is not None else default_cache_path(spec)
    run_hint = f"`markovsys run {spec.source}` evaluates and classifies every state"
    if not os.path.isfile(path):
        return ClassVerdict("not_cached", f"no result cache at {path}; {run_hint}", cache=path)
    from ..evaluation.cache import ResultCache
    from ..evaluation.contract import full_design
    from ..evaluation.fingerprint import model_fingerprint
    from ..evaluation.runner import plan_jobs, spec_model

    model, ref = spec_model(spec)
    design = full_design(model, spec.behavior.design)
    job, = plan_jobs(chain, model, dict(spec.behavior.options), design, [i],
                     model_fingerprint(model, ref.name))
    with ResultCache(path) as db:
        rec = db.get(job.key)
    if rec is None:
        return ClassVerdict("not_cached", f"{path} holds no result for this state with the "
                            f"current model {model.name!r} version {model.version}, its code, "
                            f"options and design; {run_hint}", cache=path)
    metrics = dict(rec.metrics) if rec.ok else None
    name, why, cls = matching_class(metrics, spec.classes)
    evaluation = "ok" if rec.ok else f"failed: {rec.message}"
    return ClassVerdict("cached", f"from {path}", class_name=name, why=why,
                        matched=None if cls is None else cls.name,
                        rule=None if cls is None or cls.when is None else cls.when,
                        checks=_checks(metrics, spec.classes) if metrics is not None else (),
                        metrics=dict(rec.metrics), evaluation=evaluation, cache=path)


def explain(spec_or_path: Spec | str | os.PathLike, label: str, *,
            cache: str | os.PathLike | None = None, chain: Chain | None = None,
            max_paths: int = MAX_PATHS) -> Explanation:
    """How the state ``label`` arises, where it leads, and its class in the last run.

    Parameters
    ----------
    spec_or_path : Spec or path
    label : str
        A state label (its modes in any order in the ``aggregated`` order).
    cache : path, optional
        The result cache to read (default: the one beside the spec, as ``markovsys run``).
    chain : Chain, optional
        The spec's chain, if already built.
    max_paths : int, optional
        At most this many shortest paths are listed.

    Returns
    -------
    Explanation

    Raises
    ------
    ChainError
        If no state has that label (naming the closest ones).
    SpecError, BehaviorError
        If the spec is invalid or its model cannot be loaded (only looked at
        when a cache file exists).

    Examples
    --------
    >>> import markovsys as ms
    >>> spec = ms.loads_spec('''
    ... markovsys: 1
    ... name: two
    ... components:
    ...   - {name: a, modes: [{name: failed, rate: 1.0e-3}]}
    ...   - {name: b, modes: [{name: failed, rate: 2.0e-3}]}
    ... ''')
    >>> x = explain(spec, "b.failed+a.failed")
    >>> x.state.label, x.state.level, x.state.n_paths, x.verdict.status
    ('a.failed+b.failed', 2, 2, 'no_behavior')
    """
    spec = spec_or_path if isinstance(spec_or_path, Spec) else load_spec(spec_or_path)
    chain = build_chain(spec) if chain is None else chain
    state = explain_state(chain, label, max_paths=max_paths)
    return Explanation(spec.name, spec.source, state, _verdict(chain, state.index, cache))


def _rate(v: float, unit: str) -> str:
    return f"{v:.6g} /{unit}"


def _step_lines(step, unit: str) -> list[str]:
    if step.kind == "repair":
        return [f"repair {step.mode}: {step.source} -> {step.target} "
                f"(rate {_rate(step.rate_per_time_unit, unit)})"]
    lines = [f"{step.mode} fails (rate {_rate(step.rate_per_time_unit, unit)}): "
             f"{step.source} -> {step.target}"]
    if step.transition_rate_per_time_unit != step.rate_per_time_unit:
        lines[0] += f" (transition rate {_rate(step.transition_rate_per_time_unit, unit)})"
    for b in step.branches:
        if not b.cascades:
            continue
        many = len(step.branches) > 1
        if many:
            lines.append(f"  branch of probability {b.probability:.6g}:")
        for c in b.cascades:
            then = ", ".join(c.then)
            if not c.happened:
                what = f"did not happen (1 - p = {1 - c.probability:.6g})"
            elif c.failed:
                what = (f"happened (p = {c.probability:.6g}), failed "
                        + ", ".join(f"{k}*{n}" if n > 1 else k for k, n in c.failed.items()))
            else:
                what = f"happened (p = {c.probability:.6g}), no unit left to fail"
            lines.append(("    " if many else "  ")
                         + f"cascades[{c.cascade}] (on {c.on} then {then}): {what}")
    return lines


def _verdict_lines(v: ClassVerdict) -> list[str]:
    if v.status != "cached":
        head = f"class: {v.class_name}: " if v.class_name else "class: "
        return [head + v.message]
    lines = [f"class: {v.class_name} ({v.message}; evaluation {v.evaluation})"]
    if v.why:
        lines.append(f"  {v.why}")
    for name, rule, holds in v.checks:
        lines.append(f"  {name}: {rule}: {'holds' if holds else 'does not hold'}")
    if v.metrics:
        lines.append("  metrics: " + ", ".join(f"{k} = {x:.6g}" for k, x in v.metrics.items()))
    return lines


def explanation_text(x: Explanation) -> str:
    """The text ``markovsys explain`` prints."""
    st, unit = x.state, x.state.time_unit
    level = st.level if st.level >= 0 else "- (beyond state_space.max_events)"
    lines = [f"{st.label} (state {st.index} of {x.spec_name}): level {level}"]
    if st.path_events < 0:
        lines.append("no path of transitions reaches it")
    elif st.index == 0:
        lines.append("the initial state")
    else:
        more = f", {len(st.paths)} shown" if len(st.paths) < st.n_paths else ""
        n = st.n_paths if isinstance(st.n_paths, int) else f"about {st.n_paths:.3g}"
        lines.append(f"shortest paths from nominal: {n}, each of {st.path_events} failure "
                     f"event{'s' if st.path_events != 1 else ''}{more}")
        if st.path_events > st.level >= 0:
            lines.append(f"(the sequence order: its level is that of its set of failed modes, "
                         f"{st.level} event{'s' if st.level != 1 else ''})")
        for k, path in enumerate(st.paths, 1):
            lines.append(f"path {k}:")
            for j, step in enumerate(path, 1):
                body = _step_lines(step, unit)
                lines.append(f"  {j}. {body[0]}")
                lines += [f"     {b}" for b in body[1:]]
    if st.outgoing:
        lines.append(f"outgoing transitions (total rate {_rate(st.exit_rate_per_time_unit, unit)}):")
        lines += [f"  -> {t.target}: {_rate(t.rate_per_time_unit, unit)} ({t.kind} of {t.mode})"
                  for t in st.outgoing]
    else:
        lines.append("outgoing transitions: none (absorbing)")
    lines += _verdict_lines(x.verdict)
    return "\n".join(lines)
