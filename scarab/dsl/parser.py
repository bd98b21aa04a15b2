"""Parse expression text (and type text) into the AST, with positions.

Errors come out as :class:`ParseError` with a position relative to the text and a
message in words ("expected an expression after '+'"), never lark's internals.
"""
from __future__ import annotations

import math
import re
from functools import lru_cache
from importlib import resources

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from . import ast as A
from .. import limits
from ..errors import ScarabError

KEYWORDS = {"if", "then", "else", "let", "in", "and", "or", "not", "True", "False", "Nothing"}

_TERMINAL_WORDS = {
    "NAME": "a name", "TAG": "a tag", "INT": "a number", "FLOAT": "a number", "STRING": "a string",
    "LPAR": "'('", "RPAR": "')'", "LSQB": "'['", "RSQB": "']'", "LBRACE": "'{'", "RBRACE": "'}'",
    "COMMA": "','", "COLON": "':'", "DOT": "'.'", "EQUAL": "'='", "VBAR": "'|'", "SEMICOLON": "';'",
    "CMP": "a comparison", "ADDOP": "'+' or '-'", "MULOP": "'*' or '/'", "CIRCUMFLEX": "'^'",
    "MINUS": "'-'", "BACKSLASH": "'\\'", "ARROW": "'->'", "__ANON_0": "'->'",
    "IF": "'if'", "THEN": "'then'", "ELSE": "'else'", "LET": "'let'", "IN": "'in'",
    "AND": "'and'", "OR": "'or'", "NOT": "'not'", "TRUE": "'True'", "FALSE": "'False'",
    "NOTHING": "'Nothing'", "_": "'_'", "UNDERSCORE": "'_'", "$END": "the end",
}


class ParseError(ScarabError):
    """A syntax error at (line, col) of the parsed text (``syntax`` False: a limit passed there)."""

    def __init__(self, message: str, line: int, col: int, hint: str | None = None, syntax: bool = True):
        super().__init__(message)
        self.message, self.line, self.col, self.hint, self.syntax = message, line, col, hint, syntax


@lru_cache(maxsize=1)
def _parser() -> Lark:
    text = resources.files(__package__).joinpath("grammar.lark").read_text()
    # cache=True keeps the built LALR tables in the temp directory (keyed by grammar and
    # lark version): building them is most of `scarab check`'s start-up otherwise
    return Lark(text, parser="lalr", start=["start", "type_start"], propagate_positions=True,
                maybe_placeholders=True, cache=True)


def _pos(meta) -> dict:
    if getattr(meta, "empty", True):
        return {}
    return {"line": meta.line, "col": meta.column, "end_line": meta.end_line, "end_col": meta.end_column}


def _tokpos(tok: Token) -> dict:
    return {"line": tok.line, "col": tok.column, "end_line": tok.end_line, "end_col": tok.end_column}


_ESCAPES = {'"': '"', "\\": "\\", "n": "\n", "t": "\t", "r": "\r"}
_ESCAPE = re.compile(r"\\(u[0-9A-Fa-f]{4}|.)")
ESCAPES_HINT = 'a string\'s escapes are \\" \\\\ \\n \\t \\r and \\uXXXX'


def _unescape(tok: Token) -> str:
    """The text of a string literal; a ParseError at an escape it does not know."""
    def one(m: re.Match) -> str:
        e = m.group(1)
        if e in _ESCAPES:
            return _ESCAPES[e]
        if len(e) == 5 and not 0xD800 <= int(e[1:], 16) <= 0xDFFF:
            return chr(int(e[1:], 16))
        raise ParseError(f"unknown escape '\\{e}' in a string", tok.line, tok.column + 1 + m.start(),
                         ESCAPES_HINT)
    return _ESCAPE.sub(one, str(tok)[1:-1])


