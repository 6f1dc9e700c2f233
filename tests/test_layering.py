"""The layers read one way, and no module imports itself back through another.

Every ``import`` statement of every module counts: top-level, inside a function (a lazy
import is still a dependency) and under ``TYPE_CHECKING``. ``from a.b import c`` is an edge to
the module ``a.b.c`` when that is a module, else to ``a.b``. A package's ``__init__`` is a
facade that re-exports; it has its own layer (that of the highest module it re-exports).

The layers, bottom to top (a module may import its own layer, acyclically, and any below):

0. foundation: ``errors``, ``_validation``, ``contract`` (numpy only);
1. ``core`` (Sec. 2);
2. applications and the platforms' pure dynamics: ``arm``, ``mobile``, ``unicycle``,
   ``vessel``, ``platforms`` (one layer: ``unicycle`` reads the robot parameters of
   ``platforms.unicycle``; ``platforms`` imports no application);
3. scenario schemas: ``scenarios.base`` and the per-platform models (they validate paths
   with ``mobile`` and vessel parameters with ``platforms``);
4. builders: ``unicycle.setup`` (scenario -> fleet setup), the ``unicycle`` facade and
   ``baselines`` (controllers made from a scenario, which the simulators resolve lazily);
5. ``sim`` (the closed loop, the simulators, the typed results, the Robotarium export);
6. ``plotting`` and the per-platform benchmarks ``bench.*``;
7. the platform registry ``setbased.platform`` (its loaders import 5-6 lazily);
8. shells over the registry: ``sim.runner``, ``scenarios.loading``, ``bench.targets``, the
   ``scenarios``, ``sim`` and ``bench`` facades, ``envs``, ``campaign``;
9. ``cli``, the ``setbased`` facade, ``__main__``.
"""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

import setbased

SRC = Path(setbased.__file__).parent

#: (layer name, exact module names, module prefixes), bottom first.
LAYERS: tuple[tuple[str, frozenset[str], tuple[str, ...]], ...] = (
    (
        "foundation",
        frozenset(),
        ("setbased.errors", "setbased._validation", "setbased.contract"),
    ),
    ("core", frozenset(), ("setbased.core",)),
    (
        "applications",
        frozenset(),
        (
            "setbased.arm",
            "setbased.mobile",
            "setbased.unicycle",
            "setbased.vessel",
            "setbased.platforms",
        ),
    ),
    (
        "schemas",
        frozenset(),
        (
            "setbased.scenarios.base",
            "setbased.scenarios.arm",
            "setbased.scenarios.arm_model",
            "setbased.scenarios.limits",
            "setbased.scenarios.budget",
            "setbased.scenarios.vessel",
            "setbased.scenarios.unicycle",
        ),
    ),
    # baselines: other controllers made from a scenario, resolved lazily by the simulators
    (
        "builders",
        frozenset(
            {
                "setbased.unicycle",
                "setbased.unicycle.setup",
                "setbased.unicycle.controller",
                "setbased.unicycle.crowds",
                "setbased.arm.random_family",
                "setbased.vessel.encounters",
            }
        ),
        (),
    ),
    # baselines: other controllers made from a scenario, resolved lazily by the simulators
    ("sim", frozenset(), ("setbased.sim", "setbased.baselines")),
    ("plotting", frozenset(), ("setbased.plotting", "setbased.bench")),
    ("registry", frozenset({"setbased.platform"}), ()),
    (
        "shells",
        frozenset(
            {
                "setbased.sim",
                "setbased.sim.runner",
                "setbased.scenarios",
                "setbased.scenarios.loading",
                "setbased.bench",
                "setbased.bench.targets",
            }
        ),
        ("setbased.envs", "setbased.campaign"),
    ),
    ("cli", frozenset({"setbased", "setbased.__main__"}), ("setbased.cli",)),
)


def _all_modules(root: Path = SRC) -> dict[str, Path]:
    """Every module of the package, by walking its files (nothing is imported)."""
    out: dict[str, Path] = {}
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _all_modules()

#: Modules that run when imported (a ``__main__``, the Robotarium script template).
SCRIPTS = frozenset({"setbased.__main__", "setbased.unicycle.robotarium_template.main_template"})


