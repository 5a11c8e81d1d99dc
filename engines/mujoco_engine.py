"""MuJoCo behind the common surface.

A scenario's MuJoCo builder returns a :class:`MujocoModel`: MJCF text and one
vectorised reader, ``read_rollout``. After ``mj_step`` ``qpos``/``qvel`` are the
new state but sensors and constraint forces belong to the state at the start of
the step, so per step the simulation copies the full-physics state before stepping
(``mj_getState``) and ``sensordata`` after it into two preallocated arrays, and
``read_rollout`` forms every channel of the block from them afterwards: the same
arrays MuJoCo's ``rollout`` returns, so one reader serves both steppings and no
Python per step is spent on channels. Positions derived by kinematics
(``site_xpos``) are not safe to read after the step: RK4 leaves them at its last
stage. Read them through sensors (``framepos``), which ``mj_forward`` evaluates at
the start state for every integrator.

With the option ``stepping=rollout`` the whole run is one call of MuJoCo's
``rollout`` (C, no Python per step); it is bit-identical to the ``mj_step`` loop
(tested). MuJoCo's own bad-acceleration signal is not seen inside a rollout:
there divergence is caught by the harness's finite and energy checks alone.

Diagnostics (:meth:`MujocoSimulation.diagnostics`): the step loop records each step's
``d.solver_niter`` (the Newton/CG iterations of the constraint solve; with RK4 those of
the step's last stage, since each stage's solve starts the count again; with several
islands the largest island's) and, after the run, every counter of ``d.warning``. A
rollout returns states and sensors only (mjSTATE_FULLPHYSICS carries no solver count,
and replaying each step's solve would cost the rollout again), so a rolled-out run has
no iteration figures; its warning counters are its own when it rolled out alone (the
rollout clears them at its start and stops at the first warning) and unknown in a batch,
whose trajectories share each thread's MjData.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .base import (
    Engine,
    OptionSpec,
    Simulation,
    SimulationDiverged,
)

INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")

SMALLEST_INERTIA = 2e-15
"""kg m²: just above MuJoCo's mjMINVAL, the smallest moment of inertia it accepts for a
moving body (smaller raises at compile): a point mass in MuJoCo is a body this small."""


def point_mass_inertia(inertia: float) -> float:
    """``inertia`` raised to what MuJoCo accepts for a body, kg m² (see SMALLEST_INERTIA)."""
    return max(inertia, SMALLEST_INERTIA)


STEPPING = ("mj_step", "rollout")


class MujocoBuilder(Protocol):
    """A scenario's MuJoCo model: ``builder(params, options)`` returns the MJCF and its
    reader; the adapter compiles it and sets the timestep and integrator."""

    def __call__(self, params: Any, options: dict[str, Any], /) -> MujocoModel: ...


@dataclass(frozen=True)
class MujocoModel:
    """What a scenario gives MuJoCo."""

    xml: str
    """MJCF of the scene; the timestep and integrator are set by the adapter."""
    read_rollout: Callable
    """read_rollout(model, states, sensordata, values): fill ``values`` (n, channels) from
    the full-physics states (mjSTATE_FULLPHYSICS) at t_0..t_{n-1} and the sensors of those
    same states (both arrays of n rows), vectorised."""
    initialise: Callable | None = None
    """initialise(model, data): set qpos/qvel before the first step."""
    model_info: dict[str, float] = field(default_factory=dict)
    """Facts of the model for the reference (the bob's inertia, say)."""
    control: Callable[[np.ndarray], np.ndarray] | None = None
    """control(times) → (n, nu) actuator inputs of the steps that start at ``times``
    (t_k = k dt), set as ``data.ctrl`` before each step (a zero-order hold over the step)
    and passed to the rollout as its ``control``; None: no actuator input."""


_QPOS_SIZE = {0: 7, 1: 4, 2: 1, 3: 1}  # mjtJoint: free, ball, slide, hinge
_DOF_SIZE = {0: 6, 1: 3, 2: 1, 3: 1}


class _Columns:
    """``view[name]``: the columns of one named joint or sensor in a block of rows."""

    def __init__(self, rows: np.ndarray, locate: Callable[[str], tuple[int, int]]):
        self._rows, self._locate = rows, locate

    def __getitem__(self, name: str) -> np.ndarray:
        start, size = self._locate(name)
        if size == 1:
            return self._rows[:, start]
        return self._rows[:, start : start + size]


class NamedRollout:
    """The rows ``read_rollout`` is given, read by name as dm_control's ``named.data``:
    ``qpos["hinge"]``, ``qvel["hinge"]``, ``sensor["tension"]`` are the columns of that
    joint or sensor (one column for a hinge, slide or scalar sensor; (n, k) otherwise), so
    a reader never indexes the state vector by hand. The full-physics state is
    [time, qpos, qvel, ...] (mjSTATE_FULLPHYSICS's order)."""

    def __init__(self, model, states: np.ndarray, sensordata: np.ndarray):
        self.qpos = _Columns(states, lambda name: self._joint(model, name, velocity=False))
        self.qvel = _Columns(states, lambda name: self._joint(model, name, velocity=True))
        self.sensor = _Columns(sensordata, lambda name: self._sensor(model, name))

    @staticmethod
    def _joint(model, name: str, *, velocity: bool) -> tuple[int, int]:
        joint = model.joint(name)  # KeyError naming it where the MJCF has no such joint
        kind = int(joint.type[0])
        if velocity:
            return 1 + model.nq + int(joint.dofadr[0]), _DOF_SIZE[kind]
        return 1 + int(joint.qposadr[0]), _QPOS_SIZE[kind]

    @staticmethod
    def _sensor(model, name: str) -> tuple[int, int]:
        sensor = model.sensor(name)
        return int(sensor.adr[0]), int(sensor.dim[0])


CONTROL_BLOCK = 4096
"""Steps whose controls are computed in one call of :attr:`MujocoModel.control`. The step
loop and the rollout both compute them in these same blocks, so that a vectorised control
function (whose SIMD path may depend on the array) gives both the same bits."""


class MujocoSimulation(Simulation):
    """One MjModel/MjData pair stepped with ``mj_step`` (or one ``rollout`` call)."""

    def __init__(self, mujoco, scene: MujocoModel, dt: float, options: dict, channels):
        self.channels = channels
        self.model_info = dict(scene.model_info)
        self._mujoco = mujoco
        self._scene = scene
        self.model = mujoco.MjModel.from_xml_string(scene.xml)
        self.model.opt.timestep = dt
        integrator = options["integrator"]
        self.model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
        self.model.opt.cone = getattr(mujoco.mjtCone, f"mjCONE_{options['cone'].upper()}")
        self.model.opt.impratio = options["impratio"]
        self.model.opt.noslip_iterations = options["noslip_iterations"]
        # The main solver's stopping test and cap; None (mujoco missing when the options
        # were declared) leaves the model's own.
        if options.get("tolerance") is not None:
            self.model.opt.tolerance = options["tolerance"]
        if options.get("iterations") is not None:
            self.model.opt.iterations = options["iterations"]
        # Equality constraints are soft (solref, solimp); these options stiffen all of them.
        if options.get("equality_solref_timeconst") is not None:
            self.model.eq_solref[:, 0] = options["equality_solref_timeconst"]
        if options.get("equality_impedance") is not None:
            self.model.eq_solimp[:, :2] = options["equality_impedance"]
        self.data = mujoco.MjData(self.model)
        if scene.initialise is not None:
            scene.initialise(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self._bad_acceleration = self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
        # Solver iterations of the steps kept so far (the step loop's), and whether
        # data.warning counts this run's warnings (not in a batch: see the module's doc).
        self._iterations_total, self._iterations_max, self._iterations_steps = 0, 0, 0
        self._warnings_known = True
        self._warning_counts = self.data.warning.number  # a view: one count per mjtWarning
        # d.solver_niter (one count per island) is read per step through a memoryview, and
        # written into a preallocated array through another: cheaper than indexing the
        # numpy arrays, which makes a numpy scalar per read.
        self._niter = memoryview(self.data.solver_niter)
        self._iterations = np.empty(0, dtype=self.data.solver_niter.dtype)
        # Islands group kinematic trees: with one tree (or islands off) there is at most
        # one island, and its count is the first entry.
        island_off = self.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ISLAND
        self._one_island = self.model.ntree <= 1 or bool(island_off)
        self._dt = dt
        self._step_index = 0
        self._block: tuple[int, np.ndarray] | None = None  # (block number, its controls)
        self.batched = options.get("stepping") == "rollout"
        self._rolled: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._state_kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self._states = np.empty((0, mujoco.mj_stateSize(self.model, self._state_kind)))
        self._sensors = np.empty((0, self.model.nsensordata))

    def advance_block(self, values: np.ndarray) -> None:
        mujoco, model, data = self._mujoco, self.model, self.data
        n = len(values)
        if len(self._states) < n:  # preallocated once per run (every block but the last is full)
            self._states = np.empty((n, self._states.shape[1]))
            self._sensors = np.empty((n, self._sensors.shape[1]))
            self._iterations = np.empty(n, dtype=self._iterations.dtype)
        states, sensors = self._states[:n], self._sensors[:n]
        # MuJoCo silently resets a state whose acceleration blew up: that is divergence. Its
        # warning counter is read once per block (a read costs as much as a tenth of a
        # step); if it is set, the block is stepped again from its start (the state and
        # the counter, 0, as they were), step by step, to find the step that set it.
        if self._bad_acceleration.number:  # set by the initial mj_forward
            raise SimulationDiverged(
                "MuJoCo reset the state after a non-finite acceleration", row=0
            )
        start = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(model, data, start, mujoco.mjtState.mjSTATE_INTEGRATION)
        warned = self._warning_counts.copy()
        self._step_rows(states, sensors, n)
        if self._bad_acceleration.number:
            mujoco.mj_setState(model, data, start, mujoco.mjtState.mjSTATE_INTEGRATION)
            self._warning_counts[:] = warned  # the block's warnings are counted once
            row = self._step_rows(states, sensors, n, stop_at_reset=True)
            self._count_iterations(row)
            self._scene.read_rollout(model, states[:row], sensors[:row], values[:row])
            raise SimulationDiverged(
                "MuJoCo reset the state after a non-finite acceleration", row=row
            )
        self._count_iterations(n)
        self._step_index += n
        self._scene.read_rollout(model, states, sensors, values)

    def _count_iterations(self, rows: int) -> None:
        """Add the solver iterations of the block's first ``rows`` steps to the run's."""
        if rows:
            iterations = self._iterations[:rows]
            self._iterations_total += int(iterations.sum())
            self._iterations_max = max(self._iterations_max, int(iterations.max()))
            self._iterations_steps += rows

    def _step_rows(self, states, sensors, n: int, stop_at_reset: bool = False) -> int:
        """Step n times from the current state, recording the state before each step, the
        sensors after it and the step's solver iterations (into ``self._iterations``);
        with ``stop_at_reset``, stop at the first step that sets the bad-acceleration
        warning and return its row (else n)."""
        mujoco, model, data, kind = self._mujoco, self.model, self.data, self._state_kind
        get_state, step, sensordata = mujoco.mj_getState, mujoco.mj_step, data.sensordata
        control, first = self._scene.control, self._step_index
        niter, one_island, iterations = self._niter, self._one_island, memoryview(self._iterations)
        # Rows by iteration (numpy makes the views in C), not by index, and the common case
        # (no control, no reset to find, one island) without its branches: together they
        # save most of what reading the iterations costs per step.
        if control is None and not stop_at_reset and one_island:
            for k, state, sensor in zip(range(n), states, sensors, strict=True):
                get_state(model, data, state, kind)
                step(model, data)
                sensor[...] = sensordata
                iterations[k] = niter[0]
            return n
        for k, state, sensor in zip(range(n), states, sensors, strict=True):
            get_state(model, data, state, kind)
            if control is not None:
                data.ctrl[:] = self._control_row(first + k)
            step(model, data)
            if stop_at_reset and self._bad_acceleration.number:
                return k
            sensor[...] = sensordata
            iterations[k] = niter[0] if one_island else max(niter)
        return n

    def advance_all(self, values: np.ndarray) -> None:
        (rolled,) = [self._rolled] if self._rolled else rollout_together([self], len(values))
        self.read_rolled(rolled, values)

    def take_batched(self, rolled: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Take this simulation's share of a batch (:func:`rollout_together`): the run is
        then read from it by :meth:`advance_all` instead of stepped."""
        self._rolled, self.batched = rolled, True
        # The batch's trajectories shared the threads' MjData: its counters are not ours.
        self._warnings_known = False

    def diagnostics(self) -> dict[str, float]:
        """The solver's settings as applied to the model, ``stat.meaninertia`` (MuJoCo's
        convergence test divides by it), the mean and largest solver iterations per step
        of the step loop (none after a rollout), and the count of every MuJoCo warning
        over the run, every mjtWarning, zeros included: a zero is MuJoCo's own report
        that it raised none (after a batched rollout, where they are unknown: none).

        Keys: ``solver_tolerance``, ``solver_iteration_limit``, ``meaninertia``,
        ``solver_iterations_mean``, ``solver_iterations_max``, ``warnings_<name>``
        (``name`` the mjtWarning's, lower case: ``warnings_badqacc``, ...).
        """
        model = self.model
        found = {
            "solver_tolerance": float(model.opt.tolerance),
            "solver_iteration_limit": float(model.opt.iterations),
            "meaninertia": float(model.stat.meaninertia),
        }
        if self._iterations_steps:
            found["solver_iterations_mean"] = self._iterations_total / self._iterations_steps
            found["solver_iterations_max"] = float(self._iterations_max)
        if self._warnings_known:
            for name, index in _warning_names(self._mujoco):
                found[f"warnings_{name}"] = float(self._warning_counts[index])
        return found

    def initial_state(self) -> np.ndarray:
        """The full-physics state now (before the first step), as the rollout takes it."""
        state = np.empty(self._states.shape[1])
        self._mujoco.mj_getState(self.model, self.data, state, self._state_kind)
        return state

    def controls(self, n: int) -> np.ndarray | None:
        """Controls of the first ``n`` steps (n, nu), computed in the step loop's blocks."""
        if self._scene.control is None:
            return None
        blocks = range(-(-n // CONTROL_BLOCK))
        return np.concatenate([self._control_block(b) for b in blocks])[:n]

    def read_rolled(self, rolled: tuple[np.ndarray, np.ndarray, np.ndarray], values) -> None:
        """Fill ``values`` from this simulation's (initial state, states after each step,
        sensors) of a rollout, as the step loop would."""
        initial, after, sensors = rolled
        # After step k the state is t_{k+1} and the sensors are those of t_k, as in the loop.
        states = np.vstack([initial, after[:-1]])
        self._scene.read_rollout(self.model, states, sensors, values)

    def _control_block(self, block: int) -> np.ndarray:
        """Controls of the steps of block ``block`` (CONTROL_BLOCK steps), shape checked."""
        steps = np.arange(block * CONTROL_BLOCK, (block + 1) * CONTROL_BLOCK)
        controls = np.asarray(self._scene.control(self._dt * steps), dtype=float)
        if controls.shape != (len(steps), self.model.nu):
            raise ValueError(
                f"the model's control must give ({len(steps)}, {self.model.nu}) controls "
                f"for {len(steps)} times, got shape {controls.shape}"
            )
        return controls

    def _control_row(self, step: int) -> np.ndarray:
        """Controls of step ``step``, from its block (computed once per block)."""
        block = step // CONTROL_BLOCK
        if self._block is None or self._block[0] != block:
            self._block = (block, self._control_block(block))
        return self._block[1][step - block * CONTROL_BLOCK]


def _warning_names(mujoco) -> list[tuple[str, int]]:
    """(name, index) of every mjtWarning, in index order: ``("inertia", 0)``, ..."""
    found = [
        (name.removeprefix("mjWARN_").lower(), int(value))
        for name, value in mujoco.mjtWarning.__members__.items()
        if name.startswith("mjWARN_")  # not mjNWARNING, their count
    ]
    return sorted(found, key=lambda item: item[1])


def rollout_together(
    simulations: list[MujocoSimulation], n: int, threads: int = 1
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Step every simulation ``n`` times in ONE call of MuJoCo's ``rollout``.

    The models must share MuJoCo's size signature (one scene whose parameters differ); each
    trajectory runs on its own model from its own initial state and controls, on up to
    ``threads`` threads (one MjData each), exactly as it would alone.

    Returns:
        Per simulation: its initial state (nstate,), the states after each step (n, nstate)
        and the sensors of the state before each step (n, nsensordata).
    """
    from mujoco import rollout  # must be imported explicitly

    first = simulations[0]
    initial = np.stack([simulation.initial_state() for simulation in simulations])
    controls = [simulation.controls(n) for simulation in simulations]
    if all(control is None for control in controls):
        control = None
    else:  # a model without a control function holds ctrl at MuJoCo's 0
        zeros = np.zeros((n, first.model.nu))
        control = np.stack([zeros if c is None else c for c in controls])
    if len(simulations) == 1:
        model, data = first.model, first.data
    else:
        model = [simulation.model for simulation in simulations]
        extra = max(0, min(threads, len(simulations)) - 1)
        data = [first.data] + [first._mujoco.MjData(first.model) for _ in range(extra)]
    after, sensors = rollout.rollout(model, data, initial, control, nstep=n)
    return [(initial[i], after[i], sensors[i]) for i in range(len(simulations))]


@functools.cache
def solver_defaults() -> tuple[float | None, int | None]:
    """MuJoCo's own tolerance and iteration cap of its constraint solver (the defaults of
    ``mujoco.MjOption()``), or (None, None) where mujoco is not installed (no MuJoCo run
    can be made then). Read on first use, so that importing the adapters does not import
    mujoco: a command refused for a bad input, or one that runs no MuJoCo, does not wait
    for it."""
    try:
        import mujoco
    except ImportError:
        return None, None
    defaults = mujoco.MjOption()
    return float(defaults.tolerance), int(defaults.iterations)


def _solver_options() -> tuple[OptionSpec, ...]:
    """The options of the constraint solver's stopping rule, MuJoCo's defaults as default."""
    tolerance, iterations = solver_defaults()
    return (
        OptionSpec(
            "tolerance",
            tolerance,
            "the constraint solver stops once an iteration's improvement (or gradient), "
            "divided by stat.meaninertia x nv, falls below this: one heavy body stops it "
            "early (0: only where an iteration improves nothing, or at the cap)",
            minimum=0.0,
        ),
        OptionSpec(
            "iterations",
            iterations,
            "most iterations of the constraint solver per step",
            minimum=1,
            integer=True,
        ),
    )


class MujocoEngine(Engine):
    """DeepMind's MuJoCo, stepped by ``mj_step``."""

    name = "mujoco"
    module = "mujoco"
    distribution = "mujoco"

    @functools.cached_property
    def options(self) -> tuple[OptionSpec, ...]:  # type: ignore[override]
        """The fixed options and the solver's (whose defaults are read from mujoco)."""
        fixed = self._fixed_options
        after = 1 + [spec.name for spec in fixed].index("noslip_iterations")
        return (*fixed[:after], *_solver_options(), *fixed[after:])

    _fixed_options = (
        OptionSpec(
            "integrator",
            "Euler",
            "numerical integrator (Euler is MuJoCo's semi-implicit default)",
            choices=INTEGRATORS,
        ),
        OptionSpec(
            "cone",
            "pyramidal",
            "friction cone of contacts: MuJoCo's default pyramid, or the elliptic cone",
            choices=("pyramidal", "elliptic"),
        ),
        OptionSpec(
            "impratio",
            1.0,
            "ratio of frictional to normal constraint impedance (> 1 holds static "
            "friction harder; MuJoCo recommends it with the elliptic cone)",
            minimum=1e-6,
        ),
        OptionSpec(
            "noslip_iterations",
            0,
            "iterations of the no-slip post-solver that removes friction creep (0: off)",
            minimum=0,
            integer=True,
        ),
        OptionSpec(
            "contact_timeconst",
            0.02,
            "time constant of contacts' positive solref (timeconst, dampratio), s; the "
            "damping ratio comes from the restitution (engines/contact.py)",
            minimum=1e-6,
        ),
        OptionSpec(
            "contact_stiffness",
            None,
            "if set, contacts use the negative solref form (-stiffness, -damping), in "
            "1/s² per metre of penetration, the damping from the restitution; default: "
            "the positive form with contact_timeconst",
            minimum=1e-9,
        ),
        OptionSpec(
            "equality_solref_timeconst",
            None,
            "if set, the solref time constant of every equality constraint, s (MuJoCo "
            "clamps it to at least 2 dt); default: the model's own (0.02 s)",
            minimum=1e-6,
        ),
        OptionSpec(
            "equality_impedance",
            None,
            "if set, the impedance d0 = dwidth of every equality's solimp, in (0, 1): the "
            "share of the constraint force applied (MuJoCo's default solimp is 0.9 .. 0.95)",
            minimum=1e-4,
            maximum=0.9999,
        ),
        OptionSpec(
            "stepping",
            "mj_step",
            "mj_step: a Python loop of mj_step; rollout: the whole run in MuJoCo's C rollout",
            choices=STEPPING,
        ),
    )
    profile_doc = (
        "MuJoCo's own defaults: the semi-implicit Euler integrator, the Newton solver "
        "with MuJoCo's default iterations and tolerance (read from mujoco.MjOption()), "
        "the pyramidal friction cone, "
        "impratio 1, no no-slip iterations, contacts with solref timeconst 0.02 s and the "
        "damping ratio that gives the scenario's restitution."
    )

    def _open(self, builder, params, dt, options, channels):
        mujoco = self.require()
        return MujocoSimulation(mujoco, builder(params, options), dt, options, channels)

    def batch_key(self, dt, n_steps, options):
        """Runs of one step, length and options share a rollout (``stepping`` aside: a
        rollout is bit-identical to the mj_step loop)."""
        shared = {key: value for key, value in options.items() if key != "stepping"}
        return dt, n_steps, json.dumps(shared, sort_keys=True)

    def may_share(self, first, other) -> bool:
        """The models must have MuJoCo's same size signature (one scene whose parameters
        differ: a stiffness, a mass, a friction)."""
        return _sizes(first.model) == _sizes(other.model)

    def run_together(self, simulations, n_rows, threads):
        return rollout_together(simulations, n_rows, threads)


def _sizes(model) -> tuple[int, ...]:
    """MuJoCo's size signature of a model: models that share it can share a rollout."""
    return tuple(
        getattr(model, name)
        for name in dir(model)
        if name.startswith("n") and isinstance(getattr(model, name), int)
    )
