"""Pass 7: infer the type of every expression and signal, Elm-style.

No annotations are needed: integer literals are ``number`` until used, records are
structural, functions under ``functions:`` are generalised (``\\x -> x`` works on any
type).  A mismatch is reported at the expression that caused it, with both types and,
when Int meets Float, the conversion to write.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..dsl import ast as A
from ..dsl import types as T
from ..runtime.builtins import BY_NAME, CONSTANTS
from .diagnostics import Diagnostic, SpecError, did_you_mean
from .link import Linked
from .resolve import span_of
from ..robots.constants import CONSTANTS as ROBOT_CONSTANTS
from ..robots.host import HOST_INPUTS
from .robot import ROBOT_INPUTS


@dataclass
class Typed:
    nodes: dict[str, T.Type] = field(default_factory=dict)
    params: dict[str, T.Type] = field(default_factory=dict)
    funcs: dict[str, T.Scheme] = field(default_factory=dict)
    literals: list[A.Lit] = field(default_factory=list)


def _fits_float(n: int) -> bool:
    try:
        float(n)
    except OverflowError:
        return False
    return True


class _Abort(Exception):
    """Stop checking one definition after its first error (the rest would be noise)."""


def _conversion_hint(a: T.Type, b: T.Type) -> str | None:
    pa, pb = T.prune(a), T.prune(b)
    names = {getattr(pa, "name", None), getattr(pb, "name", None)}
    if names == {"Int", "Float"}:
        return "Int and Float do not mix: convert with float(n), or round/floor/truncate(x)"
    if names == {"List", "Tuple"}:
        return "a value indexed with [i] before its type is known is taken as a list; unpack tuples with a pattern: \\(x, y, a) -> ..."
    if "Tag" in names and "String" in names:
        return "tags (Edge) and strings (\"Edge\") are different types"
    return None


def _mismatch_hint(exc: T.UnifyError, a: T.Type, b: T.Type) -> str | None:
    """The field probably meant when one record lacks a field, else what converts a into b."""
    if exc.field is not None:
        guess = did_you_mean(exc.field, exc.fields)
        if guess is not None:
            return guess
    return _conversion_hint(a, b)


class Inferer:
    def __init__(self, linked: Linked):
        self.linked = linked
        self.t = Typed()
        self.errors: list[Diagnostic] = []
        self.level = 0
        self.locals: dict[str, T.Type] = {}

    # ---- helpers ------------------------------------------------------------
    def fresh(self, kind=None) -> T.TVar:
        return T.TVar(kind=kind, level=self.level)

    def fail(self, node: A.Node, message: str, hint: str | None = None) -> None:
        self.errors.append(Diagnostic("error", message, span_of(node), hint))
        raise _Abort()

    def expect(self, node: A.Node, actual: T.Type, expected: T.Type, what: str) -> None:
        try:
            T.unify(actual, expected)
        except T.UnifyError as exc:
            a, e = T.show_pair(actual, expected)
            detail = f" ({exc.detail})" if exc.detail and exc.detail not in (a, e) else ""
            self.fail(node, f"type mismatch: {what} must be {e}, but it is {a}{detail}",
                      _mismatch_hint(exc, actual, expected))

    def same(self, node: A.Node, first: T.Type, other: T.Type, what: str) -> None:
        try:
            T.unify(other, first)
        except T.UnifyError as exc:
            a, e = T.show_pair(other, first)
            detail = f" ({exc.detail})" if exc.detail and exc.detail not in (a, e) else ""
            self.fail(node, f"type mismatch: {what}: {e} and {a}{detail}", _mismatch_hint(exc, other, first))

    def _relevel(self, t: T.Type) -> T.Type:
        t = T.prune(t)
        if isinstance(t, T.TVar):
            t.level = self.level
        elif isinstance(t, T.TCon):
            for a in t.args:
                self._relevel(a)
        elif isinstance(t, T.TRecord):
            for a in t.fields.values():
                self._relevel(a)
            if t.row is not None:
                self._relevel(t.row)
        return t

    # ---- expressions --------------------------------------------------------
    def infer(self, n: A.Node) -> T.Type:
        t = self._infer(n)
        n.type = t
        return t

    def _infer(self, n: A.Node) -> T.Type:
        if isinstance(n, A.Lit):
            if isinstance(n.value, bool):
                return T.BOOL
            if isinstance(n.value, int):
                self.t.literals.append(n)
                return self.fresh(T.NUMBER)
            if isinstance(n.value, float):
                return T.FLOAT
            return T.STRING
        if isinstance(n, A.Tag):
            if n.name == "Just":
                self.fail(n, "'Just' needs a value: Just(x)")
            return T.TAG
        if isinstance(n, A.NothingLit):
            return T.Maybe(self.fresh())
        if isinstance(n, A.Name):
            return self.name(n)
        if isinstance(n, A.Call):
            return self.call(n)
        if isinstance(n, A.Field):
            return self.field(n)
        if isinstance(n, A.Index):
            return self.index(n)
        if isinstance(n, A.Slice):
            obj = self.infer(n.obj)
            for b in (n.lo, n.hi):
                if b is not None:
                    self.expect(b, self.infer(b), T.INT, "a slice bound")
            elem = self.fresh()
            if isinstance(T.prune(obj), T.TCon) and T.prune(obj).name == "String":
                return T.STRING
            self.expect(n.obj, obj, T.List(elem), "what is sliced")
            return obj
        if isinstance(n, A.If):
            self.expect(n.cond, self.infer(n.cond), T.BOOL, "the condition of 'if'")
            a = self.infer(n.then)
            self.same(n.other, a, self.infer(n.other), "both branches of 'if' must have one type")
            return a
        if isinstance(n, A.Let):
            for pat, e in n.bindings:
                self.bind(pat, self.infer(e))
            return self.infer(n.body)
        if isinstance(n, A.Lambda):
            params = []
            for p in n.params:
                pt = self.fresh()
                self.bind(p, pt)
                params.append(pt)
            return T.Fun(params, self.infer(n.body))
        if isinstance(n, A.BinOp):
            return self.binop(n)
        if isinstance(n, A.UnOp):
            t = self.infer(n.operand)
            if n.op == "not":
                self.expect(n.operand, t, T.BOOL, "the operand of 'not'")
                return T.BOOL
            self.expect(n.operand, t, self.fresh(T.NUMBER), "the operand of '-'")
            return t
        if isinstance(n, A.Record):
            return T.TRecord({k: self.infer(v) for k, v in n.fields})
        if isinstance(n, A.Update):
            base = self.infer(n.base)
            fields = {k: self.infer(v) for k, v in n.fields}
            known, row = T.record_fields(base)
            for k, v in n.fields:
                if row is None and isinstance(T.prune(base), T.TRecord) and k not in known:
                    self.fail(v, f"the record has no field '{k}' to update",
                              "fields: " + ", ".join(sorted(known)) if known else None)
            self.expect(n.base, base, T.TRecord(fields, self.fresh()), "the record being updated")
            return base
        if isinstance(n, A.TupleExpr):
            return T.Tuple(*(self.infer(i) for i in n.items))
        if isinstance(n, A.ListExpr):
            elem = self.fresh()
            for item in n.items:
                self.same(item, elem, self.infer(item), "every item of a list must have one type")
            return T.List(elem)
        raise TypeError(f"cannot type {n!r}")

    def bind(self, p: A.Node, t: T.Type) -> None:
        if isinstance(p, A.PName):
            self.locals[p.var] = t
        elif isinstance(p, A.PTuple):
            items = [self.fresh() for _ in p.items]
            self.expect(p, t, T.Tuple(*items), f"a value unpacked into {len(items)} names")
            for sub, it in zip(p.items, items):
                self.bind(sub, it)

    def name(self, n: A.Name) -> T.Type:
        kind, target = n.ref
        if kind == "local":
            return self.locals[target]
        if kind in ("node", "self"):
            return self.t.nodes[target]
        if kind == "param":
            if target not in self.t.params:
                raise _Abort()
            return self.t.params[target]
        if kind == "func":
            if target not in self.t.funcs:
                raise _Abort()  # the function itself failed to type; that error is reported
            return self._relevel(T.instantiate(self.t.funcs[target], self.level))
        if kind == "const":
            return CONSTANTS[target][1]
        if kind == "rconst":
            return T.parse_type(ROBOT_CONSTANTS[target[1]].type)
        if kind == "builtin":
            forms = BY_NAME[target]
            if len(forms) != 1:
                self.fail(n, f"'{target}' has several forms ({' and '.join(str(k) + ' arguments' for k in sorted(forms))}) and cannot be passed as a value",
                          f"wrap it in a lambda, e.g. \\x, y -> {target}(x, y)")
            return self._relevel(next(iter(forms.values())).make())
        raise TypeError(n.ref)

    def call(self, n: A.Call) -> T.Type:
        if isinstance(n.fn, A.Tag):  # Just(x)
            if len(n.args) != 1:
                self.fail(n, f"Just takes one value, not {len(n.args)}")
            return T.Maybe(self.infer(n.args[0]))
        fn = n.fn
        label = fn.id if isinstance(fn, A.Name) else "the function"
        if isinstance(fn, A.Name) and fn.ref[0] == "builtin":
            forms = BY_NAME[fn.ref[1]]
            b = forms.get(len(n.args))
            if b is None:
                counts = " or ".join(str(k) for k in sorted(forms))
                self.fail(n, f"{fn.id} takes {counts} argument{'s' if sorted(forms)[-1] != 1 else ''}, not {len(n.args)}")
            ft = self._relevel(b.make())
            fn.type = ft
        else:
            ft = self.infer(fn)
        pf = T.prune(ft)
        if isinstance(pf, T.TCon) and pf.name == "Fun":
            params = list(pf.args[:-1])
            if len(params) != len(n.args):
                self.fail(n, f"{label} takes {len(params)} argument{'s' if len(params) != 1 else ''}, not {len(n.args)}")
            for i, (arg, pt) in enumerate(zip(n.args, params), 1):
                self.expect(arg, self.infer(arg), pt, f"argument {i} of {label}")
            return pf.args[-1]
        if isinstance(pf, T.TVar):
            args = [self.infer(a) for a in n.args]
            ret = self.fresh()
            self.expect(fn, ft, T.Fun(args, ret), f"{label}")
            return ret
        self.fail(fn, f"{label} is a {T.show(ft)}, not a function")

    def field(self, n: A.Field) -> T.Type:
        obj = self.infer(n.obj)
        fields, row = T.record_fields(obj)
        if n.name in fields:
            return fields[n.name]
        p = T.prune(obj)
        if isinstance(p, T.TRecord) and row is None:
            self.fail(n, f"this record has no field '{n.name}'",
                      did_you_mean(n.name, fields) or ("its fields: " + ", ".join(sorted(fields)) if fields else None))
        if isinstance(p, (T.TRecord, T.TVar)):
            ft = self.fresh()
            self.expect(n.obj, obj, T.TRecord({n.name: ft}, self.fresh()), f"a value with a field '{n.name}'")
            return ft
        hint = "tuples are indexed: p[0]" if isinstance(p, T.TCon) and p.name == "Tuple" else None
        self.fail(n, f"'.{n.name}' needs a record, but this is {T.show(obj)}", hint)

    def index(self, n: A.Index) -> T.Type:
        obj = self.infer(n.obj)
        p = T.prune(obj)
        if isinstance(p, T.TCon) and p.name == "Tuple":
            idx = n.index
            neg = isinstance(idx, A.UnOp) and idx.op == "-" and isinstance(idx.operand, A.Lit)
            lit = idx.operand if neg else idx
            if not (isinstance(lit, A.Lit) and isinstance(lit.value, int) and not isinstance(lit.value, bool)):
                self.fail(n.index, "a tuple can only be indexed by a number written out, like p[0]")
            k = -lit.value if neg else lit.value
            if not -len(p.args) <= k < len(p.args):
                self.fail(n.index, f"index {k} is out of range for a tuple of {len(p.args)}")
            self.infer(n.index)
            T.unify(n.index.type, T.INT)
            return p.args[k]
        self.expect(n.index, self.infer(n.index), T.INT, "an index")
        elem = self.fresh()
        self.expect(n.obj, obj, T.List(elem), "what is indexed")
        return elem

    def binop(self, n: A.BinOp) -> T.Type:
        op = n.op
        left = self.infer(n.left)
        right = self.infer(n.right)
        if op in ("and", "or"):
            self.expect(n.left, left, T.BOOL, f"the left side of '{op}'")
            self.expect(n.right, right, T.BOOL, f"the right side of '{op}'")
            return T.BOOL
        if op == "/":
            for side, t, word in ((n.left, left, "left"), (n.right, right, "right")):
                try:
                    T.unify(t, T.FLOAT)
                except T.UnifyError:
                    self.fail(side, f"type mismatch: '/' divides Floats, but its {word} side is {T.show(t)}",
                              "for Ints use '//' (whole division), or convert with float(n)")
            return T.FLOAT
        if op == "//":
            self.expect(n.left, left, T.INT, "the left side of '//'")
            self.expect(n.right, right, T.INT, "the right side of '//'")
            return T.INT
        kind = {"+": T.NUMBER, "-": T.NUMBER, "*": T.NUMBER, "%": T.NUMBER, "^": T.NUMBER,
                "++": T.APPENDABLE, "<": T.COMPARABLE, "<=": T.COMPARABLE, ">": T.COMPARABLE,
                ">=": T.COMPARABLE, "==": None, "!=": None}[op]
        self.same(n, left, right, f"both sides of '{op}' must have one type")
        if kind is not None:
            word = T.KIND_NAMES[kind]
            lp = T.prune(left)
            if not (op == "++" and isinstance(lp, T.TCon) and lp.name == "List"):
                try:
                    T.unify(left, self.fresh(kind))
                except T.UnifyError:
                    works = {"number": "numbers (Int or Float)", "comparable": "numbers, strings and tags",
                             "appendable": "strings and lists"}[word]
                    self.fail(n, f"type mismatch: '{op}' works on {works}, but these are {T.show(left)}")
        if op in ("==", "!=", "<", "<=", ">", ">="):
            return T.BOOL
        return left

    # ---- definitions --------------------------------------------------------
    def run(self, order: list[str], pf_order: list[str]) -> Typed:
        L = self.linked
        for key in pf_order:  # params and functions, each after what it uses
            kind, gid = key.split(":", 1)
            if kind == "param":
                self.guard(lambda gid=gid: self.t.params.__setitem__(gid, self.infer(L.params[gid].expr)), key)
                continue

            def one(gid=gid):
                self.level = 1
                try:
                    t = self.infer(L.functions[gid].expr)
                finally:
                    self.level = 0
                self.t.funcs[gid] = T.generalize(t, 0)
            self.guard(one, key)
        for gid, info in L.nodes.items():
            self.t.nodes[gid] = info.form.initial_type(self, gid, info)
        for gid in order:
            self.guard(lambda gid=gid: self.node(gid), gid)
        for gid in order:
            T.resolve_defaults(self.t.nodes[gid])
            p = T.prune(self.t.nodes[gid])
            if isinstance(p, T.TCon) and p.name == "Fun":
                info = L.nodes[gid]
                self.errors.append(Diagnostic("error", f"signal '{gid}' holds a function ({T.show(p)}); signals hold values",
                                              info.span, "call the function here, or move it under 'functions:'"))
        for lit in self.t.literals:
            T.resolve_defaults(lit.type)
            if isinstance(T.prune(lit.type), T.TCon) and T.prune(lit.type).name == "Float" and not _fits_float(lit.value):
                self.errors.append(Diagnostic("error", "this number is too large for a Float (the largest is about 1.8e308)",
                                              span_of(lit)))
        if self.errors:
            raise SpecError(self.errors, L.sources)
        return self.t

    def guard(self, fn, what: str) -> None:
        try:
            fn()
        except _Abort:
            pass

    def declared(self, gid: str) -> T.Type:
        info = self.linked.nodes[gid]
        if info.robot_input is not None:
            return T.parse_type(ROBOT_INPUTS[info.robot_input][0])
        if info.host_input is not None:
            return T.parse_type(HOST_INPUTS[info.host_input].type)
        inp = info.input
        try:
            t = T.parse_type(inp.type_text)
        except Exception as exc:  # ParseError or ValueError, both with a message
            msg = getattr(exc, "message", None) or str(exc)
            self.errors.append(Diagnostic("error", f"bad type for input '{gid}': {msg}", inp.type_span,
                                          "types: Int, Float, Bool, String, Tag, List a, Maybe a, (a, b), {x: a}"))
            return self.fresh()
        if inp.init is not None:
            self.guard(lambda: self.expect(inp.init, self.infer(inp.init), t, f"the init of input '{gid}'"), gid)
        return t

    def node(self, gid: str) -> None:
        info = self.linked.nodes[gid]
        info.form.infer(self, gid, info, self.t.nodes[gid])

    # ---- what the forms' type rules use ---------------------------------------
    def type_of(self, gid: str) -> T.Type:
        """The type of node ``gid`` (being inferred)."""
        return self.t.nodes[gid]

    def over_types(self, gid: str) -> list[T.Type]:
        """The types of the signals node ``gid`` is over (its triggers), in the order written."""
        return [self.t.nodes[g] for g, _ in self.deps[gid].triggers]

    def fail_at(self, span, message: str, hint: str | None = None) -> None:
        """Report an error at ``span`` and stop checking this definition."""
        self.errors.append(Diagnostic("error", message, span, hint))
        raise _Abort()

    def output(self, info, me: T.Type) -> None:
        """A robot output has the type the robot takes."""
        name = info.output.rsplit(".", 1)[-1]
        e = info.sig.exprs["expr"]
        if name == "motors" and (info.output == "motors" or "." in info.output):
            self.expect(e, me, T.TRecord({"left": self.fresh(T.NUMBER), "right": self.fresh(T.NUMBER)}),
                        "'motors' (wheel speeds)")
        elif name == "leds" and (info.output == "leds" or "." in info.output):
            self.expect(e, me, T.Tuple(T.BOOL, T.BOOL), "'leds' (LED 0 and LED 1)")


def infer(linked: Linked, deps, order: list[str], pf_order: list[str]) -> Typed:
    """Type every definition in dependency order (``pf_order``: params and functions, as
    ``param:name`` and ``func:name``); raise SpecError on the first error of each."""
    inf = Inferer(linked)
    inf.deps = deps
    return inf.run(order, pf_order)
