"""The report of a design study: tables (CSV, JSON), plots (PNG), Markdown and HTML.

What :func:`markovsys.workflows.study.study` computed, in the forms of [Agte2010]_:

Tables
    ``study.json`` (every number), ``runs.csv`` (per design and state: the
    metrics and the class), ``probabilities.csv`` (per period the state
    probabilities: the paper's Table 2 analogue), ``designs.csv`` (per design
    EG, the class probabilities and EA per period), ``design_properties.csv``
    (per design what the model's ``describe_design`` says of it; only for a
    model that has the hook), ``design_sensitivities.csv``,
    ``rate_sensitivities.csv``, ``availability_sensitivities.csv`` and
    ``importance.csv``; with ``--global`` also ``global_sensitivity.csv`` (and
    ``global_sensitivity`` in ``study.json``: the Sobol indices beside the
    one-at-a-time changes, :mod:`markovsys.workflows.globalstudy`). When the model gave notes
    (:attr:`markovsys.Evaluation.note`), ``runs.csv`` has a last column ``note``,
    every state of ``study.json`` that has one a ``note``, and the reports a table
    "Why states are lost": every design in every state not in the up class, with
    its class, metric and note (:attr:`~markovsys.workflows.study.StudyResult.lost_states`).
Plots
    ``scatter.png``: per state, the metric against ``plots.scatter_x`` (the
    paper's filtered average Ps against average bank angle) for all designs,
    the baseline marked, one panel per state; ``series.png``: the chosen time
    series (the paper's sideslip and roll angle against time) of the chosen
    states and designs; ``tornado-<period>.png``: per period, the change of EG
    for +10 % of every design variable (central differences, with the
    nominal-state-only change beside it) and of every failure rate (forward
    difference).
Reports
    ``report.md`` (refers to the PNG files beside it) and ``report.html``
    (self-contained: the PNGs embedded as base64).

The report only formats what :class:`markovsys.workflows.study.StudyResult` carries; numbers,
tables, the page and the plots' canvas are those of
:mod:`markovsys.reports.formatting`. Plots use matplotlib's object API on an
``Agg`` canvas (no display needed).

Noise and rounding
    Every probability (and EA) is shown with its distance from 0 or 1 visible
    (``1 − 2.000e-09``). A sensitivity or difference below the accuracy of its
    quantity (:mod:`markovsys.assessment.accuracy`: ``1e-12`` on a probability
    or EA, ``1e-12 max |G|`` on EG) is shown as ``< noise``; the notes of the
    tables state the figures used. Modes whose changes are equal within the
    accuracy share a rank, and the tornado charts order such ties by name, with
    a noise bar drawn at 0. Numeric columns are right-aligned and, in HTML,
    never broken across lines. The CSV and JSON files keep every number in full.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import html
import math
import os
import numpy as np

from ..assessment.accuracy import ACCURACY, competition_ranks, expectation_accuracy, is_noise
from ..assessment.sensitivity import shared_ranks
from ..evaluation.plugins import DESIGN_COLUMN
from ..spec.study import BASELINE
from .formatting import (NOISE_TEXT, Table, change_text, figure, html_image, html_page,
                         html_section, json_text, markdown_page, markdown_section, method_note,
                         number_text, page_css, plain, png_bytes, probability_text, text_section,
                         unbroken)
from .protocol import BaseReport, Figure, ReportKind, StudyResultLike, write
from .study_data import csv_files, period_key, to_dict

__all__ = ["StudyReport", "to_dict", "write_study_report", "summary_text", "markdown",
           "html_report", "figures", "outputs", "plot_scatter", "plot_series", "plot_tornado",
           "tables"]

_METHOD = "behavioural-Markov modelling and the ±10 % design study"

_CSS = page_css(80, 0.85, ".warn{color:#a40;font-weight:bold}\n"
                          "figure{margin:1em 0}figcaption{font-size:0.85em;color:#555}\n")

_PROPERTIES_TITLE = "Design properties"

_LOST_TITLE = "Why states are lost"

GLOBAL_TITLE = "Global sensitivity"

_g, _p = number_text, probability_text


def _ea(v) -> str:
    """EA with nine decimals (designs differ in the seventh), or ``1 − c`` near 1."""
    return probability_text(v, decimals=9)


_period = period_key  # ``20000 h``; see :func:`_period_cell` for display


def _period_cell(result: StudyResultLike, t) -> str:
    """``20000 h`` on one line (no-break space), for a table cell or heading."""
    return unbroken(_period(result, t))


def eg_accuracy(result: StudyResultLike) -> float:
    """The accuracy of EG of the study metric (and of its changes): ``1e-12 max |G|`` over
    every design and state (:func:`~markovsys.assessment.accuracy.expectation_accuracy`)."""
    return expectation_accuracy(np.concatenate([np.asarray(v, dtype=float).ravel()
                                                for v in result.performance.values()]))


def _accuracy_line(result: StudyResultLike) -> str:
    """The header line that states the accuracies the ``< noise`` of the tables stand for."""
    m = result.config.metric
    return (f"accuracy: {ACCURACY:.0e} on a probability, EA or a change of one, "
            f"{eg_accuracy(result):.1e} on EG of {m} or a change of it ({ACCURACY:.0e} x "
            f"max |{m}|); '< noise' below it: an exact derivative when λ d/dλ is, a forward "
            "difference when the re-solved change is, a design sensitivity when "
            "EG(high)-EG(low) is")


#: The note of every table that can show ``< noise``.
_NOISE_NOTE = "'< noise': below the accuracy stated at the top"


def _change(v, noise: bool, digits: int) -> str:
    """A change already judged (``noise``), else the number (0 as ``0``)."""
    return NOISE_TEXT if noise else change_text(v, 0.0, digits)


#: The ratio cell where the nominal metric does not change: the variable matters only in
#: expectation (EG changes), or not at all (neither does).
ONLY_IN_EG_TEXT, NEITHER_TEXT = "only in EG", "-"


def _ratio(v: float, noise: bool) -> str:
    """``|EG range| / |nominal range|`` in words where the nominal range is 0."""
    if noise:
        return NOISE_TEXT
    if math.isinf(v):
        return ONLY_IN_EG_TEXT
    if math.isnan(v):
        return NEITHER_TEXT
    return change_text(v, 0.0, 3)


# ------------------------------------------------------------------ tables
def tables(result: StudyResultLike) -> list[Table]:
    """Every summary table (:class:`~markovsys.reports.formatting.Table`), formatted for
    display."""
    return (_overview_tables(result) + _bounds_tables(result) + _baseline_reliability(result)
            + _sensitivity_tables(result) + _global_tables(result))


def _interval(lower, upper) -> str:
    return f"[{_g(lower)}, {_g(upper)}]"


def _bounds_tables(result: StudyResultLike) -> list[Table]:
    """With a tolerance: every design's evaluated states and the intervals of its EG and
    loss probability (the other tables show their midpoints)."""
    if getattr(result, "tolerance", None) is None:
        return []
    cfg = result.config
    per = [_period_cell(result, t) for t in result.periods]
    rows = []
    n = result.chain.n_states - (result.chain.truncated is not None)
    for d in result.designs:
        b = result.bounds[d.name]
        if b is None:  # the baseline: every state
            eg = result.expected_performance[d.name]
            row = [d.name, f"{n} of {n}"] + ["0" for _ in per] + [_interval(x, x) for x in eg]
            if cfg.loss_class:
                row += [_interval(x, x) for x in result.class_probabilities[d.name][
                    cfg.loss_class]]
        else:
            g = b.expected_performance[cfg.metric]
            row = [d.name, f"{b.evaluated_states} of {n}"] + [
                _p(x) for x in b.unevaluated_probability] + [
                _interval(lo, hi) for lo, hi in zip(g.lower, g.upper)]
            if cfg.loss_class:
                c = b.classes[cfg.loss_class]
                row += [_interval(lo, hi) for lo, hi in zip(c.lower, c.upper)]
        rows.append(row)
    heads = (["design", "states evaluated"] + [f"unevaluated p ({p})" for p in per]
             + [f"EG {cfg.metric} ({p})" for p in per])
    if cfg.loss_class:
        heads += [f"P({cfg.loss_class}) ({p})" for p in per]
    return [Table(f"Bounds (tolerance {result.tolerance:g})", heads, rows,
                  "the baseline is evaluated in every state; every other design in decreasing "
                  "order of state probability until the unevaluated probability times the "
                  "metric's declared range is at most the tolerance. A full evaluation lies "
                  "within each interval; the other tables show the midpoints, and the design "
                  "sensitivities' EG range has its interval in study.json "
                  "(deg_range_lower, deg_range_upper)", range(2, len(heads)))]


def _share(x: float) -> str:
    """A share of the variance with three decimals (never ``-0.000``)."""
    t = f"{x:.3f}"
    return "0.000" if t == "-0.000" else t


def _index(v: float, conf: float) -> str:
    """``0.314 ± 0.012``: a Sobol index and the half-width of its confidence interval."""
    return f"{_share(v)} ± {_share(conf)}"


def _global_tables(result: StudyResultLike) -> list[Table]:
    """The Sobol indices beside the one-at-a-time changes, with the disagreement flags."""
    g = result.global_sensitivity
    if g is None:
        return []
    eg_acc = eg_accuracy(result)
    rows = []
    for r in sorted(g.rows, key=lambda r: (r.period, r.measure, -r.total, r.variable)):
        acc = eg_acc if r.measure == "EG" else ACCURACY
        if r.spread == 0:
            cells, flags = ["-", "-", "-"], "constant over the ranges"
        else:
            cells = [_index(r.first_order, r.first_order_conf), _index(r.total, r.total_conf),
                     _share(r.interaction)]
            flags = ", ".join(r.flags)
        rows.append([_period_cell(result, r.period), r.output, r.variable, *cells,
                     change_text(r.one_at_a_time, acc, 4), flags])
    n_latin = len(g.latin)
    note = (f"Sobol indices (Saltelli scheme, SALib) from {g.samples} base samples, "
            f"{g.n_evaluations} designs predicted by the {g.surrogate} surrogate fitted on "
            f"{g.n_training} simulated designs ({n_latin} Latin hypercube, seed {g.seed}, and "
            f"the study's); ± the {g.analysis.conf_level:.0%} bootstrap confidence; "
            "one-at-a-time: the study's change over low..high. Flags: interactions: ST - S1 "
            ">= 0.1 (beyond the confidence); threshold/nonlinear: ST >= 0.1 (beyond its "
            "confidence) but the "
            "one-at-a-time change < 5 % of the output's spread; rank vs V: the two order "
            "the variable and V oppositely, each clearly")
    if g.n_failed:
        note += (f"; {g.n_failed} (design, state) pair(s) of the Latin hypercube failed "
                 "(class unknown, left out of EG)")
    return [Table(GLOBAL_TITLE, ["period", "output", "variable", "S1", "ST", "ST - S1",
                                 "one-at-a-time (high - low)", "flags"], rows, note,
                  (0, 3, 4, 5, 6))]


def _baseline_reliability(result: StudyResultLike) -> list[Table]:
    """The run report's mean times, steady state and importance measures, for the baseline."""
    from types import SimpleNamespace

    from .run_report import importance_table, reliability_tables

    a = result.assessments[BASELINE]
    view = SimpleNamespace(spec=result.spec, mean_time_to=a.mean_time_to,
                           steady_state=a.steady_state, importance=a.importance)
    out = [t._replace(title=f"Baseline design: {t.title[0].lower()}{t.title[1:]}")
           for t in reliability_tables(view)]
    imp = importance_table(view)
    if imp is not None:
        out.append(imp._replace(title=f"Baseline design: {imp.title[0].lower()}{imp.title[1:]}"))
    return out


