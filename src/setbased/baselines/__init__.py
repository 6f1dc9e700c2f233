"""The methods people use instead, as controllers of the platform contract.

Every baseline implements :class:`setbased.contract.Controller` with the platform's
observation and command records, so a simulator, a campaign or a user's own loop runs it
exactly like the set-based controller. Names (a scenario's top-level ``controller`` key, a
campaign's ``controllers`` list):

* arm: ``"mink"`` (:class:`~setbased.baselines.arm.MinkController`);
* vessel: ``"none"`` (LOS path following, no avoidance), ``"vo"`` (Kuwata et al. 2014),
  ``"sbmpc"`` (Johansen et al. 2016) (:mod:`setbased.baselines.vessel`);
* unicycle: ``"barrier"`` (the Robotarium's barrier certificates with the arena boundary),
  ``"orca"`` (ORCA through pyrvo) (:mod:`setbased.baselines.unicycle`).

``"setbased"`` is the paper's method and is built by the platform itself. Sources and
parameters: ``docs/baselines.md`` and each module's docstring.
"""

from __future__ import annotations

import inspect
import typing

from setbased import errors

__all__ = ["BASELINES", "make_controller"]

#: Baseline names per platform.
BASELINES: dict[str, tuple[str, ...]] = {
    "arm": ("mink",),
    "vessel": ("none", "vo", "sbmpc"),
    "unicycle": ("barrier", "orca"),
}


def make_controller(
    scenario: typing.Any, *, name: str | None = None, **options: typing.Any
) -> typing.Any:
    """The baseline controller ``name`` (default: the scenario's top-level ``controller``
    string) for a validated scenario.

    Args:
        scenario: An arm, vessel or unicycle scenario model.
        name: Baseline name (see :data:`BASELINES`); None reads ``scenario.controller``.
        options: Keyword options of the baseline's constructor.

    Raises:
        InvalidParameterError: unknown platform or name, or ``"setbased"`` (the platform
            builds the set-based controller itself).
    """
    platform = getattr(scenario, "platform", None)
    if platform not in BASELINES:
        raise errors.InvalidParameterError("scenario.platform", platform, "is not a known platform")
    if name is None:
        key = getattr(scenario, "controller_name", None) or getattr(scenario, "controller", None)
        name = key if isinstance(key, str) else "setbased"
    if name not in BASELINES[platform]:
        known = ", ".join(BASELINES[platform])
        raise errors.InvalidParameterError(
            "controller", name, f"is not a {platform} baseline (baselines: {known})"
        )
    if platform == "arm":
        if hasattr(scenario, "model"):  # a model-file arm scenario (scenarios.arm_model)
            from setbased.sim.arm_model_mink import MinkArmController
            from setbased.sim.arm_model_scene import build_scene

            if options:
                raise errors.InvalidParameterError(
                    "options", sorted(options), "the model-file arm's mink takes no options"
                )
            return MinkArmController.from_scene(build_scene(scenario), scenario)
        from setbased.baselines.arm import MinkController

        return _make(MinkController, scenario, options)
    if platform == "vessel":
        from setbased.baselines.vessel import (
            LosController,
            SbMpcController,
            VelocityObstacleController,
        )

        cls = {"none": LosController, "vo": VelocityObstacleController, "sbmpc": SbMpcController}
        return _make(cls[name], scenario, options)
    from setbased.baselines.unicycle import BarrierController, OrcaController

    return _make(BarrierController if name == "barrier" else OrcaController, scenario, options)


def _make(cls: typing.Any, scenario: typing.Any, options: dict[str, typing.Any]) -> typing.Any:
    """``cls(scenario, **options)``; an option ``cls`` does not take is the caller's error."""
    try:
        inspect.signature(cls).bind(scenario, **options)
    except TypeError:
        taken = [
            p.name
            for p in inspect.signature(cls).parameters.values()
            if p.kind is inspect.Parameter.KEYWORD_ONLY
        ]
        raise errors.InvalidParameterError(
            "options",
            sorted(options),
            f"not options of {cls.__name__} (it takes: {', '.join(taken) or 'none'})",
        ) from None
    return cls(scenario, **options)
