"""DNV's trafficgen as the generator of the vessel-encounters family (optional extra)."""

import importlib.util
import math

import numpy as np
import pandas as pd
import pytest

from setbased.campaign import load_campaign, run_campaign
from setbased.campaign.encounters import ENCOUNTERS
from setbased.campaign.families import FAMILIES
from setbased.campaign.params import draw
from setbased.campaign.spec import CampaignError, parse_campaign
from tests.campaign.conftest import ENCOUNTERS as ENCOUNTER_SPEC

needs_trafficgen = pytest.mark.skipif(
    importlib.util.find_spec("trafficgen") is None, reason="trafficgen not installed"
)


@needs_trafficgen
@pytest.mark.parametrize("kind", ENCOUNTERS)
def test_trafficgen_places_the_encounter_it_was_asked_for(kind):
    fam = FAMILIES["vessel-encounters"]
    rng = np.random.default_rng(7)
    p = draw(fam.params, {"encounter": kind, "generator": "trafficgen"}, rng)
    scenario, derived = fam.generate(rng, p, "tg")
    assert derived["start_situation"] == kind
    target = scenario.targets[0]
    assert target.position_m == [derived["target_start_north_m"], derived["target_start_east_m"]]
    if kind == "overtaken":  # trafficgen's stand-on overtaking: 1.5-2 x the own speed
        assert 1.45 * scenario.speed_mps < target.speed_mps < 2.05 * scenario.speed_mps
    else:
        assert target.speed_mps < 0.95 * scenario.speed_mps  # the vessel schema's limit
    # trafficgen puts the target on a collision course, meeting after its vector time
    assert derived["dcpa_generated_m"] < 5.0
    assert math.isclose(derived["tcpa_generated_s"], p["tcpa_s"], rel_tol=0.25)


@needs_trafficgen
def test_trafficgen_draws_depend_only_on_the_run_generator():
    fam = FAMILIES["vessel-encounters"]

    def one(seed):
        rng = np.random.default_rng(seed)
        p = draw(fam.params, {"generator": "trafficgen"}, rng)
        return fam.generate(rng, p, "tg")[1]

    assert one(3) == one(3)
    assert one(3) != one(4)


@needs_trafficgen
def test_small_trafficgen_campaign(tmp_path, write_spec):
    text = ENCOUNTER_SPEC.replace("[parameters]", '[parameters]\ngenerator = "trafficgen"')
    spec = load_campaign(write_spec(text, 2))
    run = run_campaign(spec, tmp_path / "out", workers=1)
    assert (run.ran, run.errors) == (2, 0)
    df = pd.read_parquet(run.table_path)
    assert (df["param.generator"] == "trafficgen").all()
    assert (df["status"] == "ok").all()
    assert (df["param.start_situation"] == df["param.encounter"]).all()
    assert df["colregs_compliant"].notna().all()


def test_trafficgen_missing_is_refused_naming_the_extra(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "trafficgen" else real(name)
    )
    data = {
        "name": "t",
        "family": "vessel-encounters",
        "seed": 1,
        "count": 1,
        "controllers": ["setbased"],
        "parameters": {"generator": "trafficgen"},
    }
    with pytest.raises(CampaignError) as info:
        parse_campaign(data, source="c.toml")
    assert info.value.field == "parameters.generator"
    assert "setbased[trafficgen]" in str(info.value)
