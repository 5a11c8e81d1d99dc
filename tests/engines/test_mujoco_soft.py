"""MuJoCo's soft-constraint pieces (engines/mujoco_soft.py) read back from MuJoCo's own
constraint row: the impedance d(r) of a violated joint limit (efc_KBIP's third column) for
several solimp, and refsafe's time constant (its damping b = 2/(d_width τ))."""

import pytest

from mechval.engines import mujoco_soft

mujoco = pytest.importorskip("mujoco")

DEFAULT = (0.9, 0.95, 0.001, 0.5, 2.0)


def limit_row(solimp, violation: float, timeconst: float = 0.02, dt: float = 2e-3):
    """A slide joint limited to [−1, 1] m pushed past 1 by ``violation``: MuJoCo's
    (K, B, impedance, P) of the limit's row."""
    solimp_text = " ".join(repr(value) for value in solimp)
    xml = f"""
<mujoco>
  <option gravity="0 0 0" timestep="{dt!r}"/>
  <worldbody>
    <body>
      <joint name="x" type="slide" axis="1 0 0" limited="true" range="-1 1"
             solreflimit="{timeconst!r} 1" solimplimit="{solimp_text}"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
    </body>
  </worldbody>
</mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[0] = 1.0 + violation
    mujoco.mj_forward(model, data)
    assert data.nefc == 1
    return data.efc_KBIP[0]


@pytest.mark.parametrize("violation", [1e-5, 2e-4, 5e-4, 8e-4, 3e-3], ids=str)
@pytest.mark.parametrize(
    "solimp",
    [
        DEFAULT,
        (0.5, 0.99, 0.002, 0.3, 3.0),
        (0.6, 0.9, 0.001, 0.5, 1.0),
        (0.9, 0.9, 0.001, 0.5, 2.0),
    ],
    ids=["default", "power 3", "linear", "constant"],
)
def test_impedance_is_mujocos(solimp, violation):
    # Both power-law pieces (either side of the midpoint), the saturation past the width,
    # the linear (power 1) and the constant (d0 = d_width) impedance.
    row = limit_row(solimp, violation)
    assert mujoco_soft.impedance(-violation, solimp) == pytest.approx(row[2], rel=1e-12)
    assert mujoco_soft.impedance(violation, solimp) == mujoco_soft.impedance(-violation, solimp)


@pytest.mark.parametrize(("dt", "timeconst"), [(1e-3, 0.002), (4e-3, 0.002), (4e-3, 0.02)])
def test_safe_timeconst_is_refsafes(dt, timeconst):
    row = limit_row(DEFAULT, 5e-3, timeconst=timeconst, dt=dt)
    assert row[1] == pytest.approx(2 / (DEFAULT[1] * mujoco_soft.safe_timeconst(timeconst, dt)))


def test_semi_implicit_integrators():
    assert mujoco_soft.is_semi_implicit({})  # Euler, MuJoCo's default
    for integrator in ("Euler", "implicit", "implicitfast"):
        assert mujoco_soft.is_semi_implicit({"integrator": integrator})
    assert not mujoco_soft.is_semi_implicit({"integrator": "RK4"})
