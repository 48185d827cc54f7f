"""A Zenoh subscriber in Python, written against the documented schema only (docs/DISTRIBUTED.md,
crates/swarm/src/schema.rs), not against any code of ours: the `eclipse-zenoh` package of PyPI, a
client of the world's session, subscribed to every signal of a swarm (`altruist/<swarm>/signal/**`).

It starts a world and ROBOTS robot processes (`altruist-swarm`, lock-step), decodes every signal
itself (`decode_signal` below) and checks them against the trajectories of the in-process run of
the same scenario, seed and robots (`altruist run --trajectories FILE.csv`): lock-step is the
in-process run to the bit, so the signal of (step s, robot i) carries robot i's position at the
start of step s, which is the trajectory's row of step s (written after s steps; row 0 before the
first), and its I is that row's `interactive`. Both compare exactly: the CSV holds each f32 in the
shortest form that reads back to the same f32. It also checks each key: `signal/<cx>/<cy>/<id>`
names the robot and the cell of the signal grid its position lies in.

Exit status 0 when every check holds; any failure raises (non-zero exit). Run by
scripts/test-all.sh in its own virtual environment (target/zenoh-venv):

    target/zenoh-venv/bin/python crates/swarm/python/test_subscriber.py

Environment: ALTRUIST_SWARM_BIN and ALTRUIST_BIN (default: target/debug/altruist-swarm and
target/debug/altruist, from the repository root).
"""

from __future__ import annotations

import csv
import math
import os
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import zenoh

ROOT = Path(__file__).resolve().parents[3]
SWARM_BIN = os.environ.get("ALTRUIST_SWARM_BIN", str(ROOT / "target/debug/altruist-swarm"))
ALTRUIST_BIN = os.environ.get("ALTRUIST_BIN", str(ROOT / "target/debug/altruist"))
ROBOTS, STEPS, SEED, SCENARIO = 12, 80, 7, "extractor"


# --- The decoder: postcard, serde's compact format, as schema version 1 uses it ----------------
#
# * unsigned integers (u16, u32, u64): LEB128 varints, 7 bits a byte, low bits first, the high
#   bit set on every byte but the last;
# * signed integers: zigzag (0, -1, 1, -2 … → 0, 1, 2, 3 …), then a varint;
# * f32: 4 bytes, little-endian IEEE 754; bool: one byte, 0 or 1 (anything else is an error);
# * Option<T>: one byte 0 (None) or 1 followed by T;
# * enum: the variant's index as a varint, then its fields; struct and tuple: the fields in
#   order, no names, no lengths; Vec2: its x and y (two f32);
# * a message is `Envelope { version: u16, message: Message }`; `Message::Signal` is variant 4
#   (Perception 0, Hello 1, Ready 2, Go 3, Signal 4, Command 5, Stop 6) and holds a SignalReport:
#   step u64, robot_id u32, rank u32, position Vec2, signal { intensity, variation, sign } (f32),
#   emitting bool. Trailing bytes are an error.


class Malformed(ValueError):
    """Bytes that are not a message of schema version 1."""


class Reader:
    def __init__(self, data: bytes):
        self.data, self.at = bytes(data), 0

    def byte(self) -> int:
        if self.at >= len(self.data):
            raise Malformed("ends early")
        b = self.data[self.at]
        self.at += 1
        return b

    def varint(self, bits: int) -> int:
        value, shift = 0, 0
        while True:
            b = self.byte()
            value |= (b & 0x7F) << shift
            if not b & 0x80:
                break
            shift += 7
            if shift >= bits + 7:
                raise Malformed("varint too long")
        if value >= 1 << bits:
            raise Malformed(f"varint above u{bits}")
        return value

    def zigzag(self, bits: int) -> int:
        v = self.varint(bits)
        return (v >> 1) ^ -(v & 1)

    def f32(self) -> float:
        if self.at + 4 > len(self.data):
            raise Malformed("ends early")
        (v,) = struct.unpack_from("<f", self.data, self.at)
        self.at += 4
        return v

    def bool(self) -> bool:
        b = self.byte()
        if b > 1:
            raise Malformed(f"bool byte {b}")
        return b == 1

    def option(self, read):
        return read() if self.bool() else None

    def end(self) -> None:
        if self.at != len(self.data):
            raise Malformed(f"{len(self.data) - self.at} bytes after the message")


SCHEMA_VERSION = 1
SIGNAL_VARIANT = 4


