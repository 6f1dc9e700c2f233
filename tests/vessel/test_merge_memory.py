"""Merge mode keeps the active obstacle's identity while groups form and break."""

import itertools

import setbased.sim.vessel as sv
import setbased.vessel.controller as vc
from setbased.scenarios import load_scenario


def test_remap_active_follows_the_member_tuple():
    # avoiding obstacle 2 alone; then 0 and 1 merge, so it moves from index 2 to index 0
    assert sv.remap_active((2,), [(2,), (0, 1)]) == 0
    # the active virtual group keeps its identity wherever it is listed
    assert sv.remap_active((0, 1), [(2,), (0, 1)]) == 1
    # the group broke up (or grew): no longer the same obstacle, Algorithm 4 re-latches
    assert sv.remap_active((0, 1), [(0,), (1,), (2,)]) == -1
    assert sv.remap_active((0, 1), [(0, 1, 2)]) == -1
    assert sv.remap_active(None, [(0,), (1,)]) == -1


def test_merge_loop_passes_the_same_obstacle_as_active(monkeypatch):
    real = vc.algorithm4
    calls = []

    def spy(**kw):
        out = real(**kw)
        calls.append((kw["memory"].active, tuple(kw["obstacles"]), out.active))
        return out

    monkeypatch.setattr(vc, "algorithm4", spy)
    sv.simulate(load_scenario("usv-overlapping-merge"))
    wrong = []
    pairs = enumerate(itertools.pairwise(calls))
    for k, ((_, prev_obs, prev_active), (mem_active, obs, _)) in pairs:
        if prev_active < 0:
            continue
        want = prev_obs[prev_active]  # the buoys stand still: same state, same obstacle
        expect = obs.index(want) if want in obs else -1
        if mem_active != expect:
            wrong.append(k + 1)
    assert wrong == []  # before the fix: 2 steps where the index meant another obstacle
