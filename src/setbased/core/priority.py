"""The singularity-robust multiple task-priority solution (eq. (3), (4) and the stack of [18]).

For an ordered list of tasks with Jacobians J_i (m_i x n) and references
r_i = sigma_dot_i,des + Lambda_i sigma_tilde_i the null-space-based solution is

    q_dot = sum_i N_{i-1} J_i^+ r_i,        N_0 = I,   N_i = I - J_{A,i}^+ J_{A,i},

where J_{A,i} stacks J_1 .. J_i (the augmented Jacobian). ``J_i^+`` is the damped
least-squares pseudo-inverse J^T (J J^T + mu^2 I)^-1, so a singular J_i gives a bounded
velocity (at most |r_i| / (2 mu)). The projectors use the exact (SVD, rank-revealing)
pseudo-inverse so that they are true orthogonal projectors.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from setbased._validation import FloatArray

__all__ = ["PriorityLevel", "damped_pinv", "nullspace_projector", "solve_priority"]


class PriorityLevel(NamedTuple):
    """One level of the stack: Jacobian (m, n) and reference r (m,) (a rate)."""

    jacobian: FloatArray
    reference: FloatArray


def damped_pinv(jacobian: FloatArray, damping: float) -> FloatArray:
    """Damped least-squares pseudo-inverse J^T (J J^T + mu^2 I)^-1.

    Args:
        jacobian: J, shape (m, n).
        damping: mu >= 0 [task units]; 0 gives the Moore-Penrose inverse (via SVD).

    Returns:
        Shape (n, m).
    """
    if damping == 0.0:
        return np.asarray(np.linalg.pinv(jacobian), dtype=np.float64)
    m = jacobian.shape[0]
    gram = jacobian @ jacobian.T + (damping * damping) * np.eye(m)
    return np.asarray(np.linalg.solve(gram, jacobian).T, dtype=np.float64)


def nullspace_projector(jacobian: FloatArray, *, rcond: float = 1e-9) -> FloatArray:
    """Orthogonal projector I - J^+ J onto the null space of J, shape (n, n)."""
    n = jacobian.shape[1]
    return np.eye(n) - np.linalg.pinv(jacobian, rcond=rcond) @ jacobian


def solve_priority(levels: Sequence[PriorityLevel], n: int, *, damping: float) -> FloatArray:
    """Null-space-based task-priority velocity (eq. (3)-(4), general stack of [18]).

    Args:
        levels: Levels in priority order (highest first).
        n: Number of degrees of freedom.
        damping: mu of the damped pseudo-inverse.

    Returns:
        q_dot, shape (n,).
    """
    q_dot = np.zeros(n)
    projector = np.eye(n)
    stacked: list[FloatArray] = []
    for index, level in enumerate(levels):
        if np.any(level.reference):
            q_dot += projector @ (damped_pinv(level.jacobian, damping) @ level.reference)
        if index + 1 < len(levels):
            stacked.append(level.jacobian)
            projector = nullspace_projector(np.vstack(stacked))
    return q_dot
