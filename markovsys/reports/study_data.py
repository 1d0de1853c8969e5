"""The machine-readable files of a design study: ``study.json`` and the CSV tables.

Every number of :class:`markovsys.workflows.study.StudyResult` in full (``nan``
as ``null`` in JSON, as an empty cell in CSV): ``study.json``, ``runs.csv``,
``probabilities.csv``, ``designs.csv``, ``design_properties.csv`` (a model with
``describe_design``), ``design_sensitivities.csv``, ``rate_sensitivities.csv``,
``availability_sensitivities.csv`` (with intervals), ``global_sensitivity.csv``
(with ``--global``) and ``importance.csv``. What each holds is described in
:mod:`markovsys.reports.study_report`, which writes them with the plots and pages.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..evaluation.plugins import DESIGN_COLUMN, DesignProperties
from ..spec.study import BASELINE
from .formatting import csv_text, document_head, json_number, time_text
from .protocol import StudyResultLike

__all__ = ["to_dict", "csv_files", "period_key"]

#: The columns of ``global_sensitivity.csv`` (fields of a GlobalRow, then the flags).
_GLOBAL_FIELDS = ("period", "measure", "output", "variable", "first_order", "first_order_conf",
                  "total", "total_conf", "one_at_a_time", "spread")

_num = json_number


def period_key(result: StudyResultLike, t: float) -> str:
    """``20000 h``: the key of a period in study.json and the CSV headers."""
    return time_text(t, result.spec.time_unit)


def _fields(obj) -> dict:
    """The fields of a result record that are not mappings, floats as JSON numbers."""
    return {k: (_num(v) if isinstance(v, float) else v) for k, v in vars(obj).items()
            if not isinstance(v, dict)}


def _numbers(mapping) -> dict:
    return {k: _num(x) for k, x in mapping.items()}


def _property_rows(p: DesignProperties) -> list[dict]:
    """``[{"design": name, property: value, ...}]``, one per design (integers stay integers)."""
    return [{DESIGN_COLUMN: d, **{n: v if isinstance(v, int) else _num(v)
                             for n, v in zip(p.names, row)}}
            for d, row in zip(p.designs, p.values)]


def to_dict(result: StudyResultLike) -> dict:
    """The JSON form of a :class:`markovsys.workflows.study.StudyResult` (``nan`` becomes
    ``null``).

    ``design_properties`` (one mapping per design: ``design`` and the model's
    properties) is there only for a model with ``describe_design``; a state's ``note``
    only where the model gave one."""
    spec, chain, cfg = result.spec, result.chain, result.config
    assert spec.behavior is not None  # a study's spec names its model (workflows.study checks)
    state_classes = result.state_classes
    designs = []
    for d in result.designs:
        ev = result.evaluations[d.name]
        states = []
        for s in ev.states:
            states.append({"label": s.label, "class": state_classes[d.name][s.index],
                           "status": s.status, "message": s.message, "cached": s.cached,
                           "metrics": {k: _num(v) for k, v in sorted(s.metrics.items())},
                           **({"note": s.note} if s.note else {})})
        designs.append({
            "name": d.name, "variable": d.variable, "level": d.level, "value": d.value,
            "design": dict(d.design),
            "expected_performance": [_num(x) for x in result.expected_performance[d.name]],
            "unknown_probability": [_num(x) for x in result.unknown_probability[d.name]],
            "class_probabilities": {c: [_num(x) for x in v] for c, v in
                                    result.class_probabilities[d.name].items()},
            "expected_availability": (None if result.expected_availability is None
                                      else _num(result.expected_availability[d.name])),
            **_bounds_dict(result, d.name),
            "states": states})
    properties: dict[str, Any] = ({} if result.design_properties is None
                  else {"design_properties": _property_rows(result.design_properties)})
    if result.global_sensitivity is not None:
        properties["global_sensitivity"] = _global_dict(result.global_sensitivity)
    return {
        **document_head(spec),
        "model": {"name": result.evaluations[BASELINE].model,
                  "version": result.evaluations[BASELINE].version,
                  "options": dict(spec.behavior.options)},
        "study": {"metric": cfg.metric, "periods": list(cfg.periods),
                  "tolerance": getattr(result, "tolerance", None),
                  "probabilities": cfg.probabilities, "rate_perturbation": cfg.rate_perturbation,
                  "loss_class": cfg.loss_class,
                  "variables": [{"name": v.name, "label": v.label, "low": v.low,
                                 "baseline": v.baseline, "high": v.high}
                                for v in cfg.variables]},
        "runs": {"pairs": result.runs.n_pairs, "jobs": result.runs.n_jobs,
                 "evaluated": result.runs.n_evaluated, "cached": result.runs.n_cached,
                 "failed": result.runs.n_failed, "elapsed_s": result.runs.elapsed_s,
                 "executor": result.runs.executor, "cache": result.runs.cache_path},
        "warnings": list(result.warnings),
        "states": list(chain.labels),
        "probabilities": {period_key(result, t): [_num(x) for x in result.probabilities[i]]
                          for i, t in enumerate(result.periods)},
        "designs": designs,
        **properties,
        "design_sensitivities": [
            {**_sensitivity_fields(result, s), "dclass_dx": _numbers(s.dclass_dx),
             "dclass_range": _numbers(s.dclass_range),
             "expectation_ratio": _num(s.expectation_ratio)}
            for s in result.design_sensitivities],
        "rate_sensitivities": [
            {**_fields(s), "class_probabilities": _numbers(s.class_probabilities),
             "dclass_drate": _numbers(s.dclass_drate),
             "delta_class_fd": _numbers(s.delta_class_fd)}
            for s in result.rate_sensitivities],
        "availability_sensitivities": [_fields(s) for s in result.availability_sensitivities],
        "importance": {period_key(result, t): [_fields(m) for m in ranking]
                       for t, ranking in result.importance.items()},
        "series": [{"design": s.design, "state": s.state, "status": s.status,
                    "message": s.message} for s in result.series],
    }


def _sensitivity_fields(result: StudyResultLike, s) -> dict:
    """A design sensitivity's fields; the interval of its EG range only with a tolerance."""
    fields = _fields(s)
    if getattr(result, "tolerance", None) is None:
        fields.pop("deg_range_lower", None)
        fields.pop("deg_range_upper", None)
    return fields


