"""Is a failing random encounter a limit of the guidance or of the rules? (docs/vessel.md, item 29)

Searches simple manoeuvre plans for one seed of ``docs/scripts/vessel_encounters.py`` (4 m/s,
Gunnerus): LOS path following until ``t_s``, then heading ``h1``, after ``d1`` seconds heading
``h2``, after ``d2`` more seconds the path's course. ``t_s`` is the first engagement on the
straight path, or 10, 20, 40, 80 s after it; headings on a ``--step-deg`` grid. Every plan is
first simulated with a kinematic model (the scenario's turning ability: first-order heading
response with its lag, rate limited to its yaw rate, 1 s steps) and judged by
:func:`setbased.vessel.evaluation.judge_target`, as the metrics judge a run; the plans that
pass every verdict with no violation and come back to the path's course are then run on the
scenario's own model (the reference loop with a plan-following controller) and judged again,
smallest detour first, up to ``--verify`` of them.

    python docs/scripts/vessel_plan_search.py --seed 506
    python docs/scripts/vessel_plan_search.py --seed 908 --verify 60

A plan found is a proof by example that the encounter can pass every verdict; none found is
not a proof that none exists (the family of plans is small).
"""

from __future__ import annotations

import argparse
import itertools
import math
from typing import Any

import numpy as np


def _targets(
    sc: Any, t: np.ndarray
) -> list[tuple[str, np.ndarray, np.ndarray, float, float, float]]:
    from setbased.vessel.derived import min_mode_margin_m

    out = []
    turning = sc.turning()
    for o in sc.targets:
        c = math.radians(o.course_deg)
        v = np.array([o.speed_mps * math.cos(c), o.speed_mps * math.sin(c)])
        p = np.array(o.position_m)[None, :] + t[:, None] * v[None, :]
        margin = min_mode_margin_m(
            speed_mps=sc.speed_mps + sc.current.speed_mps,
            target_speed_mps=o.speed_mps,
            turning=turning,
            lookahead_oa_m=sc.lookahead_oa,
        )
        act = min(o.mode_radius_m, o.safe_radius_m + margin)
        out.append((o.name, p, v, o.safe_radius_m, o.mode_radius_m, act))
    return out


def kinematic_search(sc: Any, step_deg: float) -> tuple[int, int, list[tuple[float, ...]]]:
    """(plans tried, plans without violation, plans passing every verdict)."""
    from setbased.vessel.evaluation import judge_target

    turning = sc.turning()
    lag, rmax = turning.lag_s, turning.max_yaw_rate_radps
    u, dt = sc.speed_mps, 1.0
    t = np.arange(0.0, 1600.0 + dt, dt)
    tg = _targets(sc, t)
    straight = np.stack([u * t, 0.0 * t], 1)
    first = min(
        float(t[np.flatnonzero(np.hypot(*(straight - p).T) <= rm)[0]])
        for _, p, _, _, rm, _ in tg
        if np.any(np.hypot(*(straight - p).T) <= rm)
    )
    headings = np.radians(np.arange(-180.0, 180.0, step_deg))
    plans = list(
        itertools.product(
            [first + k for k in (0.0, 10.0, 20.0, 40.0, 80.0)],
            headings,
            [20.0, 40.0, 80.0, 150.0, 250.0, 400.0],
            headings,
            [40.0, 100.0, 200.0, 400.0, 800.0],
        )
    )
    safe, passing = 0, []
    for c0 in range(0, len(plans), 20000):
        chunk = np.array(plans[c0 : c0 + 20000])
        ts, h1, d1, h2, d2 = chunk.T
        tt = t[None, :]
        cmd = np.where(tt >= ts[:, None], h1[:, None], 0.0)
        cmd = np.where(tt >= (ts + d1)[:, None], h2[:, None], cmd)
        cmd = np.where(tt >= (ts + d1 + d2)[:, None], 0.0, cmd)
        psi = np.zeros_like(cmd)
        for k in range(1, len(t)):
            err = np.remainder(cmd[:, k - 1] - psi[:, k - 1] + np.pi, 2 * np.pi) - np.pi
            psi[:, k] = psi[:, k - 1] + np.clip(err / lag, -rmax, rmax) * dt
        zero = np.zeros((len(chunk), 1))
        x = np.concatenate([zero, np.cumsum(u * np.cos(psi[:, :-1]) * dt, 1)], 1)
        y = np.concatenate([zero, np.cumsum(u * np.sin(psi[:, :-1]) * dt, 1)], 1)
        ok = np.ones(len(chunk), dtype=bool)
        for _, p, _, rs, _, _ in tg:
            ok &= np.min(np.hypot(x - p[None, :, 0], y - p[None, :, 1]), 1) >= rs - 1.0
        safe += int(ok.sum())
        for i in np.flatnonzero(ok):
            own = np.stack([x[i], y[i]], 1)
            rng = np.stack([np.hypot(*(own - p).T) for _, p, _, _, _, _ in tg], 1)
            engaged = rng <= np.array([g[4] for g in tg])[None, :]
            verdicts = [
                judge_target(
                    name=name,
                    t_s=t,
                    own_xy_m=own,
                    psi_rad=psi[i],
                    speed_mps=np.full(len(t), u),
                    target_xy_m=p,
                    target_velocity_ne_mps=v,
                    safe_radius_m=rs,
                    mode_radius_m=rm,
                    action_radius_m=act,
                    others_engaged=np.delete(engaged, j, 1).any(1),
                    psi_des_rad=cmd[i],
                )
                for j, (name, p, v, rs, rm, act) in enumerate(tg)
            ]
            if all(jd.passed for jd in verdicts):
                passing.append(tuple(float(a) for a in plans[c0 + i]))
    return len(plans), safe, passing


