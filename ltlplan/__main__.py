"""``python -m ltlplan`` and the ``ltlplan`` program: run the command line.

The command line's own modules are imported here, inside the program, so that an interrupt while they
load (the first few tenths of a second) is the one-line exit 130 of every other interrupt, not a traceback.
"""

import os
import sys


def entry() -> None:
    """Import the command line and run it with ``sys.argv``; exit with its status."""
    try:
        from ltlplan.cli import main
    except KeyboardInterrupt:
        print("ltlplan: interrupted", file=sys.stderr, flush=True)
        os._exit(130)
    sys.exit(main())


if __name__ == "__main__":
    entry()