@dataclass(frozen=True)
class SignalReport:
    step: int
    robot_id: int
    rank: int
    x: float
    y: float
    intensity: float
    variation: float
    sign: float
    emitting: bool


def decode_signal(data: bytes) -> SignalReport:
    """A `Message::Signal` of schema version 1, or Malformed."""
    r = Reader(data)
    version = r.varint(16)
    if version != SCHEMA_VERSION:
        raise Malformed(f"schema version {version}")
    variant = r.varint(32)
    if variant != SIGNAL_VARIANT:
        raise Malformed(f"message variant {variant}, not a signal")
    s = SignalReport(
        step=r.varint(64),
        robot_id=r.varint(32),
        rank=r.varint(32),
        x=r.f32(),
        y=r.f32(),
        intensity=r.f32(),
        variation=r.f32(),
        sign=r.f32(),
        emitting=r.bool(),
    )
    r.end()
    return s


def self_check_decoder() -> None:
    """The rules on hand-made bytes (the values postcard gives for them)."""
    assert Reader(b"\x00").varint(64) == 0
    assert Reader(b"\x7f").varint(64) == 127
    assert Reader(b"\x80\x01").varint(64) == 128
    assert Reader(b"\xac\x02").varint(64) == 300
    assert [Reader(bytes([b])).zigzag(32) for b in (0, 1, 2, 3, 4)] == [0, -1, 1, -2, 2]
    assert Reader(b"\x00\x00\x80\x3f").f32() == 1.0
    assert Reader(b"\x00").option(lambda: 1) is None
    r = Reader(b"\x01\x05")
    assert r.option(lambda: r.varint(8)) == 5
    body = b"\x01\x04" + b"\xac\x02" + b"\x03" + b"\x00" + struct.pack("<5f", 1.5, -2.0, 0.25, 0.0, 1.0) + b"\x01"
    s = decode_signal(body)
    assert (s.step, s.robot_id, s.rank, s.x, s.y, s.intensity, s.sign, s.emitting) == (300, 3, 0, 1.5, -2.0, 0.25, 1.0, True)
    for bad in [b"", b"\x02\x04", b"\x01\x03\x05", body + b"\x00", body[:-1], body[:-1] + b"\x02", b"\x01\x04\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff"]:
        try:
            decode_signal(bad)
        except Malformed:
            continue
        raise AssertionError(f"{bad!r} decoded")


# --- f32 arithmetic, for the signal grid's cell of a position ----------------------------------


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def cell_of(x: float, y: float, inv_cell: float) -> tuple[int, int]:
    """The simulator's `NeighbourGrid::cell_of`: `(p * inv_cell)` in f32, floored, clamped at 0.
    (The upper clamp, `columns - 1`, only moves a point exactly on the world's far edge.)"""
    return (max(0, math.floor(f32(x * inv_cell))), max(0, math.floor(f32(y * inv_cell))))


# --- The run ------------------------------------------------------------------------------------


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_listening(port: int, seconds: float = 30) -> None:
    deadline = time.monotonic() + seconds
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            if time.monotonic() > deadline:
                raise AssertionError(f"the world never listened on port {port}")
            time.sleep(0.02)


def trajectories(path: Path) -> dict[tuple[int, int], dict]:
    with open(path, newline="") as f:
        return {(int(row["step"]), int(row["robot_id"])): row for row in csv.DictReader(f)}