def _overview_tables(result: StudyResultLike) -> list[Table]:
    """State probabilities, the baseline's states, lost states, EG and design properties."""
    cfg = result.config
    per = [_period_cell(result, t) for t in result.periods]
    n_per = len(per)
    out = []
    rows = [[lab] + [_p(result.probabilities[i, k]) for i in range(len(per))]
            for k, lab in enumerate(result.chain.labels)]
    how = "at the end of" if cfg.probabilities == "end" else "averaged over"
    out.append(Table("State probabilities", ["state"] + [f"p ({p})" for p in per], rows,
                     f"probabilities {how} each period", range(1, 1 + n_per)))
    base = result.evaluations[BASELINE]
    metrics = list(base.metric_names)
    base_classes = result.state_classes[BASELINE]
    rows = []
    for k, lab in enumerate(result.chain.labels):
        s = base.states[k]
        rows.append([lab, base_classes[k]]
                    + [_g(s.metrics.get(m)) if s.ok else s.status for m in metrics])
    out.append(Table("Baseline design: metrics and class of every state", ["state", "class"]
                     + metrics, rows, "", range(2, 2 + len(metrics))))
    if result.has_notes and result.lost_states:
        up = result.spec.classes[-1].name
        out.append(Table(_LOST_TITLE, ["state", "design", "class", cfg.metric, "note"],
                         [[s.state, s.design, s.state_class, _g(s.value), s.note or ""]
                          for s in result.lost_states],
                         f"every design in every state not in {up!r}, with what the "
                         "behavioural model says of the run (empty: it said nothing)"))
    rows = []
    for d in result.designs:
        row = [d.name] + [_g(x) for x in result.expected_performance[d.name]]
        if cfg.loss_class:
            row += [_p(x) for x in result.class_probabilities[d.name][cfg.loss_class]]
        if result.expected_availability is not None:
            row.append(_ea(result.expected_availability[d.name]))
        rows.append(row)
    heads = ["design"] + [f"EG {cfg.metric} ({p})" for p in per]
    if cfg.loss_class:
        heads += [f"P({cfg.loss_class}) ({p})" for p in per]
    if result.expected_availability is not None:
        heads.append("EA")
    out.append(Table("Expected performance of every design", heads, rows, "",
                     range(1, len(heads))))
    p = result.design_properties
    if p is not None:
        out.append(Table(_PROPERTIES_TITLE, [DESIGN_COLUMN, *p.names],
                         [[d, *(_g(v) for v in row)] for d, row in zip(p.designs, p.values)],
                         "what the model's describe_design says of each design (independent "
                         "of the failure state); full precision in design_properties.csv",
                         range(1, 1 + len(p.names))))
    return out


