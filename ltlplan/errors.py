"""Errors and warnings that ltlplan reports to its users.

Every problem with what a user gave us (a scenario file, a formula, a parameter) is raised as
:class:`InputError` with one message that names the source and the offending entry, for example
``fig.yaml: regions[2] (R3) overlaps regions[0] (R1)``. A job that would not fit in this machine's memory
is an :class:`InputError` too (:class:`JobTooLargeError`): the user changes a parameter, exactly as for a bad
value. The library names its own parameters (``samples``, ``cell``); the command line shows them as its
options (``--samples``, ``--cell``). The command line turns an :class:`InputError` into that one line on
stderr and exit status 2, without a traceback (docs/specification.md §10).

Where the floating point cannot certify a requested precision, the library reports the bound it did
certify and warns with :class:`PrecisionWarning`. Where an abstraction silently loses something the user
wrote (a region that covers no grid cell, a start inside an obstacle), the library warns with
:class:`AbstractionWarning`. The command line prints each warning as one line on stderr and lists it in
its JSON output.

Examples
--------
>>> str(InputError("must be positive, got -1", source="samples"))
'samples: must be positive, got -1'
>>> e = JobTooLargeError("a roadmap of about 2.1e+09 edges", needed=40e9, available=20e9, parameter="samples")
>>> e.source
'samples'
>>> print(e)
samples: a roadmap of about 2.1e+09 edges needs about 40.0 GB, more than the 20.0 GB available; lower samples
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input: a scenario, formula or parameter that ltlplan refuses ([spec §1, §4, §5, §10]).

    Parameters
    ----------
    message
        What is wrong, naming the entry (``regions[2] (R3)``, ``cell``, ``formula``).
    source
        Where it came from: a file name, ``"formula"``, a parameter name. Prefixed to the message.
    """

    def __init__(self, message: str, source: str | None = None) -> None:
        self.source = source
        self.detail = message
        super().__init__(f"{source}: {message}" if source else message)


class JobTooLargeError(InputError):
    """A job whose estimated memory exceeds what this machine has available ([spec §10]).

    Parameters
    ----------
    what
        The estimate in the user's terms, e.g. ``"a roadmap of about 2.1e+09 edges"``.
    needed, available
        Bytes: the estimate and the memory available.
    parameter
        The parameter that changes it (``samples``, ``cell``, ``runs``); the message names it.
    advice
        Replaces the default advice ``lower <parameter>``.
    """

    def __init__(self, what: str, *, needed: float, available: float, parameter: str,
                 advice: str | None = None) -> None:
        self.needed = float(needed)
        self.available = float(available)
        self.parameter = parameter
        super().__init__(f"{what} needs about {needed / 1e9:.1f} GB, more than the {available / 1e9:.1f} GB "
                         f"available; {advice or 'lower ' + parameter}", source=parameter)


class AbstractionWarning(UserWarning):
    """The abstraction lost something the user wrote (a region with no cell, a start in an obstacle)."""


class PrecisionWarning(UserWarning):
    """A requested precision that floating point cannot certify; the bound actually achieved is reported."""
