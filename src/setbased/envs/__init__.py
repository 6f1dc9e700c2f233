"""Gymnasium environments, one per platform, each a thin shell over the platform contract.

``ArmEnv`` (DH arms), ``ArmModelEnv`` (arms from a model file through MuJoCo), ``VesselEnv``
and ``FleetEnv`` take a scenario (model, built-in name or path), build the platform's
:class:`~setbased.contract.Assembly` on ``reset(seed=...)`` from a start perturbed with the
env's seeded generator, and apply each action as the platform's command record through the
plant. Importing this package registers them with Gymnasium (ids ``setbased/Arm-v0``,
``setbased/ArmModel-v0``, ``setbased/Vessel-v0``, ``setbased/Fleet-v0``)::

    import gymnasium as gym
    import setbased.envs  # registers the ids

    env = gym.make("setbased/Arm-v0", scenario="ur5-column")
    env = gym.make("setbased/ArmModel-v0", scenario="panda-crate")

(``gym.make("setbased.envs:setbased/Arm-v0", ...)`` imports the package itself.) Needs the
``gymnasium`` package (a base dependency).
"""

from __future__ import annotations

import gymnasium

from setbased.envs.arm import ArmEnv
from setbased.envs.arm_model import ArmModelEnv
from setbased.envs.base import ContractEnv, EnvSession, open_session
from setbased.envs.fleet import FleetEnv
from setbased.envs.vessel import VesselEnv

__all__ = [
    "ENV_IDS",
    "ArmEnv",
    "ArmModelEnv",
    "ContractEnv",
    "EnvSession",
    "FleetEnv",
    "VesselEnv",
    "open_session",
]

#: Gymnasium id -> env class (each class's ``env_id``).
ENV_IDS: dict[str, type[ArmEnv] | type[ArmModelEnv] | type[VesselEnv] | type[FleetEnv]] = {
    cls.env_id: cls for cls in (ArmEnv, ArmModelEnv, VesselEnv, FleetEnv)
}


def _register() -> None:
    # Gymnasium's entry points are "module:attribute" strings (its own lazy convention).
    for env_id, cls in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=f"{cls.__module__}:{cls.__name__}")


_register()
