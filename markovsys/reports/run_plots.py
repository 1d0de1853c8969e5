"""The plots of a run's report: class probabilities, reliability, the main metric of every
state, the behavioural time series.

Each plot draws what the run carries (``result.curves``, the states' metrics and
series; :mod:`markovsys.assessment.curves` computes them) on the canvas of
:func:`markovsys.reports.formatting.figure`: matplotlib's object API with the
``Agg`` backend, no display needed. :func:`figures` gives them as
:class:`~markovsys.reports.protocol.Figure` records, in the order the page shows them.

References
----------
.. [Agte2010] J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.
"""

from __future__ import annotations

import numpy as np

from ..labels import TRUNCATED, UNKNOWN
from .formatting import figure, main_metric, png_bytes
from .protocol import Figure, RunResultLike

__all__ = ["figures", "plot_class_probabilities", "plot_reliability", "plot_state_metric",
           "plot_series", "shown_states", "SUMMARY_MAX_STATES"]

#: States listed in the printed summary and drawn in the per-state chart (the most
#: probable ones beyond this).
SUMMARY_MAX_STATES = 40


def shown_states(result: RunResultLike, limit: int | None) -> list[int]:
    """The indices of the ``limit`` most probable states (at their peak over the times), in
    state order; every state without a limit."""
    n = result.chain.n_states
    if limit is None or n <= limit:
        return list(range(n))
    peak = result.solution.probabilities.max(axis=0)
    keep = sorted(np.argsort(-peak, kind="stable")[:limit].tolist())
    return keep


_DPI = 110


