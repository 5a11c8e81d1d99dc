"""The index page as a tool for choosing: the matrix's judged counts and its "mostly
unbanded" cells, the settings table under it, and numbers (run counts, the sweep's wall time)
that are read from the store and so agree between pages and between renderings.

Built on a real quick report of bounce and slide (about 25 s on two cores): the two
scenarios "one setting for bounce and slide" is about."""

from __future__ import annotations

import re
import sqlite3
from datetime import datetime
from html.parser import HTMLParser
from pathlib import Path

import pytest

from mechval.engines import ENGINES
from mechval.report import build_report, render_sweep, stored_suites
from mechval.report.data import sweep_time
from mechval.report.suite import OptionSet
from mechval.scenarios import SCENARIOS as REGISTRY
from mechval.store import ResultsStore
from mechval.verdicts import NO_BAND, UNAVAILABLE, UNSUPPORTED_VERDICT, VERDICTS

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ["bounce", "slide"]


class _Tables(HTMLParser):
    """Every table of an HTML page: rows of cells, each cell's text, class and link."""

    def __init__(self):
        super().__init__()
        self.tables: list[list[list[dict]]] = []
        self._cell: dict | None = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = {"class": attrs.get("class", ""), "href": None, "text": "", "tag": tag}
        elif tag == "a" and self._cell is not None:
            self._cell["href"] = attrs.get("href")

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1][-1].append(self._cell)
            self._cell = None


def _tables(path: Path) -> list[list[list[dict]]]:
    parser = _Tables()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser.tables


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """(out dir, db, sweep) of the quick report of bounce and slide."""
    root = tmp_path_factory.mktemp("index")
    db = root / "r.sqlite"
    out = build_report(SCENARIOS, name="ix", db=db, out_dir=root / "out", quick=True)
    with ResultsStore(db) as store:
        (sweep,) = [s for s in store.sweeps() if not s.endswith("-claims")]
    return out, db, sweep


def _matrix(out: Path) -> list[list[dict]]:
    """The matrix's body rows: the first table of the index."""
    return _tables(out / "index.html")[0][1:]


def _settings(out: Path) -> tuple[list[str], list[list[dict]]]:
    """(headers, body rows) of the settings table: the index's second table."""
    table = _tables(out / "index.html")[1]
    return [c["text"] for c in table[0]], table[1:]


def _counts(text: str) -> dict[str, int]:
    """The verdict counts a cell prints in brackets: ``[2 pass, 8 no band]``."""
    inside = re.search(r"\[([^\]]*)\]", text).group(1)
    counts = {}
    for part in inside.split(", "):
        number, name = part.split(" ", 1)
        assert name in VERDICTS, part
        counts[name] = int(number)
    return counts


def test_each_matrix_cell_says_judged_k_of_n_and_mostly_unbanded_is_not_green(quick):
    out, _, _ = quick
    rows = _matrix(out)
    assert [row[0]["text"] for row in rows] == SCENARIOS
    unbanded = []
    for row in rows:
        assert len(row) == 1 + len(ENGINES)
        for cell in row[1:]:
            if cell["text"].startswith(("unsupported", "not in the plan")):
                continue
            counts = _counts(cell["text"])
            # n: observables measured (not unavailable, unsupported); k: of those, banded
            measured = sum(
                n for v, n in counts.items() if v not in (UNAVAILABLE, UNSUPPORTED_VERDICT)
            )
            judged = measured - counts.get(NO_BAND, 0)
            assert f"judged {judged} of {measured}" in cell["text"]
            if counts.get(NO_BAND, 0) * 2 > measured and not {"fail", "prediction off"} & set(
                counts
            ):
                unbanded.append(cell)
                assert "mostly unbanded" in cell["text"].split(" other option sets")[0]
                assert "verdict-pass" not in cell["class"].split()
                assert "verdict-mostly-unbanded" in cell["class"].split()
            else:
                assert "mostly unbanded" not in cell["text"].split(" other option sets")[0]
    # Bullet's default bounce measures ten observables and bands two of them (the
    # issue's example of a green cell hiding unbanded observables).
    assert unbanded, "the quick bounce and slide have a mostly unbanded cell"
    markdown = (out / "README.md").read_text(encoding="utf-8")
    assert "mostly unbanded" in markdown.split("**Scenario × engine")[0], "the text says so"
    assert "Legend:" in markdown


def test_a_failure_names_the_worst_observable_with_its_error_and_band(quick):
    out, _, _ = quick
    for row in _matrix(out):
        for cell in row[1:]:
            headline = cell["text"].split(" other option sets")[0]
            failing = "fail" in _counts(headline) if "[" in headline else False
            assert ("worst failure:" in headline) == failing, headline
            if failing:
                error, band = re.search(r"worst failure: \S+ (\S+) > band (\S+)", headline).groups()
                assert float(error) > float(band)


