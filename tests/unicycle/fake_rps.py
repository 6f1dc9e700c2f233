"""A tiny stand-in for the Robotarium's ``rps`` package, written into a temporary directory.

It enforces the simulator's call protocol (``get_poses`` once per ``step``, ``step`` only after
``get_poses``, velocities of shape (2, N) for ``np.arange(N)``), integrates like the reference
(per-wheel clipping, forward Euler, 0.033 s) and writes a JSON log of the calls.
"""

from __future__ import annotations

from pathlib import Path

ROBOTARIUM = """
import json, os
import numpy as np

class Robotarium:
    def __init__(self, number_of_robots=-1, show_figure=True, sim_in_real_time=True,
                 initial_conditions=np.array([])):
        ic = np.asarray(initial_conditions, dtype=float)
        assert ic.shape == (3, number_of_robots), ic.shape
        assert 0 < number_of_robots <= 20
        self.n = number_of_robots
        self.poses = ic.copy()
        self.log = {"n": self.n, "show_figure": show_figure, "sim_in_real_time": sim_in_real_time,
                    "get_poses": 0, "steps": 0, "debug": 0, "set_velocities": 0}
        self._got = False
        self._vel = np.zeros((2, self.n))

    def get_poses(self):
        assert not self._got, "get_poses called twice without step()"
        self._got = True
        self.log["get_poses"] += 1
        return self.poses.copy()

    def set_velocities(self, ids, velocities):
        ids = np.asarray(ids)
        assert np.array_equal(ids, np.arange(self.n)), ids
        v = np.asarray(velocities, dtype=float)
        assert v.shape == (2, self.n), v.shape
        assert np.all(np.isfinite(v))
        self._vel = v.copy()
        self.log["set_velocities"] += 1

    def step(self):
        assert self._got, "step() called without get_poses()"
        self._got = False
        assert self.log["debug"] == 0, "step() after debug()"
        r, L, lim, dt = 0.016, 0.11, 12.5, 0.033
        left = np.clip((self._vel[0] - 0.5 * L * self._vel[1]) / r, -lim, lim)
        right = np.clip((self._vel[0] + 0.5 * L * self._vel[1]) / r, -lim, lim)
        v, w = 0.5 * r * (left + right), r * (right - left) / L
        th = self.poses[2]
        self.poses = np.array([self.poses[0] + v * np.cos(th) * dt,
                               self.poses[1] + v * np.sin(th) * dt, th + w * dt])
        self.poses[2] = np.arctan2(np.sin(self.poses[2]), np.cos(self.poses[2]))
        self.log["steps"] += 1

    def debug(self):
        self.log["debug"] += 1
        self.log["final_poses"] = self.poses.tolist()
        with open(os.environ["FAKE_RPS_LOG"], "w") as fh:
            json.dump(self.log, fh)
"""

TRANSFORMATIONS = """
import numpy as np

def create_si_to_uni_dynamics(linear_velocity_gain=1, angular_velocity_limit=np.pi):
    def si_to_uni_dyn(dxi, poses):
        c, s = np.cos(poses[2]), np.sin(poses[2])
        along = dxi[0] * c + dxi[1] * s
        left = -dxi[0] * s + dxi[1] * c
        return np.vstack((linear_velocity_gain * along,
                          angular_velocity_limit * np.arctan2(left, along) / (np.pi / 2)))
    return si_to_uni_dyn
"""


def write_fake_rps(root: Path) -> Path:
    """Write the package ``rps`` under ``root`` and return ``root``."""
    pkg = root / "rps"
    (pkg / "utilities").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "robotarium.py").write_text(ROBOTARIUM)
    (pkg / "utilities" / "__init__.py").write_text("")
    (pkg / "utilities" / "transformations.py").write_text(TRANSFORMATIONS)
    return root