@v_args(meta=True)
class _ToAst(Transformer):
    def int_lit(self, meta, c):
        digits = str(c[0]).lstrip("0")
        if len(digits) > limits.INT_DIGITS:
            raise ParseError(f"an Int has at most {limits.INT_DIGITS:,} digits; this one has {len(digits):,}",
                             c[0].line, c[0].column, "docs/limits.md lists Scarab's limits", syntax=False)
        return A.Lit(int(digits or "0"), **_tokpos(c[0]))

    def float_lit(self, meta, c):
        v = float(c[0])
        if not math.isfinite(v):
            raise ParseError("this number is too large for a Float (the largest is about 1.8e308)",
                             c[0].line, c[0].column, syntax=False)
        return A.Lit(v, **_tokpos(c[0]))

    def str_lit(self, meta, c):
        return A.Lit(_unescape(c[0]), **_tokpos(c[0]))

    def true_lit(self, meta, c):
        return A.Lit(True, **_pos(meta))

    def false_lit(self, meta, c):
        return A.Lit(False, **_pos(meta))

    def nothing(self, meta, c):
        return A.NothingLit(**_pos(meta))

    def tag(self, meta, c):
        return A.Tag(str(c[0]), **_tokpos(c[0]))

    def name(self, meta, c):
        if str(c[0]) in KEYWORDS:
            raise ParseError(f"'{c[0]}' is a keyword and cannot be used here", c[0].line, c[0].column)
        return A.Name(str(c[0]), **_tokpos(c[0]))

    def pname(self, meta, c):
        if str(c[0]) in KEYWORDS:
            raise ParseError(f"'{c[0]}' is a keyword and cannot be used as a name", c[0].line, c[0].column)
        return A.PName(str(c[0]), **_tokpos(c[0]))

    def pwild(self, meta, c):
        return A.PWild(**_pos(meta))

    def ptuple(self, meta, c):
        return A.PTuple(list(c), **_pos(meta))

    def lambda_(self, meta, c):
        return A.Lambda(list(c[:-1]), c[-1], **_pos(meta))

    def ifexpr(self, meta, c):
        return A.If(c[0], c[1], c[2], **_pos(meta))

    def binding(self, meta, c):
        return (c[0], c[1])

    def letexpr(self, meta, c):
        return A.Let(list(c[:-1]), c[-1], **_pos(meta))

    def or_op(self, meta, c):
        return A.BinOp("or", c[0], c[1], **_pos(meta))

    def and_op(self, meta, c):
        return A.BinOp("and", c[0], c[1], **_pos(meta))

    def not_op(self, meta, c):
        return A.UnOp("not", c[0], **_pos(meta))

    def compare(self, meta, c):
        return A.BinOp(str(c[1]), c[0], c[2], **_pos(meta))

    def binop(self, meta, c):
        return A.BinOp(str(c[1]), c[0], c[2], **_pos(meta))

    def neg(self, meta, c):
        return A.UnOp("-", c[0], **_pos(meta))

    def pow_op(self, meta, c):
        return A.BinOp("^", c[0], c[1], **_pos(meta))

    def field(self, meta, c):
        return A.Field(c[0], str(c[1]), **_pos(meta))

    def index(self, meta, c):
        return A.Index(c[0], c[1], **_pos(meta))

    def slice(self, meta, c):
        return A.Slice(c[0], c[1], c[2], **_pos(meta))

    def call(self, meta, c):
        args = [a for a in c[1:] if a is not None]
        return A.Call(c[0], args, **_pos(meta))

    def tuple(self, meta, c):
        return A.TupleExpr(list(c), **_pos(meta))

    def list(self, meta, c):
        return A.ListExpr([x for x in c if x is not None], **_pos(meta))

    def field_def(self, meta, c):
        return (str(c[0]), c[1])

    def _fields(self, defs, kind):
        seen = set()
        for name, value in defs:
            if name in seen:
                raise ParseError(f"field '{name}' appears twice in this {kind}", value.line, value.col)
            seen.add(name)
        return list(defs)

    def record(self, meta, c):
        return A.Record(self._fields([x for x in c if x is not None], "record"), **_pos(meta))

    def update(self, meta, c):
        return A.Update(c[0], self._fields(c[1:], "record update"), **_pos(meta))

    # ---- types: returned as small tuples, turned into Type objects by dsl.types
    def tcon(self, meta, c):
        return ("con", str(c[0]), [], _pos(meta) or _tokpos(c[0]))

    def tapp(self, meta, c):
        return ("con", str(c[0]), list(c[1:]), _pos(meta))

    def ttuple(self, meta, c):
        return ("tuple", list(c), _pos(meta))

    def tfield(self, meta, c):
        return (str(c[0]), c[1])

    def trecord(self, meta, c):
        return ("record", list(c), _pos(meta))


