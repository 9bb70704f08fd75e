#!/usr/bin/env python3
"""Writes the hostile inputs of issue 24 (items 1, 2, 3, 4, 9, 10, 12) into a directory, to
measure `guppy analyze` and `guppy check` on them (exit status, peak memory, time) as
docs/hostile-input.md records. The same structures are built by the Rust tests
(crates/guppy-bag/tests/hostile_bag.rs, crates/guppy-lab/tests/hostile_report.rs, crates/guppy-config/tests/
alias_bytes.rs); this script only makes files for the binary. Needs the `zstd` command.

    python3 tests/hostile/make_hostile_inputs.py DIR

MCAP layouts are those of the MCAP specification (little endian, u32-length strings and
maps); payloads are ROS 2 CDR, little endian.
"""

import math
import pathlib
import struct
import subprocess
import sys

MAGIC = b"\x89MCAP0\r\n"
MIB = 1 << 20


def string(s):
    return struct.pack("<I", len(s)) + s


def record(opcode, body):
    return bytes([opcode]) + struct.pack("<Q", len(body)) + body


def schema(sid, name):
    return record(0x03, struct.pack("<H", sid) + string(name) + string(b"ros2msg") + string(b""))


def channel(cid, sid, topic):
    return record(0x04, struct.pack("<HH", cid, sid) + string(topic) + string(b"cdr") + string(b""))


def message(cid, log_time, payload):
    return record(0x05, struct.pack("<HIQQ", cid, 0, log_time, log_time) + payload)


def metadata(name, key, value):
    return record(0x0C, string(name) + string(string(key) + string(value)))


def zstd(data):
    return subprocess.run(["zstd", "-q", "-3", "-c"], input=bytes(data), capture_output=True, check=True).stdout


def chunk(records, compressed=True):
    records = bytes(records)
    data = zstd(records) if compressed else records
    name = b"zstd" if compressed else b""
    body = struct.pack("<QQQI", 0, 0, len(records), 0) + string(name) + struct.pack("<Q", len(data)) + data
    return record(0x06, body)


def mcap(body):
    header = record(0x01, string(b"ros2") + string(b"hostile"))
    end = record(0x0F, struct.pack("<I", 0)) + record(0x02, bytes(20))
    return MAGIC + header + bytes(body) + end + MAGIC


class Cdr:
    """Little-endian CDR after the 4-byte encapsulation header, aligned as ROS 2 does."""

    def __init__(self):
        self.body = bytearray()

    def align(self, n):
        while len(self.body) % n:
            self.body.append(0)

    def u32(self, v):
        self.align(4)
        self.body += struct.pack("<I", v)

    def i32(self, v):
        self.align(4)
        self.body += struct.pack("<i", v)

    def f32(self, v):
        self.align(4)
        self.body += struct.pack("<f", v)

    def f64s(self, values):
        for v in values:
            self.align(8)
            self.body += struct.pack("<d", v)

    def string(self, s):
        self.u32(len(s) + 1)
        self.body += s + b"\0"

    def header(self, t, frame):
        self.i32(int(t))
        self.u32(int(round((t - int(t)) * 1e9)))
        self.string(frame)

    def bytes(self):
        return b"\x00\x01\x00\x00" + bytes(self.body)


def odometry(t, position, twist):
    c = Cdr()
    c.header(t, b"odom")
    c.string(b"base_link")
    c.f64s(position)
    c.f64s([0.0, 0.0, 0.0, 1.0])
    c.f64s([0.0] * 36)
    c.f64s(twist)
    c.f64s([0.0] * 36)
    return c.bytes()


def twist(values):
    c = Cdr()
    c.f64s(values)
    return c.bytes()


def pose_stamped(t, position):
    c = Cdr()
    c.header(t, b"odom")
    c.f64s(position)
    c.f64s([0.0, 0.0, 0.0, 1.0])
    return c.bytes()


def float32(v):
    c = Cdr()
    c.f32(v)
    return c.bytes()


ODOM, CMD, TARGET, MOTOR = 1, 2, 3, 4


def declarations():
    # A bytearray: the builders below append a million records to it.
    return bytearray(
        schema(1, b"nav_msgs/msg/Odometry")
        + schema(2, b"geometry_msgs/msg/Twist")
        + schema(3, b"geometry_msgs/msg/PoseStamped")
        + schema(4, b"std_msgs/msg/Float32")
        + channel(ODOM, 1, b"/odometry/filtered")
        + channel(CMD, 2, b"/cmd_vel")
        + channel(TARGET, 3, b"/control_chassis/hold_target")
        + channel(MOTOR, 4, b"/sim/motor_forces/m_0")
    )


def good_chunk(first, n):
    records = declarations()
    for i in range(first, first + n):
        t = i * 0.02
        records += message(ODOM, int(t * 1e9), odometry(t, [math.sin(t), 0.0, -1.0], [0.1] + [0.0] * 5))
    return chunk(records)


def nested():
    """Item 1: a zstd chunk of 40 levels of uncompressed chunks around 60 MiB of padding."""
    inner = record(0x80, bytes(60 * MIB))
    for _ in range(40):
        inner = chunk(inner, compressed=False)
    return mcap(good_chunk(0, 50) + record(0x06, chunk_body_zstd(inner)))


