"""The one Gymnasium shell over the platform contract; each platform's env fills in five hooks.

``reset(seed=...)`` perturbs the scenario's start with the env's seeded generator
(``self.np_random``), builds the platform's :class:`~setbased.contract.Assembly` from it with
the platform's ``build`` (the registry's, or the one given), and observes ``state0``.
``step(action)`` turns the action into the platform's command record, advances the plant by
one control period and observes the new state: the same ``observe -> command -> plant.step``
order as :func:`setbased.sim.loop.run_loop`, so a policy that returns the Assembly's own
controller's command reproduces the simulator's trajectory (tested).

A platform env supplies: the scenario schema, how to perturb a start, how to encode an
observation record as an array and an action as a command record (and back), the reward and
termination, and a drawing for ``render_mode="rgb_array"``. Nothing else: if an env needed
code the simulator does not share, the contract would be wrong.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Generic, TypeVar, cast

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pydantic import ValidationError as PydanticValidationError

from setbased._validation import FloatArray
from setbased.contract import Assembly, Controller
from setbased.errors import (
    InvalidParameterError,
    SetbasedError,
    UnsafeStartError,
)
from setbased.scenarios.base import StrictModel, read_scenario

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

__all__ = [
    "ContractEnv",
    "EnvSession",
    "float_box",
    "missing_build",
    "nonnegative",
    "open_session",
    "revalidate",
]

ScenarioT = TypeVar("ScenarioT", bound=StrictModel)
ObsT = TypeVar("ObsT")
CmdT = TypeVar("CmdT")
StateT = TypeVar("StateT")
RecT = TypeVar("RecT")

#: Draws of the perturbation tried before ``reset`` gives up on an unsafe start.
START_ATTEMPTS = 20

#: Each platform env by its scenario schema (filled as the env classes are defined), so that
#: an env given another env's scenario names the env that takes it.
_ENV_OF_SCHEMA: dict[type, type[ContractEnv[Any, Any, Any]]] = {}


@dataclass(frozen=True)
class EnvSession(Generic[ObsT, CmdT]):
    """One episode of an :class:`~setbased.contract.Assembly`, its plant state kept inside.

    Attributes:
        controller: The Assembly's controller (reset), for a policy that wants it.
        observation0: The observation of ``state0`` at t = 0.
        advance: ``advance(command) -> observation``: one control period of the plant.
        dt_s: Control period [s].
        steps: Episode length (the Assembly's ``steps``).
    """

    controller: Controller[ObsT, CmdT, object]
    observation0: ObsT
    advance: Callable[[CmdT], ObsT]
    dt_s: float
    steps: int


def open_session(assembly: Assembly[StateT, ObsT, CmdT, RecT]) -> EnvSession[ObsT, CmdT]:
    """Start an episode of ``assembly`` (its plant state lives in the returned closure)."""
    plant = assembly.plant
    dt_s = assembly.dt_s
    state = assembly.state0
    k = 0

    def advance(command: CmdT) -> ObsT:
        nonlocal state, k
        state = plant.step(state, command, dt_s)
        k += 1
        return plant.observe(state, k * dt_s)

    assembly.controller.reset()
    return EnvSession(
        controller=assembly.controller,
        observation0=plant.observe(state, 0.0),
        advance=advance,
        dt_s=dt_s,
        steps=assembly.steps,
    )


def revalidate(scenario: ScenarioT, updates: dict[str, object]) -> ScenarioT:
    """``scenario`` with top-level fields replaced, validated again by its schema.

    Raises:
        UnsafeStartError: the schema rejects the moved start (e.g. inside a safe radius).
    """
    data = scenario.model_dump()
    data.update(updates)
    try:
        return type(scenario).model_validate(data)
    except PydanticValidationError as exc:
        first = exc.errors()[0]
        field = ".".join(str(part) for part in first["loc"]) or next(iter(updates), "start")
        raise UnsafeStartError(field, updates.get(field), first["msg"]) from None


def _read(name: str | Path, schema: type[ScenarioT], env: str) -> ScenarioT:
    """The scenario ``name`` as ``schema``; a valid scenario of another kind says so (and
    which env takes it), not its schema errors.

    Read with :func:`~setbased.scenarios.loading.load_scenario` first, as ``setbased run``
    reads it (a model-file arm's relative ``model.file`` is taken from the scenario's
    directory); when that fails, :func:`read_scenario` reports ``schema``'s own errors.
    """
    from setbased.scenarios.loading import load_scenario

    try:
        other: object = load_scenario(name)
    except SetbasedError:
        return read_scenario(name, schema)  # raises the schema's errors (or reads it)
    if isinstance(other, schema):
        return other
    raise _wrong_kind(env, schema, other, str(name))


def _wrong_kind(env: str, schema: type, other: object, given: str) -> InvalidParameterError:
    """The error of ``env`` given ``other``, a scenario model of another kind."""
    right = _ENV_OF_SCHEMA.get(type(other))
    use = "" if right is None else f": use {right.__name__} ({right.env_id})"
    return InvalidParameterError(
        "scenario",
        given,
        f"{env} takes a {schema.__name__}, not a {type(other).__name__} "
        f"(platform '{getattr(other, 'platform', '?')}'){use}",
    )


def nonnegative(name: str, value: object) -> float:
    """``value`` as a finite float >= 0 (an env's keyword option).

    Raises:
        InvalidParameterError: not a number, NaN, infinite or negative.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidParameterError(name, value, "must be a number")
    number = float(value)
    if not np.isfinite(number) or number < 0.0:
        raise InvalidParameterError(name, value, "must be finite and >= 0")
    return number


def missing_build(platform: str) -> SetbasedError:
    """The error of an env whose platform registers no ``build`` yet."""
    return SetbasedError(f"the {platform} platform registers no build yet: pass build= to the env")


def float_box(low: FloatArray, high: FloatArray) -> spaces.Box[np.float64]:
    """The float64 box [low, high] (elementwise, of their shape)."""
    return cast("spaces.Box[np.float64]", spaces.Box(low, high, dtype=np.float64))


class ContractEnv(gym.Env[FloatArray, FloatArray], ABC, Generic[ScenarioT, ObsT, CmdT]):
    """A Gymnasium env over one platform's contract (see the module docstring).

    Args:
        scenario: A scenario model of the platform, or a built-in name / file path.
        build: ``build(scenario) -> Assembly``; None uses the platform registry's.
        render_mode: None or ``"rgb_array"``.
        normalize_actions: Actions in [-1, 1] scaled to the command limits (the default,
            what RL libraries expect); False takes the command in its own units, so that a
            command passes through bit for bit.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}

    #: The platform's scenario model class.
    schema: type[ScenarioT]
    #: The env's Gymnasium id (``setbased/<Name>-v0``).
    env_id: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        schema = cls.__dict__.get("schema")
        if isinstance(schema, type):
            _ENV_OF_SCHEMA[schema] = cls

    def __init__(
        self,
        scenario: ScenarioT | str | Path,
        *,
        build: Callable[[ScenarioT], Assembly[StateT, ObsT, CmdT, RecT]] | None = None,
        render_mode: str | None = None,
        normalize_actions: bool = True,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidParameterError("render_mode", render_mode, "must be None or 'rgb_array'")
        if isinstance(scenario, str | Path):
            scenario = _read(scenario, self.schema, type(self).__name__)
        elif not isinstance(scenario, self.schema):
            if type(scenario) in _ENV_OF_SCHEMA:  # another env's scenario: name that env
                name = type(scenario).__name__
                raise _wrong_kind(type(self).__name__, self.schema, scenario, name)
            raise InvalidParameterError(
                "scenario", type(scenario).__name__, f"must be a {self.schema.__name__}"
            )
        self.scenario: ScenarioT = scenario
        self.render_mode = render_mode
        self.normalize_actions = normalize_actions
        self._open: Callable[[ScenarioT], EnvSession[ObsT, CmdT]]
        if build is not None:
            self._open = lambda sc: open_session(build(sc))
        else:
            self._open = self._registry_opener()
        first = self._open(scenario)  # the spaces come from the unperturbed start
        self.episode_scenario: ScenarioT = scenario
        self._session: EnvSession[ObsT, CmdT] = first
        self.observation_record: ObsT = first.observation0
        self.steps_taken = 0
        self.limits: FloatArray = self._command_limits(first.observation0)
        bound = np.ones_like(self.limits) if normalize_actions else self.limits
        self._action_box = float_box(-bound, bound)
        self.action_space = self._action_box
        low, high = self._observation_bounds(first.observation0)
        self.observation_space = float_box(low, high)
        self._figure: Figure | None = None
        self._canvas: FigureCanvasAgg | None = None

    # --- the platform's hooks --------------------------------------------------------------

    @abstractmethod
    def _registry_opener(self) -> Callable[[ScenarioT], EnvSession[ObsT, CmdT]]:
        """``open_session(build(scenario))`` with the platform registry's ``build``.

        Raises:
            SetbasedError: the platform registers no ``build`` (see :func:`missing_build`).
        """

    @abstractmethod
    def perturb(self, scenario: ScenarioT, rng: np.random.Generator) -> ScenarioT:
        """The scenario with its start moved by one draw of ``rng`` (validated again)."""

    @abstractmethod
    def encode(self, observation: ObsT) -> FloatArray:
        """The observation record as the observation array."""

    @abstractmethod
    def _observation_bounds(self, observation: ObsT) -> tuple[FloatArray, FloatArray]:
        """Finite bounds of the observation array (shape of ``encode(observation)``)."""

    @abstractmethod
    def _command_limits(self, observation: ObsT) -> FloatArray:
        """The magnitude limits of the command array (its shape is the action's)."""

    @abstractmethod
    def _command_from_array(self, values: FloatArray) -> CmdT:
        """The command record of a command array in its own units."""

    @abstractmethod
    def _array_from_command(self, command: CmdT) -> FloatArray:
        """The command array (own units) of a command record."""

    @abstractmethod
    def reward(self, before: ObsT, after: ObsT) -> float:
        """The reward of one step (documented on each platform's env)."""

    @abstractmethod
    def terminated(self, observation: ObsT) -> bool:
        """True when the task is done (documented on each platform's env)."""

    @abstractmethod
    def draw(self, ax: Axes, observation: ObsT) -> None:
        """Draw the current observation (top view) for :meth:`render`."""

    # --- actions <-> commands --------------------------------------------------------------

    def command_from_action(self, action: FloatArray) -> CmdT:
        """The platform command of an action (clipped to the action space first)."""
        given = np.asarray(action)
        if given.dtype.kind not in "biuf":  # strings, objects, complex: not a command
            raise InvalidParameterError("action", action, "must be an array of real numbers")
        raw = given.astype(np.float64)
        if raw.shape != self.limits.shape:
            raise InvalidParameterError("action", raw.shape, f"must have shape {self.limits.shape}")
        if np.isnan(raw).any():  # np.clip keeps NaN: it would reach the plant's state
            raise InvalidParameterError("action", action, "must not contain NaN")
        values = np.clip(raw, self._action_box.low, self._action_box.high)
        return self._command_from_array(values * self.limits if self.normalize_actions else values)

    def action_from_command(self, command: CmdT) -> FloatArray:
        """The action that applies ``command`` (the inverse of :meth:`command_from_action`)."""
        values = self._array_from_command(command)
        return values / self.limits if self.normalize_actions else values

    # --- gymnasium ---------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        """Start an episode from a perturbed start (``options={"perturb": False}``: exact).

        ``info["start_draws"]`` says how many draws it took (unsafe starts are redrawn).

        Raises:
            SetbasedError: :data:`START_ATTEMPTS` draws in a row gave an unsafe start.
        """
        if seed is not None and (
            isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0
        ):
            raise InvalidParameterError("seed", seed, "must be None or an integer >= 0")
        if options is not None:
            if not isinstance(options, dict):
                raise InvalidParameterError("options", options, "must be None or a dict")
            unknown = sorted(str(k) for k in options if k != "perturb")
            if unknown:
                raise InvalidParameterError("options", unknown, "unknown (known: perturb)")
        super().reset(seed=None if seed is None else int(seed))
        perturb = True if options is None else bool(options.get("perturb", True))
        last: UnsafeStartError | None = None
        for draw in range(START_ATTEMPTS if perturb else 1):
            scenario = self.perturb(self.scenario, self.np_random) if perturb else self.scenario
            try:
                session = self._open(scenario)
            except UnsafeStartError as exc:  # the draw put the start inside a safe set
                last = exc
                continue
            self.episode_scenario, self._session = scenario, session
            self.observation_record = session.observation0
            self.steps_taken = 0
            return self.encode(session.observation0), {"t_s": 0.0, "start_draws": draw + 1}
        raise SetbasedError(f"no safe perturbed start in {START_ATTEMPTS} draws: {last}")

    def step(self, action: FloatArray) -> tuple[FloatArray, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` as the platform's command for one control period."""
        before = self.observation_record
        after = self._session.advance(self.command_from_action(action))
        self.observation_record = after
        self.steps_taken += 1
        reward = float(self.reward(before, after))
        done = bool(self.terminated(after))
        truncated = self.steps_taken >= self._session.steps
        return (
            self.encode(after),
            reward,
            done,
            truncated,
            {"t_s": self.steps_taken * self._session.dt_s},
        )

    @property
    def controller(self) -> Controller[ObsT, CmdT, object]:
        """The episode's Assembly controller (the set-based one unless ``build`` chose)."""
        return self._session.controller

    def render(self) -> np.ndarray[Any, np.dtype[np.uint8]] | None:
        """An RGB image (H, W, 3) of the current observation, drawn on a matplotlib Agg canvas."""
        if self.render_mode is None:
            return None
        if self._figure is None or self._canvas is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self._figure = Figure(figsize=(4.0, 4.0), dpi=64)
            self._canvas = FigureCanvasAgg(self._figure)
        self._figure.clear()
        ax = self._figure.add_subplot()
        self.draw(ax, self.observation_record)
        ax.set_title(f"t = {self.steps_taken * self._session.dt_s:.2f} s", fontsize=8)
        self._canvas.draw()  # type: ignore[no-untyped-call]
        rgba = np.asarray(self._canvas.buffer_rgba())  # type: ignore[no-untyped-call]
        image: np.ndarray[Any, np.dtype[np.uint8]] = rgba[:, :, :3].copy()
        return image

    def close(self) -> None:
        """Release the render figure."""
        self._figure = None
        self._canvas = None
