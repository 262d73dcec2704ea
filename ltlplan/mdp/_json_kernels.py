"""Compiled formatting of probabilities for the ``mdp --json`` document ([spec §7]): rows of floats as JSON
text, millions of numbers a second.

:mod:`ltlplan.mdp.jsonout` imports this lazily and falls back on Python's ``repr`` for any row holding a
number this kernel does not claim (negative, above 1, or positive below ``1e-11``).

Why a written number reads back as the same double. A double v in [1e-11, 1) is ``M · 2^q`` with the
integer ``M < 2^53``. With ``E = floor(log10 v)`` and ``p = 16 − E`` (17 ≤ p ≤ 27), the integer nearest
to ``v · 10^p = M · 5^p · 2^(p+q)`` is computed exactly: ``M · 5^p < 2^116`` as a 128-bit product of two
64-bit words, then shifted right by ``−(p + q)`` (26 to 72 bits) with rounding half to even. This ``D`` is
v rounded correctly to 17 significant digits (``10^16 <= D < 10^17``; the kernel corrects ``E`` where
the floating-point logarithm was off by one), and 17 correctly rounded significant digits identify every
double: their error is at most ``0.5 · 10^(E−16)``, less than half the spacing of doubles near v (at
least ``2^-53 · 10^E``), so the nearest double to the decimal is v itself. The text is ``0.`` followed by
``−E−1`` zeros and D without its trailing zeros; 0 is ``0.0``, 1 is ``1.0``, and a NaN or an infinity is
``null`` (a pair no run reaches, [spec §7]).
"""

from __future__ import annotations

import math

import numpy as np

from ltlplan._jit import kernel

#: 5^p for p = 0 .. 27, each below 2^63.
POW5 = np.array([5 ** p for p in range(28)], dtype=np.uint64)
_SMALLEST = 1e-11


@kernel
def _mul128(a, b):  # pragma: no cover - compiled
    """(hi, lo) words of the 128-bit product of two unsigned 64-bit integers."""
    mask = np.uint64(0xFFFFFFFF)
    s32 = np.uint64(32)
    a0, a1 = a & mask, a >> s32
    b0, b1 = b & mask, b >> s32
    p00 = a0 * b0
    mid = a0 * b1
    mid2 = a1 * b0
    t = (p00 >> s32) + (mid & mask) + (mid2 & mask)
    lo = ((t & mask) << s32) | (p00 & mask)
    hi = a1 * b1 + (mid >> s32) + (mid2 >> s32) + (t >> s32)
    return hi, lo


@kernel
def _digits(v, pow5, p):  # pragma: no cover - compiled
    """round(v · 10^p), half to even, exactly (v in [1e-11, 1), 17 <= p <= 27)."""
    f, e = math.frexp(v)
    m = np.uint64(np.int64(f * 9007199254740992.0))      # f · 2^53, exact
    shift = 53 - e - p                                   # v · 10^p = m · 5^p / 2^shift
    hi, lo = _mul128(m, pow5[p])
    one = np.uint64(1)
    if shift >= 64:
        s = np.uint64(shift - 64)
        d = hi >> s
        half = (hi >> (s - one)) & one if s > 0 else (lo >> np.uint64(63)) & one
        if s > 0:
            rest = ((hi & ((one << (s - one)) - one)) != 0) or lo != 0
        else:
            rest = (lo & ((one << np.uint64(63)) - one)) != 0
    else:
        s = np.uint64(shift)
        d = (lo >> s) | (hi << (np.uint64(64) - s))
        half = (lo >> (s - one)) & one
        rest = (lo & ((one << (s - one)) - one)) != 0
    if half == one and (rest or (d & one) == one):
        d += one
    return d


@kernel
def format_rows(values, pow5, out, prefix, suffix, last_suffix, given, given_text,
                given_start):  # pragma: no cover - compiled
    """Write every row of ``values`` (r, c) as ``prefix [v, v, ...] suffix`` (``last_suffix`` after the last
    row) into ``out`` (uint8, large enough: 30 bytes a number, the affixes and the given texts); return the
    length, or -1 if a number is outside what this kernel formats (see the module docstring).

    Where ``given`` (r, c) is True the number's text is given instead: the next of the pieces
    ``given_text[given_start[k]:given_start[k + 1]]``, in row-major order (numbers this kernel does not
    claim, written by the caller)."""
    at = 0
    g = 0
    digits = np.empty(17, dtype=np.uint8)
    lo16 = np.uint64(10 ** 16)
    hi17 = np.uint64(10 ** 17)
    ten = np.uint64(10)
    for i in range(values.shape[0]):
        for b in prefix:
            out[at] = b
            at += 1
        out[at] = 91                                    # [
        at += 1
        for j in range(values.shape[1]):
            if j:
                out[at] = 44                            # ", "
                out[at + 1] = 32
                at += 2
            v = values[i, j]
            if given[i, j]:
                for e in range(given_start[g], given_start[g + 1]):
                    out[at] = given_text[e]
                    at += 1
                g += 1
                continue
            if not np.isfinite(v):
                out[at], out[at + 1], out[at + 2], out[at + 3] = 110, 117, 108, 108      # null
                at += 4
                continue
            if v == 0.0 or v == 1.0:
                out[at], out[at + 1], out[at + 2] = 48 + np.int64(v), 46, 48              # 0.0, 1.0
                at += 3
                continue
            if not (v >= _SMALLEST and v < 1.0):
                return -1
            E = np.int64(np.floor(np.log10(v)))
            d = _digits(v, pow5, 16 - E)
            if d >= hi17:                               # E one too small (or v rounded up to 10^(E+1))
                E += 1
                d = _digits(v, pow5, 16 - E) if E < 0 else hi17
            elif d < lo16:                              # E one too large
                E -= 1
                if 16 - E > 27:
                    return -1
                d = _digits(v, pow5, 16 - E)
            if d >= hi17:                               # v rounds to 10^(E+1): one digit, one place up
                E += 1
                d = lo16
            if E >= 0:                                  # v rounds to 1 at 17 digits (v < 1 - 5e-18)
                return -1
            for k in range(16, -1, -1):
                digits[k] = np.uint8(48 + d % ten)
                d //= ten
            n = 17
            while n > 1 and digits[n - 1] == 48:
                n -= 1
            out[at], out[at + 1] = 48, 46               # "0."
            at += 2
            for _ in range(-E - 1):
                out[at] = 48
                at += 1
            for k in range(n):
                out[at] = digits[k]
                at += 1
        out[at] = 93                                    # ]
        at += 1
        affix = last_suffix if i == values.shape[0] - 1 else suffix
        for b in affix:
            out[at] = b
            at += 1
    return at
