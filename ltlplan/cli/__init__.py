"""The ``ltlplan`` command line: a thin layer over the Python API ([spec §7, §10]; docs/cli.md).

This module holds the parser and the one error boundary; each subcommand lives in its own module
(:mod:`~ltlplan.cli.plan`, :mod:`~ltlplan.cli.mdp`, :mod:`~ltlplan.cli.sweep`, :mod:`~ltlplan.cli.scen`,
:mod:`~ltlplan.cli.demo`; ``plan`` hands teams to :mod:`~ltlplan.cli.team`, and the export options of
[spec §13] are :mod:`~ltlplan.cli.exports`) with ``register(commands)``
and ``run(args, ctx) -> int``, and writes files only through :mod:`ltlplan.cli.outputs`. A new subcommand
is one more ``register`` line in :func:`build_parser`; its ``set_defaults`` gives ``run``, ``options`` (its
table from library parameter names to option names), ``memory_advice``, each of the last two either
fixed or a function of the parsed arguments (``plan --until-found`` spends ``--max-samples``, not
``--samples``), and ``engines``: the modules that load compiled engines (OMPL, Spot), imported with
interrupts held (see :func:`_interrupts_held`).

Exit status, for every command: 0 success; 1 ``plan`` found no plan; 2 bad input of any kind (files,
options, formulas, output paths, a job too large for this machine) with one line on stderr and nothing
written; 3 an internal error (a bug), one line and the traceback only with ``--debug``; 130 interrupted
(SIGINT, Ctrl-C), one line ``ltlplan: interrupted``; 143 terminated (SIGTERM), one line ``ltlplan:
terminated``; 141 standard output closed by its reader (``ltlplan ... --json - | head``).

Why the boundary is complete: :func:`main` runs the whole command, parsing included, inside one ``try``
that maps each kind of exception to its status, the last clause catching every other ``Exception``; the
outputs of the run are a context manager that removes its temporary files on any way out except a
successful commit, so no exception, interrupt included, leaves a partial output behind.

Why every stop signal ends the run, once: SIGINT and SIGTERM have one handler for the whole of
:func:`main`, which records the signal and raises KeyboardInterrupt. Where Python cannot raise it (a
destructor such as llvmlite's ``ObjectRef.__del__``, a callback), the handler, or for a callback
``sys.unraisablehook``, prints nothing and delivers the signal to the main thread again a moment later
(``_thread.interrupt_main``), so it is raised in ordinary code. Library code that swallows the exception
(a bare ``except:``) cannot hide it either: the record is checked at every stage and progress report
(:meth:`~ltlplan.cli.common.Context.tick`) and before the outputs are committed.
"""

from __future__ import annotations

import _thread
import argparse
import contextlib
import importlib
import os
import sys
import threading
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from types import CodeType, FrameType
from typing import IO

from ltlplan.cli import demo, mdp, plan, sweep
from ltlplan.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_NOT_FOUND,
    EXIT_OK,
    EXIT_TERMINATED,
    Context,
    Parser,
    silence,
    stop_line,
    stop_status,
)
from ltlplan.cli.outputs import Outputs, stop_signals_handled_by
from ltlplan.errors import AbstractionWarning, InputError, PrecisionWarning

__all__ = ["EXIT_BAD_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_NOT_FOUND", "EXIT_OK",
           "EXIT_TERMINATED", "build_parser", "main"]

# The warnings that tell a user something about their input; others only show with --debug.
USER_WARNINGS = (AbstractionWarning, PrecisionWarning)

_EPILOG = """exit status: 0 success, 1 plan found no plan, 2 bad input (one line on stderr, nothing written),
3 internal error (rerun with --debug for the traceback), 130 interrupted, 143 terminated (SIGTERM), 141
standard output closed by its reader"""


