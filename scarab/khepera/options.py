"""The robot command-line options (report 3.9) and the sources they make.

``scarab run`` hands over every option it does not know itself::

    robot_sources_from_args(["--serial", "/dev/ttyUSB0", "--poll", "300"], [None])

Options before the first ``--robot`` apply to every robot; ``--robot NAME`` (or
``--robot NAME=PORT``) starts the options of one robot, which win over the common
ones.  A value follows its option as the next word or after ``=``.  Settings come
from the robot's profile first (``--profile``; by default ``khepera`` for a serial
port, ``sim`` otherwise), then from the common options, then from the robot's own.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from .config import MODEL, ConfigError, RobotConfig, load_profile, make_config
from .transport import port_url, tcp_url
from ..errors import UsageError


class OptionError(UsageError, ValueError):
    """A robot option is unknown, misses its value, or has a value that cannot be used."""


def _number(kind: type, low: float | None = None, low_open: bool = False,
            high: float | None = None) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        try:
            v = kind(text)
        except ValueError:
            raise ValueError(f"expected {'an integer' if kind is int else 'a number'}, "
                             f"got {text!r}") from None
        if v != v or v in (float("inf"), float("-inf")):
            raise ValueError(f"expected a finite number, got {text!r}")
        if low is not None and (v <= low if low_open else v < low):
            raise ValueError(f"must be {'>' if low_open else '>='} {low:g}, got {text}")
        if high is not None and v > high:
            raise ValueError(f"must be <= {high:g}, got {text}")
        return v
    return parse


def _choice(*values: str) -> Callable[[str], str]:
    def parse(text: str) -> str:
        if text not in values:
            raise ValueError(f"expected one of {', '.join(values)}, got {text!r}")
        return text
    return parse


def _stopbits(text: str) -> float:
    return {"1": 1, "1.5": 1.5, "2": 2}[_choice("1", "1.5", "2")(text)]


_MS = _number(float, 0, low_open=True)
#: option -> (RobotConfig field, parser); IR, map and connection options are separate
_SIMPLE: dict[str, tuple[str, Callable[[str], Any]]] = {
    "--baud": ("baud", _number(int, 0, low_open=True)),
    "--bytesize": ("bytesize", lambda t: int(_choice("5", "6", "7", "8")(t))),
    "--parity": ("parity", _choice("N", "E", "O", "M", "S")),
    "--stopbits": ("stopbits", _stopbits),
    "--eol": ("eol", _choice("lf", "cr", "crlf")),
    "--poll": ("poll_ms", _number(float, 0)),
    "--reply-timeout": ("reply_timeout_ms", _MS),
    "--silence-timeout": ("silence_timeout_ms", _MS),
    "--retry": ("retry_ms", _MS),
    "--connect-timeout": ("connect_timeout_ms", _number(float, 0)),
    "--max-speed": ("max_speed", _number(int, 0, high=MODEL.motor_limit)),
    "--mm-per-pulse": ("mm_per_pulse", _number(float, 0, low_open=True)),
    "--axle": ("axle_mm", _number(float, 0, low_open=True)),
}
_IR_MAX = ("--ir-max-accurate-dist", "--ir-maxaccurate-dist")  # ours, the report's spelling
_IR_FIT = re.compile(r"^--ir-(?:(?P<sensor>[0-7])-)?(?P<kind>lin|exp)-(?P<param>[ab])$")
_OTHER = ("--profile", "--serial", "--tcpip", "--port", "--map", "--mapro") + _IR_MAX
OPTIONS = sorted([*_SIMPLE, *_OTHER, "--robot", "--ir-[N-]lin-a", "--ir-[N-]lin-b",
                  "--ir-[N-]exp-a", "--ir-[N-]exp-b"])


@dataclass
class _Section:
    """The options of one section (common, or one robot), as given."""

    where: str
    profile: str | None = None
    port: tuple[str, str] | None = None  # (option, url)
    fields: dict[str, tuple[str, Any]] = field(default_factory=dict)  # field -> (option, value)
    ir_max: float | None = None
    ir: dict[int | None, dict[str, tuple[str, float]]] = field(default_factory=dict)
    map: tuple[str, str] | None = None


def _split(args: Sequence[str]) -> list[tuple[str, str | None]]:
    """``[(option, value)]`` from ``--opt value`` / ``--opt=value`` words."""
    out: list[tuple[str, str | None]] = []
    i = 0
    while i < len(args):
        word = args[i]
        if not word.startswith("--"):
            raise OptionError(f"unexpected argument {word!r}: robot options start with --")
        if "=" in word:
            opt, value = word.split("=", 1)
            out.append((opt, value))
            i += 1
            continue
        if not _known(word):
            raise OptionError(f"unknown option {word} (robot options: {', '.join(OPTIONS)})")
        if i + 1 >= len(args) or args[i + 1].startswith("--"):
            raise OptionError(f"option {word} needs a value")
        out.append((word, args[i + 1]))
        i += 2
    return out


def _known(opt: str) -> bool:
    return opt in _SIMPLE or opt in _OTHER or opt == "--robot" or bool(_IR_FIT.match(opt))


def is_option(opt: str) -> bool:
    """Whether ``opt`` (``--poll``, ``--ir-3-lin-a``; no ``=value``) is a robot option."""
    return _known(opt)


def _apply(sec: _Section, opt: str, value: str) -> None:
    if not _known(opt):
        raise OptionError(f"unknown option {opt} (robot options: {', '.join(OPTIONS)})")
    if value == "":
        raise OptionError(f"option {opt} needs a value")
    try:
        if opt in _SIMPLE:
            name, parse = _SIMPLE[opt]
            sec.fields[name] = (opt, parse(value))
        elif opt == "--profile":
            sec.profile = value
        elif opt in ("--serial", "--port"):
            sec.port = (opt, port_url(value) if opt == "--port" else value)
        elif opt == "--tcpip":
            sec.port = (opt, tcp_url(value))
        elif opt in ("--map", "--mapro"):
            sec.map = (opt, value)
        elif opt in _IR_MAX:
            sec.ir_max = _number(float, 0, low_open=True)(value)
        else:
            m = _IR_FIT.match(opt)
            sensor = int(m["sensor"]) if m["sensor"] else None
            sec.ir.setdefault(sensor, {})[f"{m['kind']}_{m['param']}"] = (opt, _number(float)(value))
    except ValueError as exc:
        raise OptionError(f"option {opt}: {exc}") from None


def _fit(current: dict[str, Any], given: dict[str, tuple[str, float]], who: str) -> dict[str, Any]:
    """Merge ``--ir[-N]-lin-a`` style values into the fit ``current``."""
    kinds = {k.split("_")[0] for k in given}
    if len(kinds) > 1:
        lin, exp = (next(o for k, (o, _) in given.items() if k.startswith(p)) for p in ("lin", "exp"))
        raise OptionError(f"options {lin} and {exp}: {who} takes one fit, linear or exponential")
    kind = kinds.pop()
    new = {"kind": kind, "a": current["a"], "b": current["b"]}
    for param in ("a", "b"):
        if f"{kind}_{param}" in given:
            new[param] = given[f"{kind}_{param}"][1]
        elif current["kind"] != kind:
            opt = next(iter(given.values()))[0]
            other = opt[:-1] + param
            has = "a linear" if current["kind"] == "lin" else "an exponential"
            raise OptionError(f"option {opt} needs {other} too: {who} has {has} fit")
    return new


def _merge(data: dict[str, Any], sec: _Section) -> None:
    """Lay one section's options over profile data."""
    for name, (_, value) in sec.fields.items():
        data[name] = value
    if sec.port is not None:
        data["port"] = sec.port[1]
    if sec.map is not None:
        data["map_file"], data["map_readonly"] = sec.map[1], sec.map[0] == "--mapro"
    ir = data.setdefault("ir", {})
    if not isinstance(ir, dict):
        return  # the profile's own error; make_config reports it
    if sec.ir_max is not None:
        ir["max_dist"] = sec.ir_max
    if not sec.ir:
        return
    base = RobotConfig().ir.fit.as_dict()
    fit = ir.get("fit") if isinstance(ir.get("fit"), dict) else base
    fit = {**base, **fit}
    if None in sec.ir:
        fit = _fit(fit, sec.ir[None], "the IR calibration")
        ir["fit"] = fit
    sensors = ir.setdefault("sensors", {})
    for n, given in sorted((k, v) for k, v in sec.ir.items() if k is not None):
        current = sensors.get(n, sensors.get(str(n), fit))
        sensors[n] = _fit({**fit, **current}, given, f"sensor {n}")


