"""Every limit Scarab sets on what it reads and computes, in one place.

Each bounds the time or the memory one input can cost, so that a spec, a plan, an
events file or a log that is too large is refused at once with the limit named, and a
signal that grows too large becomes a runtime error.  ``docs/limits.md`` lists them with
what happens at each; a test checks that the two agree.  This module imports nothing,
so every layer can use it.
"""
from __future__ import annotations

#: bytes of a spec together with every module it uses
SPEC_BYTES = 1_000_000
#: how deeply YAML mappings and lists nest in a spec
YAML_DEPTH = 64
#: YAML nodes in a spec, each use of an alias (``*name``) counting its whole value again
YAML_NODES = 100_000
#: signals, inputs, outputs, params and functions of a spec and its modules together
DEFINITIONS = 10_000
#: how deeply ``use:`` chains of modules nest
MODULE_DEPTH = 32
#: how deeply an expression nests (operators, calls, brackets, if, let, lambda); a
#: record or list written in YAML counts its levels too
EXPR_DEPTH = 64
#: tokens in the expressions of a spec and its modules (names, numbers, operators...)
TOKENS = 200_000

#: digits of an Int (|n| < 10^4000), written or computed
INT_DIGITS = 4_000
#: items of a list, characters of a string, built at run time
ITEMS = 1_000_000
#: list items the built-in functions and ``++`` may go through in one tick
TICK_WORK = 10_000_000

#: bytes of an events file or a log (they are read whole before the run starts)
EVENTS_BYTES = 256_000_000
#: bytes of one line of an events file or a log (a log's first line holds the plan)
LINE_BYTES = 64_000_000
#: bytes of a plan file
PLAN_BYTES = 64_000_000
#: how deeply a JSON value nests in an events file, a log or a plan
JSON_DEPTH = 256
