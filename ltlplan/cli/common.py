"""What every ``ltlplan`` command shares: exit statuses, option types, and the per-run :class:`Context`.

A command module (``plan.py``, ``mdp.py``, …) registers its subcommand with ``register(commands)`` and runs
as ``run(args, ctx) -> int``. Everything a run may touch outside the process goes through ``ctx``: its
outputs (:class:`~ltlplan.cli.outputs.Outputs`, written all or none by the error boundary in
``ltlplan.cli``), its human-readable summary (:meth:`Context.say`: standard output, or standard error when
``--json -`` claims standard output), and its progress lines (:meth:`Context.stage`: standard error, only
when that is a terminal). The option types refuse every value outside the option's range at parse time,
so a run never starts on a value the library would only refuse after heavy work.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import IO, NoReturn

from ltlplan.cli.outputs import Outputs

EXIT_OK, EXIT_NOT_FOUND, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a writer whose reader went away
EXIT_INTERRUPTED = 130  # 128 + SIGINT

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line and exit status 2.

    Every parser (the top level and each subcommand) accepts ``--debug``, so it may stand before or after
    the subcommand; its default is suppressed so that a subcommand's parse never resets the top level's.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                          help="on an internal error, print the traceback")

    def error(self, message: str) -> NoReturn:
        # Every error of the program starts "ltlplan: error:" (docs/cli.md); the subcommand follows.
        command = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        where = f"{command}: " if command else ""
        self.exit(EXIT_BAD_INPUT, f"ltlplan: error: {where}{message}\n")


def _number(text: str, kind: type) -> float:
    try:
        value = kind(text)
    except (ValueError, OverflowError):
        what = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if kind is float and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def finite_float(text: str) -> float:
    """A finite number (``nan`` and ``inf`` refused)."""
    return _number(text, float)


def positive_int(text: str) -> int:
    """An integer >= 1."""
    value = int(_number(text, int))
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text}")
    return value


def nonnegative_int(text: str) -> int:
    """An integer >= 0."""
    value = int(_number(text, int))
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text}")
    return value


def seed(text: str) -> int:
    """A random seed: an integer in [0, 2**32 - 1] (numpy's and OMPL's generators take 32-bit seeds)."""
    value = nonnegative_int(text)
    if value >= 2**32:
        raise argparse.ArgumentTypeError(f"must be below 2**32 = {2**32}, got {text}")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _number(text, float)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative number, got {text}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _number(text, float)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def probability(text: str) -> float:
    """A number in [0, 1]."""
    value = _number(text, float)
    if not 0 <= value <= 1:
        raise argparse.ArgumentTypeError(f"must be a probability in [0, 1], got {text}")
    return value


def silence(stream: IO[str]) -> None:
    """Point a stream whose reader went away at /dev/null, so that no later write or final flush fails."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, stream.fileno())
        os.close(devnull)


@dataclass
class Context:
    """One run of a command: its outputs, its summary stream and its progress lines.

    Parameters
    ----------
    outputs
        The run's declared outputs; the error boundary commits them when the command returns 0 or 1.
    summary
        Where :meth:`say` prints; by default standard output, or standard error once an output claims
        standard output (``--json -``), so that the JSON is the only thing printed there.
    progress
        Whether :meth:`stage` prints (standard error is a terminal).
    options
        The command's table from library parameter names to option names, for messages.
    interrupts
        The SIGINTs received during the run (the error boundary records them).

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> ctx = Context(Outputs(), summary=out)
    >>> ctx.say("plan: cost 1.5")
    >>> out.getvalue()
    'plan: cost 1.5\\n'
    """

    outputs: Outputs
    summary: IO[str] | None = None
    progress: bool = False
    options: Mapping[str, str] = field(default_factory=dict)
    interrupts: list[int] = field(default_factory=list, repr=False)
    _started: float = field(default_factory=time.perf_counter, repr=False)
    _summary_closed: bool = field(default=False, repr=False)

    def say(self, line: str) -> None:
        """Print one line of the human-readable summary."""
        if self._summary_closed:
            return
        stream = self.summary
        if stream is None:
            stream = sys.stderr if self.outputs.claims_stdout else sys.stdout
        try:
            print(line, file=stream, flush=True)
        except BrokenPipeError:
            # The reader of the summary went away (``ltlplan ... | head -1``): the run and its files go on.
            self._summary_closed = True
            silence(stream)

    def stage(self, what: str) -> None:
        """Announce a long stage on standard error, with the seconds since the run began (terminals only).

        A stage boundary is also where an interrupt that library code swallowed ends the run.
        """
        if self.interrupts:
            raise KeyboardInterrupt
        if self.progress:
            print(f"ltlplan: [{time.perf_counter() - self._started:7.1f} s] {what} ...", file=sys.stderr,
                  flush=True)
