"""Exit codes, and the one place an error Scarab reports becomes one (README, "Exit codes").

Plain Python at import (typer only inside ``reports``, whose commands run under typer):
the fast path of ``scarab run`` (``launch.py``) uses it without the CLI framework.
"""
from __future__ import annotations

import functools
import os
import signal
import sys
from typing import Any, Callable

from ..errors import ScarabError, UsageError

EXIT_OK = 0
EXIT_FAILED = 1  # the input is wrong (spec, plan, world, events, log) or the run failed
EXIT_USAGE = 2  # the command line is wrong
EXIT_INTERNAL = 70  # a bug in Scarab
EXIT_INTERRUPTED = 130  # Ctrl-C; SIGTERM gives 128 + 15


def exit_code(exc: ScarabError) -> int:
    """The exit code for an error Scarab reports."""
    return EXIT_USAGE if isinstance(exc, UsageError) else EXIT_FAILED


def reports(fn):
    """Wrap a command: a ScarabError it raises is printed and becomes its exit code."""
    @functools.wraps(fn)
    def reporting(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ScarabError as exc:
            import typer  # loaded already: the command runs under it

            _err(exc.render())
            raise typer.Exit(exit_code(exc)) from None
    return reporting


def guarded(entry: Callable[[], Any]) -> None:
    """Run a command-line entry point: SIGTERM ends a run as Ctrl-C does (so motors are
    stopped), an error Scarab reports is printed with its exit code, and a bug of
    Scarab's is said to be one, its traceback written to a file."""
    def on_term(signum, frame):
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, on_term)
    try:
        entry()
    except ScarabError as exc:  # raised outside a command (while mounting, say)
        _err(exc.render())
        sys.exit(exit_code(exc))
    except Exception as exc:  # a bug of ours, not the user's: say so plainly
        path = crash_report()
        where = f"the details are in {path}" if path else "its traceback could not be written to a file"
        _err(f"internal error: {exc.__class__.__name__}: {exc}\n  this is a bug in Scarab; {where}")
        sys.exit(EXIT_INTERNAL)


def crash_report() -> str | None:
    """Write the exception being handled, and the command that met it, to a file of its own
    in the temporary directory; its path (None, and the traceback on stderr, when it cannot)."""
    import tempfile
    import traceback

    text = f"scarab {' '.join(sys.argv[1:])}\npython {sys.version.split()[0]}\n\n{traceback.format_exc()}"
    try:
        fd, path = tempfile.mkstemp(prefix="scarab-crash-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError:
        _err(text)
        return None
    return path


def _err(text: str) -> None:
    print(text, file=sys.stderr, flush=True)