def on_the_model(sc: Any, plan: tuple[float, ...]) -> dict[str, Any]:
    """The metrics of ``plan`` run on the scenario's own model (reference loop)."""
    from setbased.baselines.vessel import LosGuidance, LosRecord
    from setbased.contract import VesselCommand, VesselObservation
    from setbased.sim.vessel import compute_metrics, simulate

    ts, h1, d1, h2, d2 = plan

    class Plan(LosGuidance):
        def step(self, observation: VesselObservation, /) -> tuple[VesselCommand, LosRecord]:
            rec = self.nominal(observation)
            t = observation.t_s
            psi = rec.psi_los_rad if t < ts else 0.0
            if ts <= t < ts + d1:
                psi = h1
            elif ts + d1 <= t < ts + d1 + d2:
                psi = h2
            command = VesselCommand(surge_mps=self.speed_mps, heading_rad=psi)
            return command, LosRecord(rec.theta, rec.cross_track_m, psi)

    return compute_metrics(simulate(sc, controller=Plan(sc)))


def main() -> None:
    from setbased.vessel.encounters import random_encounter

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--step-deg", type=float, default=15.0)
    ap.add_argument("--verify", type=int, default=6, help="plans run on the model")
    args = ap.parse_args()
    seed = args.seed
    sc, _ = random_encounter(
        np.random.default_rng(seed), n_targets=1 + seed % 3, speed_mps=4.0, model="gunnerus"
    )
    tried, safe, passing = kinematic_search(sc, args.step_deg)
    print(  # noqa: T201 (a script)
        f"seed {seed}: {tried} plans, {safe} without violation, {len(passing)} pass every verdict"
    )
    passing.sort(key=lambda p: abs(p[1]) * p[2] + abs(p[3]) * p[4])  # smallest detour first
    good = 0
    for plan in passing[: args.verify]:
        m = on_the_model(sc, plan)
        fails = [(j["name"], j["reasons"]) for j in m["colregs"] if not j["passed"]]
        ok = not fails and m["safe_set_violations"] == 0
        good += ok
        ts, h1, d1, h2, d2 = plan
        print(  # noqa: T201 (a script)
            f"  t_s {ts:.0f} s, {math.degrees(h1):.0f} deg for {d1:.0f} s, "
            f"{math.degrees(h2):.0f} deg for {d2:.0f} s: closest {m['min_clearance_m']:.0f} m "
            f"outside R_s, " + ("every verdict passed" if ok else f"fails {fails}")
        )
    shown = min(args.verify, len(passing))
    print(f"on the model: {good} of {shown} pass every verdict")  # noqa: T201 (a script)


if __name__ == "__main__":
    main()
