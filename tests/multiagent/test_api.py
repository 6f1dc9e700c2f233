"""The public names of setbased.multiagent import."""

import importlib

import setbased.multiagent as ma


def test_every_public_name_imports():
    for name in ma.__all__:
        assert hasattr(ma, name), name
    for module in (
        "setbased.platforms.unicycle",
        "setbased.sim.multiagent",
        "setbased.plotting.unicycle",
        "setbased.bench.swarm",
    ):
        mod = importlib.import_module(module)
        for name in mod.__all__:
            assert hasattr(mod, name), (module, name)
