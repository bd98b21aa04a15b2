"""Pass 2: the shape of a spec file, validated with pydantic.

Expression fields hold YAML values: a scalar is expression text; a mapping or a list
(in ``outputs``, ``init``, ``params``...) is a record or list expression whose leaves
are expressions.  ``signals:`` entries are either an expression or exactly one *form*
(``fold``, ``merge``, ...), told apart by their key; each form's model is made here
from the fields its module declares (``scarab.forms``).  ``scarab schema`` exports the
JSON Schema of :class:`SpecModel` for editors.
"""
from __future__ import annotations

import math
import re
from typing import Any, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, create_model, field_validator

from ..forms import base as F
from ..forms import WRITTEN, Form

Expr = Union[str, int, float, bool, dict, list]
SignalRef = str
Duration = Union[str, int, float]

_DURATION = re.compile(r"^\s*([0-9]+(?:\.[0-9]+)?)\s*(ms|s|min)?\s*$")


def parse_duration(value: Any) -> float | None:
    """Seconds for ``100ms``, ``3s``, ``2min`` or a bare number of seconds; None if not one."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value) if -1e300 < value < 1e300 else math.inf  # past any bound: too long
    m = _DURATION.match(str(value))
    if not m:
        return None
    return float(m.group(1)) * {"ms": 0.001, "s": 1.0, "min": 60.0, None: 1.0}[m.group(2)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FormBase(_Model):
    doc: str | None = Field(None, description="What this signal means, for people")


def _title(kind: str) -> str:
    return "".join(part.title() for part in kind.split("_"))


def _field(f: F.Field):
    """The annotation and pydantic Field of one of a form's fields (plain data in scarab.forms)."""
    if isinstance(f, F.Expr):
        kw = {"description": f.description} if f.description else {}
        return (Expr, Field(**kw)) if f.required else (Optional[Expr], Field(None, **kw))
    if isinstance(f, F.Over):
        kw = {"description": f.description} if f.description else {}
        if f.many is False:
            return (SignalRef, Field(**kw)) if f.required else (Optional[SignalRef], Field(None, **kw))
        if f.many:
            if f.least:
                kw["min_length"] = f.least
            if f.most is not None:
                kw["max_length"] = f.most
            return list[SignalRef], Field(**kw)
        return Union[SignalRef, list[SignalRef]], Field(**kw)
    if isinstance(f, F.Duration):
        kw = {"description": f.description} if f.description else {}
        return (Duration, Field(**kw)) if f.default is None else (Optional[Duration], Field(None, **kw))
    if isinstance(f, F.Limit):
        return int, Field(f.default, ge=1, le=f.most, description=f.description)
    if isinstance(f, F.Stages):
        stage = create_model(f.title, __base__=_Model, **{sub.name: _field(sub) for sub in f.fields})
        return list[stage], Field(min_length=1)
    raise TypeError(f"no schema for {f!r}")


def form_model(form: Form) -> type[FormBase]:
    """The pydantic model of a form, named after its kind (``keep_if``: ``KeepIf``)."""
    return create_model(_title(form.kind), __base__=FormBase, __doc__=form.summary,
                        **{f.name: _field(f) for f in form.fields})


#: the pydantic model of every form written under ``signals:``, by its key
FORMS: dict[str, type[FormBase]] = {kind: form_model(form) for kind, form in WRITTEN.items()}


class InputDecl(_Model):
    type: str = Field(description="a Scarab type: Int, Float, Bool, String, Tag, List a, Maybe a, (a, b), {x: a}")
    init: Expr | None = Field(None, description="value before the first event (default: zero of the type)")
    doc: str | None = None


class UseEntry(_Model):
    module: str = Field(description="a library module name (odometry) or a path (./lib/avoid.yaml)")
    as_: str | None = Field(None, alias="as", description="import under this name: alias.signal")
    params: dict[str, Expr] = Field(default_factory=dict)
    inputs: dict[str, Expr] = Field(default_factory=dict,
                                    description="bind the module's inputs to expressions of this spec: auto: motors_of_mine")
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
