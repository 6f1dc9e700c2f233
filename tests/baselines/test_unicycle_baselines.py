"""Fleet baselines: a two-robot swap in a small closed loop of the unicycle dynamics, and the
barrier certificate's QP against its unreduced form."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from setbased.baselines import make_controller
from setbased.baselines.unicycle import BarrierController, barrier_qp_rows
from setbased.contract import FleetObservation
from setbased.platforms.unicycle import integrate
from setbased.scenarios.unicycle import UnicycleScenario
from setbased.unicycle.setup import build

pytest.importorskip("qpsolvers")
pytest.importorskip("pyrvo")


def _swap(preset, offset_m=0.03, duration_s=40.0):
    return UnicycleScenario.model_validate(
        {
            "platform": "unicycle",
            "name": "swap",
            "preset": preset,
            "duration_s": duration_s,
            "agents": [
                {"path": {"type": "straight", "start_m": (-0.8, 0.0), "end_m": (0.8, offset_m)}},
                {"path": {"type": "straight", "start_m": (0.8, offset_m), "end_m": (-0.8, 0.0)}},
            ],
        }
    )


def _loop(scenario, controller):
    setup = build(scenario)
    poses = setup.poses0.copy()
    distances = []
    for k in range(setup.steps):
        cmd, rec = controller.step(FleetObservation(k * setup.preset.robot.dt_s, poses.T.copy()))
        poses = integrate(poses, np.vstack((cmd.v_mps, cmd.omega_radps)), setup.preset.robot)
        distances.append(math.hypot(*(poses[:2, 0] - poses[:2, 1])))
    return np.array(distances), rec, poses, setup


@pytest.mark.parametrize("preset", ["paper", "gternal"])
def test_barrier_swap_keeps_the_safe_radius_and_arrives(preset):
    sc = _swap(preset)
    d, rec, poses, setup = _loop(sc, make_controller(sc, name="barrier"))
    r_s = setup.params.safe_radius_m
    assert d.min() >= r_s  # the certificate keeps the axle centres R_s apart
    assert rec.arrived.all()
    goals = np.array([p.end_xy for p in setup.paths]).T
    assert np.abs(poses[:2] - goals).max() < 0.02


@pytest.mark.parametrize("preset", ["paper", "gternal"])
def test_orca_swap_avoids_and_arrives(preset):
    sc = _swap(preset)
    d, rec, _, setup = _loop(sc, make_controller(sc, name="orca"))
    r_s = setup.params.safe_radius_m
    # ORCA is holonomic: the unicycle follows its velocity only approximately (measured:
    # 0.1994 m for R_s = 0.2 m, 0.0779 m for 0.08 m, where R_s is the GRITSBot's collider
    # diameter: the Robotarium would count that as a collision)
    assert d.min() >= 0.95 * r_s
    assert d[0] > 1.5
    assert d.min() < r_s * 1.5
    assert rec.arrived.all()


def test_without_avoidance_the_swap_collides():
    """The control case: the baselines' nominal path following alone."""
    from setbased.baselines.unicycle import PathNominal
    from setbased.contract import FleetCommand
    from setbased.platforms.unicycle import si_to_uni

    sc = _swap("gternal")

    class Nominal:
        def __init__(self):
            self.nominal = PathNominal(build(sc))

        def step(self, obs):
            dxi = self.nominal(obs.poses)
            cmd = si_to_uni(dxi, obs.poses.T)
            return FleetCommand(cmd[0], cmd[1]), self.nominal

    d, _, _, setup = _loop(sc, Nominal())
    assert d.min() < 0.5 * setup.params.safe_radius_m


def test_reduced_qp_equals_the_full_rps_qp():
    """Pruned pairs and per-group QPs give the rps QP's solution (all pairs, one QP), over
    random crowds; enough examples must have a binding pair constraint, a pruned pair and
    several groups."""
    reached = {"binding": 0, "pruned": 0, "groups": 0}

    @settings(max_examples=60, deadline=None)
    @given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 9), spread=st.floats(0.3, 1.5))
    def check(seed, n, spread):
        binding, pruned, groups = _compare_qps(seed, n, spread)
        reached["binding"] += binding
        reached["pruned"] += pruned
        reached["groups"] += groups > 1

    check()
    assert min(reached.values()) >= 10, reached


def _compare_qps(seed, n, spread):
    from qpsolvers import solve_qp

    rng = np.random.default_rng(seed)
    sc = _swap("gternal")
    ctl = BarrierController(sc)
    poses = np.empty((n, 3))
    k = 0
    for _ in range(2000):  # positions pairwise outside the certificate's radius, in the arena
        p = rng.uniform([-spread, -0.8 * min(spread, 1.0)], [spread, 0.8 * min(spread, 1.0)])
        if k == 0 or np.min(np.hypot(*(poses[:k, :2] - p).T)) > ctl.radius_si + 0.01:
            poses[k, :2], poses[k, 2] = p, rng.uniform(-np.pi, np.pi)
            k += 1
            if k == n:
                break
    n = k  # as many as fit
    poses = poses[:n]
    dxu = np.vstack((rng.uniform(-0.2, 0.2, n), rng.uniform(-2, 2, n)))
    fast, rows, groups, failed = ctl.certify(dxu, poses)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    d = ctl.d
    pts = np.vstack((poses[:, 0] + d * c, poses[:, 1] + d * s))
    vhat = np.vstack((c * dxu[0] - d * s * dxu[1], s * dxu[0] + d * c * dxu[1]))
    all_pairs = np.array([(i, j) for i in range(n) for j in range(i + 1, n)])
    G, h = barrier_qp_rows(
        pts,
        radius_m=ctl.radius_si,
        gain=ctl.gain,
        magnitude_limit_mps=ctl.limit,
        boundary=ctl.boundary,
        pairs=all_pairs,
    )
    sol = solve_qp(2 * np.eye(2 * n), -2 * vhat.T.reshape(-1), G, h, solver="daqp")
    assert sol is not None
    assert not failed
    v = sol.reshape(n, 2).T
    full = np.vstack((c * v[0] + s * v[1], (-s * v[0] + c * v[1]) / d))
    np.testing.assert_allclose(fast, full, atol=1e-7)
    # and the full QP's solution satisfies every row of the barrier certificate
    assert np.all(G @ sol <= h + 1e-9)
    pair_slack = h[: len(all_pairs)] - G[: len(all_pairs)] @ sol
    binding = bool(np.any(pair_slack < 1e-6))
    return binding, rows < len(all_pairs), groups


def test_make_controller_errors():
    from setbased.errors import InvalidParameterError

    sc = _swap("paper")
    with pytest.raises(InvalidParameterError, match="not a unicycle baseline"):
        make_controller(sc, name="vo")
    with pytest.raises(InvalidParameterError, match="not a unicycle baseline"):
        make_controller(sc)  # the scenario's controller is the set-based one
    with pytest.raises(InvalidParameterError, match="safety_radius_m"):
        BarrierController(sc, safety_radius_m=-1.0)
