"""The lesson on integrator error: its facts, its pages, and its notebook in a real kernel.

Each caption of mechval.teach states what its figure shows; the facts it states are
asserted here from the same studies (real pendulum runs), each band beside its reason.
"""

from pathlib import Path

import nbclient
import nbformat
import numpy as np
import pytest

from mechval import teach
from mechval.cli import main
from mechval.report.render import MARKER

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "integrator_error.ipynb"


@pytest.fixture(scope="module")
def studies():
    """Every part's study, computed once (about 3 s)."""
    return {part.study.__name__: part.study() for part in teach.PARTS}


# --- 1. orders ------------------------------------------------------------------------------

# The band: observed orders within 0.1 of the textbook's. Measured: local 1.99,
# 2.01, 2.98, 5.01; global (t = 8 s) 1.06, 1.00, 2.00, 3.99.
ORDER_BAND = 0.1


@pytest.mark.parametrize("method", teach.METHODS)
def test_global_orders_are_1_1_2_4(studies, method):
    order = studies["order_study"].global_orders[method]
    assert abs(order - teach.TEXTBOOK_ORDER[method]) < ORDER_BAND


@pytest.mark.parametrize("method", teach.METHODS)
def test_local_error_is_one_order_higher(studies, method):
    order = studies["order_study"].local_orders[method]
    assert abs(order - (teach.TEXTBOOK_ORDER[method] + 1)) < ORDER_BAND


@pytest.mark.parametrize("method, order", [("velocity_verlet", 4), ("rk4", 6)])
def test_first_step_from_rest_is_one_order_better(method, order):
    """Why order_study starts its single step away from rest: at θ̇ = 0 the leading local
    error term of Verlet and RK4 vanishes (measured slopes 4.00 and 6.00)."""
    records = [teach.textbook(method, dt, dt, 1.0) for dt in (0.2, 0.1, 0.05, 0.025)]
    (fit,) = [fit for fit in teach.fit_orders(records) if fit.observable == "phase"]
    assert abs(fit.order - order) < ORDER_BAND


def test_only_points_below_the_floor_are_left_out(studies):
    study = studies["order_study"]
    for method in teach.METHODS:
        errors, used = study.global_errors[method], study.global_fitted[method]
        assert np.all(errors[used] > study.floor) and np.all(errors[~used] <= study.floor)
    # RK4 at the smallest h is the one point under the floor (measured 1.6e-12 < 5e-12),
    # which the caption's "hollow points" refers to.
    assert (~study.global_fitted["rk4"]).sum() == 1


def test_explicit_and_symplectic_euler_err_equally_and_oppositely_in_one_step(studies):
    """Why their local-error lines coincide: θ₁ − θ(h) is +(h²/2) sin θ for explicit Euler
    and −(h²/2) sin θ for symplectic Euler at leading order (measured ratio −0.9962 at
    h = 0.025, each within 0.2 % of ±(h²/2) sin 2); the O(h³) rest bends it by about h."""
    study = studies["order_study"]
    signed = study.local_signed
    ratio = signed["explicit_euler"] / signed["symplectic_euler"]
    assert np.all(ratio < 0) and abs(ratio[-1] + 1) < 0.01
    half = 0.5 * np.array(study.local_dts) ** 2 * np.sin(study.local_start[0])
    np.testing.assert_allclose(signed["explicit_euler"][-1] / half[-1], 1, atol=0.01)
    np.testing.assert_allclose(signed["symplectic_euler"][-1] / half[-1], -1, atol=0.01)


def test_work_precision_rk4_is_cheapest_for_a_small_error(studies):
    study = studies["order_study"]
    costs = {m: teach.cost_of(study, m) for m in teach.METHODS}
    # Measured evaluations for 1e-6 rad at t = 8 s: explicit Euler 1.5e7, symplectic Euler
    # 3.5e6, Verlet 4e3, RK4 4.5e2: the order decides, four evaluations a step or not.
    assert costs["rk4"] < costs["velocity_verlet"] < costs["symplectic_euler"]
    assert costs["symplectic_euler"] < costs["explicit_euler"]
    steps = teach.evaluations(study, "explicit_euler")
    np.testing.assert_array_equal(teach.evaluations(study, "rk4"), 4 * steps)


# --- 2. energy --------------------------------------------------------------------------------


def test_explicit_euler_gains_energy_every_swing(studies):
    swings = studies["energy_study"].explicit_cycle_energy
    assert len(swings) >= 5  # measured 6 whole swings in the 8 periods at h = 0.02 s
    assert np.all(np.diff(swings) > 0)


