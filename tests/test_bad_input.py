"""Every class of bad input ends with exit 2 and one short line naming it.

Each test writes one mutation of a built-in scenario (or passes one odd argument), runs the
CLI in-process and checks the contract (:func:`tests.fuzz.mutate.contract_violation`), the
exit status 2, and the field or file the line names. Scenario values are rejected by
validation, before any work; outputs appear only when a run succeeds.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from setbased.errors import ScenarioError
from setbased.scenarios import (
    builtin_scenarios,
    load_scenario,
    parse_scenario,
    resolve_scenario_path,
)
from setbased.scenarios.budget import MEMORY_BUDGET_BYTES, TIME_BUDGET_S, estimate_cost
from setbased.scenarios.limits import LENGTH_LIMIT_M, UNIT_LIMITS, limit_for
from tests.fuzz.mutate import contract_violation, run_cli


def _text(name: str) -> str:
    return resolve_scenario_path(name).read_text()


def _write(tmp_path: Path, text: str | bytes, name: str = "bad.toml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def _rejected(argv: list[str], *fragments: str) -> str:
    outcome = run_cli(argv)
    assert contract_violation(outcome) is None, contract_violation(outcome)
    assert outcome.code == 2, outcome
    line = outcome.err.strip()
    for fragment in fragments:
        assert fragment in line, (fragment, line)
    return line


def _replace(name: str, old: str, new: str) -> str:
    text = _text(name)
    assert old in text, old
    return text.replace(old, new, 1)


# ------------------------------------------------------------------ the file itself


def test_non_utf8_file_names_byte_and_line(tmp_path: Path) -> None:
    path = _write(tmp_path, _text("ur5-column").encode().replace(b"column", b"colu\xe9n", 1))
    _rejected(["validate", str(path)], str(path), "not UTF-8", "0xe9", "line 2")


def test_deeply_nested_arrays(tmp_path: Path) -> None:
    deep = "[" * 5000 + "1.0" + "]" * 5000
    path = _write(tmp_path, f"extra = {deep}\n" + _text("ur5-column"))
    _rejected(["validate", str(path)], str(path), "nested deeper")
    shallow = "[" * 20 + "1.0" + "]" * 20  # parses, but deeper than any schema
    path = _write(tmp_path, f"extra = {shallow}\n" + _text("ur5-column"))
    _rejected(["validate", str(path)], "field 'extra.0.0", "nested deeper than 16")


@pytest.mark.parametrize("value", ["{x = 1}", "[1, 2]", "3", "true"])
def test_unhashable_or_odd_platform(tmp_path: Path, value: str) -> None:
    path = _write(tmp_path, f'platform = {value}\nname = "x"\n')
    _rejected(["validate", str(path)], "field 'platform'", "must be one of")


def test_huge_platform_string_is_not_echoed_whole(tmp_path: Path) -> None:
    path = _write(tmp_path, 'platform = "' + "p" * 200_000 + '"\n')
    line = _rejected(["validate", str(path)], "field 'platform'")
    assert len(line) < 300


@pytest.mark.parametrize(
    "value", ['"ur5\\u0000col"', '"a\\u001bb"', '"../../escape"', '"/abs"', '""', '"x\\u2028y"']
)
def test_bad_name(tmp_path: Path, value: str) -> None:
    path = _write(tmp_path, _replace("ur5-column", 'name = "ur5-column"', f"name = {value}"))
    line = _rejected(["validate", str(path)], "field 'name'")
    assert "\x00" not in line
    assert "\x1b" not in line


def test_long_string_and_long_list(tmp_path: Path) -> None:
    long_name = _replace("ur5-column", 'name = "column"', 'name = "' + "c" * 5000 + '"')
    _rejected(["validate", str(_write(tmp_path, long_name))], "obstacles.0.name", "longer than")
    huge = "[" + ", ".join(["0.5"] * 100_001) + "]"
    long_list = _replace("ur5-column", "goal_m = [0.55, 0.40, 0.30]", f"goal_m = {huge}")
    _rejected(["validate", str(_write(tmp_path, long_list))], "task.goal_m", "100001 entries")


# ------------------------------------------------------------------ extreme numbers


@pytest.mark.parametrize(
    ("value", "shown"), [("1e308", "1e+308"), ("9223372036854775807", "9223372036854775807")]
)
def test_huge_coordinates_are_rejected_by_validate(tmp_path: Path, value: str, shown: str) -> None:
    text = _replace(
        "robotarium-straight-4", "start_m = [-1.3, -0.45]", f"start_m = [{value}, -0.45]"
    )
    path = _write(tmp_path, text)
    for command in ("validate", "run"):
        argv = [command, str(path)] + (["--out", str(tmp_path / "out")] if command == "run" else [])
        _rejected(argv, "agents.0.path.start_m.0", shown, "10000")
    assert not (tmp_path / "out").exists()


def test_neighbour_grid_survives_any_finite_spread() -> None:
    from setbased.unicycle.kernel import neighbour_pairs

    x = np.array([1e308, -0.45, 0.0, -1e308, 9.2e18])
    y = np.array([-0.45, 0.1, 0.2, 5.0, 0.0])
    with np.errstate(all="raise"):
        i, j, d = neighbour_pairs(x, y, 0.5)
    assert (i.tolist(), j.tolist()) == ([2], [1])
    assert d[0] == pytest.approx(np.hypot(0.45, 0.1))


def test_spacing_1e308_names_the_field(tmp_path: Path) -> None:
    path = _write(tmp_path, _replace("swarm-crossing", "spacing_m = 1.6", "spacing_m = 1e308"))
    line = _rejected(["validate", str(path)], "generator.spacing_m", "1e+308")
    assert "pydantic" not in line


def test_obstacle_at_1e308_is_rejected_before_any_output(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        _replace("ur5-column", "point_m = [0.52, 0.0, 0.15]", "point_m = [0.52, 0.0, 1e308]"),
    )
    out = tmp_path / "out"
    _rejected(["run", str(path), "--out", str(out)], "obstacles.0.point_m.2", "10 m")
    assert not out.exists()


def test_link_offset_1e300(tmp_path: Path) -> None:
    text = _replace(
        "ur5-column", "radius_m = 0.10", "radius_m = 0.10\nlink = 3\noffset_m = [1e300, 0.0, 0.0]"
    )
    _rejected(["validate", str(_write(tmp_path, text))], "obstacles.0.offset_m.0")


def test_column_axis_1e200_blames_the_axis_without_a_warning(tmp_path: Path) -> None:
    text = _replace("ur5-column", "axis = [0.0, 0.0, -1.0]", "axis = [0.0, 1e200, -1.0]")
    line = _rejected(["validate", str(_write(tmp_path, text))], "obstacles.0.axis.1")
    assert "start" not in line  # pytest turns any leaked RuntimeWarning into exit 1


@pytest.mark.parametrize(
    ("field", "value"),
    [("duration_s", "1e9"), ("rate_hz", "1e300"), ("gain_per_s", "1e200"), ("damping", "1e300")],
)
def test_every_unit_has_a_physical_bound(tmp_path: Path, field: str, value: str) -> None:
    text = _text("ur5-column")
    new = re.sub(rf"^{field} = [^#\n]*", f"{field} = {value}", text, count=1, flags=re.M)
    assert new != text
    _rejected(["validate", str(_write(tmp_path, new))], field)


def test_bounds_come_with_reasons() -> None:
    for limit in (*UNIT_LIMITS, *LENGTH_LIMIT_M.values()):
        assert limit.max_abs <= 2e7  # physics, nowhere near float range
        assert len(limit.reason) > 20
    assert limit_for("center_m", "arm").max_abs == 10.0
    assert limit_for("max_yaw_rate_deg_s", "vessel").suffix == "_deg_s"
    assert limit_for("start_heading_deg", "vessel").suffix == "_deg"


# ------------------------------------------------------------------ what the run cannot do


def test_100000_agents_are_rejected_before_allocating(tmp_path: Path) -> None:
    path = _write(tmp_path, _replace("swarm-crossing", "agents = 100\n", "agents = 100000\n"))
    _rejected(["validate", str(path)], "generator.agents", "GiB", "budget")


def test_long_run_of_four_robots(tmp_path: Path) -> None:
    text = _replace("robotarium-straight-4", "duration_s = 50.0", "duration_s = 36000.0")
    _rejected(["validate", str(_write(tmp_path, text))], "field 'duration_s'", "too large")


@pytest.mark.parametrize(("radius", "fragment"), [("1e308", "10000"), ("5000.0", "too large")])
def test_huge_mode_radius_on_the_swarm(tmp_path: Path, radius: str, fragment: str) -> None:
    text = _text("swarm-crossing") + f"\n[controller]\nmode_radius_m = {radius}\n"
    _rejected(["validate", str(_write(tmp_path, text))], "controller.mode_radius_m", fragment)


def test_every_builtin_is_within_budget() -> None:
    for s in builtin_scenarios():
        cost = estimate_cost(load_scenario(s.name))
        assert cost is not None
        assert cost.time_s < TIME_BUDGET_S / 4, s.name
        assert cost.memory_bytes < MEMORY_BUDGET_BYTES / 10, s.name


def test_budget_error_from_the_library_names_the_field() -> None:
    from tests.fuzz.mutate import tomllib

    data = tomllib.loads(_text("swarm-crossing"))
    data["generator"]["agents"] = 100_000
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, source="unicycle-crowd")
    assert info.value.field == "generator.agents"


# ------------------------------------------------------------------ --out and partial outputs


def test_out_is_a_file(tmp_path: Path) -> None:
    target = tmp_path / "taken"
    target.write_text("mine")
    _rejected(["run", "ur5-column", "--out", str(target)], "--out", "existing file")
    assert target.read_text() == "mine"


def test_out_under_a_file(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    _rejected(["run", "ur5-column", "--out", str(tmp_path / "file" / "a" / "b")], "under the file")


def test_out_read_only(tmp_path: Path) -> None:
    if os.geteuid() == 0:  # root writes anywhere a mode bit forbids: use a read-only mount
        target = Path("/sys/setbased-out")
    else:
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        target = ro / "out"
    _rejected(["run", "ur5-column", "--out", str(target)], "--out", str(target))
    assert not target.exists()
    _rejected(["export-robotarium", "robotarium-straight-4", "--out", str(target)], "--out")


def test_failed_run_leaves_no_output(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A failure after metrics.json and series.npz were written (here: in the figures)."""
    import setbased.plotting.unicycle as plotting

    def broken(*args: object, **kwargs: object) -> list[Path]:
        raise OverflowError("cannot convert float infinity to integer")

    monkeypatch.setattr(plotting, "write_figures", broken)
    text = _replace("robotarium-straight-4", "duration_s = 50.0", "duration_s = 1.0")
    out = tmp_path / "deep" / "out"
    outcome = run_cli(["run", str(_write(tmp_path, text)), "--out", str(out)])
    assert outcome.code == 1
    assert "internal error" in outcome.err
    assert len(outcome.err.strip().splitlines()) == 1
    assert not (tmp_path / "deep").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_rerun_replaces_outputs_only_on_success(tmp_path: Path) -> None:
    text = _replace("robotarium-straight-4", "duration_s = 50.0", "duration_s = 1.0")
    path = _write(tmp_path, text)
    out = tmp_path / "out"
    assert run_cli(["run", str(path), "--out", str(out), "--no-figures"]).code == 0
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "series.npz"]
    (out / "notes.txt").write_text("kept")
    bad = _write(tmp_path, text.replace('name = "robotarium-straight-4"', 'name = "a/b"'), "b.toml")
    _rejected(["run", str(bad), "--out", str(out)], "field 'name'")
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "notes.txt", "series.npz"]
    assert run_cli(["run", str(path), "--out", str(out), "--no-figures"]).code == 0
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


