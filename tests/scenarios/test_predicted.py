"""scenarios/predicted.py: an error model's samples read by the observables' estimators."""

import math

import numpy as np
import pytest

from mechval.scenarios import SCENARIOS, predicted
from mechval.scenarios.bands import BandRun
from mechval.scenarios.base import Kind
from mechval.scenarios.pendulum import PendulumParams, _exact_samples

PENDULUM = SCENARIOS["pendulum"]


def test_run_times_are_the_runners_rows():
    times = predicted.run_times(0.01, 1.0)
    assert len(times) == 101 and times[0] == 0.0 and times[-1] == pytest.approx(1.0)
    assert len(predicted.run_times(0.5, 0.1)) == 2  # at least one step


def test_step_rounding_is_eps_root_n():
    times = predicted.run_times(0.01, 1.0)
    assert predicted.step_rounding(times) == np.finfo(float).eps * 10.0


@pytest.mark.parametrize(
    ("kind", "a", "b", "expected"),
    [
        (Kind.RELATIVE, 5.0, 4.0, 0.25),  # relative to the reference, 4
        (Kind.ANGLE, 4.0, -2.0, 2 * math.pi - 6.0),  # 6 rad apart: wrapped to [0, π]
        (Kind.DEVIATION, 4.0, -2.0, 6.0),
    ],
)
def test_difference_reads_on_the_kinds_scale(kind, a, b, expected):
    assert predicted.difference(kind, a, b, 4.0) == pytest.approx(expected)


def _exact(params, dt=0.01, duration=5.0):
    return _exact_samples(params, 0.0, predicted.run_times(dt, duration), free_bob=True)


def test_a_model_that_is_the_exact_motion_predicts_the_estimators_own_error():
    """Read beside itself, the exact motion's predicted error is each estimator's error on
    exact samples (the floor), plus the steps' rounding at the observable's scale."""
    params = PendulumParams(theta0=1.0)
    exact = _exact(params)
    floors = predicted.read_errors(PENDULUM, params, exact, exact, lambda name: 0.0)
    readings = PENDULUM.compare(params, exact)
    assert set(floors) == {name for name, c in readings.items() if c.measured is not None}
    for spec in PENDULUM.observables:
        if spec.name in floors:
            c = readings[spec.name]
            assert floors[spec.name] == predicted.difference(
                spec.kind, c.measured, c.reference, c.reference
            )
    rounded = predicted.read_errors(PENDULUM, params, exact, exact, lambda name: 2.0)
    rounding = predicted.step_rounding(exact.times)
    for name, floor in floors.items():
        assert rounded[name] == pytest.approx(floor + 2.0 * rounding, rel=1e-12, abs=1e-300)


def test_a_model_off_the_motion_predicts_the_difference_of_the_readings():
    params = PendulumParams(theta0=1.0)
    exact = _exact(params)
    late = _exact(params)
    late.values[:, 0] += 1e-3  # θ a milliradian ahead at every sample
    errors = predicted.read_errors(PENDULUM, params, late, exact, lambda name: 0.0)
    floors = predicted.read_errors(PENDULUM, params, exact, exact, lambda name: 0.0)
    assert errors["phase"] - floors["phase"] == pytest.approx(1e-3, rel=1e-6)


def test_error_models_name_their_band_and_say_inf_where_they_have_none():
    calls = []

    def errors(model, values, dt, duration, rho):
        calls.append((model, values, dt, duration, rho))
        return {"period": 1e-6}

    models = predicted.ErrorModels("pendulum", errors, {"m": "a model"}, 0.02)
    params = PendulumParams()
    run = BandRun(params, 0.01, 5.0, {}, {"inertia_ratio": 1e-3})
    assert models.predicted("m", "period", run) == 1e-6
    assert models.predicted("m", "phase", run) == math.inf
    assert calls[0] == ("m", tuple(sorted(params.as_dict().items())), 0.01, 5.0, 1e-3)
    band = models.band("period", "textbook", {}, "m", "why", "some-claim")
    assert (band.scenario, band.observable, band.engine, band.dt_max) == (
        "pendulum",
        "period",
        "textbook",
        0.02,
    )
    assert band.model.startswith("a model; read by this observable's estimator")
    assert band.predicted(run) == 1e-6 and band.safety == 2.0 and dict(band.params) == {}