def _bounds_dict(result: StudyResultLike, name: str) -> dict:
    """``{"bounds": ...}`` of a design evaluated within a tolerance (else nothing)."""
    b = getattr(result, "bounds", {}).get(name)
    if b is None:
        return {}

    def pair(bound):
        return {"lower": [_num(x) for x in np.atleast_1d(bound.lower)],
                "upper": [_num(x) for x in np.atleast_1d(bound.upper)]}

    return {"bounds": {
        "tolerance": b.tolerance, "evaluated_states": b.evaluated_states,
        "unevaluated_probability": [_num(x) for x in b.unevaluated_probability],
        "expected_performance": {m: pair(v) for m, v in b.expected_performance.items()},
        "class_probabilities": {c: pair(v) for c, v in b.classes.items()},
        "expected_availability": (None if b.expected_availability is None
                                  else pair(b.expected_availability))}}


def _global_dict(g) -> dict:
    """The JSON form of a :class:`~markovsys.workflows.globalstudy.GlobalSensitivity`."""
    return {"samples": g.samples, "evaluations": g.n_evaluations, "training_designs": g.n_training,
            "latin_hypercube": [list(v) for v in g.latin], "seed": g.seed,
            "surrogate": g.surrogate, "failed_pairs": g.n_failed,
            "conf_level": g.analysis.conf_level,
            "rows": [{**_fields(r), "interaction": _num(r.interaction), "flags": list(r.flags)}
                     for r in g.rows]}


