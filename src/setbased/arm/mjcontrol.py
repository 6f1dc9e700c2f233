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
from setbased.arm.collision import (
    BroadPhase,
    CollisionPairTask,
    GeomPair,
    pair_distance,
    pair_jacobian,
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


class _PairSlot(SetBasedTask[MjArmState]):
    """A stack slot holding one near pair's clearance d - d_safe (bound 0) and Jacobian."""

    def __init__(self, index: int, *, width: int) -> None:
        super().__init__(f"pair-slot-{index}", lower=0.0, upper=math.inf)
        self.pair: int = -1
        self.clearance_m = _EMPTY_CLEARANCE_M
        self.width = width
        self.gradient: FloatArray = np.zeros(width)
        self.obstacle_rate_mps = 0.0

    def value(self, state: MjArmState) -> float:
        return self.clearance_m

    def jacobian(self, state: MjArmState) -> FloatArray:
        if self.pair < 0:
            return np.zeros(self.width)
        return self.gradient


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
        collision: list[SetBasedTask[MjArmState]]
        if pruning == "none" or not self.pairs:
            self._pair_tasks = [CollisionPairTask(p) for p in self.pairs]
            collision = list(self._pair_tasks)
        else:
            if slots < 1:
                raise InvalidParameterError("slots", slots, "must be at least 1")
            self._broad = BroadPhase(arm, list(self.pairs), activation_m=activation_m)
            self._slots = [_PairSlot(k, width=width) for k in range(int(slots))]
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
        items = len(self.pairs) + 2 * len(self.joint_tasks)
        self._slot_of = np.full(items, -1, dtype=np.int64)
        self._last_frozen = np.zeros(items, dtype=np.bool_)
        self._limit_joint = np.array([t.joint for t in self.joint_tasks], dtype=np.int64)
        self._limit_lower = np.array([t.lower for t in self.joint_tasks])
        self._limit_upper = np.array([t.upper for t in self.joint_tasks])

    def set_goal(self, goal_m: ArrayLike) -> None:
        """Move the site's goal [m], shape (3,)."""
        self.position.set_goal(goal_m)

    def reset(self) -> None:
        """Forget frozen tasks and slot assignments."""
        self.stack.reset()
        for slot in self._slots:
            slot.pair, slot.clearance_m = -1, _EMPTY_CLEARANCE_M
        self._slot_of[:] = -1
        self._last_frozen[:] = False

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

    def _assign_slots(self, state: MjArmState) -> tuple[FloatArray, NDArray[np.bool_], int]:
        """Give the near (or frozen) pairs and joint-limit sides a slot and fill the slots.

        Items 0..P-1 are the pairs, then each joint-limit task's lower and upper side.
        """
        broad = self._broad
        if broad is None:  # pragma: no cover - only called with pruning
            raise RuntimeError("no broad phase")
        bounds = broad.lower_bounds_m()
        npairs = len(self.pairs)
        q = state.q[self._limit_joint]
        sides = np.empty(2 * len(self.joint_tasks))
        sides[0::2] = q - self._limit_lower
        sides[1::2] = self._limit_upper - q
        gap = np.concatenate([bounds - broad.safe_m, sides])
        near = np.concatenate([gap[:npairs] < broad.activation_m, sides < self.activation_rad])
        last = self._last_frozen
        frozen = np.flatnonzero(last)
        others = [int(p) for p in np.flatnonzero(near & ~last)]
        others.sort(key=lambda p: gap[p])
        room = max(0, len(self._slots) - len(frozen))
        wanted = set(int(p) for p in frozen) | set(others[:room])
        overflow = max(0, len(others) - room) + max(0, len(frozen) - len(self._slots))
        if overflow:
            log.debug("%d near items found no slot (slots=%d)", overflow, len(self._slots))
        for slot in self._slots:  # release the slots of items no longer wanted
            if slot.pair >= 0 and slot.pair not in wanted:
                self._slot_of[slot.pair] = -1
                slot.pair, slot.clearance_m = -1, _EMPTY_CLEARANCE_M
        free = [s for s in self._slots if s.pair < 0]
        waiting = sorted((p for p in wanted if self._slot_of[p] < 0), key=lambda p: gap[p])
        for slot, p in zip(free, waiting):
            slot.pair = p
            self._slot_of[p] = self._slots.index(slot)
        measured = np.zeros(npairs, dtype=np.bool_)
        for slot in self._slots:
            item = slot.pair
            slot.obstacle_rate_mps = 0.0
            if item < 0:
                continue
            if item >= npairs:  # a joint-limit side: clearance to the bound, gradient +-e_i
                side = item - npairs
                gradient = np.zeros(self.arm.n)
                gradient[self._limit_joint[side // 2]] = 1.0 if side % 2 == 0 else -1.0
                slot.clearance_m, slot.gradient = float(sides[side]), gradient
                continue
            pair = self.pairs[item]
            witness = pair_distance(self.arm, pair)
            slot.clearance_m = witness.distance_m - pair.safe_distance_m
            slot.gradient = pair_jacobian(self.arm, pair, witness)
            if self._feedforward and self.obstacle_motion is not None:
                mocap = int(self.arm.model.body_mocapid[self.arm.model.geom_bodyid[pair.geom2]])
                if mocap >= 0:  # d sigma / dt = n . v of the obstacle
                    velocity = self.obstacle_motion.velocity_mps[mocap]
                    slot.obstacle_rate_mps = float(witness.normal @ velocity)
                    slot.clearance_m += slot.obstacle_rate_mps * self.dt_s
            bounds[item] = witness.distance_m
            measured[item] = True
        return bounds, measured, overflow

    def _give_way(self, q_dot: FloatArray, frozen: tuple[bool, ...]) -> FloatArray:
        """Correct q_dot so that every frozen set task's total rate is zero (extension)."""
        rows: list[FloatArray] = []
        targets: list[float] = []
        for k, slot in enumerate(self._slots):
            if slot.pair >= 0 and frozen[k]:
                rows.append(slot.gradient)
                targets.append(-slot.obstacle_rate_mps)
        if not any(targets):
            return q_dot
        jac = np.array(rows)
        residual = np.array(targets) - jac @ q_dot
        out: FloatArray = q_dot + damped_pinv(jac, self.damping) @ residual
        return out

    def step(self, observation: ArmObservation, /) -> tuple[ArmCommand, MjArmRecord]:
        """One control period at the observed joints (contract :class:`Controller`)."""
        state = self.state(observation.q_rad, observation.t_s)
        overflow = 0
        if self._broad is not None:
            distances, measured, overflow = self._assign_slots(state)
        out = self.stack.step(state)
        joints = out.q_dot
        if self._feedforward:
            joints = self._give_way(joints, out.frozen)
        ratio = np.abs(joints) / self.speed_limits_rps
        scale = 1.0 if not np.any(ratio > 1.0) else float(1.0 / np.max(ratio))
        q_dot = joints * scale
        npairs = len(self.pairs)
        frozen_pairs = np.zeros(npairs, dtype=np.bool_)
        rates = np.zeros(npairs)
        statuses = out.set_tasks
        if self._broad is not None:
            items = np.zeros(self._last_frozen.shape[0], dtype=np.bool_)
            for k, slot in enumerate(self._slots):
                if slot.pair >= 0:
                    items[slot.pair] = out.frozen[k]
                    if slot.pair < npairs:
                        rate = float(slot.gradient @ q_dot) + slot.obstacle_rate_mps
                        rates[slot.pair] = rate
            self._last_frozen = items
            frozen_pairs = items[:npairs].copy()
            joint_frozen = items[npairs::2] | items[npairs + 1 :: 2]
        else:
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
            overflow=overflow,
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
