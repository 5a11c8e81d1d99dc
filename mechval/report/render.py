"""A report is a list of sections; this module writes them as HTML and as Markdown.

As in MuJoCo's ``sysid/report``, each section carries a title, a short text and
its data (tables and figures); the two renderers only lay them out. The HTML file
is self-contained (inline CSS, PNGs embedded as base64); the Markdown file
references the PNGs written beside it.

A report folder is marked as mechval's by a small file, :data:`MARKER`: mechval
writes into a folder that has it, or that is new or empty, and refuses any other
(a user's folder is not overwritten) unless forced. Files are written through a
temporary file and a rename, so an interrupted write leaves the old file whole
and a symbolic link in the folder is replaced rather than followed out of it.
"""

from __future__ import annotations

import base64
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import jinja2
import markupsafe

TEMPLATES = Path(__file__).parent / "templates"
"""Where ``report.html.j2`` and ``report.md.j2`` live (package data)."""

MARKER = ".mechval-report"
"""The file that marks a folder as written by ``mechval report``."""

MARKER_TEXT = (
    "This folder was written by `mechval report`, which rewrites index.html, README.md and\n"
    "the PNGs here on each run. Without this file mechval refuses to write into the folder.\n"
)


@dataclass(frozen=True)
class Link:
    """A table cell that links to another report page: ``folder/index.html`` from the HTML,
    ``folder/README.md`` from the Markdown."""

    text: str
    """What the cell shows."""
    folder: str
    """The linked page's folder, relative to the page that links to it."""


@dataclass(frozen=True)
class Cell:
    """A table cell with a style and where it points: a verdict, coloured by its class, with
    the reason on hover, linking to rows on another page, or an anchor other cells link to."""

    text: str
    """What the cell shows (the Markdown shows only this, and the link)."""
    css_class: str = ""
    """HTML class, e.g. ``verdict-fail`` (the template colours it)."""
    title: str = ""
    """Shown on hover in the HTML (the full reason)."""
    href: str = ""
    """Where it links, relative to the page: ``pendulum/index.html#rows-...``; empty: none.
    The Markdown links to the page's README.md instead (it has no row anchors)."""
    anchor: str = ""
    """HTML id of the cell, for links to this row; empty: none."""

    @property
    def markdown_href(self) -> str:
        """The link from the Markdown: the same page's README.md, without the anchor."""
        page = self.href.split("#", 1)[0]
        return page[: -len("index.html")] + "README.md" if page.endswith("index.html") else page


@dataclass(frozen=True)
class Table:
    """A table of already formatted cells."""

    caption: str
    """One line above the table."""
    headers: tuple[str, ...]
    """Column titles."""
    rows: tuple[tuple[str | Link | Cell, ...], ...]
    """Cells, one tuple per row, as many as :attr:`headers`."""
    compact: bool = False
    """Drawn in a smaller type with narrower cells (HTML): a table with a column per
    scenario, which must fit the page however many scenarios there are."""


@dataclass(frozen=True)
class Figure:
    """A rendered PNG and what it shows."""

    filename: str
    """Name of the PNG beside the Markdown file, e.g. ``period.png``."""
    caption: str
    """What it shows and how to read it (engine versions included)."""
    png: bytes
    """The image, PNG-encoded."""

    @property
    def data_uri(self) -> str:
        """The PNG as a ``data:`` URI for the self-contained HTML."""
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")


@dataclass(frozen=True)
class Section:
    """One titled part of the report: its explanation, then its tables and figures."""

    title: str
    """Heading."""
    text: tuple[str, ...]
    """Paragraphs: what the section shows and how to read it."""
    tables: tuple[Table, ...] = ()
    """Tables, in order."""
    figures: tuple[Figure, ...] = ()
    """Figures, after the tables."""
    items: tuple[str, ...] = field(default=())
    """A bullet list after the text (facts that need no table)."""