def test_symplectic_euler_oscillates_without_drift(studies):
    study = studies["energy_study"]
    swings = study.symplectic_cycle_energy
    # Measured: the means of its 7 whole swings lie within 5.9e-11 of each other while E
    # itself ranges over 8.7e-3: no drift. Twice the measured spread as band.
    assert len(swings) >= 5
    assert np.ptp(swings) < 1.2e-10


def test_modified_energy_is_flat_where_energy_oscillates(studies):
    study = studies["energy_study"]
    ratio = np.ptp(study.symplectic_energy) / np.ptp(study.symplectic_modified)
    assert ratio > 10  # the "at least 10x"; measured 1230 at h = 0.02 s
    # Slopes 1 and 2 of the ranges against h: measured 1.00 and 2.00; the order band.
    assert abs(study.energy_slope - 1) < ORDER_BAND
    assert abs(study.modified_slope - 2) < ORDER_BAND


@pytest.mark.parametrize("start", [(2.0, 0.5), (0.5, -1.0), (1.0, 1.0)], ids=str)
def test_modified_energy_changes_by_h_cubed_per_step(start):
    """The derivation of H₁ = −(1/2) p sin q, checked numerically: over one step of
    symplectic Euler H changes by O(h²), H̃ = H − (h/2) p sin q by O(h³), and the other
    sign, H + (h/2) p sin q, by O(h²) again."""
    steps = (0.02, 0.01, 0.005, 0.0025)
    changes = {"H": [], "H~": [], "wrong sign": []}
    for h in steps:
        one = teach.textbook("symplectic_euler", h, h, *start).trajectory
        q, p = one["theta"], one["theta_dot"]
        changes["H"].append(abs(np.diff(teach.energy(q, p))[0]))
        changes["H~"].append(abs(np.diff(teach.modified_energy(q, p, h))[0]))
        changes["wrong sign"].append(abs(np.diff(teach.modified_energy(q, p, -h))[0]))
    slopes = {name: teach.fitted_slope(steps, values) for name, values in changes.items()}
    # The higher terms bend the slopes by up to 0.057 at these steps (measured: H 2.00, 2.01,
    # 2.05; H̃ 2.95, 3.00, 2.98; wrong sign 2.00, 2.01, 2.06); 0.12 is twice that and still
    # tells 2 from 3.
    assert slopes["H"] == pytest.approx(2, abs=0.12)
    assert slopes["H~"] == pytest.approx(3, abs=0.12)
    assert slopes["wrong sign"] == pytest.approx(2, abs=0.12)


# --- long-time behaviour and stability (the oscillator) ---------------------------------------


def test_long_time_explicit_euler_escapes(studies):
    study = studies["long_time_study"]
    # E = E0 (1 + h²)ⁿ passes 1e6 E0 after ln(1e6)/ln(1 + h²) = 566 steps: period 15.
    assert study.escaped_at["explicit_euler"] == 15
    assert study.escaped_at["rk4"] is None


@pytest.mark.parametrize("method", ["symplectic_euler", "velocity_verlet"])
def test_long_time_symplectic_methods_stay_bounded(studies, method):
    worst = studies["long_time_study"].worst[method]
    tenth = len(worst) // 10
    assert len(worst) == 10_000
    # Measured: the largest error of the last 1000 periods equals the first 1000's to 1e-3
    # (symplectic Euler 0.0852 both, Verlet 0.00617 both): no growth over 10⁴ periods.
    assert worst[-tenth:].max() == pytest.approx(worst[:tenth].max(), rel=1e-3)


def test_long_time_rk4_drifts_in_proportion_to_time(studies):
    study = studies["long_time_study"]
    worst = study.worst["rk4"]
    # 1 − (det M)ⁿ ≈ n |det M − 1| while small: 10 times later, about 10 times larger
    # (measured 9.64: the drift is 8 % by the end, so the line bends a little).
    assert 9 < worst[-1] / worst[999] < 10.5
    assert study.final["rk4"] == pytest.approx(study.predicted_final["rk4"], rel=1e-9)
    assert study.final["rk4"] < 0.95  # measured 0.9202: a drift the figure shows


def test_global_error_grows_linearly_for_verlet_quadratically_for_rk4(studies):
    study = studies["growth_study"]
    # Fitted from period 50 to 200: measured 1.00 and 2.14 (RK4's constant h⁴ period error
    # still adds a linear part); the order band for Verlet, 0.25 for RK4 still tells 2 from 1.
    assert abs(study.slopes["velocity_verlet"] - 1) < ORDER_BAND
    assert abs(study.slopes["rk4"] - 2) < 0.25
    # The cause the caption names: Verlet's mean energy does not drift (measured 4.9e-6 against
    # an oscillation of 1.1e-3 within a period), RK4's drifts by 184 times its oscillation.
    drift, spread = study.energy_drift, study.energy_range
    assert abs(drift["velocity_verlet"]) < 0.01 * spread["velocity_verlet"]
    assert drift["rk4"] < 0 and abs(drift["rk4"]) > 50 * spread["rk4"]


