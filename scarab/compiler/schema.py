"""Pass 2: the shape of a spec file, validated with pydantic.

Expression fields hold YAML values: a scalar is expression text; a mapping or a list
(in ``outputs``, ``init``, ``params``...) is a record or list expression whose leaves
are expressions.  ``signals:`` entries are either an expression or exactly one *form*
(``fold``, ``merge``, ...), told apart by their key.  ``scarab schema`` exports the
JSON Schema of :class:`SpecModel` for editors.
"""
from __future__ import annotations

import re
from typing import Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator

Expr = Union[str, int, float, bool, dict, list]
SignalRef = str
Duration = Union[str, int, float]

_DURATION = re.compile(r"^\s*([0-9]+(?:\.[0-9]+)?)\s*(ms|s|min)?\s*$")


def parse_duration(value: Any) -> float | None:
    """Seconds for ``100ms``, ``3s``, ``2min`` or a bare number of seconds; None if not one."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    m = _DURATION.match(str(value))
    if not m:
        return None
    return float(m.group(1)) * {"ms": 0.001, "s": 1.0, "min": 60.0, None: 1.0}[m.group(2)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FormBase(_Model):
    doc: str | None = Field(None, description="What this signal means, for people")


class Lift(FormBase):
    """A plain expression; fires when any signal it reads fires."""

    lift: Expr


class Fold(FormBase):
    """State over time (Elm's foldp): ``step`` sees the previous value under the signal's own name."""

    fold: SignalRef | list[SignalRef] = Field(description="signal(s) whose firing runs the step")
    init: Expr
    step: Expr


class Merge(FormBase):
    """Fires when any of the signals fires; the leftmost one wins when several fire together."""

    merge: list[SignalRef] = Field(min_length=1)


class KeepIf(FormBase):
    """Fires with the signal's value when it fires and ``when`` holds."""

    keep_if: SignalRef
    when: Expr
    init: Expr | None = None


class DropRepeats(FormBase):
    """Fires when the signal fires with a value different from the last one."""

    drop_repeats: SignalRef


class Sample(FormBase):
    """Fires when ``on`` fires, with the current value of ``sample``."""

    sample: Expr
    on: SignalRef


class Count(FormBase):
    """How many times the signal has fired."""

    count: SignalRef


class Prev(FormBase):
    """The signal's value before its latest event (report 2.2, last_two_states)."""

    prev: SignalRef
    init: Expr | None = None


class Delay(FormBase):
    """The signal shifted back in time by ``by`` (report 2.3, delay_signal)."""

    delay: SignalRef
    by: Duration
    init: Expr | None = None
    max: int = Field(10000, ge=1, description="events kept at most (memory bound)")


class History(FormBase):
    """Every value the signal held during the last ``over`` (report 2.3, all_delay_signal)."""

    history: SignalRef
    over: Duration
    max: int = Field(10000, ge=1, description="values kept at most (memory bound)")


class Every(FormBase):
    """The time in seconds, firing every period (Elm's ``every``)."""

    every: Duration


class Sync(FormBase):
    """Pairs the n-th event of one signal with the n-th of the other (report 2.4)."""

    sync: list[SignalRef] = Field(min_length=2, max_length=2)
    max: int = Field(10000, ge=1, description="unpaired events kept at most per side")


class Stage(_Model):
    value: Expr
    until: Expr | None = Field(None, description="leave this stage when this becomes true (after being seen false)")


class Switch(FormBase):
    """Behaviour switching (report 2.1): startWith / until / andThen / andEternally."""

    switch: list[Stage] = Field(min_length=1)


FORMS: dict[str, type[FormBase]] = {
    "lift": Lift, "fold": Fold, "merge": Merge, "keep_if": KeepIf, "drop_repeats": DropRepeats,
    "sample": Sample, "count": Count, "prev": Prev, "delay": Delay, "history": History,
    "every": Every, "sync": Sync, "switch": Switch,
}


class InputDecl(_Model):
    type: str = Field(description="a Scarab type: Int, Float, Bool, String, Tag, List a, Maybe a, (a, b), {x: a}")
    init: Expr | None = Field(None, description="value before the first event (default: zero of the type)")
    doc: str | None = None


class UseEntry(_Model):
    module: str = Field(description="a library module name (odometry) or a path (./lib/avoid.yaml)")
    as_: str | None = Field(None, alias="as", description="import under this name: alias.signal")
    params: dict[str, Expr] = Field(default_factory=dict)
    robot: str | None = Field(None, description="the robot whose sensors the module reads (with named robots)")

    model_config = ConfigDict(extra="forbid", populate_by_name=True)


class RobotDecl(_Model):
    profile: str | None = Field(None, description="robot profile (khepera, sim)")
    doc: str | None = None


class SpecModel(_Model):
    """A Scarab controller or module."""

    name: str = Field(pattern=r"^[A-Za-z][A-Za-z0-9_-]*$")
    description: str | None = None
    use: list[Union[str, UseEntry]] = Field(default_factory=list)
    robots: Union[list[str], dict[str, Union[RobotDecl, None]], None] = Field(
        None, description="named robots; without it the spec drives one robot with unqualified names")
    params: dict[str, Expr] = Field(default_factory=dict)
    inputs: dict[str, Union[str, InputDecl]] = Field(default_factory=dict)
    functions: dict[str, str] = Field(default_factory=dict, description="name: \\x, y -> expression")
    signals: dict[str, Any] = Field(default_factory=dict, description="name: expression, or one form")
    outputs: dict[str, Expr] = Field(default_factory=dict, description="motors, leds, or any named output")

    @field_validator("params", "inputs", "functions", "signals", "outputs")
    @classmethod
    def _names(cls, value: dict) -> dict:
        for key in value:
            if not isinstance(key, str) or not re.match(r"^[a-z_][A-Za-z0-9_]*(\.[a-z_][A-Za-z0-9_]*)?$", key):
                raise ValueError(f"'{key}' is not a valid name: names start with a lower-case letter")
        return value


def json_schema() -> dict:
    """The JSON Schema of spec files, with the signal forms spelled out."""
    schema = SpecModel.model_json_schema()
    forms = [FORMS[k].model_json_schema() for k in sorted(FORMS)]
    defs = schema.setdefault("$defs", {})
    refs = []
    for form in forms:
        defs.update(form.pop("$defs", {}))
        defs[form["title"]] = form
        refs.append({"$ref": f"#/$defs/{form['title']}"})
    schema["properties"]["signals"]["additionalProperties"] = {
        "anyOf": [{"type": "string"}, {"type": "number"}, {"type": "boolean"}, *refs]}
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "Scarab spec"
    return schema
