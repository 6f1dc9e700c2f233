import numpy as np
import pytest

from setbased.core import PriorityLevel, damped_pinv, nullspace_projector, solve_priority


def test_undamped_single_task_is_pseudo_inverse():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(3, 6))
    r = rng.normal(size=3)
    q_dot = solve_priority([PriorityLevel(J, r)], 6, damping=0.0)
    np.testing.assert_allclose(J @ q_dot, r, atol=1e-12)
    np.testing.assert_allclose(q_dot, np.linalg.pinv(J) @ r, atol=1e-12)


def test_two_levels_strict_priority():
    # eq. (4): the lower task acts only in the null space of the higher one.
    rng = np.random.default_rng(1)
    J1 = rng.normal(size=(2, 6))
    J2 = rng.normal(size=(3, 6))
    r1, r2 = rng.normal(size=2), rng.normal(size=3)
    q_dot = solve_priority([PriorityLevel(J1, r1), PriorityLevel(J2, r2)], 6, damping=0.0)
    np.testing.assert_allclose(J1 @ q_dot, r1, atol=1e-10)
    # compatible (2 + 3 <= 6): the lower task is achieved too
    expected = np.linalg.pinv(J1) @ r1 + nullspace_projector(J1) @ np.linalg.pinv(J2) @ r2
    np.testing.assert_allclose(q_dot, expected, atol=1e-12)


def test_conflicting_lower_task_does_not_disturb_higher():
    J1 = np.array([[1.0, 0.0]])
    J2 = np.array([[1.0, 1.0], [1.0, -1.0]])
    q_dot = solve_priority(
        [PriorityLevel(J1, np.array([0.0])), PriorityLevel(J2, np.array([1.0, 1.0]))],
        2,
        damping=0.0,
    )
    assert abs(q_dot[0]) < 1e-12


def test_frozen_level_with_zero_reference_only_projects():
    J1 = np.array([[1.0, 0.0, 0.0]])
    J2 = np.eye(3)
    q_dot = solve_priority(
        [PriorityLevel(J1, np.zeros(1)), PriorityLevel(J2, np.ones(3))], 3, damping=0.0
    )
    np.testing.assert_allclose(q_dot, [0.0, 1.0, 1.0], atol=1e-12)


@pytest.mark.parametrize("mu", [1e-3, 1e-2, 0.1])
def test_damped_pinv_is_bounded_at_a_singularity(mu):
    J = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 1e-12]])  # rank 1 (numerically)
    r = np.array([1.0, -1.0])
    q_dot = damped_pinv(J, mu) @ r
    assert np.linalg.norm(q_dot) <= np.linalg.norm(r) / (2 * mu) + 1e-9
    assert np.all(np.isfinite(q_dot))


def test_projector_is_idempotent_and_annihilates():
    rng = np.random.default_rng(3)
    J = rng.normal(size=(2, 5))
    N = nullspace_projector(J)
    np.testing.assert_allclose(N @ N, N, atol=1e-12)
    np.testing.assert_allclose(J @ N, 0.0, atol=1e-12)