def _sensitivity_tables(result: StudyResultLike) -> list[Table]:
    """Design, rate and availability sensitivities and the importance ranking."""
    cfg, unit = result.config, result.spec.time_unit
    eg_acc = eg_accuracy(result)
    noise_note = _NOISE_NOTE
    out = []
    if result.design_sensitivities:
        rows = []

        def noisy(s):
            return is_noise(s.deg_range, eg_acc)

        for s in sorted(result.design_sensitivities,
                        key=lambda s: (s.period, 0.0 if noisy(s) else -abs(s.deg_per_10pct),
                                       s.variable)):
            n = noisy(s)
            row = [_period_cell(result, s.period), s.variable, _change(s.deg_dx, n, 4),
                   _change(s.deg_per_10pct, n, 4), _change(s.deg_range, n, 4),
                   _g(s.dgn_per_10pct, 4), _g(s.dgn_range, 4),
                   _ratio(s.expectation_ratio, n)]
            if cfg.loss_class:
                row.append(change_text(s.dclass_range.get(cfg.loss_class), ACCURACY, 3))
            rows.append(row)
        heads = ["period", "variable", "dEG/dx", "dEG per +10 %", "EG(high)-EG(low)",
                 "dG_nominal per +10 %", "G_nominal(high)-G_nominal(low)", "ratio"]
        if cfg.loss_class:
            heads.append(f"dP({cfg.loss_class}) over range")
        out.append(Table(f"Design sensitivities of EG ({cfg.metric}), central differences",
                         heads, rows,
                         "dEG/dx per unit of x (secant over low..high); per +10 %: dEG/dx x "
                         "0.1 |x_baseline|; ratio: |EG range| / |nominal range|, large where a "
                         f"variable matters only in expectation ('{ONLY_IN_EG_TEXT}' where the "
                         f"nominal metric does not change at all); {noise_note}",
                         (0, *range(2, len(heads)))))
    if result.rate_sensitivities:
        rows = []
        for s in sorted(result.rate_sensitivities, key=lambda s: s.time):
            lam = s.rate_per_time_unit
            row = [_period_cell(result, s.time), s.parameter, _g(lam, 3),
                   _change(s.deg_drate, is_noise(s.deg_dlograte, eg_acc), 5),
                   _change(s.deg_drate_fd, is_noise(s.delta_eg_fd, eg_acc), 5),
                   change_text(s.delta_eg_linear, eg_acc, 4),
                   change_text(s.delta_eg_fd, eg_acc, 4)]
            if cfg.loss_class:
                d = s.dclass_drate[cfg.loss_class]
                row += [_change(d, is_noise(d * lam, ACCURACY), 5),
                        change_text(s.delta_class_fd[cfg.loss_class], ACCURACY, 4)]
            rows.append(row)
        heads = ["period", "rate", f"value [1/{unit}]", "dEG/dλ exact", "dEG/dλ forward diff.",
                 f"ΔEG +{cfg.rate_perturbation:.0%} (linear)",
                 f"ΔEG +{cfg.rate_perturbation:.0%} (re-solved)"]
        if cfg.loss_class:
            heads += [f"dP({cfg.loss_class})/dλ", f"ΔP({cfg.loss_class}) +"
                                                  f"{cfg.rate_perturbation:.0%}"]
        out.append(Table("Failure-rate sensitivities at the baseline design", heads, rows,
                         f"dEG/dλ in {cfg.metric} x {unit}; exact: Fréchet derivative of the "
                         f"matrix exponential; {noise_note}", (0, *range(2, len(heads)))))
    if result.availability_sensitivities:
        rows = [[s.parameter, _ea(s.expected_availability),
                 _change(s.dea_drate, is_noise(s.dea_dlograte, ACCURACY), 5),
                 _change(s.dea_drate_fd, is_noise(s.delta_ea_fd, ACCURACY), 5),
                 change_text(s.delta_ea_fd, ACCURACY, 4)]
                for s in result.availability_sensitivities]
        out.append(Table("Expected availability sensitivities (baseline)",
                         ["rate", "EA", "dEA/dλ exact", "dEA/dλ forward diff.", "ΔEA"], rows,
                         noise_note, range(1, 5)))
    if result.importance:
        rows = []
        for t, ranking in result.importance.items():
            for rank, m in zip(shared_ranks(ranking, eg_acc), ranking):
                rows.append([_period_cell(result, t), str(rank), m.parameter,
                             _p(m.loss_probability),
                             change_text(m.delta_loss_probability, ACCURACY, 4),
                             change_text(m.delta_eg, eg_acc, 4)])
        lc = cfg.loss_class or "loss"
        out.append(Table(f"Importance of the failure modes (+{cfg.rate_perturbation:.0%} rate)",
                         ["period", "rank", "mode", f"P({lc})", f"ΔP({lc})", "ΔEG"], rows,
                         "ranked by the change of the loss probability, then of EG; changes "
                         "equal within the accuracy (or to 3 significant digits) are ties and "
                         f"share a rank; {noise_note}", (0, 1, 3, 4, 5)))
    return out