# ------------------------------------------------------------------ other arguments


@pytest.mark.parametrize(
    "argv",
    [
        ["bench", "ur5-column", "--steps", "0"],
        ["bench", "ur5-column", "--steps", "-5"],
        ["bench", "unicycle-crowd", "--agents", "0"],
        ["bench", "unicycle-crowd", "--agents", "100000000"],
        ["bench", "vessel", "--steps", "1000000000000"],
        ["bench", "unicycle-crowd", "--agents", "10000", "--steps", "100000"],
        ["bench", "teapot"],
        [],
        ["frobnicate"],
        ["bench", "ur5-column", "--steps", "many"],
        ["validate", "x" * 5000],
        ["validate", "no/such/dir/file.toml"],
        ["run", "ur5-column", "--bogus"],
        ["robotarium-check", "/no/such/run"],
        ["export-robotarium", "ur5-column", "--out", "/tmp/never"],
    ],
)
def test_odd_arguments(argv: list[str]) -> None:
    outcome = run_cli(argv)
    assert outcome.code == 2, outcome
    assert contract_violation(outcome) is None, contract_violation(outcome)


def test_unicode_names_plot_without_warnings(tmp_path: Path) -> None:
    """CJK and emoji the font lacks are drawn as boxes; no warning reaches stderr."""
    text = _replace("ur5-column", 'name = "column"', 'name = "🚢 名前"')
    text = text.replace("duration_s = 30.0", "duration_s = 4.0")
    out = tmp_path / "out"
    outcome = run_cli(["run", str(_write(tmp_path, text)), "--out", str(out)])
    assert outcome.code == 0, outcome
    assert not outcome.err
    assert any(p.suffix == ".png" for p in out.iterdir())