def chunk_body_zstd(records):
    data = zstd(records)
    return struct.pack("<QQQI", 0, 0, len(records), 0) + string(b"zstd") + struct.pack("<Q", len(data)) + data


def compressed_metadata():
    """Item 1: zstd chunks of metadata records and channels with long topics."""
    body = bytearray(good_chunk(0, 50))
    value = b"v" * MIB
    topic = b"a" * 900_000
    for c in range(10):
        records = bytearray(schema(9, b"std_msgs/msg/Float32"))
        for k in range(20):
            records += channel(100 + c * 20 + k, 9, topic)
        for k in range(30):
            records += metadata(b"m%d-%d" % (c, k), b"k", value)
        body += chunk(records)
    return mcap(body)


def million_odometry():
    """Item 2: about a million odometry messages, one chunk of distinct ones repeated."""
    records = declarations()
    n = 0
    while len(records) < 60 * MIB:
        t = n * 0.02
        records += message(ODOM, int(t * 1e9), odometry(t, [math.sin(t), math.cos(t), -1.0], [0.1 * math.cos(t)] + [0.0] * 5))
        n += 1
    one = chunk(records)
    return mcap(one * (1_050_000 // n + 1))  # the same chunk again: reads as new messages


def extreme(value):
    """Item 4: a hold and steps whose positions and commands are `value`."""
    records = declarations()
    for k in range(1, 1500):
        t = k * 0.02
        v = value if k % 7 == 0 else 0.0
        records += message(ODOM, int(t * 1e9), odometry(t, [v, -v, v], [v] + [0.0] * 5))
        records += message(CMD, int(t * 1e9), twist([value if t > 10.0 else 0.0] + [0.0] * 5))
        records += message(TARGET, int(t * 1e9), pose_stamped(t, [v, 0.0, 0.0]))
        records += message(MOTOR, int(t * 1e9), float32(1.0))
    return mcap(chunk(records, compressed=False))


def many_steps():
    """Item 9: 10 000 surge steps of 4.5 s (odometry at 2 Hz)."""
    body = bytearray()
    records = declarations()
    for k in range(100_000):
        t = k * 0.5
        moving = 0 < k % 10 < 9
        records += message(ODOM, int(t * 1e9), odometry(t, [0.0, 0.0, -1.0], [0.2 if moving else 0.0] + [0.0] * 5))
        records += message(CMD, int(t * 1e9), twist([0.2 if k % 10 < 9 else 0.0] + [0.0] * 5))
        if len(records) > 16 * MIB:
            body += chunk(records)
            records = declarations()
    return mcap(body + chunk(records))


def bomb():
    """Item 10: zstd chunks of 64 MiB of tiny messages on an undeclared channel, 1 MB file."""
    tiny = message(9, 0, b"")
    records = tiny * ((64 * MIB - 64) // len(tiny))
    one = chunk(records)
    body = bytearray(good_chunk(0, 50))
    while len(body) < 1_000_000:
        body += one
    return mcap(body)


def corrupt():
    """Item 12: two good chunks, one whose zstd data is garbage, one more good chunk."""
    garbage = struct.pack("<QQQI", 0, 0, 10_000, 0) + string(b"zstd") + struct.pack("<Q", 1000) + b"\x55" * 1000
    return mcap(good_chunk(0, 20) + good_chunk(20, 20) + record(0x06, garbage) + good_chunk(40, 20))


def escape_topic():
    """Item 12: good odometry, and an odometry channel of bad payloads (skipped, and named in
    the output) whose topic holds an OSC title sequence, a colour escape and a newline followed
    by a forged log line."""
    records = declarations() + channel(7, 1, b"/evil\x1b]0;owned\x07\x1b[31m\n WARN forged line")
    for k in range(1, 200):
        t = k * 0.02
        records += message(ODOM, int(t * 1e9), odometry(t, [0.0, 0.0, -1.0], [0.0] * 6))
        records += message(7, int(t * 1e9), b"\x00\x01")  # not CDR odometry: skipped, named
    return mcap(chunk(records, compressed=False))


def alias_yaml(guppy_yaml):
    """Item 3: guppy's params, then a 600 KB scalar behind 100 aliases."""
    aliases = ", ".join(["*big"] * 100)
    return guppy_yaml + "\nother_node:\n  ros__parameters:\n    big: &big " + "a" * 600_000 + "\n    copies: [" + aliases + "]\n"


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    root = pathlib.Path(__file__).resolve().parents[2]
    files = {
        "nested.mcap": nested,
        "metadata.mcap": compressed_metadata,
        "odometry-1m.mcap": million_odometry,
        "extreme-1e308.mcap": lambda: extreme(1e308),
        "extreme-minus-1e308.mcap": lambda: extreme(-1e308),
        "steps-10000.mcap": many_steps,
        "bomb.mcap": bomb,
        "corrupt-chunk.mcap": corrupt,
        "escape-topic.mcap": escape_topic,
    }
    for name, make in files.items():
        data = make()
        (out / name).write_bytes(data)
        print(f"{name}: {len(data)} bytes")
    text = alias_yaml((root / "config" / "guppy.yaml").read_text())
    (out / "alias-bytes.yaml").write_text(text)
    print(f"alias-bytes.yaml: {len(text)} bytes")


if __name__ == "__main__":
    main()
