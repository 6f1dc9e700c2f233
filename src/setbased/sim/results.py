"""The common base of every platform's typed result, and a naming rule for tables.

Every platform's result (:class:`~setbased.sim.arm.ArmResult`,
:class:`~setbased.sim.arm_model.MjArmResult`, :class:`~setbased.sim.vessel.VesselResult`,
:class:`~setbased.sim.unicycle.UnicycleResult`; ``tests/test_contract_results.py``) is a
frozen dataclass deriving from :class:`SimulationResult`, with named fields (arrays whose first
axis is the sample index, never a matrix whose columns mean something by convention), a class
attribute ``platform`` (the registry's name: ``"arm"``, ``"vessel"`` or ``"unicycle"``), and
two methods:

* ``metrics()`` returns the JSON-ready metrics of ``metrics.json`` (common keys first:
  ``scenario``, ``platform``, ``steps``, ``duration_s``, ``min_clearance_m``,
  ``safe_set_violations``, ``mode_switches``, ``time_in_avoidance_s``);
* ``to_dataframe()`` returns one row per sample (the fleet: per sample and agent) with a
  time column, ``time_s`` for the arms and ``t_s`` for the vessel and the fleet; each
  result's ``to_dataframe`` lists its columns.

:func:`series_frame` builds a table by the naming rule ``name``, ``name.0`` .. ``name.{n-1}``
(or ``name.<label>``), ``name.i.j`` for fields of shape (T,), (T, n), (T, a, b), indexed by
``time_s``; the built-in results predate it and keep their documented column names.

pandas is the table library; it is imported when a table is made, not when a result module
is imported (start-up time of the CLI).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, ClassVar, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from setbased.errors import InvalidParameterError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["JsonValue", "Metrics", "SimulationResult", "series_columns", "series_frame"]

#: A JSON-ready value: what a metric may hold.
JsonValue: TypeAlias = "bool | int | float | str | list[JsonValue] | dict[str, JsonValue] | None"

#: The metrics of one run (``metrics.json``), common keys first.
Metrics = dict[str, JsonValue]


class SimulationResult(ABC):
    """Base of every platform's typed result (see the module docstring for the rule)."""

    #: The platform's one name (the registry's key).
    platform: ClassVar[str]

    @abstractmethod
    def metrics(self) -> Metrics:
        """The JSON-ready metrics of this run (``metrics.json``)."""

    @abstractmethod
    def to_dataframe(self) -> pd.DataFrame:
        """One row per sample (the result's own columns; see the module docstring)."""


def series_columns(
    name: str, values: ArrayLike, *, samples: int, labels: Sequence[str] | None = None
) -> dict[str, np.ndarray]:
    """The named columns of one recorded field (the naming rule of the module docstring).

    Args:
        name: Field name (with its unit, e.g. ``"q_rad"``).
        values: The field, shape (T,) or (T, ...).
        samples: T, the number of samples every field must have.
        labels: Names of the second axis (length n) for a (T, n) field; default 0 .. n-1.

    Returns:
        Column name -> array of shape (T,), in order.

    Raises:
        InvalidParameterError: a field with the wrong number of samples, or labels that do
            not match its second axis.
    """
    array = np.asarray(values)
    if array.ndim == 0 or array.shape[0] != samples:
        raise InvalidParameterError(
            name, array.shape, f"must have {samples} samples along its first axis"
        )
    if array.ndim == 1:
        if labels is not None:
            raise InvalidParameterError(f"labels.{name}", list(labels), "a (T,) field has none")
        return {name: array}
    if labels is not None:
        if array.ndim != 2 or len(labels) != array.shape[1]:
            raise InvalidParameterError(
                f"labels.{name}", list(labels), f"must name the {array.shape[1:]} columns"
            )
        return {f"{name}.{label}": array[:, j] for j, label in enumerate(labels)}
    flat = array.reshape(samples, -1)
    names = [".".join(str(i) for i in index) for index in np.ndindex(*array.shape[1:])]
    return {f"{name}.{suffix}": flat[:, j] for j, suffix in enumerate(names)}


def series_frame(
    time_s: ArrayLike,
    fields: Mapping[str, ArrayLike],
    *,
    labels: Mapping[str, Sequence[str]] | None = None,
) -> pd.DataFrame:
    """A result's recorded fields as one table, one row per sample, indexed by ``time_s``.

    Args:
        time_s: Sample times [s], shape (T,).
        fields: Field name -> array of shape (T,) or (T, ...), in column order.
        labels: Optional names of the second axis of (T, n) fields (see
            :func:`series_columns`).

    Raises:
        InvalidParameterError: a field whose first axis is not T, labels that do not fit,
            or two fields giving the same column name.
    """
    import pandas as pd

    t = np.asarray(time_s, dtype=np.float64)
    if t.ndim != 1:
        raise InvalidParameterError("time_s", t.shape, "must have shape (T,)")
    columns: dict[str, np.ndarray] = {}
    names = labels or {}
    for name, values in fields.items():
        for column, data in series_columns(
            name, values, samples=t.shape[0], labels=names.get(name)
        ).items():
            if column in columns:
                raise InvalidParameterError("fields", column, "two fields give this column")
            columns[column] = data
    unknown = set(names) - set(fields)
    if unknown:
        raise InvalidParameterError("labels", sorted(unknown), "name no field")
    frame: pd.DataFrame = pd.DataFrame(columns, index=pd.Index(t, name="time_s"))
    return frame
