"""The layout of the HTML reports in a real browser (issue 13, item 4): nothing runs off
the page, no number is broken across lines.

Each report is opened in headless Chromium with a script added at the end of its body
that, once the page is laid out, lists what is wrong; ``--dump-dom`` prints the page with
that list in it:

- the page is wider than the window (something runs off the page);
- an element whose content is wider than its box and is not a scroll box (a ``<pre>``
  of the closed form whose lines run past the page);
- a table that needs its scroll bar at a normal width (it should fit there);
- a numeric cell (``td.n``) whose text takes more than one line (``1.280e-`` / ``04``).

The run report is the one with a closed form; the study report that of a small design
study. Skipped without Chromium (Debian's ``chromium``; CI installs it).
"""

import html
import json
import re
import shutil
import subprocess
import tempfile

import pytest

from markovsys.workflows.run import run
from markovsys.workflows.study import study

from needs import chromium
from test_noise_and_rounding import _write

CHROMIUM = chromium()  # skips the module without Chromium, fails it under CI=true

#: Runs once the page is laid out; writes what is wrong as JSON into <pre id=layout>.
PROBE = """<script>
window.addEventListener('load', () => {
  const out = [];
  const root = document.documentElement;
  if (root.scrollWidth > root.clientWidth)
    out.push('page ' + root.scrollWidth + ' px wide in a window of ' + root.clientWidth);
  for (const el of document.body.querySelectorAll('*')) {
    if (el.clientWidth === 0 || el.scrollWidth <= el.clientWidth + 1) continue;
    const what = el.tagName + ' "' + (el.textContent || '').slice(0, 40) + '"';
    if (getComputedStyle(el).overflowX === 'visible') out.push('runs off its box: ' + what);
    else if (el.tagName === 'TABLE') out.push('scrolls: ' + what);
  }
  for (const td of document.querySelectorAll('td.n')) {
    const range = document.createRange();
    range.selectNodeContents(td);
    const lines = new Set([...range.getClientRects()].map(r => Math.round(r.top)));
    if (lines.size > 1) out.push('number broken across lines: ' + td.textContent);
  }
  const pre = document.createElement('pre');
  pre.id = 'layout';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def layout_problems(page, width: int, tmp_path) -> list[str]:
    """What is wrong with the layout of ``page`` in a window ``width`` px wide."""
    probed = tmp_path / f"probed-{width}.html"
    probed.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    profile = tempfile.mkdtemp(prefix="chromium-")
    try:
        proc = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                               "--disable-background-networking", "--disable-component-update",
                               "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
                               f"--window-size={width},900", "--virtual-time-budget=10000",
                               "--dump-dom", probed.resolve().as_uri()],
                              check=True, capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    found = re.search(r'<pre id="layout">(.*?)</pre>', proc.stdout, re.S)
    assert found, "the layout probe did not run"
    return json.loads(html.unescape(found.group(1)))


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    root = tmp_path_factory.mktemp("layout")
    spec = _write(root, noisy=False)
    r = run(spec, out=root / "run", executor="serial", progress=False)
    assert r.closed_form is not None and r.closed_form.solution is not None
    study(spec, out=root / "study", cache=None, executor="serial", progress=False)
    return {"run": root / "run" / "report.html", "study": root / "study" / "report.html"}


def test_the_closed_form_has_lines_longer_than_the_page(reports):
    # what the check below is about: the formulas are far wider than a 1000 px page
    page = reports["run"].read_text()
    block = page.split("<h2>Closed form</h2><pre>", 1)[1].split("</pre>", 1)[0]
    assert max(len(line) for line in html.unescape(block).splitlines()) > 150


@pytest.mark.parametrize("name", ["run", "study"])
def test_everything_fits_a_normal_window(reports, name, tmp_path):
    assert layout_problems(reports[name], 1000, tmp_path) == []


@pytest.mark.parametrize("name", ["run", "study"])
def test_a_narrow_window_scrolls_tables_and_breaks_no_number(reports, name, tmp_path):
    problems = layout_problems(reports[name], 560, tmp_path)
    # a table wider than the page scrolls in its own box; nothing else may go wrong
    assert [p for p in problems if not p.startswith("scrolls: ")] == []
