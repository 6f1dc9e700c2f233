"""The set-based vessel guidance controller: observation in, surge and heading references out.

:class:`VesselGuidanceController` is the guidance of the paper's R/V Gunnerus experiments as
an object a user can run on a real ship (``step(observation) -> (command, record)``, see
:mod:`setbased.contract`): the path, the target ships' radii and the islands are configured at
construction; each step takes a :class:`~setbased.contract.VesselObservation` (own pose and
velocity over ground, target positions and velocities over ground, the current) and returns a
:class:`~setbased.contract.VesselCommand` (``u_des``, ``psi_des``) for the ship's own speed
and heading autopilots, plus a :class:`VesselGuidanceRecord` explaining the decision.

Per step: the path parameter is updated and LOS, eq. (28) (:func:`setbased.mobile.los_heading`,
the one implementation), gives ``psi_pf``; Algorithm 4 (Algorithm 3 for one engaged obstacle,
Algorithm 5 or merging (Section 8.1) for several) chooses ``psi_des``. Its memory (mode,
latched lambda, the active obstacle, merge groups, the side-slip filter) lives inside and is
cleared by :meth:`VesselGuidanceController.reset`.

Guidance works in the ground frame, like the targets' velocities in ``V_o``: with
``side_slip = "ground"``, ``beta = atan2(v_g, u_g)`` in (28) and (30) and
``U = hypot(u_g, v_g)`` in (38), (42) and Algorithm 5, where ``(u_g, v_g)`` is the body-frame
velocity over ground: the low-pass filtered water-relative ``(u_r, v_r)`` plus the current
seen at the commanded heading (one fixed-point step: the current's share of ``beta`` depends
on the heading; with the COLREGs extension, a step that leaves avoidance is decided once
more at the drift of the path-following heading it commands, rules item 21). With
``side_slip = "off"``: ``u_des`` and ``v = 0``. See ``docs/vessel.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from setbased._validation import finite_float, positive_float
from setbased.contract import VesselCommand, VesselObservation
from setbased.errors import InvalidParameterError
from setbased.mobile.algorithms import GuidanceMemory, GuidanceOutput, GuidanceParams, algorithm4
from setbased.mobile.avoidance import ObstacleState
from setbased.mobile.colregs import Situation, check_classifier
from setbased.mobile.los import los_heading
from setbased.mobile.merge import merge_engaged
from setbased.mobile.paths import Path
from setbased.mobile.records import Mode
from setbased.vessel.derived import TurningAbility
from setbased.vessel.land import LandSpec, land_obstacle
from setbased.vessel.rules import ColregsGuidance, _ground_body_velocity

__all__ = [
    "IslandSpec",
    "TargetSpec",
    "VesselGuidanceController",
    "VesselGuidanceParams",
    "VesselGuidanceRecord",
    "remap_active",
]

_NAN = math.nan
_new = object.__new__
_AVOIDING = Mode.OBSTACLE_AVOIDANCE


@dataclass(frozen=True)
class IslandSpec:
    """A stationary circular obstacle known to the controller.

    Attributes:
        center_ne_m: Centre (north, east) [m].
        safe_radius_m: ``R_s`` [m].
        mode_radius_m: ``R_m > R_s`` [m].
        name: For records and figures.
    """

    center_ne_m: tuple[float, float]
    safe_radius_m: float
    mode_radius_m: float
    name: str = ""

    def __post_init__(self) -> None:
        _check_radii(f"island {self.name!r}", self.safe_radius_m, self.mode_radius_m)
        for v in self.center_ne_m:
            finite_float(f"island {self.name!r}.center_ne_m", v)


@dataclass(frozen=True)
class TargetSpec:
    """The radii kept about one target ship (its position and velocity come observed).

    Attributes:
        safe_radius_m: ``R_s`` [m].
        mode_radius_m: ``R_m > R_s`` [m].
        name: For records and figures.
    """

    safe_radius_m: float
    mode_radius_m: float
    name: str = ""

    def __post_init__(self) -> None:
        _check_radii(f"target {self.name!r}", self.safe_radius_m, self.mode_radius_m)


def _check_radii(field: str, r_s: float, r_m: float) -> None:
    positive_float(f"{field}.safe_radius_m", r_s)
    positive_float(f"{field}.mode_radius_m", r_m)
    if r_m <= r_s:
        raise InvalidParameterError(f"{field}.mode_radius_m", r_m, f"must exceed R_s = {r_s}")


@dataclass(frozen=True)
class VesselGuidanceParams:
    """Options of :class:`VesselGuidanceController`.

    Attributes:
        surge_des_mps: Desired surge speed ``u_des`` (water-relative) [m/s].
        dt_s: Control period [s] (for the side-slip filter).
        lookahead_pf_m: ``Delta_pf`` of eq. (28) [m].
        lookahead_oa_m: ``Delta_oa`` of eq. (30) [m].
        classifier: COLREGs classifier, ``"omega"`` (paper) or ``"bearing"``.
        overlap_handling: ``"cost"`` (Algorithm 5) or ``"merge"`` (Section 8.1).
        side_slip: ``"ground"`` or ``"off"`` (module docstring).
        side_slip_filter_s: Time constant of the low-pass filter on ``(u_r, v_r)`` [s].
        k1: Algorithm 5 heading-change weight [1/rad].
        k2: Algorithm 5 distance-rate weight [s/m].
        rules: ``"paper"`` (Algorithms 3-5 as published) or ``"colregs"`` (extension:
            :mod:`setbased.vessel.rules`, per-target decisions, COLREGs constraints on the
            choice, stand-on behaviour; needs ``overlap_handling = "cost"``).
        approach: ``"paper"`` (eq. (30) steers onto ``R_s``) or ``"hold-distance"``
            (extension, with ``rules = "colregs"``: track the current distance above ``R_s``).
        min_dwell_s: Shortest stay in avoidance with ``rules = "colregs"`` [s].
        turning: The ship's turning ability (stand-on action radius; None: act at ``R_m``).
        evade_above_mps: With ``rules = "colregs"``, target ships at or above this speed are
            evaded (extension, faster ships: :mod:`setbased.vessel.rules` item 17; the
            scenario sets 95 % of the own worst-case ground speed); None: never.
        action_speed_mps: With ``rules = "colregs"``, the own speed of the stand-on action
            radius (the scenario sets ``speed_mps + current.speed_mps``, as the COLREGs
            evaluator); None: the speed at first engagement.
    """

    surge_des_mps: float
    dt_s: float = 0.1
    lookahead_pf_m: float = 150.0
    lookahead_oa_m: float = 100.0
    classifier: str = "omega"
    overlap_handling: str = "cost"
    side_slip: str = "ground"
    side_slip_filter_s: float = 20.0
    k1: float = 0.03
    k2: float = 1.0
    rules: str = "paper"
    approach: str = "paper"
    min_dwell_s: float = 0.0
    turning: TurningAbility | None = None
    evade_above_mps: float | None = None
    action_speed_mps: float | None = None

    def __post_init__(self) -> None:
        positive_float("surge_des_mps", self.surge_des_mps)
        positive_float("dt_s", self.dt_s)
        positive_float("lookahead_pf_m", self.lookahead_pf_m)
        positive_float("side_slip_filter_s", self.side_slip_filter_s)
        check_classifier(self.classifier)
        if self.overlap_handling not in ("cost", "merge"):
            raise InvalidParameterError(
                "overlap_handling", self.overlap_handling, "must be 'cost' or 'merge'"
            )
        if self.side_slip not in ("ground", "off"):
            raise InvalidParameterError("side_slip", self.side_slip, "must be 'ground' or 'off'")
        if self.rules not in ("paper", "colregs"):
            raise InvalidParameterError("rules", self.rules, "must be 'paper' or 'colregs'")
        if self.approach not in ("paper", "hold-distance"):
            raise InvalidParameterError(
                "approach", self.approach, "must be 'paper' or 'hold-distance'"
            )
        if self.rules == "colregs" and self.overlap_handling != "cost":
            raise InvalidParameterError(
                "overlap_handling", self.overlap_handling, "rules = 'colregs' needs 'cost'"
            )
        if self.approach == "hold-distance" and self.rules != "colregs":
            raise InvalidParameterError(
                "approach", self.approach, "'hold-distance' needs rules = 'colregs'"
            )
        if not self.min_dwell_s >= 0.0:
            raise InvalidParameterError("min_dwell_s", self.min_dwell_s, "must be >= 0")


class VesselGuidanceRecord(NamedTuple):
    """What the controller decided in one step and why (recorded every step).

    Attributes:
        psi_des_rad: Heading reference [rad] (``psi_pf`` or ``psi_oa``).
        surge_des_mps: Surge reference [m/s].
        psi_pf_rad: LOS heading of eq. (28) [rad].
        theta: Path parameter.
        cross_track_m: ``y_e`` [m].
        mode: 0 path following, 1 collision avoidance.
        active: Active obstacle (islands first, then targets; -1 none, -2 a virtual one).
        lam: Direction lambda (+1 clockwise, -1 counter-clockwise in NED).
        situation: COLREGs situation latched for the active obstacle.
        k_m: ``k`` of (36)-(40) [m].
        k_feasible: False if ``|V_o| >= U`` (k saturated).
        virtual_x_m, virtual_y_m, virtual_safe_radius_m: The active virtual obstacle in merge
            mode (NaN otherwise) [m].
    """

    psi_des_rad: float
    surge_des_mps: float
    psi_pf_rad: float
    theta: float
    cross_track_m: float
    mode: int
    active: int
    lam: int
    situation: Situation
    k_m: float
    k_feasible: bool
    virtual_x_m: float
    virtual_y_m: float
    virtual_safe_radius_m: float


def remap_active(active_members: tuple[int, ...] | None, members: Sequence[tuple[int, ...]]) -> int:
    """Index of the previously active (merged) obstacle in this step's effective list.

    In merge mode the effective obstacle list is rebuilt every step, so an index kept in
    :class:`~setbased.mobile.GuidanceMemory` may point at another obstacle once groups form
    or break. The active obstacle is identified by its member tuple instead.

    Args:
        active_members: Member indices of the obstacle active in the previous step (None:
            none was active).
        members: This step's member groups (:attr:`MergedObstacles.members`).

    Returns:
        Its index in this step's list, or -1 if that group no longer exists (then
        Algorithm 4 re-latches lambda, line 21).
    """
    if active_members is None:
        return -1
    try:
        return list(members).index(active_members)
    except ValueError:
        return -1


class VesselGuidanceController:
    """Set-based LOS path following with COLREGs collision avoidance (Sections 5-8).

    Args:
        path: The desired path (NED).
        params: Options.
        islands: Stationary obstacles.
        targets: One :class:`TargetSpec` per target ship, in the order of the observation's
            ``target_positions_ne_m`` rows.
        land: Land polygons (extension, :mod:`setbased.vessel.land`).

    The obstacle index used in records is islands first, then targets, then land.
    """

    def __init__(
        self,
        path: Path,
        *,
        params: VesselGuidanceParams,
        islands: Sequence[IslandSpec] = (),
        targets: Sequence[TargetSpec] = (),
        land: Sequence[LandSpec] = (),
    ) -> None:
        self.path = path
        self.land = tuple(land)
        self.params = params
        self.islands = tuple(islands)
        self.targets = tuple(targets)
        self._algo = GuidanceParams(
            lookahead_oa_m=params.lookahead_oa_m,
            surge_des_mps=params.surge_des_mps,
            classifier=params.classifier,
            single_rule="colregs",
            k1=params.k1,
            k2=params.k2,
        )
        self._islands = [
            ObstacleState(
                i.center_ne_m[0], i.center_ne_m[1], 0.0, 0.0, i.safe_radius_m, i.mode_radius_m
            )
            for i in self.islands
        ]
        self._target_radii = [(t.safe_radius_m, t.mode_radius_m) for t in self.targets]
        self._n_targets = len(self._target_radii)
        self._merge = (
            params.overlap_handling == "merge" and len(self._islands) + len(self._target_radii) > 1
        )
        self._use_slip = params.side_slip == "ground"
        self._rules = (
            ColregsGuidance(
                self._algo,
                approach=params.approach,
                min_dwell_s=params.min_dwell_s,
                dt_s=params.dt_s,
                turning=params.turning,
                evade_above_mps=params.evade_above_mps,
                action_speed_mps=params.action_speed_mps,
            )
            if params.rules == "colregs"
            else None
        )
        self._alpha_slip = min(1.0, params.dt_s / params.side_slip_filter_s)
        self.reset()

    def reset(self) -> None:
        """Forget the memory: mode, lambda, active obstacle, merge groups, filter, theta."""
        self.memory = GuidanceMemory()
        self._theta: float | None = None
        self._u_filt = _NAN
        self._v_filt = _NAN
        self._active_members: tuple[int, ...] | None = None
        self._groups: tuple[tuple[int, ...], ...] = ()
        if self._rules is not None:
            self._rules.reset()

    @property
    def theta(self) -> float | None:
        """The path parameter of the last step (None before the first)."""
        return self._theta

    def obstacles(self, observation: VesselObservation) -> list[ObstacleState]:
        """The obstacle list of this observation (islands first, then targets).

        Raises:
            InvalidParameterError: the target positions or velocities are not finite or not
                of shape (K, 2) for the K configured targets (a ship must not drop out of the
                decision because its velocity row is missing or its position is NaN).
        """
        k = self._n_targets
        pos = _rows("observation.target_positions_ne_m", observation.target_positions_ne_m, k)
        vel = _rows("observation.target_velocities_ne_mps", observation.target_velocities_ne_mps, k)
        out = self._islands + [
            ObstacleState(p[0], p[1], v[0], v[1], rs, rm)
            for p, v, (rs, rm) in zip(pos, vel, self._target_radii)
        ]
        if self.land:
            x, y = float(observation.eta[0]), float(observation.eta[1])
            out += [land_obstacle(a, x, y) for a in self.land]
        return out

    def step(self, observation: VesselObservation, /) -> tuple[VesselCommand, VesselGuidanceRecord]:
        """One guidance period: the surge and heading references and the decision record."""
        if not isinstance(observation, VesselObservation):
            raise InvalidParameterError(
                "observation", type(observation).__name__, "must be a VesselObservation"
            )
        p, path = self.params, self.path
        x, y, psi = _vector("observation.eta", observation.eta, 3)
        u_g, v_g, _ = _vector("observation.nu", observation.nu, 3)
        cur_n, cur_e = _vector("observation.current_ne_mps", observation.current_ne_mps, 2)
        obstacles = self.obstacles(observation)
        theta = self._theta if self._theta is not None else path.project(x, y)
        theta = self._theta = path.update_theta(theta, x, y)
        gamma, y_e = path.cross_track_xy(theta, x, y)
        u_des = p.surge_des_mps
        surge = u_des
        sway = 0.0
        if self._use_slip:
            # the water-relative part first-order filtered (feeding the raw sway back into
            # psi_des excites a sway/yaw loop through an azimuth thruster), plus the current
            # seen at the present heading
            c, s = math.cos(psi), math.sin(psi)
            u_r = u_g - (c * cur_n + s * cur_e)
            v_r = v_g - (-s * cur_n + c * cur_e)
            if self._u_filt != self._u_filt:  # first step: start the filter at the state
                self._u_filt, self._v_filt = u_r, v_r
            else:
                a = self._alpha_slip
                self._u_filt += a * (u_r - self._u_filt)
                self._v_filt += a * (v_r - self._v_filt)
            surge, sway = _ground_body_velocity(psi, self._u_filt, self._v_filt, cur_n, cur_e)
        psi_pf = los_heading(
            gamma, y_e, lookahead_m=p.lookahead_pf_m, sway_mps=sway, surge_des_mps=surge
        )  # eq. (28)
        considered: Sequence[ObstacleState] = obstacles
        memory = self.memory
        merged = None
        if self._merge:
            merged = merge_engaged(x, y, obstacles, sticky=self._groups)
            self._groups = merged.members
            considered = merged.obstacles
            memory = memory._replace(active=remap_active(self._active_members, merged.members))
        trial = self._use_slip and (cur_n != 0.0 or cur_e != 0.0)
        rules = self._rules
        saved = rules.snapshot() if rules is not None and trial else None
        current = (cur_n, cur_e)
        out = self._guide(x, y, psi, psi_pf, sway, surge, considered, memory, current)
        # the current's share of beta depends on the heading: evaluate it at the heading just
        # commanded (one fixed-point step); a step that leaves avoidance takes one more, at
        # the drift of the path-following heading it would command (rules item 21; else the
        # next step's first pass left and its second, at that drift, came back: 0.2 s stays)
        for again in (False, True) if trial else ():
            if rules is not None and saved is not None:
                rules.restore(saved)
            surge, sway = _ground_body_velocity(
                out.psi_des_rad, self._u_filt, self._v_filt, cur_n, cur_e
            )
            psi_pf = los_heading(
                gamma, y_e, lookahead_m=p.lookahead_pf_m, sway_mps=sway, surge_des_mps=surge
            )
            out = self._guide(x, y, psi, psi_pf, sway, surge, considered, memory, current)
            leaving = saved is not None and saved.mode is _AVOIDING and out.mode is not _AVOIDING
            if again or not leaving:
                break
        active = out.active
        vx = vy = vr = _NAN
        if merged is not None:
            self._active_members = merged.members[active] if active >= 0 else None
            if active >= 0:
                members = merged.members[active]
                if len(members) > 1:
                    o = merged.obstacles[active]
                    vx, vy, vr, active = o.x_m, o.y_m, o.safe_radius_m, -2
                else:
                    active = members[0]
        self.memory = out.memory
        record = VesselGuidanceRecord(
            out.psi_des_rad,
            u_des,
            psi_pf,
            theta,
            y_e,
            1 if out.mode is _AVOIDING else 0,
            active,
            out.lam,
            out.situation,
            out.k_m,
            out.k_feasible,
            vx,
            vy,
            vr,
        )
        # the frozen dataclass's generated __init__ sets each field through
        # object.__setattr__; filling __dict__ directly makes the same record faster
        command = _new(VesselCommand)
        command.__dict__.update(surge_mps=u_des, heading_rad=out.psi_des_rad)
        return command, record

    def _guide(
        self,
        x: float,
        y: float,
        psi: float,
        psi_pf_rad: float,
        sway_mps: float,
        surge_mps: float,
        considered: Sequence[ObstacleState],
        memory: GuidanceMemory,
        current_ne: tuple[float, float],
    ) -> GuidanceOutput:
        """Algorithm 4 (or the COLREGs rules extension) at this LOS heading and velocity."""
        slip = self._use_slip
        rules = self._rules
        if rules is not None:
            u = surge_mps if slip else self.params.surge_des_mps
            water = (self._u_filt, self._v_filt) if slip else (u, 0.0)
            return rules.step(
                x_m=x,
                y_m=y,
                psi_rad=psi,
                psi_pf_rad=psi_pf_rad,
                speed_mps=math.hypot(u, sway_mps),
                beta_rad=math.atan2(sway_mps, u),
                obstacles=considered,
                water_mps=water,
                current_ne_mps=current_ne,
                drift_at_heading=slip and (current_ne[0] != 0.0 or current_ne[1] != 0.0),
            )
        return algorithm4(
            x_m=x,
            y_m=y,
            psi_rad=psi,
            psi_pf_rad=psi_pf_rad,
            sway_mps=sway_mps,
            obstacles=considered,
            memory=memory,
            params=self._algo,
            surge_mps=surge_mps if slip else None,
        )


def _vector(field: str, value: object, size: int) -> list[float]:
    """``value`` as ``size`` finite floats, or an error naming ``field``."""
    if type(value) is np.ndarray and value.shape == (size,) and value.dtype == np.float64:
        fast: list[float] = value.tolist()
        if math.isfinite(sum(fast)):  # NaN and inf propagate (a sum that overflows is
            return fast  # checked value by value below)
    try:
        flat = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(field, value, f"must be {size} numbers") from None
    if flat.shape != (size,):
        raise InvalidParameterError(field, flat.shape, f"must have shape ({size},)")
    out: list[float] = flat.tolist()
    if not all(map(math.isfinite, out)):
        raise InvalidParameterError(field, value, "must be finite")
    return out


def _rows(field: str, value: object, rows: int) -> list[list[float]]:
    """``value`` as ``rows`` finite (north, east) pairs, or an error naming ``field``."""
    if type(value) is np.ndarray and value.shape == (rows, 2) and value.dtype == np.float64:
        fast: list[list[float]] = value.tolist()
        total = 0.0
        for a, b in fast:
            total += a + b
        if math.isfinite(total):
            return fast
    try:
        flat = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidParameterError(field, value, f"must be {rows} (north, east) rows") from None
    if rows == 0 and flat.size == 0:
        return []
    if flat.shape != (rows, 2):
        raise InvalidParameterError(
            field, flat.shape, f"must have shape ({rows}, 2) for the {rows} configured targets"
        )
    out: list[list[float]] = flat.tolist()
    if not all(math.isfinite(a) and math.isfinite(b) for a, b in out):
        raise InvalidParameterError(field, value, "must be finite")
    return out
