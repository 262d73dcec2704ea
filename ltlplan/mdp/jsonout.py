"""The grid arrays of the ``mdp --json`` document ([spec §7]) as JSON text written row by row.

``json.dumps(..., indent=1)`` of a 2000 × 2000 grid's document takes Python's pure-Python encoder (the C
one is used only without ``indent``) over some 30 million list items: about 15 s. Here each grid array
(``labels``, ``values``, ``policy``) is a :class:`GridRows`, which renders one line per row ``i``:

* ``labels`` and ``policy``: every distinct entry (a label set, an action name or null) is encoded once by
  ``json.dumps`` and the rows are joins of those strings;
* ``values``: the numbers are formatted by a compiled kernel (:mod:`ltlplan.mdp._json_kernels`, which
  argues that every number it writes reads back as the same double), blocks of rows at a time; a block
  with a number the kernel does not claim (below 1e-11, say) is written with Python's ``repr``, which
  reads back the same too. NaN and infinities are ``null``, as in :meth:`Policy.to_json_dict`.

The document is therefore the one of :meth:`ltlplan.mdp.policy.Policy.to_json_dict`, same keys, same
values read back bit for bit; only the layout of white space differs. :mod:`ltlplan.cli.outputs` renders a
document holding a :class:`GridRows` through :meth:`GridRows.json_chunks` instead of ``json.dumps``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence

import numpy as np

_BLOCK = 64          # rows formatted per kernel call: a few MB of text at 2000 columns


class GridRows:
    """A 2-D grid (``[i][j]``) written as JSON one row per line.

    Either ``numbers`` ((nx, ny) float: NaN and infinities are null) or ``index`` ((nx, ny) int) into
    ``items`` (the JSON-ready entries: label lists, action names, None).
    """

    def __init__(self, numbers: np.ndarray | None = None, index: np.ndarray | None = None,
                 items: Sequence[object] = ()) -> None:
        self.numbers = None if numbers is None else np.ascontiguousarray(numbers, dtype=np.float64)
        self.index = None if index is None else np.asarray(index)
        self.items = list(items)

    def tolist(self) -> list:
        """The plain nested lists (what ``json.loads`` of the text gives)."""
        if self.numbers is not None:
            return [[v if np.isfinite(v) else None for v in row] for row in self.numbers.tolist()]
        assert self.index is not None
        return [[self.items[k] for k in row] for row in self.index.tolist()]

    def json_chunks(self, indent: str = " ") -> Iterator[str]:
        """The text of the array, in pieces: ``[``, one row per line indented by ``indent`` + 1, ``]``."""
        grid = self.numbers if self.numbers is not None else self.index
        assert grid is not None
        if grid.shape[0] == 0 or grid.ndim != 2:
            yield json.dumps(self.tolist())
            return
        inner = indent + " "
        yield "[\n"
        if self.numbers is not None:
            yield from _number_rows(self.numbers, inner)
        else:
            encoded = np.array([json.dumps(item) for item in self.items], dtype=object)
            index = np.asarray(grid, dtype=np.int64)
            rows = index.shape[0]
            for lo in range(0, rows, _BLOCK):
                hi = min(rows, lo + _BLOCK)
                text = encoded[index[lo:hi]]
                yield "".join(inner + "[" + ", ".join(row) + ("]\n" if i == rows - 1 else "],\n")
                              for i, row in enumerate(text.tolist(), start=lo))
        yield indent + "]"


def _number_rows(values: np.ndarray, inner: str) -> Iterator[str]:
    from ltlplan.mdp import _json_kernels

    rows, cols = values.shape
    prefix = np.frombuffer(inner.encode(), dtype=np.uint8)
    comma, newline = np.frombuffer(b",\n", dtype=np.uint8), np.frombuffer(b"\n", dtype=np.uint8)
    buffer = np.empty(0, dtype=np.uint8)
    for lo in range(0, rows, _BLOCK):
        hi = min(rows, lo + _BLOCK)
        last = newline if hi == rows else comma
        block = values[lo:hi]
        # Numbers the kernel does not claim (tiny ones; those within 1e-16 of 1, which may round to 1 at
        # 17 digits): Python's repr, which reads back as the same double too.
        claimed = (block == 0.0) | (block == 1.0) | ~np.isfinite(block) | ((block >= 1e-11)
                                                                         & (block < 1.0 - 1e-16))
        given = ~claimed
        pieces = [repr(v).encode() for v in block[given].tolist()]
        text = np.frombuffer(b"".join(pieces), dtype=np.uint8)
        start = np.zeros(len(pieces) + 1, dtype=np.int64)
        np.cumsum([len(p) for p in pieces], out=start[1:])
        need = block.size * 30 + (hi - lo) * (prefix.size + 4) + text.size
        if buffer.size < need:
            buffer = np.empty(need, dtype=np.uint8)
        size = _json_kernels.format_rows(block, _json_kernels.POW5, buffer, prefix, comma, last, given,
                                         text, start)
        if size >= 0:
            yield buffer[:size].tobytes().decode("ascii")
            continue
        lines = []
        for i in range(lo, hi):                     # never expected (module docstring): Python's repr
            row = ", ".join(repr(v) if np.isfinite(v) else "null" for v in values[i].tolist())
            lines.append(inner + "[" + row + ("]\n" if i == rows - 1 else "],\n"))
        yield "".join(lines)
