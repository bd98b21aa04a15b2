"""Pass 4: load the modules a spec uses and lay every definition out in one namespace.

Each module instance gets a *scope* (its own names, its imports, the robot whose
sensors its bare names reach).  Definitions get global ids: ``leg`` in the root,
``avoid.leg`` for a module imported ``as: avoid``; a module imported without ``as``
shares the importer's names, and two definitions of one name are an error.
"""
from __future__ import annotations

import copy
import os
import re
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from .. import limits
from ..dsl import ast as A
from ..dsl.parser import ParseError, parse_expr
from ..forms import BOUND, FORMS, INPUT, OUTPUT, Form
from ..runtime.digest import text_digest
from .diagnostics import Diagnostic, SourceCache, Span, SpecError, did_you_mean
from .frontend import InputDef, ModuleDef, SignalDef, build_module
from .loader import load_yaml, read_spec
from .robot import ROBOT_INPUTS, ROBOT_OUTPUTS


class Scope:
    """Names visible inside one module instance."""

    def __init__(self, prefix: str, robot: str | None | bool, path: str):
        self.prefix = prefix  # "" or "alias." (nested: "a.b.")
        self.robot = robot  # None: the unnamed robot; "r1": that robot; False: bare robot names are not allowed
        self.path = path
        self.names: dict[str, tuple[str, Any]] = {}  # name -> (kind, target): node/param/func gid, ns Scope, robot name
        self.exports: dict[str, tuple[str, Any]] = {}


@dataclass
class NodeInfo:
    gid: str
    kind: str  # a key of scarab.forms.FORMS: input, lift, fold, ..., output
    scope: Scope
    span: Span
    sig: SignalDef | None = None
    input: InputDef | None = None
    robot_input: str | None = None  # "infrared" for robot inputs
    host_input: str | None = None  # "keys.wasd" for the host's inputs (scarab/robots/host.py)
    output: str | None = None  # output name (qualified for named robots)

    @property
    def bound(self) -> bool:
        """A module's input that its ``use:`` entry binds to an expression of the importer's."""
        return self.input is not None and self.sig is not None

    @property
    def form(self) -> Form:
        """The node's form: what the passes ask about its kind."""
        return FORMS[self.kind]


@dataclass
class ParamInfo:
    gid: str
    expr: A.Node
    scope: Scope
    span: Span
    overridden: bool = False


@dataclass
class FuncInfo:
    gid: str
    expr: A.Lambda
    scope: Scope
    span: Span


@dataclass
class Linked:
    root: ModuleDef
    root_scope: Scope
    sources: SourceCache
    nodes: dict[str, NodeInfo] = field(default_factory=dict)
    params: dict[str, ParamInfo] = field(default_factory=dict)
    functions: dict[str, FuncInfo] = field(default_factory=dict)
    robots: dict[str | None, str | None] = field(default_factory=dict)  # robot name -> profile
    modules: list[str] = field(default_factory=list)
    #: every file read (the spec and its modules) -> the SHA-256 of its text, for the plan cache
    digests: dict[str, str] = field(default_factory=dict)
    #: the robot constants read, as (robot, name); robot "" is the default robot
    constants: set[tuple[str, str]] = field(default_factory=set)

    def robot_input(self, robot: str | None, name: str, span: Span, scope: Scope) -> str:
        """The gid of a robot input, created the first time it is read."""
        gid = name if robot is None else f"{robot}.{name}"
        if gid not in self.nodes:
            self.nodes[gid] = NodeInfo(gid, INPUT.kind, scope, span, robot_input=name)
            self.robots.setdefault(robot, None)
        return gid

    def host_input(self, name: str, span: Span, scope: Scope) -> str | None:
        """The gid of a host input (``keys.wasd``: never robot-qualified), created the first time it is read.

        None when a module's signal already has that gid (a module imported ``as: keys``).
        """
        info = self.nodes.get(name)
        if info is None:
            self.nodes[name] = NodeInfo(name, INPUT.kind, scope, span, host_input=name)
        elif info.host_input != name:
            return None
        return name


