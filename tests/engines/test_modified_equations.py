"""The textbook methods' modified equations (engines/modified_equations.py): each one's
flow over a step is the method's own one-step map on the linear oscillator, and the motion
it samples follows the method's steps to the next order in h."""

import numpy as np
import pytest
from scipy.linalg import expm

from mechval.engines.modified_equations import modified_equation, modified_motion

OMEGA = 3.0  # rad/s: q̈ = −Ω² q


def linear_jet(q, v):
    return (-(OMEGA**2) * q, -(OMEGA**2), 0.0, 0.0, 0.0, 0.0)


# One step of each method on q̈ = −Ω² q is the matrix below (velocity Verlet's cached end
# acceleration is exact here, a not depending on v).
STEP_MATRICES = {
    "symplectic_euler": lambda w, h: [[1 - (w * h) ** 2, h], [-(w**2) * h, 1]],
    "explicit_euler": lambda w, h: [[1, h], [-(w**2) * h, 1]],
    "velocity_verlet": lambda w, h: [
        [1 - (w * h) ** 2 / 2, h],
        [-(w**2) * h * (1 - (w * h) ** 2 / 4), 1 - (w * h) ** 2 / 2],
    ],
}


@pytest.mark.parametrize("method", sorted(STEP_MATRICES))
def test_modified_equation_gives_each_methods_own_linear_map(method):
    # On the linear oscillator the modified equation's flow over h must be the method's
    # one-step matrix to O(h⁴) (second-order modified equations): compare the flow's
    # eigenvalues (exp of its Jacobian's) with the method's, for two h.
    for h in (1e-2, 5e-3):
        rhs = modified_equation(method, h, linear_jet)
        columns = [rhs(0.0, unit) for unit in ((1.0, 0.0), (0.0, 1.0))]
        flow = expm(h * np.array(columns).T)
        eigen_flow = np.sort_complex(np.linalg.eigvals(flow))
        matrix = np.array(STEP_MATRICES[method](OMEGA, h))
        eigen_method = np.sort_complex(np.linalg.eigvals(matrix))
        assert np.max(np.abs(eigen_flow - eigen_method)) < 2 * (OMEGA * h) ** 4


@pytest.mark.parametrize(
    ("method", "order"), [("symplectic_euler", 3), ("explicit_euler", 3), ("velocity_verlet", 4)]
)
def test_modified_motion_follows_the_methods_steps_to_the_next_order(method, order):
    # The sampled motion against the method's own steps (its matrix applied n times) from
    # q = 1 at rest over 2 s: the modified equations stop at h², so the gap is O(h³), and
    # O(h⁴) for velocity Verlet, symmetric in time on q̈ = −Ω² q (its odd terms vanish):
    # halving h divides it by about 2^order.
    gaps = []
    for h in (1e-2, 5e-3):
        times, q, v = modified_motion(method, h, linear_jet, (1.0, 0.0), 2.0, rtol=1e-12)
        assert len(times) == round(2.0 / h) + 1 and times[-1] == pytest.approx(2.0)
        matrix = np.array(STEP_MATRICES[method](OMEGA, h))
        state, steps = np.array([1.0, 0.0]), [np.array([1.0, 0.0])]
        for _ in times[1:]:
            state = matrix @ state
            steps.append(state)
        gaps.append(np.max(np.abs(np.column_stack([q, v]) - np.array(steps))))
    assert gaps[0] / gaps[1] == pytest.approx(2.0**order, rel=0.25), gaps


def test_a_method_without_a_modified_equation_is_refused():
    with pytest.raises(ValueError, match="rk4"):
        modified_equation("rk4", 1e-3, linear_jet)(0.0, (1.0, 0.0))