def _header_lines(result: StudyResultLike) -> list[str]:
    r, ev = result.runs, result.evaluations[BASELINE]
    lines = [
        f"spec {result.spec.name!r} ({result.spec.source}); model {ev.model!r} version "
        f"{ev.version}; metric {result.config.metric}",
        f"{len(result.designs)} designs x {result.chain.n_states} states "
        f"({r.n_pairs} pairs) -> {r.n_jobs} behavioural runs: {r.n_evaluated} run now"
        + (f" on {r.executor}" if r.executor else "") + f", {r.n_cached} from the cache, "
        f"{r.n_failed} failed; evaluation {r.elapsed_s:.2f} s",
        _accuracy_line(result),
    ]
    lines += [f"WARNING: {w}" for w in result.warnings]
    return lines


def summary_text(result: StudyResultLike) -> str:
    """The plain-text summary that ``markovsys study`` prints."""
    parts = ["\n".join(map(plain, _header_lines(result)))]
    for table in tables(result):
        if table.title.startswith("State probabilities") and len(table.rows) > 40:
            continue
        parts.append(text_section(*table))
    if result.files:
        parts.append("written: " + os.path.dirname(next(iter(result.files.values()))) + "/{"
                     + ",".join(result.files) + "}")
    return "\n\n".join(parts)


