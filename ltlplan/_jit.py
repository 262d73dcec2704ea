"""Compiled loops that do not make a small job pay for the compiler.

The package's inner loops (the ``_kernels`` modules) are written in the subset of Python that numba
compiles. Compiled, they are what makes a plan at a million samples take seconds; but loading them is a
fixed cost of every process that uses one: numba's import and target set-up (about 0.4 s and 70 MB) and
the machine code of each kernel read from numba's cache (about 50 ms each). A small job (the report's
examples: a few hundred samples, a 10 × 10 grid) spends more time loading the loops than running them
as plain Python. :func:`kernel` therefore wraps each loop in a :class:`Kernel`: called with arguments
whose arrays hold at most :data:`SMALL` elements together (or with a caller's bound on the loop's steps
at most that), it runs the Python function itself, and numba is never imported; called with more, it
compiles (after the first run: loads from numba's cache) and runs the machine code, as does every call
after numba has been loaded in the process or after the process has spent :data:`PYTHON_BUDGET` seconds
in kernels run as Python (many small calls add up).

Why the two give the same result: they are the same source. numba compiles it without ``fastmath``, so
every floating-point operation is the IEEE operation Python performs, in the same order; integers are
the int64 / int32 of the arrays in both (no sum here comes near 2⁶³); control flow is the same. What
differs is only what the language leaves to the implementation, and the kernels do not depend on it:
compiled code does not check array bounds (the loops index inside their arrays, which the Python run
checks). A kernel called from another kernel is, in each variant, the callee's variant of the same kind:
the Python variant of a loop calls Python functions (no size test per call inside a loop), the compiled
one calls compiled code. ``tests/test_jit.py`` runs the public functions that use kernels both ways on
the same inputs and compares their results bit for bit.

A loop may need a construct that only exists compiled (a processor hint); :func:`substitute` names a
plain Python stand-in for it and a builder of the compiled object, which imports numba only when called.
"""

from __future__ import annotations

import importlib
import sys
import time
import types
from collections.abc import Callable
from typing import Any

import numpy as np

#: The most elementary steps for which a kernel runs as Python: by default the array elements of one call
#: (outputs included), or the caller's bound (:meth:`Kernel.run`) for a loop that does more per element.
#: A step costs about 0.5 µs in CPython against numba's fixed ~0.5 s (import, set-up, loading from its
#: cache): at this size the Python run takes about a tenth of a second.
SMALL = 200_000

#: Seconds of kernels run as Python after which the process runs every later call compiled. A job of many
#: small calls (a lasso search's many Dijkstra searches, rounds of a sweep) would otherwise pay more in
#: Python than numba's fixed cost; a small job spends well under this.
PYTHON_BUDGET = 0.3

_python_seconds = [0.0]  # spent so far in this process by kernels run as Python (read by python_pays)

#: Once numba is loaded in this process (by a large call, or by anything else), every call runs compiled:
#: the fixed cost is paid, and compiled code is the faster at every size (a sweep's many small runs in one
#: worker). The tests switch this off to run the Python variants on purpose.
COMPILED_ONCE_LOADED = True


def load_compiler() -> None:
    """Import numba now, so that every later call of a kernel in this process runs compiled
    (:data:`COMPILED_ONCE_LOADED`): for a process that runs many jobs, such as a sweep's worker, which
    then pays numba's fixed cost once and runs even its small jobs at compiled speed."""
    import numba  # noqa: F401


def python_pays(work: float) -> bool:
    """Whether a loop of about ``work`` elementary steps runs as Python in this process: it is small, the
    process has not yet spent :data:`PYTHON_BUDGET` in Python-run kernels, and numba is not loaded."""
    return (work <= SMALL and _python_seconds[0] < PYTHON_BUDGET
            and not (COMPILED_ONCE_LOADED and "numba" in sys.modules))


def _timed(function: Callable[..., Any], args: tuple[Any, ...]) -> Any:
    """``function(*args)``, its seconds added to what Python-run kernels have spent in this process."""
    start = time.perf_counter()
    try:
        return function(*args)
    finally:
        _python_seconds[0] += time.perf_counter() - start


