"""Shared helpers: compile spec text and run it on scripted events, exactly."""
from __future__ import annotations

import os
import pty
import subprocess
import sys
import textwrap

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from scarab.compiler import compile_file  # noqa: E402
from scarab.runtime.clock import VirtualClock  # noqa: E402
from scarab.runtime.engine import Engine  # noqa: E402
from scarab.runtime.record import ScriptedSource  # noqa: E402


@pytest.fixture(autouse=True, scope="session")
def _plan_cache(tmp_path_factory):
    """Every ``scarab run`` of the tests, in this process and its children, caches plans
    in a directory of the session's own, never in the user's cache."""
    os.environ["SCARAB_CACHE_DIR"] = str(tmp_path_factory.mktemp("plan-cache"))


@pytest.fixture
def on_terminal():
    """Run a command on a terminal of its own (a pty); its exit code and all it wrote, when it ends."""
    def run(args: list[str], cwd: str, columns: int = 100, timeout: float = 120) -> tuple[int, str]:
        main, child = pty.openpty()
        proc = subprocess.Popen(args, cwd=cwd, stdin=child, stdout=child, stderr=child,
                                env={**os.environ, "COLUMNS": str(columns), "TERM": "xterm"})
        os.close(child)
        out = b""
        while True:
            try:
                chunk = os.read(main, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            out += chunk
        os.close(main)
        return proc.wait(timeout=timeout), out.decode(errors="replace")
    return run


@pytest.fixture
def spec_file(tmp_path):
    """Write spec text to a file and return its path (messages name it 'spec.yaml')."""
    def write(text: str, name: str = "spec.yaml") -> str:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return str(path)
    return write


@pytest.fixture
def run_spec(spec_file):
    """Compile spec text and run it on events [(t, input, value)]; return (outputs, program)."""
    def run(text: str, events, duration=None, params=None):
        plan = compile_file(spec_file(text), params)
        program = plan.instantiate()
        outputs = []
        engine = Engine(program, [ScriptedSource(events, "test", program.inputs)], VirtualClock(),
                        [lambda t, n, v: outputs.append((round(t, 9), n, v))])
        program.on_fault = engine.fault
        engine.run(duration)
        return outputs, program
    return run


@pytest.fixture
def spec_error(spec_file):
    """Compile spec text that must fail; its rendered errors, the file named 'spec.yaml'."""
    from scarab.compiler import SpecError

    def compile_error(text: str) -> str:
        path = spec_file(text)
        with pytest.raises(SpecError) as info:
            compile_file(path)
        return info.value.render().replace(path, "spec.yaml")
    return compile_error