def test_stability_limits_are_2_2_and_2_root_2(studies):
    limits = studies["stability_study"].limits
    assert limits["explicit_euler"] is None
    assert limits["symplectic_euler"] == pytest.approx(2, abs=1e-7)
    assert limits["velocity_verlet"] == pytest.approx(2, abs=1e-7)
    assert limits["rk4"] == pytest.approx(2 * np.sqrt(2), abs=1e-9)


@pytest.mark.parametrize("method", ["symplectic_euler", "velocity_verlet", "rk4"])
def test_inside_the_limit_bounded_outside_growing(studies, method):
    study = studies["stability_study"]
    amplitude = study.amplitudes[method]
    # Inside: bounded (measured at most 7.07, symplectic Euler's distorted ellipse); outside:
    # grown by the spectral radius ≥ 1.15 a step over 60 steps (measured ≥ 4.5e3).
    assert amplitude[:, 0].max() < 10 and study.growth[method][0] <= 1 + 1e-12
    assert amplitude[-1, 1] > 1e3 and study.growth[method][1] > 1.1


# --- 3. phase portrait ------------------------------------------------------------------------


def test_explicit_euler_spirals_out_to_the_separatrix(studies):
    study = studies["portrait_study"]
    assert study.crossed_at["explicit_euler"] is not None
    q, _ = study.orbits["explicit_euler"]
    energy = study.energies["explicit_euler"]
    ups = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0)) + 1
    passes = np.concatenate([[energy[0]], energy[ups]])
    assert len(passes) >= 3 and np.all(np.diff(passes) > 0)  # measured −0.362, 0.156, 1.035


def test_the_other_methods_stay_on_a_closed_curve(studies):
    study = studies["portrait_study"]
    for method in ("symplectic_euler", "velocity_verlet", "rk4"):
        assert study.crossed_at[method] is None
        assert len(study.swing_energies[method]) >= 10  # measured 11 whole swings
    drift = {m: abs(np.ptp(study.swing_energies[m])) for m in study.swing_energies}
    # Measured spreads of the swing means: symplectic Euler 5.9e-7, Verlet 1.2e-8 (no drift,
    # twice as bands); RK4 3.0e-5, falling every swing: the drift the caption names.
    assert drift["symplectic_euler"] < 1.2e-6
    assert drift["velocity_verlet"] < 2.4e-8
    assert np.all(np.diff(study.swing_energies["rk4"]) < 0)


def test_separatrix_is_the_exact_energy_one_curve(studies):
    q, p = studies["portrait_study"].separatrix
    # H = 1 to rounding (measured 4.4e-16), and it reaches to within 1e-4 rad of ±π.
    np.testing.assert_allclose(teach.energy(q, p), 1.0, rtol=0, atol=1e-15)
    assert q.min() < -np.pi + 1e-4 and q.max() > np.pi - 1e-4


# --- 4. period against amplitude --------------------------------------------------------------


def test_small_swings_match_the_harmonic_period_error(studies):
    study = studies["period_study"]
    # At θ0 = 0.1 the pendulum is nearly harmonic: measured 1.45% (symplectic Euler) and
    # 0.07% (Verlet) from h/arccos(1 − h²/2) − 1, bands twice that. Both negative: fast.
    se, vv = study.errors["symplectic_euler"][0], study.errors["velocity_verlet"][0]
    assert se == pytest.approx(study.harmonic_error, rel=0.03)
    assert vv == pytest.approx(study.harmonic_error, rel=0.0015)
    assert se < 0 and vv < 0


@pytest.mark.parametrize(
    "method, between", [("symplectic_euler", (1.5, 2.0)), ("velocity_verlet", (2.5, 2.8)),
                        ("rk4", (2.0, 2.5))],
)  # fmt: skip
def test_signed_period_error_changes_sign_once(studies, method, between):
    """The sign changes the caption names and the signed panel shows (measured between the
    amplitudes given)."""
    study = studies["period_study"]
    signs = np.sign(study.errors[method])
    (flip,) = np.flatnonzero(signs[:-1] != signs[1:])
    assert tuple(study.amplitudes[flip : flip + 2]) == between


def test_rk4_period_error_grows_towards_the_top(studies):
    errors = np.abs(studies["period_study"].errors["rk4"])
    assert errors[-1] > 50 * errors[0]  # measured 103x from θ0 = 0.1 to 3.1; half of it


