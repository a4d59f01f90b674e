"""exoctl's imports form layers: no circle, and no import runs back up (issue 25).

Read from the source, every import counted, those inside functions too: a late import that runs
back up is still a circle, only one that fails later.
"""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

#: Top first. A module may import its own group and any group below its own, never one above.
#: Groups on one line are siblings: neither imports the other.
LAYERS = [
    ["exoctl.cli"],
    ["exoctl.bringup"],  # exoctl device check: above exoctl.device, whose parts it uses
    ["exoctl.bench", "exoctl.device", "exoctl.export", "exoctl.safety_sweep", "exoctl.studies"],
    ["exoctl.scenarios"],
    [
        "exoctl.design",
        "exoctl.hardware",
        "exoctl.ik",
        "exoctl.safety",
        "exoctl.sim",
        "exoctl.video",
    ],
    ["exoctl.models"],
    ["exoctl.params", "exoctl.figures", "exoctl.files"],
    ["exoctl.errors", "exoctl._core", "exoctl._devtools"],
]
#: The same inside exoctl.scenarios (its __init__ is the package's face, at the top): the registry
#: of kinds above one module per kind, siblings that share only what lies below them.
SCENARIO_LAYERS = [
    ["exoctl.scenarios"],
    ["exoctl.scenarios.schema"],
    ["exoctl.scenarios.kinds"],
    # One module per kind (every module of exoctl.scenarios.kinds but common), siblings.
    sorted(
        f"exoctl.scenarios.kinds.{path.stem}"
        for path in (SRC / "exoctl" / "scenarios" / "kinds").glob("*.py")
        if path.stem not in ("__init__", "common")
    ),
    ["exoctl.scenarios.report", "exoctl.scenarios.stability"],
    ["exoctl.scenarios.kinds.common"],
    ["exoctl.scenarios.admittance_design"],
]
#: The command line: its __init__ builds the parser from one module per command group; the groups
#: are siblings and share only _common.
CLI_LAYERS = [
    ["exoctl.cli.__main__"],
    ["exoctl.cli"],
    [
        "exoctl.cli.bench",
        "exoctl.cli.controller",
        "exoctl.cli.design",
        "exoctl.cli.device",
        "exoctl.cli.hardware",
        "exoctl.cli.models",
        "exoctl.cli.runs",
        "exoctl.cli.safety",
        "exoctl.cli.scenarios",
        "exoctl.cli.studies",
    ],
    ["exoctl.cli._common"],
]
COMPILED = {"exoctl._core", "exoctl._devtools"}


def modules() -> dict[str, Path]:
    found = {}
    for path in (SRC / "exoctl").rglob("*.py"):
        parts = path.relative_to(SRC).with_suffix("").parts
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the exoctl modules it imports (`from exoctl import models`: exoctl.models)."""
    mods = modules()
    known = set(mods) | COMPILED

    def owner(name):
        while name not in known:
            name = name.rpartition(".")[0]
        return name

    graph = {}
    for name, path in mods.items():
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets |= {owner(a.name) for a in node.names if a.name.startswith("exoctl")}
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("exoctl"):
                assert node.level == 0, f"{name}: relative import"
                for a in node.names:
                    full = f"{node.module}.{a.name}"
                    targets.add(full if full in known else owner(node.module))
        graph[name] = targets - {name}
    return graph


def rank(module: str, layers) -> tuple[int, str] | None:
    """(layer index, group) of the longest group that holds `module`."""
    best = None
    for index, groups in enumerate(layers):
        for group in groups:
            if module == group or module.startswith(group + "."):
                if best is None or len(group) > len(best[1]):
                    best = (index, group)
    return best


def test_every_module_has_a_layer():
    missing = [m for m in modules() if m != "exoctl" and rank(m, LAYERS) is None]
    # Each module of exoctl.scenarios is a group of SCENARIO_LAYERS of its own.
    missing += [
        m
        for m in modules()
        if m.startswith("exoctl.scenarios.") and rank(m, SCENARIO_LAYERS)[1] != m
    ]
    missing += [
        m
        for m in modules()
        if m.startswith("exoctl.cli.") and rank(m, CLI_LAYERS)[1] == "exoctl.cli"
    ]
    assert not missing, f"modules in no layer of their LAYERS: {missing}"


def upward_imports(graph) -> list[str]:
    found = []
    for source, targets in graph.items():
        for target in targets:
            if target == "exoctl":  # the package itself: its __init__ imports only errors
                continue
            for layers in (LAYERS, SCENARIO_LAYERS, CLI_LAYERS):
                a, b = rank(source, layers), rank(target, layers)
                if a is None or b is None or a[1] == b[1]:
                    continue
                if b[0] <= a[0]:
                    found.append(f"{source} -> {target}")
                break
    return sorted(found)


def circle(graph) -> list[str] | None:
    done, stack = set(), []

    def visit(module):
        if module in stack:
            return stack[stack.index(module) :] + [module]
        if module in done:
            return None
        stack.append(module)
        for target in sorted(graph.get(module, ())):
            if found := visit(target):
                return found
        stack.pop()
        done.add(module)
        return None

    for module in sorted(graph):
        if found := visit(module):
            return found
    return None


def test_no_import_runs_back_up():
    found = upward_imports(import_graph())
    assert not found, "imports up or sideways across layers:\n" + "\n".join(found)


def test_no_circle():
    found = circle(import_graph())
    assert found is None, "import circle: " + " -> ".join(found)


def test_the_checks_catch_the_circles_of_before():
    # Imports issue 25 removed: one kind's module through another's (runners.py's late import of
    # admittance_experiments was one), the registry from below it, and the fault sweep inside
    # exoctl.safety importing the scenarios that import exoctl.safety.
    graph = import_graph()
    graph["exoctl.scenarios.kinds.lexos"].add("exoctl.scenarios.kinds.exoul7_admittance")
    graph["exoctl.scenarios.kinds.common"].add("exoctl.scenarios.kinds")
    graph["exoctl.safety.faults"].add("exoctl.scenarios.kinds.common")
    graph["exoctl.cli.device"].add("exoctl.cli.runs")  # one command group through another
    assert upward_imports(graph) == [
        "exoctl.cli.device -> exoctl.cli.runs",
        "exoctl.safety.faults -> exoctl.scenarios.kinds.common",
        "exoctl.scenarios.kinds.common -> exoctl.scenarios.kinds",
        "exoctl.scenarios.kinds.lexos -> exoctl.scenarios.kinds.exoul7_admittance",
    ]
    assert circle(graph) is not None
