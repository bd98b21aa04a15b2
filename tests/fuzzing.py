"""Scarab's own fuzzer: hostile mutants of real inputs, and what each must give.

Used by ``tests/test_fuzz.py`` (a few thousand mutants, fixed seeds) and by
``bench/fuzz_campaign.py`` (as many as asked).  Every input is a mutant of something
real: the shipped specs and the specs written in the tests, a recorded log, a compiled
plan, an events file.  The mutations are the ones a hostile user (or a damaged file)
makes: bytes that are not UTF-8, control characters, YAML tags and aliases, numbers
past every limit, deep nesting, lines cut, doubled, swapped or spliced from another file.

The oracle: Scarab answers with a plan that runs, or with its own error (``SpecError``
with every diagnostic located at file:line:col; ``EventsError`` or ``PlanError``
naming the file), within ``SECONDS``.  Anything else - another exception, a hang, a
diagnostic without a location - is a finding.
"""
from __future__ import annotations

import ast
import json
import os
import random
import re
import signal
import tempfile
import textwrap
from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable, Iterator

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SECONDS = 20  # a mutant that takes longer hangs

#: the characters and bytes a hostile user types
HOSTILE = ["\x00", "\x01", "\x0c", "\x1b", "\x7f", "\x85", "\u2028", "\ufeff", "\ufffe", "\t", "\r", "\\",
           '"', "'", "&", "*", "!", "|", ">", "-", "?", ":", "%", "@", "`", "#", "{", "}", "[", "]", "(",
           ")", ",", "=", "+", "^", "/", "\u00e9", "\U0001f600", " ", "\n"]
BAD_BYTES = [b"\xff", b"\xfe", b"\xc3", b"\x80", b"\xed\xa0\x80", b"\xef\xbb\xbf"]
NUMBERS = ["1" + "0" * 5000, "9" * 4001, "1e309", "1.0e+999", "-0.0", "0.0", "1" + "0" * 400 + ".0",
           "4" * 100, "0x1F", "1_000", "12:30:00", ".inf", ".nan", "-1", "0", "2 ^ 100000", "10 ^ 3999"]
WORDS = ["if", "then", "else", "let", "in", "and", "or", "not", "True", "Nothing", "Just", "_", "\\x ->",
         "fold", "merge", "keep_if", "init", "step", "every", "delay", "history", "sync", "switch",
         "signals", "inputs", "outputs", "params", "functions", "use", "robots", "Int", "Float", "List",
         "motors", "leds", "infrared", "range", "map", "sum", "show", "++", "//", "%", "pi"]
INSERTS = ["!!int ", "!foo ", "&a ", "*a", "&b [*b]", "\n---\n", "? ", "<<: *a\n", "[" * 70, "{a: " * 70,
           "(" * 70, " + 1" * 80, "use: [spec.yaml]\n", "use: [.]\n", "use: [/dev/zero]\n",
           "\"\\x\"", "\"\\ud800\"", "range(1000000)", "s ++ s", "x * x * x * x", "-(" * 70]
TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|[0-9]+(?:\.[0-9]+)?|\s+|.", re.S)


class Hang(Exception):
    """A mutant took longer than ``SECONDS``."""


@contextmanager
def deadline(seconds: float = SECONDS) -> Iterator[None]:
    """Raise Hang in the main thread when what runs inside takes longer than ``seconds``."""
    def ring(signum, frame):
        raise Hang(f"no answer after {seconds} s")
    old = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# ---- the corpus --------------------------------------------------------------------------
def shipped_specs() -> list[tuple[str, str]]:
    """(name, text) of the specs in specs/, the library's modules and the test data."""
    out = []
    for d in ("specs", os.path.join("scarab", "lib"), os.path.join("tests", "data", "properties")):
        for name in sorted(os.listdir(os.path.join(ROOT, d))):
            if name.endswith(".yaml"):
                with open(os.path.join(ROOT, d, name), encoding="utf-8") as fh:
                    out.append((name, fh.read()))
    return out


