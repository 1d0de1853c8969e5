"""The report of a run: ``results.json``, ``states.csv``, ``report.md``, ``report.html``.

What a run of [Agte2010]_ computed, in four forms: a JSON document with every
number (for scripts), a CSV with one row per state, a Markdown summary, and a
self-contained HTML page (no external files: plots are PNGs embedded as
base64) with the class probabilities over time on logarithmic axes, the
behavioural time series of the most probable states, and the state table.

Plots use matplotlib with the non-interactive ``Agg`` backend, so reports are
written on machines without a display.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import os
from typing import Any

import numpy as np

from ..errors import MarkovsysError
from ..labels import failed_terms

__all__ = ["to_dict", "write_report", "summary_text", "markdown", "html_report",
           "plot_class_probabilities", "closed_form", "text_table", "markdown_table"]

#: States listed in the printed summary (the most probable ones beyond this).
SUMMARY_MAX_STATES = 40

#: States listed in report.md and report.html (every state is in states.csv and results.json).
REPORT_MAX_STATES = 1000

#: Chains up to this many states get their closed-form solution in the reports
#: (chains with repair up to half as many: their partial fractions grow fast).
CLOSED_FORM_MAX_STATES = 16


def closed_form(result, fmt: str = "markdown") -> str | None:
    """The closed-form p_k(t) and class probabilities of a small chain, or ``None``.

    Uses :func:`markovsys.solvers.symbolic.solve_symbolic`; when the chain has no closed
    form (or is too large for one) the text says why instead.
    """
    if result.chain.n_states > CLOSED_FORM_MAX_STATES:
        return None
    from ..solvers.symbolic import SymbolicError, format_symbolic, solve_symbolic

    try:
        sol = solve_symbolic(result.chain, max_states=CLOSED_FORM_MAX_STATES,
                             max_repair_states=CLOSED_FORM_MAX_STATES // 2)
        classes = sol.class_probabilities(result.state_classes)
        extra = {f"P[{name}](t)": expr for name, expr in classes.items()}
        return format_symbolic(sol, fmt=fmt, expressions=extra)
    except SymbolicError as exc:
        return f"No closed form is given for this chain: {exc}"


def _num(v) -> Any:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _failed_list(failed) -> list[str]:
    return failed_terms(failed)


def to_dict(result) -> dict:
    """The JSON form of a :class:`markovsys.run.RunResult` (``nan`` becomes ``null``)."""
    from .. import __version__

    spec, chain, ev, sol = result.spec, result.chain, result.evaluation, result.solution
    states = []
    for i in range(chain.n_states):
        st, sr = chain.state(i), ev.states[i]
        states.append({
            "index": i, "label": st.label, "failed": _failed_list(st.failed), "events": st.events,
            "class": result.state_classes[i], "note": result.class_notes[i],
            "status": sr.status, "failure": sr.failure, "message": sr.message,
            "job": sr.job, "cached": sr.cached,
            "metrics": {k: _num(v) for k, v in sorted(sr.metrics.items())},
            "probability": [_num(v) for v in sol.probabilities[:, i]],
        })
    jobs = []
    by_index = ev.states
    for j in ev.jobs:
        sr = by_index[j.states[0]]
        jobs.append({"key": j.key, "failed_modes": dict(j.failed_modes), "label": j.label,
                     "states": [chain.labels[k] for k in j.states], "status": sr.status,
                     "failure": sr.failure, "message": sr.message, "elapsed_s": sr.elapsed_s,
                     "series": None if sr.series is None else {
                         k: [_num(x) for x in v] for k, v in sr.series.items()}})
    return {
        "markovsys": __version__,
        "spec": {"name": spec.name, "source": spec.source, "time_unit": spec.time_unit},
        "model": {"name": ev.model, "version": ev.version,
                  "design": dict(spec.behavior.design), "options": dict(spec.behavior.options)},
        "times": list(sol.times),
        "chain": {"states": chain.n_states, "transitions": chain.n_transitions,
                  "truncated": chain.truncated is not None},
        "evaluation": {"jobs": ev.n_jobs, "cached": ev.n_cached, "evaluated": ev.n_evaluated,
                       "failed": ev.n_failed, "elapsed_s": ev.elapsed_s,
                       "executor": ev.executor, "cache": ev.cache_path},
        "classes": {k: [_num(x) for x in v] for k, v in result.class_probabilities.items()},
        "unknown_probability": [_num(x) for x in result.unknown_probability],
        "truncated_probability": [_num(x) for x in result.truncated_probability],
        "expected_performance": {
            m: {"value": [_num(x) for x in v],
                "unknown_probability": [_num(x) for x in
                                        result.performance_unknown_probability[m]]}
            for m, v in result.expected_performance.items()},
        "expected_availability": None if result.expected_availability is None else {
            "value": _num(result.expected_availability),
            "intervals": [{"name": iv.name, "start": iv.start, "duration": iv.duration,
                           "metric": iv.metric, "at_least": iv.at_least,
                           "availability": iv.availability,
                           "unknown_probability": iv.unknown_probability}
                          for iv in result.intervals]},
        "states": states,
        "jobs": jobs,
    }


# ------------------------------------------------------------------ formatting
def _p(v) -> str:
    v = float(v)
    if v == 0:
        return "0"
    return f"{v:.6f}" if v >= 1e-3 else f"{v:.3e}"


def _g(v) -> str:
    return "-" if v is None or not math.isfinite(float(v)) else f"{float(v):.6g}"


def _tlabel(result, t) -> str:
    return f"t={t:g} {result.spec.time_unit}"


def _shown_states(result, limit: int | None) -> list[int]:
    n = result.chain.n_states
    if limit is None or n <= limit:
        return list(range(n))
    peak = result.solution.probabilities.max(axis=0)
    keep = sorted(np.argsort(-peak, kind="stable")[:limit].tolist())
    return keep


def _tables(result, limit):
    """(title, headers, rows, note) of every summary table."""
    ev = result.evaluation
    times = [_tlabel(result, t) for t in result.times]
    out = []
    rows = [[name] + [_p(v) for v in result.class_probabilities[name]]
            for name in result.class_names]
    out.append(("Class probabilities", ["class"] + times, rows,
                "unknown: evaluation failed; truncated: beyond state_space.max_events"))
    if result.expected_performance:
        left = result.performance_unknown_probability
        first = next(iter(left.values()))
        same = all(np.array_equal(v, first) for v in left.values())
        rows = []
        for m, v in result.expected_performance.items():
            rows.append([m] + [_g(x) for x in v])
            if not same:
                rows.append([f"  p left out of {m}"] + [_p(x) for x in left[m]])
        if same:
            rows.append(["p left out (unknown, truncated)"] + [_p(x) for x in first])
        out.append(("Expected performance EG (eq. 2)", ["metric"] + times, rows,
                    "EG sums over the states whose metric is known; the probability of the "
                    "others is the 'p left out' row"))
    if result.expected_availability is not None:
        rows = [[iv.name, f"{iv.start:g}", f"{iv.duration:g}", iv.metric, f">= {iv.at_least:g}",
                 _p(iv.availability), _p(iv.unknown_probability)] for iv in result.intervals]
        out.append((f"Expected availability EA (eq. 1) = {result.expected_availability:.9f}",
                    ["interval", "start", "duration", "metric", "W", "A(W)", "unknown p"], rows,
                    ""))
    metrics = list(ev.metric_names)
    shown = _shown_states(result, limit)
    rows = []
    for i in shown:
        s = ev.states[i]
        rows.append([result.chain.labels[i], result.state_classes[i]]
                    + [_p(v) for v in result.solution.probabilities[:, i]]
                    + [_g(s.metrics.get(m)) if s.ok else "-" for m in metrics])
    note = "" if len(shown) == result.chain.n_states else (
        f"the {len(shown)} most probable of {result.chain.n_states} states; all are in "
        "states.csv")
    out.append(("States", ["state", "class"] + [f"p({t})" for t in times] + metrics, rows, note))
    fails = [(result.chain.labels[s.index], s.failure, s.message)
             for s in ev.states if s.status == "failed"]
    fails += [(result.chain.labels[i], "metric", n) for i, n in enumerate(result.class_notes)
              if n and ev.states[i].ok]
    if fails:
        out.append(("Failed evaluations", ["state", "failure", "message"],
                    [list(f) for f in fails], ""))
    return out


def text_table(headers, rows) -> str:
    """A plain-text table: headers, a rule, one line per row (shared by every report)."""
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) if rows else len(str(h))
              for i, h in enumerate(headers)]
    lines = ["  ".join(str(h).ljust(w) for h, w in zip(headers, widths)),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(str(c).ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(line.rstrip() for line in lines)


def _md_cell(c) -> str:
    return str(c).replace("|", "\\|").replace("\n", " ")


def markdown_table(headers, rows) -> str:
    """A Markdown table (``|`` in cells escaped; shared by every report)."""
    lines = ["| " + " | ".join(_md_cell(h) for h in headers) + " |",
             "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _header_lines(result) -> list[str]:
    ev, ch = result.evaluation, result.chain
    lines = [
        f"spec {result.spec.name!r} ({result.spec.source}); model {ev.model!r} version "
        f"{ev.version}",
        f"chain: {ch.n_states} states, {ch.n_transitions} transitions"
        + (" (with 'truncated')" if ch.truncated is not None else ""),
        f"evaluation: {ev.n_jobs} jobs, {ev.n_evaluated} run now"
        + (f" on {ev.executor}" if ev.executor else "") + f", {ev.n_cached} from the cache, "
        f"{ev.n_failed} failed; {ev.elapsed_s:.2f} s",
    ]
    if ev.n_failed:
        unk = ", ".join(f"{_p(v)} at {_tlabel(result, t)}"
                        for t, v in zip(result.times, result.unknown_probability))
        lines.append(f"WARNING: {ev.n_failed} evaluation(s) failed; their states are 'unknown' "
                     f"with probability {unk}")
    return lines


def summary_text(result, limit: int | None = SUMMARY_MAX_STATES) -> str:
    """The plain-text summary that ``markovsys run`` prints."""
    parts = ["\n".join(_header_lines(result))]
    for title, headers, rows, note in _tables(result, limit):
        parts.append(f"{title}\n{text_table(headers, rows)}" + (f"\n({note})" if note else ""))
    if result.files:
        parts.append("written: " + ", ".join(result.files.values()))
    return "\n\n".join(parts)


def markdown(result) -> str:
    """``report.md``: the summary as Markdown (up to :data:`REPORT_MAX_STATES` states)."""
    parts = [f"# markovsys run: {result.spec.name}", "\n".join(f"- {x}" for x in
                                                                _header_lines(result))]
    for title, headers, rows, note in _tables(result, REPORT_MAX_STATES):
        parts.append(f"## {title}\n\n{markdown_table(headers, rows)}" + (f"\n\n_{note}_" if note
                                                                      else ""))
    formulas = closed_form(result, "markdown")
    if formulas:
        parts.append(f"## Closed form\n\n{formulas}")
    parts.append("Method: behavioural-Markov modelling after J. S. Agte, N. K. Borer, "
                 "O. de Weck, AIAA 2010-2997.")
    return "\n\n".join(parts) + "\n"


# ------------------------------------------------------------------ plots
def _figure(**kwargs):
    # the object API with an explicit Agg canvas: no pyplot, no global backend switch
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _figure_png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def plot_class_probabilities(result, points: int = 60) -> bytes:
    """PNG of the class probabilities over time, log-log (mission times marked)."""
    from ..assessment.metrics import class_probabilities
    from ..solvers.numeric import DENSE_MAX_STATES, solve

    tmax = max(result.times)
    if tmax <= 0:
        tmax = 1.0
    n = points if result.chain.n_states <= DENSE_MAX_STATES else max(10, points // 3)
    grid = np.unique(np.concatenate([np.geomspace(tmax * 1e-4, tmax, n),
                                     [t for t in result.times if t > 0]]))
    sol = solve(result.chain, grid)
    cp = class_probabilities(sol.probabilities, result.state_classes, result.class_names)
    fig = _figure(figsize=(7.5, 4.5))
    ax = fig.subplots()
    for name in result.class_names:
        v = np.asarray(cp[name], dtype=float)
        if np.all(v <= 0):
            continue
        ax.plot(grid, np.where(v > 0, v, np.nan), label=name,
                linestyle="--" if name in ("unknown", "truncated") else "-")
    for t in result.times:
        ax.axvline(t, color="0.8", linewidth=0.8, zorder=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"time [{result.spec.time_unit}]")
    ax.set_ylabel("class probability [-]")
    ax.set_title(f"{result.spec.name}: class probabilities")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return _figure_png(fig)


def _plot_series(result, max_jobs: int = 8) -> list[tuple[str, bytes]]:
    """One PNG per series name: that series of the most probable jobs against time."""
    ev = result.evaluation
    p_end = result.solution.probabilities[-1]
    jobs = []
    for j in ev.jobs:
        s = ev.states[j.states[0]]
        if s.ok and s.series:
            jobs.append((float(p_end[list(j.states)].sum()), j, s.series))
    if not jobs:
        return []
    jobs.sort(key=lambda x: -x[0])
    jobs = jobs[:max_jobs]
    names = list(jobs[0][2])
    xname = next((k for k in names if "time" in k), names[0])
    out = []
    for yname in [k for k in names if k != xname]:
        fig = _figure(figsize=(7.5, 4.0))
        ax = fig.subplots()
        for _, j, series in jobs:
            if xname in series and yname in series and len(series[xname]) == len(series[yname]):
                ax.plot(series[xname], series[yname], label=j.label)
        ax.set_xlabel(xname)
        ax.set_ylabel(yname)
        ax.set_title(f"{yname} of the most probable evaluated states")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="x-small")
        out.append((yname, _figure_png(fig)))
    return out


# ------------------------------------------------------------------ HTML
_CSS = """
body{font-family:system-ui,sans-serif;margin:2em;max-width:75em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.9em}
th,td{border:1px solid #ccc;padding:0.2em 0.5em;text-align:left}
th{background:#f0f0f0}td.n{text-align:right;font-variant-numeric:tabular-nums}
tr.unknown td{background:#fff3f0}tr.truncated td{background:#f3f3f3}
.warn{color:#a40;font-weight:bold}img{max-width:100%}
"""


def _html_table(headers, rows, row_classes=None) -> str:
    out = ["<table><thead><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
           + "</tr></thead><tbody>"]
    for k, r in enumerate(rows):
        cls = f' class="{html.escape(row_classes[k])}"' if row_classes else ""
        cells = []
        for c in r:
            text = str(c)
            num = text.replace(".", "", 1).replace("e-", "", 1).replace("-", "", 1).isdigit()
            cells.append(f'<td class="n">{html.escape(text)}</td>' if num
                         else f"<td>{html.escape(text)}</td>")
        out.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def html_report(result) -> str:
    """``report.html``: a self-contained page with embedded PNG plots."""
    title = f"markovsys run: {result.spec.name}"
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
             f"<h1>{html.escape(title)}</h1><ul>"]
    for line in _header_lines(result):
        cls = " class='warn'" if line.startswith("WARNING") else ""
        parts.append(f"<li{cls}>{html.escape(line)}</li>")
    parts.append("</ul>")
    png = base64.b64encode(plot_class_probabilities(result)).decode("ascii")
    parts.append("<h2>Class probabilities over time</h2>"
                 f"<img alt='class probabilities over time (log scale)' "
                 f"src='data:image/png;base64,{png}'>")
    for title_, headers, rows, note in _tables(result, REPORT_MAX_STATES):
        parts.append(f"<h2>{html.escape(title_)}</h2>")
        classes = None
        if title_ == "States":
            classes = [result.state_classes[i]
                       for i in _shown_states(result, REPORT_MAX_STATES)]
        parts.append(_html_table(headers, rows, classes))
        if note:
            parts.append(f"<p><em>{html.escape(note)}</em></p>")
    series = _plot_series(result)
    if series:
        parts.append("<h2>Behavioural time series</h2>")
        for name, data in series:
            b64 = base64.b64encode(data).decode("ascii")
            parts.append(f"<img alt='{html.escape(name)}' src='data:image/png;base64,{b64}'>")
    formulas = closed_form(result, "text")
    if formulas:
        parts.append(f"<h2>Closed form</h2><pre>{html.escape(formulas)}</pre>")
    parts.append("<p>Method: behavioural-Markov modelling after J. S. Agte, N. K. Borer, "
                 "O. de Weck, <em>A Simulation-based Design Model for Analysis and Optimization "
                 "of Multi-State Aircraft Performance</em>, AIAA 2010-2997.</p></body></html>")
    return "\n".join(parts) + "\n"


def _write_csv(result, path) -> None:
    ev = result.evaluation
    metrics = list(ev.metric_names)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["index", "label", "events", "class", "status"]
                   + [f"p({_tlabel(result, t)})" for t in result.times] + metrics
                   + ["message"])
        for i in range(result.chain.n_states):
            s = ev.states[i]
            w.writerow([i, result.chain.labels[i], int(result.chain.space.events[i]),
                        result.state_classes[i], s.status]
                       + [repr(float(v)) for v in result.solution.probabilities[:, i]]
                       + [repr(float(s.metrics[m])) if s.ok and m in s.metrics else ""
                          for m in metrics]
                       + [result.class_notes[i]])


def write_report(result, out_dir) -> dict[str, str]:
    """Write the four report files into ``out_dir`` (created if needed).

    Returns
    -------
    dict
        ``{"results.json": path, "states.csv": path, "report.md": path,
        "report.html": path}``.

    Raises
    ------
    MarkovsysError
        If the folder or a file cannot be written.
    """
    out_dir = os.fspath(out_dir)
    files = {name: os.path.join(out_dir, name)
             for name in ("results.json", "states.csv", "report.md", "report.html")}
    try:
        os.makedirs(out_dir, exist_ok=True)
        with open(files["results.json"], "w", encoding="utf-8") as fh:
            json.dump(to_dict(result), fh, indent=1, allow_nan=False)
            fh.write("\n")
        _write_csv(result, files["states.csv"])
        with open(files["report.md"], "w", encoding="utf-8") as fh:
            fh.write(markdown(result))
        with open(files["report.html"], "w", encoding="utf-8") as fh:
            fh.write(html_report(result))
    except OSError as exc:
        raise MarkovsysError(f"cannot write the report into {out_dir}: "
                             f"{exc.strerror or exc}") from None
    return files
