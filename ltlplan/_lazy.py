"""Lazy attribute exports for packages (PEP 562), and the aliases of the modules of ltlplan 0.1.

Why lazy: OMPL and Spot are large native libraries. ``import ltlplan`` and the command line's help must
not load them; they are loaded when a roadmap or an automaton is first built. A package lists its public
names with the module that defines each; :func:`lazy_exports` returns the ``__getattr__`` and ``__dir__``
that import that module on first use.

Why aliases: ltlplan 0.1 was a flat package (``ltlplan.regions``, ``ltlplan.solvers``, ...). Those module
names still import, with a :class:`DeprecationWarning` naming the new home, through one meta-path finder.
An old module that moved whole is served as the new module object itself (:data:`MOVED_MODULES`). One whose
names went to several homes (:data:`MOVED_NAMES`) is served as a small module of its own that looks each
name up where it lives now, so the objects are the same either way.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings
from collections.abc import Callable, Mapping
from importlib.machinery import ModuleSpec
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
    "ltlplan.sampling": "ltlplan.roadmap.sampling.guided",
    "ltlplan.product": "ltlplan.planning.product",
    "ltlplan.results": "ltlplan.planning.plan",
    "ltlplan.planner": "ltlplan.planning.planner",
    "ltlplan.solvers": "ltlplan.mdp.reachability",
    "ltlplan.product_mdp": "ltlplan.mdp.product",
    "ltlplan.policy": "ltlplan.mdp.policy",
}

# Names of an old module that do not live in its main home (above): name → "module" or "module:new_name".
MOVED_NAMES: dict[str, dict[str, str]] = {
    "ltlplan.sampling": {
        "SAMPLERS": "ltlplan.roadmap.sampling",
        "plan_until_found": "ltlplan.planning.anytime",
    },
    "ltlplan.solvers": {
        "EndComponents": "ltlplan.mdp.end_components",
        "maximal_end_components": "ltlplan.mdp.end_components",
    },
    "ltlplan.product_mdp": {
        "build_product": "ltlplan.mdp.product:product_arrays",
        "synthesize_ltl": "ltlplan.mdp.policy",
        "finite_memory_document": "ltlplan.mdp.policy",
    },
}


def _moved_attribute(old: str, name: str) -> Any:
    """The object that ``old.name`` was in ltlplan 0.1, from where it lives now."""
    target = MOVED_NAMES.get(old, {}).get(name)
    if target is None:
        return getattr(importlib.import_module(MOVED_MODULES[old]), name)
    module, _, new_name = target.partition(":")
    return getattr(importlib.import_module(module), new_name or name)


def _split_module(old: str) -> ModuleType:
    """A module named ``old`` whose attributes are looked up in their new homes (PEP 562)."""
    homes = sorted({target.partition(":")[0] for target in MOVED_NAMES[old].values()})
    module = ModuleType(old, f"ltlplan 0.1's {old}; its names now live in {MOVED_MODULES[old]} and "
                             f"{', '.join(homes)}.")

    def __getattr__(name: str) -> Any:  # noqa: N807 (PEP 562's name)
        if name.startswith("__"):
            raise AttributeError(name)
        try:
            return _moved_attribute(old, name)
        except AttributeError:
            raise AttributeError(f"module {old!r} has no attribute {name!r}") from None

    def __dir__() -> list[str]:  # noqa: N807 (PEP 562's name)
        main = importlib.import_module(MOVED_MODULES[old])
        return sorted({n for n in dir(main) if not n.startswith("_")} | set(MOVED_NAMES[old]))

    module.__getattr__ = __getattr__  # type: ignore[method-assign]
    module.__dir__ = __dir__  # type: ignore[method-assign]
    return module


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Serve an old module name as the new module object, with a deprecation warning.

    The old name and the new one are the *same* module object, so classes and functions are identical
    (``ltlplan.regions.RegionMap is ltlplan.world.regions.RegionMap``). importlib stamps the spec of the name
    being imported onto the module it is handed; :meth:`exec_module` puts the module's own spec back, so
    that ``importlib.reload`` and ``__spec__.name`` still see the new home.
    """

    def __init__(self) -> None:
        self._own_specs: dict[str, ModuleSpec | None] = {}  # old name -> the new module's own spec

    def find_spec(self, fullname: str, path: object = None, target: object = None) -> ModuleSpec | None:  # noqa: D102
        if fullname in MOVED_MODULES:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec: ModuleSpec) -> ModuleType:  # noqa: D102
        new = MOVED_MODULES[spec.name]
        warnings.warn(f"{spec.name} moved to {new}; the old name will be removed in ltlplan 0.4",
                      DeprecationWarning, stacklevel=2)
        if spec.name in MOVED_NAMES:
            return _split_module(spec.name)
        module = importlib.import_module(new)
        self._own_specs[spec.name] = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:  # noqa: D102
        alias = module.__spec__.name if module.__spec__ is not None else None
        if alias in self._own_specs:
            module.__spec__ = self._own_specs.pop(alias)


def install_moved_module_finder() -> None:
    """Register the finder once (idempotent)."""
    if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.append(_MovedModuleFinder())
