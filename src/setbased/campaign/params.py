"""Declared family parameters and how a campaign draws them per run."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import model_validator

from setbased.scenarios.base import StrictModel

__all__ = ["Param", "RangeSpec", "check_values", "draw"]

Kind = Literal["int", "float", "choice", "bool"]


class RangeSpec(StrictModel):
    """A closed range ``[min, max]`` a parameter is drawn from uniformly."""

    min: float
    max: float

    @model_validator(mode="after")
    def _ordered(self) -> RangeSpec:
        if self.max < self.min:
            raise ValueError(f"max ({self.max}) must not be below min ({self.min})")
        return self


@dataclass(frozen=True)
class Param:
    """One parameter a family accepts.

    Attributes:
        name: Parameter name (units in the name).
        kind: ``"int"``, ``"float"``, ``"choice"`` (one of ``choices``) or ``"bool"``.
        default: Value when the campaign does not set it: a scalar, a list (drawn per run)
            or a ``(min, max)`` tuple (range).
        choices: Allowed values of a ``"choice"`` parameter.
        low: Smallest allowed value of a numeric parameter (inclusive), or None.
        high: Largest allowed value of a numeric parameter (inclusive), or None.
        doc: One line for ``docs/campaign.md``.
    """

    name: str
    kind: Kind
    default: Any
    choices: tuple[str, ...] = ()
    low: float | None = None
    high: float | None = None
    doc: str = ""

    def _check_scalar(self, value: Any) -> None:
        where = f"parameters.{self.name}"
        if self.kind == "choice":
            if value not in self.choices:
                raise ValueError(
                    f"{where}: {value!r} is not one of {', '.join(map(repr, self.choices))}"
                )
            return
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ValueError(f"{where}: must be true or false, got {value!r}")
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}: must be a number, got {value!r}")
        if self.kind == "int" and float(value) != int(value):
            raise ValueError(f"{where}: must be an integer, got {value!r}")
        if not np.isfinite(value):
            raise ValueError(f"{where}: must be finite, got {value!r}")
        if self.low is not None and value < self.low:
            raise ValueError(f"{where}: {value!r} is below the smallest allowed {self.low:g}")
        if self.high is not None and value > self.high:
            raise ValueError(f"{where}: {value!r} is above the largest allowed {self.high:g}")

    def check(self, value: Any) -> None:
        """Raise ``ValueError("parameters.NAME: ...")`` if ``value`` is not acceptable."""
        if isinstance(value, RangeSpec):
            if self.kind not in ("int", "float"):
                raise ValueError(f"parameters.{self.name}: a range needs a numeric parameter")
            self._check_scalar(int(value.min) if self.kind == "int" else value.min)
            self._check_scalar(int(value.max) if self.kind == "int" else value.max)
            if self.kind == "int" and (value.min != int(value.min) or value.max != int(value.max)):
                raise ValueError(f"parameters.{self.name}: integer range bounds needed")
        elif isinstance(value, (list, tuple)):
            if not value:
                raise ValueError(f"parameters.{self.name}: an empty list")
            for item in value:
                self._check_scalar(item)
        else:
            self._check_scalar(value)


def check_values(params: tuple[Param, ...], values: Mapping[str, Any]) -> None:
    """Check a campaign's ``parameters`` table against a family's declaration."""
    known = {p.name: p for p in params}
    for name, value in values.items():
        if name not in known:
            listed = ", ".join(known) or "none"
            raise ValueError(f"parameters.{name}: unknown parameter (this family has: {listed})")
        known[name].check(value)


def _draw_one(p: Param, value: Any, rng: np.random.Generator) -> Any:
    if isinstance(value, RangeSpec):
        value = (value.min, value.max)
    if isinstance(value, tuple):
        lo, hi = value
        if p.kind == "int":
            return int(rng.integers(int(lo), int(hi), endpoint=True))
        return float(rng.uniform(lo, hi))
    if isinstance(value, list):
        item = value[int(rng.integers(len(value)))]
        return _cast(p, item)
    return _cast(p, value)


def _cast(p: Param, value: Any) -> Any:
    if p.kind == "int":
        return int(value)
    if p.kind == "float":
        return float(value)
    return value


def draw(
    params: tuple[Param, ...], values: Mapping[str, Any], rng: np.random.Generator
) -> dict[str, Any]:
    """One run's parameter values, in declaration order (each drawn from ``rng``)."""
    return {p.name: _draw_one(p, values.get(p.name, p.default), rng) for p in params}