def _strings(tree: ast.Module) -> dict[str, str]:
    """The module-level names of a test file bound to a string (``MANUAL = \"\"\"...\"\"\"``)."""
    out = {}
    for node in tree.body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name)
                and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)):
            out[node.targets[0].id] = node.value.value
    return out


def _module_written(node: ast.AST, strings: dict[str, str]) -> tuple[str, str] | None:
    """(file name, text) when ``node`` is ``spec_file(TEXT, "m.yaml")`` (or ``name="m.yaml"``): a module."""
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "spec_file"
            and node.args):
        return None
    names = node.args[1:2] + [k.value for k in node.keywords if k.arg == "name"]
    if not (names and isinstance(names[0], ast.Constant) and isinstance(names[0].value, str)):
        return None
    text = node.args[0]
    if isinstance(text, ast.Name):
        text = ast.Constant(strings.get(text.id))
    if not isinstance(text, ast.Constant) or not isinstance(text.value, str) or names[0].value == "spec.yaml":
        return None
    return names[0].value, textwrap.dedent(text.value).lstrip("\n")


def test_specs() -> list[tuple[str, str]]:
    """(name, text) of every spec written as a string in the tests (``name: ...`` first).

    A spec the tests write as a module (``spec_file(MANUAL, name="manual.yaml")``) has its
    own file name, so that the specs that use it find it (see ``fuzz_specs``).
    """
    out, modules = [], {}
    for name in sorted(os.listdir(os.path.join(ROOT, "tests"))):
        if not (name.startswith("test_") and name.endswith(".py")):
            continue
        with open(os.path.join(ROOT, "tests", name), encoding="utf-8") as fh:
            tree = ast.parse(fh.read())
        strings = _strings(tree)
        for node in ast.walk(tree):
            module = _module_written(node, strings)
            if module is not None:
                modules.setdefault(*module)
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                text = textwrap.dedent(node.value).lstrip("\n")
                if text.startswith("name:") and "\n" in text.strip() and text not in modules.values():
                    out.append(("spec.yaml", text))
    return out + sorted(modules.items())


#: words of the async form, robot constants, host inputs and module inputs
NEWER = re.compile(r"async:|pending:|\b(axle|mm_per_pulse|max_speed|speed_unit|robot_radius|ir_max_dist|"
                   r"ir_calibration|ir_sensors)\b|\b(keys|mouse)\.|^\s+inputs: *\{", re.M)


