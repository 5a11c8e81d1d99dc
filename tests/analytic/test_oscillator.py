"""analytic/oscillator.py against mpmath, DOP853, quadrature and its own identities (§7)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import quad, solve_ivp

from mechval.analytic import oscillator as O

X0, V0 = 0.3, -0.7
F0, MASS, GAMMA = 1.3, 1.0, 0.4


def _dop853(
    omega,
    beta,
    x0,
    v0,
    times,
    *,
    force_per_mass=0.0,
    drive_frequency=0.0,
    phase=0.0,
    method="DOP853",
):
    """Independent route: the ODE of §7 integrated by DOP853 at rtol = atol = 1e-12."""
    solution = solve_ivp(
        lambda t, y: [
            y[1],
            -2 * beta * y[1]
            - omega**2 * y[0]
            + force_per_mass * np.cos(drive_frequency * t + phase),
        ],
        (0.0, times[-1]),
        [x0, v0],
        method=method,
        rtol=1e-12,
        atol=1e-12,
        t_eval=times,
    )
    assert solution.success
    return solution.y


# docs/physics.md §7's own check values (m = 1, ω = 2, β = 0.3, F0 = 1), with more digits from
# mpmath at mp.dps = 40: sqrt(4 - 2*mpf('0.3')**2), 1/(2*mpf('0.3')*sqrt(4 - mpf('0.3')**2)),
# 1/sqrt((4 - mpf('1.7')**2)**2 + 4*mpf('0.3')**2*mpf('1.7')**2).
def test_resonance_check_values():
    peak = O.resonance(2.0, 0.3, force_amplitude=1.0, mass=1.0)
    assert peak.exists
    assert_allclose(peak.frequency, 1.954482028569206363578801891050542, rtol=1e-15, atol=0)
    assert_allclose(peak.peak_amplitude, 0.8428695623736226987019608823326793, rtol=1e-15, atol=0)
    steady = O.steady_response(2.0, 0.3, 1.7, force_amplitude=1.0, mass=1.0)
    assert_allclose(steady.amplitude, 0.6633581268066594237768491691590479, rtol=1e-15, atol=0)
    # B at Ω_R is B_max: the two closed forms agree.
    at_peak = O.steady_response(2.0, 0.3, peak.frequency, force_amplitude=1.0, mass=1.0)
    assert_allclose(at_peak.amplitude, peak.peak_amplitude, rtol=1e-15, atol=0)


# Frozen with mpmath at mp.dps = 40 from the textbook forms of docs/physics.md §7 (not the
# module's transition-matrix form): underdamped e^{-bt}(x0 cos wt + (v0 + b x0) sin(wt)/w),
# w = sqrt(om^2 - b^2); overdamped A1 e^{-(b+k)t} + A2 e^{-(b-k)t} with A1, A2 fitted to
# (x0, v0); the float arguments converted exactly with mpf(). x0 = 0.3, v0 = -0.7.
FREE_MPMATH_CASES = [
    # ω_d = 6.3e-5: sin(ω_d t)/ω_d must not lose digits; x is near a zero crossing.
    pytest.param(
        2.0,
        2 * (1 - 1e-9),
        3.0,
        -2.230876876435329930023886774870269e-11,
        -2.478751849471082629762803612498655e-4,
        id="underdamped-1e-9-from-critical",
    ),
    # Inside the critical band: the critical formula stands in for the exact underdamped one.
    pytest.param(
        2.0,
        2 * (1 - 1e-14),
        3.0,
        -2.227717884619024629891207499848011e-16,
        -2.478752176663091286945575376572394e-4,
        id="critical-band",
    ),
    # κ = 6.3e-5 on the overdamped side: A1, A2 ~ 1/κ cancel in the textbook form.
    pytest.param(
        2.0,
        2 * (1 + 1e-9),
        3.0,
        2.230877163054194469603188876607273e-11,
        -2.478752503861675088226199746260900e-4,
        id="overdamped-1e-9-from-critical",
    ),
    # β = 1000 ω: slow rate 5e-4 (β − κ cancels unless formed as ω²/(β+κ)), fast mode e^{-4e6}.
    pytest.param(
        1.0,
        1000.0,
        2000.0,
        0.3 * 0.3678794411714538178414726624988801 + -0.7 * 1.839397665706800478319070780271089e-4,
        0.3 * -1.839397665706800478319070780271089e-4
        + -0.7 * -9.196990627782234149355533766620265e-8,
        id="heavily-overdamped",
    ),
]


@pytest.mark.parametrize(("omega", "beta", "t", "x_expected", "v_expected"), FREE_MPMATH_CASES)
def test_free_against_mpmath(omega, beta, t, x_expected, v_expected):
    state = O.free_response(t, omega, beta, X0, V0)
    # Scale of the motion is |x0| + |v0|/ω ~ 0.65: atol is rounding on that scale (the
    # critical band's documented bound is 3e-13 of it); rtol for the larger components.
    assert_allclose(state.x, x_expected, rtol=1e-12, atol=1e-15)
    assert_allclose(state.v, v_expected, rtol=1e-12, atol=1e-15)


def test_heavily_overdamped_columns_against_mpmath():
    # The two columns of the "heavily-overdamped" case separately, (x0, v0) = (1, 0) and
    # (0, 1), at mp.dps = 40 as above, so that neither is hidden by the other.
    assert_allclose(
        O.free_response(2000.0, 1.0, 1000.0, 1.0, 0.0),
        (0.3678794411714538178414726624988801, -1.839397665706800478319070780271089e-4),
        rtol=1e-13,
        atol=0,
    )
    assert_allclose(
        O.free_response(2000.0, 1.0, 1000.0, 0.0, 1.0),
        (1.839397665706800478319070780271089e-4, -9.196990627782234149355533766620265e-8),
        rtol=1e-13,
        atol=0,
    )


# Frozen with mpmath at mp.dps = 40: textbook x_p + free fit of x0 - x_p(0), v0 - v_p(0)
# (secular x_p = F t sin(om t + g)/(2 om) at the undamped resonance), x0 = 0.3, v0 = -0.7,
# F0/m = 1.3, γ = 0.4, ω = Ω = 2. 40 digits absorb the cancellation that double cannot.
FORCED_MPMATH_CASES = [
    # β = 1e-6 at Ω = ω: x_p and the transient are each 3.2e5 and cancel to 3.0.
    pytest.param(
        1e-6,
        10.0,
        2.994435513503678723588693400668510,
        -0.4278550137877647528966637306366051,
        id="resonance-beta-1e-6",
    ),
    # β = 0, Ω = ω exactly: the secular solution.
    pytest.param(
        0.0,
        7.5,
        0.2421933495851760176421274968153322,
        -4.309376336474090321392549965287508,
        id="undamped-resonance",
    ),
]


@pytest.mark.parametrize(("beta", "t", "x_expected", "v_expected"), FORCED_MPMATH_CASES)
def test_forced_against_mpmath(beta, t, x_expected, v_expected):
    motion = O.forced_response(
        t, 2.0, beta, X0, V0, drive_frequency=2.0, force_amplitude=F0, mass=MASS, drive_phase=GAMMA
    )
    assert_allclose(motion.x, x_expected, rtol=1e-13, atol=1e-14)
    assert_allclose(motion.v, v_expected, rtol=1e-13, atol=1e-14)


FREE_CASES = [
    pytest.param(2.0, 0.0, "underdamped", "DOP853", id="undamped"),
    pytest.param(2.0, 0.3, "underdamped", "DOP853", id="underdamped"),
    pytest.param(2.0, 2.0, "critical", "DOP853", id="critical"),
    pytest.param(2.0, 2.5, "overdamped", "DOP853", id="overdamped"),
    # Fast rate 17.8/s: DOP853 then steps at its stability limit, where its error estimate
    # fails: off by 1.6e-8 at rtol = atol = 1e-12 and still 6e-10 at 1e-13/1e-16 (the
    # closed form agrees with mpmath to 1e-16 at t = 2.6 and 5). Radau at 1e-12: 2e-14.
    pytest.param(2.0, 9.0, "overdamped", "Radau", id="strongly-overdamped"),
]


@pytest.mark.parametrize(("omega", "beta", "regime", "method"), FREE_CASES)
def test_free_against_dop853(omega, beta, regime, method):
    assert O.damping_regime(omega, beta) == regime
    times = np.linspace(0.0, 12.0, 121)
    state = O.free_response(times, omega, beta, X0, V0)
    x_ref, v_ref = _dop853(omega, beta, X0, V0, times, method=method)
    # DOP853 at 1e-12 accumulates up to ~3e-11 over 12 s; the band is set above that.
    assert_allclose(state.x, x_ref, rtol=0, atol=1e-10)
    assert_allclose(state.v, v_ref, rtol=0, atol=1e-10)


FORCED_CASES = [
    pytest.param(2.0, 0.3, 1.7, id="underdamped-off-resonance"),
    pytest.param(2.0, 0.3, 1.9544820285692064, id="underdamped-at-resonance"),
    pytest.param(2.0, 2.0, 1.0, id="critical"),
    pytest.param(2.0, 2.5, 3.0, id="overdamped"),
    pytest.param(2.0, 0.3, 0.0, id="constant-force"),
    pytest.param(2.0, 0.0, 1.3, id="undamped-below"),
    pytest.param(2.0, 0.0, 5.0, id="undamped-above"),
    pytest.param(2.0, 0.0, 2.0, id="undamped-secular"),
    pytest.param(2.0, 0.0, 2.0 * (1 + 1e-9), id="undamped-1e-9-detuned"),
    pytest.param(2.0, 1e-9, 2.0, id="resonance-beta-1e-9"),
]


@pytest.mark.parametrize(("omega", "beta", "drive_frequency"), FORCED_CASES)
def test_forced_against_dop853(omega, beta, drive_frequency):
    times = np.linspace(0.0, 15.0, 151)
    motion = O.forced_response(
        times,
        omega,
        beta,
        X0,
        V0,
        drive_frequency=drive_frequency,
        force_amplitude=F0,
        mass=MASS,
        drive_phase=GAMMA,
    )
    x_ref, v_ref = _dop853(
        omega,
        beta,
        X0,
        V0,
        times,
        force_per_mass=F0 / MASS,
        drive_frequency=drive_frequency,
        phase=GAMMA,
    )
    # The secular cases grow to |x| ~ 5: the band is DOP853's own drift over 15 s.
    assert_allclose(motion.x, x_ref, rtol=0, atol=5e-11)
    assert_allclose(motion.v, v_ref, rtol=0, atol=1e-10)


def test_secular_is_the_limit_of_detuned_drive():
    # Continuity through Ω = ω at β = 0: at Ω = ω(1 ± 1e-9) the solution differs from the
    # secular one by |∂x/∂Ω| ΔΩ <= (t²F0/(4mω)) · 2e-9 = 1.3e-7 at t = 20, nothing worse
    # (no 1/(ω − Ω) blow-up).
    times = np.linspace(0.0, 20.0, 201)
    kwargs = {"force_amplitude": F0, "mass": MASS, "drive_phase": GAMMA}
    secular = O.forced_response(times, 2.0, 0.0, X0, V0, drive_frequency=2.0, **kwargs)
    for detuning in (1 + 1e-9, 1 - 1e-9):
        near = O.forced_response(times, 2.0, 0.0, X0, V0, drive_frequency=2 * detuning, **kwargs)
        assert_allclose(near.x, secular.x, rtol=0, atol=2e-7)
    # The particular part at Ω = ω is the textbook secular term itself.
    assert_allclose(
        secular.x_particular,
        F0 / (2 * 2.0) * times * np.sin(2.0 * times + GAMMA),
        rtol=0,
        atol=1e-15,
    )


def test_transient_decays_to_steady_state():
    times = np.array([0.0, 60.0])
    motion = O.forced_response(
        times, 2.0, 0.3, 5.0, 3.0, drive_frequency=1.7, force_amplitude=F0, mass=MASS
    )
    # e^{-0.3·60} = 1.5e-8 of an initial transient of size ~6.
    assert abs(motion.x[1] - motion.x_particular[1]) < 1e-6
    assert abs(motion.x[0] - motion.x_particular[0]) > 1.0
    steady = O.steady_response(2.0, 0.3, 1.7, force_amplitude=F0, mass=MASS)
    assert_allclose(
        motion.x_particular[1],
        steady.amplitude * np.cos(1.7 * 60.0 - steady.phase_lag),
        rtol=1e-13,
        atol=1e-15,
    )


@pytest.mark.parametrize(
    ("omega", "beta", "expected"),
    [
        pytest.param(2.0, 0.0, "underdamped", id="undamped"),
        pytest.param(2.0, 2.0 * (1 - 1e-9), "underdamped", id="just-below"),
        pytest.param(2.0, 2.0 * (1 - 1e-14), "critical", id="band-below"),
        pytest.param(2.0, 2.0, "critical", id="exact"),
        pytest.param(2.0, 2.0 * (1 + 1e-14), "critical", id="band-above"),
        pytest.param(2.0, 2.0 * (1 + 1e-9), "overdamped", id="just-above"),
    ],
)
def test_damping_regime(omega, beta, expected):
    assert O.damping_regime(omega, beta) == expected


def test_steady_response_phase_and_shape():
    omegas = np.array([0.0, 1.0, 2.0, 3.0])
    steady = O.steady_response(2.0, 0.3, omegas, force_amplitude=1.0, mass=2.0)
    assert steady.amplitude.shape == (4,)
    assert_allclose(steady.amplitude[0], 1.0 / (2.0 * 4.0), rtol=1e-15, atol=0)  # F0/k
    assert_allclose(steady.phase_lag[[0, 2]], [0.0, np.pi / 2], rtol=0, atol=1e-15)
    undamped = O.steady_response(2.0, 0.0, [1.0, 3.0], force_amplitude=1.0, mass=1.0)
    assert_allclose(undamped.phase_lag, [0.0, np.pi], rtol=0, atol=0)


@pytest.mark.parametrize(
    ("omega", "beta"),
    [
        pytest.param(2.0, np.sqrt(2.0), id="boundary"),
        pytest.param(2.0, 1.5, id="beyond"),
        pytest.param(2.0, 3.0, id="overdamped"),
    ],
)
def test_no_resonance(omega, beta):
    result = O.resonance(omega, beta, force_amplitude=1.0, mass=1.0)
    assert not result.exists
    assert result.frequency == 0.0
    assert_allclose(result.peak_amplitude, 1.0 / omega**2, rtol=1e-15, atol=0)
    grid = np.linspace(0.0, 3 * omega, 3001)
    amplitude = O.steady_response(omega, beta, grid, force_amplitude=1.0, mass=1.0).amplitude
    assert np.all(np.diff(amplitude) <= 0)


def test_resonance_continuous_at_the_edge():
    # Just inside ω² > 2β²: Ω_R → 0 and B_max → F0/(mω²), the value reported beyond it.
    inside = O.resonance(2.0, np.sqrt(2.0) * (1 - 1e-12), force_amplitude=1.0, mass=1.0)
    assert inside.exists
    assert_allclose(inside.peak_amplitude, 0.25, rtol=1e-11, atol=0)
    assert O.resonance(2.0, 0.0, force_amplitude=1.0, mass=1.0) == (True, 2.0, np.inf)


@settings(max_examples=40, deadline=None)
@given(
    omega=st.floats(0.1, 10.0),
    damping_fraction=st.floats(0.01, 0.7),
    force=st.floats(-5.0, 5.0).filter(lambda f: abs(f) > 1e-3),
)
def test_resonance_peak_is_the_grid_maximum(omega, damping_fraction, force):
    beta = damping_fraction * omega  # < ω/√2: resonance exists
    result = O.resonance(omega, beta, force_amplitude=force, mass=1.5)
    grid = np.linspace(0.0, 2.5 * omega, 20001)
    amplitude = O.steady_response(omega, beta, grid, force_amplitude=force, mass=1.5).amplitude
    assert np.all(amplitude <= result.peak_amplitude * (1 + 1e-14))
    best = grid[np.argmax(amplitude)]
    step = 2.5 * omega / 20000
    assert abs(best - result.frequency) <= step
    # B is unimodal, so the nearest grid point (within step/2 of Ω_R) beats B(Ω_R ± step).
    either_side = O.steady_response(
        omega, beta, result.frequency + np.array([-step, step]), force_amplitude=force, mass=1.5
    ).amplitude
    assert amplitude.max() >= either_side.min()


@settings(max_examples=30, deadline=None)
@given(
    omega=st.floats(0.2, 5.0),
    x0=st.floats(-2.0, 2.0),
    v0=st.floats(-2.0, 2.0),
    mass=st.floats(0.1, 10.0),
)
def test_undamped_energy_is_conserved(omega, x0, v0, mass):
    times = np.linspace(0.0, 30.0, 301)
    state = O.free_response(times, omega, 0.0, x0, v0)
    energy = O.energy(state.x, state.v, mass=mass, omega=omega)
    initial = O.energy(x0, v0, mass=mass, omega=omega)
    assert_allclose(energy, initial, rtol=1e-12, atol=1e-300)


@settings(max_examples=30, deadline=None)
@given(
    omega=st.floats(0.5, 3.0),
    beta_ratio=st.sampled_from([0.2, 1.0, 1.7]),
    force=st.floats(-2.0, 2.0),
    drive_frequency=st.floats(0.0, 4.0),
    t=st.floats(0.1, 8.0),
)
def test_power_balance(omega, beta_ratio, force, drive_frequency, t):
    # dE/dt = −αẋ² + F ẋ, α = 2mβ, checked with a central difference of the closed-form E
    # (h = 1e-5: truncation ~h² E''' ~ 1e-10, rounding ~1e-16/h ~ 1e-11).
    beta, mass, h = beta_ratio * omega, 1.7, 1e-5
    kwargs = {"drive_frequency": drive_frequency, "force_amplitude": force, "mass": mass}
    motion = O.forced_response(np.array([t - h, t, t + h]), omega, beta, X0, V0, **kwargs)
    energy = O.energy(motion.x, motion.v, mass=mass, omega=omega)
    rate = (energy[2] - energy[0]) / (2 * h)
    v = motion.v[1]
    expected = -2 * mass * beta * v**2 + force * np.cos(drive_frequency * t) * v
    assert_allclose(rate, expected, rtol=1e-7, atol=1e-8)


def test_energy_balance_forced():
    times = np.linspace(0.0, 20.0, 41)
    balance = O.energy_balance(
        times,
        2.0,
        0.3,
        X0,
        V0,
        mass=2.0,
        drive_frequency=1.7,
        force_amplitude=F0,
        drive_phase=GAMMA,
    )
    # Closed-form E against two independent quadratures of the closed-form ẋ.
    assert_allclose(
        balance.energy - balance.energy[0], balance.work - balance.dissipated, rtol=0, atol=1e-12
    )
    assert np.all(np.diff(balance.dissipated) >= 0)


@pytest.mark.parametrize(
    "beta",
    [pytest.param(0.3, id="under"), pytest.param(2.0, id="critical"), pytest.param(3.0, id="over")],
)
def test_dissipated_energy_against_quad(beta):
    # Free motion: the module's closed form E(0) − E(t) against quad of α ẋ².
    mass, t_end = 1.5, 4.0
    balance = O.energy_balance(t_end, 2.0, beta, X0, V0, mass=mass)

    def power(s):
        return 2 * mass * beta * O.free_response(s, 2.0, beta, X0, V0).v ** 2

    expected = quad(power, 0.0, t_end, epsabs=1e-15, epsrel=1e-13, limit=200)[0]
    assert_allclose(balance.dissipated, expected, rtol=1e-12, atol=1e-15)
    assert balance.work == 0.0


BAD_INPUTS = [
    pytest.param(lambda: O.free_response(1.0, 0.0, 0.1, X0, V0), "omega", id="omega-zero"),
    pytest.param(lambda: O.free_response(1.0, np.nan, 0.1, X0, V0), "omega", id="omega-nan"),
    pytest.param(lambda: O.free_response(1.0, [1.0, 2.0], 0.1, X0, V0), "omega", id="omega-array"),
    pytest.param(lambda: O.free_response(1.0, 2.0, -0.1, X0, V0), "beta", id="beta-negative"),
    pytest.param(lambda: O.free_response(-1.0, 2.0, 0.1, X0, V0), "t", id="t-negative"),
    pytest.param(lambda: O.free_response(1.0, 2.0, 0.1, np.inf, V0), "x0", id="x0-inf"),
    pytest.param(lambda: O.free_response(1.0, 2.0, 0.1, X0, np.nan), "v0", id="v0-nan"),
    pytest.param(lambda: O.damping_regime(-2.0, 0.1), "omega", id="regime-omega"),
    pytest.param(
        lambda: O.steady_response(2.0, 0.0, 2.0, force_amplitude=1.0, mass=1.0),
        "drive_frequency",
        id="undamped-resonance-steady",
    ),
    pytest.param(
        lambda: O.steady_response(2.0, 0.1, -1.0, force_amplitude=1.0, mass=1.0),
        "drive_frequency",
        id="drive-negative",
    ),
    pytest.param(
        lambda: O.steady_response(2.0, 0.1, 1.0, force_amplitude=1.0, mass=0.0), "mass", id="mass"
    ),
    pytest.param(
        lambda: O.resonance(2.0, 0.1, force_amplitude=np.nan, mass=1.0),
        "force_amplitude",
        id="force-nan",
    ),
    pytest.param(
        lambda: O.forced_response(
            1.0,
            2.0,
            0.1,
            X0,
            V0,
            drive_frequency=1.0,
            force_amplitude=1.0,
            mass=1.0,
            drive_phase=np.inf,
        ),
        "drive_phase",
        id="phase-inf",
    ),
    pytest.param(lambda: O.energy(1.0, 1.0, mass=-1.0, omega=1.0), "mass", id="energy-mass"),
    pytest.param(lambda: O.energy(np.nan, 1.0, mass=1.0, omega=1.0), "x", id="energy-x"),
    pytest.param(lambda: O.energy_balance(-1.0, 2.0, 0.1, X0, V0, mass=1.0), "t", id="balance-t"),
]


@pytest.mark.parametrize(("call", "name"), BAD_INPUTS)
def test_bad_inputs(call, name):
    with pytest.raises(ValueError, match=name):
        call()


# --- one-step maps: a linear integrator's own motion, in closed form ------------------

H, OM, BE, DRIVE = 2e-3, 10.0, 1.0, 9.9  # the report's oscillator (ζ = 0.1) near Ω_R


def _iterate(step_map, samples, initial, force, drive):
    """The recurrence s_{k+1} = M s_k + Re(g F0 e^{iΩ t_k}), stepped plainly."""
    states, state = np.empty((samples, len(initial))), np.array(initial, dtype=float)
    for k in range(samples):
        states[k] = state
        state = (
            step_map.transition @ state + (step_map.kick * force * np.exp(1j * drive * k * H)).real
        )
    return states


@pytest.mark.parametrize("method", O.STEP_METHODS)
@pytest.mark.parametrize("force", [0.0, 10.0], ids=["free", "driven"])
def test_discrete_motion_is_the_recurrence_stepped(method, force):
    step_map = O.step_map(method, H, OM, BE, mass=1.0, drive_frequency=DRIVE)
    initial = O.map_initial_state(method, 0.3, -0.7, OM, BE, mass=1.0, force_amplitude=force)
    closed = O.discrete_motion(
        step_map, 3000, initial, force_amplitude=force, drive_frequency=DRIVE
    )
    stepped = _iterate(step_map, 3000, initial, force, DRIVE)
    # The stepped recurrence accumulates a rounding a step (3000 steps: ~1e-13 of |s|).
    assert_allclose(closed, stepped, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(stepped))))


@pytest.mark.parametrize("method", O.STEP_METHODS)
def test_discrete_steady_state_is_invariant_under_the_map(method):
    step_map = O.step_map(method, H, OM, BE, mass=1.0, drive_frequency=DRIVE)
    steady = O.discrete_steady(step_map, force_amplitude=10.0, drive_frequency=DRIVE)
    # Started on Re S, the recurrence stays on Re(S e^{iΩ t_k}): no transient at all.
    stepped = _iterate(step_map, 500, steady.state.real, 10.0, DRIVE)
    expected = (np.exp(1j * DRIVE * H * np.arange(500))[:, None] * steady.state).real
    assert_allclose(stepped, expected, rtol=0, atol=1e-13 * np.max(np.abs(expected)))
    assert steady.amplitude == pytest.approx(abs(steady.state[0]), rel=1e-15)


@pytest.mark.parametrize("method", O.STEP_METHODS)
def test_discrete_free_is_the_eigenvalue_pair_of_the_transition(method):
    step_map = O.step_map(method, H, OM, BE, mass=1.0)
    free = O.discrete_free(step_map)
    (pair,) = [lam for lam in np.linalg.eigvals(step_map.transition) if lam.imag > 0]
    assert free.frequency == pytest.approx(np.angle(pair) / H, rel=1e-13)
    # −ln|λ| from λ itself loses ~ε/(βh) of its digits, hence the looser bound here.
    assert free.decay_rate == pytest.approx(-np.log(abs(pair)) / H, rel=1e-12)


@pytest.mark.parametrize(
    ("method", "decay"),
    [
        # det M in closed form: 1 − 2βh (the damper explicit), 1/(1 + 2βh) (implicit),
        # e^{−2βh} (the damper's exact decay): |λ|² = det M for the complex pair.
        ("symplectic_euler", -np.log1p(-2 * BE * H) / (2 * H)),
        ("implicit_damper_euler", np.log1p(2 * BE * H) / (2 * H)),
        ("exact_damper_move_first", BE),
    ],
)
def test_discrete_decay_rate_keeps_its_digits(method, decay):
    free = O.discrete_free(O.step_map(method, H, OM, BE, mass=1.0))
    assert free.decay_rate == pytest.approx(decay, rel=1e-14)


@pytest.mark.parametrize(
    ("method", "order"),
    [
        ("explicit_euler", 1),
        ("symplectic_euler", 1),
        ("implicit_damper_euler", 1),
        ("exact_damper_move_first", 1),
        ("velocity_verlet", 2),
        ("rk4", 4),
        ("rk4_held_drive", 4),
    ],
)
def test_each_map_converges_to_the_exact_motion_at_its_order(method, order):
    omega_d = np.sqrt(OM**2 - BE**2)

    def errors(h):
        free = O.discrete_free(O.step_map(method, h, OM, BE, mass=1.0))
        return abs(free.frequency / omega_d - 1), abs(free.decay_rate / BE - 1)

    coarse, fine = errors(2e-3), errors(1e-3)
    for big, small in zip(coarse, fine, strict=True):
        if big > 1e-13:  # the exact damper's decay rate has no error to converge
            assert np.log2(big / small) == pytest.approx(order, abs=0.2)


def test_step_map_refuses_an_unknown_method_and_a_map_that_does_not_oscillate():
    with pytest.raises(ValueError, match="method must be one of"):
        O.step_map("leapfrog", H, OM, BE, mass=1.0)
    with pytest.raises(ValueError, match="oscillating"):
        O.discrete_free(O.step_map("symplectic_euler", H, OM, 3 * OM, mass=1.0))
    with pytest.raises(ValueError, match="step"):
        O.step_map("rk4", 0.0, OM, BE, mass=1.0)
