"""An RFC 2217 server on loopback, bridging to a serial port: pyserial's own PortManager.

The serial side is a real pseudo-terminal (the fake robot's), opened with pyserial, so
a client on ``rfc2217://127.0.0.1:PORT`` talks to the robot through the whole telnet
negotiation, as it would through a networked serial server.
"""
from __future__ import annotations

import select
import socket
import threading

import serial
import serial.rfc2217


class _NoModemLines:
    """The port as PortManager sees it: a pseudo-terminal has no modem lines to query."""

    cts = dsr = ri = cd = False

    def __init__(self, port: serial.Serial) -> None:
        object.__setattr__(self, "_port", port)

    def __getattr__(self, name: str):
        return getattr(self._port, name)

    def __setattr__(self, name: str, value) -> None:
        try:
            setattr(self._port, name, value)
        except OSError:
            if name not in ("rts", "dtr", "break_condition"):  # no such lines on a pty
                raise


class Rfc2217Bridge:
    def __init__(self, device: str) -> None:
        self._serial = _NoModemLines(serial.Serial(device, 9600, timeout=0))
        self._server = socket.socket()
        self._server.bind(("127.0.0.1", 0))
        self._server.listen(1)
        self.url = f"rfc2217://127.0.0.1:{self._server.getsockname()[1]}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self.negotiated: list[str] = []  # what the client set (baud rate...), from the log

    def __enter__(self) -> "Rfc2217Bridge":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(3)
        self._server.close()
        self._serial.close()

    def _serve(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._server], [], [], 0.05)
            if ready:
                conn, _ = self._server.accept()
                self._bridge(conn)

    def _bridge(self, conn: socket.socket) -> None:
        bridge = self

        class Log:
            def info(self, msg, *args):
                bridge.negotiated.append(msg % args if args else msg)

            debug = warning = error = info

        class Connection:  # what PortManager writes its telnet replies to
            def write(self, data: bytes) -> None:
                conn.sendall(data)

        manager = serial.rfc2217.PortManager(self._serial, Connection(), logger=Log())
        fd = self._serial.fileno()
        try:
            while not self._stop.is_set():
                ready, _, _ = select.select([conn, fd], [], [], 0.05)
                if conn in ready:
                    data = conn.recv(4096)
                    if not data:
                        return
                    self._serial.write(b"".join(manager.filter(data)))
                if fd in ready:
                    data = self._serial.read(4096)
                    if data:
                        conn.sendall(b"".join(manager.escape(data)))
        finally:
            conn.close()