def test_the_settings_table_gives_each_option_set_against_every_scenario(quick):
    out, _, _ = quick
    headers, rows = _settings(out)
    assert headers == ["engine", "option set", *SCENARIOS, "pass or known limit"]
    labels = [row[1]["text"] for row in rows]
    assert len(labels) == len(set(labels)), "one row per option set"
    assert {row[0]["text"] for row in rows} <= set(ENGINES)
    matrix = {row[0]["text"]: row[1:] for row in _matrix(out)}
    for row in rows:
        shown = [c["text"] for c in row[2:-1]]
        ran = [s for s in shown if s not in ("not run", "unsupported")]
        assert ran, "an option set of no table case is left out"
        within = sum(s.startswith(("pass (", "known limit (")) for s in ran)
        assert row[-1]["text"] == f"{within} of {len(ran)}"
        # The default profile's cell agrees with the matrix's headline for that scenario.
        engine, label = row[0]["text"], row[1]["text"]
        for scenario, text in zip(SCENARIOS, shown, strict=True):
            cell = matrix[scenario][list(ENGINES).index(engine)]["text"]
            if cell.startswith(f"{label}: ") and text not in ("not run", "unsupported"):
                verdict, judged = re.match(r"(.+) \((judged \d+ of \d+)\)$", text).groups()
                assert cell.startswith(f"{label}: {verdict}, {judged}")
    # Option sets that only one scenario's plan runs say "not run" for the other: the
    # table tells which setting covers both.
    assert any("not run" in [c["text"] for c in row[2:-1]] for row in rows)
    # Each engine's default profile runs both: its row answers for the pair.
    for engine in ("mujoco", "bullet", "pymunk"):
        label = OptionSet(engine, ENGINES[engine].default_options()).label
        (default,) = [row for row in rows if row[1]["text"] == label]
        assert default[-1]["text"].endswith(f" of {len(SCENARIOS)}")


def _time_line(page: Path) -> str:
    (line,) = [x for x in page.read_text(encoding="utf-8").splitlines() if x.startswith("- Time:")]
    return line


def _stored(db: Path, sweep: str) -> tuple[int, int, float, float]:
    """(runs of the sweep, runs with its claims', summed wall time, seconds from the sweep
    name's stamp to the last stored run), straight from the SQLite file."""
    with sqlite3.connect(db) as connection:
        (runs,) = connection.execute(
            "SELECT count(*) FROM runs WHERE sweep = ?", (sweep,)
        ).fetchone()
        total, summed, last = connection.execute(
            "SELECT count(*), sum(wall_time), max(stored_at) FROM runs WHERE sweep IN (?, ?)",
            (sweep, f"{sweep}-claims"),
        ).fetchone()
    span = (datetime.fromisoformat(last) - sweep_time(sweep)).total_seconds()
    return runs, total, summed, span


def test_the_sweeps_time_and_counts_are_read_from_the_store_and_survive_a_rerender(quick):
    out, db, sweep = quick
    runs, total, summed, span = _stored(db, sweep)
    index = (out / "README.md").read_text(encoding="utf-8")
    assert f"{runs} runs over {len(SCENARIOS)} scenarios" in index
    line = _time_line(out / "README.md")
    wall = float(re.search(r"Time: (\d+) s wall clock", line).group(1))
    assert abs(wall - span) <= 0.5  # to the second, as stored_at is
    assert f"sweep's {total} stored runs ({runs} on these pages" in line
    assert f"took {summed:.1f} s together" in line
    for scenario in SCENARIOS:  # every page prints the same sweep time
        page = _time_line(out / scenario / "README.md")
        assert f"sweep took {wall:.1f} s wall clock" in page

    # Rendered again from the store alone (as `mechval report --sweep` does), later: the
    # same time and counts, not a time measured by whoever renders.
    again = out.parent / "again"
    with ResultsStore(db) as store:
        suites, unplanned = stored_suites(store, sweep, quick=True)
        render_sweep(store, sweep, suites, again, unplanned=unplanned, jobs=1)
    rerendered = _time_line(again / "README.md")
    assert rerendered.split(" wall clock")[0] == line.split(" wall clock")[0]
    assert rerendered.split("from its start")[1] == line.split("from its start")[1]
    assert f"{runs} runs over {len(SCENARIOS)} scenarios" in (again / "README.md").read_text()


def test_a_store_without_the_sweep_has_no_timing(tmp_path):
    with ResultsStore(tmp_path / "empty.sqlite") as store:
        assert store.sweep_timing(["report-x-20250101T000000.000000Z"]) is None


def _reference_runs() -> int:
    """The run count the committed reference index prints."""
    text = (ROOT / "reports" / "README.md").read_text(encoding="utf-8")
    return int(re.search(r"- Sweep '[^']+': (\d+) runs over \d+ scenarios", text).group(1))


def test_the_reference_index_count_is_the_sum_of_its_pages():
    pages = 0
    # The scenario pages (reports/ also holds a comparison's pages, outside the sweep).
    for page in sorted((ROOT / "reports").glob("*/README.md")):
        if page.parent.name not in REGISTRY:
            continue
        match = re.search(r"^- (\d+) runs: ", page.read_text(encoding="utf-8"), re.MULTILINE)
        assert match, f"{page} states its run count"
        pages += int(match.group(1))
    assert pages == _reference_runs()


def test_the_readmes_index_paragraph_points_at_the_page_and_repeats_no_figure():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Verdicts and bands", 1)[1].split("\n## ", 1)[0]
    (paragraph,) = [p for p in section.split("\n\n") if "settings table" in p]
    assert "reports/README.md" in paragraph
    assert not re.search(r"\d+ runs|\d+(\.\d+)? s\b|\d+ of \d+", paragraph)


def test_the_readme_quotes_no_run_count_of_the_full_report():
    """The run count of the reference report is its index's (read from its store), not a
    figure the README repeats and lets go stale."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert not re.findall(r"\(`mechval report`, (\d+) runs\)", readme)
