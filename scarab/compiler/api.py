"""The compiler's entry points: compile a spec file (or text) into a Plan."""
from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from typing import Any

from .diagnostics import Diagnostic, SourceCache, SpecError
from .graph import build_graphs
from .infer import infer
from .link import link
from .plan import build_plan
from .resolve import resolve, span_of


@dataclass
class Plan:
    """A checked, compiled spec: JSON-able IR plus the warnings lint found."""

    ir: dict
    warnings: list[Diagnostic] = field(default_factory=list)
    sources: SourceCache | None = None
    graph: Any = None  # networkx DiGraph of signal dependencies (for `scarab graph`)
    #: every file the compiler read (the spec, then its modules) -> the SHA-256 of its text
    digests: dict[str, str] = field(default_factory=dict)

    @property
    def files(self) -> list[str]:
        """The spec and every module file it uses, as read ("scarab run --watch" watches them)."""
        return self.sources.files() if self.sources is not None else []

    def to_json(self) -> str:
        """The plan as canonical JSON: the same spec always gives the same bytes."""
        return json.dumps(self.ir, sort_keys=True, separators=(",", ":"), ensure_ascii=True)

    def instantiate(self, on_fault=None):
        """A fresh runnable Program with its own state."""
        from ..runtime.program import Program

        return Program(self.ir, on_fault=on_fault)


def _display_path(path: str) -> str:
    rel = os.path.relpath(path)
    return rel if not rel.startswith("..") else path


def _compute_params(ir: dict, linked) -> None:
    """Params are constants: compute them now, so one that fails is an error of the spec."""
    from ..runtime.program import ParamError, compute_params

    try:
        compute_params(ir)
    except ParamError as exc:
        info = linked.params[exc.name]
        raise SpecError(Diagnostic("error", f"param '{exc.name}' cannot be computed: {exc.reason}",
                                   span_of(info.expr), "params are computed once, before the run starts"),
                        linked.sources) from None


def compile_file(path: str, params: dict[str, str] | None = None, lint: bool = True) -> Plan:
    """Compile the spec at ``path``; ``params`` overrides params with expression text.

    Raises:
        SpecError: with every diagnostic, rendered with source lines.
    """
    from .lint import run_lint

    path = _display_path(path)
    sources = SourceCache()
    linked = link(path, params, sources)
    deps = resolve(linked)
    graph, order, p_order, f_order, pf_order = build_graphs(linked, deps)
    typed = infer(linked, deps, order, pf_order)
    ir = build_plan(linked, deps, graph, order, p_order, f_order, typed, path)
    _compute_params(ir, linked)
    warnings = run_lint(linked, deps, graph, ir, typed) if lint else []
    return Plan(ir, warnings, sources, graph, dict(linked.digests))


def compile_text(text: str, name: str = "spec.yaml", params: dict[str, str] | None = None,
                 base_dir: str | None = None) -> Plan:
    """Compile spec text (tests, tools); ``name`` is used in messages.

    The text is compiled from a file named ``name`` in a temporary directory, removed
    afterwards (diagnostics keep their source lines); ``base_dir`` is where relative
    ``use:`` paths are looked for (by default, nowhere but the library).
    """
    with tempfile.TemporaryDirectory(prefix="scarab-", dir=base_dir) as d:
        path = os.path.join(d, name)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
        return compile_file(path, params)


def lint_file(path: str, params: dict[str, str] | None = None) -> Plan:
    return compile_file(path, params, lint=True)