def library_path(name: str) -> str | None:
    if not re.fullmatch(r"[a-z_][a-z0-9_]{0,63}", name):
        return None  # not a library module's name (and not a path to look at)
    p = resources.files("scarab.lib").joinpath(f"{name}.yaml")
    return str(p) if p.is_file() else None


def library_modules() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files("scarab.lib").iterdir() if p.name.endswith(".yaml"))


class Linker:
    def __init__(self, sources: SourceCache):
        self.sources = sources
        self.errors: list[Diagnostic] = []
        self.cache: dict[str, ModuleDef] = {}
        self.instances: dict[tuple, Scope] = {}
        self.populated: set[str] = set()  # modules with an instance already
        self.stack: list[str] = []  # the modules being populated, the root first
        self.use_spans: list[Span | None] = []  # where each of them is used by the one before
        self.defined = 0  # definitions and module uses so far (limits.DEFINITIONS)
        self.linked: Linked | None = None
        self.digests: dict[str, str] = {}
        self.read = 0  # bytes of spec text read so far (limits.SPEC_BYTES)
        self.tokens = 0  # tokens of expressions read so far (limits.TOKENS)

    def error(self, message: str, span: Span | None, hint: str | None = None) -> None:
        self.errors.append(Diagnostic("error", message, span, hint))

    def load(self, path: str) -> ModuleDef:
        if path not in self.cache:
            text = read_spec(path, limits.SPEC_BYTES - self.read, self.sources)
            self.read += len(text.encode("utf-8"))
            self.digests[path] = text_digest(text)
            mod = build_module(load_yaml(path, text, self.sources), self.sources, limits.TOKENS - self.tokens)
            self.tokens += mod.tokens
            self.cache[path] = mod
        return self.cache[path]

    def link(self, path: str, overrides: dict[str, str]) -> Linked:
        root = self.load(path)
        robot: str | None | bool = None if root.robots is None else False
        scope = Scope("", robot, path)
        self.linked = Linked(root, scope, self.sources, digests=self.digests)
        if root.robots is not None:
            for r, profile in root.robots.items():
                scope.names[r] = ("robot", r)
                self.linked.robots[r] = profile
        self.populate(root, scope, {}, {}, is_root=True)
        self.apply_overrides(overrides)
        if self.errors:
            raise SpecError(self.errors, self.sources)
        return self.linked

    def apply_overrides(self, overrides: dict[str, str]) -> None:
        for name, text in overrides.items():
            info = self.linked.params.get(name)
            where = f"<--param {name}>"
            if info is None:
                hint = did_you_mean(name, self.linked.params) or (
                    "this spec has params: " + ", ".join(sorted(self.linked.params)) if self.linked.params else "this spec has no params")
                self.error(f"--param {name}: no such param", None, hint)
                continue
            self.sources.add(where, text)
            try:
                node = parse_expr(text)
            except ParseError as exc:
                syntax = "syntax error: " if exc.syntax else ""
                self.error(f"--param {name}: {syntax}{exc.message}", Span(where, exc.line, exc.col), exc.hint)
                continue
            for n in A.walk(node):
                n.file = where
            info.expr, info.overridden = node, True
            info.scope = Scope("", False, where)  # an override is a constant: it sees no signals

    def resolve_module_path(self, module: str, importer: str, span: Span) -> str | None:
        if "/" in module or module.endswith((".yaml", ".yml")):
            p = os.path.normpath(os.path.join(os.path.dirname(importer), module))
            if os.path.isdir(p):
                self.error(f"module '{module}' is a directory, not a file ({p})", span,
                           "name the module's .yaml file")
                return None
            if not os.path.isfile(p):
                self.error(f"module file '{module}' not found (looked for {p})", span)
                return None
            return p
        p = library_path(module)
        if p is None:
            self.error(f"unknown library module '{module}'", span,
                       did_you_mean(module, library_modules()) or ("library modules: " + ", ".join(library_modules())))
        return p

    def count(self, span: Span) -> None:
        """One more definition (or module instance); past ``limits.DEFINITIONS``, stop linking."""
        self.defined += 1
        if self.defined > limits.DEFINITIONS:
            self.error(f"a spec and its modules may define at most {limits.DEFINITIONS:,} signals, inputs, outputs, "
                       "params and functions (each use of a module counts one more)", span,
                       "docs/limits.md lists Scarab's limits")
            raise SpecError(self.errors, self.sources)

    def cycle(self, path: str, span: Span) -> None:
        """Report the modules from ``path`` to the use at ``span`` that uses it again."""
        i = self.stack.index(path)
        mods = self.stack[i:]
        uses = self.use_spans[i + 1:] + [span]  # uses[k]: where mods[k] uses the next one
        k = min(range(len(mods)), key=lambda j: os.path.basename(mods[j]))  # a stable start
        mods, uses = mods[k:] + mods[:k], uses[k:] + uses[:k]
        names = [os.path.basename(m) for m in mods]
        notes = [f"'{a}' uses '{b}' at {u}" for a, b, u in zip(names, names[1:] + names[:1], uses)]
        self.errors.append(Diagnostic("error", "modules use each other in a cycle: " + " -> ".join(names + names[:1]),
                                      uses[0], "move what they share into a module of its own that both use",
                                      notes=notes))

    def define(self, scope: Scope, name: str, kind: str, gid: str, span: Span) -> bool:
        self.count(span)
        old = scope.names.get(name)
        if old is not None and old != (kind, gid):
            self.error(f"'{name}' is defined twice", span, "rename one of them, or import the module with 'as:'")
            return False
        scope.names[name] = (kind, gid)
        return True

    def populate(self, mod: ModuleDef, scope: Scope, param_overrides: dict[str, tuple[A.Node, Scope]],
                 bindings: dict[str, tuple[A.Node, Scope]], is_root: bool, span: Span | None = None) -> None:
        linked = self.linked
        self.stack.append(mod.path)
        self.use_spans.append(span)
        if mod.path not in linked.modules:
            linked.modules.append(mod.path)
        for use in mod.uses:
            path = self.resolve_module_path(use.module, mod.path, use.span)
            if path is None:
                continue
            if path in self.stack:
                self.cycle(path, use.span)
                continue
            if len(self.stack) >= limits.MODULE_DEPTH:
                self.error(f"modules use modules more than {limits.MODULE_DEPTH} levels deep", use.span,
                           "docs/limits.md lists Scarab's limits")
                continue
            self.count(use.span)
            sub = self.load(path)
            if sub.outputs:
                first = next(iter(sub.outputs.values()))
                self.error(f"module '{use.module}' declares outputs; modules export signals only", first.span,
                           "turn the output into a signal and set the output in the spec that uses the module")
                continue
            robot = scope.robot
            if use.robot is not None:
                if linked.root.robots is None or use.robot not in linked.root.robots:
                    self.error(f"unknown robot '{use.robot}'", use.span,
                               did_you_mean(use.robot, linked.root.robots or {}) or "declare it under 'robots:'")
                robot = use.robot
            prefix = scope.prefix + (use.alias + "." if use.alias else "")
            overrides = {k: (v, scope) for k, v in use.params.items()}
            for k, v in use.params.items():
                if k not in sub.params:
                    self.error(f"module '{use.module}' has no param '{k}'", Span(v.file, v.line, v.col),
                               did_you_mean(k, sub.params) or ("its params: " + ", ".join(sorted(sub.params)) if sub.params else "it has no params"))
            bound = {k: (v, scope) for k, v in use.inputs.items()}
            for k, v in use.inputs.items():
                if k not in sub.inputs:
                    self.error(f"module '{use.module}' has no input '{k}'", Span(v.file, v.line, v.col),
                               did_you_mean(k, sub.inputs) or ("its inputs: " + ", ".join(sorted(sub.inputs)) if sub.inputs else "it has no inputs"))
            given = sorted(use.params.items()) + sorted(use.inputs.items())
            key = (path, prefix, robot, tuple(sorted(use.params)) + tuple(sorted(use.inputs)),
                   tuple(id(v) for _, v in given))
            sub_scope = self.instances.get(key)
            if sub_scope is None and not use.params and not use.inputs:
                sub_scope = next((s for k, s in self.instances.items() if k[:3] == key[:3] and not k[3]), None)
            if sub_scope is None:
                sub_scope = Scope(prefix, robot, path)
                self.instances[key] = sub_scope
                # resolve rewrites expressions in place: each instance after the first gets its own copy
                instance = copy.deepcopy(sub) if path in self.populated else sub
                self.populated.add(path)
                self.populate(instance, sub_scope, overrides, bound, is_root=False, span=use.span)
            if use.alias:
                self.define(scope, use.alias, "ns", sub_scope, use.span)  # type: ignore[arg-type]
            else:
                for name, entry in sub_scope.exports.items():
                    old = scope.names.get(name)
                    if old is not None and old != entry:
                        self.error(f"'{name}' from module '{use.module}' clashes with another definition of '{name}'",
                                   use.span, f"import it with 'as:', e.g. {{module: {use.module}, as: {use.module.split('/')[-1].split('.')[0]}}}")
                    scope.names[name] = entry
        for name, (expr, span) in mod.params.items():
            gid = scope.prefix + name
            if self.define(scope, name, "param", gid, span):
                override = param_overrides.get(name)
                if override is not None:
                    linked.params[gid] = ParamInfo(gid, override[0], override[1], span, overridden=True)
                else:
                    linked.params[gid] = ParamInfo(gid, expr, scope, span)
                scope.exports[name] = ("param", gid)
        for name, (expr, span) in mod.functions.items():
            gid = scope.prefix + name
            if self.define(scope, name, "func", gid, span):
                linked.functions[gid] = FuncInfo(gid, expr, scope, span)
                scope.exports[name] = ("func", gid)
        for name, inp in mod.inputs.items():
            gid = scope.prefix + name
            if name in ROBOT_INPUTS and scope.robot is not False:
                self.error(f"input '{name}' has the name of a robot sensor", inp.span,
                           "rename it; robot sensors are available without declaring them")
                continue
            if self.define(scope, name, "node", gid, inp.span):
                if name in bindings:  # bound by the use: entry: a lift of its expression, in its scope
                    expr, importer = bindings[name]
                    span = Span(expr.file, expr.line, expr.col, expr.end_line, expr.end_col)
                    sig = SignalDef(name, BOUND.kind, {"expr": expr}, {}, {}, span)
                    linked.nodes[gid] = NodeInfo(gid, BOUND.kind, importer, span, sig=sig, input=inp)
                else:
                    linked.nodes[gid] = NodeInfo(gid, INPUT.kind, scope, inp.span, input=inp)
                scope.exports[name] = ("node", gid)
        for name, sig in mod.signals.items():
            gid = scope.prefix + name
            if self.define(scope, name, "node", gid, sig.span):
                linked.nodes[gid] = NodeInfo(gid, sig.kind, scope, sig.span, sig=sig)
                scope.exports[name] = ("node", gid)
        if is_root:
            for name, sig in mod.outputs.items():
                self._output(name, sig, scope)
        self.stack.pop()
        self.use_spans.pop()

    def _output(self, name: str, sig: SignalDef, scope: Scope) -> None:
        linked = self.linked
        robots = linked.root.robots
        head, _, tail = name.partition(".")
        if tail:
            if robots is None or head not in robots:
                self.error(f"output '{name}' names an unknown robot '{head}'", sig.span,
                           did_you_mean(head, robots or {}) or "declare the robot under 'robots:'")
                return
            if tail not in ROBOT_OUTPUTS:
                self.error(f"robot output '{name}' is not one of: {', '.join(ROBOT_OUTPUTS)}", sig.span,
                           did_you_mean(tail, ROBOT_OUTPUTS))
                return
            linked.robots.setdefault(head, None)
        elif name in ROBOT_OUTPUTS:
            if robots is not None:
                self.error(f"this spec names its robots, so '{name}' must say which: e.g. '{next(iter(robots))}.{name}'", sig.span)
                return
            linked.robots.setdefault(None, None)
        self.count(sig.span)
        gid = "output:" + name
        linked.nodes[gid] = NodeInfo(gid, OUTPUT.kind, scope, sig.span, sig=sig, output=name)


def link(path: str, overrides: dict[str, str] | None = None, sources: SourceCache | None = None) -> Linked:
    """Load ``path`` and every module it uses; raise SpecError listing every problem."""
    linker = Linker(sources or SourceCache())
    return linker.link(path, overrides or {})
