"""Verdicts: each record's observable judged against its band (:mod:`mechval.scenarios.bands`).

:func:`verdict` is the one place a verdict is computed; it is computed whenever a
record is read (the report, the benchmark suite), never stored, so editing a band
changes the verdicts of every stored sweep re-rendered afterwards.

How every case maps:

============================  ============================================================
the run / the observable      verdict
============================  ============================================================
``unsupported``               ``unsupported`` (the reason: a known limit, not judged)
``diverged``, ``error``,      ``fail`` where the observable has a band (the engine did not
``crashed``                   deliver it), else ``no band``
ok, observable unavailable    ``unavailable`` (the note says why: no such channel, no
                              period on the separatrix), not judged
ok, no band matches           ``no band``
ok, error - bound > band      ``fail`` (outside the band even if the reference were off
                              by its whole bound)
ok, band 0 (a flag, or an     ``pass`` if the error is within the reference's rounding,
error predicted exactly 0)    else ``fail``
ok, bound > band / 100        ``reference too coarse`` (the reference cannot certify the
                              band; also where its bound was not stored)
ok, error > band              ``fail``
ok, error < prediction / 100  ``prediction off`` (the band's error model is wrong: the
                              engine is far better than predicted, so the band cannot fail)
ok, error <= band, a band     ``known limit`` (within a prediction that is a measured
that is a known limit         shortfall of the engine, not an error it should not have)
ok, error <= band             ``pass``
============================  ============================================================

The bound is the reference's own error bound (``Comparison.reference_bound``), in the
observable's unit; for a relative band it is divided by |reference|.
"""

from __future__ import annotations

import math
from enum import StrEnum
from typing import NamedTuple

from mechval.runner import CRASHED, DIVERGED, ERROR, UNSUPPORTED, RunRecord
from mechval.scenarios import get_scenario
from mechval.scenarios.bands import PREDICTION_OFF, Band, band_run, find_band
from mechval.scenarios.base import Comparison, Kind, ObservableSpec


class Judgement(StrEnum):
    """What a band says of one observable of one record, worst first (a summary of several
    records shows the worst); a string, as pages and JSON print it."""

    FAIL = "fail"
    """The error is beyond the band's tolerance."""
    OFF = "prediction off"
    """The error is under 1/100 of the prediction: the error model is wrong."""
    COARSE = "reference too coarse"
    """The reference's own bound is not far enough below the band to judge."""
    KNOWN_LIMIT = "known limit"
    """Within a band whose prediction is a measured limit of the engine."""
    PASS = "pass"
    """Within the band's tolerance and above 1/100 of its prediction."""
    NO_BAND = "no band"
    """No band is declared for it."""
    UNAVAILABLE = "unavailable"
    """Not measured (the model has no channel it needs, or it does not apply)."""
    UNSUPPORTED = "unsupported"
    """The engine cannot express the scenario."""


FAIL, OFF, COARSE, KNOWN_LIMIT, PASS, NO_BAND, UNAVAILABLE, UNSUPPORTED_VERDICT = Judgement
VERDICTS = tuple(Judgement)
"""Every verdict, worst first: a summary of several records shows the worst."""

REFERENCE_MARGIN = 100.0
"""How many times below the band the reference's own bound must be for a pass."""


class Verdict(NamedTuple):
    """One observable of one record, judged."""

    verdict: Judgement
    """One of :data:`VERDICTS`."""
    error: float | None
    """The error the observable's kind reads (:func:`error_of`); None where there is none."""
    band: Band | None
    """The band it was judged by; None: none matches."""
    why: str
    """What decided it, in one phrase (the failure, the note, the bound)."""
    tolerance: float | None = None
    """The band's tolerance for the record (:meth:`Band.tolerance_for`); None without one."""
    predicted: float | None = None
    """The band's predicted error for the record; None without a band."""


def error_of(spec: ObservableSpec, comparison: Comparison | None) -> float | None:
    """The error an observable's kind reads: relative for RELATIVE (absolute where the
    reference is 0), absolute (wrapped for angles, 0/1 for flags) otherwise."""
    if comparison is None or comparison.measured is None:
        return None
    if spec.kind is Kind.RELATIVE and comparison.rel_error is not None:
        return comparison.rel_error
    return comparison.abs_error


def bound_of(spec: ObservableSpec, comparison: Comparison) -> float | None:
    """The reference's bound on the scale of the error :func:`error_of` reads (relative
    for a relative error); None where it was not stored."""
    bound = comparison.reference_bound
    if bound is None:
        return None
    if spec.kind is Kind.RELATIVE and comparison.rel_error is not None:
        return bound / abs(comparison.reference)
    return bound


def band_of(record: RunRecord, observable: str) -> Band | None:
    """The band that judges ``observable`` of ``record``, or None."""
    spec = record.spec
    return find_band(
        spec.scenario, observable, spec.engine, spec.options, spec.dt, dict(spec.params)
    )


