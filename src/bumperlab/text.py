"""User text in messages: printed as text, and never without bound.

A scenario's name, a path or a bad value reaches the terminal; a control
character in it (an escape sequence, a carriage return, a newline) would act
on the terminal or break the one-line message, and a 10 MB value would be
echoed whole. Imports nothing of bumperlab: any stage may use it.
"""

from __future__ import annotations

import re

# C0 and C1 controls, DEL, and the bidirectional overrides and isolates
# (which reorder what the terminal shows)
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}

#: Longest value a message echoes, characters (the rest is cut, and counted).
MAX_SHOWN = 80


def printable(text: str) -> str:
    """``text`` with every control character shown as an escape.

    Parameters
    ----------
    text : str
        User text (a name, a path, a reason).

    Returns
    -------
    str
        The same text, ``\\x1b`` for ESC, ``\\n`` for a newline, ``\\u202e``
        for a bidirectional override; printable characters unchanged.

    Examples
    --------
    >>> printable("a\\x1b[31mb\\nc")
    'a\\\\x1b[31mb\\\\nc'
    """
    def esc(m):
        c = m.group()
        return _NAMED.get(c) or (f"\\x{ord(c):02x}" if ord(c) < 0x100 else f"\\u{ord(c):04x}")

    return _CONTROL.sub(esc, text)


def shorten(text: str, limit: int = MAX_SHOWN) -> str:
    """``text`` cut to ``limit`` characters, with an ellipsis and its length.

    Parameters
    ----------
    text : str
        A value as a message shows it (e.g. its ``repr``).
    limit : int
        Characters kept.

    Returns
    -------
    str
        ``text`` if not longer than ``limit``; else its first ``limit``
        characters, ``...`` and ``(N characters)``.

    Examples
    --------
    >>> shorten("x" * 100, 5)
    'xxxxx... (100 characters)'
    """
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text):,} characters)"
