"""HTTP and websockets on non-blocking sockets, driven by the caller's ``select``.

No thread and no lock: the engine's own ``select`` watches ``fds()`` and calls
``ready(fd)``, which accepts or reads, parses with h11 (HTTP/1.1) and wsproto
(websockets), both sans-I/O, and answers at once.  Static files come from memory.

Every buffer is bounded, so a client that stops reading costs a fixed amount:

* a websocket client holds at most one unsent message (``send`` skips a client whose
  last message is still going out; the caller's newest state wins), plus control
  frames; past ``MAX_PENDING`` bytes it is dropped; the kernel holds at most
  ``SNDBUF`` more;
* an HTTP connection is not read while its response is unsent, so it holds at most one;
* h11 bounds a request's head (16 KiB), incoming websocket messages are bounded by
  ``MAX_MESSAGE``, and there are at most ``MAX_CONNECTIONS`` connections (the oldest
  idle HTTP one gives way to a new one).

Access: ``token`` (when set) must be the first path segment of every request
(``/TOKEN/``, ``/TOKEN/ws``), else 403.  Without a token the server is meant for
loopback, so the ``Host`` header must name a loopback address (no DNS rebinding).  A
websocket whose ``Origin`` is not the page's own is refused (no other site's page can
drive the robot).
"""
from __future__ import annotations

import socket
from http import HTTPStatus
from dataclasses import dataclass, field
from typing import Callable, Mapping

import h11
from wsproto import ConnectionType, WSConnection
from wsproto.events import (AcceptConnection, CloseConnection, Ping, Request, TextMessage)
from wsproto.utilities import LocalProtocolError as WsLocalError, RemoteProtocolError as WsProtocolError

MAX_CONNECTIONS = 16
MAX_MESSAGE = 4096          # bytes: the page sends keys and clicks, never more
MAX_PENDING = 4 << 20       # bytes queued for one client before it is dropped
#: what the kernel may hold for one client: a page that falls further behind skips
#: frames instead of being shown old ones (about a second of frames)
SNDBUF = 64 << 10
_LOOPBACK = ("127.0.0.1", "localhost", "[::1]")

#: what the page may load: its own scripts and styles, its own websocket, nothing else
_HEADERS = [
    (b"cache-control", b"no-store"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"content-security-policy",
     b"default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'"),
]


@dataclass(eq=False)
class Conn:
    """One TCP connection: HTTP until it upgrades, then a websocket."""

    sock: socket.socket
    http: h11.Connection
    out: bytearray = field(default_factory=bytearray)
    ws: WSConnection | None = None
    message: list[str] = field(default_factory=list)  # fragments of the message being received
    size: int = 0
    closing: bool = False  # close once ``out`` is sent
    request: h11.Request | None = None  # the request being read (its body may come in later reads)


