"""The surface-vessel simulator: a scenario becomes an :class:`~setbased.contract.Assembly`
(controller + plant + initial state) run by :func:`setbased.sim.loop.run_loop`.

* :func:`build` (:mod:`setbased.sim.vessel_build`, re-exported here) maps a validated
  :class:`~setbased.scenarios.vessel.VesselScenario` to the set-based
  :class:`~setbased.vessel.VesselGuidanceController` (or the baseline named by the
  scenario's ``controller`` key, resolved lazily with ``setbased.baselines.make_controller``,
  or a controller given by the caller) and a :class:`~setbased.platforms.vessel.VesselPlant`.
* :func:`simulate` runs it, recording every step into preallocated buffers
  (:class:`VesselRecorder`), and stops at ``duration_s`` or when the path parameter reaches
  the path's end. See ``docs/vessel.md``.

Backends of :func:`simulate`: ``"reference"`` is the Python closed loop above;
``"fast"`` is the compiled loop of :mod:`setbased.sim.vessel_batch` with a batch of one
(numba, :mod:`setbased.vessel.batch_kernel`), which gives the same result bit for bit (every
recorded array, tested over whole runs of the built-in scenarios and a seeded random family);
``"auto"`` (the default) takes the fast one whenever :func:`fast_unsupported` finds no reason
against it and otherwise logs the reason (``logging``, level INFO) and runs the reference.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
from collections.abc import Callable
from typing import Any, Literal

from setbased.contract import Controller, ProgressFn, VesselCommand, VesselObservation
from setbased.errors import InvalidParameterError
from setbased.platforms.vessel import VesselState
from setbased.scenarios.vessel import VesselScenario
from setbased.sim import vessel_batch
from setbased.sim.loop import run_loop
from setbased.sim.vessel_build import (
    VesselAssembly,
    VesselRecorder,
    _build,
    build,
    check,
    make_controller,
    start_state,
)
from setbased.sim.vessel_outputs import SERIES, VesselResult, compute_metrics, save_series
from setbased.vessel.controller import remap_active

__all__ = [
    "BACKENDS",
    "SERIES",
    "Backend",
    "VesselAssembly",
    "VesselRecorder",
    "VesselResult",
    "build",
    "check",
    "compute_metrics",
    "fast_unsupported",
    "make_controller",
    "remap_active",
    "save_series",
    "simulate",
    "start_state",
]

log = logging.getLogger(__name__)

#: How :func:`simulate` runs the closed loop (the names the arm controller uses too).
Backend = Literal["auto", "reference", "fast"]
#: The accepted values of ``backend``.
BACKENDS: tuple[Backend, ...] = ("auto", "reference", "fast")

_PROGRESS_EVERY = 500


def _throttled(progress: ProgressFn) -> ProgressFn:
    def call(done: int, total: int) -> None:
        if done % _PROGRESS_EVERY == 0:
            progress(done, total)

    return call


def fast_unsupported(
    scenario: VesselScenario,
    controller: Controller[VesselObservation, VesselCommand, Any] | None = None,
) -> str | None:
    """Why the compiled loop cannot run ``scenario`` (None: it can).

    The reasons: a controller object given by the caller, what
    :func:`setbased.sim.vessel_batch.supports` excludes (baseline controllers,
    ``overlap_handling = "merge"`` with several obstacles), numba missing from the
    environment, or ``NUMBA_DISABLE_JIT`` set (the kernel would run as slow Python).
    """
    if controller is not None:
        return "a controller object given by the caller (the compiled loop builds its own)"
    reason = vessel_batch.supports(scenario)
    if reason is not None:
        return reason
    if importlib.util.find_spec("numba") is None:
        return "numba is not installed"
    try:
        numba = importlib.import_module("numba")
    except ImportError as exc:  # pragma: no cover - a broken numba install
        return f"numba cannot be imported ({exc})"
    if numba.config.DISABLE_JIT:
        return "NUMBA_DISABLE_JIT is set"
    return None


def simulate(
    scenario: VesselScenario,
    *,
    progress: ProgressFn | None = None,
    controller: Controller[VesselObservation, VesselCommand, Any] | None = None,
    backend: Backend = "auto",
) -> VesselResult:
    """Run a vessel scenario.

    Args:
        scenario: A validated scenario.
        progress: Called as ``progress(done, total)``; the reference loop calls it every 500
            steps and at the end, the compiled one (a whole run in one call) at the end only.
        controller: As in :func:`build` (a controller object runs on the reference loop).
        backend: ``"auto"`` (the compiled loop whenever :func:`fast_unsupported` allows it,
            otherwise the reference loop with the reason logged at INFO), ``"reference"``
            (the Python loop, :func:`~setbased.sim.loop.run_loop`) or ``"fast"`` (the compiled
            loop, :mod:`setbased.sim.vessel_batch`, or an error). Both give the same result,
            bit for bit. The compiled loop's first use compiles the numba kernel (about a
            minute, cached on disk afterwards; see ``docs/vessel.md``).

    Raises:
        UnsafeStartError: the vessel starts inside an obstacle's safe radius.
        InvalidParameterError: ``backend`` is not one of :data:`BACKENDS`, or it is
            ``"fast"`` and the compiled loop cannot run the scenario.
    """
    if backend not in BACKENDS:
        raise InvalidParameterError("backend", backend, "must be 'auto', 'reference' or 'fast'")
    if backend != "reference":
        reason = fast_unsupported(scenario, controller)
        if reason is None:
            log.debug("vessel %s: compiled loop", scenario.name)
            return _simulate_fast(scenario, progress)
        if backend == "fast":
            raise InvalidParameterError("backend", backend, f"not supported: {reason}")
        log.info("vessel %s: reference loop (%s)", scenario.name, reason)
    return _simulate_reference(scenario, progress, controller)


def _simulate_fast(scenario: VesselScenario, progress: ProgressFn | None) -> VesselResult:
    (result,) = vessel_batch.simulate_batch([scenario])
    if progress is not None:
        total = round(scenario.duration_s / scenario.dt_s) + 1
        progress(total, total)
    return result


def _simulate_reference(
    scenario: VesselScenario,
    progress: ProgressFn | None,
    controller: Controller[VesselObservation, VesselCommand, Any] | None,
) -> VesselResult:
    asm, plant = _build(scenario, controller)
    path = scenario.path.build()
    recorder = VesselRecorder(scenario, plant, asm.steps, path)
    theta_end = path.theta_end
    stop: Callable[[int, VesselState, Any], bool] = lambda _k, _s, _d: recorder.theta >= theta_end  # noqa: E731
    asm.controller.reset()
    run_loop(
        asm.controller,
        asm.plant,
        asm.state0,
        dt_s=asm.dt_s,
        steps=asm.steps,
        recorder=recorder,
        progress=None if progress is None else _throttled(progress),
        stop=stop,
    )
    if progress is not None:
        progress(asm.steps, asm.steps)
    name = scenario.controller if controller is None else type(controller).__name__
    return recorder.result(name)
