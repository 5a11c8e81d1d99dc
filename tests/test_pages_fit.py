"""Every committed report page fits a 1400 px wide window in a real browser.

Each page under reports/ is copied beside itself with a small script appended that, once the
page has loaded, writes the document's scroll width, the window's client width and the
widest elements that stick out past the window's right edge into the DOM; headless Chromium
dumps that DOM and the test reads the line back. A page overflows when its scroll width
exceeds the client width. Without Chromium (CI machines may not have it) the test is
skipped, saying so.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
REPORTS = ROOT / "reports"
WIDTH = 1400
"""The window width every page must fit, px (a laptop screen)."""

PAGES = sorted(REPORTS.glob("**/index.html"))

PROBE = """
<script>
window.addEventListener("load", function () {
  var root = document.documentElement, limit = root.clientWidth, wide = [];
  document.querySelectorAll("body *").forEach(function (el) {
    var box = el.getBoundingClientRect();
    if (box.right > limit + 0.5 && el.tagName !== "SCRIPT") {
      var where = el.closest("section");
      wide.push(el.tagName.toLowerCase() + (where ? "@" + where.id : "") + ":"
                + Math.round(box.right));
    }
  });
  var out = document.createElement("pre");
  out.textContent = "MVFIT " + root.scrollWidth + " " + limit + " " + wide.slice(0, 8).join(",");
  document.body.appendChild(out);
});
</script>
"""
"""Appended to a copy of the page: reports the widths after load (images decoded)."""


def chromium() -> str | None:
    """The headless browser's executable, or None if none is installed."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


def page_width(
    page: Path, browser: str, scratch: Path, root: Path = REPORTS
) -> tuple[int, int, str]:
    """(scroll width, client width, overflowing elements) of ``page`` in a ``WIDTH`` px window.

    The copy is written into the page's own folder's twin under ``scratch`` so that relative
    links resolve the same way (the pages are self-contained: images are data URIs)."""
    copy = scratch / page.relative_to(root)
    copy.parent.mkdir(parents=True, exist_ok=True)
    html = page.read_text(encoding="utf-8")
    copy.write_text(html.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    result = subprocess.run(
        [
            browser,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            f"--window-size={WIDTH},3000",
            "--virtual-time-budget=5000",
            "--dump-dom",
            copy.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    match = re.search(r"MVFIT (\d+) (\d+) ?([^<\n]*)", result.stdout)
    assert match, f"no measurement from Chromium for {page}: {result.stderr[-2000:]}"
    return int(match.group(1)), int(match.group(2)), match.group(3)


def test_there_are_pages():
    """The glob finds the committed report (a moved folder would skip every check)."""
    assert (REPORTS / "index.html") in PAGES and len(PAGES) > 5


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(REPORTS)) for p in PAGES])
def test_page_fits_1400px(page, tmp_path):
    browser = chromium()
    if browser is None:
        pytest.skip("chromium is not installed: cannot measure the page in a browser")
    scroll, client, wide = page_width(page, browser, tmp_path)
    assert client == WIDTH, f"the window is {client} px wide, not {WIDTH}"
    assert scroll <= client, (
        f"{page.relative_to(REPORTS)} is {scroll} px wide in a {client} px window; "
        f"past the edge: {wide}"
    )


@pytest.fixture(scope="module")
def quick_pages(tmp_path_factory):
    """The pages of a quick report drawn by this checkout: the bounce (the longest option
    labels and notes), the incline (long case labels) and the index."""
    from mechval.report import build_report

    root = tmp_path_factory.mktemp("pages")
    out = build_report(
        ["bounce", "incline"], name="fit", db=root / "r.sqlite", out_dir=root / "out", quick=True
    )
    return Path(out)


@pytest.mark.parametrize("page", ["index.html", "bounce/index.html", "incline/index.html"])
def test_this_checkouts_pages_fit_1400px(quick_pages, page, tmp_path):
    """The committed pages are drawn by whoever last regenerated them; these are drawn now."""
    browser = chromium()
    if browser is None:
        pytest.skip("chromium is not installed: cannot measure the page in a browser")
    scroll, client, wide = page_width(quick_pages / page, browser, tmp_path, root=quick_pages)
    assert client == WIDTH, f"the window is {client} px wide, not {WIDTH}"
    assert scroll <= client, f"{page} is {scroll} px wide in a {client} px window: {wide}"
