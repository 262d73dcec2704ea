"""Memory available to a job, and the one check every size estimate goes through ([spec §10]).

Each abstraction estimates its own size before heavy work (the roadmap its edges, the product its states,
the grid MDP its transitions, a simulation its steps) and calls :func:`check_memory` with the bytes that
estimate implies. The check compares with the memory the operating system reports as available now
(``MemAvailable`` on Linux), or with ``LTLPLAN_MEMORY_LIMIT`` (bytes, with an optional ``K``/``M``/``G``
suffix) when set, which is how tests and shared machines impose a smaller limit; a value that cannot be
read is refused as an :class:`~ltlplan.errors.InputError`.
"""

from __future__ import annotations

import os

from ltlplan.errors import InputError, JobTooLargeError

_SUFFIX = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def _parse_bytes(text: str) -> float | None:
    text = text.strip().upper().removesuffix("B")
    unit = text[-1:] if text[-1:] in _SUFFIX and text[-1:] else ""
    try:
        return float(text[: len(text) - len(unit)]) * _SUFFIX[unit]
    except ValueError:
        return None


def available_memory() -> float:
    """Bytes of memory a job may use: ``LTLPLAN_MEMORY_LIMIT`` if set, else the available memory.

    Examples
    --------
    >>> available_memory() > 0
    True
    """
    limit = os.environ.get("LTLPLAN_MEMORY_LIMIT")
    if limit:
        parsed = _parse_bytes(limit)
        # A limit that cannot be read is refused, not ignored: ignoring it would run the job unguarded.
        if parsed is None or not 0 < parsed < float("inf"):
            raise InputError(f"cannot read {limit!r} as a number of bytes > 0 (e.g. 500M, 2G)",
                             source="LTLPLAN_MEMORY_LIMIT")
        return parsed
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return float("inf")  # unknown: do not refuse


def check_memory(what: str, needed: float, *, parameter: str, advice: str | None = None) -> None:
    """Raise :class:`~ltlplan.errors.JobTooLargeError` when ``needed`` bytes exceed :func:`available_memory`.

    Parameters
    ----------
    what
        The estimate in the user's terms (``"a grid of 1e+10 cells"``), first words of the message.
    needed
        Estimated peak bytes of the job.
    parameter
        The parameter that changes the size, named in the message.
    advice
        Optional replacement for ``lower <parameter>``.

    Examples
    --------
    >>> check_memory("a tiny job", 1e3, parameter="samples")   # fits: returns None
    >>> check_memory("a huge job", 1e18, parameter="samples")
    Traceback (most recent call last):
    ...
    ltlplan.errors.JobTooLargeError: samples: a huge job needs about 1000000000.0 GB, more than ...
    """
    available = available_memory()
    if needed > available:
        raise JobTooLargeError(what, needed=needed, available=available, parameter=parameter, advice=advice)
