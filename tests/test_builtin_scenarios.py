"""Every built-in scenario file validates, is listed, and names itself after its file."""

import pytest

from setbased.cli.main import main
from setbased.platform import platform_names
from setbased.scenarios import builtin_scenarios, load_scenario

BUILTINS = builtin_scenarios()


def test_there_are_builtins_for_every_platform():
    assert {s.platform for s in BUILTINS} == set(platform_names())


@pytest.mark.parametrize("entry", BUILTINS, ids=[s.name for s in BUILTINS])
def test_builtin_validates(entry):
    scenario = load_scenario(entry.name)
    assert scenario.platform == entry.platform
    assert scenario.name == entry.name
    assert entry.description, "a built-in scenario needs a one-line description"
    # the same file loads by path too
    assert load_scenario(entry.path).name == entry.name


def test_list_shows_every_builtin(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for entry in BUILTINS:
        assert entry.name in out


def test_validate_command(capsys):
    name = BUILTINS[0].name
    assert main(["validate", name]) == 0
    assert "valid" in capsys.readouterr().out


def test_misspelled_key_is_rejected(capsys, tmp_path):
    entry = BUILTINS[0]
    text = entry.path.read_text()
    bad = tmp_path / "typo.toml"
    bad.write_text(text.replace("description", "descripton", 1))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "typo.toml" in err
    assert "descripton" in err
    assert "unknown key" in err


def test_builtin_name_wins_over_a_directory_of_that_name(tmp_path, monkeypatch):
    # A previous `setbased run NAME --out NAME` leaves a directory called NAME behind.
    monkeypatch.chdir(tmp_path)
    (tmp_path / BUILTINS[0].name).mkdir()
    assert load_scenario(BUILTINS[0].name).name == BUILTINS[0].name
