"""The Scarab compiler: spec files in, checked plans out.

One pass per module: ``loader`` (YAML with positions) -> ``schema``/``frontend``
(pydantic, parse expressions) -> ``link`` (modules) -> ``resolve`` (names) ->
``graph`` (networkx, cycles, order) -> ``infer`` (types) -> ``lint`` -> ``plan``.
"""
from __future__ import annotations

from .api import Plan, compile_file, compile_text, lint_file
from .diagnostics import Diagnostic, SpecError

__all__ = ["Plan", "compile_file", "compile_text", "lint_file", "Diagnostic", "SpecError"]
