#!/usr/bin/env python3
"""The guppy_msgs interface package (ros/guppy_msgs) against the Rust types and rosidl.

Run with the Python of a ROS 2 venv (tests/interop/rclpy.sh makes them; rosidl_adapter,
rosidl_parser and rosidl_generator_type_description come with rclpy's wheels):
    target/ros-venv/kilted/bin/python tests/interop/type_hashes.py

1. rosidl converts msg/State.msg and srv/SetHoldPose.srv to IDL and parses them; every
   message's fields (name and type, in order) equal the fields of the Rust struct of the same
   name in crates/guppy-msgs/src/guppy_msgs.rs (which fix the CDR layout the node sends).
2. rosidl_generator_type_description computes their RIHS01 type hashes (REP 2011) with
   geometry_msgs from the venv; they are printed (docs/ros2.md lists them).
With `--expected FILE` also 3.: FILE gets every hash these and the venv's ROS 2 wheels give
(share/<pkg>/msg|srv/*.json), as JSON {"pkg/msg/Name": "RIHS01_..."} (the wheels' must include
the sensor types the node subscribes, WHEEL_TYPES): what the guppy-msgs
test `tests/type_hashes.rs` compares the embedded hashes with, and what rclpy_interop.py
expects the node's endpoints to announce.
Prints `N passed, M failed` last.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
from pathlib import Path

from rosidl_adapter.msg import convert_msg_to_idl
from rosidl_adapter.srv import convert_srv_to_idl
from rosidl_generator_type_description import generate_type_hash
from rosidl_parser import definition
from rosidl_parser.parser import parse_idl_file

REPO = Path(__file__).resolve().parent.parent.parent
PACKAGE = REPO / "ros" / "guppy_msgs"
RUST = REPO / "crates" / "guppy-msgs" / "src" / "guppy_msgs.rs"
# Rust field type -> the .msg type it encodes as (CDR: u8 is uint8; Pose is geometry_msgs/Pose).
RUST_TO_ROS = {"u8": "uint8", "Pose": "geometry_msgs/Pose"}
# The Rust struct of each ROS message of the package.
# Types of the node's endpoints whose hashes come from the wheels alone: missing, a pin is missing.
WHEEL_TYPES = ("sensor_msgs/msg/Imu", "sensor_msgs/msg/FluidPressure",
               "geometry_msgs/msg/TwistWithCovarianceStamped", "nav_msgs/msg/Odometry")
RUST_STRUCTS = {"State": "State", "SetHoldPose_Request": "SetHoldPoseRequest",
                "SetHoldPose_Response": "SetHoldPoseResponse"}


def rust_fields(source: str, struct: str) -> list[tuple[str, str]]:
    match = re.search(rf"pub struct {struct} \{{(.*?)\n\}}", source, re.S)
    if not match:
        raise AssertionError(f"no struct {struct} in {RUST}")
    fields = re.findall(r"^\s*pub (?:r#)?(\w+): (\w+),", match.group(1), re.M)
    return [(name, RUST_TO_ROS.get(kind, f"<rust {kind}>")) for name, kind in fields]


def ros_type(member_type) -> str:
    if isinstance(member_type, definition.BasicType):
        return {"octet": "byte"}.get(member_type.typename, member_type.typename)
    if isinstance(member_type, definition.NamespacedType):
        return f"{member_type.namespaces[0]}/{member_type.name}"
    return repr(member_type)


def to_idl(work: Path) -> list[str]:
    """The package's .msg/.srv as .idl under `work`, as (base:relative) tuples."""
    tuples = []
    for kind, convert in (("msg", convert_msg_to_idl), ("srv", convert_srv_to_idl)):
        for source in sorted((PACKAGE / kind).glob(f"*.{kind}")):
            out_dir = work / kind
            out_dir.mkdir(parents=True, exist_ok=True)
            idl = convert(PACKAGE, "guppy_msgs", source.relative_to(PACKAGE), out_dir)
            tuples.append(f"{work}:{Path(idl).relative_to(work)}")
    return tuples