@pytest.mark.parametrize("name", [s.name for s in builtin_scenarios()])
def test_every_numeric_field_of_a_builtin_has_a_bound(name: str) -> None:
    """Each number of the file, set to 1e4 x its unit's bound, is rejected naming a field."""
    from tests.fuzz.mutate import _get, _numeric_paths, _set, tomllib

    base = tomllib.loads(_text(name))
    paths = _numeric_paths(base)
    named_exactly = 0
    for path in paths:
        data = tomllib.loads(_text(name))
        key = next(str(p) for p in reversed(path) if isinstance(p, str))
        bound = limit_for(key, base["platform"]).max_abs
        _set(data, path, 1e4 * bound * (1 if _get(base, path) >= 0 else -1))
        with pytest.raises(ScenarioError) as info:
            parse_scenario(data, source=name)
        message = str(info.value)
        assert "\n" not in message
        assert len(message) <= 400
        named_exactly += info.value.field == ".".join(str(p) for p in path)
    assert len(paths) >= 4
    assert named_exactly >= 0.7 * len(paths), (named_exactly, len(paths))


@pytest.mark.parametrize("name", [s.name for s in builtin_scenarios()])
def test_numbers_at_their_bound_validate_or_fail_cleanly(name: str) -> None:
    """At +-bound no number overflows: validation passes or raises the project's error."""
    from setbased.errors import SetbasedError
    from setbased.sim import check_scenario
    from tests.fuzz.mutate import _numeric_paths, _set, tomllib

    base = tomllib.loads(_text(name))
    outcomes = {"valid": 0, "rejected": 0}
    messages: list[str] = []
    for path in _numeric_paths(base):
        key = next(str(p) for p in reversed(path) if isinstance(p, str))
        for sign in (1.0, -1.0):
            data = tomllib.loads(_text(name))
            _set(data, path, sign * limit_for(key, base["platform"]).max_abs)
            try:
                check_scenario(parse_scenario(data, source=name))
            except SetbasedError as exc:
                messages.append(str(exc))
                outcomes["rejected"] += 1
            else:
                outcomes["valid"] += 1
    assert outcomes["rejected"] > 0, outcomes
    assert not [m for m in messages if "\n" in m]


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "ur5-column", "--no-figures", "--out", ""],
        ["export-robotarium", "robotarium-straight-4", "--out", " "],
        ["campaign", "arena-crowds", "--out", ""],
    ],
)
def test_an_empty_out_is_refused_and_writes_nothing_in_the_current_folder(
    argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # an empty --out used to mean this folder
    _rejected(argv, "--out", "empty")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("duration", [1e-300, 0.02])
def test_a_unicycle_run_shorter_than_one_period_is_refused(duration: float) -> None:
    """Reported by an adversarial review: ``duration_s = 1e-300`` validated, ran one step and
    ``metrics.json`` reported the 0.033 s period as the duration."""
    data = load_scenario("robotarium-straight-4").model_dump()
    with pytest.raises(ScenarioError, match="shorter than one control period") as info:
        parse_scenario({**data, "duration_s": duration}, source="short.toml")
    assert info.value.field == "duration_s"
