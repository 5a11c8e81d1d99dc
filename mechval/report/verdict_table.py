"""The report's verdicts, judged once: every stored run × observable of a sweep's scenario.

:func:`mechval.verdicts.verdict` judges one observable of one record. A page reads the
same verdict in several places (its observable tables, the sweep tables, the bands
section) and the index reads them again (the matrix, the settings table), so
:class:`VerdictTable` judges every stored run's every observable once, when the
scenario's part of the sweep is loaded (:class:`~mechval.report.data.ReportData`), and
every section reads it. A verdict is still never stored: the table is built from the
stored records and today's bands each time a sweep is rendered.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from mechval.scenarios.bands import Band
from mechval.store import StoredRun
from mechval.verdicts import Verdict, verdict


@dataclass(frozen=True)
class VerdictTable:
    """Each stored run's observables judged: (run id, observable) → its
    :class:`~mechval.verdicts.Verdict` (verdict, error, band, tolerance, prediction, why)."""

    verdicts: Mapping[tuple[int, str], Verdict]
    """In the order judged: the runs' order, then the observables' order."""

    @classmethod
    def judge(cls, runs: Iterable[StoredRun], observables: Sequence[str]) -> VerdictTable:
        """Judge ``observables`` of every run of ``runs`` (:func:`~mechval.verdicts.verdict`)."""
        return cls(
            {(run.id, name): verdict(run.record, name) for run in runs for name in observables}
        )

    def of(self, run: StoredRun, observable: str) -> Verdict:
        """The verdict of ``observable`` of ``run``.

        Raises:
            KeyError: the table did not judge that run or observable.
        """
        return self.verdicts[run.id, observable]

    def of_run(self, run: StoredRun, observables: Sequence[str]) -> dict[str, Verdict]:
        """``observables`` of ``run``, judged, by name."""
        return {name: self.of(run, name) for name in observables}

    def judged_by(self, band: Band) -> list[Verdict]:
        """Every verdict that ``band`` decided with an error measured, in the runs' order."""
        return [
            judged
            for (_, name), judged in self.verdicts.items()
            if name == band.observable and judged.band is band and judged.error is not None
        ]
