"""What every report writes the same way: numbers, tables, pages, plots and files.

The run report (:mod:`markovsys.reports.run_report`) and the study report
(:mod:`markovsys.reports.study_report`) format different results with these
pieces, so each form is defined once:

Numbers
    :func:`json_number` (``nan`` becomes ``null``), :func:`probability_text`
    (every probability with its distance from 0 or 1 visible: ``2.000e-09``,
    ``0.250000``, ``1 − 2.000e-09``), :func:`number_text`, :func:`time_text`;
    :func:`change_text` and :func:`measure_text` (``< noise`` for a
    sensitivity, difference or measure below the accuracy of its quantity,
    :mod:`markovsys.assessment.accuracy`); for reliability measures
    :func:`nines`, :func:`near_one_text` (``1 − 2.00e-09 (8.7 nines)``) and
    :func:`duration_text`; :func:`unbroken` keeps a number and its unit on one
    line. The texts that join a number to ``1 −``, to its unit or to its nines
    use no-break spaces, and the numeric cells of HTML tables do not wrap, so
    no number is broken across lines.
Tables and pages
    :func:`text_table`, :func:`markdown_table`, :func:`html_table` and a titled
    section of each (:func:`text_section`, :func:`markdown_section`,
    :func:`html_section`), each of which right-aligns chosen columns of
    numbers (``numeric_columns``; in HTML with :data:`NUMERIC_CELL_CSS`, which
    also keeps them on one line); a :class:`Table` carries a table's title,
    headers, rows, note and numeric columns to any of the three;
    :func:`markdown_page` and :func:`html_page` (head,
    CSS from :func:`page_css`, the header list, the body, the method note of
    :func:`method_note`); :func:`html_image` embeds a PNG as base64.
Plots
    :func:`figure` (matplotlib's object API on an ``Agg`` canvas: no pyplot,
    no display, no global backend switch) and :func:`png_bytes`.
Files
    :func:`document_head` (the version and spec that open every JSON
    document), :func:`json_text` and :func:`csv_text`: the content of a file, which
    :func:`markovsys.reports.fileset.write_set` writes with the others of its set.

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
import re
from typing import TYPE_CHECKING, Any, Collection, Iterable, NamedTuple, Sequence, SupportsFloat

from .._version import __version__
from ..assessment.accuracy import ACCURACY, is_noise

if TYPE_CHECKING:
    from matplotlib.figure import Figure as MplFigure

    from ..spec.load import Spec

__all__ = ["json_number", "probability_text", "number_text", "time_text", "nines",
           "near_one_text", "measure_text", "change_text", "duration_text", "unbroken", "plain",
           "NOISE_TEXT", "NEAR_ONE", "Table", "text_table",
           "markdown_table", "html_table", "text_section", "markdown_section", "html_section",
           "markdown_page", "html_page", "page_css", "html_image", "method_note", "figure",
           "png_bytes", "main_metric", "document_head", "json_text", "csv_text",
           "NUMERIC_CELL_CSS"]


# ------------------------------------------------------------------ numbers
def json_number(v: SupportsFloat | None) -> float | None:
    """``v`` as a JSON number: a float, or ``None`` (``null``) for ``None``, ``nan`` and ``inf``.

    Examples
    --------
    >>> json_number(0.5), json_number(float("nan")), json_number(None), json_number(2)
    (0.5, None, None, 2.0)
    """
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


#: A no-break space: joins ``1 −`` to its complement, a number to its unit.
NBSP = "\u00a0"

#: Probabilities closer to 1 than this are shown as ``1 − complement``.
NEAR_ONE = 1e-3


def probability_text(v: SupportsFloat, by_magnitude: bool = True,
                     complement: SupportsFloat | None = None, decimals: int = 6) -> str:
    """A probability for display, its distance from 0 or 1 visible.

    ``0`` and ``1`` only when exact; below 1e-3 in four significant
    digits (``2.500e-07``); up to 1 - 1e-3 ``decimals`` decimals; closer to 1 as
    ``1 − c`` with the complement ``c`` in four significant digits
    (``1 − 2.000e-09``, joined by no-break spaces), never ``1.000000``; a
    complement found by subtraction that is below the solvers' accuracy
    (:data:`~markovsys.assessment.accuracy.ACCURACY`) is rounding, shown as
    ``1 − < noise``.

    Parameters
    ----------
    v : float
    by_magnitude : bool
        Choose the form by ``|v|`` (the study report, whose differences can be
        negative); ``False`` chooses it by ``v``, so every negative number gets
        the exponent form (the run report).
    complement : float, optional
        ``1 - v`` computed directly (by summing the other probabilities), where
        the caller has it, shown as it is; default: ``1 - v`` (exact to about
        1e-16, far below the solvers' accuracy).
    decimals : int
        Decimals of the middle form (the study shows EA with 9, to tell designs apart).

    Examples
    --------
    >>> probability_text(0.25), probability_text(2.5e-7), probability_text(0.0)
    ('0.250000', '2.500e-07', '0')
    >>> probability_text(-0.25), probability_text(-0.25, by_magnitude=False)
    ('-0.250000', '-2.500e-01')
    >>> probability_text(1 - 2e-9) == "1\u00a0−\u00a02.000e-09"  # no-break spaces
    True
    >>> probability_text(1.0), probability_text(0.9995).replace(NBSP, " ")
    ('1', '1 − 5.000e-04')
    >>> probability_text(1 - 2.2e-16).replace(NBSP, " ")  # a sum of probabilities, rounded
    '1 − < noise'
    """
    v = float(v)
    if v == 0:
        return "0"
    if v > 1 - NEAR_ONE and math.isfinite(v):
        c = 1.0 - v if complement is None else float(complement)
        if c <= 0:
            return "1"
        shown = (NOISE_TEXT.replace(" ", NBSP) if complement is None and c < ACCURACY
                 else f"{c:.3e}")
        return f"1{NBSP}−{NBSP}{shown}"
    return f"{v:.{decimals}f}" if (abs(v) if by_magnitude else v) >= 1e-3 else f"{v:.3e}"


def number_text(v: SupportsFloat | None, digits: int = 6, signed_inf: bool = True) -> str:
    """A number for display with ``digits`` significant digits; ``-`` for ``None`` and ``nan``.

    Parameters
    ----------
    v : float or None
    digits : int
    signed_inf : bool
        Show infinities as ``inf`` and ``-inf`` (the study report); ``False``
        shows them as ``-``, like ``nan`` (the run report).

    Examples
    --------
    >>> number_text(3.14159265), number_text(3.14159265, 3), number_text(None)
    ('3.14159', '3.14', '-')
    >>> number_text(float("-inf")), number_text(float("-inf"), signed_inf=False)
    ('-inf', '-')
    """
    if v is None:
        return "-"
    v = float(v)
    if not math.isfinite(v):
        return "inf" if signed_inf and v > 0 else ("-inf" if signed_inf and v < 0 else "-")
    return f"{v:.{digits}g}"


def time_text(t: float, unit: str) -> str:
    """A time with its unit.

    Examples
    --------
    >>> time_text(20000.0, "h")
    '20000 h'
    """
    return f"{t:g} {unit}"


def unbroken(text: object) -> str:
    """``text`` with its spaces made no-break spaces, so that it stays on one line.

    Examples
    --------
    >>> unbroken("20000 h") == "20000\u00a0h"
    True
    """
    return str(text).replace(" ", NBSP)


def plain(text: object) -> str:
    """``text`` with its no-break spaces made plain spaces (for the terminal and plain text,
    where nothing breaks lines).

    Examples
    --------
    >>> plain(unbroken("20000 h"))
    '20000 h'
    """
    return str(text).replace(NBSP, " ")


#: How a number below the accuracy of its quantity is shown.
NOISE_TEXT = "< noise"


def nines(complement: SupportsFloat) -> float:
    """The "nines" of a probability whose distance from 1 is ``complement``: ``-log10``.

    Examples
    --------
    >>> round(nines(2e-9), 2), nines(0.0)
    (8.7, inf)
    """
    c = float(complement)
    return math.inf if c <= 0 else -math.log10(c)


def near_one_text(value: SupportsFloat, complement: SupportsFloat, decimals: int = 6) -> str:
    """A probability with its distance from 1 visible.

    ``complement`` is ``1 - value`` computed directly (not by subtraction, which
    loses it). Up to 1 - 1e-3 the value is shown with ``decimals`` decimals; closer to 1,
    as ``1 − c`` with the complement in three significant digits and its nines.

    Examples
    --------
    >>> near_one_text(0.75, 0.25)
    '0.750000'
    >>> near_one_text(1 - 2e-9, 2e-9).replace(NBSP, " ")  # no-break spaces, shown as spaces
    '1 − 2.00e-09 (8.7 nines)'
    >>> near_one_text(1.0, 0.0)
    '1 (no failure mass)'
    """
    c = float(complement)
    if c <= 0:
        return "1 (no failure mass)"
    if c >= NEAR_ONE:
        return f"{float(value):.{decimals}f}"
    return f"1{NBSP}−{NBSP}{c:.2e} ({nines(c):.1f}{NBSP}nines)"


def measure_text(v: SupportsFloat | None, digits: int = 4) -> str:
    """A measure with ``digits`` significant digits; :data:`NOISE_TEXT` for ``None``.

    Examples
    --------
    >>> measure_text(0.123456), measure_text(None), measure_text(3.0e-9)
    ('0.1235', '< noise', '3e-09')
    """
    if v is None:
        return NOISE_TEXT
    return f"{float(v):.{digits}g}"


def change_text(v: SupportsFloat | None, accuracy: float, digits: int = 6,
                signed_inf: bool = True) -> str:
    """A sensitivity or difference: :data:`NOISE_TEXT` below ``accuracy``, else a number.

    ``accuracy`` is that of the quantity the number stands for
    (:mod:`markovsys.assessment.accuracy`); 0 is shown as ``0`` (exact), other
    numbers as :func:`number_text` does, never ``-0``.

    Examples
    --------
    >>> change_text(-9.1e-16, 1e-12), change_text(-2.5e-9, 1e-12, 3), change_text(-0.0, 1e-12)
    ('< noise', '-2.5e-09', '0')
    >>> change_text(None, 1e-12), change_text(float("inf"), 1e-12)
    ('-', 'inf')
    """
    if is_noise(v, accuracy):
        return NOISE_TEXT
    if v is not None and float(v) == 0:
        return "0"
    return number_text(v, digits, signed_inf)


def duration_text(v: SupportsFloat | None, unit: str) -> str:
    """A mean time with its unit; ``∞`` for ``None`` (not reached with probability 1).

    Examples
    --------
    >>> duration_text(62500.0, "h"), duration_text(None, "h")
    ('62500 h', '∞')
    """
    return "∞" if v is None else f"{float(v):.6g} {unit}"


# ------------------------------------------------------------------ tables
class Table(NamedTuple):
    """A table of a report: what :func:`text_section`, :func:`markdown_section` and
    :func:`html_section` take, in their order (``text_section(*table)``).

    ``numeric_columns`` are the indices of the columns that hold numbers
    (right-aligned, and in HTML kept on one line).
    """

    title: str
    headers: Sequence
    rows: Sequence[Sequence]
    note: str = ""
    numeric_columns: Collection[int] = ()


def text_table(headers: Sequence, rows: Sequence[Sequence],
               numeric_columns: Collection[int] = ()) -> str:
    """A plain-text table: the headers, a rule, one line per row.

    Columns are left-aligned, ``numeric_columns`` (indices) right-aligned. Text has no
    line breaking to prevent: no-break spaces become plain ones (:func:`plain`).

    Examples
    --------
    >>> print(text_table(["state", "p"], [["nominal", "0.9"], ["a.failed", "0.1"]]))
    state     p
    --------  ---
    nominal   0.9
    a.failed  0.1
    >>> print(text_table(["state", "p"], [["nominal", "0.25"], ["b", "2.5e-07"]], [1]))
    state          p
    -------  -------
    nominal     0.25
    b        2.5e-07
    """
    headers = [plain(h) for h in headers]
    rows = [[plain(c) for c in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(headers)]

    def line(cells):
        return "  ".join(str(c).rjust(w) if i in numeric_columns else str(c).ljust(w)
                         for i, (c, w) in enumerate(zip(cells, widths)))

    lines = [line(headers), "  ".join("-" * w for w in widths)]
    lines += [line(r) for r in rows]
    return "\n".join(line.rstrip() for line in lines)


def _md_cell(c) -> str:
    return plain(c).replace("|", "\\|").replace("\n", " ")


def markdown_table(headers: Sequence, rows: Sequence[Sequence],
                   numeric_columns: Collection[int] = ()) -> str:
    """A Markdown table (``|`` in cells escaped, line breaks folded, plain spaces).

    ``numeric_columns`` (indices) are right-aligned (``---:``).

    Examples
    --------
    >>> print(markdown_table(["state", "p"], [["a|b", "0.1"]]))
    | state | p |
    |---|---|
    | a\\|b | 0.1 |
    >>> print(markdown_table(["design", "m"], [["baseline", "2.5"]], numeric_columns=[1]))
    | design | m |
    |---|---:|
    | baseline | 2.5 |
    """
    lines = ["| " + " | ".join(_md_cell(h) for h in headers) + " |",
             "|" + "|".join("---:" if i in numeric_columns else "---"
                            for i in range(len(headers))) + "|"]
    lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


_NUMBER = re.compile(r"[-+−]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def _is_number(text: str) -> bool:
    """Whether ``text`` reads as one number (``-1.5``, ``2e-09``, ``1e+08``).

    Examples
    --------
    >>> [_is_number(t) for t in ("1e+08", "-2.5e-07", "0.25", "12", "a.failed", "1-2", "")]
    [True, True, True, True, False, False, False]
    """
    return _NUMBER.fullmatch(text) is not None


#: The style rule of the numeric cells (class ``n``) of :func:`html_table`: right-aligned,
#: and never broken across lines.
NUMERIC_CELL_CSS = "td.n{text-align:right;white-space:nowrap;font-variant-numeric:tabular-nums}\n"


def html_table(headers: Sequence, rows: Sequence[Sequence],
               row_classes: Sequence[str] | None = None, numeric_cells: bool = True,
               numeric_columns: Collection[int] | None = None) -> str:
    """An HTML table, every cell escaped.

    Parameters
    ----------
    headers : sequence
    rows : sequence of sequences
    row_classes : sequence of str, optional
        A CSS class for each row (the run report marks ``unknown`` and
        ``truncated`` states).
    numeric_cells : bool
        Give cells that read as numbers the class ``n`` (right-aligned in the
        run report's CSS).
    numeric_columns : collection of int, optional
        Give every cell of these columns the class ``n`` instead (then
        ``numeric_cells`` is not used).

    Examples
    --------
    >>> print(html_table(["state", "p"], [["a<b", "0.25"]]))
    <table><thead><tr><th>state</th><th>p</th></tr></thead><tbody>
    <tr><td>a&lt;b</td><td class="n">0.25</td></tr>
    </tbody></table>
    >>> print(html_table(["design", "m"], [["x", "1e+08"]], numeric_columns=[1]))
    <table><thead><tr><th>design</th><th>m</th></tr></thead><tbody>
    <tr><td>x</td><td class="n">1e+08</td></tr>
    </tbody></table>
    """
    out = ["<table><thead><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)
           + "</tr></thead><tbody>"]
    for k, r in enumerate(rows):
        cls = f' class="{html.escape(row_classes[k])}"' if row_classes else ""
        cells = []
        for i, c in enumerate(r):
            text = str(c)
            numeric = (numeric_cells and _is_number(text) if numeric_columns is None
                       else i in numeric_columns)
            cells.append(f'<td class="n">{html.escape(text)}</td>'
                         if numeric else f"<td>{html.escape(text)}</td>")
        out.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def text_section(title: str, headers: Sequence, rows: Sequence[Sequence], note: str = "",
                 numeric_columns: Collection[int] = ()) -> str:
    """A titled plain-text table, its note in parentheses below.

    ``numeric_columns`` are right-aligned (:func:`text_table`).

    Examples
    --------
    >>> print(text_section("Classes", ["class", "p"], [["ok", "1"]], "at t=1 h"))
    Classes
    class  p
    -----  -
    ok     1
    (at t=1 h)
    """
    return (f"{plain(title)}\n{text_table(headers, rows, numeric_columns)}"
            + (f"\n({plain(note)})" if note else ""))


def markdown_section(title: str, headers: Sequence, rows: Sequence[Sequence],
                     note: str = "", numeric_columns: Collection[int] = ()) -> str:
    """A ``##`` section holding a Markdown table, its note in italics below.

    ``numeric_columns`` are right-aligned (:func:`markdown_table`).

    Examples
    --------
    >>> print(markdown_section("Classes", ["class", "p"], [["ok", "1"]], "at t=1 h"))
    ## Classes
    <BLANKLINE>
    | class | p |
    |---|---|
    | ok | 1 |
    <BLANKLINE>
    _at t=1 h_
    """
    return (f"## {title}\n\n{markdown_table(headers, rows, numeric_columns)}"
            + (f"\n\n_{note}_" if note else ""))


def html_section(title: str, headers: Sequence, rows: Sequence[Sequence], note: str = "",
                 numeric_columns: Collection[int] | None = None, *,
                 row_classes: Sequence[str] | None = None, numeric_cells: bool = True,
                 heading_apart: bool = True) -> str:
    """An ``<h2>`` and an :func:`html_table`, its note in italics below.

    ``row_classes``, ``numeric_cells`` and ``numeric_columns`` are those of
    :func:`html_table`.

    ``heading_apart`` puts the table on a line of its own (the run report);
    ``False`` writes it right after the heading (the study report).

    Examples
    --------
    >>> print(html_section("Classes", ["class"], [["ok"]], "a note", heading_apart=False))
    <h2>Classes</h2><table><thead><tr><th>class</th></tr></thead><tbody>
    <tr><td>ok</td></tr>
    </tbody></table>
    <p><em>a note</em></p>
    """
    out = (f"<h2>{html.escape(title)}</h2>" + ("\n" if heading_apart else "")
           + html_table(headers, rows, row_classes, numeric_cells, numeric_columns))
    return out + (f"\n<p><em>{html.escape(note)}</em></p>" if note else "")


# ------------------------------------------------------------------ pages
_AGTE_TITLE = ("A Simulation-based Design Model for Analysis and Optimization of Multi-State "
               "Aircraft Performance")


def method_note(method: str, html_form: bool = False) -> str:
    """The sentence that closes every report: the method and its source [Agte2010]_.

    Examples
    --------
    >>> method_note("modelling")
    'Method: modelling after J. S. Agte, N. K. Borer, O. de Weck, AIAA 2010-2997.'
    """
    title = f"<em>{_AGTE_TITLE}</em>, " if html_form else ""
    return f"Method: {method} after J. S. Agte, N. K. Borer, O. de Weck, {title}AIAA 2010-2997."


def markdown_page(title: str, header_lines: Iterable[str], sections: Iterable[str],
                  footer: str) -> str:
    """A Markdown document: ``# title``, the header lines as a list, the sections, the footer.

    Examples
    --------
    >>> print(markdown_page("markovsys run: x", ["3 states"], ["## A"], "The end."), end="")
    # markovsys run: x
    <BLANKLINE>
    - 3 states
    <BLANKLINE>
    ## A
    <BLANKLINE>
    The end.
    """
    parts = [f"# {title}", "\n".join(f"- {x}" for x in header_lines), *sections, footer]
    return "\n\n".join(parts) + "\n"


def page_css(width_em: float, table_font_em: float, rules: str) -> str:
    """The style sheet of a report page: the shared rules (page, tables), then ``rules``.

    Nothing runs off the page: a table wider than the page scrolls inside its
    own box (``display:block`` with ``overflow-x:auto``, as GitHub shows
    Markdown tables), a ``<pre>`` wraps its long lines, images shrink to the
    page; :data:`NUMERIC_CELL_CSS` keeps numbers on one line.

    Examples
    --------
    >>> print(page_css(75, 0.9, ".warn{color:#a40}"))
    <BLANKLINE>
    body{font-family:system-ui,sans-serif;margin:2em;max-width:75em;color:#222}
    table{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.9em}
    table{display:block;width:max-content;max-width:100%;overflow-x:auto}
    th,td{border:1px solid #ccc;padding:0.2em 0.5em;text-align:left}
    th{background:#f0f0f0}
    pre{white-space:pre-wrap;overflow-wrap:break-word}img{max-width:100%}
    td.n{text-align:right;white-space:nowrap;font-variant-numeric:tabular-nums}
    .warn{color:#a40}
    """
    return (f"\nbody{{font-family:system-ui,sans-serif;margin:2em;max-width:{width_em:g}em;"
            f"color:#222}}\ntable{{border-collapse:collapse;margin:0.5em 0 1.5em 0;"
            f"font-size:{table_font_em:g}em}}\n"
            f"table{{display:block;width:max-content;max-width:100%;overflow-x:auto}}\n"
            f"th,td{{border:1px solid #ccc;padding:0.2em 0.5em;"
            f"text-align:left}}\nth{{background:#f0f0f0}}\n"
            f"pre{{white-space:pre-wrap;overflow-wrap:break-word}}img{{max-width:100%}}\n"
            f"{NUMERIC_CELL_CSS}{rules}")


def html_page(title: str, css: str, header_lines: Iterable[str], body: Iterable[str],
              footer: str) -> str:
    """A self-contained HTML page.

    The head (``title``, the style sheet ``css``), an ``<h1>``, the header lines
    as a list (those starting with ``WARNING`` in the class ``warn``), the
    ``body`` parts (HTML, one per line) and ``footer`` (HTML) in a paragraph.

    Examples
    --------
    >>> page = html_page("x", "p{}", ["WARNING: y"], ["<p>z</p>"], "end")
    >>> print(page.replace("><", ">\\n<", 5), end="")
    <!DOCTYPE html>
    <html lang='en'>
    <head>
    <meta charset='utf-8'>
    <title>x</title>
    <style>p{}</style></head><body>
    <h1>x</h1><ul>
    <li class='warn'>WARNING: y</li>
    </ul>
    <p>z</p>
    <p>end</p></body></html>
    """
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{html.escape(title)}</title><style>{css}</style></head><body>",
             f"<h1>{html.escape(title)}</h1><ul>"]
    for line in header_lines:
        cls = " class='warn'" if line.startswith("WARNING") else ""
        parts.append(f"<li{cls}>{html.escape(line)}</li>")
    parts.append("</ul>")
    parts += body
    parts.append(f"<p>{footer}</p></body></html>")
    return "\n".join(parts) + "\n"


def html_image(png: bytes, alt: str) -> str:
    """An ``<img>`` with the PNG embedded as base64 (no file beside the page).

    Examples
    --------
    >>> html_image(b"PNG", "a 'plot'")
    "<img alt='a &#x27;plot&#x27;' src='data:image/png;base64,UE5H'>"
    """
    b64 = base64.b64encode(png).decode("ascii")
    return f"<img alt='{html.escape(alt)}' src='data:image/png;base64,{b64}'>"


# ------------------------------------------------------------------ plots
def main_metric(spec: Spec, metric_names: Sequence[str] = ()) -> str | None:
    """The metric a report draws: ``study.metric``, else the first interval's, else the
    first of ``metric_names``; ``None`` without any.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> spec = SimpleNamespace(study=None, mission=SimpleNamespace(intervals=()))
    >>> main_metric(spec, ["flow", "head"]), main_metric(spec)
    ('flow', None)
    """
    if spec.study is not None and spec.study.metric:
        return spec.study.metric
    if spec.mission.intervals:
        return spec.mission.intervals[0].metric
    return next(iter(metric_names), None)


def figure(**kwargs: Any) -> MplFigure:
    """A matplotlib ``Figure`` on an ``Agg`` canvas (keyword arguments go to ``Figure``).

    The object API with an explicit canvas: no pyplot, no global backend
    switch, no display needed.

    Examples
    --------
    >>> fig = figure(figsize=(2, 1))
    >>> png_bytes(fig)[:4]
    b'\\x89PNG'
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def png_bytes(fig: MplFigure, dpi: int = 100, tight: bool = True) -> bytes:
    """The PNG of a figure.

    ``tight`` crops to the drawn area (``bbox_inches="tight"``), which draws the
    figure twice; plots with fixed margins pass ``False``.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight" if tight else None)
    return buf.getvalue()


# ------------------------------------------------------------------ files
def document_head(spec: Spec) -> dict:
    """The keys that open every JSON document: the markovsys version and the spec.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> head = document_head(SimpleNamespace(name="x", source="x.yaml", time_unit="h"))
    >>> head["spec"]
    {'name': 'x', 'source': 'x.yaml', 'time_unit': 'h'}
    """
    return {"markovsys": __version__,
            "spec": {"name": spec.name, "source": spec.source, "time_unit": spec.time_unit}}


def json_text(document: Any, indent: int = 1, allow_nan: bool = False) -> str:
    """``document`` as JSON text (by default indent 1 and no ``nan``) with a final newline.

    Examples
    --------
    >>> json_text({"p": [0.5, None]})
    '{\\n "p": [\\n  0.5,\\n  null\\n ]\\n}\\n'
    """
    return json.dumps(document, indent=indent, allow_nan=allow_nan) + "\n"


def csv_text(header: Sequence, rows: Iterable[Sequence]) -> bytes:
    """A CSV file (``\\n`` line ends, UTF-8); a float cell as its ``repr``, ``nan`` as empty.

    Other cells (text, integers) are written as they are. Bytes, so that the line
    ends are the same on every platform.

    Examples
    --------
    >>> csv_text(["a", "b"], [[0.1, float("nan")], ["x,y", 2]])
    b'a,b\\n0.1,\\n"x,y",2\\n'
    """
    buf = io.StringIO(newline="")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow(["" if isinstance(v, float) and math.isnan(v) else
                    (repr(v) if isinstance(v, float) else v) for v in r])
    return buf.getvalue().encode("utf-8")
