"""The report of ``markovsys uncertainty``: ``uncertainty.json``, ``uncertainty.png``, a summary.

What :func:`markovsys.workflows.uncertainty.uncertainty` computed: per class
probability, EG and EA, the sampled mean and 5th, 50th and 95th percentiles
beside the nominal value and the first-order variance.

``uncertainty.json``
    The spec, the samples and seed, every uncertain rate (distribution,
    parameters, nominal, mean, variance), and per measure and time the summary
    of :class:`~markovsys.workflows.uncertainty.QuantitySummary`.
``uncertainty.png``
    One panel per class probability (and the EG of the main metric, and EA):
    the empirical CDF at every mission time, the nominal value dashed; a
    probability near 1 is drawn as its distance from 1.

The summary shows the probabilities as every report does
(:func:`markovsys.reports.formatting.probability_text`): a value near 1 as
``1 − 2.000e-09``, never ``1``.

References
----------
.. [McKay1979] M. D. McKay, R. J. Beckman, W. J. Conover, Technometrics 21 (1979) 239-245.
"""

from __future__ import annotations

import math
import os
import numpy as np

from .formatting import figure, json_text, main_metric, plain, png_bytes, probability_text
from .protocol import BaseReport, Figure, ReportKind, UncertaintyResultLike, write

__all__ = ["UncertaintyReport", "to_dict", "figures", "outputs", "plot_cdfs", "summary_text",
           "write_uncertainty"]


def to_dict(result: UncertaintyResultLike) -> dict:
    """The content of ``uncertainty.json``."""
    groups: dict = {"class_probabilities": {}, "expected_performance": {}}
    ea = None
    for q in result.quantities:
        if q.name == "EA":
            ea = q.as_dict()
        elif q.name.startswith("P("):
            groups["class_probabilities"].setdefault(q.name[2:-1], []).append(q.as_dict())
        else:
            groups["expected_performance"].setdefault(q.name[3:-1], []).append(q.as_dict())
    return {"spec": result.spec.name, "time_unit": result.spec.time_unit,
            "samples": result.samples, "seed": result.seed,
            "sampling": "Latin hypercube (scipy.stats.qmc.LatinHypercube), independent rates",
            "first_order_variance": "sum_m (df/dlambda_m)^2 Var(lambda_m), exact "
                                    "derivatives at the nominal rates",
            "times": list(result.times),
            "rates": [{"key": r.key, "distribution": r.distribution.kind,
                       "parameters": dict(r.distribution.parameters), "nominal": r.nominal,
                       "mean": r.mean, "variance": r.variance} for r in result.rates],
            **groups, "expected_availability": ea,
            "elapsed_s": result.elapsed_s, "sampling_s": result.sampling_s}


def plot_cdfs(result: UncertaintyResultLike) -> bytes:
    """PNG: one panel per class probability (and EA, and the EG of the first interval's or
    the study's metric): the empirical CDF at every mission time, nominal value dashed."""
    spec = result.spec
    metric = main_metric(spec)
    names = [n for n in result.values if n.startswith("P(")]
    names += [f"EG({metric})"] if f"EG({metric})" in result.values else []
    names += ["EA"] if "EA" in result.values else []
    fig = figure(figsize=(8, 2.4 * len(names)))
    axes = fig.subplots(len(names), 1, squeeze=False)
    y = (np.arange(result.samples) + 0.5) / result.samples
    for ax, name in zip(axes[:, 0], names):
        v = result.values[name]
        cols = [(None, v)] if v.ndim == 1 else [(t, v[:, j]) for j, t in enumerate(result.times)]
        # a probability near 1 is drawn as its distance from 1 (the CDF of 1 - x)
        near_one = not name.startswith("EG(") and all(np.min(x) > 0.5 for _, x in cols)
        for t, x in cols:
            label = "EA" if t is None else f"t = {t:g} {spec.time_unit}"
            nominal = result.quantity(name, t).nominal
            xs, ys = (np.sort(1 - x), y) if near_one else (np.sort(x), y)
            line, = ax.plot(xs, ys, label=label)
            ax.axvline(1 - nominal if near_one else nominal, ls="--", lw=0.8,
                       color=line.get_color())
        pos = np.concatenate([1 - x if near_one else x for _, x in cols])
        if np.all(pos > 0) and pos.max() / pos.min() > 100:
            ax.set_xscale("log")
        shown = f"1 - {name}" if near_one else name
        ax.set_title(f"{shown}: empirical CDF ({result.samples} LHS samples; dashed: nominal)",
                     fontsize=9)
        ax.set_ylabel("CDF")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return png_bytes(fig, dpi=110, tight=False)


def summary_text(result: UncertaintyResultLike) -> str:
    """A few lines for the terminal: every class probability and EA, with the spread.

    The probabilities are shown as the reports show them
    (:func:`markovsys.reports.formatting.probability_text`): a value near 1 as
    ``1 − 2.000e-09``, never ``1``.
    """
    lines = [f"{result.spec.name}: {result.samples} Latin hypercube samples of "
             f"{len(result.rates)} uncertain rates (seed {result.seed}), "
             f"{result.elapsed_s:.1f} s"]
    ev = result.evaluation
    if ev is not None and ev.n_failed:
        lines.append(f"  WARNING: {ev.n_failed} evaluation(s) failed; their states are "
                     "'unknown' in every sample")

    def p(v):
        return plain(probability_text(v))

    for q in result.quantities:
        if q.name.startswith("EG("):
            continue
        when = "" if q.time is None else f" at {q.time:g} {result.spec.time_unit}"
        lines.append(f"  {q.name}{when}: mean {p(q.mean)}, p05 {p(q.p05)}, p50 {p(q.p50)}, "
                     f"p95 {p(q.p95)} (nominal {p(q.nominal)}; sd {math.sqrt(q.variance):.3g} "
                     f"sampled, {math.sqrt(q.first_order_variance):.3g} first order)")
    for name, path in result.files.items():
        lines.append(f"  wrote {path}")
    return "\n".join(lines)


def figures(result: UncertaintyResultLike) -> list[Figure]:
    """The empirical CDFs (``uncertainty.png``, :func:`plot_cdfs`)."""
    return [Figure("uncertainty.png", "", "empirical CDF of every class probability, EG and "
                   "EA at every mission time (dashed: nominal)", plot_cdfs(result))]


def outputs(result: UncertaintyResultLike) -> dict[str, str | bytes]:
    """``uncertainty.json`` (indent 2) and ``uncertainty.png``."""
    return {"uncertainty.json": json_text(to_dict(result), indent=2, allow_nan=True),
            **{f.name: f.png for f in figures(result)}}


class UncertaintyReport(BaseReport):
    """The report of a :class:`markovsys.workflows.uncertainty.UncertaintyResult`: no
    tables (the summary lists every measure), :func:`figures`, :func:`summary_text`,
    :func:`outputs`."""

    functions = ReportKind("uncertainty", "the uncertainty report", to_dict, summary_text,
                           outputs, figures=figures)


def write_uncertainty(result: UncertaintyResultLike, out: str | os.PathLike) -> dict[str, str]:
    """Write ``uncertainty.json`` and ``uncertainty.png`` (empirical CDFs) to ``out``, as one
    set (:func:`markovsys.reports.write`)."""
    return write(UncertaintyReport(result), out)