def main() -> int:
    started = time.monotonic()
    self_check_decoder()
    for binary in (SWARM_BIN, ALTRUIST_BIN):
        assert os.access(binary, os.X_OK), f"{binary} is not built"

    show = subprocess.run([ALTRUIST_BIN, "scenario", "show", SCENARIO], check=True, capture_output=True, text=True)
    robots_toml = tomllib.loads(show.stdout)["robots"]
    radius, speed, signal_range = (f32(robots_toml[k]) for k in ("radius", "speed", "signal_range"))
    # crates/sim: cells of side max(signal_range, 2·radius + speed), each operation in f32.
    cell = max(signal_range, f32(f32(2.0 * radius) + speed))
    inv_cell = f32(1.0 / cell)

    with tempfile.TemporaryDirectory() as tmp:
        traj_path = Path(tmp) / "trajectories.csv"
        subprocess.run(
            [ALTRUIST_BIN, "run", "--scenario", SCENARIO, "--robots", str(ROBOTS), "--seed", str(SEED),
             "--steps", str(STEPS), "--trajectories", str(traj_path), "--quiet"],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        want = trajectories(traj_path)
    assert len(want) == ROBOTS * (STEPS + 1), len(want)

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    swarm = f"py{os.getpid()}"
    common = ["--swarm", swarm, "--scenario", SCENARIO, "--robots", str(ROBOTS), "--seed", str(SEED),
              "--endpoints", endpoint, "--timeout", "60"]
    processes = []
    try:
        world = subprocess.Popen([SWARM_BIN, "world", *common, "--steps", str(STEPS)],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        processes.append(world)
        wait_listening(port)

        # A client of the world's session, on its endpoint only: no scouting.
        conf = zenoh.Config()
        conf.insert_json5("mode", '"client"')
        conf.insert_json5("connect/endpoints", f'["{endpoint}"]')
        conf.insert_json5("scouting/multicast/enabled", "false")
        conf.insert_json5("scouting/gossip/enabled", "false")
        heard: list[tuple[str, bytes]] = []
        lock = threading.Lock()

        def on_sample(sample) -> None:
            with lock:
                heard.append((str(sample.key_expr), bytes(sample.payload.to_bytes())))

        session = zenoh.open(conf)
        subscriber = session.declare_subscriber(f"altruist/{swarm}/signal/**", on_sample)
        # A malformed message under a signal key: this decoder must refuse it, as the Rust side does.
        session.put(f"altruist/{swarm}/signal/0/0/999", b"not a signal")

        for robot_id in range(ROBOTS):
            processes.append(subprocess.Popen([SWARM_BIN, "robot", *common, "--ids", str(robot_id)],
                                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out, err = world.communicate(timeout=300)
        assert world.returncode == 0, f"world failed: {err}"
        for p in processes[1:]:
            assert p.wait(timeout=60) == 0, "a robot process failed"
        # The last step's signals were all routed before the world's last step ended; wait for
        # this client's link to bring them.
        deadline = time.monotonic() + 10
        while True:
            with lock:
                got = len(heard)
            if got >= ROBOTS * STEPS + 1 or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        subscriber.undeclare()
        session.close()
    finally:
        for p in processes:
            if p.poll() is None:
                p.kill()
                p.wait()

    signals: dict[tuple[int, int], SignalReport] = {}
    malformed = 0
    prefix = f"altruist/{swarm}/signal/"
    for key, payload in heard:
        try:
            s = decode_signal(payload)
        except Malformed:
            malformed += 1
            continue
        assert key.startswith(prefix), key
        cx, cy, robot_id = (int(part) for part in key[len(prefix):].split("/"))
        assert robot_id == s.robot_id, f"{key} carries robot {s.robot_id}"
        assert (cx, cy) == cell_of(s.x, s.y, inv_cell), f"{key}: ({s.x}, {s.y}) lies in cell {cell_of(s.x, s.y, inv_cell)}"
        assert (s.step, s.robot_id) not in signals, f"signal of step {s.step}, robot {s.robot_id} twice"
        signals[(s.step, s.robot_id)] = s
    assert malformed == 1, f"{malformed} malformed, expected the one put"
    assert set(signals) == {(step, i) for step in range(STEPS) for i in range(ROBOTS)}, \
        f"{len(signals)} signals, expected {ROBOTS * STEPS}"

    moved = 0
    for (step, robot_id), s in sorted(signals.items()):
        row = want[(step, robot_id)]
        # The CSV writes each f32 in its shortest round-trip form: f32(float(text)) is the value.
        x, y, interactive = (f32(float(row[k])) for k in ("x", "y", "interactive"))
        assert (s.x, s.y) == (x, y), f"step {step}, robot {robot_id}: signal ({s.x}, {s.y}), trajectory ({x}, {y})"
        assert s.intensity == interactive, f"step {step}, robot {robot_id}: I {s.intensity}, trajectory {interactive}"
        assert -1.0 <= s.intensity <= 1.0 and s.sign in (-1.0, 0.0, 1.0), s
        if step > 0 and (s.x, s.y) != (signals[(step - 1, robot_id)].x, signals[(step - 1, robot_id)].y):
            moved += 1
    assert moved > ROBOTS * STEPS // 4, f"only {moved} moves: the run did not go anywhere"
    print(f"test_subscriber: {ROBOTS} robot processes, {STEPS} steps, {len(signals)} signals decoded and "
          f"equal to the in-process trajectories, 1 malformed refused, in {time.monotonic() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
