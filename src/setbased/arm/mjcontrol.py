"""The set-based controller of a model-file arm with whole-body collision pairs (extension).

``MjArmController`` is a :class:`~setbased.contract.Controller` of
``ArmObservation -> ArmCommand`` with a :class:`MjArmRecord` per step. Its stack, highest
priority first: the collision pairs (every one a set-based task with valid set
[d_safe, inf)), the joint limits, then the site position (and optionally the site axis) as
one equality level (Section 4.2's stacking). The damped task-priority solution and the
tangent-cone mode selection are the core's :class:`~setbased.core.stack.TaskStack`.

Pruning (``pruning="broad-phase"``, the default): a pair far from its bound passes the tangent
cone for any rate, so it needs no place in the stack. A :class:`BroadPhase` bounds every
pair's distance each step; the pairs within ``activation_m`` of their safe distance are
measured by MuJoCo and occupy one of ``slots`` set-based tasks of the stack, whose value is
the pair's clearance ``d - d_safe`` (bound 0). A pair keeps its slot while it is near or
frozen, so the stack's memory of a frozen task follows the pair. ``pruning="none"`` puts every
pair in the stack as its own :class:`CollisionPairTask` (the reference the pruned path is
tested against).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from setbased._validation import FloatArray, positive_float
from setbased.arm import mjkernel
from setbased.arm.collision import (
    DISTMAX_M,
    BroadPhase,
    CollisionPairTask,
    GeomPair,
    pair_distance,
)
from setbased.arm.mjmodel import MjArm, MjArmState
from setbased.arm.mjmotion import ObstacleMotion
from setbased.arm.mjtasks import MjJointLimitTask, SiteAxisTask, SitePositionTask, StackedMjTask
from setbased.contract import ArmCommand, ArmObservation
from setbased.core.priority import damped_pinv
from setbased.core.stack import TaskStack
from setbased.core.tasks import EqualityTask, SetBasedTask
from setbased.errors import InvalidParameterError, UnsafeStartError

__all__ = ["MjArmController", "MjArmRecord", "Pruning", "finite_array_inf"]

log = logging.getLogger(__name__)

Pruning = Literal["broad-phase", "none"]

#: Clearance reported by an empty slot [m] (far from its bound; zero Jacobian).
_EMPTY_CLEARANCE_M = 1.0


@dataclass(frozen=True)
class MjArmRecord:
    """What the controller decided at one step (P pairs, n joints).

    Attributes:
        t_s: Time [s].
        q_dot: Applied (saturated) joint velocity [rad/s], shape (n,).
        scale: Saturation factor in (0, 1].
        mode: Mode number of the stack (1 = every set-based task free).
        pair_distance_m: Each pair's distance: measured where ``measured``, otherwise the
            broad-phase lower bound [m], shape (P,).
        pair_rate_mps: d sigma/dt = J q_dot of the applied q_dot where measured, else 0, (P,).
        measured: Which pairs the narrow phase measured this step, shape (P,).
        pair_frozen: Which pairs were frozen, shape (P,).
        joint_frozen: Which joint-limit tasks were frozen, shape (n_limits,).
        position_error_m: |goal - p| of the site [m].
        equality_error: sigma_tilde of the equality level, shape (m,).
        fallback: The stack's last-resort mode was used.
        overflow: Near pairs that found no free slot (0 unless ``slots`` is too small).
    """

    t_s: float
    q_dot: FloatArray
    scale: float
    mode: int
    pair_distance_m: FloatArray
    pair_rate_mps: FloatArray
    measured: NDArray[np.bool_]
    pair_frozen: NDArray[np.bool_]
    joint_frozen: NDArray[np.bool_]
    position_error_m: float
    equality_error: FloatArray
    fallback: bool
    overflow: int


class _SlotTable:
    """The slots' shared arrays: the item each slot holds and its value and gradient.

    ``values`` and ``gradients`` are fresh arrays every step (a slot's Jacobian is a row of
    ``gradients``, so an evaluated stack kept by a caller is not changed by the next step).
    """

    def __init__(self, count: int, width: int) -> None:
        self.items = np.full(count, -1, dtype=np.int64)
        self.values: FloatArray = np.full(count, _EMPTY_CLEARANCE_M)
        self.gradients: FloatArray = np.zeros((count, width))
        self.obstacle_rate_mps: FloatArray = np.zeros(count)


class _PairSlot(SetBasedTask[MjArmState]):
    """A stack slot holding one near item's value (clearance d - d_safe for a pair, q - bound
    for a joint-limit side; bound 0) and its gradient, read from the :class:`_SlotTable`."""

    def __init__(self, index: int, table: _SlotTable) -> None:
        super().__init__(f"pair-slot-{index}", lower=0.0, upper=math.inf)
        self.index = index
        self.table = table

    @property
    def pair(self) -> int:
        """The item in this slot (-1: empty)."""
        return int(self.table.items[self.index])

    def value(self, state: MjArmState) -> float:
        return float(self.table.values[self.index])

    def jacobian(self, state: MjArmState) -> FloatArray:
        out: FloatArray = self.table.gradients[self.index]
        return out


class MjArmController:
    """Set-based whole-body controller of an :class:`MjArm`.

    Args:
        arm: The arm.
        site: Name of the controlled site (the end effector).
        goal_m: Site goal [m], shape (3,).
        pairs: Collision pairs (robot-obstacle and self).
        gain_per_s: Lambda of the position (and axis) task [1/s].
        axis: Desired site z axis, shape (3,); None leaves the orientation free.
        joint_limit_margin_rad: The joint-limit tasks' sets are the model's ranges shrunk by
            this margin [rad]; None leaves the joint limits out.
        damping: mu of the damped pseudo-inverse.
        band: Tangent-cone band epsilon [task units].
        dt_s: Control period [s] (one-step prediction of the tangent cone).
        speed_limits_rps: Joint speed limits [rad/s], shape (n,) (inf entries: none); None
            uses the model's (:attr:`MjArm.speed_limits_rps`).
        pruning: ``"broad-phase"`` or ``"none"`` (see the module docstring).
        activation_m: Margin above the safe distance within which a pair is measured [m].
        slots: Stack slots for near pairs and joint-limit sides (broad-phase pruning).
        activation_rad: Margin within which a joint-limit side takes a slot [rad].
        obstacle_motion: The moving obstacles' constant-velocity motion (the controller is
            told where they are), or None.
        obstacle_feedforward: With moving obstacles and broad-phase pruning (extension): a
            pair's value is its clearance one period ahead, d - d_safe + (n . v) dt, so the
            tangent cone sees the obstacle coming, and after the stack's solution the frozen
            set-based tasks are corrected (least squares) to total rate zero,
            J q_dot = -n . v, so a frozen pair gives way to its obstacle. False keeps the
            paper's frozen mode (J q_dot = 0 at the frozen pair).

    Raises:
        InvalidParameterError: bad options, unknown site.
    """

    def __init__(
        self,
        arm: MjArm,
        *,
        site: str,
        goal_m: ArrayLike,
        pairs: Sequence[GeomPair],
        gain_per_s: float = 1.0,
        axis: ArrayLike | None = None,
        joint_limit_margin_rad: float | None = 0.05,
        damping: float = 1e-2,
        band: float = 2e-3,
        dt_s: float = 0.008,
        speed_limits_rps: ArrayLike | None = None,
        pruning: Pruning = "broad-phase",
        activation_m: float = 0.05,
        slots: int = 8,
        activation_rad: float = 0.1,
        obstacle_motion: ObstacleMotion | None = None,
        obstacle_feedforward: bool = True,
    ) -> None:
        self.arm = arm
        self.pairs = tuple(pairs)
        self.dt_s = positive_float("dt_s", dt_s)
        if pruning not in ("broad-phase", "none"):
            raise InvalidParameterError("pruning", pruning, "must be 'broad-phase' or 'none'")
        self.pruning: Pruning = pruning
        self.obstacle_motion = obstacle_motion
        site_id = arm.site_id(site, field="site")
        self.position = SitePositionTask(site_id, goal_m, gain=gain_per_s)
        equality: EqualityTask[MjArmState] = self.position
        if axis is not None:
            stacked = [self.position, SiteAxisTask(site_id, axis, gain=gain_per_s)]
            equality = StackedMjTask(stacked, name="position+axis")
        self.joint_tasks: list[MjJointLimitTask] = []
        if joint_limit_margin_rad is not None:
            for k in range(arm.n):
                lo, hi = arm.lower_rad[k], arm.upper_rad[k]
                if math.isfinite(lo) and math.isfinite(hi):
                    self.joint_tasks.append(
                        MjJointLimitTask(
                            k,
                            lower_rad=lo + joint_limit_margin_rad,
                            upper_rad=hi - joint_limit_margin_rad,
                            name=f"joint-limit-{arm.joint_names[k]}",
                        )
                    )
        self._feedforward = bool(
            obstacle_feedforward and obstacle_motion is not None and pruning == "broad-phase"
        )
        width = arm.n
        self.damping = float(damping)
        self._slots: list[_PairSlot] = []
        self._pair_tasks: list[CollisionPairTask] = []
        self._broad: BroadPhase | None = None
        self._table = _SlotTable(0, width)
        collision: list[SetBasedTask[MjArmState]]
        if pruning == "none" or not self.pairs:
            self._pair_tasks = [CollisionPairTask(p) for p in self.pairs]
            collision = list(self._pair_tasks)
        else:
            if slots < 1:
                raise InvalidParameterError("slots", slots, "must be at least 1")
            self._broad = BroadPhase(arm, list(self.pairs), activation_m=activation_m)
            self._table = _SlotTable(int(slots), width)
            self._slots = [_PairSlot(k, self._table) for k in range(int(slots))]
            collision = list(self._slots)
        # pruned: the joint limits' sides join the pairs in the slot pool
        joint_levels: list[SetBasedTask[MjArmState]] = (
            [] if self._broad is not None else list(self.joint_tasks)
        )
        levels: list[EqualityTask[MjArmState] | SetBasedTask[MjArmState]] = [
            *collision,
            *joint_levels,
            equality,
        ]
        self.stack: TaskStack[MjArmState] = TaskStack(
            levels, width, damping=damping, band=band, dt_s=self.dt_s
        )
        limits = arm.speed_limits_rps if speed_limits_rps is None else speed_limits_rps
        self.speed_limits_rps = finite_array_inf("speed_limits_rps", limits, arm.n)
        self.activation_rad = positive_float("activation_rad", activation_rad)
        npairs = len(self.pairs)
        items = npairs + 2 * len(self.joint_tasks)
        self._slot_of = np.full(items, -1, dtype=np.int64)
        self._last_frozen = np.zeros(items, dtype=np.bool_)
        self._occupied = np.zeros(items, dtype=np.bool_)
        self._limit_joint = np.array([t.joint for t in self.joint_tasks], dtype=np.int64)
        self._limit_lower = np.array([t.lower for t in self.joint_tasks])
        self._limit_upper = np.array([t.upper for t in self.joint_tasks])
        # the hot path's preallocated kernel inputs (see setbased.arm.mjkernel)
        m = arm.model
        self._g1 = np.array([p.geom1 for p in self.pairs], dtype=np.int64)
        self._g2 = np.array([p.geom2 for p in self.pairs], dtype=np.int64)
        self._body1 = np.array(m.geom_bodyid[self._g1], dtype=np.int64)
        self._body2 = np.array(m.geom_bodyid[self._g2], dtype=np.int64)
        self._safe = np.array([p.safe_distance_m for p in self.pairs], dtype=np.float64)
        self._mocap2 = np.full(npairs, -1, dtype=np.int64)
        self._mocap_velocity = np.zeros((max(1, m.nmocap), 3))
        if self._feedforward and obstacle_motion is not None:
            self._mocap2[:] = m.body_mocapid[self._body2]
            self._mocap_velocity = np.ascontiguousarray(obstacle_motion.velocity_mps, dtype=float)
        self._bounds = np.zeros(npairs)
        self._gap = np.zeros(items)
        self._near = np.zeros(items, dtype=np.bool_)
        count = len(self._slots)
        self._distance = np.zeros(count)
        self._fromto = np.zeros((count, 6))
        self._fromto_rows = [self._fromto[k] for k in range(count)]
        self._jacp = np.zeros((2, 3, arm.n))
        self._jacr = np.zeros((2, 3, arm.n))
        self._anchor = np.zeros((arm.n, 3))
        self._axis = np.zeros((arm.n, 3))
        self._geom_xpos: FloatArray = arm.data.geom_xpos
        self._geom_xmat: FloatArray = arm.data.geom_xmat
        #: (slot, geom 1, geom 2, witness row) of each pair slot, rebuilt by _reassign
        self._measure: list[tuple[int, int, int, FloatArray]] = []

    def set_goal(self, goal_m: ArrayLike) -> None:
        """Move the site's goal [m], shape (3,)."""
        self.position.set_goal(goal_m)

    def reset(self) -> None:
        """Forget frozen tasks and slot assignments."""
        self.stack.reset()
        table = self._table
        table.items[:] = -1
        table.values = np.full(len(self._slots), _EMPTY_CLEARANCE_M)
        table.gradients = np.zeros_like(table.gradients)
        table.obstacle_rate_mps[:] = 0.0
        self._slot_of[:] = -1
        self._occupied[:] = False
        self._last_frozen = np.zeros_like(self._last_frozen)  # records keep the old one
        self._measure = []

    def state(self, q: ArrayLike, t_s: float = 0.0) -> MjArmState:
        """The arm's kinematics at ``q`` with the moving obstacles where they are at ``t_s``."""
        mocap = None if self.obstacle_motion is None else self.obstacle_motion(t_s)
        return self.arm.state(q, mocap_pos_m=mocap)

    def check_start(self, q: ArrayLike, t_s: float = 0.0) -> None:
        """Raise :class:`UnsafeStartError` when a pair is closer than its safe distance or a
        joint is outside its limit task's set at ``q``."""
        self.state(q, t_s)
        for pair in self.pairs:
            dist = pair_distance(self.arm, pair).distance_m
            if dist < pair.safe_distance_m:
                raise UnsafeStartError(
                    pair.name,
                    round(dist, 6),
                    f"the start is in collision: distance below the safe distance "
                    f"{pair.safe_distance_m} m",
                )
        qv = self.arm.check_q(q)
        for task in self.joint_tasks:
            if not task.contains(float(qv[task.joint])):
                raise UnsafeStartError(
                    task.name, float(qv[task.joint]), f"outside [{task.lower}, {task.upper}]"
                )

    def _screen(self, q: FloatArray) -> int:
        """Broad phase and joint-limit gaps at the arm's current kinematics (kernel); returns
        :data:`~setbased.arm.mjkernel.UNCHANGED` or :data:`~setbased.arm.mjkernel.REASSIGN`."""
        broad = self._broad
        if broad is None:  # pragma: no cover - only called with pruning
            raise RuntimeError("no broad phase")
        outcome = mjkernel.screen(
            self._geom_xpos,
            self._geom_xmat,
            self._g1,
            self._g2,
            broad.offsets,
            broad.r1,
            broad.box_center,
            broad.box_half,
            broad.plane2,
            self._safe,
            broad.activation_m,
            q,
            self._limit_joint,
            self._limit_lower,
            self._limit_upper,
            self.activation_rad,
            self._last_frozen,
            self._occupied,
            len(self._slots),
            self._bounds,
            self._gap,
            self._near,
        )
        if outcome == mjkernel.NOT_FINITE:
            raise InvalidParameterError("q", q.tolist(), "must contain only finite values")
        return int(outcome)

    def _assign_slots(self, screened: int) -> int:
        """Give the near (or frozen) items a slot; returns how many found none.

        Items 0..P-1 are the pairs, then each joint-limit task's lower and upper side. A
        frozen item keeps its slot; the other near items take the free slots nearest first.
        When the screen found that this would move nothing, nothing is done.
        """
        if screened == mjkernel.UNCHANGED:
            return 0
        return self._reassign()

    def _reassign(self) -> int:
        """The slot assignment of :meth:`_assign_slots` (also when nothing changes)."""
        near, last, gap = self._near, self._last_frozen, self._gap
        frozen = np.flatnonzero(last)
        others = [int(p) for p in np.flatnonzero(near & ~last)]
        others.sort(key=lambda p: gap[p])
        room = max(0, len(self._slots) - len(frozen))
        wanted = set(int(p) for p in frozen) | set(others[:room])
        overflow = max(0, len(others) - room) + max(0, len(frozen) - len(self._slots))
        if overflow:
            log.debug("%d near items found no slot (slots=%d)", overflow, len(self._slots))
        items = self._table.items
        for k in range(len(self._slots)):  # release the slots of items no longer wanted
            item = int(items[k])
            if item >= 0 and item not in wanted:
                self._slot_of[item] = -1
                self._occupied[item] = False
                items[k] = -1
        free = [k for k in range(len(self._slots)) if items[k] < 0]
        waiting = sorted((p for p in wanted if self._slot_of[p] < 0), key=lambda p: gap[p])
        for k, p in zip(free, waiting):
            items[k] = p
            self._slot_of[p] = k
            self._occupied[p] = True
        npairs = len(self.pairs)
        self._measure = [
            (k, int(self._g1[p]), int(self._g2[p]), self._fromto_rows[k])
            for k, p in enumerate(items.tolist())
            if 0 <= p < npairs
        ]
        return overflow

    def _fill_slots(self) -> None:
        """Measure the pairs in slots (MuJoCo's narrow phase) and fill values and gradients."""
        arm, table = self.arm, self._table
        m, d = arm.model, arm.data
        distance_fn = arm.mujoco.mj_geomDistance
        items, distance = table.items, self._distance
        for k, g1, g2, fromto in self._measure:
            distance[k] = distance_fn(m, d, g1, g2, DISTMAX_M, fromto)
        table.values = np.empty(items.shape[0])
        table.gradients = np.empty((items.shape[0], arm.n))
        mjkernel.fill_slots(
            items,
            distance,
            self._fromto,
            self._g1,
            self._g2,
            self._body1,
            self._body2,
            self._safe,
            self._mocap2,
            self._mocap_velocity,
            self.dt_s,
            self._geom_xpos,
            arm.xanchor_view,
            arm.xaxis_view,
            arm.joint_ids,
            arm.kinds,
            arm.moves,
            self._gap,
            self._limit_joint,
            _EMPTY_CLEARANCE_M,
            table.values,
            table.gradients,
            table.obstacle_rate_mps,
            self._jacp,
            self._jacr,
            self._anchor,
            self._axis,
        )

    def _give_way(self, q_dot: FloatArray, frozen: tuple[bool, ...]) -> FloatArray:
        """Correct q_dot so that every frozen set task's total rate is zero (extension)."""
        table = self._table
        mask = (table.items >= 0) & np.array(frozen[: len(self._slots)], dtype=np.bool_)
        targets = -table.obstacle_rate_mps[mask]
        if not np.any(targets):
            return q_dot
        jac = table.gradients[mask]
        residual = targets - jac @ q_dot
        out: FloatArray = q_dot + damped_pinv(jac, self.damping) @ residual
        return out

    def step(self, observation: ArmObservation, /) -> tuple[ArmCommand, MjArmRecord]:
        """One control period at the observed joints (contract :class:`Controller`)."""
        if self._broad is None:
            return self._step_reference(observation)
        q = np.asarray(observation.q_rad, dtype=np.float64)
        if q.shape != (self.arm.n,):
            raise InvalidParameterError("q", q.tolist(), f"must have shape ({self.arm.n},)")
        mocap = None if self.obstacle_motion is None else self.obstacle_motion(observation.t_s)
        state = self.arm.state_unchecked(q, mocap_pos_m=mocap)
        overflow = self._assign_slots(self._screen(q))
        self._fill_slots()
        out = self.stack.step(state)
        joints = out.q_dot
        if self._feedforward:
            joints = self._give_way(joints, out.frozen)
        npairs = len(self.pairs)
        table = self._table
        n, nitems = self.arm.n, self._last_frozen.shape[0]
        floats = np.empty(n + 2 * npairs)  # the record's fresh arrays, two allocations
        flags = np.empty(nitems + npairs + len(self.joint_tasks), dtype=np.bool_)
        q_dot, distances, rates = floats[:n], floats[n : n + npairs], floats[n + npairs :]
        frozen_items, measured = flags[:nitems], flags[nitems : nitems + npairs]
        joint_frozen = flags[nitems + npairs :]
        scale = mjkernel.finish(
            joints,
            self.speed_limits_rps,
            table.items,
            np.array(out.frozen, dtype=np.bool_),
            npairs,
            table.gradients,
            table.obstacle_rate_mps,
            self._bounds,
            self._distance,
            q_dot,
            frozen_items,
            distances,
            measured,
            rates,
            joint_frozen,
        )
        self._last_frozen = frozen_items
        error = out.equality_errors[0] if len(out.equality_errors) == 1 else np.zeros(0)
        record = MjArmRecord(
            t_s=observation.t_s,
            q_dot=q_dot,
            scale=scale,
            mode=out.mode,
            pair_distance_m=distances,
            pair_rate_mps=rates,
            measured=measured,
            pair_frozen=frozen_items[:npairs],
            joint_frozen=joint_frozen,
            position_error_m=math.hypot(*error[:3].tolist()),
            equality_error=error,
            fallback=out.fallback,
            overflow=overflow,
        )
        return ArmCommand(q_dot_radps=q_dot), record

    def _step_reference(self, observation: ArmObservation) -> tuple[ArmCommand, MjArmRecord]:
        """``pruning="none"``: every pair and joint limit is its own task in the stack."""
        state = self.state(observation.q_rad, observation.t_s)
        out = self.stack.step(state)
        joints = out.q_dot
        ratio = np.abs(joints) / self.speed_limits_rps
        scale = 1.0 if not np.any(ratio > 1.0) else float(1.0 / np.max(ratio))
        q_dot = joints * scale
        npairs = len(self.pairs)
        statuses = out.set_tasks
        distances = np.array([s.value for s in statuses[:npairs]])
        rates = np.array([s.rate * scale for s in statuses[:npairs]])
        frozen_pairs = np.array(out.frozen[:npairs], dtype=np.bool_)
        measured = np.ones(npairs, dtype=np.bool_)
        joint_frozen = np.array(out.frozen[npairs:], dtype=np.bool_)
        error = np.concatenate(out.equality_errors) if out.equality_errors else np.zeros(0)
        record = MjArmRecord(
            t_s=observation.t_s,
            q_dot=q_dot,
            scale=scale,
            mode=out.mode,
            pair_distance_m=distances,
            pair_rate_mps=rates,
            measured=measured,
            pair_frozen=frozen_pairs,
            joint_frozen=joint_frozen,
            position_error_m=float(np.linalg.norm(error[:3])),
            equality_error=error,
            fallback=out.fallback,
            overflow=0,
        )
        return ArmCommand(q_dot_radps=q_dot), record


def finite_array_inf(field: str, value: ArrayLike, n: int) -> FloatArray:
    """Speed limits: shape (n,), positive, +inf allowed (no limit)."""
    arr = np.array(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise InvalidParameterError(field, value, f"must be {n} positive limits (inf: none)")
    return arr
