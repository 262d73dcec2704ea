"""Shared plumbing of the benchmark scripts: a measurement in a fresh process, and writing the rows.

A configuration runs in its own interpreter so that its peak resident memory (``ru_maxrss``) is its own;
the child prints one JSON object as its last line of output.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys


def run_child(child: str, args: list[str], code: str | None = None) -> dict:
    """Run the Python source ``child`` with ``args`` in a fresh interpreter and return its last JSON line.

    With ``code`` (a checkout of another version of ltlplan) that version is imported instead.
    """
    env = dict(os.environ)
    if code:
        env["PYTHONPATH"] = code + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", child, *args], capture_output=True, text=True, env=env,
                         cwd=code or None, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def emit(title: str, table: str, rows: list[dict] | dict, json_path: str | None) -> None:
    """Print the title and the markdown table; also write ``rows`` (a list of rows, or a mapping of such
    lists) as JSON when a path is given."""
    print(f"{title}\n")
    print(table)
    if json_path:
        with open(json_path, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