def messages(idl_tuples) -> dict[str, list[tuple[str, str]]]:
    found = {}
    for idl_tuple in idl_tuples:
        base, rel = idl_tuple.rsplit(":", 1)
        content = parse_idl_file(definition.IdlLocator(base, rel)).content
        for element in content.elements:
            structures = []
            if isinstance(element, definition.Message):
                structures = [element.structure]
            elif isinstance(element, definition.Service):
                structures = [element.request_message.structure, element.response_message.structure]
            for structure in structures:
                found[structure.namespaced_type.name] = [(m.name, ros_type(m.type)) for m in structure.members]
    return found


def rihs01(idl_tuples, work: Path) -> dict[str, str]:
    share = Path(sys.prefix) / "share"
    args = {"package_name": "guppy_msgs", "output_dir": str(work / "out"), "idl_tuples": idl_tuples,
            "include_paths": [f"{p}:{share / p}" for p in ("geometry_msgs", "service_msgs", "builtin_interfaces")]}
    args_file = work / "args.json"
    args_file.write_text(json.dumps(args))
    hashes = {}
    for path in generate_type_hash(str(args_file)):
        for entry in json.loads(Path(path).read_text())["type_hashes"]:
            if entry["type_name"].startswith("guppy_msgs/"):
                hashes[entry["type_name"]] = entry["hash_string"]
    return hashes


def wheel_hashes() -> dict[str, str]:
    """Every type hash in the type descriptions the venv's ROS 2 wheels install."""
    hashes = {}
    for path in sorted((Path(sys.prefix) / "share").glob("*/*/*.json")):
        if path.parent.name not in ("msg", "srv", "action"):
            continue
        for entry in json.loads(path.read_text()).get("type_hashes", []):
            if hashes.setdefault(entry["type_name"], entry["hash_string"]) != entry["hash_string"]:
                raise AssertionError(f"{entry['type_name']}: two hashes in the wheels ({path})")
    return hashes


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--expected", help="write rosidl's and the wheels' hashes to this JSON file")
    args = parser.parse_args()
    passed = failed = 0
    source = RUST.read_text()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        idl_tuples = to_idl(work)
        found = messages(idl_tuples)
        for ros_name, rust_name in RUST_STRUCTS.items():
            expected = rust_fields(source, rust_name)
            if found.get(ros_name) == expected:
                passed += 1
                print(f"PASS fields of guppy_msgs {ros_name} = Rust {rust_name}: {expected}")
            else:
                failed += 1
                print(f"FAIL fields of guppy_msgs {ros_name}: {found.get(ros_name)} != Rust {rust_name} {expected}")
        hashes = rihs01(idl_tuples, work)
    for name in ("guppy_msgs/msg/State", "guppy_msgs/srv/SetHoldPose"):
        if re.fullmatch(r"RIHS01_[0-9a-f]{64}", hashes.get(name, "")):
            passed += 1
            print(f"PASS rosidl type hash {name} {hashes[name]}")
        else:
            failed += 1
            print(f"FAIL rosidl type hash {name}: {hashes.get(name)}")
    if args.expected:
        wheels = wheel_hashes()
        for name in WHEEL_TYPES:
            if re.fullmatch(r"RIHS01_[0-9a-f]{64}", wheels.get(name, "")):
                passed += 1
                print(f"PASS wheel type hash {name} {wheels[name]}")
            else:
                failed += 1
                print(f"FAIL no wheel type hash for {name} (is its package pinned in rclpy.sh?)")
        expected = {**wheels, **hashes}
        out = Path(args.expected)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(expected, indent=1, sort_keys=True) + "\n")
        passed += 1
        print(f"PASS wrote {len(expected)} type hashes to {out} ({len(hashes)} guppy_msgs from rosidl, "
              f"{len(wheels)} from the wheels' type descriptions)")
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not passed else 0)


if __name__ == "__main__":
    main()
