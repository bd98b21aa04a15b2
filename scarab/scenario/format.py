"""Scenario files: a controller, a world, scripted inputs and the assertions on the outcome.

Validated with pydantic; every error names the line and column in the scenario file, as
world files do (``scarab/sim/errors.py``).  Paths in a scenario are relative to its file.
What each field means is in docs/scenarios.md; this module only reads and checks the
file's shape.  Whatever needs the plan (signal and input names, value types) is checked
when the scenario becomes a case (``scarab.scenario.case``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, Optional, TypeVar, Union, get_args

import yaml
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator, model_validator

from ..compiler.diagnostics import did_you_mean
from ..compiler.schema import parse_duration
from ..sim.errors import WorldError, find_node, load_mapping, node_span

Point = tuple[float, float]
M = TypeVar("M", bound=BaseModel)
#: a record field name, a tuple or list index, or a path of them
FieldPath = Union[str, int, list[Union[str, int]]]


class ScenarioError(WorldError):
    """A scenario file that is wrong, with its line and column (rendered like a world file's error)."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


def seconds(value: Any) -> Any:
    """A duration as seconds: a number, or text such as ``600s``, ``10min``, ``500ms``."""
    if isinstance(value, str):
        parsed = parse_duration(value)
        if parsed is None:
            raise ValueError(f"'{value}' is not a duration: write seconds (600) or 600s, 10min, 500ms")
        return parsed
    return value


def _exactly_one(what: str, choices: tuple[str, ...], given: list[str]) -> None:
    if len(given) != 1:
        raise ValueError(f"{what} needs exactly one of " + ", ".join(choices)
                         + (f" (got {', '.join(given)})" if given else ""))


class Bounds(_Strict):
    """A range a figure must lie in: ``{min: a}``, ``{max: b}`` or both (inclusive)."""

    min: Optional[float] = None
    max: Optional[float] = None

    @model_validator(mode="after")
    def _some(self) -> "Bounds":
        if self.min is None and self.max is None:
            raise ValueError("give min, max or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min {self.min:g} is above max {self.max:g}")
        return self

    def holds(self, x: float) -> bool:
        return (self.min is None or x >= self.min) and (self.max is None or x <= self.max)


class StartPose(_Strict):
    """Where the robot starts instead of the world's start (mm, degrees); fields left out are the world's."""

    x: Optional[float] = None
    y: Optional[float] = None
    heading: Optional[float] = None


class InputEvent(_Strict):
    """One scripted input: ``{t: 5, input: mouse.click, value: [300, 400]}``."""

    t: float = Field(ge=0)
    input: str
    value: Any


class Instant(_Strict):
    """The moment a signal (or a field of it) takes a value for the ``count``-th time."""

    signal: str
    field: Optional[FieldPath] = None
    becomes: Any
    count: int = Field(1, ge=1)


class Reach(_Strict):
    """The robot comes within ``within`` mm of ``point`` at some moment, by ``by`` seconds."""

    point: Point
    within: float = Field(gt=0)
    by: Optional[float] = None
    frame: Literal["world", "map"] = "world"

    _by = field_validator("by", mode="before")(seconds)


class Near(_Strict):
    """The robot is within ``within`` mm of ``point`` (None: its start) at one moment (default: the end)."""

    point: Optional[Point] = None
    within: float = Field(gt=0)
    at: Optional[float] = None
    when: Optional[Instant] = None
    frame: Literal["world", "map"] = "world"

    _at = field_validator("at", mode="before")(seconds)

    @model_validator(mode="after")
    def _one_moment(self) -> "Near":
        if self.at is not None and self.when is not None:
            raise ValueError("give at (a time) or when (a signal's change), not both")
        return self


#: what a signal check looks at: its last value, any value, every value, no value, its changes
SIGNAL_TESTS = ("final", "ever", "always", "never", "changes")


class SignalCheck(_Strict):
    """A condition on a signal's values: exactly one of final, ever, always, never, changes."""

    name: str
    field: Optional[FieldPath] = None
    final: Any = None
    ever: Any = None
    always: Any = None
    never: Any = None
    changes: Optional[Bounds] = None

    @model_validator(mode="after")
    def _one_test(self) -> "SignalCheck":
        _exactly_one("a signal check", SIGNAL_TESTS, [k for k in SIGNAL_TESTS if k in self.model_fields_set])
        return self

    @property
    def test(self) -> str:
        return next(k for k in SIGNAL_TESTS if k in self.model_fields_set)


class WallsMapped(_Strict):
    """The share of the world's walls the controller's ``obstacles`` signal mapped (0..1)."""

    min: float = Field(ge=0, le=1)
    within: float = Field(20.0, gt=0)
    spacing: float = Field(5.0, gt=0)
    signal: str = "obstacles"


class WallGaps(_Strict):
    """How many holes the controller's map has along the walls it mapped (``walls.py``)."""

    max: int = Field(ge=0)
    min_length: float = Field(50.0, gt=0)
    within: float = Field(20.0, gt=0)
    spacing: float = Field(5.0, gt=0)
    signal: str = "obstacles"


#: the assertion kinds, in the order docs/scenarios.md lists them
KINDS = ("contacts", "contact_time", "distance", "reach", "near", "signal", "walls_mapped", "wall_gaps",
         "runtime_errors")


class Expect(_Strict):
    """One assertion: exactly one kind, and optionally which of the spec's robots it is about."""

    contacts: Optional[Bounds] = None
    contact_time: Optional[Bounds] = None
    distance: Optional[Bounds] = None
    reach: Optional[Reach] = None
    near: Optional[Near] = None
    signal: Optional[SignalCheck] = None
    walls_mapped: Optional[WallsMapped] = None
    wall_gaps: Optional[WallGaps] = None
    runtime_errors: Optional[Bounds] = None
    robot: Optional[str] = None

    @model_validator(mode="after")
    def _one_kind(self) -> "Expect":
        _exactly_one("an assertion", KINDS, [k for k in KINDS if getattr(self, k) is not None])
        return self

    @property
    def kind(self) -> str:
        return next(k for k in KINDS if getattr(self, k) is not None)

    @property
    def body(self) -> Any:
        return getattr(self, self.kind)


class FileModel(_Strict):
    """A model read from a YAML file: its name, and what says where in the file a value was written."""

    name: Optional[str] = None
    description: Optional[str] = None

    _root: yaml.Node | None = PrivateAttr(None)
    _path: str = PrivateAttr("<file>")
    _text: str | None = PrivateAttr(None)

    @property
    def path(self) -> str:
        """The file this came from (``<scenario>``, ``<sweep>`` when built in Python)."""
        return self._path

    @property
    def label(self) -> str:
        """The name to print: ``name:``, else the file's stem."""
        return self.name or Path(self._path).stem

    def file(self, relative: str) -> str:
        """A path of the file's, relative to the file's directory."""
        base = Path(self._path).parent if self._root is not None else Path(".")
        return str(base / relative)


class Scenario(FileModel):
    """A whole scenario file; :func:`load_scenario` reads one (docs/scenarios.md)."""

    spec: Optional[str] = None
    plan: Optional[str] = None
    world: Optional[str] = None
    params: dict[str, Union[bool, int, float, str]] = Field(default_factory=dict)
    seed: Optional[int] = None
    duration: float = Field(gt=0)
    start: Optional[StartPose] = None
    inputs: Union[str, list[InputEvent]] = Field(default_factory=list)
    expect: list[Expect] = Field(min_length=1)

    _duration = field_validator("duration", mode="before")(seconds)
    _path: str = PrivateAttr("<scenario>")

    @model_validator(mode="after")
    def _spec_or_plan(self) -> "Scenario":
        if (self.spec is None) == (self.plan is None):
            raise ValueError("a scenario needs exactly one of spec (a .yaml spec) or plan (a .plan.json)")
        return self

    def error(self, loc: tuple, message: str, *, key: bool = False) -> ScenarioError:
        """A ScenarioError located at ``loc`` (keys and indices) in the file this came from."""
        if self._root is None:
            return ScenarioError(message)
        return ScenarioError(message, node_span(find_node(self._root, loc, key=key), self._path), self._text)


def _doc_loc(data: Any, err: dict) -> tuple:
    """An error's location as keys and indices of the document (without pydantic's union member names)."""
    loc, kept, cur = err["loc"], [], data
    for i, part in enumerate(loc):
        if isinstance(cur, dict) and part in cur:
            kept.append(part)
            cur = cur[part]
        elif isinstance(cur, list) and isinstance(part, int) and 0 <= part < len(cur):
            kept.append(part)
            cur = cur[part]
        elif i == len(loc) - 1 and err["type"] == "missing":
            kept.append(part)
    return tuple(kept)


def _model_at(top: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The model class whose fields are written at ``loc`` (keys and indices) in a ``top`` document."""
    model: type[BaseModel] | None = top
    for part in loc:
        if isinstance(part, int):
            continue
        if model is None or part not in model.model_fields:
            return None
        model = _inner(model.model_fields[part].annotation)
    return model


def _inner(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return next((m for m in map(_inner, get_args(annotation)) if m is not None), None)


def _where(loc: tuple) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc).lstrip(".")


def _describe(top: type[BaseModel], err: dict, loc: tuple, what: str) -> tuple[str, tuple, bool]:
    """A message for one pydantic error, the location to point at, and whether that is a key."""
    where, parent = _where(loc), _where(loc[:-1])
    kind = err["type"]
    if kind == "extra_forbidden":
        model = _model_at(top, loc[:-1])
        hint = did_you_mean(str(loc[-1]), model.model_fields) if model is not None else None
        return (f"unknown field '{loc[-1]}'" + (f" in {parent}" if parent else "")
                + (f": {hint}" if hint else "")), loc, True
    if kind == "missing" and isinstance(loc[-1], int):
        return f"{parent}: item {loc[-1]} is missing (a point is [x, y])", loc[:-1], False
    if kind == "missing":
        return f"missing field '{loc[-1]}' in {parent or what}", loc[:-1], False
    msg = err["msg"].removeprefix("Value error, ")
    return (f"{where}: {msg}" if where else msg), loc, False


def _first(data: Any, errors: list[dict]) -> tuple[dict, tuple]:
    """The error to report, with its document location.

    The first one, except that a field which may be written two ways (a file name or a
    list) fails once per way: then the way that got furthest into the document is meant.
    """
    located = [(e, _doc_loc(data, e)) for e in errors]
    located.sort(key=lambda x: x[0]["type"] != "extra_forbidden")  # a misspelt field is the cause of its missing one
    first = located[0][1]
    same = [x for x in located if x[1][:len(first)] == first]
    return max(same, key=lambda x: len(x[1]))


def parse_scenario(text: str, path: str = "<scenario>") -> Scenario:
    """Parse and validate a scenario from YAML text.

    Raises:
        ScenarioError: with the line and column of the first problem.
    """
    root, data = load_mapping(text, path, ScenarioError,
                              "a scenario file must be a mapping (spec:, world:, duration:, expect:, ...)")
    scenario = scenario_from(data, root, path, text)
    scenario._root, scenario._path, scenario._text = root, path, text
    return scenario


def scenario_from(data: Any, root: yaml.Node | None = None, path: str = "<scenario>",
                  text: str | None = None) -> Scenario:
    """A scenario from data (a scenario file's content, or built in Python).

    Raises:
        ScenarioError: located in ``root`` when given.
    """
    return validate_located(Scenario, data, root, path, text, ScenarioError, "the scenario")


def validate_located(model: type[M], data: Any, root: yaml.Node | None, path: str, text: str | None,
                     error: type[WorldError], what: str) -> M:
    """``model`` validated from a YAML document's data, or ``error`` at the first problem's line and column.

    Args:
        root: the document's composed nodes (None: the data was built in Python, no location).
        what: the document in words, for a field missing at its top (``the scenario``).
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        message, loc, at_key = _describe(model, *_first(data, exc.errors()), what)
        span = node_span(find_node(root, loc, key=at_key), path) if root is not None else None
        raise error(message, span, text) from None


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file (see :func:`parse_scenario`)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {p}: {exc.strerror}") from None
    return parse_scenario(text, str(path))


__all__ = ["Bounds", "Expect", "FieldPath", "FileModel", "InputEvent", "Instant", "KINDS", "Near", "Reach",
           "SIGNAL_TESTS", "Scenario", "ScenarioError", "SignalCheck", "StartPose", "WallGaps",
           "WallsMapped", "load_scenario", "parse_scenario", "scenario_from", "seconds", "validate_located"]