# "lambda" is a Python keyword, so the rule's method has another name
setattr(_ToAst, "lambda", _ToAst.lambda_)


def _describe(expected) -> str:
    words = sorted({_TERMINAL_WORDS.get(e, f"'{e}'") for e in expected})
    if {"a name", "a number", "'('"} <= set(words):
        return "an expression"
    if len(words) > 6:
        words = words[:6] + ["..."]
    return " or ".join(words) if len(words) <= 2 else ", ".join(words[:-1]) + " or " + words[-1]


def _translate(exc: UnexpectedInput, text: str) -> ParseError:
    if isinstance(exc, UnexpectedCharacters):
        ch = text[exc.pos_in_stream] if exc.pos_in_stream < len(text) else "?"
        hint = None
        if ch == "'":
            hint = "strings use double quotes: \"like this\""
        elif ch in "&|!":
            hint = "use 'and', 'or' and 'not'"
        elif ch == "=":
            hint = "compare with '=='"
        return ParseError(f"unexpected character '{ch}'", exc.line, exc.column, hint)
    if isinstance(exc, UnexpectedEOF) or (isinstance(exc, UnexpectedToken) and exc.token.type == "$END"):
        lines = text.rstrip().splitlines() or [""]
        line, col = len(lines), len(lines[-1]) + 1
        expected = getattr(exc, "expected", None) or getattr(exc, "accepts", None) or []
        return ParseError(f"the expression ends too early; expected {_describe(expected)}", line, col)
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        what = f"'{tok}'"
        hint = None
        if tok.type == "CMP" and str(tok) in ("==", "!="):
            hint = "comparisons do not chain; combine them with 'and'"
        elif str(tok) == "=":
            hint = "compare with '=='; 'let x = ... in ...' binds a name"
        return ParseError(f"unexpected {what}; expected {_describe(exc.accepts or exc.expected)}",
                          tok.line, tok.column, hint)
    return ParseError(str(exc), getattr(exc, "line", 1), getattr(exc, "column", 1))


_NO_LEVEL = frozenset({"binding", "field_def"})  # parts of their parent: no level of their own
_PATTERNS = frozenset({"pname", "pwild", "ptuple"})  # names being bound: no expression to nest


def _check_depth(tree: Tree, most: int) -> None:
    """Refuse a tree nesting deeper than ``most`` (let bindings, patterns and record fields add no level)."""
    stack = [(tree, 1, (1, 1))]
    while stack:
        t, depth, at = stack.pop()
        if not t.meta.empty:
            at = (t.meta.line, t.meta.column)
        if depth > most:
            raise ParseError(f"this expression nests more than {limits.EXPR_DEPTH} levels deep", *at,
                             "name parts of it as signals or functions; a long sum can be sum([a, b, ...])",
                             syntax=False)
        for c in reversed(t.children):  # the leftmost place past the limit is the one reported
            if isinstance(c, Tree) and c.data not in _PATTERNS:
                stack.append((c, depth if c.data in _NO_LEVEL else depth + 1, at))


def parse_expr(text: str, most: int = limits.EXPR_DEPTH) -> A.Node:
    """Parse one expression nesting at most ``most`` levels; raise ParseError with a position on failure."""
    if not text.strip():
        raise ParseError("empty expression", 1, 1, "write a value or an expression here")
    try:
        tree = _parser().parse(text, start="start")
        if isinstance(tree, Tree):
            _check_depth(tree, most)
        return _ToAst().transform(tree)
    except UnexpectedInput as exc:
        raise _translate(exc, text) from None
    except VisitError as exc:
        if isinstance(exc.orig_exc, ParseError):
            raise exc.orig_exc from None
        raise


def parse_type_text(text: str):
    """Parse a type (``List Int``, ``{x: Float}``) into nested tuples; see dsl.types."""
    try:
        tree = _parser().parse(text, start="type_start")
        return _ToAst().transform(tree)
    except UnexpectedInput as exc:
        raise _translate(exc, text) from None
