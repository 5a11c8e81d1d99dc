"""Accuracy of each engine on the pendulum, judged by the scenario's own band table.

Every band of ``Pendulum.bands`` is a prediction (the method's modified equation, RK4's
local error carried along the motion, the free bobs' relaxing rod): here each is run on the
report's cases it covers, shorter (5 s) and at the report's dt and one coarser, and must
pass, neither above its tolerance nor 100 times below its prediction. The tests hold no
tolerance of their own; they check the documented constants the models cite against the
engines, and the identities the models rest on.
"""

import math

import numpy as np
import pytest

from mechval.analytic import pendulum as exact
from mechval.runner import OK, execute, make_spec
from mechval.scenarios import SCENARIOS
from mechval.scenarios.pendulum import (
    PYMUNK_ERROR_BIAS,
    PendulumParams,
    bullet_correction_per_step,
)
from mechval.verdicts import PASS, verdict
from tests.conftest import require_pair

PENDULUM = SCENARIOS["pendulum"]
DURATION = 5.0
"""s: two periods of the swing, seven turns of the rotation: every observable is defined."""

PLAN = PENDULUM.report_plan()
CASES = [case for case in PLAN.cases if case.label.startswith(("oscillation", "rotation"))]
DTS = (PLAN.dt, 5 * PLAN.dt)


def _covers(band, params, dt) -> bool:
    return band.dt_min <= dt <= band.dt_max and all(
        low <= params[name] <= high for name, (low, high) in band.params.items()
    )


CHECKS = [
    pytest.param(
        number,
        case.params,
        dt,
        id=f"B{number}-{band.observable}-{band.engine}"
        f"{''.join('-' + str(v) for v in band.options.values())}-{case.label}-{dt:g}",
    )
    for number, band in enumerate(PENDULUM.bands)
    for case in CASES
    for dt in DTS
    if _covers(band, PENDULUM.make_params(case.params).as_dict(), dt)
]


_RUNS = {}


def run(engine, options, params, dt, keep=False):
    key = (engine, tuple(sorted(options.items())), tuple(sorted(params.items())), dt, keep)
    if key not in _RUNS:
        require_pair("pendulum", engine)
        spec = make_spec(
            "pendulum", engine, dt=dt, duration=DURATION, params=params, options=options
        )
        record = execute(spec, keep_trajectory=keep)
        assert record.status == OK, record.message
        _RUNS[key] = record
    return _RUNS[key]


@pytest.mark.parametrize(("number", "params", "dt"), CHECKS)
def test_every_band_holds_on_the_report_cases(number, params, dt):
    band = PENDULUM.bands[number]
    record = run(band.engine, dict(band.options), params, dt)
    judged = verdict(record, band.observable)
    assert judged.band is band, "the band table gives this record its band"
    assert judged.verdict == PASS, (
        f"{judged.why}: error {judged.error:.4g}, predicted {judged.predicted:.4g} ({band.model})"
    )


def test_every_band_is_checked_somewhere():
    checked = {number for number, _, _ in (c.values for c in CHECKS)}
    assert checked == set(range(len(PENDULUM.bands)))


def test_pymunk_error_bias_is_pymunks_default():
    # The pin joint's model cites Chipmunk's documented default, pow(1 - 0.1, 60); Chipmunk
    # forms it in single precision (1 - 0.1f is 0.9 to 1.5e-8), 1.6e-6 off the double: a
    # rate −ln b off by 2e-7, far below anything the model is used for.
    pymunk = pytest.importorskip("pymunk")
    space = pymunk.Space()
    joint = pymunk.PinJoint(space.static_body, pymunk.Body(1, 1), (0, 0), (0, 0))
    assert joint.error_bias == pytest.approx(PYMUNK_ERROR_BIAS, rel=1e-5, abs=0)


def test_bullet_correction_is_measured_below_erp():
    # The share of the stretch Bullet's point-to-point rows remove per step: positive and
    # below the ERP (0.2) a converged solve would remove; the claim
    # bullet-p2p-correction-below-erp states by how much.
    require_pair("pendulum", "bullet")
    for coordinates in ("maximal", "floating_base"):
        alpha = bullet_correction_per_step(coordinates, PendulumParams().p2p_inertia_ratio)
        assert 0 < alpha < 0.2, coordinates


def test_symplectic_euler_is_velocity_verlet_from_a_kicked_state():
    # The identity the symplectic-Euler models rest on (Hairer, Lubich & Wanner VI.3): the
    # positions of symplectic Euler from (θ0, 0) are velocity Verlet's from
    # (θ0, (h/2) θ̈(0)), exactly in exact arithmetic; here to the rounding of 2500 steps.
    theta0, dt = 1.0, 2e-3
    kick = -0.5 * dt * 9.81 * math.sin(theta0)
    euler = run("textbook", {"method": "symplectic_euler"}, {"theta0": theta0}, dt, keep=True)
    verlet = run(
        "textbook",
        {"method": "velocity_verlet"},
        {"theta0": theta0, "omega0": kick},
        dt,
        keep=True,
    )
    difference = np.max(np.abs(euler.trajectory["theta"] - verlet.trajectory["theta"]))
    assert difference < 1e-12


def test_mujoco_implicit_is_symplectic_euler_without_damping():
    # Without damping MuJoCo's implicit integrator takes Euler's step (the claims cover
    # MuJoCo's Euler and Bullet's multibody; the report does not run implicit).
    euler = run("mujoco", {"integrator": "Euler"}, {"theta0": 1.0}, 1e-3, keep=True)
    implicit = run("mujoco", {"integrator": "implicit"}, {"theta0": 1.0}, 1e-3, keep=True)
    difference = np.max(np.abs(euler.trajectory["theta"] - implicit.trajectory["theta"]))
    assert difference < 1e-12


def test_bullet_point_to_point_period_needs_the_compound_reference():
    # At dt = 0.1 ms the p2p period error falls well below the √(1+ρ) − 1 = 5e-4 shift of its
    # bob's inertia (ρ = 1e-3): against the compound reference it is under a tenth of that
    # shift, which a point-mass reference could not give.
    require_pair("pendulum", "bullet")
    spec = make_spec(
        "pendulum",
        "bullet",
        dt=1e-4,
        duration=5.0,
        params={"theta0": 1.0},
        options={"coordinates": "maximal"},
    )
    record = execute(spec)
    shift = math.sqrt(1 + record.model_info["inertia_ratio"]) - 1
    assert record.observables["period"].rel_error < shift / 10


def test_the_separatrix_has_no_phase_band_and_every_other_case_has_one():
    # The smallest error decides whether a separatrix run falls back or goes over: no model
    # says which, so no phase or tension band covers it; swings and rotations have them.
    separatrix = next(case for case in PLAN.cases if case.label.startswith("separatrix"))
    values = PENDULUM.make_params(separatrix.params).as_dict()
    for band in PENDULUM.bands:
        if band.observable in ("phase", "tension"):
            assert not _covers(band, values, PLAN.dt), band
    assert exact.classify(values["theta0"], values["omega0"], 1.0, 9.81).value == "separatrix"