def _environment() -> jinja2.Environment:
    environment = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        autoescape=jinja2.select_autoescape(["html.j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    environment.tests["link"] = lambda cell: isinstance(cell, Link)
    environment.tests["styled"] = lambda cell: isinstance(cell, Cell)
    environment.tests["number"] = is_number
    environment.tests["long_text"] = is_long_text
    environment.tests["short_text"] = lambda cell: isinstance(cell, str) and len(cell) < SHORT_TEXT
    environment.filters["breakable"] = breakable_header
    return environment


def breakable_header(text: str) -> markupsafe.Markup:
    """A header escaped for HTML with a line-break opportunity after each underscore: a
    table with one column per scenario stays within the page as scenarios are added
    (``rotating_parabola`` may break after ``rotating_``), without breaking inside a word."""
    parts = (markupsafe.escape(part) for part in str(text).split("_"))
    return markupsafe.Markup("_<wbr>").join(parts)


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
NUMERIC = re.compile(
    rf"{_NUMBER}(?: to {_NUMBER}| ± {_NUMBER})?"
    r"(?: (?:rel|m|s|rad|m/s|rad/s|m/s²|N|J|kg|%|ms|µs|1/s))?"
)
"""A cell the HTML aligns as a number: a number or a range of two, with at most a unit
(``4e-06 rel``, ``0.016 to 0.97``); a note that merely starts with a digit is text."""


def is_number(cell) -> bool:
    """Whether ``cell`` is a number as :data:`NUMERIC` reads it (aligned right)."""
    return isinstance(cell, str) and NUMERIC.fullmatch(cell.strip()) is not None


LONG_TEXT = 40
"""Characters from which a plain text cell is free text (a note, a reason, evidence) that the
HTML lets wrap at any character and gives a reading width, rather than a short label."""


SHORT_TEXT = 20
"""Characters below which a plain cell (a band ``<= 0.000352 (B110)``, a unit) stays on one
line: broken, it costs a row's height and saves little width."""


def is_long_text(cell) -> bool:
    """Whether ``cell`` is free text the HTML wraps (see :data:`LONG_TEXT`)."""
    return isinstance(cell, str) and len(cell) >= LONG_TEXT and not is_number(cell)


def markdown_cell(text: str | Link | Cell) -> str:
    """A table cell safe for GitHub Markdown: pipes escaped, line breaks flattened; a
    link to a page's README.md."""
    if isinstance(text, Link):
        return f"[{markdown_cell(text.text)}]({text.folder}/README.md)"
    if isinstance(text, Cell):
        shown = markdown_cell(text.text)
        return f"[{shown}]({text.markdown_href})" if text.href else shown
    return " ".join(str(text).split()).replace("|", "\\|")


def render_html(title: str, sections: list[Section]) -> str:
    """The report as one self-contained HTML page."""
    return _environment().get_template("report.html.j2").render(title=title, sections=sections)


def render_markdown(title: str, sections: list[Section]) -> str:
    """The report as GitHub Markdown, figures referenced as ``./<filename>``."""
    environment = _environment()
    environment.filters["cell"] = markdown_cell
    return environment.get_template("report.md.j2").render(title=title, sections=sections)


def check_report_name(name: str) -> None:
    """Raise ValueError unless ``name`` is one plain name: it goes into the sweep's name and
    one-line messages, and was once the report folder's name (``--out/--name``), so it stays
    one that can safely name a folder."""
    if (
        not isinstance(name, str)
        or name.strip() in ("", ".", "..")
        or "/" in name
        or os.sep in name
        or (os.altsep is not None and os.altsep in name)
        or not name.isprintable()
        or len(name) > REPORT_NAME_MAX
    ):
        raise ValueError(
            "report name must be one folder name (not empty, '.' or '..', no path separator "
            f"or unprintable character, at most {REPORT_NAME_MAX} characters), got {name!r}"
        )


REPORT_NAME_MAX = 150
"""Characters a report's name may have: its sweep, ``report-NAME-<time stamp>-claims``,
then stays within the 200 characters a sweep name may have (``--sweep``)."""


def check_report_dir(directory: str | Path, *, force: bool = False) -> None:
    """Raise ValueError unless mechval may write a report into ``directory``: it is new,
    empty or marked with :data:`MARKER` (or ``force`` is set), and it is a folder."""
    directory = Path(directory)
    parent = directory.parent
    if parent.exists() and not parent.is_dir():
        raise ValueError(f"report output folder {str(parent)!r} is not a folder")
    if not directory.exists() and not directory.is_symlink():
        return
    if not directory.is_dir():
        raise ValueError(f"report folder {str(directory)!r} exists and is not a folder")
    if force or (directory / MARKER).is_file() or not any(directory.iterdir()):
        return
    raise ValueError(
        f"report folder {str(directory)!r} exists and was not written by mechval (it has no "
        f"{MARKER} file): choose another --name or --out, or pass --force to write into it"
    )


def _write_file(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(data)
        os.chmod(temporary, 0o644)  # mkstemp makes it private; a report is for reading
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_report(
    directory: str | Path, title: str, sections: list[Section], *, force: bool = False
) -> Path:
    """Write ``index.html``, ``README.md`` and every figure's PNG into ``directory``, and the
    marker file :data:`MARKER`; nothing outside ``directory``. A PNG an earlier report wrote
    there that this one does not (a figure its plan now leaves out) is removed, so no page
    folder holds a figure its page does not show; only in a folder mechval marked as its own.

    Raises:
        ValueError: ``directory`` may not be written (see :func:`check_report_dir`), or a
            figure's file name is not a plain name.
    """
    directory = Path(directory)
    check_report_dir(directory, force=force)
    figures = [figure for section in sections for figure in section.figures]
    for figure in figures:
        if Path(figure.filename).name != figure.filename or figure.filename in ("", ".", ".."):
            raise ValueError(f"figure file name must be a plain name, got {figure.filename!r}")
    directory.mkdir(parents=True, exist_ok=True)
    if (directory / MARKER).is_file():
        drawn = {figure.filename for figure in figures}
        for stale in directory.glob("*.png"):
            if stale.name not in drawn:
                stale.unlink()
    _write_file(directory / MARKER, MARKER_TEXT.encode("utf-8"))
    for figure in figures:
        _write_file(directory / figure.filename, figure.png)
    _write_file(directory / "index.html", render_html(title, sections).encode("utf-8"))
    _write_file(directory / "README.md", render_markdown(title, sections).encode("utf-8"))
    return directory