def csv_files(result: StudyResultLike) -> dict[str, bytes]:
    """Every CSV table of the study: file name -> content, in writing order."""
    chain = result.chain
    files = {}
    per = [period_key(result, t) for t in result.periods]

    def put(name, header, rows):
        files[name] = csv_text(header, rows)

    metrics = sorted({m for ev in result.evaluations.values() for m in ev.metric_names})
    state_classes = result.state_classes
    notes = result.has_notes
    rows = []
    for d in result.designs:
        ev = result.evaluations[d.name]
        for s in ev.states:
            rows.append([d.name, d.variable or "", d.level, "" if d.value is None else d.value,
                         s.label, state_classes[d.name][s.index], s.status]
                        + [float(s.metrics[m]) if s.ok and m in s.metrics else float("nan")
                           for m in metrics] + [s.message] + ([s.note or ""] if notes else []))
    put("runs.csv", ["design", "variable", "level", "value", "state", "class", "status"]
        + metrics + ["message"] + (["note"] if notes else []), rows)

    put("probabilities.csv", ["state"] + [f"p({p})" for p in per],
        [[lab] + [float(result.probabilities[i, k]) for i in range(len(per))]
         for k, lab in enumerate(chain.labels)])

    rows = []
    for d in result.designs:
        row = [d.name, d.variable or "", d.level, "" if d.value is None else d.value]
        row += [float(x) for x in result.expected_performance[d.name]]
        row += [float(x) for x in result.unknown_probability[d.name]]
        for c in result.class_names:
            row += [float(x) for x in result.class_probabilities[d.name][c]]
        row.append(float("nan") if result.expected_availability is None
                   else float(result.expected_availability[d.name]))
        rows.append(row)
    put("designs.csv", ["design", "variable", "level", "value"] + [f"EG({p})" for p in per]
        + [f"unknown_p({p})" for p in per]
        + [f"P_{c}({p})" for c in result.class_names for p in per] + ["EA"], rows)

    props = result.design_properties
    if props is not None:
        put("design_properties.csv", [DESIGN_COLUMN, *props.names],
            [[d, *row] for d, row in zip(props.designs, props.values)])

    heads = ["variable", "period", "x_low", "x_baseline", "x_high", "eg_low", "eg_baseline",
             "eg_high", "deg_dx", "deg_per_10pct", "deg_range", "gn_low", "gn_baseline",
             "gn_high", "dgn_dx", "dgn_per_10pct", "dgn_range", "expectation_ratio",
             "unknown_probability"] + [f"dP_{c}_dx" for c in result.class_names]
    put("design_sensitivities.csv", heads,
        [[getattr(s, h) for h in heads[:19]]
         + [s.dclass_dx.get(c, float("nan")) for c in result.class_names]
         for s in result.design_sensitivities])

    heads = ["parameter", "kind", "rate_per_time_unit", "time", "expected_performance",
             "deg_drate", "deg_dlograte", "perturbation", "delta_eg_fd", "deg_drate_fd"]
    put("rate_sensitivities.csv",
        heads + [f"{k}_{c}" for k in ("P", "dP_drate", "dP_fd") for c in result.class_names],
        [[getattr(s, h) for h in heads]
         + [m.get(c, float("nan")) for m in (s.class_probabilities, s.dclass_drate,
                                             s.delta_class_fd) for c in result.class_names]
         for s in result.rate_sensitivities])

    if result.availability_sensitivities:
        heads = ["parameter", "kind", "rate_per_time_unit", "expected_availability",
                 "dea_drate", "dea_dlograte", "perturbation", "delta_ea_fd", "dea_drate_fd"]
        put("availability_sensitivities.csv", heads,
            [[getattr(s, h) for h in heads] for s in result.availability_sensitivities])

    if result.global_sensitivity is not None:
        put("global_sensitivity.csv", [*_GLOBAL_FIELDS, "interaction", "flags"],
            [[getattr(r, h) for h in _GLOBAL_FIELDS] + [r.interaction, "; ".join(r.flags)]
             for r in result.global_sensitivity.rows])

    heads = ["time", "rank", "parameter", "perturbation", "loss_class", "loss_probability",
             "delta_loss_probability", "dloss_dlograte", "delta_eg", "deg_dlograte"]
    put("importance.csv", heads,
        [[getattr(m, h) if h != "loss_class" else m.loss_class or "" for h in heads]
         for ranking in result.importance.values() for m in ranking])
    return files
