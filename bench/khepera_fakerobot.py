"""A minimal fake Khepera II on loopback TCP for the benches (a separate process).

Usage: ``python bench/khepera_fakerobot.py [PUSH_MS]`` prints its port, then answers
every command line as the robot would (IR readings change every reply) until stdin
closes.  With PUSH_MS, every connection also gets an ``n`` line every PUSH_MS
milliseconds unasked, as a simulator in push mode sends them.
"""
from __future__ import annotations

import select
import socket
import sys
import time

REPLIES = {b"D": b"d\r\n", b"G": b"g\r\n", b"L": b"l\r\n", b"H": b"h,0,0\r\n",
           b"O": b"o,500,500,500,500,500,500,500,500\r\n"}


def reading(n: int) -> bytes:
    v = 100 + n % 400  # a reading that changes, so the controller acts
    return b"n,%d,%d,%d,%d,0,0,0,0\r\n" % (v, v, v, v)


def main() -> None:
    push = float(sys.argv[1]) / 1000.0 if len(sys.argv) > 1 else None
    pushed: list[socket.socket] = []
    next_push = time.monotonic()
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    print(server.getsockname()[1], flush=True)
    clients: list[socket.socket] = []
    bufs: dict[socket.socket, bytes] = {}
    n = 0
    while True:
        wait = None if not pushed else max(0.0, next_push - time.monotonic())
        ready, _, _ = select.select([server, sys.stdin, *clients], [], [], wait)
        if pushed and time.monotonic() >= next_push:
            next_push += push
            n += 1
            for c in pushed:
                c.sendall(reading(n))
        for s in ready:
            if s is sys.stdin:
                if not sys.stdin.readline():
                    return
            elif s is server:
                c, _ = server.accept()
                c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                clients.append(c)
                if push:
                    pushed.append(c)
                bufs[c] = b""
            else:
                data = s.recv(4096)
                if not data:
                    clients.remove(s)
                    if s in pushed:
                        pushed.remove(s)
                    continue
                *lines, bufs[s] = (bufs[s] + data).split(b"\n")
                out = []
                for line in lines:
                    if line[:1] == b"N":
                        n += 1
                        out.append(reading(n))
                    else:
                        out.append(REPLIES.get(line[:1], b"z,Protocol error\r\n"))
                s.sendall(b"".join(out))


if __name__ == "__main__":
    main()
