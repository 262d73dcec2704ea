"""Lazy attribute exports for packages (PEP 562), and the aliases of the modules of ltlplan 0.1.

Why lazy: OMPL and Spot are large native libraries. ``import ltlplan`` and the command line's help must
not load them; they are loaded when a roadmap or an automaton is first built. A package lists its public
names with the module that defines each; :func:`lazy_exports` returns the ``__getattr__`` and ``__dir__``
that import that module on first use.

Why aliases: ltlplan 0.1 was a flat package (``ltlplan.regions``, ``ltlplan.solvers``, ...). Those module
names still import, with a :class:`DeprecationWarning` naming the new home, through one meta-path finder.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from collections.abc import Callable, Mapping
from types import ModuleType
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list]]:
    """Return ``(__getattr__, __dir__)`` for ``package`` that import ``exports[name]`` on first access.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : Mapping[str, str]
        Public name → absolute module path. When the module path ends in ``:`` + the name itself is a
        submodule (``"scenarios": "ltlplan.world.builtins:"``), the module itself is returned.

    Examples
    --------
    >>> getattr_, dir_ = lazy_exports("demo", {"sqrt": "math"})
    >>> getattr_("sqrt")(4.0)
    2.0
    >>> "sqrt" in dir_()
    True
    """

    def __getattr__(name: str) -> Any:  # noqa: N807 (PEP 562's name)
        target = exports.get(name)
        if target is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        if target.endswith(":"):
            return importlib.import_module(target[:-1])
        return getattr(importlib.import_module(target), name)

    def __dir__() -> list:  # noqa: N807 (PEP 562's name)
        return sorted(set(exports) | set(sys.modules[package].__dict__) if package in sys.modules
                      else exports)

    return __getattr__, __dir__


# The flat modules of ltlplan 0.1 → their homes since 0.2.
MOVED_MODULES: dict[str, str] = {
    "ltlplan.automaton": "ltlplan.automata",
    "ltlplan.regions": "ltlplan.world.regions",
    "ltlplan.scenario": "ltlplan.world.scenario",
    "ltlplan.scenarios": "ltlplan.world.builtins",
    "ltlplan.transys": "ltlplan.roadmap.transys",
    "ltlplan.sampling": "ltlplan.roadmap.guided",
    "ltlplan.product": "ltlplan.planning.product",
    "ltlplan.results": "ltlplan.planning.plan",
    "ltlplan.planner": "ltlplan.planning.planner",
    "ltlplan.solvers": "ltlplan.mdp.reachability",
    "ltlplan.product_mdp": "ltlplan.mdp.product",
    "ltlplan.policy": "ltlplan.mdp.policy",
}


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Serve an old module name as the new module object, with a deprecation warning."""

    def find_spec(self, fullname: str, path: object = None, target: object = None):  # noqa: D102
        if fullname in MOVED_MODULES:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec) -> ModuleType:  # noqa: D102
        new = MOVED_MODULES[spec.name]
        warnings.warn(f"{spec.name} moved to {new}; the old name will be removed in ltlplan 0.4",
                      DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)

    def exec_module(self, module: ModuleType) -> None:  # noqa: D102
        pass


def install_moved_module_finder() -> None:
    """Register the finder once (idempotent)."""
    if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedModuleFinder())