def _parse(args: Sequence[str], robot_names: Sequence[str | None]) -> tuple[_Section, dict]:
    common = _Section("common")
    sections: dict[str | None, _Section] = {}
    cur = common
    for opt, value in _split(args):
        if opt == "--robot":
            name, _, port = value.partition("=")
            if name not in robot_names:
                named = [n for n in robot_names if n is not None]
                has = f"it has {', '.join(named)}" if named else "it has one unnamed robot"
                raise OptionError(f"option --robot {name}: the spec has no robot named "
                                  f"{name!r} ({has})")
            if name in sections:
                raise OptionError(f"option --robot {name}: given twice")
            cur = sections[name] = _Section(f"robot {name}")
            if port:
                cur.port = ("--robot", port_url(port))
            continue
        _apply(cur, opt, value)
    return common, sections


Robots = Sequence[str | None] | Mapping[str | None, str | None]


def gives_port(args: Sequence[str]) -> bool:
    """True when the options name a port for some robot (``--serial``, ``--tcpip``, ``--port``, ``--robot NAME=PORT``).

    Raises:
        OptionError: an option that does not exist, or misses its value.
    """
    return any(opt in ("--serial", "--tcpip", "--port") or opt == "--robot" and "=" in (value or "")
               for opt, value in _split(args))


