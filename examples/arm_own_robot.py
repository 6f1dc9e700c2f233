"""Bring your own robot: an MJCF (or URDF) file, whole-body collision pairs, the loop.

Writes the project's 7-DOF arm with a table and a box as an MJCF file (your own model file
goes here instead), keeps every link 3 cm from the obstacles and the wrist 1 cm from the
shoulder, and drives the hand past the box (its forearm slides along the box) to within 2 cm
of a goal in 6 s.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from setbased.arm import MjArm, MjArmController, self_pairs, whole_body_pairs
from setbased.arm.mjrobots import arm7_mjcf
from setbased.contract import ArmObservation

SCENE = """<geom name="table" type="plane" size="1 1 0.01"/>
<geom name="box" type="box" size="0.08 0.08 0.08" pos="0.45 -0.05 0.38"/></worldbody>"""


def main() -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:  # your own file goes here instead
        path = Path(tmp) / "my_robot.xml"
        path.write_text(arm7_mjcf().replace("</worldbody>", SCENE, 1))
        arm = MjArm.from_file(path)  # MJCF or URDF; limits come from the model
    obstacles = [arm.geom_id("table"), arm.geom_id("box")]
    pairs = whole_body_pairs(arm, obstacles, safe_distance_m=0.03)
    pairs += self_pairs(arm, [("link1", "link6")], safe_distance_m=0.01)
    controller = MjArmController(
        arm, site="ee", goal_m=[0.45, 0.30, 0.45], pairs=pairs, gain_per_s=2.0, dt_s=0.008
    )

    q = np.array([-0.8093, 0.4743, -0.5929, 1.6262, -1.2433, -1.4837, 0.0])
    controller.check_start(q)
    closest = np.inf
    for k in range(750):
        command, record = controller.step(ArmObservation(t_s=k * 0.008, q_rad=q))
        q = q + 0.008 * command.q_dot_radps
        measured = record.pair_distance_m[record.measured]
        closest = min(closest, float(measured.min()) if measured.size else closest)
    result = {
        "pairs": float(len(pairs)),
        "closest_m": closest,
        "goal_error_m": record.position_error_m,
    }
    print(
        f"{len(pairs)} pairs, closest {closest:.3f} m, goal error {record.position_error_m:.4f} m"
    )
    return result


if __name__ == "__main__":
    main()
