"""The platform registry: one typed object per platform, and the platform's one name.

A :class:`Platform` holds everything the rest of the library needs to know about one robot
type: its name (``"arm"``, ``"vessel"``, ``"unicycle"``: the ``platform`` key of a scenario
file, the ``platform`` metric, the registry key), its scenario schema, and its functions
(``build`` a controller, plant and initial state; ``simulate``; ``check`` a scenario without
running; ``compute_metrics``; ``save_series``; ``write_figures``; its ``benchmarks``).

The registry :data:`PLATFORMS` maps each name to a typed loader (``arm_platform()`` ...) that
imports the platform's modules on first use, so ``setbased --help`` and ``setbased
validate`` import only what they touch. Code that does not know which platform it holds (the
runner, the CLI, ``setbased bench``) sees a :class:`RegisteredPlatform`, whose methods take
the scenario as ``object`` and check it against the schema before calling the typed
functions; code that does (a Gymnasium env, a user) calls the typed loader and gets
``Platform[ArmScenario, ArmResult, ...]``.

Layering: this module sits above ``sim``, ``plotting`` and ``bench`` (its loaders import
them, lazily) and below the shells (``sim.runner``, ``scenarios`` loading, ``envs``,
``cli``); see ``tests/test_layering.py``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Generic, Protocol, TypeVar

from setbased.errors import InvalidParameterError

if TYPE_CHECKING:
    from setbased.contract import (
        ProgressFn,
    )
    from setbased.scenarios.arm import ArmScenario
    from setbased.scenarios.arm_model import ArmModelScenario
    from setbased.scenarios.base import StrictModel
    from setbased.scenarios.unicycle import UnicycleScenario
    from setbased.scenarios.vessel import VesselScenario
    from setbased.sim.arm import ArmResult
    from setbased.sim.arm_model import MjArmResult
    from setbased.sim.results import JsonValue, Metrics
    from setbased.sim.unicycle import UnicycleResult
    from setbased.sim.vessel import VesselResult

__all__ = [
    "PLATFORMS",
    "BenchFn",
    "BuildFn",
    "Platform",
    "RegisteredPlatform",
    "RunOutput",
    "SimulateFn",
    "WriteFiguresFn",
    "arm_model_platform",
    "arm_platform",
    "get_platform",
    "lazy_bench",
    "platform_names",
    "platform_of",
    "unicycle_platform",
    "vessel_platform",
]

ScenarioT = TypeVar("ScenarioT", bound="StrictModel")
ResultT = TypeVar("ResultT")
AssemblyT = TypeVar("AssemblyT")
ScenarioT_contra = TypeVar("ScenarioT_contra", bound="StrictModel", contravariant=True)
ResultT_co = TypeVar("ResultT_co", covariant=True)
ResultT_contra = TypeVar("ResultT_contra", contravariant=True)


class SimulateFn(Protocol[ScenarioT_contra, ResultT_co]):
    """``simulate(scenario, *, progress=None) -> result``."""

    def __call__(
        self, scenario: ScenarioT_contra, /, *, progress: ProgressFn | None = None
    ) -> ResultT_co: ...


class WriteFiguresFn(Protocol[ResultT_contra]):
    """``write_figures(result, out_dir, *, animate) -> written files``."""

    def __call__(
        self, result: ResultT_contra, out_dir: Path, /, *, animate: bool
    ) -> list[Path]: ...


class BenchFn(Protocol):
    """One ``setbased bench`` target: ``run(*, steps, agents) -> figures``."""

    def __call__(self, *, steps: int | None, agents: int | None) -> dict[str, JsonValue]: ...


#: ``build(scenario) -> Assembly`` (the scenario's own controller; a baseline is chosen by
#: the scenario's ``controller`` key or by calling the platform module's ``build`` with
#: ``controller=``).
BuildFn = Callable[[ScenarioT], AssemblyT]


@dataclass(frozen=True)
class RunOutput:
    """What ``run_to_directory`` produced.

    Attributes:
        metrics: The metrics written to ``metrics.json``.
        files: Every file written, ``metrics.json`` first.
        result: The platform's typed result.
    """

    metrics: Metrics
    files: tuple[Path, ...]
    result: object


@dataclass(frozen=True)
class Platform(Generic[ScenarioT, ResultT, AssemblyT]):
    """One platform: its name, scenario schema and functions (typed end to end).

    Attributes:
        name: The platform's one name (scenario ``platform`` key, ``platform`` metric).
        schema: The scenario model class (pydantic).
        simulate: Runs a validated scenario and returns the typed result.
        check: The checks ``simulate`` makes before its first step, without running.
        compute_metrics: The JSON-ready metrics of a result (``metrics.json``).
        save_series: Writes the recorded series into a directory; returns the files.
        write_figures: Writes the figures (and, with ``animate``, a GIF); returns the files.
        benchmarks: ``setbased bench`` targets of this platform, name -> function.
        build: ``build(scenario) -> Assembly(controller, plant, state0, dt_s, steps)``; None
            while a platform has none yet.
    """

    name: str
    schema: type[ScenarioT]
    simulate: SimulateFn[ScenarioT, ResultT]
    check: Callable[[ScenarioT], None]
    compute_metrics: Callable[[ResultT], Metrics]
    save_series: Callable[[ResultT, Path], list[Path]]
    write_figures: WriteFiguresFn[ResultT]
    benchmarks: Mapping[str, BenchFn] = field(default_factory=dict)
    build: BuildFn[ScenarioT, AssemblyT] | None = None

    def accept(self, scenario: object) -> ScenarioT:
        """``scenario`` as this platform's scenario model.

        Raises:
            InvalidParameterError: it is not one (naming its ``platform``).
        """
        if isinstance(scenario, self.schema):
            return scenario
        raise InvalidParameterError(
            "scenario.platform",
            getattr(scenario, "platform", type(scenario).__name__),
            f"is not a scenario of platform {self.name!r}",
        )

    def validate(self, data: Mapping[str, object], /) -> ScenarioT:
        """Validate a parsed scenario mapping with the schema (pydantic errors propagate)."""
        return self.schema.model_validate(data)

    def check_scenario(self, scenario: object, /) -> None:
        """:attr:`check` on a scenario of unknown type (checked against the schema first)."""
        self.check(self.accept(scenario))

    def simulate_scenario(
        self, scenario: object, /, *, progress: ProgressFn | None = None
    ) -> ResultT:
        """:attr:`simulate` on a scenario of unknown type (checked against the schema first)."""
        return self.simulate(self.accept(scenario), progress=progress)

    def run_to_directory(
        self,
        scenario: object,
        out_dir: Path,
        /,
        *,
        animate: bool = False,
        figures: bool = True,
        progress: ProgressFn | None = None,
    ) -> RunOutput:
        """Simulate and write ``metrics.json``, the series and (optionally) the figures."""
        from setbased.sim.metrics import write_metrics_json
        from setbased.sim.outputs import staged_directory

        model = self.accept(scenario)
        with staged_directory(out_dir) as stage:  # nothing appears in out_dir unless all succeeds
            result = self.simulate(model, progress=progress)
            metrics = self.compute_metrics(result)
            files = [write_metrics_json(metrics, stage / "metrics.json")]
            files.extend(self.save_series(result, stage))
            if figures or animate:
                files.extend(self.write_figures(result, stage, animate=animate))
        files = [out_dir / f.relative_to(stage) for f in files]
        return RunOutput(metrics=metrics, files=tuple(files), result=result)


class RegisteredPlatform(Protocol):
    """A platform seen by code that does not know which one it holds (runner, CLI, bench)."""

    @property
    def name(self) -> str: ...

    @property
    def schema(self) -> type[StrictModel]: ...

    @property
    def benchmarks(self) -> Mapping[str, BenchFn]: ...

    def validate(self, data: Mapping[str, object], /) -> StrictModel: ...

    def check_scenario(self, scenario: object, /) -> None: ...

    def simulate_scenario(
        self, scenario: object, /, *, progress: ProgressFn | None = None
    ) -> object: ...

    def run_to_directory(
        self,
        scenario: object,
        out_dir: Path,
        /,
        *,
        animate: bool = False,
        figures: bool = True,
        progress: ProgressFn | None = None,
    ) -> RunOutput: ...


def lazy_bench(module: str) -> BenchFn:
    """The ``setbased bench`` target ``module.run``, imported only when the benchmark runs."""

    def run(*, steps: int | None, agents: int | None) -> dict[str, JsonValue]:
        figures: dict[str, JsonValue] = importlib.import_module(module).run(
            steps=steps, agents=agents
        )
        return figures

    return run


# --- the three platforms -------------------------------------------------------------------
# Each loader imports its platform's simulation module and schema on first call; figures and
# benchmarks go through small wrappers that import matplotlib and the bench code only when
# they run.

if TYPE_CHECKING:
    # Each platform's concrete Assembly type (its own plant state and controller record).
    from setbased.sim.arm import ArmAssembly
    from setbased.sim.arm_model import MjArmAssembly
    from setbased.sim.unicycle import FleetAssembly
    from setbased.sim.vessel import VesselAssembly


def _arm_figures(result: ArmResult, out_dir: Path, /, *, animate: bool) -> list[Path]:
    from setbased.plotting.arm import write_figures

    return write_figures(result, out_dir, animate=animate)


@cache
def arm_platform() -> Platform[ArmScenario, ArmResult, ArmAssembly]:
    """The UR5 / DH-chain arm (Sections 3-4)."""
    from setbased.scenarios.arm import ArmScenario
    from setbased.sim import arm

    return Platform(
        name="arm",
        schema=ArmScenario,
        simulate=arm.simulate,
        check=arm.check,
        compute_metrics=arm.compute_metrics,
        save_series=arm.save_series,
        write_figures=_arm_figures,
        benchmarks={
            "ur5-column": lazy_bench("setbased.bench.arm"),
            "arm-model": lazy_bench("setbased.bench.arm_model"),
        },
        build=arm.build,
    )


def _arm_model_figures(result: MjArmResult, out_dir: Path, /, *, animate: bool) -> list[Path]:
    from setbased.plotting.arm_model import write_figures

    return write_figures(result, out_dir, animate=animate)


@cache
def arm_model_platform() -> Platform[ArmModelScenario, MjArmResult, MjArmAssembly]:
    """An arm from a model file (MJCF / URDF through MuJoCo): the ``arm`` platform's second
    schema, chosen by a ``[model]`` table in the scenario file (see :func:`platform_of`)."""
    from setbased.scenarios.arm_model import ArmModelScenario
    from setbased.sim import arm_model

    return Platform(
        name="arm",
        schema=ArmModelScenario,
        simulate=arm_model.simulate,
        check=arm_model.check,
        compute_metrics=arm_model.compute_metrics,
        save_series=arm_model.save_series,
        write_figures=_arm_model_figures,
        build=arm_model.build,
    )


def _vessel_figures(result: VesselResult, out_dir: Path, /, *, animate: bool) -> list[Path]:
    from setbased.plotting.vessel import write_figures

    return write_figures(result, out_dir, animate=animate)


@cache
def vessel_platform() -> Platform[VesselScenario, VesselResult, VesselAssembly]:
    """The surface vessel (Sections 5-7)."""
    from setbased.scenarios.vessel import VesselScenario
    from setbased.sim import vessel

    return Platform(
        name="vessel",
        schema=VesselScenario,
        simulate=vessel.simulate,
        check=vessel.check,
        compute_metrics=vessel.compute_metrics,
        save_series=vessel.save_series,
        write_figures=_vessel_figures,
        benchmarks={
            "vessel": lazy_bench("setbased.bench.vessel"),
            "vessel-batch": lazy_bench("setbased.bench.vessel_batch"),
        },
        build=vessel.build,
    )


def _unicycle_figures(result: UnicycleResult, out_dir: Path, /, *, animate: bool) -> list[Path]:
    from setbased.plotting.unicycle import write_figures

    return write_figures(result, out_dir, animate=animate)


@cache
def unicycle_platform() -> Platform[UnicycleScenario, UnicycleResult, FleetAssembly]:
    """Fleets of unicycles: the Robotarium and open-plane crowds (Sections 8-9)."""
    from setbased.scenarios.unicycle import UnicycleScenario
    from setbased.sim import unicycle as unicycle_sim

    return Platform(
        name="unicycle",
        schema=UnicycleScenario,
        simulate=unicycle_sim.simulate,
        check=unicycle_sim.check,
        compute_metrics=unicycle_sim.compute_metrics,
        save_series=unicycle_sim.save_series,
        write_figures=_unicycle_figures,
        benchmarks={"unicycle-crowd": lazy_bench("setbased.bench.unicycle")},
        build=unicycle_sim.build,
    )


#: platform name -> its typed loader (the one registry).
PLATFORMS: Mapping[str, Callable[[], RegisteredPlatform]] = {
    "arm": arm_platform,
    "vessel": vessel_platform,
    "unicycle": unicycle_platform,
}


def platform_names() -> tuple[str, ...]:
    """The registered platform names, sorted."""
    return tuple(sorted(PLATFORMS))


def platform_of(scenario: object) -> RegisteredPlatform:
    """The platform that runs a validated ``scenario`` (an arm with a ``model`` table runs on
    the model-file arm, :func:`arm_model_platform`).

    Raises:
        InvalidParameterError: ``scenario.platform`` is not a known platform.
    """
    name = getattr(scenario, "platform", None)
    if name == "arm" and hasattr(scenario, "model"):
        return arm_model_platform()
    return get_platform(name if isinstance(name, str) else None)


def get_platform(name: object) -> RegisteredPlatform:
    """The platform called ``name`` (loaded on first use).

    Raises:
        InvalidParameterError: no platform has that name (the known ones are listed).
    """
    loader = PLATFORMS.get(name) if isinstance(name, str) else None
    if loader is None:
        known = ", ".join(platform_names())
        raise InvalidParameterError("platform", name, f"is not a known platform (known: {known})")
    return loader()
