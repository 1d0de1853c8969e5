"""Open an HTML report in headless Chromium and list what is wrong with it (issue 13, item 4;
issue 17, item 3).

A script added at the end of the page's body runs once the page has loaded (images
included) and writes, as JSON into ``<pre id=layout>``, every problem it finds;
``--dump-dom`` prints the page with that list:

- the page is wider than the window, or an element reaches past the window's right edge
  outside a scroll box (something runs off the page);
- an element whose content is wider than its box and is not a scroll box (a ``<pre>``
  of the closed form whose lines run past the page);
- a table that needs its scroll bar (at a normal width it should fit);
- a numeric cell (``td.n``) whose text takes more than one line (``1.280e-`` / ``04``);
- an ``<img>`` that did not load (``complete`` and ``naturalWidth > 0``: a broken
  base64 PNG or a missing file);
- visible text with a whole word ``NaN``, ``undefined``, ``null``, ``Infinity`` or ``inf``
  (a number the report failed to format), with the column head when it is in a table.
"""

import html
import json
import re
import shutil
import subprocess
import tempfile

__all__ = ["PROBE", "page_problems"]

#: Runs once the page is laid out; writes what is wrong as JSON into <pre id=layout>.
PROBE = """<script>
window.addEventListener('load', () => {
  const out = [];
  const root = document.documentElement;
  const width = root.clientWidth;
  const what = el => el.tagName + ' "' + (el.textContent || '').slice(0, 40) + '"';
  const scrolled = el => {
    for (let p = el.parentElement; p && p !== document.body; p = p.parentElement)
      if (getComputedStyle(p).overflowX !== 'visible') return true;
    return false;
  };
  if (root.scrollWidth > width)
    out.push('page ' + root.scrollWidth + ' px wide in a window of ' + width);
  for (const el of document.body.querySelectorAll('*')) {
    const box = el.getBoundingClientRect();
    if (box.width > 0 && box.right > width + 1 && !scrolled(el))
      out.push('beyond the page (' + Math.round(box.right) + ' px): ' + what(el));
    if (el.clientWidth === 0 || el.scrollWidth <= el.clientWidth + 1) continue;
    if (getComputedStyle(el).overflowX === 'visible') out.push('runs off its box: ' + what(el));
    else if (el.tagName === 'TABLE') out.push('scrolls: ' + what(el));
  }
  for (const td of document.querySelectorAll('td.n')) {
    const range = document.createRange();
    range.selectNodeContents(td);
    const lines = new Set([...range.getClientRects()].map(r => Math.round(r.top)));
    if (lines.size > 1) out.push('number broken across lines: ' + td.textContent);
  }
  for (const img of document.images)
    if (!(img.complete && img.naturalWidth > 0))
      out.push('image not loaded: ' + (img.alt || img.src.slice(0, 60)));
  const bad = /(^|[^\\w.])(NaN|undefined|null|Infinity|inf)(?![\\w.])/gi;
  const walk = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let node = walk.nextNode(); node; node = walk.nextNode()) {
    const el = node.parentElement;
    if (!el || ['SCRIPT', 'STYLE'].includes(el.tagName) || !el.checkVisibility()) continue;
    const cell = el.closest('td, th');
    const head = cell && cell.closest('table').rows[0].cells[cell.cellIndex];
    const where = head ? ' in column "' + head.textContent + '"' : ' in ' + el.tagName;
    for (const m of node.textContent.matchAll(bad))
      out.push('text says ' + m[2] + where + ': "' + node.textContent.slice(0, 60) + '"');
  }
  const pre = document.createElement('pre');
  pre.id = 'layout';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


def page_problems(chromium: str, page, width: int, tmp_path) -> list[str]:
    """What is wrong with ``page`` (a path) in a window ``width`` px wide (see the module)."""
    probed = page.parent / f".probed-{width}-{page.name}"
    probed.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    profile = tempfile.mkdtemp(prefix="chromium-", dir=tmp_path)
    try:
        proc = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu",
                               "--disable-background-networking", "--disable-component-update",
                               "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
                               f"--window-size={width},900", "--virtual-time-budget=10000",
                               "--dump-dom", probed.resolve().as_uri()],
                              check=True, capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
        probed.unlink()
    found = re.search(r'<pre id="layout">(.*?)</pre>', proc.stdout, re.S)
    assert found, "the layout probe did not run"
    return json.loads(html.unescape(found.group(1)))
