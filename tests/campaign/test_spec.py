"""Campaign files: validated like scenarios, one readable line per problem, exit 2."""

import pytest

from setbased.campaign import CampaignError, load_campaign, parse_campaign
from setbased.cli.main import main

BASE = {"name": "c", "family": "unicycle-arena", "seed": 1, "count": 2}


def _error(data):
    with pytest.raises(CampaignError) as info:
        parse_campaign(data, source="c.toml")
    return info.value


def test_unknown_key_names_the_field():
    err = _error({**BASE, "cuont": 3})
    assert err.field == "cuont"
    assert "unknown key" in err.problem


def test_unknown_family_lists_the_known_ones():
    err = _error({**BASE, "family": "boats"})
    assert err.field == "family"
    assert "unicycle-arena" in err.problem
    assert "vessel-encounters" in err.problem


def test_unknown_parameter_lists_the_family_parameters():
    err = _error({**BASE, "parameters": {"agnets": 3}})
    assert err.field == "parameters.agnets"
    assert "agents" in err.problem


@pytest.mark.parametrize(
    ("params", "field", "fragment"),
    [
        ({"agents": {"min": 5, "max": 2}}, "parameters.agents", "max"),
        ({"agents": 0}, "parameters.agents", "below the smallest"),
        ({"agents": 2.5}, "parameters.agents", "integer"),
        ({"preset": "robot"}, "parameters.preset", "not one of"),
        ({"paths": {"min": 1, "max": 2}}, "parameters.paths", "numeric"),
        ({"agents": 13}, "parameters.agents", "above the largest allowed 12"),
        ({"duration_s": -1.0}, "parameters.duration_s", "below the smallest"),
        ({"agents": []}, "parameters.agents", "empty"),
    ],
)
def test_bad_parameter_values(params, field, fragment):
    err = _error({**BASE, "parameters": params})
    assert err.field.startswith(field), err
    assert fragment in str(err)


def test_controller_of_another_platform():
    err = _error({**BASE, "controllers": ["setbased", "vo"]})
    assert err.field == "controllers"
    assert "barrier" in err.problem


def test_count_and_seed_bounds():
    assert _error({**BASE, "count": 0}).field == "count"
    assert _error({**BASE, "seed": -1}).field == "seed"


def test_builtin_campaigns_validate():
    from setbased.campaign import builtin_campaigns

    paths = builtin_campaigns()
    assert len(paths) >= 3
    for path in paths:
        assert load_campaign(path.stem).name


def test_cli_bad_campaign_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text('name = "x"\nfamily = "unicycle-arena"\nseed = 1\ncount = 1\nparamters = {}\n')
    out = tmp_path / "out"
    code = main(["campaign", str(spec), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1
    assert lines[0].startswith("setbased: error: ")
    assert "paramters" in lines[0]
    assert not out.exists()


def test_cli_missing_file_and_toml_syntax(tmp_path, capsys):
    assert main(["campaign", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such campaign file" in capsys.readouterr().err
    bad = tmp_path / "syntax.toml"
    bad.write_text("name = \n")
    assert main(["campaign", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "TOML syntax error" in capsys.readouterr().err


def test_cli_bad_workers(tmp_path, capsys, write_spec):
    from tests.campaign.conftest import ARENA

    spec = write_spec(ARENA, 1)
    assert main(["campaign", str(spec), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
