"""One error type for every pass: a message, where it is, and what to do about it.

Rendered like a compiler::

    specs/x.yaml:12:7: error: unknown signal 'lfet'
       12 |   motors: lfet + 1
          |           ^^^^
      hint: did you mean 'left'?
"""
from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from typing import Iterable

from ..errors import ScarabError
from ..files import LINE_BREAK

#: what YAML refuses to read (control characters, surrogates, U+FFFE/U+FFFF); quoted as U+FFFD
UNPRINTABLE = re.compile("[^\x09\x0A\x0D\x20-\x7E\x85\xA0-\uD7FF\uE000-\uFFFD\U00010000-\U0010FFFF]")


_QUOTE = 120  # the widest part of a source line a diagnostic quotes


@dataclass(frozen=True)
class Span:
    """A region of a source file; lines and columns start at 1, ``end_col`` is exclusive."""

    file: str
    line: int
    col: int
    end_line: int | None = None
    end_col: int | None = None

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


@dataclass
class Diagnostic:
    """An error or a warning found before anything runs."""

    severity: str  # "error" | "warning"
    message: str
    span: Span | None = None
    hint: str | None = None
    code: str | None = None  # lint codes: W001...
    notes: list[str] = field(default_factory=list)

    def render(self, sources: "SourceCache | None" = None) -> str:
        """The full text: location, message, the source line with a caret, the hint."""
        where = f"{self.span}: " if self.span else ""
        code = f" [{self.code}]" if self.code else ""
        lines = [f"{where}{self.severity}{code}: {self.message}"]
        if self.span is not None and sources is not None:
            text = sources.line(self.span.file, self.span.line)
            if text is not None:
                num = str(self.span.line)
                pad = " " * len(num)
                col = self.span.col
                width = 1
                if self.span.end_line == self.span.line and self.span.end_col:
                    width = max(1, self.span.end_col - col)
                if len(text) > _QUOTE:  # a window of the line around the caret
                    start = max(0, min(col - 1 - _QUOTE // 2, len(text) - _QUOTE))
                    text = ("..." if start else "") + text[start:start + _QUOTE] + ("..." if start + _QUOTE < len(text) else "")
                    col = col - start + (3 if start else 0)
                    width = min(width, _QUOTE)
                width = min(width, max(1, len(text) - col + 1))
                lines.append(f" {num} | {text}")
                lines.append(f" {pad} | {' ' * (col - 1)}{'^' * width}")
        for note in self.notes:
            lines.append(f"  note: {note}")
        if self.hint:
            lines.append(f"  hint: {self.hint}")
        return "\n".join(lines)


class SourceCache:
    """Source files by path, so diagnostics can quote the offending line."""

    def __init__(self) -> None:
        self._lines: dict[str, list[str]] = {}

    def add(self, path: str, text: str) -> None:
        # lines as YAML counts them (str.splitlines also splits at form feeds and others)
        lines = LINE_BREAK.split(text)
        if lines and not lines[-1]:
            lines.pop()  # the break that ends the last line starts no line
        self._lines[path] = lines

    def files(self) -> list[str]:
        """The files read, in the order they were (``<--param x>`` texts left out)."""
        return [p for p in self._lines if not p.startswith("<")]

    def line(self, path: str, number: int) -> str | None:
        lines = self._lines.get(path)
        if lines is None or not 1 <= number <= len(lines):
            return None
        return UNPRINTABLE.sub("\ufffd", lines[number - 1]).expandtabs(1)


class SpecError(ScarabError):
    """One or more diagnostics that stop compilation."""

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic], sources: SourceCache | None = None):
        self.diagnostics = [diagnostics] if isinstance(diagnostics, Diagnostic) else list(diagnostics)
        self.sources = sources
        super().__init__(self.render())

    def render(self) -> str:
        return "\n".join(d.render(self.sources) for d in self.diagnostics)


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A hint naming the closest candidate, or None when nothing is close."""
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None
