"""The torque-free body: measurement on exact samples, then each engine against the exact
motion at the report's cases (60 s at dt = 1 ms), judged by the scenario's bands where it
has one and by the physics asserted here.
"""

import numpy as np
import pytest

from mechval.analytic import top as exact
from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS, top
from mechval.scenarios.base import Trajectory
from mechval.verdicts import verdict

TOP = SCENARIOS["top"]
DT, DURATION = 1e-3, top.DURATION
CASES = {
    "intermediate": dict(top.NEAR_INTERMEDIATE.params),
    "largest": dict(top.NEAR_LARGEST.params),
    "smallest": dict(top.NEAR_SMALLEST.params),
}
OPTION_SETS = [
    pytest.param(engine, options, id=f"{engine}-{options}") for engine, options in top.OPTION_SETS
]


def _record(engine, params, options=None, dt=DT):
    spec = make_spec("top", engine, dt=dt, duration=DURATION, params=params, options=options)
    record = execute(spec, keep_trajectory=True)
    assert record.status == OK, record.message
    return record


def _exact_trajectory(params_values) -> Trajectory:
    """The exact body rates; L in the world frame is constant, I ω0."""
    params = TOP.make_params(params_values)
    times = DT * np.arange(round(DURATION / DT) + 1)
    rates = exact.body_rates(exact.free_top(params.moments, params.rates), times)
    momentum = np.tile(params.moments * params.rates, (len(times), 1))
    return Trajectory(times, np.column_stack([rates, momentum]), TOP.channel_names)


# --- (1) the observables of exact samples are exact -----------------------------------


@pytest.mark.parametrize("case", list(CASES))
def test_exact_samples_give_exact_observables(case):
    compared = TOP.compare(TOP.make_params(CASES[case]), _exact_trajectory(CASES[case]))
    # The period from Hermite-interpolated crossings of samples 1 ms apart: 1e-10 of T.
    assert compared["period"].rel_error < 1e-10
    # The drifts: scipy's ellipj at arguments up to λ · 60 s rounds to about 1e-13.
    for name in ("energy_drift", "momentum_drift", "momentum_direction"):
        assert compared[name].abs_error < 1e-12, (name, compared[name])


def test_report_cases_reference_values():
    """docs/physics.md §12's check values: T = 4 K(k²)/λ at the report's three cases."""
    periods = {
        case: TOP.reference(TOP.make_params(params), {}).period for case, params in CASES.items()
    }
    assert periods["intermediate"] == pytest.approx(22.99626294412251, rel=1e-12)
    assert periods["smallest"] == pytest.approx(10.988856416793944, rel=1e-12)


# --- (2) each engine, judged ----------------------------------------------------------


@pytest.mark.parametrize(("engine", "options"), OPTION_SETS)
@pytest.mark.parametrize("case", list(CASES))
def test_every_band_passes(engine, options, case):
    record = _record(engine, CASES[case], dict(options))
    for name in TOP.observable_names:
        judged = verdict(record, name)
        assert judged.verdict in ("pass", "no band"), (name, judged)


@pytest.mark.parametrize("case", list(CASES))
def test_first_order_errors_and_rk4(case):
    """The first-order option sets keep T to 1e-4 and L to 1 % over 60 s at 1 ms; RK4 is at
    its rounding (1e-12)."""
    for engine, options, _, _ in top.FIRST_ORDER:
        observed = _record(engine, CASES[case], dict(options)).observables
        assert 1e-7 < observed["period"].rel_error < 1e-4, (engine, options)
        assert 1e-4 < observed["momentum_drift"].abs_error < 1e-2, (engine, options)
    rk4 = _record("mujoco", CASES[case], {"integrator": "RK4"}).observables
    assert rk4["period"].rel_error < 1e-12
    assert rk4["momentum_drift"].abs_error < 1e-12


def test_mujoco_reads_body_rates():
    """MuJoCo's free-joint angular velocity is the body frame's: under RK4 the read rates
    follow the elliptic solution of Euler's body-frame equations to 1e-9."""
    record = _record("mujoco", CASES["intermediate"], {"integrator": "RK4"})
    params = TOP.make_params(CASES["intermediate"])
    times = record.trajectory.times
    rates = exact.body_rates(exact.free_top(params.moments, params.rates), times)
    measured = np.column_stack([record.trajectory[f"omega{i}"] for i in (1, 2, 3)])
    assert np.max(np.abs(measured - rates)) < 1e-9


def test_conditions_are_checked():
    with pytest.raises(ValueError, match="I3"):
        TOP.make_params({"I3": 3.5})
    with pytest.raises(ValueError, match="all be equal"):
        TOP.make_params({"I1": 2.0, "I2": 2.0, "I3": 2.0})
    with pytest.raises(ValueError, match="I1"):
        TOP.make_params({"I1": 0.0})
    with pytest.raises(ValueError, match="separatrix"):
        TOP.make_params({"omega1": 0.0, "omega3": 0.0})
