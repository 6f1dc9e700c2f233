"""The set-based vessel guidance as a controller a user can run on a real ship.

:class:`VesselGuidanceController` (``step(VesselObservation) -> (VesselCommand, record)``)
holds the paper's guidance (LOS (28), Algorithms 3-5, merging, side-slip filter, currents);
the simulator (:mod:`setbased.sim.vessel`) runs the same object.
"""

from setbased.vessel.controller import (
    IslandSpec,
    TargetSpec,
    VesselGuidanceController,
    VesselGuidanceParams,
    VesselGuidanceRecord,
    remap_active,
)

__all__ = [
    "IslandSpec",
    "TargetSpec",
    "VesselGuidanceController",
    "VesselGuidanceParams",
    "VesselGuidanceRecord",
    "remap_active",
]