def robot_configs_from_args(args: Sequence[str], robot_names: Robots, links: bool = True,
                            default_profile: str | None = None) -> dict[str | None, RobotConfig]:
    """One RobotConfig per robot of the spec, from the options (no connection is made).

    Args:
        args: the robot options, e.g. ``["--tcpip", "127.0.0.1:10020", "--poll=0"]``.
        robot_names: the spec's robots; ``None`` is the default (unnamed) robot.  A
            mapping gives each robot the profile its spec names (or None); a
            ``--profile`` option still wins over it.
        links: the configs are for links (the default): each robot needs a port of its
            own, and the default profile follows the port.  False: only the robot's
            figures matter (``--sim`` and ``--inputs`` runs, for its constants), and a
            robot without a profile starts from ``default_profile`` or, when that is
            None, from the robot model's figures.

    Raises:
        OptionError: naming the option and the reason.
    """
    spec_profiles = (dict(robot_names) if isinstance(robot_names, Mapping)
                     else {n: None for n in robot_names})
    robot_names = list(spec_profiles)
    common, sections = _parse(args, robot_names)
    if common.port is not None and len(robot_names) > 1:
        raise OptionError(f"option {common.port[0]}: the spec has {len(robot_names)} robots; "
                          "give each its own with --robot NAME=PORT")
    configs: dict[str | None, RobotConfig] = {}
    users: dict[str, str | None] = {}
    for name in robot_names:
        sec = sections.get(name, _Section(f"robot {name}"))
        port = (sec.port or common.port or (None, None))[1]
        profile = (sec.profile or common.profile or spec_profiles[name]
                   or (_default_profile(port) if links else default_profile))
        try:
            data = load_profile(profile) if profile is not None else {"profile": "the robot model"}
        except ConfigError as exc:
            raise OptionError(f"option --profile: {exc}") from None
        _merge(data, common)
        _merge(data, sec)
        try:
            cfg = make_config(data, f"profile {profile!r}" if profile is not None else "the options")
        except ConfigError as exc:
            raise OptionError(str(exc)) from None
        configs[name] = cfg
        if not links:
            continue
        if cfg.port in users:
            who = [("default robot" if n is None else f"robot {n}") for n in (users[cfg.port], name)]
            raise OptionError(f"{who[0]} and {who[1]} both use {cfg.port}; "
                              "give each its own with --robot NAME=PORT")
        users[cfg.port] = name
    return configs


