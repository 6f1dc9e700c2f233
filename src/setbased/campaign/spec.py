"""Campaign files: TOML, validated like scenario files (see ``docs/campaign.md``).

A campaign names a family of scenarios, the family's parameters as fixed values, lists
(``[a, b, c]``: one drawn per run) or ranges (``{ min = 2, max = 12 }``: drawn uniformly per
run; integers for integer parameters), a seed, a count, the controllers to run on every
generated scenario, and optionally the metrics to keep (every metric when the list is empty).
Unknown keys are rejected; every problem is a :class:`CampaignError` naming the file and the
dotted field.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, model_validator
from pydantic import ValidationError as PydanticValidationError

from setbased.campaign.params import RangeSpec
from setbased.errors import ScenarioError
from setbased.scenarios.base import StrictModel, read_toml, scenario_error
from setbased.scenarios.limits import check_structure

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover - exercised on Python 3.10 only
    pass

__all__ = [
    "CampaignError",
    "CampaignSpec",
    "RangeSpec",
    "builtin_campaigns",
    "load_campaign",
    "parse_campaign",
]

#: Largest ``count`` of a campaign: the task list is built before the first run (about 160
#: bytes a task, one task per run and controller; 10 million runs of four controllers would
#: take 6 GB before anything ran).
MAX_COUNT = 1_000_000


class CampaignError(ScenarioError):
    """A campaign file (or its output directory) is unusable; names the file and field."""


Scalar = bool | int | float | str
ParamValue = RangeSpec | list[Scalar] | Scalar


class CampaignSpec(StrictModel):
    """One campaign (see the module docstring).

    Attributes:
        name: Campaign name (used in the report).
        description: Free text.
        family: Scenario family (``setbased.campaign.families.FAMILIES``).
        seed: Campaign seed; run ``i`` draws from ``SeedSequence([seed, i])``.
        count: Number of generated scenarios (runs); each runs once per controller.
        controllers: Controllers run on every scenario (platform names, ``docs/baselines.md``).
        metrics: Metric columns to keep (flattened names); empty keeps all.
        parameters: The family's parameters: fixed values, lists or ranges.
    """

    name: str = Field(min_length=1)
    description: str = ""
    family: str
    seed: Annotated[int, Field(ge=0, lt=2**63)]
    count: Annotated[int, Field(ge=1, le=MAX_COUNT)]
    controllers: Annotated[list[str], Field(min_length=1)] = ["setbased"]
    metrics: list[str] = []
    parameters: dict[str, ParamValue] = {}

    @model_validator(mode="before")
    @classmethod
    def _parameter_values(cls, data: Any) -> Any:
        # checked here, not by the union type: its errors name pydantic's internals
        if isinstance(data, dict) and isinstance(data.get("parameters"), dict):
            values = data["parameters"].items()
            data = {**data, "parameters": {str(k): _parameter_value(str(k), v) for k, v in values}}
        return data

    @model_validator(mode="after")
    def _family(self) -> CampaignSpec:
        from setbased.campaign.families import FAMILIES

        if self.family not in FAMILIES:
            known = ", ".join(sorted(FAMILIES))
            raise ValueError(f"family: unknown family {self.family!r} (known: {known})")
        fam = FAMILIES[self.family]
        for name in self.controllers:
            if name not in fam.controllers:
                raise ValueError(
                    f"controllers: {name!r} is not a {fam.platform} controller "
                    f"(known: {', '.join(fam.controllers)})"
                )
        if len(set(self.controllers)) != len(self.controllers):
            raise ValueError("controllers: a controller is listed twice")
        fam.check_parameters(self.parameters)
        return self

    def identity(self) -> str:
        """Hash of everything that determines a run's result (not ``count`` or ``metrics``:
        a campaign may grow, and its table may be filtered)."""
        data = self.model_dump(mode="json", exclude={"count", "metrics", "description", "name"})
        data.pop("controllers")
        blob = json.dumps(data, sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: must be a number, got {_short(value)}")
    if not math.isfinite(value):
        raise ValueError(f"{where}: must be finite, got {value!r}")
    return float(value)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _parameter_value(name: str, value: Any) -> Any:
    """One ``parameters`` entry as a value, a list of values or a :class:`RangeSpec`."""
    where = f"parameters.{name}"
    if isinstance(value, dict):
        for key in value:
            if key not in ("min", "max"):
                raise ValueError(f"{where}.{key}: unknown key (a range has only min and max)")
        if set(value) != {"min", "max"}:
            raise ValueError(f"{where}: a range needs both min and max, got {_short(value)}")
        low, high = _number(f"{where}.min", value["min"]), _number(f"{where}.max", value["max"])
        if high < low:
            raise ValueError(f"{where}: max ({high:g}) must not be below min ({low:g})")
        return RangeSpec(min=low, max=high)
    if isinstance(value, list):
        for i, item in enumerate(value):
            _scalar(f"{where}.{i}", item)
        return value
    _scalar(where, value)
    return value


def _scalar(where: str, value: Any) -> None:
    if isinstance(value, (bool, str)):
        return
    if isinstance(value, (int, float)):
        _number(where, value)
        return
    raise ValueError(
        f"{where}: must be a value, a list of values or {{ min = ..., max = ... }}, "
        f"got {_short(value)}"
    )


def parse_campaign(data: dict[str, Any], *, source: str = "<campaign>") -> CampaignSpec:
    """Validate an already-parsed campaign mapping.

    Raises:
        CampaignError: schema violation, unknown family, parameter or controller.
    """
    try:
        return CampaignSpec.model_validate(data)
    except PydanticValidationError as exc:
        err = scenario_error(source, exc)
        field, problem = err.field, err.problem
        if ": " in problem and field == "":  # a model-level check names its own field
            field, problem = problem.split(": ", 1)
        raise CampaignError(source, field, problem) from None


def _builtin_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "campaigns" / "builtin"


def builtin_campaigns() -> list[Path]:
    """The built-in campaign files, sorted by name."""
    return sorted(_builtin_dir().glob("*.toml"))


def load_campaign(name_or_path: str | Path) -> CampaignSpec:
    """Read and validate a campaign file (a path, or the name of a built-in campaign).

    Raises:
        CampaignError: missing or unreadable file, TOML syntax error, schema violation.
    """
    path = Path(name_or_path)
    if not path.is_file():
        builtin = _builtin_dir() / f"{path.name}.toml"
        if path.suffix != ".toml" and str(name_or_path) == path.name and builtin.is_file():
            path = builtin
        else:
            names = ", ".join(p.stem for p in builtin_campaigns())
            raise CampaignError(
                str(name_or_path), "", f"no such campaign file (built-in campaigns: {names})"
            )
    source = str(name_or_path)
    try:  # the scenario files' hardened reader: size, UTF-8, nesting, huge integers
        data = read_toml(path, source)
        check_structure(data, source=source)
    except ScenarioError as exc:
        raise CampaignError(source, exc.field, exc.problem) from None
    return parse_campaign(data, source=source)
