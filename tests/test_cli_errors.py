"""The CLI's contract for bad input: exit status 2 and one readable line, no traceback."""

import subprocess
import sys

import pytest

from setbased.cli.main import main


def _run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _assert_one_line_error(err, *fragments):
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("setbased: error: ")
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0]


def test_unknown_scenario_name(capsys):
    code, _, err = _run(capsys, "run", "no-such-scenario")
    assert code == 2
    _assert_one_line_error(err, "no-such-scenario", "unknown scenario")


def test_missing_file(capsys, tmp_path):
    code, _, err = _run(capsys, "validate", str(tmp_path / "missing.toml"))
    assert code == 2
    _assert_one_line_error(err, "missing.toml")


def test_toml_syntax_error(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('platform = "arm"\nname = \n')
    code, _, err = _run(capsys, "validate", str(bad))
    assert code == 2
    _assert_one_line_error(err, "bad.toml", "TOML syntax error")


def test_unknown_platform(capsys, tmp_path):
    bad = tmp_path / "boat.toml"
    bad.write_text('platform = "submarine"\nname = "x"\n')
    code, _, err = _run(capsys, "validate", str(bad))
    assert code == 2
    _assert_one_line_error(err, "boat.toml", "platform", "submarine")


def test_unknown_bench_target(capsys):
    code, _, err = _run(capsys, "bench", "teapot")
    assert code == 2
    _assert_one_line_error(err, "teapot")


def test_usage_error_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["run"])
    assert info.value.code == 2


def test_console_script_exit_status(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "setbased", "validate", str(tmp_path / "nope.toml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_start_inside_safe_set_names_file_and_task(capsys, tmp_path):
    from setbased.scenarios import resolve_scenario_path

    text = resolve_scenario_path("ur5-column").read_text()
    bad = tmp_path / "inside.toml"
    # Put the column's axis through the start position of the end effector.
    bad.write_text(text.replace("point_m = [0.52, 0.0, 0.15]", "point_m = [0.50, -0.40, 0.30]"))
    code, _, err = _run(capsys, "run", str(bad), "--out", str(tmp_path / "out"))
    assert code == 2
    _assert_one_line_error(err, "inside.toml", "column", "start")


def test_value_error_message_is_short(capsys, tmp_path):
    from setbased.scenarios import resolve_scenario_path

    text = resolve_scenario_path("ur5-column").read_text()
    bad = tmp_path / "axis.toml"
    bad.write_text(text.replace("axis = [0.0, 0.0, -1.0]", "axis = [0.0, 0.0, 0.0]"))
    code, _, err = _run(capsys, "validate", str(bad))
    assert code == 2
    _assert_one_line_error(err, "axis.toml", "obstacles.0", "non-zero length")
    assert len(err) < 200


def test_validate_rejects_what_run_rejects(capsys, tmp_path):
    from setbased.scenarios import resolve_scenario_path

    text = resolve_scenario_path("ur5-column").read_text()
    bad = tmp_path / "inside.toml"
    bad.write_text(text.replace("point_m = [0.52, 0.0, 0.15]", "point_m = [0.50, -0.40, 0.30]"))
    code, _, err = _run(capsys, "validate", str(bad))
    assert code == 2
    _assert_one_line_error(err, "inside.toml", "column", "start")
