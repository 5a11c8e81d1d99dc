"""A report is a list of sections; this module writes them as HTML and as Markdown.

As in MuJoCo's ``sysid/report``, each section carries a title, a short text and
its data (tables and figures); the two renderers only lay them out. The HTML file
is self-contained (inline CSS, PNGs embedded as base64); the Markdown file
references the PNGs written beside it.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass, field
from pathlib import Path

import jinja2

TEMPLATES = Path(__file__).parent / "templates"
"""Where ``report.html.j2`` and ``report.md.j2`` live (package data)."""


@dataclass(frozen=True)
class Link:
    """A table cell that links to another report page: ``folder/index.html`` from the HTML,
    ``folder/README.md`` from the Markdown."""

    text: str
    """What the cell shows."""
    folder: str
    """The linked page's folder, relative to the page that links to it."""


@dataclass(frozen=True)
class Table:
    """A table of already formatted cells."""

    caption: str
    """One line above the table."""
    headers: tuple[str, ...]
    """Column titles."""
    rows: tuple[tuple[str | Link, ...], ...]
    """Cells, one tuple per row, as many as :attr:`headers`."""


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
    environment.tests["number"] = lambda cell: isinstance(cell, str) and cell[:1] in NUMERIC
    return environment


NUMERIC = tuple("0123456789-+.")
"""First characters of a cell the HTML aligns as a number."""


def markdown_cell(text: str | Link) -> str:
    """A table cell safe for GitHub Markdown: pipes escaped, line breaks flattened; a
    link to a page's README.md."""
    if isinstance(text, Link):
        return f"[{markdown_cell(text.text)}]({text.folder}/README.md)"
    return " ".join(str(text).split()).replace("|", "\\|")


def render_html(title: str, sections: list[Section]) -> str:
    """The report as one self-contained HTML page."""
    return _environment().get_template("report.html.j2").render(title=title, sections=sections)


def render_markdown(title: str, sections: list[Section]) -> str:
    """The report as GitHub Markdown, figures referenced as ``./<filename>``."""
    environment = _environment()
    environment.filters["cell"] = markdown_cell
    return environment.get_template("report.md.j2").render(title=title, sections=sections)


def write_report(directory: str | Path, title: str, sections: list[Section]) -> Path:
    """Write ``index.html``, ``README.md`` and every figure's PNG into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    for section in sections:
        for figure in section.figures:
            (directory / figure.filename).write_bytes(figure.png)
    (directory / "index.html").write_text(render_html(title, sections), encoding="utf-8")
    (directory / "README.md").write_text(render_markdown(title, sections), encoding="utf-8")
    return directory