LOOKUP = object()
"""``verdict``'s default band: the one the band table gives the record."""


def verdict(record: RunRecord, observable: str, *, band: Band | None | object = LOOKUP) -> Verdict:
    """Judge ``observable`` of ``record`` by its band (looked up in the band table unless
    ``band`` is given; pass None for "no band"). See the module's docstring for the cases."""
    if band is LOOKUP:
        band = band_of(record, observable)
    if record.status == UNSUPPORTED:
        return Verdict(UNSUPPORTED_VERDICT, None, band, record.message)
    if record.status in (DIVERGED, ERROR, CRASHED):
        failure = f"run {record.status}: {record.message}"
        if band is None:
            return Verdict(NO_BAND, None, None, failure)
        run = band_run(record)
        return Verdict(FAIL, None, band, failure, band.tolerance_for(run), band.prediction(run))
    spec = get_scenario(record.spec.scenario).observable(observable)
    comparison = record.observables.get(observable)
    error = error_of(spec, comparison)
    if error is None:
        note = comparison.note if comparison is not None else "not recorded for this run"
        return Verdict(UNAVAILABLE, None, band, note)  # not judged: nothing to compare
    if band is None:
        return Verdict(NO_BAND, error, None, "no band for this engine, option set and dt")
    bound = bound_of(spec, comparison)
    run = band_run(record)
    tolerance, predicted = band.tolerance_for(run), band.prediction(run)

    def judged(verdict: str, why: str) -> Verdict:
        return Verdict(verdict, error, band, why, tolerance, predicted)

    if predicted is not None and not math.isfinite(predicted):
        return judged(FAIL, "the band's error model predicts nothing for this run")
    if error - (bound or 0.0) > tolerance:  # outside even if the reference is that far off
        return judged(FAIL, f"{error:.3g} > band {tolerance:.3g}")
    if tolerance == 0:  # a flag, or an error predicted exactly 0 (a conserved quantity)
        if error <= (bound or 0.0):
            return judged(PASS, f"{error:.3g}: exact, as predicted")
        return judged(FAIL, f"{error:.3g} where exactly 0 is predicted")
    if bound is None:
        return judged(COARSE, "the reference's bound was not stored")
    if bound * REFERENCE_MARGIN > tolerance:
        why = (
            f"the reference's bound {bound:.3g} is not {REFERENCE_MARGIN:g} times below the "
            f"band {tolerance:.3g}"
        )
        return judged(COARSE, why)
    if error > tolerance:
        return judged(FAIL, f"{error:.3g} > band {tolerance:.3g}")
    if predicted and error < predicted / PREDICTION_OFF:
        why = f"{error:.3g} is over {PREDICTION_OFF:g} times below the prediction {predicted:.3g}"
        return judged(OFF, why)
    if band.known_limit:  # as predicted, but the prediction is the engine's shortfall
        return judged(KNOWN_LIMIT, f"{error:.3g} <= band {tolerance:.3g}: {band.known_limit}")
    return judged(PASS, f"{error:.3g} <= band {tolerance:.3g}")


def worst(verdicts: list[str]) -> str | None:
    """The worst of ``verdicts`` in the order of :data:`VERDICTS`; None if empty."""
    return min(verdicts, key=VERDICTS.index, default=None)


def band_number(band: Band) -> int:
    """A band's number, B1 first: its place among every scenario's bands
    (:func:`~mechval.scenarios.bands.all_bands`)."""
    from mechval.scenarios.bands import all_bands

    return all_bands().index(band) + 1


def band_id(band: Band) -> str:
    """A band's id as the report and the suite print it: ``B<number>``."""
    return f"B{band_number(band)}"


def band_json(band: Band) -> dict:
    """A band as ``mechval list --format json`` prints it (no run: no tolerance yet)."""
    return {
        "id": band_id(band),
        "observable": band.observable,
        "engine": band.engine,
        "applies_to": band.scope,
        "model": band.model or None,
        "safety": band.safety,
        "reason": band.reason,
        "known_limit": band.known_limit or None,
        "claim": band.claim or None,
    }


def judged_json(judged: Verdict) -> dict:
    """A verdict as ``mechval run --format json`` prints it beside an observable: its
    ``verdict``, ``why`` and ``band`` (None, or the band with its tolerance and prediction
    for the record)."""
    band = None
    if judged.band is not None:
        band = {
            "id": band_id(judged.band),
            "tolerance": judged.tolerance,
            "predicted": judged.predicted,
            "model": judged.band.model or None,
            "reason": judged.band.reason,
            "known_limit": judged.band.known_limit or None,
        }
    return {"verdict": judged.verdict, "why": judged.why, "band": band}