def robot_sources_from_args(args: Sequence[str], robot_names: Robots) -> list:
    """``KheperaSource`` for every robot of the spec, configured from ``args``.

    The sources connect when the engine opens them, not here.  See
    ``robot_configs_from_args`` for the arguments and errors.
    """
    from .link import KheperaSource

    return [KheperaSource(cfg, robot=name)
            for name, cfg in robot_configs_from_args(args, robot_names).items()]


def _default_profile(port: str | None) -> str:
    """``khepera`` for a device path, ``sim`` for TCP and when no port is given."""
    if port is None or "://" in port:
        return "sim"
    return "khepera"


def _d(x: Any) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def help_text() -> str:
    """The robot options, grouped, with the defaults of the two shipped profiles (``scarab run --help``)."""
    from .config import from_profile

    real, sim = from_profile("khepera"), from_profile("sim")

    def both(get) -> str:
        a, b = get(real), get(sim)
        return f"(default {a})" if a == b else f"(default {a} / {b})"

    def fit(c: RobotConfig) -> str:
        f = c.ir.fit
        return f"{f.kind} {_d(f.a)}, {_d(f.b)}"

    groups = [
        ("Connection", [
            ("--serial PORT", "a Khepera II on a serial line", ""),
            ("--tcpip HOST:PORT", "a robot or 'scarab sim serve' over TCP", ""),
            ("--port URL", "any pyserial URL: rfc2217://, loop://", ""),
            ("--profile NAME|FILE", "the robot's settings", "(default khepera for --serial, else sim)"),
            ("--robot NAME[=PORT]", "what follows is that robot's (with robots:)", ""),
        ]),
        ("Serial line", [
            ("--baud N", "bits per second", both(lambda c: c.baud)),
            ("--bytesize 5..8", "", both(lambda c: c.bytesize)),
            ("--parity N|E|O|M|S", "", both(lambda c: c.parity)),
            ("--stopbits 1|1.5|2", "", both(lambda c: _d(c.stopbits))),
            ("--eol lf|cr|crlf", "how commands end", both(lambda c: c.eol)),
        ]),
        ("Timing, in ms", [
            ("--poll MS", "between requests; 0: it pushes", both(lambda c: _d(c.poll_ms))),
            ("--reply-timeout MS", "a reply is lost after", both(lambda c: _d(c.reply_timeout_ms))),
            ("--silence-timeout MS", "the link is down after", both(lambda c: _d(c.silence_timeout_ms))),
            ("--retry MS", "between attempts to reconnect", both(lambda c: _d(c.retry_ms))),
            ("--connect-timeout MS", "for the first connection", both(lambda c: _d(c.connect_timeout_ms))),
        ]),
        ("Robot", [
            ("--max-speed N", f"motors clamped to +-N (0..{MODEL.motor_limit})", both(lambda c: c.max_speed)),
            ("--mm-per-pulse X", "encoder resolution", both(lambda c: _d(c.mm_per_pulse))),
            ("--axle MM", "wheel base", both(lambda c: _d(c.axle_mm))),
        ]),
        ("Infrared", [
            ("--ir-max-accurate-dist MM", "readings trusted up to", both(lambda c: _d(c.ir.max_dist))),
            ("--ir-maxaccurate-dist MM", "the same, as the report spells it", ""),
            ("--ir-lin-a A, --ir-lin-b B", "the reading to mm fit, linear", both(fit)),
            ("--ir-exp-a A, --ir-exp-b B", "or exponential", ""),
            ("--ir-N-lin-a ... --ir-N-exp-b", "one sensor's fit (N = 0..7)", ""),
        ]),
        ("Obstacle map", [
            ("--map FILE", "read it, and keep the map in it", ""),
            ("--mapro FILE", "read it only", ""),
        ]),
    ]
    out = ["Robot options (docs/khepera.md). Defaults: the khepera profile's, then the",
           "sim profile's where they differ. A value follows its option, or comes after =."]
    for title, rows in groups:
        out.append(f"{title}:")
        for opt, what, default in rows:
            line = f"  {opt:<30} {what}".rstrip()
            if default and not what:
                line = f"  {opt:<30} {default}"
            elif default and len(line) + 1 + len(default) <= 76:
                line += " " + default
            elif default:
                out.append(line)
                line = " " * 33 + default
            out.append(line)
    return "\n".join(out)