def _legend_beside(ax, fontsize="small", **kwargs) -> None:
    """The legend to the right of the axes, never over the curves (the PNG is cropped to
    what is drawn, so the legend widens the picture instead)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=fontsize, **kwargs)


def _log_log_png(result: RunResultLike, fig, ax, ylabel: str, title: str) -> bytes:
    """The PNG of curves over time on log-log axes, the mission times marked."""
    for t in result.times:
        ax.axvline(t, color="0.8", linewidth=0.8, zorder=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"time [{result.spec.time_unit}]")
    ax.set_ylabel(ylabel)
    ax.set_title(f"{result.spec.name}: {title}")
    ax.grid(True, which="major", alpha=0.3)
    _legend_beside(ax)
    return png_bytes(fig, dpi=_DPI)


def plot_class_probabilities(result: RunResultLike) -> bytes | None:
    """PNG of the class probabilities over time, log-log (mission times marked).

    Plots ``result.curves`` (:func:`markovsys.assessment.curves.class_curves`);
    classes that stay at 0 are left out, ``unknown`` and ``truncated`` are dashed.

    Returns
    -------
    bytes or None
        ``None`` when the run gave no curves.
    """
    curves = result.curves
    if curves is None:
        return None
    fig = figure(figsize=(6.5, 4.5))
    ax = fig.subplots()
    for name, v in curves.class_probabilities.items():
        v = np.asarray(v, dtype=float)
        if np.all(v <= 0):
            continue
        ax.plot(curves.times, np.where(v > 0, v, np.nan), label=name,
                linestyle="--" if name in (UNKNOWN, TRUNCATED) else "-")
    return _log_log_png(result, fig, ax, "class probability [-]", "class probabilities")


def plot_reliability(result: RunResultLike) -> bytes | None:
    """PNG of the first-passage probabilities ``1 - R(t)`` and the unavailability, log-log.

    Plots ``result.curves.unreliability`` and ``result.curves.unavailability``
    (:func:`markovsys.assessment.curves.class_curves` with the spec's classes).

    Returns
    -------
    bytes or None
        ``None`` when the run gave no such curves, or every curve is 0 (no state is in a
        class worse than the last: nothing to draw on a log scale).
    """
    curves = result.curves
    if curves is None:
        return None
    lines: list[tuple[str, np.ndarray, dict]] = [
        (f"1 − R(t): {name} or worse", np.asarray(v, dtype=float), {})
        for name, v in curves.unreliability.items()]
    if curves.unavailability is not None:
        lines.append(("unavailability U(t)", np.asarray(curves.unavailability, dtype=float),
                      {"color": "k", "linestyle": "--"}))
    lines = [line for line in lines if np.any(line[1] > 0)]
    if not lines:
        return None
    fig = figure(figsize=(6.5, 4.5))
    ax = fig.subplots()
    for label, v, style in lines:
        ax.plot(curves.times, np.where(v > 0, v, np.nan), label=label, **style)
    return _log_log_png(result, fig, ax, "probability [-]", "unreliability and unavailability")


#: Colours of the classes in the per-state chart (worst first), then of unknown and truncated.
_CLASS_COLOURS = ("tab:red", "tab:orange", "tab:olive", "tab:blue", "tab:purple", "tab:brown",
                  "tab:pink", "tab:cyan")


def _class_colour(result: RunResultLike, name: str) -> str:
    if name in (UNKNOWN, TRUNCATED):
        return "0.6"
    ordered = [c for c in result.class_names if c not in (UNKNOWN, TRUNCATED)]
    k = ordered.index(name) if name in ordered else len(ordered)
    # the up class (the last) is green whatever the number of classes
    if k == len(ordered) - 1:
        return "tab:green"
    return _CLASS_COLOURS[k % len(_CLASS_COLOURS)]


def plot_state_metric(result: RunResultLike, limit: int = SUMMARY_MAX_STATES) -> bytes | None:
    """PNG: the main metric of every state (the most probable ``limit``), coloured by class.

    The main metric is ``study.metric``, else the first interval's, else the model's
    first (:func:`~markovsys.reports.formatting.main_metric`); the requirements
    ``W`` of the intervals on it are dashed. A state whose metric is unknown has no
    bar and ``(unknown)`` after its label.

    Returns
    -------
    bytes or None
        ``None`` without a metric or without evaluated states.
    """
    from matplotlib.patches import Patch

    ev = result.evaluation
    metric = main_metric(result.spec, ev.metric_names)
    shown = [i for i in shown_states(result, limit) if i != result.chain.truncated]
    if metric is None or not shown:
        return None
    values = np.asarray(ev.performance(metric), dtype=float)[shown]
    classes = [result.state_classes[i] for i in shown]
    labels = [result.chain.labels[i] + ("" if np.isfinite(v) else " (unknown)")
              for i, v in zip(shown, values)]
    fig = figure(figsize=(7.5, 1.2 + 0.26 * len(shown)))
    ax = fig.subplots()
    y = np.arange(len(shown))
    colours = [_class_colour(result, c) for c in classes]
    known = np.isfinite(values)
    ax.barh(y, np.where(known, values, 0.0), height=0.7, color=colours)
    # a marker at each value, so that a state at 0 shows its class too
    ax.scatter(values[known], y[known], c=[c for c, k in zip(colours, known) if k], s=14,
               zorder=3, edgecolors="k", linewidths=0.4)
    ax.set_yticks(y)
    ax.set_yticklabels(labels, fontsize=7)
    ax.invert_yaxis()  # the most probable state (nominal) on top
    ax.axvline(0.0, color="k", linewidth=0.8)
    for iv in result.spec.mission.intervals:
        if iv.metric == metric:
            ax.axvline(iv.at_least, color="0.3", linestyle="--", linewidth=0.9)
    present = list(dict.fromkeys(c for c in result.class_names if c in classes))
    handles: list = [Patch(color=_class_colour(result, c), label=c) for c in present]
    if any(iv.metric == metric for iv in result.spec.mission.intervals):
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color="0.3", linestyle="--", label="requirement W"))
    _legend_beside(ax, handles=handles)
    ax.set_xlabel(metric)
    ax.set_title(f"{result.spec.name}: {metric} of each state, coloured by class")
    ax.grid(True, axis="x", alpha=0.3)
    return png_bytes(fig, dpi=_DPI)


def plot_series(result: RunResultLike, max_jobs: int = 8) -> list[tuple[str, bytes]]:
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
        fig = figure(figsize=(7.5, 4.0))
        ax = fig.subplots()
        for _, j, series in jobs:
            if xname in series and yname in series and len(series[xname]) == len(series[yname]):
                ax.plot(series[xname], series[yname], label=j.label)
        ax.set_xlabel(xname)
        ax.set_ylabel(yname)
        ax.set_title(f"{yname} of the most probable evaluated states")
        ax.grid(True, alpha=0.3)
        _legend_beside(ax, "x-small")
        out.append((yname, png_bytes(fig, dpi=_DPI)))
    return out


def figures(result: RunResultLike) -> list[Figure]:
    """Every plot of the run's report, in the order of ``report.html``: the class
    probabilities, the reliability curves and the main metric of every state (each under
    its heading, where drawn), then the behavioural time series (the first under the
    heading "Behavioural time series")."""
    out = []
    for name, title, caption, plot in (
            ("class-probabilities", "Class probabilities over time",
             "class probabilities over time (log scale)", plot_class_probabilities),
            ("reliability", "Reliability and unavailability over time",
             "1 - R(t) of each class and unavailability (log scale)", plot_reliability),
            ("state-metric", "Main metric of every state, by class",
             "the main metric of each state, coloured by its class", plot_state_metric)):
        png = plot(result)
        if png is not None:
            out.append(Figure(name, title, caption, png))
    for k, (name, png) in enumerate(plot_series(result)):
        out.append(Figure(f"series-{name}", "Behavioural time series" if k == 0 else "", name,
                          png))
    return out
