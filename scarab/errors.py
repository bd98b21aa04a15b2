"""The root of every error Scarab raises on purpose.

Each kind lives with the layer that raises it and derives from :class:`ScarabError`, so a
caller can catch everything Scarab reports with one ``except``, and the command line maps
kinds to exit codes in one place (``scarab.cli.main``).  The kinds:

| kind | raised by | means |
|---|---|---|
| ``SpecError`` | compiler | a spec (or a module) is wrong; carries located diagnostics |
| ``ParseError`` | dsl | an expression's syntax (the compiler turns it into a diagnostic) |
| ``UnifyError`` | dsl | two types disagree (the compiler turns it into a diagnostic) |
| ``PlanError`` | runtime | a plan that this runtime cannot run (damaged, edited, other version) |
| ``EventsError`` | runtime | an events file or a log that cannot be read |
| ``EvalError`` | runtime | an expression failed while running (division by zero...) |
| ``WorldError`` | sim | a world file is wrong; located |
| ``UsageError`` | any | the command line is wrong (an option, a value): exit code 2 |
| ``ConfigError`` | khepera | a robot profile or setting is wrong |
| ``OptionError`` | khepera | a robot option is wrong (a ``UsageError``) |
| ``LinkError`` | khepera | a port cannot be opened, read or written (also an ``OSError``) |
| ``ProtocolError`` | khepera | a command that cannot be encoded |
| ``CommandError`` | khepera | a command line the robot's side cannot parse (the simulator answers ``z``) |
| ``OutputError`` | robots | an output value a robot cannot take (a non-finite wheel speed) |
| ``FitError`` | robots | IR calibration pairs that no curve can be fitted to (too few, one reading) |
| ``UnknownModel`` | robots | a robot model name that is not shipped |
| ``ConstantsError`` | robots | a robot constant given a value of the wrong type, or unknown |
| ``AsyncFailure`` | forms | an async signal's computation failed (reported as its runtime error) |
| ``NavigationError`` | lib | a navigation function cannot answer (a bad argument, a negative cost) |
| ``MapFormatError`` | lib | map text that is not ``x,y;...``; names the entry and its line:col |
| ``CalibrationError`` | cli | ``scarab calibrate``'s run gave nothing to fit (no pairs, no sensor saw the wall) |

This module imports nothing, so every layer can use it.
"""
from __future__ import annotations


class ScarabError(Exception):
    """Something Scarab reports to the user in words (never a bug of Scarab's)."""

    def render(self) -> str:
        """The error as the command line prints it."""
        return f"error: {self}"


class UsageError(ScarabError):
    """The command line asks for something that cannot be done as written.

    Args:
        message: what is wrong.
        hint: what to do instead, printed under the message.
    """

    def __init__(self, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.hint = hint

    def render(self) -> str:
        return f"error: {self}" + (f"\n  hint: {self.hint}" if self.hint else "")