class Kernel:
    """A loop in numba's subset of Python: run as Python on small arguments, compiled on large ones.

    Parameters
    ----------
    py_func
        The loop, defined at the top level of its module (numba's cache keys on the module and name).
    inline
        Inline it into compiled callers (numba's ``inline="always"``).

    Examples
    --------
    >>> import numpy as np
    >>> from ltlplan import _ragged_kernels
    >>> k = _ragged_kernels.sorted_rows
    >>> isinstance(k, Kernel), k.small((np.zeros(SMALL + 1),))
    (True, False)
    """

    def __init__(self, py_func: Callable[..., Any], inline: bool = False) -> None:
        self.py_func = py_func
        self.inline = inline
        self.__doc__ = py_func.__doc__
        self.__name__ = py_func.__name__
        self.__module__ = py_func.__module__
        self._python: Callable[..., Any] | None = None
        self._compiled: Callable[..., Any] | None = None

    @staticmethod
    def elements(args: tuple[Any, ...]) -> int:
        """The elements of the arrays among ``args``: a loop's steps when it does about one per element."""
        return sum(a.size for a in args if isinstance(a, np.ndarray))

    @classmethod
    def small(cls, args: tuple[Any, ...]) -> bool:
        """Whether a call with these arguments runs as Python (:func:`python_pays` for their elements)."""
        return python_pays(cls.elements(args))

    def __call__(self, *args: Any) -> Any:
        return self.run(self.elements(args), *args)

    def run(self, work: float, *args: Any) -> Any:
        """Call the loop, as Python if :func:`python_pays` for ``work`` (the caller's bound on its
        elementary steps, for a loop that does much more than one step per array element)."""
        return _timed(self.python, args) if python_pays(work) else self.compiled(*args)

    @property
    def python(self) -> Callable[..., Any]:
        """The loop as a plain Python function whose kernel callees are plain Python too."""
        if self._python is None:
            _bind(self.__module__, compiled=False)
        assert self._python is not None
        return self._python

    @property
    def compiled(self) -> Callable[..., Any]:
        """The loop compiled by numba (machine code from numba's cache after the first run)."""
        if self._compiled is None:
            _bind(self.__module__, compiled=True)
        assert self._compiled is not None
        return self._compiled


class Substitute:
    """A construct that exists only in compiled code, with the plain Python function standing in for it."""

    def __init__(self, python: Callable[..., Any], build: Callable[[], Any]) -> None:
        self.python = python
        self.build = build
        self._compiled: Any = None

    @property
    def compiled(self) -> Any:
        if self._compiled is None:
            self._compiled = self.build()
        return self._compiled


def kernel(py_func: Callable[..., Any] | None = None, *, inline: bool = False) -> Any:
    """Decorator: ``@kernel`` or ``@kernel(inline=True)`` makes a :class:`Kernel` of a loop."""
    if py_func is None:
        return lambda f: Kernel(f, inline=inline)
    return Kernel(py_func, inline=inline)


def substitute(python: Callable[..., Any], build: Callable[[], Any]) -> Substitute:
    """A :class:`Substitute`: ``python`` in the Python variant, ``build()`` (called once) in compiled code."""
    return Substitute(python, build)


def _bind(module_name: str, compiled: bool) -> None:
    """Give every kernel of a module its variant of one kind.

    Each variant is a copy of the function over a copy of the module's namespace in which every kernel and
    substitute is replaced by its variant of the same kind, so that calls between kernels stay in one kind
    (numba resolves a callee through the function's globals when it compiles the caller).
    """
    module = sys.modules.get(module_name) or importlib.import_module(module_name)
    namespace = dict(vars(module))
    kernels = {name: obj for name, obj in namespace.items() if isinstance(obj, Kernel)}
    if compiled:
        import numba  # the one place numba is imported: only when a large input needs machine code

    for name, obj in list(namespace.items()):
        if isinstance(obj, Substitute):
            namespace[name] = obj.compiled if compiled else obj.python
        elif isinstance(obj, Kernel) and obj.__module__ != module_name:
            namespace[name] = obj.compiled if compiled else obj.python  # imported from another module
    for name, k in kernels.items():
        if k.__module__ != module_name:
            continue
        f = k.py_func
        copy = types.FunctionType(f.__code__, namespace, f.__name__, f.__defaults__, f.__closure__)
        copy.__qualname__, copy.__module__, copy.__doc__ = f.__qualname__, f.__module__, f.__doc__
        if compiled:
            options: dict[str, Any] = {"cache": True}
            if k.inline:
                options["inline"] = "always"
            variant = numba.njit(**options)(copy)
            k._compiled = variant
        else:
            variant = copy
            k._python = variant
        namespace[name] = variant
