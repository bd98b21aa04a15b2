"""``outputs:``: expressions whose values leave the program (motors, leds, any named output)."""
from __future__ import annotations

from .base import Expr
from .lift import Lift


class Output(Lift):
    """An output: a lift whose value is handed to the sinks (and robots) when it fires."""

    kind = "output"
    graph_shape = ("house", "[[", "]]")
    graph_names_kind = False
    written = False  # written under ``outputs:``
    summary = "An output: an expression whose value leaves the program each time it fires."
    fields = (Expr("expr", triggers=True),)
    rule = None
    emits = True

    def infer(self, ctx, gid, info, me):
        super().infer(ctx, gid, info, me)
        ctx.output(info, me)  # a robot's outputs have the types the robot takes

    def plan(self, ctx, gid, info, node):
        super().plan(ctx, gid, info, node)
        node["output"] = info.output
        ctx.outputs[info.output] = node["id"]
        ctx.output(info, node)  # a robot's outputs are checked as the robot takes them


FORM = Output()
