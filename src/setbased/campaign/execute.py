"""Running a campaign: one task per (run, controller), on any executor, into one table.

Run ``i`` draws everything (its parameters, then its scenario) from
``numpy.random.default_rng(SeedSequence([seed, i]))``, so a row depends only on the campaign
file, the run index and the controller, never on which worker or executor computed it:
the serial loop, the local process pool and a Dask cluster write the same table (only the
measured times, :data:`setbased.campaign.table.TIMING`, differ). Rows are sorted by
(index, controller) before every write.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import logging
import os
import socket
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError as PydanticValidationError

from setbased.campaign.families import FAMILIES, Family
from setbased.campaign.spec import CampaignError, CampaignSpec
from setbased.campaign.table import KEY, read_table, write_table
from setbased.errors import SetbasedError

__all__ = [
    "CampaignRun",
    "Task",
    "check_runnable",
    "check_scheduler",
    "flatten_metrics",
    "run_campaign",
    "run_chunk",
    "run_task",
    "scenario_for",
]

log = logging.getLogger(__name__)

#: platform -> simulation module (the platforms' ``simulate`` and ``compute_metrics``).
_SIM_MODULES = {
    "arm": "setbased.sim.arm",
    "vessel": "setbased.sim.vessel",
    "unicycle": "setbased.sim.unicycle",
}

ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True)
class Task:
    """One (run, controller) of a campaign."""

    spec: CampaignSpec
    index: int
    controller: str


@dataclass(frozen=True)
class CampaignRun:
    """What :func:`run_campaign` did.

    Attributes:
        table_path: The Parquet table.
        rows: Rows in the table now.
        ran: Tasks run by this call.
        skipped: Tasks found in the table already (resumed).
        errors: Rows of this call whose scenario could not be built or run.
    """

    table_path: Path
    rows: int
    ran: int
    skipped: int
    errors: int


def _rng(seed: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, index]))


def scenario_for(spec: CampaignSpec, index: int) -> tuple[Any, dict[str, Any]]:
    """The scenario of run ``index`` and all its parameters (drawn and derived).

    Raises:
        SetbasedError: the family could not build a scenario from this draw.
    """
    from setbased.campaign.params import draw

    fam = FAMILIES[spec.family]
    rng = _rng(spec.seed, index)
    params = draw(fam.params, spec.parameters, rng)
    scenario, derived = fam.generate(rng, params, f"{spec.name}-{index}")
    return scenario, {**params, **derived}


def _summary(values: list[Any]) -> dict[str, Any]:
    nums = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if values and len(nums) == len(values):
        if not nums:
            return {}
        arr = np.array(nums)
        return {"min": float(arr.min()), "mean": float(arr.mean()), "max": float(arr.max())}
    if all(isinstance(v, bool) for v in values) and values:
        return {"all": all(values), "count": sum(values)}
    if all(v is None or isinstance(v, (int, float)) for v in values):
        present = [float(v) for v in values if v is not None]
        out: dict[str, Any] = {"missing": len(values) - len(present)}
        if present:
            out.update(min=min(present), max=max(present))
        return out
    return {"all": "|".join("" if v is None else str(v) for v in values)}


def flatten_metrics(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested metrics as flat columns: ``a.b`` for dicts; lists summarised.

    A list of numbers becomes ``name.min``, ``name.mean``, ``name.max``; a list of numbers
    with None gaps ``name.min``, ``name.max``, ``name.missing``; a list of flags ``name.all``
    and ``name.count``; a list of strings ``name.all`` (joined with ``|``); a list of dicts
    (e.g. per-target records) is summarised key by key as ``name.key.*``.
    """
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten_metrics(value, f"{name}."))
        elif isinstance(value, (list, tuple)):
            if value and all(isinstance(v, dict) for v in value):
                keys = list(dict.fromkeys(k for v in value for k in v))
                for k in keys:
                    column = [v.get(k) for v in value]
                    if all(isinstance(c, (list, tuple)) for c in column):
                        column = ["/".join(str(x) for x in c) if c else "" for c in column]
                    for stat, s in _summary(column).items():
                        out[f"{name}.{k}.{stat}"] = s
            else:
                for stat, s in _summary(list(value)).items():
                    out[f"{name}.{stat}"] = s
        elif isinstance(value, (np.floating, np.integer, np.bool_)):
            out[name] = value.item()
        else:
            out[name] = value
    return out