def build_parser() -> Parser:
    """Return the argument parser of ``ltlplan`` ([spec §7]).

    Examples
    --------
    >>> build_parser().parse_args(["plan", "fig1", "--formula", "F goal1"]).samples is None
    True
    """
    from ltlplan import __version__

    parser = Parser(prog="ltlplan", description="Robot motion planning from LTL specifications.",
                    epilog=_EPILOG)
    parser.add_argument("--version", action="version", version=f"ltlplan {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    plan.register(commands)
    mdp.register(commands)
    demo.register(commands)
    sweep.register(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ltlplan`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args_list
    stops: list[int] = []  # SIGINT / SIGTERM received, in order
    runs: list[Outputs] = []  # the outputs of the run, once it has them
    with _interrupts_recorded(stops, over=lambda: any(out.committed for out in runs)):
        try:
            parser = build_parser()
            if not args_list:
                parser.print_help(sys.stderr)
                return EXIT_BAD_INPUT
            try:
                args = parser.parse_args(args_list)
            except SystemExit as exc:  # --help and --version (0), or a usage error already printed (2)
                return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
            if args.command is None:
                parser.print_help(sys.stderr)
                return EXIT_BAD_INPUT
            debug = getattr(args, "debug", False)
            status = _run(args, debug, stops, runs)
        except KeyboardInterrupt:
            status = stop_status(stops)
            _stderr(stop_line(status))
        except BrokenPipeError:
            _silence_stdout()
            return EXIT_BROKEN_PIPE
        except Exception as exc:  # the parser itself failed: a bug
            return _internal_error(exc, debug)
        if status in (EXIT_INTERRUPTED, EXIT_TERMINATED):
            return _interrupted(argv is None, status)
        return status


def _run(args: argparse.Namespace, debug: bool, stops: list[int], runs: list[Outputs]) -> int:
    options_of = getattr(args, "options", {})
    options: Mapping[str, str] = options_of(args) if callable(options_of) else options_of
    outputs = Outputs()
    runs.append(outputs)
    ctx = Context(outputs, progress=_is_terminal(sys.stderr), options=options, interrupts=stops)
    with warnings.catch_warnings(record=True) as caught:
        for category in USER_WARNINGS:
            warnings.simplefilter("always", category)
        try:
            with outputs:
                with _interrupts_held(ctx.interrupts):
                    for module in getattr(args, "engines", ()):
                        importlib.import_module(module)
                status = args.run(args, ctx)
                ctx.check()  # an interrupt that some library code caught and dropped
                if status in (EXIT_OK, EXIT_NOT_FOUND):
                    outputs.commit(json_extra={"warnings": _user_warnings(caught, options)})
        except InputError as exc:  # JobTooLargeError included: the user changes an option
            _error(_one_line(exc.renamed(options)))
            return EXIT_BAD_INPUT
        except MemoryError:
            advice_of = getattr(args, "memory_advice", "try a smaller job")
            advice = advice_of(args) if callable(advice_of) else advice_of
            _error(f"out of memory: this job is too large for this machine ({advice})")
            return EXIT_BAD_INPUT
        except KeyboardInterrupt:
            return _stopped(ctx.interrupts)
        except BrokenPipeError:
            _silence_stdout()
            return EXIT_BROKEN_PIPE
        except OSError as exc:  # the environment (a file, a disk), not the program
            where = f": {exc.filename}" if exc.filename else ""
            _error(_one_line(f"{exc.strerror or exc}{where}"))
            return EXIT_BAD_INPUT
        except Exception as exc:
            if ctx.interrupts:
                # The interrupt, turned into another error by an extension it landed in (numba's dispatcher
                # returns "a result with an exception set", a SystemError, when the handler raises in it).
                return _stopped(ctx.interrupts)
            return _internal_error(exc, debug)
        finally:
            if debug:
                for w in caught:
                    if not issubclass(w.category, USER_WARNINGS):
                        print(warnings.formatwarning(w.message, w.category, w.filename, w.lineno),
                              file=sys.stderr, end="")
    for message in _user_warnings(caught, options):
        _stderr(f"ltlplan: warning: {message}")
    return status


def _stopped(stops: list[int]) -> int:
    """Print the one line of a run stopped by a signal; return its status (130 SIGINT, 143 SIGTERM)."""
    status = stop_status(stops)
    _stderr(stop_line(status))
    return status


@contextlib.contextmanager
def _interrupts_recorded(record: list[int], over: Callable[[], bool] = lambda: False) -> Iterator[None]:
    """Raise KeyboardInterrupt on SIGINT and SIGTERM, and also remember the signal in ``record``.

    Once ``over()`` holds (the run's outputs are committed: every file is in place), a stop signal is
    ignored: the run has succeeded, and ending it as interrupted (130, 143: "nothing was written") would
    misreport the files it left.

    Library code that catches every exception (a bare ``except:`` around an optional import) can swallow
    the KeyboardInterrupt; the record still makes the run end as interrupted, with nothing written. Python
    cannot raise an exception out of a destructor (llvmlite's ``ObjectRef.__del__`` runs by the thousand
    while numba loads code) or out of ``sys.unraisablehook``: raised there, it is printed as "Exception
    ignored in ..." and lost; and raised inside numba or llvmlite while they load machine code (the compiled
    loops load on their first large call, :mod:`ltlplan._jit`, so mid-run) it can leave LLVM's state
    broken and crash the process at exit. So a signal that arrives inside one of them raises nothing and
    is delivered again a moment later (:func:`_deliver_later`), and one lost anyway (a callback of a
    compiled library) is printed by nobody and delivered again the same way: the run stops as soon as it
    is out of them, in one line.
    """
    pending: list[threading.Timer] = []

    def handler(signum: int, frame: FrameType | None) -> None:
        if over():
            return
        record.append(signum)
        if _cannot_raise_in(frame, unraisable.__code__):
            pending.append(_deliver_later(signum))
            return
        raise KeyboardInterrupt

    previous_hook = sys.unraisablehook

    def unraisable(info: sys.UnraisableHookArgs) -> None:
        if record and info.exc_type is not None and issubclass(info.exc_type, KeyboardInterrupt):
            pending.append(_deliver_later(record[0]))
            return
        previous_hook(info)

    if threading.current_thread() is not threading.main_thread():
        yield  # no handler can be set here: signals keep their usual meaning
        return
    sys.unraisablehook = unraisable
    try:
        with stop_signals_handled_by(handler):
            yield
    finally:
        for timer in pending:
            timer.cancel()
        sys.unraisablehook = previous_hook


# Packages whose code must not be left half-way by an exception: numba and llvmlite load machine code
# into LLVM's state (a KeyboardInterrupt there can leave it broken and crash the process at exit).
_UNINTERRUPTIBLE = tuple(os.sep + name + os.sep for name in ("numba", "llvmlite"))


def _cannot_raise_in(frame: FrameType | None, hook: CodeType) -> bool:
    """Whether the interrupted code is a destructor or the unraisable hook (or is called by one), or runs
    inside numba or llvmlite (which load the compiled loops on first use, :mod:`ltlplan._jit`)."""
    while frame is not None:
        code = frame.f_code
        if code.co_name == "__del__" or code is hook or any(p in code.co_filename for p in _UNINTERRUPTIBLE):
            return True
        frame = frame.f_back
    return False


def _deliver_later(signum: int) -> threading.Timer:
    """Deliver ``signum`` to the main thread again in 10 ms, once the destructor it landed in is done."""
    timer = threading.Timer(0.01, _thread.interrupt_main, args=(signum,))
    timer.daemon = True
    timer.start()
    return timer


@contextlib.contextmanager
def _interrupts_held(record: list[int]) -> Iterator[None]:
    """Remember a SIGINT or SIGTERM that arrives while the block runs; raise KeyboardInterrupt only after it.

    A KeyboardInterrupt raised while a compiled extension initializes cannot be caught: OMPL's nanobind
    module builds its enums through Python on import, and an exception there becomes a C++ exception that
    aborts the process (SIGABRT, a core dump, no clean-up). The engines are therefore imported inside this
    block, which lasts a fraction of a second; an interrupt that lands meanwhile ends the run as soon as the
    import is done. Holding the Python-level handler, not masking the signal, is what works with threads:
    the kernel may hand SIGINT to any thread, but only this handler decides what the main thread raises.

    Examples
    --------
    >>> import os, signal
    >>> record = []
    >>> try:
    ...     with _interrupts_held(record):
    ...         os.kill(os.getpid(), signal.SIGINT)
    ...         held = "the block ran to its end"
    ... except KeyboardInterrupt:
    ...     print(held, "and then the interrupt was raised")
    the block ran to its end and then the interrupt was raised
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # no handler can be set here, so nothing can be held
        return
    before = len(record)
    try:
        with stop_signals_handled_by(lambda signum, frame: record.append(signum)):
            yield
    finally:
        if len(record) > before:
            # Raised here, the interrupt also wins over an error the block raised after it arrived.
            raise KeyboardInterrupt  # noqa: B012


def _interrupted(is_program: bool, status: int) -> int:
    """Exit with ``status`` (130 or 143) after a stop signal; as the program itself, leave at once.

    An interrupt that lands while an extension module runs Python code through ``PyRun_String`` (Spot's
    and OMPL's bindings do, on import) marks it as unhandled inside CPython even though it is caught here;
    the interpreter then ends by re-raising SIGINT (status -2), not with our 130. Everything the run
    wrote is already cleaned up, so the program ends with ``os._exit`` after flushing its streams (which
    also spares the destructors of a large run the seconds they would take). Called as a function
    (``main([...])``, tests), it simply returns the status.
    """
    if not is_program:
        return status
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(status)


def _user_warnings(caught: list[warnings.WarningMessage], options: Mapping[str, str]) -> list[str]:
    """The messages of the run's user-facing warnings, each once, in the order they were raised.

    A message that starts with a parameter's name (``epsilon: ...``, the library's convention) shows the
    option instead, as errors do.
    """
    seen: dict[str, None] = {}
    for w in caught:
        if issubclass(w.category, USER_WARNINGS):
            message = _one_line(str(w.message))
            name, sep, rest = message.partition(": ")
            if sep and name in options:
                message = f"{options[name]}: {rest}"
            seen.setdefault(message, None)
    return list(seen)


def _one_line(text: str) -> str:
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


def _error(message: str) -> None:
    _stderr(f"ltlplan: error: {message}")


def _stderr(line: str) -> None:
    """Print one line on standard error. A closed or broken one (``2>&-``) loses the line, never the exit
    status: the failed write is dropped and the stream pointed at /dev/null, so that no later write or the
    interpreter's final flush turns a refusal (2) into an uncaught error (1, "no plan")."""
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        silence(sys.stderr)


def _internal_error(exc: BaseException, debug: bool) -> int:
    if debug:
        traceback.print_exception(exc, file=sys.stderr)
    detail = _one_line(str(exc))
    hint = "" if debug else "; rerun with --debug for the traceback"
    _stderr(f"ltlplan: internal error (a bug): {type(exc).__name__}" + (f": {detail}" if detail else "")
            + hint)
    return EXIT_INTERNAL


def _is_terminal(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def _silence_stdout() -> None:
    silence(sys.stdout)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
