"""The expression AST: one class per grammar rule, each with its position.

Positions (``line``, ``col``, ``end_line``, ``end_col``) are relative to the expression's
own text; the compiler maps them to the spec file.  Passes annotate nodes in place:
the resolver sets ``Name.ref``, the type checker sets ``Expr.type``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(eq=False)
class Node:
    line: int = field(default=1, kw_only=True)
    col: int = field(default=1, kw_only=True)
    end_line: int = field(default=1, kw_only=True)
    end_col: int = field(default=1, kw_only=True)
    type: Any = field(default=None, kw_only=True, repr=False)
    file: str = field(default="", kw_only=True, repr=False)


# ---- patterns (lambda parameters, let bindings)
@dataclass(eq=False)
class PName(Node):
    name: str
    var: str = ""  # generated Python name, set by the resolver


@dataclass(eq=False)
class PWild(Node):
    pass


@dataclass(eq=False)
class PTuple(Node):
    items: list[Node]


# ---- expressions
@dataclass(eq=False)
class Lit(Node):
    value: Any  # int | float | bool | str


@dataclass(eq=False)
class Tag(Node):
    name: str


@dataclass(eq=False)
class NothingLit(Node):
    pass


@dataclass(eq=False)
class Name(Node):
    id: str
    ref: Any = None  # set by the resolver: see resolve.Ref


@dataclass(eq=False)
class Field(Node):
    obj: Node
    name: str


@dataclass(eq=False)
class Index(Node):
    obj: Node
    index: Node


@dataclass(eq=False)
class Slice(Node):
    obj: Node
    lo: Node | None
    hi: Node | None


@dataclass(eq=False)
class Call(Node):
    fn: Node
    args: list[Node]


@dataclass(eq=False)
class Lambda(Node):
    params: list[Node]
    body: Node


@dataclass(eq=False)
class If(Node):
    cond: Node
    then: Node
    other: Node


@dataclass(eq=False)
class Let(Node):
    bindings: list[tuple[Node, Node]]
    body: Node


@dataclass(eq=False)
class BinOp(Node):
    op: str  # + - * / // % ^ ++ == != < <= > >= and or
    left: Node
    right: Node


@dataclass(eq=False)
class UnOp(Node):
    op: str  # - not
    operand: Node


@dataclass(eq=False)
class Record(Node):
    fields: list[tuple[str, Node]]


@dataclass(eq=False)
class Update(Node):
    base: Node
    fields: list[tuple[str, Node]]


@dataclass(eq=False)
class TupleExpr(Node):
    items: list[Node]


@dataclass(eq=False)
class ListExpr(Node):
    items: list[Node]


def children(node: Node) -> list[Node]:
    """The direct sub-expressions of ``node`` (patterns excluded), in source order."""
    if isinstance(node, (Lit, Tag, NothingLit, Name, PName, PWild, PTuple)):
        return []
    if isinstance(node, Field):
        return [node.obj]
    if isinstance(node, Index):
        return [node.obj, node.index]
    if isinstance(node, Slice):
        return [n for n in (node.obj, node.lo, node.hi) if n is not None]
    if isinstance(node, Call):
        return [node.fn, *node.args]
    if isinstance(node, Lambda):
        return [node.body]
    if isinstance(node, If):
        return [node.cond, node.then, node.other]
    if isinstance(node, Let):
        return [e for _, e in node.bindings] + [node.body]
    if isinstance(node, BinOp):
        return [node.left, node.right]
    if isinstance(node, UnOp):
        return [node.operand]
    if isinstance(node, (Record,)):
        return [e for _, e in node.fields]
    if isinstance(node, Update):
        return [node.base] + [e for _, e in node.fields]
    if isinstance(node, (TupleExpr, ListExpr)):
        return list(node.items)
    raise TypeError(f"unknown node {node!r}")


def walk(node: Node):
    """Every expression node below and including ``node``, depth first."""
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(reversed(children(n)))