def _simulate(fam: Family, scenario: Any, controller: str) -> Any:
    sim = importlib.import_module(_SIM_MODULES[fam.platform])
    if controller == "setbased" and fam.platform == "vessel":
        # the scalar loop: run_chunk batches the supported runs itself (``batch=False``:
        # every run on the scalar loop); simulate's default would be the compiled loop
        return sim.simulate(scenario, backend="reference")
    if controller == "setbased":
        return sim.simulate(scenario)
    if "controller" not in inspect.signature(sim.simulate).parameters:
        raise CampaignError(  # checked by run_campaign before any task starts
            fam.name, "controllers", f"{sim.__name__}.simulate has no controller= hook yet"
        )
    from setbased.baselines import make_controller

    return sim.simulate(scenario, controller=make_controller(scenario, name=controller))


def run_task(task: Task) -> dict[str, Any]:
    """Build, run and measure one (run, controller); returns its table row.

    A scenario the family cannot build or the platform rejects (a :class:`SetbasedError`)
    gives a row with ``status = "error"`` and the message, so a campaign records it.
    """
    start = time.perf_counter()
    begun = _begin(task)
    if isinstance(begun, dict):
        return begun
    row, scenario, params = begun
    fam = FAMILIES[task.spec.family]
    try:
        result = _simulate(fam, scenario, task.controller)
    except SetbasedError as exc:
        row.update(status="error", error=str(exc), wall_time_s=time.perf_counter() - start)
        return row
    return _finish(task, row, result, params, start)


def _begin(task: Task) -> dict[str, Any] | tuple[dict[str, Any], Any, dict[str, Any]]:
    """The row's key and parameter columns and the scenario, or the error row of a draw
    the family cannot build."""
    spec = task.spec
    row: dict[str, Any] = {
        "family": spec.family,
        "seed": spec.seed,
        "index": task.index,
        "controller": task.controller,
    }
    try:
        scenario, params = scenario_for(spec, task.index)
    except (SetbasedError, PydanticValidationError) as exc:  # a draw the schema rejects
        message = str(exc).splitlines()[0] if isinstance(exc, SetbasedError) else _first(exc)
        row.update(status="error", error=f"generate: {message}", wall_time_s=0.0)
        return row
    row.update({f"param.{k}": v for k, v in flatten_metrics(params).items()})
    return row, scenario, params


def _finish(
    task: Task, row: dict[str, Any], result: Any, params: dict[str, Any], start: float
) -> dict[str, Any]:
    """The row of a finished simulation: its metrics (``wall_time_s`` since ``start``)."""
    spec = task.spec
    fam = FAMILIES[spec.family]
    try:
        sim = importlib.import_module(_SIM_MODULES[fam.platform])
        metrics = dict(sim.compute_metrics(result))
        metrics.update(fam.measure(result, params))
    except CampaignError:
        raise
    except SetbasedError as exc:
        row.update(status="error", error=str(exc), wall_time_s=time.perf_counter() - start)
        return row
    wall = time.perf_counter() - start
    metrics.pop("scenario", None)
    # the run's own key columns are the campaign's (a platform metric of the same name, e.g.
    # the vessel's ``controller`` class name, is kept under ``metric.<name>``)
    for key in [k for k in metrics if k in row]:
        metrics[f"metric.{key}"] = metrics.pop(key)
    flat = flatten_metrics(metrics)
    if spec.metrics:
        flat = {k: v for k, v in flat.items() if any(_matches(k, m) for m in spec.metrics)}
    row.update(status="ok", error="", wall_time_s=wall)
    samples = getattr(result, "controller_time_s", None)
    if samples is not None and len(samples):
        row["controller_time_per_step_s"] = float(np.median(samples))
    row.update(flat)
    return row


def run_chunk(tasks: list[Task], batch: bool = True) -> list[dict[str, Any]]:
    """The rows of ``tasks``, in order: those of :func:`run_task`.

    With ``batch`` (vessel families), the set-based runs that
    :func:`setbased.sim.vessel_batch.supports` accepts are simulated together by the batch
    simulator (the same results, bit for bit); every other run falls back to
    :func:`run_task`, with the reason logged. A batched row's ``wall_time_s`` is its own
    generation and metrics time plus an equal share of the batch's simulation time.
    """
    if not batch or not tasks or FAMILIES[tasks[0].spec.family].platform != "vessel":
        return [run_task(t) for t in tasks]
    from setbased.sim import vessel as vessel_sim
    from setbased.sim import vessel_batch

    rows: dict[int, dict[str, Any]] = {}
    batched: list[tuple[int, dict[str, Any], Any, dict[str, Any], float]] = []
    for i, task in enumerate(tasks):
        start = time.perf_counter()
        reason = "controller " + repr(task.controller) if task.controller != "setbased" else None
        begun = _begin(task) if reason is None else None
        if isinstance(begun, dict):
            rows[i] = begun
            continue
        if begun is not None:
            reason = vessel_batch.supports(begun[1])
            if reason is None:
                try:
                    vessel_sim.check(begun[1])
                except SetbasedError as exc:
                    reason = f"{type(exc).__name__}: {exc}"
        if begun is None or reason is not None:
            log.info(
                "run %d (%s): scalar loop, not batched: %s", task.index, task.controller, reason
            )
            rows[i] = run_task(task)
            continue
        batched.append((i, *begun, time.perf_counter() - start))
    if batched:
        start = time.perf_counter()
        try:
            results = vessel_batch.simulate_batch([b[2] for b in batched])
        except SetbasedError as exc:  # not expected after supports() and check(): run alone
            log.warning("batch of %d runs failed (%s): scalar loop", len(batched), exc)
            for i, *_ in batched:
                rows[i] = run_task(tasks[i])
            return [rows[i] for i in range(len(tasks))]
        share = (time.perf_counter() - start) / len(batched)
        for (i, row, _, params, own), result in zip(batched, results):
            rows[i] = _finish(tasks[i], row, result, params, time.perf_counter() - own - share)
    return [rows[i] for i in range(len(tasks))]