def layer_of(module: str) -> int:
    """Index in :data:`LAYERS`: an exact name wins over the longest matching prefix."""
    for index, (_, exact, _) in enumerate(LAYERS):
        if module in exact:
            return index
    best, best_len = -1, -1
    for index, (_, _, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            hit = module == prefix or module.startswith(prefix + ".")
            if hit and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    if best < 0:
        raise AssertionError(f"{module} is in no layer: add it to LAYERS")
    return best


def _imports(module: str, path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "setbased")
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            if base.split(".")[0] != "setbased":
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                out.add(sub if sub in MODULES else base)
    out.discard(module)
    return out


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def test_every_import_names_a_real_module():
    for module, targets in GRAPH.items():
        missing = sorted(t for t in targets if t not in MODULES)
        assert not missing, f"{module} imports unknown setbased modules {missing}"


def test_the_layers_read_one_way():
    upward = []
    for module, targets in GRAPH.items():
        for target in targets:
            if layer_of(target) > layer_of(module):
                upward.append(
                    f"{module} ({LAYERS[layer_of(module)][0]}) -> "
                    f"{target} ({LAYERS[layer_of(target)][0]})"
                )
    assert not upward, "imports against the layering:\n" + "\n".join(sorted(upward))


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def _cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[frozenset[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(frozenset(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


#: Module cycles inside one package that are known and owned elsewhere; none may be added.
#: Remove an entry when its cycle is gone (the vessel one goes with the vessel's typed result).
KNOWN_CYCLES = {
    # DHChain's convenience methods (TYPE_CHECKING + lazy import) return ArmState.
    frozenset({"setbased.arm.dh", "setbased.arm.kinematics"}),
    # compute_metrics reads the (T, 23) COLUMNS of sim.vessel, which re-exports it.
    frozenset({"setbased.sim.vessel", "setbased.sim.vessel_outputs"}),
}


def test_no_import_cycles_between_modules():
    new = [sorted(c) for c in _cycles(GRAPH) if c not in KNOWN_CYCLES]
    assert not new, f"import cycles: {new}"


def test_no_import_cycles_between_packages():
    # unicycle/ and sim/ used to import each other (the Robotarium export ran the simulator).
    # The registry and the shells above it (runner, loading, bench targets, the facades) sit
    # in the packages they serve by design; every module below the registry counts.
    builders = next(exact for name, exact, _ in LAYERS if name == "builders")

    def package(module: str) -> str:  # the builders (scenario -> objects) are a layer of their own
        if module in builders:
            return "builders"
        if module.startswith("setbased.baselines"):  # resolved lazily by the simulators
            return "setbased.sim"
        return ".".join(module.split(".")[:2])

    below = layer_of("setbased.platform")
    graph: dict[str, set[str]] = {}
    for module, targets in GRAPH.items():
        if layer_of(module) >= below:
            continue
        graph.setdefault(package(module), set()).update(
            package(t) for t in targets if package(t) != package(module)
        )
    cycle = _find_cycle(graph)
    assert cycle is None, "package cycle: " + " -> ".join(cycle or [])


def test_the_checker_sees_a_cycle_and_an_upward_import():
    # The test above must be able to fail: a planted cycle and a planted upward edge.
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [frozenset({"a", "b"})]
    assert layer_of("setbased.core.stack") < layer_of("setbased.sim.arm")
    assert layer_of("setbased.platform") > layer_of("setbased.plotting.arm")
    assert layer_of("setbased.scenarios.loading") > layer_of("setbased.platform")
    assert layer_of("setbased.scenarios.arm") < layer_of("setbased.sim.arm")
    # lazy and TYPE_CHECKING imports count
    assert "setbased.sim.arm" in GRAPH["setbased.platform"]
    assert "setbased.sim.vessel" in GRAPH["setbased.platform"]


def test_every_module_imports_first_in_a_fresh_interpreter_state():
    # Import each module as the first setbased module (a cycle that only bites in one
    # import order shows here), then restore the modules the other tests hold.
    saved = {k: v for k, v in sys.modules.items() if k.split(".")[0] == "setbased"}
    failures = []
    try:
        for module in sorted(MODULES):
            if module in SCRIPTS:
                continue
            for name in [k for k in sys.modules if k.split(".")[0] == "setbased"]:
                del sys.modules[name]
            try:
                importlib.import_module(module)
            except ImportError as exc:  # a partially initialised module, a missing name
                failures.append(f"{module}: {exc}")
    finally:
        for name in [k for k in sys.modules if k.split(".")[0] == "setbased"]:
            del sys.modules[name]
        sys.modules.update(saved)
    assert not failures, "\n".join(failures)
