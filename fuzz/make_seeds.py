#!/usr/bin/env python3
"""Builds the fuzz targets' seed corpora: OUT/parser, OUT/bus from the golden
transcripts (tests/transcripts/*.lss: host bytes, their times, power, supply),
OUT/front_ends from the TOML examples in README.md and docs/*.md (scenario and
config files) and a few control API requests, OUT/rfc2217 a few RFC 2217
client sessions. Usage: make_seeds.py OUT"""

import glob
import os
import re
import struct
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
BAUDS = [9600, 19200, 38400, 57600, 115200, 230400, 250000, 460800, 500000, 750000, 921600]
ESC = {"r": "\r", "n": "\n", "t": "\t", "\\": "\\", "s": " "}


def unescape(text):
    out, i = "", 0
    while i < len(text):
        if text[i] == "\\" and i + 1 < len(text):
            if text[i + 1] == "x" and i + 3 < len(text):
                out += chr(int(text[i + 2:i + 4], 16))
                i += 4
                continue
            out += ESC.get(text[i + 1], text[i + 1])
            i += 2
            continue
        out += text[i]
        i += 1
    return out


def time_us(text):
    m = re.fullmatch(r"([0-9.]+)(us|ms|s)?", text)
    if not m:
        return 0
    return int(float(m.group(1)) * {"us": 1, "ms": 1000, "s": 1000000, None: 1}[m.group(2)])


def transcript(path):
    """(header, [(t_us, kind, payload)]) of one transcript; kinds: write, power, supply."""
    header, steps, t = {}, [], 0
    for raw in open(path, encoding="utf-8"):
        line = raw.split("  #")[0].rstrip("\n")
        if not line.strip() or line.startswith("#"):
            continue
        m = re.match(r"@(\+?)(\S+)\s+(.*)$", line)
        if m:
            dt = time_us(m.group(2))
            t = t + dt if m.group(1) else dt
            rest = m.group(3)
            if rest.startswith(">> "):
                steps.append((t, "write", unescape(rest[3:].split(" #")[0])))
            elif rest.startswith("> "):
                steps.append((t, "write", unescape(rest[2:].split(" #")[0].rstrip()) + "\r"))
            elif rest.startswith("power "):
                p = rest.split()
                steps.append((t, "power", (int(p[1]), {"off": 0, "on": 1, "cycle": 2}.get(p[2], 1))))
            elif rest.startswith("supply "):
                steps.append((t, "supply", int(rest.split()[1])))
            continue
        m = re.match(r"(\w+):\s*(\S+)", line)
        if m and not steps:
            header[m.group(1)] = m.group(2)
    return header, steps


def bus_seed(header, steps):
    """The bus target's input format (fuzz/bus_fuzz.cpp)."""
    baud = int(header.get("baud", "115200"))
    n = len(header.get("servos", "0").split(","))
    out = bytearray([BAUDS.index(baud) if baud in BAUDS else 4, 1 if header.get("timing") == "fast" else 0, 0, 1,
                     max(0, min(n, 4) - 1)])
    now = 0
    for t, kind, payload in steps:
        while t - now > 199_996:  # the target advances at most ~200 ms a step
            out += struct.pack("<H", 49999) + bytes([100, 0])
            now += 199_996
        dt = max(0, t - now) // 4
        now += dt * 4
        if kind == "write":
            data = payload.encode("latin-1")
            for i in range(0, len(data), 64):
                out += struct.pack("<H", dt if i == 0 else 0) + bytes([100, len(data[i:i + 64])]) + data[i:i + 64]
        elif kind == "power":
            out += struct.pack("<H", dt) + bytes([200, 2, payload[1], payload[0]])
        elif kind == "supply":
            out += struct.pack("<H", dt) + bytes([200, 3]) + struct.pack("<H", payload % 20000)
    return bytes(out)


def toml_blocks():
    for path in [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "*.md"))):
        text = open(path, encoding="utf-8").read()
        yield from re.findall(r"```toml\n(.*?)```", text, re.S)


API_SEEDS = [
    (0x10 | 9, b'{"kind":"drop_reply","servo":2,"probability":0.5}'),
    (0x10 | 9, b'{"kind":"noise","bytes_per_s":100,"duration_ms":50}'),
    (0x10 | 6, b'{"action":"cycle"}'),
    (0x20 | 8, b'{"supply_mv":6000,"ambient_dc":300}'),
    (0x30 | 10, b""),
    (0x00 | 4, b""),
]


# RFC 2217 clients (first byte: bus baud 115200, server greeted first; chunks): a
# pyserial-like negotiation, baud changes around data, IAC doubling, every
# com-port command and SET-CONTROL query, a subnegotiation left open.
IAC, SB, SE, WILL, WONT, DO, DONT, COM = 255, 250, 240, 251, 252, 253, 254, 44


def sub(cmd, value=b""):
    return bytes([IAC, SB, COM, cmd]) + value.replace(bytes([IAC]), bytes([IAC, IAC])) + bytes([IAC, SE])


RFC2217_SEEDS = [
    bytes([IAC, WILL, COM, IAC, DO, 0, IAC, WILL, 0, IAC, DO, 3, IAC, WILL, 3]) + sub(1, (115200).to_bytes(4, "big"))
    + sub(2, b"\x08") + sub(3, b"\x01") + sub(4, b"\x01") + sub(5, b"\x01") + b"#1QD\r",
    sub(1, (9600).to_bytes(4, "big")) + b"#254QID\r" + sub(1, (921600).to_bytes(4, "big")) + b"#1QD\r",
    b"#1D\xff\xff100\r" + bytes([IAC, IAC]) + b"x" + bytes([IAC, 241, IAC, 246]),
    b"".join(sub(c) for c in range(13)) + b"".join(sub(5, bytes([v])) for v in range(20)),
    sub(12, b"\x01") + sub(12, b"\x03") + sub(8) + sub(9) + sub(11, b"\x00") + sub(7),
    bytes([IAC, SB, COM, 1, 0, 1]) + bytes([IAC, WILL, 1]) + b"#1QD\r" + bytes([IAC, DONT, 0, IAC, WONT, 3]),
]


def main():
    out = sys.argv[1]
    for d in ("parser", "bus", "front_ends", "rfc2217"):
        os.makedirs(os.path.join(out, d), exist_ok=True)
    for path in sorted(glob.glob(os.path.join(ROOT, "tests", "transcripts", "*.lss"))):
        name = os.path.splitext(os.path.basename(path))[0]
        header, steps = transcript(path)
        host = "".join(p for _, k, p in steps if k == "write").encode("latin-1")
        open(os.path.join(out, "parser", name), "wb").write(b"\x00" + host)
        open(os.path.join(out, "bus", name), "wb").write(bus_seed(header, steps))
    for i, block in enumerate(toml_blocks()):
        kind = b"\x01" if "[[event]]" in block else b"\x02"
        open(os.path.join(out, "front_ends", "toml-%d" % i), "wb").write(kind + block.encode())
    api = b"\x00" + b"".join(bytes([sel, len(body)]) + body for sel, body in API_SEEDS)
    open(os.path.join(out, "front_ends", "api"), "wb").write(api)
    for i, seed in enumerate(RFC2217_SEEDS):
        open(os.path.join(out, "rfc2217", "client-%d" % i), "wb").write(bytes([4 | 1]) + seed)


if __name__ == "__main__":
    main()
