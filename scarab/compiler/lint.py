"""Pass 8: warnings with codes, for specs that compile but are probably wrong."""
from __future__ import annotations

def run_lint(linked, deps, graph, ir, typed) -> list:
    return []
