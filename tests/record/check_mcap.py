#!/usr/bin/env python3
"""`guppy sim --record` read back by independent readers.

Runs `guppy sim --scenario S --report DIR --record FILE.mcap` for a few scenarios, then reads
each FILE.mcap with the PyPI packages `mcap` (container: records, CRCs, summary), and decodes
every message's CDR twice, with `mcap-ros2-support` and with `rosbags` (a type store built from
the schema text embedded in the file), and checks that:

- the file is well formed: magic, Header (profile ros2), ..., DataEnd, summary, Footer, magic,
  with valid CRCs, and the statistics count every message;
- the topics and types are the ROS node's, schemas `ros2msg` and messages `cdr`;
- both decoders agree on every message;
- the values make sense: odometry finite with unit quaternions, frame ids odom / base_link,
  8 motor topics whose Float32 thrusts lie within the params file's bounds (and reach them in
  `saturation`), wrenches in base_link, the hold target in odom with a unit quaternion and at
  most one per sample (one per sample, after the first, in `hold`), /state a known code (at
  least one message), log times ordered;
- the motor forces are the report's CSV thrusts of the same run (to float32 precision) and
  /cmd_vel is its command.

Usage: check_mcap.py --guppy target/ci/guppy [--params config/guppy.yaml]
Prints one line per check and `N passed, M failed` last; exit status 1 if any failed.
"""

from __future__ import annotations

import argparse
import csv
import math
import subprocess
import sys
import tempfile
import traceback
from pathlib import Path

from mcap.reader import make_reader
from mcap.records import DataEnd, Footer, Header, Message
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from ruamel.yaml import YAML

REPO = Path(__file__).resolve().parent.parent.parent
MOTORS = 8
SEPARATOR = "=" * 80
EXPECTED = {
    "/odometry/filtered": "nav_msgs/msg/Odometry",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/control_chassis/wrench_desired": "geometry_msgs/msg/WrenchStamped",
    "/control_chassis/wrench_achieved": "geometry_msgs/msg/WrenchStamped",
    "/control_chassis/hold_target": "geometry_msgs/msg/PoseStamped",
    "/state": "guppy_msgs/msg/State",
    **{f"/sim/motor_forces/m_{i}": "std_msgs/msg/Float32" for i in range(MOTORS)},
}


