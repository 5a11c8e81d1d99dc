"""A bob on a rigid rod from a fixed pivot: what the pendulum and the spherical pendulum
build alike (their parameters of the rod, the MuJoCo body, the Bullet link, the bob's
inertia nuisance).

In both, the engines' bob is a body whose own moment of inertia I turns with the rod: the
model reports ρ = I/(m l²) as ``inertia_ratio`` and the reference is the compound pendulum
of equivalent length l(1 + ρ).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..engines.bullet_engine import Link, link_chain
from ..engines.mujoco_engine import MujocoModel, point_mass_inertia
from .base import ScenarioParams, param
from .claims import Claim, Nuisance, Setup, Slope, Vary

POINT_INERTIA_RATIO = 1e-15
"""Default ρ = I/(m l²) asked of the reduced-coordinate models' bob (MuJoCo's body, Bullet's
link; the pendulum's pymunk body too, where the pin at its centre decouples it): a point
mass as near as MuJoCo allows (point_mass_inertia raises it to its floor, 2e-15 kg m² at
m = l = 1; Bullet's spherical link runs with it, only I = 0 is singular there). A modelling
choice, not physics: declared as the nuisance ``bob_inertia_ratio``, and every reference
uses the model's own ρ (the compound pendulum of length l(1 + ρ))."""

MUJOCO_EULER = {"integrator": "Euler"}
MUJOCO_RK4 = {"integrator": "RK4"}
REDUCED = {"coordinates": "reduced"}
RK4 = {"method": "rk4"}
"""The option sets both scenarios' bands and claims name: MuJoCo's Euler and RK4, Bullet's
multibody link, the textbook RK4."""


@dataclass(frozen=True)
class RodParams(ScenarioParams):
    """The rod and the bob: length, mass, gravity (each > 0), declared first."""

    length: float = param(1.0, "m", "rod length l, pivot to the bob (> 0)", positive=True)
    mass: float = param(1.0, "kg", "bob mass m (> 0)", positive=True)
    g: float = param(9.81, "m/s²", "gravitational acceleration (> 0)", positive=True)


def bob_inertia_param(engines: str) -> Any:
    """The parameter ``bob_inertia_ratio`` (after the motion's own), asked in ``engines``."""
    return param(
        POINT_INERTIA_RATIO,
        "1",
        f"I/(m l²) asked of the bob's own inertia in {engines} (> 0; MuJoCo's floor raises "
        "it): a modelling choice, not physics",
        positive=True,
    )


def bob_inertia(params) -> float:
    """The bob's own moment of inertia asked by ``params.bob_inertia_ratio``, kg m², raised
    to MuJoCo's floor (point_mass_inertia)."""
    return point_mass_inertia(params.bob_inertia_ratio * params.mass * params.length**2)


def inertia_info(params: RodParams, inertia: float) -> dict[str, float]:
    """The model_info of a bob of moment ``inertia``: its ρ = I/(m l²)."""
    return {"inertia_ratio": inertia / (params.mass * params.length * params.length)}


def mujoco_rod(
    model: str,
    joint: str,
    sensors: str,
    params: RodParams,
    initialise: Callable,
    read_rollout: Callable,
) -> MujocoModel:
    """A body on ``joint`` (a <joint/> element) at the pivot, the bob's mass (and the
    inertia :func:`bob_inertia`) and a site ``bob`` at (0, 0, −l), gravity −g along z;
    ``sensors`` (elements) read at the site, a force sensor ``rod_force`` among them."""
    l, m = params.length, params.mass
    inertia = bob_inertia(params)
    xml = f"""
<mujoco model="{model}">
  <option gravity="0 0 {-params.g!r}"/>
  <worldbody>
    <body name="rod">
      {joint}
      <inertial pos="0 0 {-l!r}" mass="{m!r}" diaginertia="{inertia!r} {inertia!r} {inertia!r}"/>
      <site name="bob" pos="0 0 {-l!r}"/>
    </body>
  </worldbody>
  <sensor>
{sensors}
  </sensor>
</mujoco>"""
    return MujocoModel(
        xml=xml,
        initialise=initialise,
        read_rollout=read_rollout,
        model_info=inertia_info(params, inertia),
    )


def bullet_rod(p, client: int, params: RodParams, joint: str, axis, inertia: float) -> int:
    """One link on a fixed base at the origin, jointed there by ``joint`` about ``axis``,
    with the bob's mass at (0, 0, −l) in the link frame and the moments ``inertia``; its
    joint-force sensor on. Returns the body."""
    bob = Link(
        joint,
        axis,
        mass=params.mass,
        inertia=(inertia,) * 3,
        centre=(0.0, 0.0, -params.length),
    )
    return link_chain(p, client, (bob,), torque_sensors=(0,))


def joint_tension(force_samples) -> list[float]:
    """The rod's tension from the joint reaction of each sample (getJointState or its
    multi-DOF form): in the link frame, which turns with the rod, +z is bob → pivot."""
    return [joint[2][2] for joint in force_samples]


def bob_inertia_nuisance(
    doc: str,
    *,
    engines: tuple[str, ...],
    observables: tuple[str, ...],
    dt: float,
    duration: float,
    case: Mapping[str, float],
) -> Nuisance:
    """The nuisance ``bob_inertia_ratio``, from 1e-16 to 1e-6: the reference is the compound
    pendulum of the model's own ρ, so the errors should not move."""
    return Nuisance(
        "bob_inertia_ratio",
        doc,
        engines=engines,
        observables=observables,
        low=1e-16,
        high=1e-6,
        dt=dt,
        duration=duration,
        case=case,
    )


def dt_order(
    name: str, text: str, setup: Setup, dts: tuple[float, ...], observable: str, order: float
) -> Claim:
    """The claim ``name`` that ``observable``'s error of ``setup`` falls as dt^order over the
    steps ``dts`` (its fitted slope within 0.3 of ``order``)."""
    return Claim(name, text, setup, Vary("dt", dts), observable, Slope(order, 0.3))