def test_explicit_euler_goes_over_the_top_only_at_large_amplitudes(studies):
    study = studies["period_study"]
    over = study.went_over["explicit_euler"]
    assert over[-1] and not over[0]
    assert np.all(np.diff(over.astype(int)) >= 0)  # once over at one amplitude, above it too
    for method in ("symplectic_euler", "velocity_verlet", "rk4"):
        assert not study.went_over[method].any()


# --- 5. engines -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "label, method", [(teach.MUJOCO_EULER, "symplectic_euler"), (teach.BULLET, "symplectic_euler"),
                      (teach.MUJOCO_RK4, "rk4")],
)  # fmt: skip
def test_engine_sits_on_its_textbook_method(studies, label, method):
    study = studies["engine_study"]
    row = study.differences[label]
    assert min(row, key=row.get) == method
    # Measured 1.8e-14 (Euler, Bullet) and 1.9e-14 (RK4) over 20 s: the inertia floor's
    # phase; twice as band. The next method is 6.5e-5 rad away or more.
    assert row[method] < 4e-14
    assert sorted(row.values())[1] > 1e-5
    # On the compound pendulum l(1 + ρ): bit for bit at first (measured 461, 461 and 143
    # samples), then within 8 ulps of 1 (measured 7.5, 8.0, 6.5); 16 as band.
    compound = study.compound_differences[label]
    assert teach.identical_steps(compound) > 50
    assert compound.max() <= 16 * np.spacing(1.0)


def test_pymunk_is_none_of_the_four(studies):
    row = studies["engine_study"].differences[teach.PYMUNK]
    assert min(row.values()) > 1e-3  # measured 1.1e-2 from RK4, the nearest


# --- the pages and the notebook ---------------------------------------------------------------


def test_teach_writes_every_page_and_png(tmp_path, capsys):
    out, notebook = tmp_path / "lesson", tmp_path / "lesson.ipynb"
    assert main(["teach", "--out", str(out), "--notebook", str(notebook)]) == 0
    assert "lesson written to" in capsys.readouterr().out
    pngs = [filename for part in teach.PARTS for filename, _, _ in part.figures]
    assert len(pngs) == 10
    markdown = (out / "README.md").read_text(encoding="utf-8")
    html = (out / "index.html").read_text(encoding="utf-8")
    for filename in pngs:
        assert (out / filename).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"](./{filename})" in markdown
    assert html.count("data:image/png;base64,") == len(pngs)
    for part in teach.PARTS:
        assert part.title in markdown and part.title in html
    assert "Exercises" in markdown and "RK4&#39;s stability limit" in html  # HTML-escaped
    assert (out / MARKER).is_file()
    assert notebook.read_text(encoding="utf-8") == teach.notebook_text()


def test_teach_refuses_a_folder_of_the_users(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    assert main(["teach", "--out", str(mine)]) == 2
    error = capsys.readouterr().err
    assert "--out" in error and str(mine) in error
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_teach_refuses_a_notebook_path_that_is_not_ipynb(tmp_path, capsys):
    assert main(["teach", "--out", str(tmp_path / "x"), "--notebook", "lesson.txt"]) == 2
    assert "--notebook" in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_every_part_is_reachable_from_the_package():
    """The notebook's cells call teach.<study>, teach.<draw>, teach.<caption> and
    teach.<table> by name, while each lives in its study's module: a part whose functions
    mechval/teach/__init__.py does not re-export would only fail in the kernel."""
    for part in teach.PARTS:
        functions = [part.study, *part.tables]
        functions += [f for _, draw, caption in part.figures for f in (draw, caption)]
        for function in functions:
            assert getattr(teach, function.__name__, None) is function, function.__qualname__


def test_committed_notebook_is_the_generated_one():
    assert NOTEBOOK.read_text(encoding="utf-8") == teach.notebook_text(), (
        "docs/integrator_error.ipynb is stale: regenerate it with "
        "`mechval teach --notebook docs/integrator_error.ipynb`"
    )


def test_notebook_runs_top_to_bottom(tmp_path):
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        notebook, timeout=180, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    )
    client.execute()  # raises CellExecutionError, with the cell and traceback, on any error
    outputs = [output for cell in notebook.cells if cell.cell_type == "code" for output in
               cell.outputs]  # fmt: skip
    assert not [output for output in outputs if output.output_type == "error"]
    images = [output for output in outputs if "image/png" in output.get("data", {})]
    captions = [output for output in outputs if "text/markdown" in output.get("data", {})]
    figures = sum(len(part.figures) for part in teach.PARTS)
    tables = sum(len(part.tables) for part in teach.PARTS)
    assert len(images) == figures
    assert len(captions) == figures + tables
    # The updates' cell and the exercises' check cell ran to their last line.
    printed = "".join(
        output.get("text", "") for output in outputs if output.output_type == "stream"
    )
    assert "the four updates agree" in printed and "3. period error" in printed
