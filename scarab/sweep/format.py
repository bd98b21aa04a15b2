"""Sweep files: a spec or a scenario, params with lists or ranges, worlds, seeds, figures to collect.

Validated with pydantic; every error names the line and column in the sweep file, as
scenario and world files do.  Paths are relative to the sweep file.  What each field
means is in docs/sweeps.md; this module reads and checks the file's shape and expands
the lists and ranges.  Whatever needs the spec or the worlds (param names, figure
names) is checked when the sweep is prepared (``scarab.sweep.prepare``).
"""
from __future__ import annotations

from decimal import Decimal
from pathlib import Path
from typing import Any, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, field_validator

from ..scenario.format import Expect, FileModel, ScenarioError, seconds, validate_located
from ..sim.errors import find_node, load_mapping, node_span

Scalar = Union[bool, int, float, str]
#: the most values one param's range may give (a typo such as ``step: 0.001`` stops here)
MAX_RANGE = 100_000


class SweepError(ScenarioError):
    """A sweep file that is wrong, with its line and column; ``cause``: another file's error behind it."""

    cause: str | None = None

    def render(self) -> str:
        text = super().render()
        return text + "".join(f"\n  {line}" for line in self.cause.splitlines()) if self.cause else text


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class Range(_Strict):
    """``{from: 20, to: 40, step: 5}``: from, from + step, ... up to ``to`` (included when a step lands on it)."""

    start: Union[int, float] = Field(alias="from")
    to: Union[int, float]
    step: Union[int, float] = Field(1, gt=0)

    def values(self) -> list[Union[int, float]]:
        """The values, exact in decimal (``0.1`` steps give 0.1, 0.2, 0.3, not 0.30000000000000004).

        Raises:
            ValueError: ``to`` below ``from``, or more than MAX_RANGE values.
        """
        a, b, d = (Decimal(str(x)) for x in (self.start, self.to, self.step))
        if b < a:
            raise ValueError(f"to {self.to:g} is below from {self.start:g}")
        n = int((b - a) / d) + 1
        if n > MAX_RANGE:
            raise ValueError(f"this range has {n} values, more than {MAX_RANGE}: take a larger step")
        whole = all(isinstance(x, int) for x in (self.start, self.to, self.step))
        return [int(a + i * d) if whole else float(a + i * d) for i in range(n)]


class SeedRange(_Strict):
    """``{from: 1, to: 100}``: every seed from one to the other, both included."""

    start: int = Field(alias="from")
    to: int


class Sweep(FileModel):
    """A whole sweep file; :func:`load_sweep` reads one (docs/sweeps.md)."""

    scenario: Optional[str] = None
    spec: Optional[str] = None
    params: dict[str, Union[Range, list[Scalar], Scalar]] = Field(default_factory=dict)
    worlds: Optional[list[str]] = Field(None, min_length=1)
    seeds: Optional[Union[int, list[int], SeedRange]] = None
    duration: Optional[float] = Field(None, gt=0)
    expect: Optional[list[Expect]] = Field(None, min_length=1)
    figures: Optional[list[str]] = Field(None, min_length=1)

    _duration = field_validator("duration", mode="before")(seconds)
    _path: str = PrivateAttr("<sweep>")

    def error(self, loc: tuple, message: str, *, key: bool = False, cause: str | None = None) -> SweepError:
        """A SweepError located at ``loc`` (keys and indices) in the sweep file (``cause``: printed under it)."""
        span = node_span(find_node(self._root, loc, key=key), self._path) if self._root is not None else None
        err = SweepError(message, span, self._text)
        err.cause = cause
        return err

    def param_values(self) -> dict[str, list[Scalar]]:
        """Each param's values in the file's order: a list as written, a range expanded, one value alone.

        Raises:
            SweepError: a range that cannot be expanded, an empty list, a value given twice.
        """
        out: dict[str, list[Scalar]] = {}
        for name, given in self.params.items():
            if isinstance(given, Range):
                try:
                    values = given.values()
                except ValueError as exc:
                    raise self.error(("params", name), f"params.{name}: {exc}") from None
            elif isinstance(given, list):
                if not given:
                    raise self.error(("params", name), f"params.{name}: give at least one value")
                values = list(given)
            else:
                values = [given]
            self._distinct(values, ("params", name), f"params.{name}")
            out[name] = values
        return out

    def seed_values(self) -> list[int] | None:
        """The seeds: a count N is 1 to N; None when the file gives none (each world's own seed).

        Raises:
            SweepError: a count below 1, an empty list, a range backwards, a seed given twice.
        """
        s = self.seeds
        if s is None:
            return None
        if isinstance(s, bool):
            raise self.error(("seeds",), "seeds: give a count (10), a list ([1, 2, 3]) or a range ({from: 1, to: 10})")
        if isinstance(s, int):
            if s < 1:
                raise self.error(("seeds",), f"seeds: a count of seeds is at least 1, not {s}")
            return list(range(1, s + 1))
        if isinstance(s, SeedRange):
            if s.to < s.start:
                raise self.error(("seeds",), f"seeds: to {s.to} is below from {s.start}")
            return list(range(s.start, s.to + 1))
        if not s:
            raise self.error(("seeds",), "seeds: give at least one seed")
        self._distinct(s, ("seeds",), "seeds")
        return list(s)

    def _distinct(self, values: list, at: tuple, what: str) -> None:
        seen: set = set()
        for i, v in enumerate(values):
            token = (type(v).__name__ if isinstance(v, bool) else "", v)
            if token in seen:
                raise self.error(at + (i,), f"{what}: {v!r} is given twice")
            seen.add(token)


def parse_sweep(text: str, path: str = "<sweep>") -> Sweep:
    """Parse and validate a sweep from YAML text (its shape; ``prepare`` checks it against the spec).

    Raises:
        SweepError: with the line and column of the first problem.
    """
    root, data = load_mapping(text, path, SweepError,
                              "a sweep file must be a mapping (scenario: or spec:, params:, worlds:, seeds:, ...)")
    sweep = validate_located(Sweep, data, root, path, text, SweepError, "the sweep")
    sweep._root, sweep._path, sweep._text = root, path, text
    if (sweep.scenario is None) == (sweep.spec is None):
        raise sweep.error((), "a sweep names exactly one of scenario (a scenario file) or spec (a spec or plan)")
    if sweep.scenario is not None and sweep.expect is not None:
        raise sweep.error(("expect",), "a sweep of a scenario uses the scenario's assertions: "
                          "leave out expect, or sweep its spec (spec:) with assertions of its own", key=True)
    if sweep.spec is not None and sweep.duration is None:
        raise sweep.error((), "a sweep of a spec needs a duration (seconds, or 60s, 10min)")
    return sweep


def load_sweep(path: str | Path) -> Sweep:
    """Load and validate a sweep file (see :func:`parse_sweep`)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise SweepError(f"cannot read sweep file {p}: {exc.strerror}") from None
    return parse_sweep(text, str(path))


__all__ = ["MAX_RANGE", "Range", "SeedRange", "Sweep", "SweepError", "load_sweep", "parse_sweep"]