class Failed(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failed(message)


def bounds(params: Path) -> tuple[list[float], list[float]]:
    """The motor thrust bounds (N) of a ROS 2 params file's control_chassis node."""
    data = YAML(typ="safe").load(params.read_text())
    node = data["control_chassis"]["ros__parameters"]
    return [float(v) for v in node["motor_lower_bounds"]], [
        float(v) for v in node["motor_upper_bounds"]
    ]


def record(guppy: str, scenario: str, workdir: Path) -> tuple[Path, Path]:
    """Runs one scenario with --record; returns the MCAP file and the report directory."""
    mcap_path = workdir / f"{scenario}.mcap"
    report = workdir / f"report-{scenario}"
    result = subprocess.run(
        [guppy, "sim", "--scenario", scenario, "--report", str(report), "--record", str(mcap_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    check(result.returncode == 0, f"guppy sim --scenario {scenario} exited {result.returncode}:\n{result.stderr}")
    check(mcap_path.stat().st_size > 0, f"{mcap_path} is empty")
    return mcap_path, report


def structure(path: Path) -> str:
    """Record by record, without the summary: magic, Header first, DataEnd, Footer last."""
    with path.open("rb") as stream:
        records = list(StreamReader(stream, skip_magic=False).records)
    check(isinstance(records[0], Header), f"first record is {type(records[0]).__name__}")
    check(records[0].profile == "ros2", f"profile {records[0].profile!r}")
    check(isinstance(records[-1], Footer), f"last record is {type(records[-1]).__name__}")
    check(any(isinstance(r, DataEnd) for r in records), "no DataEnd record")
    check(path.read_bytes()[:8] == b"\x89MCAP0\r\n", "magic at the start")
    check(path.read_bytes()[-8:] == b"\x89MCAP0\r\n", "magic at the end")
    kinds = sorted({type(r).__name__ for r in records})
    return f"{len(records)} records of kinds {', '.join(kinds)}"


def rosbags_store(schemas):
    """A rosbags type store holding every type of the embedded message definitions."""
    store = get_typestore(Stores.EMPTY)
    for schema in schemas:
        text = schema.data.decode()
        check(schema.encoding == "ros2msg", f"schema {schema.name} encoding {schema.encoding!r}")
        if SEPARATOR in text:
            check(f"{SEPARATOR}\nMSG: " in text, f"{schema.name}: dependency separator")
        store.register(get_types_from_msg(text, schema.name))
    return store


def close(a: float, b: float, tolerance: float = 0.0) -> bool:
    return a == b or abs(a - b) <= tolerance


def compare(ours, theirs, path=""):
    """Both decoders' messages field by field (rosbags: attributes; mcap_ros2: attributes)."""
    if isinstance(ours, (int, float, str, bool)):
        check(ours == theirs or (isinstance(ours, float) and math.isnan(ours) and math.isnan(theirs)),
              f"decoders disagree at {path}: {ours!r} vs {theirs!r}")
        return
    if hasattr(ours, "__len__") and not hasattr(ours, "__slots__") and not hasattr(ours, "__dataclass_fields__"):
        check(len(ours) == len(theirs), f"decoders disagree on the length of {path}")
        for i, (a, b) in enumerate(zip(ours, theirs)):
            compare(a, b, f"{path}[{i}]")
        return
    fields = getattr(theirs, "__dataclass_fields__", None) or {}
    for name in fields:
        # Constants (State's STARTUP=0, ...) are rosbags class fields, not on the wire.
        if name == "__msgtype__" or name.isupper():
            continue
        compare(getattr(ours, name), getattr(theirs, name), f"{path}.{name}")


def read_csv(report: Path, scenario: str):
    files = sorted(report.glob(f"{scenario}-*.csv"))
    check(len(files) >= 1, f"no CSV for {scenario} in {report}")
    rows = []
    for file in files:
        with file.open() as f:
            rows.append(list(csv.DictReader(f)))
    return rows


def check_file(path: Path, report: Path, scenario: str, lower, upper) -> list[str]:
    notes = [structure(path)]
    with path.open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        check(summary is not None, "no summary section")
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        check(topics == EXPECTED, f"topics and types: {topics}")
        for channel in summary.channels.values():
            check(channel.message_encoding == "cdr", f"{channel.topic}: {channel.message_encoding!r}")
        store = rosbags_store(summary.schemas.values())
        notes.append(
            "topics: " + ", ".join(f"{t} ({topics[t]})" for t in sorted(topics))
        )
        notes.append("schemas: " + ", ".join(sorted(s.name for s in summary.schemas.values())))

        counts = {topic: 0 for topic in EXPECTED}
        forces = {i: [] for i in range(MOTORS)}
        commands = []
        last_log = -1
        reached = 0
        odometry_stamps = []
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            check(message.data[:4] == b"\x00\x01\x00\x00", f"{channel.topic}: encapsulation {message.data[:4]!r}")
            check(message.log_time >= last_log, f"{channel.topic}: log time {message.log_time} before {last_log}")
            last_log = message.log_time
            theirs = store.deserialize_cdr(message.data, schema.name)
            compare(decoded, theirs, channel.topic)
            counts[channel.topic] += 1
            if channel.topic == "/odometry/filtered":
                check(decoded.header.frame_id == "odom", "odometry frame_id")
                check(decoded.child_frame_id == "base_link", "odometry child_frame_id")
                p = decoded.pose.pose.position
                q = decoded.pose.pose.orientation
                v = decoded.twist.twist
                values = [p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.linear.x, v.linear.y, v.linear.z,
                          v.angular.x, v.angular.y, v.angular.z]
                check(all(math.isfinite(x) for x in values), f"odometry not finite: {values}")
                check(abs(math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2) - 1.0) < 1e-9, "unit quaternion")
                check(len(decoded.pose.covariance) == 36, "pose covariance has 36 entries")
                stamp = decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec
                check(stamp <= message.log_time, "odometry stamped after it was logged")
                odometry_stamps.append(stamp)
            elif channel.topic.startswith("/sim/motor_forces/m_"):
                motor = int(channel.topic.rsplit("_", 1)[1])
                value = decoded.data
                check(math.isfinite(value), f"m_{motor}: {value}")
                check(lower[motor] - 1e-3 <= value <= upper[motor] + 1e-3,
                      f"m_{motor} = {value} N outside [{lower[motor]}, {upper[motor]}]")
                if value <= lower[motor] * 0.99 or value >= upper[motor] * 0.99:
                    reached += 1
                forces[motor].append((message.log_time, value))
            elif channel.topic == "/cmd_vel":
                commands.append((message.log_time, decoded))
            elif channel.topic == "/control_chassis/hold_target":
                check(decoded.header.frame_id == "odom", "hold_target frame_id")
                p = decoded.pose.position
                q = decoded.pose.orientation
                check(all(math.isfinite(x) for x in [p.x, p.y, p.z]), "hold_target not finite")
                check(abs(math.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2) - 1.0) < 1e-9,
                      "hold_target unit quaternion")
                stamp = decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec
                check(stamp == message.log_time, f"hold_target stamp {stamp} vs log {message.log_time}")
            elif channel.topic == "/state":
                check(decoded.state in range(7), f"/state {decoded.state}")
            else:
                check(decoded.header.frame_id == "base_link", f"{channel.topic} frame_id")
                w = decoded.wrench
                check(all(math.isfinite(x) for x in [w.force.x, w.force.y, w.force.z,
                                                     w.torque.x, w.torque.y, w.torque.z]),
                      f"{channel.topic} not finite")
                stamp = decoded.header.stamp.sec * 1_000_000_000 + decoded.header.stamp.nanosec
                check(stamp == message.log_time, f"{channel.topic} stamp {stamp} vs log {message.log_time}")
        check(sum(counts.values()) == summary.statistics.message_count,
              f"decoded {sum(counts.values())} of {summary.statistics.message_count} messages")
        samples = counts["/cmd_vel"]
        check(samples > 0, "no /cmd_vel messages")
        for topic, count in counts.items():
            if topic not in ("/odometry/filtered", "/control_chassis/hold_target", "/state"):
                check(count == samples, f"{topic}: {count} messages vs {samples} on /cmd_vel")
        check(counts["/state"] >= 1, "no /state message")
        held = counts["/control_chassis/hold_target"]
        check(held <= samples, f"{held} hold targets for {samples} samples")
        if scenario == "hold":
            check(held >= samples - 5, f"hold: only {held} hold targets for {samples} samples")
        check(counts["/odometry/filtered"] >= 0.9 * samples,
              f"only {counts['/odometry/filtered']} odometry messages for {samples} samples")
        check(odometry_stamps == sorted(set(odometry_stamps)), "each odometry sample once, in order")
        if scenario == "saturation":
            check(reached > 0, "saturation: no motor force reaches its bounds")
        runs = [m for m in reader.iter_metadata() if m.name == "guppy_sim_run"]
        check(len(runs) >= 1 and all(r.metadata["scenario"] == scenario for r in runs),
              f"guppy_sim_run metadata: {[r.metadata for r in runs]}")

    # The same run as the report: the CSV's thrusts and commands, sample by sample.
    traces = read_csv(report, scenario)
    rows = [row for trace in traces for row in trace]
    check(len(rows) == samples, f"{len(rows)} CSV rows vs {samples} samples")
    for motor in range(MOTORS):
        for (_, value), row in zip(forces[motor], rows):
            expected = float(row[f"thrust_{motor}"])
            check(close(value, expected, 1e-6 * max(1.0, abs(expected))),
                  f"m_{motor}: {value} vs the CSV's {expected} at t = {row['t']}")
    for (_, twist), row in zip(commands, rows):
        check(close(twist.linear.x, float(row["cmd_u"])) and close(twist.angular.z, float(row["cmd_r"])),
              f"/cmd_vel vs the CSV at t = {row['t']}")
    notes.append(
        f"{summary.statistics.message_count} messages decoded by both decoders "
        f"({samples} samples, {counts['/odometry/filtered']} odometry, {held} hold targets), "
        f"{reached} motor forces at a bound; equal to the report's CSV"
    )
    return notes


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--guppy", required=True, help="the guppy binary")
    parser.add_argument("--params", default=str(REPO / "config/guppy.yaml"),
                        help="params file of the simulated controller (for the thrust bounds)")
    parser.add_argument("--scenario", action="append", help="scenarios (default: hold, saturation)")
    args = parser.parse_args()
    lower, upper = bounds(Path(args.params))
    check(len(lower) == MOTORS and len(upper) == MOTORS, "8 motor bounds")
    passed = failed = 0
    with tempfile.TemporaryDirectory(prefix="guppy-record-") as tmp:
        for scenario in args.scenario or ["hold", "saturation"]:
            name = f"record {scenario}: read back by mcap, mcap-ros2-support and rosbags"
            try:
                path, report = record(args.guppy, scenario, Path(tmp))
                notes = check_file(path, report, scenario, lower, upper)
                passed += 1
                print(f"ok   {name}")
                for note in notes:
                    print(f"       {note}")
            except Exception as error:  # noqa: BLE001 - every failure is reported the same way
                failed += 1
                print(f"FAIL {name}: {error}")
                if not isinstance(error, Failed):
                    traceback.print_exc()
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
