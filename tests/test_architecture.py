"""The folder tree is the architecture: layers import downwards only (docs/architecture.md).

Every ``import`` of an ltlplan module, at the top of a file or inside a function, is read from the sources
with ``ast``; an import under ``if TYPE_CHECKING:`` is a type annotation, not a dependency, and is not
counted. A module may import its own package and the layers below its own; never a layer above, nor a
sibling package of its own layer. The one sanctioned upward call is a result drawing itself: ``.plot()``
(and ``.animate()``) import :mod:`ltlplan.viz` inside the method, as python-control's results do, so that
the computing modules never load matplotlib. The base layer's small modules count as one unit.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "ltlplan"

# Lowest first. A unit is a top-level module or subpackage of ltlplan (planning/guided counts as planning).
LAYERS: list[set[str]] = [
    {"errors", "sizing", "ragged", "_ragged_kernels", "stats", "_lazy",    # the base; ``__init__`` names
     "_jit", "__init__"},                                                  #   the verbs lazily, by string
    {"world"},                                                             # maps, regions, files
    {"motion", "automata", "patterns"},                                    # robots (OMPL), formulas (Spot),
                                                                           #   mission patterns (no Spot)
    {"roadmap"},                                                           # PRM, transition systems
    {"planning", "mdp"},                                                   # the two regimes
    {"experiments"},                                                       # sweeps over both
    {"viz"},                                                               # drawing results
    {"cli"},                                                               # the command line
    {"__main__"},                                                          # ``python -m ltlplan``
]
LEVEL = {unit: k for k, layer in enumerate(LAYERS) for unit in layer}
DRAWING_METHODS = ("plot", "animate")


def _is_module(name: str) -> bool:
    return (PACKAGE / f"{name}.py").is_file() or (PACKAGE / name / "__init__.py").is_file()


def _unit(module: str) -> str:
    parts = module.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(tree: ast.AST):
    """(imported module, enclosing function name or None) for every ltlplan import not under TYPE_CHECKING."""
    out = []

    def visit(node: ast.AST, function: str | None) -> None:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.orelse:
                visit(child, function)
            return
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            function = node.name
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("ltlplan"):
            if node.module == "ltlplan":   # ``from ltlplan import _ragged_kernels``: a module, or a name
                out.extend((f"ltlplan.{a.name}" if _is_module(a.name) else "ltlplan", function)
                           for a in node.names)
            else:
                out.append((node.module, function))
        elif isinstance(node, ast.Import):
            out.extend((a.name, function) for a in node.names if a.name.startswith("ltlplan"))
        for child in ast.iter_child_nodes(node):
            visit(child, function)

    visit(tree, None)
    return out


def upward_imports() -> list[str]:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        name = _module_name(path)
        unit = "__init__" if name == "ltlplan" else _unit(name)
        for target, function in _imports(ast.parse(path.read_text(encoding="utf-8"))):
            other = _unit(target) if target != "ltlplan" else "__init__"
            if other == unit or target == "ltlplan.errors":
                continue
            if other == "viz" and function in DRAWING_METHODS:
                continue
            if LEVEL[other] > LEVEL[unit] or (LEVEL[other] == LEVEL[unit] > 0):   # the base is one unit
                found.append(f"{path.relative_to(ROOT)}: {name} imports {target} "
                             f"({unit} is layer {LEVEL[unit]}, {other} is layer {LEVEL[other]})")
    return found


def test_every_package_unit_has_a_layer():
    units = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()
             if (p.suffix == ".py" or (p / "__init__.py").is_file()) and p.name != "__pycache__"}
    assert units == set(LEVEL), sorted(units ^ set(LEVEL))


def test_layers_import_downwards_only():
    found = upward_imports()
    assert not found, "imports against the layers of docs/architecture.md:\n" + "\n".join(found)


def test_the_check_sees_an_upward_import(tmp_path):
    tree = ast.parse("def f():\n    from ltlplan.planning.product import x\n"
                     "if TYPE_CHECKING:\n    from ltlplan.cli import y\n")
    assert _imports(tree) == [("ltlplan.planning.product", "f")]
    assert LEVEL[_unit("ltlplan.planning.product")] > LEVEL["roadmap"]