class Server:
    """A small web server for one page and its websocket.

    Args:
        host, port: where to listen (port 0 picks a free one).
        files: path under the base -> (body, content type); ``""`` is the page.
        token: when set, every path must start with ``/token/``.
        on_open, on_message, on_close: websocket callbacks, called as
            ``on_open(conn)``, ``on_message(conn, text)``, ``on_close(conn)``.

    Raises:
        OSError: the address cannot be bound (in use, not this machine's).
    """

    def __init__(self, host: str, port: int, files: Mapping[str, tuple[bytes, str]], token: str | None,
                 on_open: Callable[[Conn], None], on_message: Callable[[Conn, str], None],
                 on_close: Callable[[Conn], None]) -> None:
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._listener = socket.socket(family, socket.SOCK_STREAM)
        try:
            self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._listener.bind((host, port))
            self._listener.listen(8)
        except OSError:
            self._listener.close()
            raise
        self._listener.setblocking(False)
        self.port = self._listener.getsockname()[1]
        self.base = f"/{token}/" if token else "/"
        self._files = dict(files)
        self._token = token
        self._on_open, self._on_message, self._on_close = on_open, on_message, on_close
        self._conns: dict[int, Conn] = {}  # by descriptor, oldest first
        self.websockets: list[Conn] = []

    # -- what the engine's select watches ------------------------------------------
    def fds(self) -> list[int]:
        """The listener, and every connection that may be read now (not one owing a response)."""
        return [self._listener.fileno()] + [fd for fd, c in self._conns.items() if c.ws is not None or not c.out]

    def pending(self) -> bool:
        """True while some connection has bytes left to send."""
        return bool(self._conns) and any(c.out for c in self._conns.values())

    def ready(self, fd: int) -> None:
        """``fd`` is readable: accept, or read and answer what came."""
        if fd == self._listener.fileno():
            self._accept()
            return
        c = self._conns.get(fd)
        if c is None:
            return
        try:
            data = c.sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            data = b""
        if c.ws is not None:
            self._ws_data(c, data)
        else:
            self._http_data(c, data)
        self._flush(c)

    # -- sending ---------------------------------------------------------------------
    def send(self, c: Conn, text: str, always: bool = False) -> bool:
        """Send one message to a websocket; False (nothing queued) while its last one is unsent.

        ``always`` queues it behind what is unsent (once per connection: the greeting).
        """
        if c.closing or c.ws is None or (c.out and not always):
            self._flush(c)
            return False
        try:
            c.out += c.ws.send(TextMessage(data=text))
        except WsLocalError:  # the websocket closed meanwhile
            c.closing = True
            return False
        self._flush(c)
        return True

    def flush(self) -> None:
        """Push out what every connection still owes."""
        for c in list(self._conns.values()):
            if c.out:
                self._flush(c)

    def close(self, code: int = 1001, reason: str = "") -> None:
        """Say goodbye to every websocket (best effort, never blocking) and close everything."""
        for c in list(self._conns.values()):
            if c.ws is not None and not c.closing:
                try:
                    c.out += c.ws.send(CloseConnection(code=code, reason=reason[:120]))
                except WsLocalError:  # the websocket is closing already
                    pass
            self._flush(c)
            self._drop(c)
        self._listener.close()

    # -- connections -----------------------------------------------------------------
    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self._listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # out of descriptors, say: try again at the next readiness
                return
            if len(self._conns) >= MAX_CONNECTIONS:
                idle = next((c for c in self._conns.values() if c.ws is None), None)
                if idle is None:
                    sock.close()
                    continue
                self._drop(idle)
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SNDBUF)
            c = Conn(sock, h11.Connection(h11.SERVER, max_incomplete_event_size=16384))
            self._conns[sock.fileno()] = c

    def _flush(self, c: Conn) -> None:
        if c.out:
            try:
                sent = c.sock.send(c.out)
            except (BlockingIOError, InterruptedError):
                sent = 0
            except OSError:
                self._drop(c)
                return
            del c.out[:sent]
        if len(c.out) > MAX_PENDING:
            self._drop(c)
        elif c.closing and not c.out:
            self._drop(c)

    def _drop(self, c: Conn) -> None:
        if self._conns.pop(c.sock.fileno(), None) is None:
            return
        if c in self.websockets:
            self.websockets.remove(c)
            self._on_close(c)
        c.sock.close()

    # -- HTTP ------------------------------------------------------------------------
    def _http_data(self, c: Conn, data: bytes) -> None:
        try:
            c.http.receive_data(data)
            while c.ws is None and not c.closing:
                event = c.http.next_event()
                if event is h11.NEED_DATA:
                    return
                if isinstance(event, h11.Request):
                    c.request = event
                elif isinstance(event, h11.EndOfMessage) and c.request is not None:  # answered at once
                    request, c.request = c.request, None
                    self._answer(c, request)
                    if c.ws is None and not c.closing:
                        if c.http.our_state is h11.MUST_CLOSE:
                            c.closing = True
                        else:
                            c.http.start_next_cycle()
                elif not isinstance(event, h11.Data):  # a request's body is read and dropped
                    c.closing = True  # the client closed, or wants a protocol we do not speak
        except h11.RemoteProtocolError:
            self._respond(c, 400, b"bad request\n")
            c.closing = True
        except h11.LocalProtocolError:
            c.closing = True

    def _answer(self, c: Conn, req: h11.Request) -> None:
        headers = {k.lower(): v for k, v in req.headers}
        path = req.target.decode("ascii", "replace").split("?", 1)[0]
        host = headers.get(b"host", b"").decode("ascii", "replace")
        if not path.startswith(self.base):
            if self._token:
                self._respond(c, 403, b"this dashboard needs its token: open the address scarab run printed\n")
            else:
                self._respond(c, 404, b"not found\n")
            return
        if self._token is None and host.rsplit(":", 1)[0] not in _LOOPBACK:
            self._respond(c, 403, b"this dashboard answers only to a loopback address (127.0.0.1)\n")
            return
        name = path[len(self.base):]
        if name == "ws":
            origin = headers.get(b"origin")
            if origin is not None and origin.decode("ascii", "replace") not in (f"http://{host}", f"https://{host}"):
                self._respond(c, 403, b"websocket from another origin\n")
                return
            self._upgrade(c, req)
            return
        if req.method not in (b"GET", b"HEAD"):
            self._respond(c, 405, b"method not allowed\n", [(b"allow", b"GET, HEAD")])
            return
        found = self._files.get(name)
        if found is None:
            self._respond(c, 404, b"not found\n")
            return
        body, kind = found
        self._respond(c, 200, body if req.method == b"GET" else b"", [(b"content-type", kind.encode())],
                      length=len(body))

    def _respond(self, c: Conn, status: int, body: bytes, headers: list | None = None, length: int | None = None) -> None:
        head = list(_HEADERS) + (headers or [(b"content-type", b"text/plain; charset=utf-8")])
        head.append((b"content-length", str(len(body) if length is None else length).encode()))
        try:
            c.out += c.http.send(h11.Response(status_code=status, headers=head, reason=HTTPStatus(status).phrase.encode()))
            c.out += c.http.send(h11.Data(data=body)) if body else b""
            c.out += c.http.send(h11.EndOfMessage())
        except h11.LocalProtocolError:  # the client broke the protocol first: just close
            c.closing = True

    def _upgrade(self, c: Conn, req: h11.Request) -> None:
        ws = WSConnection(ConnectionType.SERVER)
        try:
            ws.initiate_upgrade_connection(req.headers, req.target)
            events = list(ws.events())
        except WsProtocolError:
            self._respond(c, 400, b"not a websocket request\n")
            return
        if not events or not isinstance(events[0], Request):
            self._respond(c, 400, b"not a websocket request\n")
            return
        c.out += ws.send(AcceptConnection())
        c.ws = ws
        self.websockets.append(c)
        rest, _ = c.http.trailing_data
        self._on_open(c)
        if rest:
            self._ws_data(c, rest)

    # -- websockets ------------------------------------------------------------------
    def _ws_data(self, c: Conn, data: bytes) -> None:
        ws = c.ws
        try:
            ws.receive_data(data or None)
            for event in ws.events():
                if isinstance(event, TextMessage):
                    c.size += len(event.data)
                    if c.size > MAX_MESSAGE:
                        c.out += ws.send(CloseConnection(code=1009, reason="message too big"))
                        c.closing = True
                        return
                    c.message.append(event.data)
                    if event.message_finished:
                        text = "".join(c.message)
                        c.message.clear()
                        c.size = 0
                        self._on_message(c, text)
                elif isinstance(event, Ping):
                    c.out += ws.send(event.response())
                elif isinstance(event, CloseConnection):
                    try:
                        c.out += ws.send(event.response())
                    except WsLocalError:  # already closed on our side
                        pass
                    c.closing = True
                    return
                # binary messages and pongs are not part of the page's protocol: ignored
        except WsProtocolError:
            c.closing = True
        if not data:
            c.closing = True
            c.out.clear()
