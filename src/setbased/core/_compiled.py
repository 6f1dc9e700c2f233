"""numba solver of one mode of a :class:`~setbased.core.stack.TaskStack` (the compiled path).

The same algorithm as :func:`setbased.core.priority.solve_priority` (eq. (3)-(4) and the
stack of [18]) over one preallocated, C-contiguous array of stacked Jacobian rows: each level
is a row range, a mode is a mask of the levels it includes, so a mode is solved without
building per-level Python objects. The damped pseudo-inverse is ``solve(J J^T + mu^2 I, J)^T``
and the projectors ``I - pinv(J_A, rcond=1e-9) J_A`` of the augmented Jacobian, as in the
numpy reference (same LAPACK routines, so the same numbers to rounding; measured by
``tests/core/test_compiled.py`` over whole runs). Needs numba (a required dependency).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar, cast

import numba
import numpy as np

from setbased._validation import FloatArray
from setbased.errors import InvalidParameterError

__all__ = ["StackedSolver", "solve_stacked"]

F = TypeVar("F", bound=Callable[..., Any])

#: rcond of the rank-revealing pseudo-inverse of the projectors (as in ``nullspace_projector``).
PROJECTOR_RCOND = 1e-9


def _jit(fn: F) -> F:
    return cast(F, numba.njit(cache=True, nogil=True)(fn))


@_jit
def _pinv(a: FloatArray, rcond: float) -> FloatArray:  # pragma: no cover - compiled
    # numpy's pinv: SVD (gesdd), cut-off rcond * s_max, V diag(1/s) U^T
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    cutoff = rcond * np.max(s) if s.size > 0 else 0.0
    inv = np.zeros_like(s)
    for i in range(s.size):
        if s[i] > cutoff:
            inv[i] = 1.0 / s[i]
    out: FloatArray = np.ascontiguousarray(vt.T) @ np.ascontiguousarray(inv.reshape(-1, 1) * u.T)
    return out


@_jit
def solve_stacked(
    rows: FloatArray,
    starts: Any,
    include: Any,
    refs: FloatArray,
    damping: float,
) -> FloatArray:  # pragma: no cover - compiled
    """q_dot of the levels ``include`` (eq. (3)-(4)).

    Args:
        rows: Every level's Jacobian rows stacked, shape (M, n), C-contiguous.
        starts: Row offsets of the levels, shape (L + 1,) (int64).
        include: Which levels the mode holds, shape (L,) (bool).
        refs: Reference rate of every row, shape (M,).
        damping: mu of the damped pseudo-inverse (0: Moore-Penrose via SVD).
    """
    n = rows.shape[1]
    levels = include.size
    last = -1
    for i in range(levels):
        if include[i]:
            last = i
    q_dot = np.zeros(n)
    projector = np.eye(n)
    picked = np.empty(rows.shape[0], dtype=np.int64)
    count = 0
    for i in range(levels):
        if not include[i]:
            continue
        a, b = starts[i], starts[i + 1]
        jac = np.ascontiguousarray(rows[a:b])
        ref = refs[a:b]
        nonzero = False
        for r in range(b - a):
            if ref[r] != 0.0:
                nonzero = True
        if nonzero:
            if damping == 0.0:
                pinv = _pinv(jac, 1e-15)
            else:
                gram = jac @ jac.T + (damping * damping) * np.eye(b - a)
                pinv = np.ascontiguousarray(np.linalg.solve(gram, jac).T)
            q_dot += projector @ (pinv @ np.ascontiguousarray(ref))
        for r in range(a, b):
            picked[count] = r
            count += 1
        if i != last:
            stacked = np.empty((count, n))
            for r in range(count):
                stacked[r] = rows[picked[r]]
            projector = np.eye(n) - _pinv(stacked, PROJECTOR_RCOND) @ stacked
    return q_dot


class StackedSolver:
    """A stack's preallocated stacked Jacobians and references, solved per mode by
    :func:`solve_stacked`.

    :meth:`load` copies one step's evaluated Jacobians and references into the buffers (they
    are reallocated only if a level's row count changes); :meth:`solve` solves one mode.

    Args:
        set_levels: Level index of each set-based task, stack order.
        damping: mu of the damped pseudo-inverse.
        n: Degrees of freedom (every Jacobian's width).
    """

    __slots__ = (
        "_damping",
        "_include",
        "_n",
        "_refs",
        "_rows",
        "_set_levels",
        "_set_rows",
        "_sizes",
        "_starts",
    )

    def __init__(self, set_levels: tuple[int, ...], damping: float, n: int) -> None:
        self._set_levels = set_levels
        self._damping = float(damping)
        self._n = int(n)
        self._sizes: tuple[int, ...] = ()
        self._rows = np.empty((0, n))
        self._refs = np.empty(0)
        self._starts = np.zeros(1, dtype=np.int64)
        self._include = np.ones(0, dtype=np.bool_)
        self._set_rows: tuple[int, ...] = ()

    def _allocate(self, sizes: tuple[int, ...]) -> None:
        self._sizes = sizes
        self._starts = np.zeros(len(sizes) + 1, dtype=np.int64)
        self._starts[1:] = np.cumsum(sizes)
        total = int(self._starts[-1])
        self._rows = np.empty((total, self._n))
        self._refs = np.empty(total)
        self._include = np.ones(len(sizes), dtype=np.bool_)
        self._set_rows = tuple(int(self._starts[i]) for i in self._set_levels)

    def load(self, jacobians: tuple[FloatArray, ...], references: tuple[FloatArray, ...]) -> None:
        """Copy one step's Jacobians (per level (m_i, n)) and references (per level (m_i,))."""
        sizes = tuple(j.shape[0] for j in jacobians)
        if sizes != self._sizes:
            self._allocate(sizes)
        for jac in jacobians:
            if jac.shape[1] != self._n:
                raise InvalidParameterError(
                    "jacobian", jac.shape, f"every task Jacobian must have n = {self._n} columns"
                )
        np.concatenate(jacobians, axis=0, out=self._rows)
        np.concatenate(references, out=self._refs)

    def solve(self, frozen: tuple[bool, ...], hold_refs: Sequence[float]) -> FloatArray:
        """q_dot of the mode ``frozen`` whose frozen tasks ask for ``hold_refs`` (eq. (4))."""
        include, refs = self._include, self._refs
        for k, level in enumerate(self._set_levels):
            include[level] = frozen[k]
            refs[self._set_rows[k]] = float(hold_refs[k]) if frozen[k] else 0.0
        out: FloatArray = solve_stacked(self._rows, self._starts, include, refs, self._damping)
        return out