# ------------------------------------------------------------------ plots
def plot_scatter(result: StudyResultLike) -> bytes:
    """PNG: per state, the metric against ``scatter_x`` for every design, baseline marked.

    Without ``plots.scatter_x`` the metric is plotted against the design index.
    """
    cfg, chain = result.config, result.chain
    states = [i for i in range(chain.n_states) if i != chain.truncated]
    ncol = min(4, len(states))
    nrow = math.ceil(len(states) / ncol)
    # a fixed layout: constrained or tight layout would draw the many panels twice
    fig = figure(figsize=(3.4 * ncol, 2.9 * nrow + 0.5))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.08, top=1.0 - 0.5 / (2.9 * nrow + 0.5),
                        wspace=0.32, hspace=0.45)
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    names = [d.name for d in result.designs]
    performance = result.performance
    x_of = ({d: result.metric(d, cfg.scatter_x) for d in names} if cfg.scatter_x
            else {d: np.full(chain.n_states, float(j)) for j, d in enumerate(names)})
    for ax, k in zip(axes, states):
        xs = np.asarray([x_of[d][k] for d in names], dtype=float)
        ys = np.asarray([performance[d][k] for d in names], dtype=float)
        ax.scatter(xs[1:], ys[1:], s=18, color="tab:blue", alpha=0.75, label="variants")
        ax.scatter(xs[:1], ys[:1], s=70, marker="*", color="tab:red", zorder=3, label="baseline")
        ax.set_title(chain.labels[k], fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(useOffset=False)  # bank angles of 14.9998 deg, not 1e-4 + 1.5e1
        ax.set_xlabel(cfg.scatter_x or "design index", fontsize=7)
        ax.set_ylabel(cfg.metric, fontsize=7)
    for ax in axes[len(states):]:
        ax.set_visible(False)
    axes[0].legend(fontsize=6, loc="best")
    fig.suptitle(f"{result.spec.name}: {cfg.metric} of every design in every state", fontsize=10)
    return png_bytes(fig, tight=False)


def plot_series(result: StudyResultLike) -> bytes | None:
    """PNG: the chosen time series of the chosen states and designs (``None`` if none)."""
    cfg = result.config.series
    runs = [s for s in result.series if s.series]
    if cfg is None or not runs:
        return None
    names = list(runs[0].series)
    x = cfg.x or next((k for k in names if "time" in k), names[0])
    ys = list(cfg.y) if cfg.y else [k for k in names if k != x]
    height = 2.8 * len(ys)
    # the legend goes to the right of the axes (a fixed margin of 2.7 in), not over the curves
    fig = figure(figsize=(10.5, height))
    fig.subplots_adjust(left=0.08, right=0.74, bottom=0.5 / height + 0.03,
                        top=1.0 - 0.45 / height, hspace=0.3)
    axes = np.atleast_1d(fig.subplots(len(ys), 1, squeeze=False)).ravel()
    for ax, y in zip(axes, ys):
        for s in runs:
            if x in s.series and y in s.series and len(s.series[x]) == len(s.series[y]):
                v = np.asarray([np.nan if v is None else v for v in s.series[y]], dtype=float)
                ax.plot(s.series[x], v, label=f"{s.design}: {s.state}", linewidth=1.2)
        ax.set_ylabel(y)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel(x)
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[0].set_title(f"{result.spec.name}: time series of chosen states and designs")
    # cropped to what is drawn: long state labels reach past the fixed legend margin
    return png_bytes(fig, tight=True)


def _tornado_rows(result: StudyResultLike, t):
    """``(label, change of EG for +10 %, nominal-only change or None)`` of every variable and
    rate at ``t``, smallest first (the chart draws the last on top).

    A change below the accuracy of EG is drawn at 0 and labelled ``< noise``; changes
    equal within the accuracy are ties, ordered by their labels, not by noise.
    """
    cfg = result.config
    eg_acc = eg_accuracy(result)
    rows = []
    for s in result.design_sensitivities:
        if s.period == t:
            v = next(v for v in cfg.variables if v.name == s.variable)
            rows.append((v.title, s.deg_per_10pct, s.dgn_per_10pct,
                         is_noise(s.deg_range, eg_acc)))
    for s in result.rate_sensitivities:
        if s.time == t:
            rows.append((f"rate {s.parameter}", s.delta_eg_fd * (0.1 / s.perturbation), None,
                         is_noise(s.delta_eg_fd, eg_acc)))
    drawn = [(f"{label} ({NOISE_TEXT})" if noise else label, 0.0 if noise else eg, gn)
             for label, eg, gn, noise in rows]

    def size(r):
        return abs(r[1]) if math.isfinite(r[1]) else 0.0

    drawn.sort(key=lambda r: (-size(r), r[0]))
    ranks = competition_ranks([(size(r),) for r in drawn], (eg_acc,))
    ordered = [r for _, r in sorted(zip(ranks, drawn), key=lambda x: (x[0], x[1][0]))]
    return ordered[::-1]


def plot_tornado(result: StudyResultLike, t: float) -> bytes:
    """PNG: tornado chart of the change of EG for +10 % of every variable and rate at ``t``."""
    rows = _tornado_rows(result, t)
    height = 1.1 + 0.34 * max(1, len(rows))
    fig = figure(figsize=(8.0, height))
    # fixed margins (no tight bounding box: it draws the figure twice); labels are short
    fig.subplots_adjust(left=0.27, right=0.97, bottom=0.6 / height, top=1.0 - 0.35 / height)
    ax = fig.subplots()
    y = np.arange(len(rows))
    eg = np.array([r[1] for r in rows], dtype=float)
    gn = np.array([np.nan if r[2] is None else r[2] for r in rows], dtype=float)
    ax.barh(y + 0.18, eg, height=0.36, color="tab:blue", label="expected (EG)")
    ax.barh(y - 0.18, np.nan_to_num(gn), height=0.36, color="tab:orange",
            label="nominal state only")
    ax.set_yticks(y)
    ax.set_yticklabels([r[0] for r in rows], fontsize=8)
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.set_xlabel(f"change of {result.config.metric} for +10 % of the parameter")
    ax.set_title(f"{result.spec.name}: sensitivities over {_period(result, t)}")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    return png_bytes(fig, tight=False)


# ------------------------------------------------------------------ reports
def figures(result: StudyResultLike) -> list[Figure]:
    """Every plot of the study (:class:`~markovsys.reports.protocol.Figure`, named by its
    file): the scatter, the series (when chosen) under "Behavioural results", a tornado
    chart per period under "Sensitivities"."""
    behavioural, sensitivities = "Behavioural results", "Sensitivities"
    out = [Figure("scatter.png", behavioural,
                  f"{result.config.metric} against {result.config.scatter_x or 'design'} for "
                  "every design, one panel per state (baseline: red star)", plot_scatter(result))]
    s = plot_series(result)
    if s is not None:
        out.append(Figure("series.png", behavioural,
                          "time series of the chosen states and designs", s))
    for t in result.periods:
        out.append(Figure(f"tornado-{t:g}{result.spec.time_unit}.png", sensitivities,
                          f"tornado chart over {_period(result, t)}: change of EG for +10 % of "
                          "each design variable (central differences; orange: nominal state "
                          "only) and each failure rate (forward difference)",
                          plot_tornado(result, t)))
    return out


def markdown(result: StudyResultLike, plots: list[Figure] | None = None) -> str:
    """``report.md``: the tables as Markdown, the plots (``plots``, :func:`figures`) as links
    to the PNG files."""
    sections = [markdown_section(*table) for table in tables(result)]
    sections += [f"![{f.caption}]({f.name})\n\n_{f.caption}_" for f in plots or ()]
    return markdown_page(f"markovsys study: {result.spec.name}", _header_lines(result),
                         sections, method_note(_METHOD))


def _figure_html(f: Figure) -> str:
    return (f"<figure>{html_image(f.png, f.caption)}"
            f"<figcaption>{html.escape(f.caption)}</figcaption></figure>")


def html_report(result: StudyResultLike, plots: list[Figure] | None = None) -> str:
    """``report.html``: a self-contained page (plots embedded as base64 PNG; ``plots``: those
    of :func:`figures`, drawn here when not given)."""
    plots = list(plots if plots is not None else figures(result))
    tornados = [f for f in plots if f.name.startswith("tornado")]
    others = [f for f in plots if not f.name.startswith("tornado")]
    body = []
    if tornados:
        body.append(f"<h2>{tornados[0].title}</h2>")
        body += [_figure_html(f) for f in tornados]
    body += [html_section(*table, heading_apart=False) for table in tables(result)]
    if others:
        body.append(f"<h2>{others[0].title}</h2>")
        body += [_figure_html(f) for f in others]
    return html_page(f"markovsys study: {result.spec.name}", _CSS, _header_lines(result), body,
                     method_note(_METHOD, html_form=True))


def outputs(result: StudyResultLike) -> dict[str, str | bytes]:
    """Every file of the study's report: ``study.json``, the CSV tables, the PNG plots,
    ``report.md`` and ``report.html``."""
    out: dict[str, str | bytes] = {"study.json": json_text(to_dict(result)),
                                   **csv_files(result)}
    plots = figures(result)
    out.update((f.name, f.png) for f in plots)
    out["report.md"] = markdown(result, plots)
    out["report.html"] = html_report(result, plots)
    return out


class StudyReport(BaseReport):
    """The report of a :class:`markovsys.workflows.study.StudyResult`: :func:`tables`,
    :func:`figures`, :func:`summary_text`, :func:`outputs`."""

    functions = ReportKind("study", "the study report", to_dict, summary_text, outputs,
                           tables=tables, figures=figures)


def write_study_report(result: StudyResultLike, out_dir: str | os.PathLike) -> dict[str, str]:
    """Write every table, plot and report of a study into ``out_dir``, as one set
    (:func:`markovsys.reports.write`).

    Returns
    -------
    dict
        File name -> path.

    Raises
    ------
    MarkovsysError
        If the folder or a file cannot be written; the folder's previous report is then
        as it was.
    """
    return write(StudyReport(result), out_dir)
