"""Opening the files users name: regular files only, of a bounded size, read as UTF-8.

Specs, plans, events files and logs are read whole before anything runs, so a FIFO
(which would block until someone writes), a device (``/dev/zero`` never ends) or a
file past its limit is refused before a byte is read.  Text that is not UTF-8 is
refused with the line and column of the first bad byte.  Each layer turns a
:class:`FileError` into its own kind of error (located ``SpecError``, ``EventsError``...).
"""
from __future__ import annotations

import json
import os
import re
import stat
from typing import Any, BinaryIO, Iterator

from . import limits
from .errors import ScarabError


#: what ends a line, as YAML counts lines (and so do diagnostics)
LINE_BREAK = re.compile("\r\n|[\n\r\x85\u2028\u2029]")


def position(text: str, index: int) -> tuple[int, int]:
    """(line, column) of ``text[index]``, both from 1, lines counted as YAML counts them."""
    line, start = 1, 0
    for m in LINE_BREAK.finditer(text, 0, index):
        line, start = line + 1, m.end()
    return line, index - start + 1


class FileError(ScarabError):
    """A file that cannot be read as asked: ``message`` says why; ``line``/``col`` where (bad bytes)."""

    def __init__(self, message: str, line: int | None = None, col: int | None = None,
                 hint: str | None = None) -> None:
        super().__init__(message)
        self.message, self.line, self.col, self.hint = message, line, col, hint


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a device"),
          (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))


def open_regular(path: str, limit: int | None, what: str = "file") -> BinaryIO:
    """``path`` opened for reading in binary, once it is known to be a regular file of at
    most ``limit`` bytes (None: the caller reads no more than it allows); ``what`` names
    it in messages ("spec", "events file")."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO must not block the open
    except OSError as exc:
        raise FileError(f"cannot read {path}: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = next((k for test, k in _KINDS if test(st.st_mode)), "not a regular file")
            raise FileError(f"cannot read {path}: it is {kind}, not a file",
                            hint=f"give the {what} as a file; it is read whole before anything runs")
        if limit is not None and st.st_size > limit:
            raise FileError(f"{path} is {st.st_size:,} bytes; a {what} may have at most {limit:,}",
                            hint="the limits are listed in docs/limits.md")
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def decode(data: bytes, line: int = 1) -> str:
    """``data`` as UTF-8 text (a leading byte-order mark dropped); FileError at the first bad byte.

    ``line`` is the file line ``data`` starts on, for messages about one line of a file.
    """
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        start = exc.start
        if data.startswith((b"\xff\xfe", b"\xfe\xff")):
            raise FileError("this file is UTF-16; Scarab reads UTF-8", line, 1,
                            hint="save it as UTF-8") from None
        before = data[:start].decode("utf-8-sig", errors="replace")
        at_line, col = position(before, len(before))
        raise FileError(f"this file is not UTF-8: byte 0x{data[start]:02x} cannot be read",
                        line + at_line - 1, col, hint="save it as UTF-8") from None


def lines(fh: BinaryIO, limit: int) -> Iterator[tuple[int, str]]:
    """(number, text) of each line of a binary file, as UTF-8; FileError (with the line)
    for a line of more than ``limit`` bytes or one that is not UTF-8."""
    number = 0
    while True:
        raw = fh.readline(limit + 1)
        if not raw:
            return
        number += 1
        if len(raw) > limit:
            raise FileError(f"line {number} is longer than {limit:,} bytes", number, 1,
                            "docs/limits.md lists Scarab's limits")
        yield number, decode(raw, number)


_LONG = re.compile(r"[0-9]{4301,}")
_OPEN = re.compile(r'"(?:[^"\\]|\\.)*"|[\[{]|[\]}]')


def parse_json(text: str, depth: int) -> Any:
    """The JSON value of ``text``, nesting at most ``depth`` levels; FileError (with the
    column) when it is not JSON, nests deeper, or has a number too long to read."""
    if text.count("[") + text.count("{") > depth:  # only then can it nest that deep
        level = 0
        for m in _OPEN.finditer(text):
            c = m.group()[0]
            if c in "[{":
                level += 1
                if level > depth:
                    raise FileError(f"the JSON value nests more than {depth} levels deep", 1, m.start() + 1,
                                    "docs/limits.md lists Scarab's limits")
            elif c in "]}":
                level -= 1
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        end = exc.pos >= len(text.rstrip())
        if exc.msg.startswith("Unterminated string"):  # exc.pos: where the string starts
            what = "a string starts here and is not closed"
        else:
            what = "it ends before its JSON does" if end else exc.msg
        raise FileError(f"not JSON: {what}", exc.lineno, exc.colno) from None
    except ValueError:  # an integer of more digits than Python reads (4,300)
        m = _LONG.search(text)
        raise FileError(f"a number of more than 4,300 digits (an Int has at most {limits.INT_DIGITS:,})", 1,
                        m.start() + 1 if m else 1) from None
    except RecursionError:
        raise FileError(f"the JSON value nests more than {depth} levels deep", 1, 1) from None
