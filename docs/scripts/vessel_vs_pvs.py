"""One closed-loop vessel step: setbased beside PythonVehicleSimulator, in the same process.

PythonVehicleSimulator (Fossen, cybergalactic/PythonVehicleSimulator) is not on PyPI, so it
is not a dependency of the project: point ``--pvs`` at the ``src`` folder of a checkout. The
script alternates the two, ``--repeats`` times each, and prints the medians:

* setbased: ``setbased.bench.vessel.run`` (guidance with the tangent cone and the avoidance
  law, heading autopilot and surge controller, one RK4 step of the 3-DOF Gunnerus model,
  recording): the default path (``simulate(scenario)``, the compiled loop; per step: a whole
  run's wall time over its steps, median of its runs), the reference Python loop (median of
  its timed steps) and, within it, the ``VesselGuidanceController.step`` call alone;
* PVS: ``mainLoop.simulate`` of the Otter USV with its heading autopilot (its own loop and
  recording, as a PVS user runs it), wall time divided by its number of steps, and the same
  loop's body without the recording (autopilot, ``dynamics`` and Euler integration).

Usage::

    python docs/scripts/vessel_vs_pvs.py --pvs ../PythonVehicleSimulator/src --repeats 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time


def _pvs_own_loop(n_steps: int) -> float:
    from python_vehicle_simulator.lib.mainLoop import simulate
    from python_vehicle_simulator.vehicles.otter import otter

    vehicle = otter("headingAutopilot", 100.0, 0.3, -30.0, 200.0)
    t0 = time.perf_counter()
    simulate(n_steps, 0.02, vehicle)
    return (time.perf_counter() - t0) / (n_steps + 1) * 1e6


def _pvs_loop_body(n_steps: int) -> float:
    import numpy as np
    from python_vehicle_simulator.lib.gnc import attitudeEuler
    from python_vehicle_simulator.vehicles.otter import otter

    vehicle = otter("headingAutopilot", 100.0, 0.3, -30.0, 200.0)
    eta = np.zeros(6)
    nu, u_actual = vehicle.nu, vehicle.u_actual
    dt = 0.02
    t0 = time.perf_counter()
    for _ in range(n_steps):
        u_control = vehicle.headingAutopilot(eta, nu, dt)
        nu, u_actual = vehicle.dynamics(eta, nu, u_actual, u_control, dt)
        eta = attitudeEuler(eta, nu, dt)
    return (time.perf_counter() - t0) / n_steps * 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pvs", required=True, help="the src folder of a PVS checkout")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--pvs-steps", type=int, default=2000)
    args = parser.parse_args()
    sys.path.insert(0, args.pvs)
    from setbased.bench.vessel import run

    runs: dict[str, list[float]] = {
        "setbased": [], "setbased_reference": [], "setbased_controller": [],
        "pvs_own_loop": [], "pvs_loop_body": [],
    }  # fmt: skip
    for _ in range(args.repeats):  # alternating: each repeat times all of them
        figures = run()
        runs["setbased"].append(float(figures["median_us"]))
        runs["setbased_reference"].append(float(figures["reference_median_us"]))
        runs["setbased_controller"].append(float(figures["controller_median_us"]))
        runs["pvs_own_loop"].append(_pvs_own_loop(args.pvs_steps))
        runs["pvs_loop_body"].append(_pvs_loop_body(args.pvs_steps))
    med = {name: statistics.median(values) for name, values in runs.items()}
    out: dict[str, object] = {
        "setbased_step_median_us": med["setbased"],
        "setbased_reference_step_median_us": med["setbased_reference"],
        "setbased_controller_step_median_us": med["setbased_controller"],
        "pvs_own_loop_us": med["pvs_own_loop"],
        "pvs_loop_body_us": med["pvs_loop_body"],
        "pvs_steps": args.pvs_steps,
        "repeats": args.repeats,
        "speedup_vs_own_loop": med["pvs_own_loop"] / med["setbased"],
        "speedup_vs_loop_body": med["pvs_loop_body"] / med["setbased"],
        "reference_speedup_vs_own_loop": med["pvs_own_loop"] / med["setbased_reference"],
        "reference_speedup_vs_loop_body": med["pvs_loop_body"] / med["setbased_reference"],
        "runs": runs,
    }
    sys.stdout.write(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
