"""The vessel batch simulator: many encounters run by one compiled loop (numba).

:func:`simulate_batch` runs a list of vessel scenarios and returns one
:class:`~setbased.sim.vessel.VesselResult` per scenario, the same, bit for bit, as the
reference loop, ``setbased.sim.vessel.simulate(scenario, backend="reference")``, gives for
each (tested over whole runs on a seeded random family: single and multi-target, both
models, both rules, with currents, and on the built-in scenarios). ``simulate`` itself runs
this module with a batch of one by default (``backend="auto"``). The loop
body is :mod:`setbased.vessel.batch_kernel`, a function-by-function restatement of
:class:`~setbased.vessel.VesselGuidanceController` and
:class:`~setbased.platforms.vessel.VesselPlant`; state and recording live in preallocated
arrays, one row per step, and the batch dimension is a loop in compiled code (optionally
over numba's threads, ``parallel=True``).

Supported (:func:`supports` says why not otherwise): the set-based controller
(``controller = "setbased"``); straight, polyline and sine paths; any number of islands and
target ships and land polygons; the kinematic and Gunnerus models; currents;
``rules = "paper"`` and ``"colregs"``, both approaches, both classifiers, ``side_slip =
"ground"`` and ``"off"``. Not supported: ``overlap_handling = "merge"`` with more than one
obstacle, and baseline controllers; those run on the scalar loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from setbased.errors import InvalidParameterError
from setbased.mobile.paths import PolylinePath, SinePath, StraightPath
from setbased.platforms.vessel import VesselPlant
from setbased.sim.vessel_build import VesselRecorder, build
from setbased.sim.vessel_outputs import VesselResult
from setbased.vessel.controller import VesselGuidanceController

if TYPE_CHECKING:
    from setbased.scenarios.vessel import VesselScenario

__all__ = ["BatchInputs", "BatchRecording", "pack", "results", "run", "simulate_batch", "supports"]


def supports(scenario: VesselScenario) -> str | None:
    """Why the batch simulator cannot run ``scenario`` (None: it can)."""
    if scenario.controller != "setbased":
        return f"controller {scenario.controller!r} (the batch runs the set-based guidance)"
    if scenario.overlap_handling == "merge" and len(scenario.islands) + len(scenario.targets) > 1:
        return "overlap_handling 'merge' with several obstacles"
    if any(scenario.evades(t.speed_mps) for t in scenario.targets):
        return "a target ship fast enough to be evaded (the reference loop's faster-ship rule)"
    return None


class BatchInputs:
    """The packed arrays of a batch (:func:`pack`): one row per scenario.

    Attributes:
        ip, fp: Integer and float parameters (``batch_kernel.I_*``, ``F_*``).
        obs: Obstacles at ``t = 0``, shape (B, N, 6) (islands first, then targets).
        wp, seg_s, dirs: The paths as polylines (padded).
        offsets: First recorded row of each run in the flat recording.
        rows: Rows of the flat recording (the sum of the step budgets).
        plants: The scenarios' plants (for the results' target velocities).
    """

    def __init__(self, scenarios: Sequence[VesselScenario]) -> None:
        from setbased.vessel import batch_kernel as bk

        n_b = len(scenarios)
        for b, sc in enumerate(scenarios):
            reason = supports(sc)
            if reason is not None:
                raise InvalidParameterError(f"scenarios[{b}]", sc.name, f"not supported: {reason}")
        assemblies = [build(sc) for sc in scenarios]
        controllers, plants = [], []
        for asm in assemblies:
            assert isinstance(asm.controller, VesselGuidanceController)
            assert isinstance(asm.plant, VesselPlant)
            controllers.append(asm.controller)
            plants.append(asm.plant)
        paths = [c.path for c in controllers]
        lands = [c.land for c in controllers]
        n_obs = [len(c.islands) + len(c.targets) + len(c.land) for c in controllers]
        l_max = max([1, *(len(ls) for ls in lands)])
        e_max = max([1, *(len(spec._edges) for ls in lands for spec in ls)])
        self.land = land = np.zeros((n_b, l_max, e_max, 4))
        self.land_edges = land_edges = np.zeros((n_b, l_max), dtype=np.int64)
        n_max = max([1, *n_obs])
        n_wp = [len(p.waypoints) if isinstance(p, PolylinePath) else 2 for p in paths]
        w_max = max([4, *n_wp])
        self.ip = ip = np.zeros((n_b, bk.N_I), dtype=np.int64)
        self.fp = fp = np.zeros((n_b, bk.N_F))
        self.obs = obs = np.zeros((n_b, n_max, bk.N_O))
        self.wp = wp = np.zeros((n_b, w_max, 2))
        self.seg_s = seg_s = np.full((n_b, w_max), np.inf)
        self.dirs = dirs = np.zeros((n_b, w_max - 1, 2))
        steps = np.array([a.steps for a in assemblies], dtype=np.int64)
        self.offsets = np.concatenate(([0], np.cumsum(steps)[:-1])).astype(np.int64)
        self.rows = int(steps.sum())
        self.plants = plants
        for b, (asm, ctl, plant) in enumerate(zip(assemblies, controllers, plants)):
            p = ctl.params
            path = ctl.path
            if isinstance(path, StraightPath):
                wp[b, 0] = (path.x0, path.y0)
                seg_s[b, :2] = (0.0, path.theta_end)
                dirs[b, 0] = (path.ux, path.uy)
                n_seg = 1
            elif isinstance(path, SinePath):  # n_seg = 0: the parameters in wp
                wp[b, :4] = ((path.ax, path.ay), (path.wx, path.wy), (path.x0, path.y0),
                             (path.a, path.b))  # fmt: skip
                n_seg = 0
            else:
                assert isinstance(path, PolylinePath)
                n_seg = len(path.waypoints) - 1
                wp[b, : n_seg + 1] = path.waypoints
                seg_s[b, : n_seg + 1] = path._s
                dirs[b, :n_seg] = path._dirs
            turning = p.turning
            ip[b, bk.I_MODEL] = 1 if plant.dynamic else 0
            ip[b, bk.I_N_OBS] = n_obs[b]
            ip[b, bk.I_N_ISLANDS] = len(ctl.islands)
            ip[b, bk.I_N_LAND] = len(ctl.land)
            ip[b, bk.I_N_SEG] = n_seg
            ip[b, bk.I_STEPS] = asm.steps
            ip[b, bk.I_CLASSIFIER] = 0 if p.classifier == "omega" else 1
            ip[b, bk.I_SLIP] = 1 if p.side_slip == "ground" else 0
            ip[b, bk.I_RULES] = 1 if p.rules == "colregs" else 0
            ip[b, bk.I_HOLD] = 1 if p.approach == "hold-distance" else 0
            ip[b, bk.I_TURNING] = 0 if turning is None else 1
            x0, y0, _psi0 = np.array(asm.state0.own[:3]).tolist()  # as observe() hands them
            cur = plant.current_ne_mps
            fp[b, bk.F_DT] = asm.dt_s
            fp[b, bk.F_U_DES] = p.surge_des_mps
            fp[b, bk.F_LA_PF] = p.lookahead_pf_m
            fp[b, bk.F_LA_OA] = p.lookahead_oa_m
            fp[b, bk.F_ALPHA_SLIP] = min(1.0, p.dt_s / p.side_slip_filter_s)
            fp[b, bk.F_K1], fp[b, bk.F_K2] = p.k1, p.k2
            fp[b, bk.F_MIN_DWELL] = p.min_dwell_s
            if turning is not None:
                fp[b, bk.F_LAG], fp[b, bk.F_MAX_YAW] = turning.lag_s, turning.max_yaw_rate_radps
            fp[b, bk.F_CUR_N], fp[b, bk.F_CUR_E] = cur
            fp[b, bk.F_THETA0] = path.project(x0, y0)
            fp[b, bk.F_THETA_START], fp[b, bk.F_THETA_END] = path.theta_start, path.theta_end
            fp[b, bk.F_X0 : bk.F_X0 + 6] = asm.state0.own
            kin = plant.kinematic
            fp[b, bk.F_KIN : bk.F_KIN + 4] = (
                kin.heading_time_constant_s,
                kin.speed_time_constant_s,
                kin.max_yaw_rate_radps,
                kin.max_accel_mps2,
            )
            gk = plant._kernel
            g = bk.F_GUN
            fp[b, g : g + bk.G_DL] = (
                gk.m11_ku, gk.m33_kr, gk.k_psi, gk.r_max, gk.x_max, gk.y_max, gk.x_thr,
                gk.m, gk.neg_m, gk.xu, gk.yv, gk.yr, gk.ma5,
            )  # fmt: skip
            fp[b, g + bk.G_DL : g + bk.G_DL + 3] = gk.dl
            fp[b, g + bk.G_DQ : g + bk.G_DQ + 3] = gk.dq
            fp[b, g + bk.G_MI : g + bk.G_MI + 9] = gk.mi
            fp[b, bk.F_TWO] = 2.0
            fp[b, bk.F_ACT_SPEED] = p.action_speed_mps or 0.0
            j = 0
            for isl in ctl.islands:
                obs[b, j, :6] = (*isl.center_ne_m, 0.0, 0.0, isl.safe_radius_m, isl.mode_radius_m)
                j += 1
            p0 = plant.target_p0_ne_m
            v = plant.target_v_ne_mps
            for t, spec in enumerate(ctl.targets):
                obs[b, j, :6] = (p0[t, 0], p0[t, 1], v[t, 0], v[t, 1], spec.safe_radius_m,
                             spec.mode_radius_m)  # fmt: skip
                j += 1
            for q, area in enumerate(ctl.land):  # the centre is set every step
                obs[b, j, :6] = (0.0, 0.0, 0.0, 0.0, area.safe_distance_m, area.mode_distance_m)
                land_edges[b, q] = len(area._edges)
                for e, ((ax, ay), (cx, cy)) in enumerate(area._edges):
                    land[b, q, e] = (ax, ay, cx, cy)
                j += 1
        self.scenarios = list(scenarios)
        self.paths = paths
        self.n_obs = n_obs


def pack(scenarios: Sequence[VesselScenario]) -> BatchInputs:
    """The kernel's input arrays for ``scenarios`` (all must be :func:`supports`-ed).

    Raises:
        UnsafeStartError: a vessel starts inside an obstacle's safe radius (as
            :func:`~setbased.sim.vessel.build`).
        InvalidParameterError: a scenario is not supported.
    """
    return BatchInputs(scenarios)


class BatchRecording:
    """The flat recording of a batch run (rows of every run, one after the other)."""

    def __init__(self, inputs: BatchInputs) -> None:
        from setbased.vessel import batch_kernel as bk

        n_max = inputs.obs.shape[1]
        self.rec = np.full((inputs.rows, bk.N_REC), np.nan)
        self.oxy = np.empty((inputs.rows, n_max, 2))
        self.dist = np.empty((inputs.rows, n_max))
        self.n_steps = np.zeros(len(inputs.scenarios), dtype=np.int64)


def run(inputs: BatchInputs, *, parallel: bool = False) -> BatchRecording:
    """Run a packed batch; ``parallel``: spread the runs over numba's threads."""
    from setbased.vessel import batch_kernel as bk

    out = BatchRecording(inputs)
    kernel = bk.run_batch_parallel if parallel else bk.run_batch
    kernel(
        inputs.ip,
        inputs.fp,
        inputs.obs,
        inputs.wp,
        inputs.seg_s,
        inputs.dirs,
        inputs.land,
        inputs.land_edges,
        inputs.offsets,
        out.rec,
        out.oxy,
        out.dist,
        out.n_steps,
    )
    return out


