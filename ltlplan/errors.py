"""Errors that ltlplan reports to its users.

Every problem with what a user gave us (a scenario file, a formula, a parameter) is raised as
:class:`InputError` with one message that names the source and the offending entry, for example
``fig.yaml: regions[2] (R3) overlaps regions[0] (R1)``. The command line turns it into that one line on
stderr and exit status 2, without a traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input: a scenario, formula or parameter that ltlplan refuses ([spec §1, §4, §5]).

    Parameters
    ----------
    message
        What is wrong, naming the entry (``regions[2] (R3)``, ``--cell``, ``formula``).
    source
        Where it came from: a file name, ``"formula"``, a command-line option. Prefixed to the message.
    """

    def __init__(self, message: str, source: str | None = None) -> None:
        self.source = source
        self.detail = message
        super().__init__(f"{source}: {message}" if source else message)