def _first(exc: PydanticValidationError) -> str:
    first = exc.errors()[0]
    return f"{'.'.join(str(p) for p in first['loc'])}: {first['msg']}"


def _matches(column: str, wanted: str) -> bool:
    return column == wanted or column.startswith(f"{wanted}.")


def check_runnable(spec: CampaignSpec) -> None:
    """What a campaign needs from other areas is there (before any task starts).

    Raises:
        CampaignError: the family's generator or a controller hook is missing.
    """
    fam = FAMILIES[spec.family]
    if fam.requires:
        module, func = fam.requires.split(":")
        try:
            found = hasattr(importlib.import_module(module), func)
        except ImportError:
            found = False
        if not found:
            raise CampaignError(
                spec.name, "family", f"{spec.family} needs {module}.{func}, not installed"
            )
    baselines = [c for c in spec.controllers if c != "setbased"]
    if baselines:
        sim = importlib.import_module(_SIM_MODULES[fam.platform])
        if "controller" not in inspect.signature(sim.simulate).parameters:
            raise CampaignError(
                spec.name,
                "controllers",
                f"{', '.join(baselines)}: this {fam.platform} simulator cannot run a "
                "baseline yet (no controller= in simulate)",
            )


def _serial(chunks: list[list[Task]], batch: bool) -> Iterator[dict[str, Any]]:
    for chunk in chunks:
        yield from run_chunk(chunk, batch)


def _pool(chunks: list[list[Task]], workers: int, batch: bool) -> Iterator[dict[str, Any]]:
    # spawn: no fork of a process that may hold threads (numba, BLAS)
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(run_chunk, c, batch) for c in chunks]
        try:
            for fut in as_completed(futures):
                yield from fut.result()
        finally:
            for fut in futures:
                fut.cancel()


#: Address schemes of a Dask scheduler a campaign can reach from other processes
#: (``inproc://``: a scheduler in this process, e.g. ``LocalCluster(processes=False)``).
_SCHEMES = ("tcp", "tls", "ws", "wss")


def check_scheduler(address: str, timeout_s: float) -> None:
    """The Dask scheduler at ``address`` answers: a TCP connection (fails at once when it is
    refused) and, for ``tcp://``, the scheduler's handshake (a Dask scheduler sends it first;
    ``distributed.Client`` waits for it without a timeout, so a port held by another server
    would hang the campaign).

    Raises:
        CampaignError: not a ``SCHEME://HOST:PORT`` address, nothing listens there, or what
            listens is not a Dask scheduler.
    """
    from distributed.comm.addressing import parse_address, parse_host_port

    source = f"--scheduler {address}" if address.strip() else f"--scheduler {address!r}"
    expected = f"a Dask scheduler address is {'|'.join(_SCHEMES)}://HOST:PORT"
    try:
        scheme, location = parse_address(address)
        if scheme == "inproc":
            return
        host, port = parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise CampaignError(source, "scheduler", f"{exc} ({expected})") from None
    if scheme not in _SCHEMES or not host or not 1 <= int(port) <= 65535:
        raise CampaignError(source, "scheduler", f"not a usable address ({expected})")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s) as sock:
            if scheme == "tcp" and len(sock.recv(8)) == 0:
                raise ConnectionResetError("closed the connection before the Dask handshake")
    except TimeoutError:
        raise CampaignError(
            source, "scheduler", f"no Dask scheduler answered within {timeout_s:g} s"
        ) from None
    except OSError as exc:
        raise CampaignError(
            source, "scheduler", f"cannot reach the Dask scheduler: {exc.strerror or exc}"
        ) from None


