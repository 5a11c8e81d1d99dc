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
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mechval.engines.base import (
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


CONTROL_BLOCK = 4096
"""Steps whose controls are computed in one call of :attr:`MujocoModel.control`. The step
loop and the rollout both compute them in these same blocks, so that a vectorised control
function (whose SIMD path may depend on the array) gives both the same bits."""


class MujocoSimulation(Simulation):
    """One MjModel/MjData pair stepped with ``mj_step`` (or one ``rollout`` call)."""

    def __init__(self, mujoco, spec: MujocoModel, dt: float, options: dict, channels):
        self.channels = channels
        self.model_info = dict(spec.model_info)
        self._mujoco = mujoco
        self._spec = spec
        self.model = mujoco.MjModel.from_xml_string(spec.xml)
        self.model.opt.timestep = dt
        integrator = options["integrator"]
        self.model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
        self.model.opt.cone = getattr(mujoco.mjtCone, f"mjCONE_{options['cone'].upper()}")
        self.model.opt.impratio = options["impratio"]
        self.model.opt.noslip_iterations = options["noslip_iterations"]
        # Equality constraints are soft (solref, solimp); these options stiffen all of them.
        if options.get("equality_solref_timeconst") is not None:
            self.model.eq_solref[:, 0] = options["equality_solref_timeconst"]
        if options.get("equality_impedance") is not None:
            self.model.eq_solimp[:, :2] = options["equality_impedance"]
        self.data = mujoco.MjData(self.model)
        if spec.initialise is not None:
            spec.initialise(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self._bad_acceleration = self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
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
        self._step_rows(states, sensors, n)
        if self._bad_acceleration.number:
            mujoco.mj_setState(model, data, start, mujoco.mjtState.mjSTATE_INTEGRATION)
            self._bad_acceleration.number = 0
            row = self._step_rows(states, sensors, n, stop_at_reset=True)
            self._spec.read_rollout(model, states[:row], sensors[:row], values[:row])
            raise SimulationDiverged(
                "MuJoCo reset the state after a non-finite acceleration", row=row
            )
        self._step_index += n
        self._spec.read_rollout(model, states, sensors, values)

    def _step_rows(self, states, sensors, n: int, stop_at_reset: bool = False) -> int:
        """Step n times from the current state, recording the state before each step and
        the sensors after it; with ``stop_at_reset``, stop at the first step that sets the
        bad-acceleration warning and return its row (else n)."""
        mujoco, model, data, kind = self._mujoco, self.model, self.data, self._state_kind
        get_state, step, sensordata = mujoco.mj_getState, mujoco.mj_step, data.sensordata
        control, first = self._spec.control, self._step_index
        for k in range(n):
            get_state(model, data, states[k], kind)
            if control is not None:
                data.ctrl[:] = self._control_row(first + k)
            step(model, data)
            if stop_at_reset and self._bad_acceleration.number:
                return k
            sensors[k] = sensordata
        return n

    def advance_all(self, values: np.ndarray) -> None:
        (rolled,) = [self._rolled] if self._rolled else rollout_together([self], len(values))
        self.read_rolled(rolled, values)

    def use_rolled(self, rolled: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Take this simulation's share of a batch (:func:`rollout_together`): the run is
        then read from it by :meth:`advance_all` instead of stepped."""
        self._rolled, self.batched = rolled, True

    def initial_state(self) -> np.ndarray:
        """The full-physics state now (before the first step), as the rollout takes it."""
        state = np.empty(self._states.shape[1])
        self._mujoco.mj_getState(self.model, self.data, state, self._state_kind)
        return state

    def controls(self, n: int) -> np.ndarray | None:
        """Controls of the first ``n`` steps (n, nu), computed in the step loop's blocks."""
        if self._spec.control is None:
            return None
        blocks = range(-(-n // CONTROL_BLOCK))
        return np.concatenate([self._control_block(b) for b in blocks])[:n]

    def read_rolled(self, rolled: tuple[np.ndarray, np.ndarray, np.ndarray], values) -> None:
        """Fill ``values`` from this simulation's (initial state, states after each step,
        sensors) of a rollout, as the step loop would."""
        initial, after, sensors = rolled
        # After step k the state is t_{k+1} and the sensors are those of t_k, as in the loop.
        states = np.vstack([initial, after[:-1]])
        self._spec.read_rollout(self.model, states, sensors, values)

    def _control_block(self, block: int) -> np.ndarray:
        """Controls of the steps of block ``block`` (CONTROL_BLOCK steps), shape checked."""
        steps = np.arange(block * CONTROL_BLOCK, (block + 1) * CONTROL_BLOCK)
        controls = np.asarray(self._spec.control(self._dt * steps), dtype=float)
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


class MujocoEngine(Engine):
    """DeepMind's MuJoCo, stepped by ``mj_step``."""

    name = "mujoco"
    module = "mujoco"
    distribution = "mujoco"
    options = (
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
        "with its default iterations and tolerance, the pyramidal friction cone, "
        "impratio 1, no no-slip iterations, contacts with solref timeconst 0.02 s and the "
        "damping ratio that gives the scenario's restitution."
    )

    def _open(self, builder, params, dt, options, channels):
        mujoco = self.require()
        return MujocoSimulation(mujoco, builder(params, options), dt, options, channels)