def results(inputs: BatchInputs, recording: BatchRecording) -> list[VesselResult]:
    """One :class:`VesselResult` per run, built like :meth:`VesselRecorder.result`."""
    out = []
    for b, sc in enumerate(inputs.scenarios):
        k0, steps, n = int(inputs.offsets[b]), int(recording.n_steps[b]), inputs.n_obs[b]
        recorder = VesselRecorder(sc, inputs.plants[b], 0, inputs.paths[b])
        recorder.rec = recording.rec[k0 : k0 + steps]
        recorder.obs_xy = recording.oxy[k0 : k0 + steps, :n]
        recorder.dist = recording.dist[k0 : k0 + steps, :n]
        recorder.k = steps
        out.append(recorder.result(sc.controller))
    return out


def simulate_batch(
    scenarios: Sequence[VesselScenario], *, parallel: bool = False
) -> list[VesselResult]:
    """Run every scenario (all :func:`supports`-ed) and return their results in order.

    Each result equals ``setbased.sim.vessel.simulate(scenario, backend="reference")``.

    Raises:
        UnsafeStartError: a vessel starts inside an obstacle's safe radius.
        InvalidParameterError: a scenario is not supported (:func:`supports`).
    """
    if not scenarios:
        return []
    inputs = pack(scenarios)
    return results(inputs, run(inputs, parallel=parallel))