def _dask(
    chunks: list[list[Task]], address: str, timeout_s: float, batch: bool
) -> Iterator[dict[str, Any]]:
    from distributed import Client
    from distributed import as_completed as dask_completed

    try:
        client = Client(address, timeout=timeout_s)
    except (OSError, TimeoutError) as exc:
        raise CampaignError(
            address, "scheduler", f"cannot reach the Dask scheduler: {exc}"
        ) from None
    except (ValueError, TypeError) as exc:  # e.g. an unknown inproc:// name, no TLS context
        raise CampaignError(address, "scheduler", f"cannot use this address: {exc}") from None
    try:
        futures = client.map(run_chunk, chunks, batch=batch, pure=False)
        for fut in dask_completed(futures):
            yield from fut.result()
    finally:
        client.close()


#: Largest chunk of vessel tasks run together by the batch simulator.
BATCH_CHUNK = 32


def _chunks(tasks: list[Task], spec: CampaignSpec, workers: int, batch: bool) -> list[list[Task]]:
    """One task per chunk, or, for a vessel family with ``batch``, chunks of up to
    :data:`BATCH_CHUNK` (about four per worker, so that every worker stays busy)."""
    if not batch or FAMILIES[spec.family].platform != "vessel":
        return [[t] for t in tasks]
    size = max(1, min(BATCH_CHUNK, -(-len(tasks) // (4 * max(1, workers)))))
    return [tasks[i : i + size] for i in range(0, len(tasks), size)]


def run_campaign(
    spec: CampaignSpec,
    out_dir: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: ProgressFn | None = None,
    flush_every_s: float = 30.0,
    scheduler_timeout_s: float = 10.0,
    batch: bool = True,
) -> CampaignRun:
    """Run every (run, controller) of ``spec`` not yet in ``out_dir/runs.parquet``.

    Args:
        spec: A validated campaign.
        out_dir: Output directory (created); the table is ``runs.parquet``.
        workers: Local worker processes (None: one per CPU; 1: in this process).
        scheduler: Address of a Dask scheduler (``tcp://host:8786``); overrides ``workers``.
        progress: Called as ``progress(done, total)`` after each task.
        flush_every_s: The table is rewritten at least this often while running (so an
            interrupted campaign keeps its finished rows).
        scheduler_timeout_s: How long to try to reach the scheduler [s].
        batch: Run the supported vessel runs of each chunk of tasks on the batch simulator
            (:func:`run_chunk`; the same rows); False: every run on the scalar loop.

    Raises:
        CampaignError: the table in ``out_dir`` belongs to another campaign, a controller or
            generator is missing, the scheduler cannot be reached.
    """
    check_runnable(spec)
    if Path(out_dir).exists() and not Path(out_dir).is_dir():
        raise CampaignError(str(out_dir), "--out", "exists and is not a directory")
    table_path = Path(out_dir) / "runs.parquet"
    if table_path.exists() and not table_path.is_file():
        raise CampaignError(str(table_path), "", "exists and is not a file: choose another --out")
    existing = read_table(table_path, spec)
    done = (
        {tuple(r) for r in existing[list(KEY)].itertuples(index=False)} if len(existing) else set()
    )
    tasks = [
        Task(spec, i, c)
        for i in range(spec.count)
        for c in spec.controllers
        if (spec.family, spec.seed, i, c) not in done
    ]
    skipped = spec.count * len(spec.controllers) - len(tasks)
    rows: list[dict[str, Any]] = []
    if not tasks:
        return CampaignRun(table_path, len(existing), 0, skipped, 0)
    if scheduler is not None:  # before anything is written
        check_scheduler(scheduler, scheduler_timeout_s)
    created = not Path(out_dir).exists()
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    chunks = _chunks(tasks, spec, n_workers if scheduler is None else 4, batch)
    stream: Iterable[dict[str, Any]]
    if scheduler is not None:
        stream = _dask(chunks, scheduler, scheduler_timeout_s, batch)
    elif n_workers <= 1 or len(chunks) == 1:
        stream = _serial(chunks, batch)
    else:
        stream = _pool(chunks, min(n_workers, len(chunks)), batch)
    last = time.monotonic()
    try:
        for row in stream:
            rows.append(row)
            if progress is not None:
                progress(len(rows), len(tasks))
            if time.monotonic() - last >= flush_every_s:
                write_table(table_path, existing, rows, spec)
                last = time.monotonic()
    except CampaignError:
        if created and not rows:  # e.g. the scheduler refused: leave no empty --out behind
            with contextlib.suppress(OSError):
                Path(out_dir).rmdir()
        raise
    finally:
        if rows:
            write_table(table_path, existing, rows, spec)
    errors = sum(1 for r in rows if r["status"] != "ok")
    return CampaignRun(table_path, len(existing) + len(rows), len(rows), skipped, errors)