def newer_forms(corpus: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """The specs of ``corpus`` that use the async form, robot constants, host inputs or
    bind a module's inputs, and the files they use."""
    specs = [(n, t) for n, t in corpus if NEWER.search(t)]
    used = [(n, t) for n, t in corpus if n != "spec.yaml" and any(n in u for _, u in specs)]
    return specs + [f for f in used if f not in specs]


# ---- mutations ---------------------------------------------------------------------------
def mutate_text(rng: random.Random, text: str, others: list[str]) -> bytes:
    """One to three hostile edits of ``text``; the result may not be UTF-8."""
    data = text
    raw: list[tuple[int, bytes]] = []
    gentle = rng.random() < 0.5  # half the mutants: edits of tokens only, which often still compile
    for _ in range(rng.randint(1, 3)):
        how = rng.choice(["number", "word", "word", "token"] if gentle else
                         ["char", "char", "del", "dup", "line_dup", "line_swap", "line_del", "splice",
                          "number", "word", "token", "insert", "indent", "truncate", "bytes"])
        n = len(data)
        i = rng.randint(0, n)
        j = min(n, i + rng.randint(1, 12))
        lines = data.split("\n")
        k = rng.randrange(len(lines))
        if how == "char":
            data = data[:i] + rng.choice(HOSTILE) + data[i + rng.randint(0, 1):]
        elif how == "del":
            data = data[:i] + data[j:]
        elif how == "dup":
            data = data[:j] + data[i:j] + data[j:]
        elif how == "line_dup":
            data = "\n".join(lines[:k + 1] + lines[k:])
        elif how == "line_swap":
            m = rng.randrange(len(lines))
            lines[k], lines[m] = lines[m], lines[k]
            data = "\n".join(lines)
        elif how == "line_del":
            data = "\n".join(lines[:k] + lines[k + 1:])
        elif how == "splice":
            other = rng.choice(others).split("\n")
            lines[k] = rng.choice(other)
            data = "\n".join(lines)
        elif how in ("number", "word", "token"):
            toks = TOKEN.findall(data)
            spots = [t for t, tok in enumerate(toks) if tok.strip()]
            if spots:
                t = rng.choice(spots)
                if how == "number":
                    nums = [t for t in spots if toks[t][0].isdigit()] or spots
                    toks[rng.choice(nums)] = rng.choice(NUMBERS)
                elif how == "word":
                    toks[t] = rng.choice(WORDS + [toks[s] for s in spots])
                else:
                    toks[t] = toks[t] * rng.randint(2, 3) if rng.random() < 0.5 else ""
                data = "".join(toks)
        elif how == "insert":
            data = data[:i] + rng.choice(INSERTS) + data[i:]
        elif how == "indent":
            lines[k] = rng.choice(["", " ", "   ", "\t", "        "]) + lines[k].lstrip()
            data = "\n".join(lines)
        elif how == "truncate":
            data = data[:i]
        else:
            raw.append((i, rng.choice(BAD_BYTES)))
    out = data.encode("utf-8", errors="surrogatepass")
    for i, b in raw:
        i = min(i, len(out))
        out = out[:i] + b + out[i:]
    return out


def mutate_json_lines(rng: random.Random, text: str) -> bytes:
    """Hostile edits of a JSON-lines file (events, logs): fields, values, lines."""
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        lines = lines or [""]
        k = rng.randrange(len(lines))
        how = rng.choice(["text", "text", "value", "value", "field", "line", "line", "cut"])
        if how == "text":
            lines[k] = mutate_text(rng, lines[k], lines).decode("utf-8", errors="replace") if rng.random() < 0.7 \
                else lines[k]
        elif how in ("value", "field"):
            try:
                obj = json.loads(lines[k])
            except ValueError:
                continue
            if not isinstance(obj, dict):
                continue
            keys = sorted(obj) + ["t", "input", "value", "output", "plan", "end", "scarab_log", "constants", "zzz"]
            key = rng.choice(keys)
            if how == "field" and key in obj and rng.random() < 0.5:
                del obj[key]
            else:
                obj[key] = rng.choice(JSON_VALUES)
            lines[k] = json.dumps(obj)
        elif how == "line":
            lines.insert(k, rng.choice(lines + ["", "42", "null", "[]", "{}", '"text"', '{"t": 1}', "#x"]))
        else:
            lines = lines[:k] if rng.random() < 0.5 else lines[:k] + [lines[k][:rng.randint(0, len(lines[k]))]]
    out = "\n".join(lines).encode("utf-8", errors="surrogatepass")
    if rng.random() < 0.1:
        i = rng.randint(0, len(out))
        out = out[:i] + rng.choice(BAD_BYTES) + out[i:]
    return out


_DEEP = [0]
for _ in range(5000):
    _DEEP = [_DEEP]
JSON_VALUES = [None, True, False, 0, -1, 1.5, 10 ** 400, int("9" * 4000), 1e308, -1e308, "", "x", "nan",
               "inf", [], [1, 2], {}, {"a": 1}, [[[[]]]], "\ufffd", "\u0000", "e" * 1000, [0] * 2000,
               {"left": 1, "right": 2}, {"left": "nan", "right": 0}, "Edge"]
DEEP_JSON = "[" * 100_000 + "]" * 100_000  # as text: json.loads refuses it with RecursionError


# ---- the oracle --------------------------------------------------------------------------
@dataclass
class Tally:
    """What the mutants gave: outcomes counted, and the findings (what must not happen)."""

    outcomes: Counter = field(default_factory=Counter)
    findings: list[tuple[str, str, bytes]] = field(default_factory=list)  # (what, why, the mutant)

    def finding(self, what: str, why: str, data: bytes) -> None:
        self.findings.append((what, why, data))

    def report(self, limit: int = 3) -> str:
        lines = [f"{len(self.findings)} findings"]
        for what, why, data in self.findings[:limit]:
            lines.append(f"--- {what}: {why}\n{data[:2000]!r}")
        return "\n".join(lines)


def check_diagnostics(exc, path: str) -> str | None:
    """Why a SpecError is not acceptable (a diagnostic without a location), or None."""
    if not exc.diagnostics:
        return "a SpecError without diagnostics"
    for d in exc.diagnostics:
        if d.span is None or not d.span.file or d.span.line < 1 or d.span.col < 1:
            return f"a diagnostic without file:line:col: {d.message}"
    exc.render()
    return None


def run_briefly(plan: dict, events: list, duration: float = 0.3) -> None:
    """Run a plan on ``events`` for ``duration`` seconds of virtual time (faults are fine)."""
    from scarab.runtime.clock import VirtualClock
    from scarab.runtime.engine import Engine
    from scarab.runtime.executor import executor_for
    from scarab.runtime.program import Program
    from scarab.runtime.record import ScriptedSource
    from scarab.runtime.values import to_json

    program = Program(plan)
    sink = []
    clock = VirtualClock()
    executor = executor_for(program, clock)  # async signals compute, on the virtual clock
    engine = Engine(program, [ScriptedSource(events, "fuzz", program.inputs)] + ([executor] if executor else []),
                    clock, [lambda t, n, v: sink.append(json.dumps(to_json(v)))])
    program.on_fault = engine.fault
    engine.run(duration)


def sample_value(rng: random.Random, type_text: str):
    """A JSON value for an input of ``type_text`` (plan types: Int, List Float, {x: Int}...)."""
    from scarab.runtime.typecheck import parse

    def make(t):
        k = t[0]
        if k == "Int":
            return rng.choice([0, 1, -7, 10 ** 6, 2 ** 62])
        if k == "Float":
            return rng.choice([0.0, -1.5, 1e300, 3.25])
        if k == "Bool":
            return rng.random() < 0.5
        if k in ("String", "Tag"):
            return rng.choice(["", "a", "Edge", "Turn"])
        if k == "List":
            return [make(t[1]) for _ in range(rng.randint(0, 3))]
        if k == "Maybe":
            return None if rng.random() < 0.3 else make(t[1])
        if k == "tuple":
            return [make(s) for s in t[1]]
        if k == "record":
            return {n: make(s) for n, s in t[1]}
        return 0
    return make(parse(type_text))


def place(d: str, corpus: list[tuple[str, str]]) -> tuple[dict[str, str], dict[str, list[str]]]:
    """Write every named file of ``corpus`` into ``d`` (the first of a name); return them, and
    for each the texts that name it (so a mutant of a module is compiled through a spec that
    uses it, and a mutant of a spec finds its modules intact)."""
    texts = [t for _, t in corpus]
    files = dict(reversed([(n, t) for n, t in corpus if n != "spec.yaml"]))
    users = {n: [u for u in texts if u != t and re.search(rf"\b{re.escape(n)}\b", u)] for n, t in files.items()}
    os.mkdir(os.path.join(d, "lib.yaml"))  # a directory a mutant may use as a module
    for n, t in files.items():
        with open(os.path.join(d, n), "w", encoding="utf-8") as fh:
            fh.write(t)
    return files, users


def spec_mutants(seed: int, count: int, corpus: list[tuple[str, str]]) -> Iterator[tuple[random.Random, str, bytes]]:
    """``count`` mutants of ``corpus``, each written into a directory of the corpus's files:
    (the random source, the spec to compile, the mutant).  A mutant of a module is compiled
    through a spec that uses it, and the module is put back before the next."""
    texts = [t for _, t in corpus]
    rng = random.Random(seed)
    with tempfile.TemporaryDirectory(prefix="scarab-fuzz-") as d:
        files, users = place(d, corpus)
        for _ in range(count):
            name, text = rng.choice(corpus)
            data = mutate_text(rng, text, texts)
            path = os.path.join(d, name)
            with open(path, "wb") as fh:
                fh.write(data)
            if users.get(name):  # a module: compile a spec that uses it
                path = os.path.join(d, "spec.yaml")
                with open(path, "w", encoding="utf-8") as fh:
                    fh.write(rng.choice(users[name]))
            try:
                yield rng, path, data
            finally:
                if name in files:  # the module as it was, for the mutants after this one
                    with open(os.path.join(d, name), "w", encoding="utf-8") as fh:
                        fh.write(files[name])


def fuzz_specs(seed: int, count: int, tally: Tally, corpus: list[tuple[str, str]] | None = None,
               run: bool = True) -> None:
    """``count`` mutants of the corpus through the compiler (and, when they compile, a short run)."""
    for rng, path, data in spec_mutants(seed, count, corpus or shipped_specs() + test_specs()):
        _one_spec(path, data, rng, tally, run)


def _one_spec(path: str, data: bytes, rng: random.Random, tally: Tally, run: bool) -> None:
    """Compile the spec at ``path`` (``data``: the mutant in it or in a module it uses), and run it briefly."""
    from scarab.compiler import SpecError, compile_file
    from scarab.runtime.typecheck import check_value

    try:
        with deadline():
            try:
                plan = compile_file(path)
            except SpecError as exc:
                why = check_diagnostics(exc, path)
                if why:
                    tally.finding("spec", why, data)
                tally.outcomes["spec: refused"] += 1
                return
            tally.outcomes["spec: compiled"] += 1
            if run:
                program_inputs = {n: s["type"] for n, s in plan.ir["inputs"].items()}
                asyncs = {n["name"] for n in plan.ir["nodes"] if n["kind"] == "async"}
                inputs = sorted((n, t) for n, t in program_inputs.items() if n not in asyncs)
                events = [(0.05 * (k + 1), n, check_value(sample_value(rng, t), t, "fuzz"))
                          for k, (n, t) in enumerate(inputs * 2)]
                run_briefly(plan.ir, events)
    except Hang as exc:
        tally.finding("spec", str(exc), data)
    except Exception as exc:  # noqa: BLE001 - what the fuzzer looks for
        tally.finding("spec", f"{exc.__class__.__name__}: {exc}"[:300], data)


def fuzz_files(seed: int, count: int, tally: Tally, kind: str, make: Callable[[str], tuple[str, Callable]]) -> None:
    """``count`` mutants of one kind of file (events, log, plan); see ``test_fuzz.py``'s makers."""
    rng = random.Random(seed)
    with tempfile.TemporaryDirectory(prefix="scarab-fuzz-") as d:
        text, read = make(d)
        for _ in range(count):
            data = mutate_json_lines(rng, text) if rng.random() < 0.8 else mutate_text(rng, text, [text])
            if rng.random() < 0.02:
                data = DEEP_JSON.encode()
            path = os.path.join(d, f"mutant.{kind}")
            with open(path, "wb") as fh:
                fh.write(data)
            try:
                with deadline():
                    outcome = read(path)
                tally.outcomes[f"{kind}: {outcome}"] += 1
            except Hang as exc:
                tally.finding(kind, str(exc), data)
            except Exception as exc:  # noqa: BLE001 - what the fuzzer looks for
                tally.finding(kind, f"{exc.__class__.__name__}: {exc}"[:300], data)


# ---- makers: a real file of each kind, and how Scarab reads it ------------------------------
def _located(exc, path: str, tally: Tally, data: bytes, kind: str) -> str:
    """'refused' for Scarab's own error naming the file and the line; a finding when it does not."""
    text = str(exc)
    if not re.match(rf"{re.escape(path)}:[0-9]+: ", text):
        tally.finding(kind, f"an error that does not say where: {text[:200]}", data)
    return "refused"


def events_maker(tally: Tally):
    """An events file for every input of tests/data/properties/all_forms.yaml, read and run."""
    from scarab.compiler import compile_file
    from scarab.errors import ScarabError
    from scarab.runtime.record import read_events

    plan = compile_file(os.path.join(ROOT, "tests", "data", "properties", "all_forms.yaml")).ir
    inputs = sorted((n, s["type"]) for n, s in plan["inputs"].items())

    def make(d: str):
        rng = random.Random(1)
        text = "".join(json.dumps({"t": 0.05 * (k + 1), "input": n, "value": sample_value(rng, t)}) + "\n"
                       for k, (n, t) in enumerate(inputs * 3))

        def read(path: str) -> str:
            data = open(path, "rb").read()
            try:
                events = read_events(path, dict(inputs))
            except ScarabError as exc:
                return _located(exc, path, tally, data, "events")
            run_briefly(plan, events)
            return "ran"
        return text, read
    return make


def log_maker(tally: Tally):
    """A log of all_forms.yaml run on events, read and replayed (and checked)."""
    from scarab.cli.runner import replay
    from scarab.compiler import compile_file
    from scarab.errors import ScarabError
    from scarab.runtime.clock import VirtualClock
    from scarab.runtime.engine import Engine
    from scarab.runtime.program import Program
    from scarab.runtime.record import Recorder, ScriptedSource, load_log

    plan = compile_file(os.path.join(ROOT, "tests", "data", "properties", "all_forms.yaml")).ir
    inputs = sorted((n, s["type"]) for n, s in plan["inputs"].items())

    def make(d: str):
        from scarab.runtime.typecheck import check_value

        rng = random.Random(2)
        events = [(0.05 * (k + 1), n, check_value(sample_value(rng, t), t, "fuzz")) for k, (n, t) in
                  enumerate(inputs * 3)]
        path = os.path.join(d, "original.log")
        program = Program(plan)
        rec = Recorder(path, plan)
        engine = Engine(program, [ScriptedSource(events)], VirtualClock(), [rec.output], rec)
        program.on_fault = engine.fault
        summary = engine.run(0.5)
        rec.close(summary.t_end, summary.reason)
        with open(path, encoding="utf-8") as fh:
            text = fh.read()

        def read(path: str) -> str:
            data = open(path, "rb").read()
            try:
                log = load_log(path)
                if not log.cut_short:
                    replay(log, [lambda t, n, v: None])
            except ScarabError as exc:
                return _located(exc, path, tally, data, "log")
            return "replayed"
        return text, read
    return make


def plan_maker(tally: Tally):
    """A compiled plan as a file, read and run; half the mutants get their digest again (an edit)."""
    from scarab.cli.runner import read_plan
    from scarab.compiler import compile_file
    from scarab.errors import ScarabError
    from scarab.runtime.codegen import plan_digest
    from scarab.runtime.program import Program

    plan = compile_file(os.path.join(ROOT, "tests", "data", "properties", "all_forms.yaml")).ir
    text = json.dumps(plan, indent=1, sort_keys=True)  # one line per field: a line edit is a field edit
    rng = random.Random(3)

    def make(d: str):
        def read(path: str) -> str:
            try:
                p = read_plan(path)
                if rng.random() < 0.5:
                    p["digest"] = plan_digest(p)  # a deliberate edit, not damage: the code is checked
                program = Program(p)
            except ScarabError:
                return "refused"  # read_plan names the file; scarab run adds it to Program's errors
            inputs = sorted(program.inputs.items())
            from scarab.runtime.typecheck import check_value
            events = [(0.05 * (k + 1), n, check_value(sample_value(rng, t), t, "fuzz"))
                      for k, (n, t) in enumerate(inputs * 2)]
            run_briefly(p, events)
            return "ran"
        return text, read
    return make
