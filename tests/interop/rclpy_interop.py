#!/usr/bin/env python3
"""Interop tests against real ROS 2: the guppy node seen and driven by rclpy with
rmw_fastrtps_cpp (the PyPI wheels of a ROS 2 distribution, run from the venv that
tests/interop/rclpy.sh makes per distribution).

Run inside a network namespace with only loopback (tests/interop/run.sh does `unshare -n`):
    target/ros-venv/kilted/bin/python tests/interop/rclpy_interop.py --guppy target/ci/guppy

Each test starts its own node on its own ROS_DOMAIN_ID and stops it at the end. What rclpy
cannot do here (publish guppy_msgs types, which have no wheel) stays with the Cyclone peer
(run_interop.py). Waits are generous (a loaded 2-core CI machine); nothing asserts on timing
except the functional odometry timeout of issue 5. The latency figures are printed, not
asserted. Prints one line per test and `N passed, M failed` last.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import threading
import time
import traceback
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile
from sensor_msgs.msg import FluidPressure, Imu
from std_msgs.msg import Float32, UInt16MultiArray

try:  # built from ros/guppy_msgs by tests/ros/colcon.sh (Kilted) and sourced by rclpy.sh
    from guppy_msgs.msg import State
    from guppy_msgs.srv import SetHoldPose
except ImportError:
    State = SetHoldPose = None

REPO = Path(__file__).resolve().parent.parent.parent
MOTORS = 8
ODOM_TIMEOUT = 0.25  # config/guppy_sim.yaml
NODE = "/control_chassis"
GUPPY = None
LOG_DIR = None
TYPE_HASHES = {}  # "pkg/msg/Name" -> RIHS01 hash, from rosidl and the wheels (--type-hashes)
DISTRO = os.environ.get("GUPPY_ROS_DISTRO", "ros")


class Failed(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failed(message)


def wait_until(predicate, timeout, poll=0.02):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll)
    return predicate()


class GuppyNode:
    """`guppy node` with the simulation parameters, stopped with SIGTERM (then SIGKILL)."""

    def __init__(self, name, domain, *extra):
        env = dict(os.environ)
        env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   RMW_IMPLEMENTATION="rmw_fastrtps_cpp", NO_COLOR="1",
                   RUST_LOG=os.environ.get("RUST_LOG", "info,rustdds=warn,ros2_client=warn"))
        self.log_path = LOG_DIR / f"rclpy_{DISTRO}_{name}.log"
        self.log = open(self.log_path, "w")
        args = ["node", "--params", "config/guppy.yaml", "--params", "config/guppy_sim.yaml",
                "--no-can", *extra]
        self.proc = subprocess.Popen([GUPPY, *args], cwd=REPO, env=env, stdout=self.log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)

    def terminate(self, timeout=15.0):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        return self.proc.returncode


class Peer:
    """One rclpy node spun in a background thread; every subscription records
    (monotonic receive time, message)."""

    def __init__(self, domain):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node("guppy_rclpy_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.received = {}
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.running = True
        self.thread.start()

    def _spin(self):
        while self.running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def subscribe(self, topic, kind, depth=100):
        self.received[topic] = []

        def record(msg, topic=topic):
            with self.lock:
                self.received[topic].append((time.monotonic(), msg))

        self.node.create_subscription(kind, topic, record, QoSProfile(depth=depth))

    def samples(self, topic):
        with self.lock:
            return list(self.received[topic])

    def clear(self, topic):
        with self.lock:
            self.received[topic].clear()

    def latest(self, topic):
        with self.lock:
            got = self.received[topic]
            return got[-1][1] if got else None

    def close(self):
        self.running = False
        self.thread.join(5.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def odometry(u=0.0):
    msg = Odometry()
    ns = time.time_ns()
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
    msg.pose.pose.position.z = -1.0
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x = u
    return msg


class OdometryFeed(threading.Thread):
    """Publishes odometry at 50 Hz (surge speed `u`, settable) until stopped."""

    def __init__(self, peer):
        super().__init__(daemon=True)
        self.publisher = peer.node.create_publisher(Odometry, "/odometry/filtered", 10)
        self.u = 0.0
        self.running = True
        self.last_sent = None
        self.lock = threading.Lock()

    def run(self):
        while True:
            with self.lock:
                if not self.running:
                    return
                self.publisher.publish(odometry(self.u))
                self.last_sent = time.monotonic()
            time.sleep(0.02)

    def stop(self):
        with self.lock:
            self.running = False
            return self.last_sent


def forces(peer):
    return [peer.latest(f"/sim/motor_forces/m_{i}") for i in range(MOTORS)]


def subscribe_forces(peer):
    for i in range(MOTORS):
        peer.subscribe(f"/sim/motor_forces/m_{i}", Float32)


def diagnostics_values(array_msg):
    values = {}
    for status in array_msg.status:
        values[f"{status.name}.level"] = int.from_bytes(status.level, "little") \
            if isinstance(status.level, bytes) else int(status.level)
        values[f"{status.name}.message"] = status.message
        for kv in status.values:
            values[kv.key] = kv.value
    return values


def thrusting(peer):
    latest = forces(peer)
    return all(m is not None for m in latest) and any(abs(m.data) > 1.0 for m in latest)


def call(future, timeout=15.0):
    check(wait_until(future.done, timeout), f"no answer in {timeout:.0f} s")
    return future.result()


# ---------------------------------------------------------------- the tests


def test_graph_as_ros2_node_info_sees_it(domain):
    """rclpy's graph API (what `ros2 node info` prints): the node's name, every topic it
    publishes and subscribes with its type, its services."""
    peer = Peer(domain)
    node = GuppyNode("graph", domain)
    try:
        n = peer.node
        check(wait_until(lambda: ("control_chassis", "/") in n.get_node_names_and_namespaces(), 30.0),
              f"control_chassis not in the graph: {n.get_node_names_and_namespaces()}")
        expected_pubs = {f"/sim/motor_forces/m_{i}": "std_msgs/msg/Float32" for i in range(MOTORS)}
        expected_pubs.update({
            "/control_chassis/wrench_desired": "geometry_msgs/msg/WrenchStamped",
            "/control_chassis/wrench_achieved": "geometry_msgs/msg/WrenchStamped",
            "/control_chassis/hold_target": "geometry_msgs/msg/PoseStamped",
            "/control_chassis/thruster_pulses": "std_msgs/msg/UInt16MultiArray",
            "/control_chassis/thruster_faults": "diagnostic_msgs/msg/DiagnosticArray",
            "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
            "/rosout": "rcl_interfaces/msg/Log",
        })
        expected_subs = {
            "/cmd_vel": "geometry_msgs/msg/Twist",
            "/odometry/filtered": "nav_msgs/msg/Odometry",
            "/state": "guppy_msgs/msg/State",
            "/imu/data": "sensor_msgs/msg/Imu",
            "/pressure": "sensor_msgs/msg/FluidPressure",
            "/dvl/twist": "geometry_msgs/msg/TwistWithCovarianceStamped",
        }
        expected_srvs = {"/reset_holding_pose": "guppy_msgs/srv/SetHoldPose"}
        expected_srvs.update({f"{NODE}/{s}": f"rcl_interfaces/srv/{t}" for s, t in (
            ("get_parameters", "GetParameters"), ("set_parameters", "SetParameters"),
            ("list_parameters", "ListParameters"), ("describe_parameters", "DescribeParameters"),
            ("get_parameter_types", "GetParameterTypes"),
            ("set_parameters_atomically", "SetParametersAtomically"))})

        def by_node(getter):
            return {name: types for name, types in getter("control_chassis", "/")}

        def complete():
            pubs = by_node(n.get_publisher_names_and_types_by_node)
            subs = by_node(n.get_subscriber_names_and_types_by_node)
            srvs = by_node(n.get_service_names_and_types_by_node)
            return all(pubs.get(k) == [v] for k, v in expected_pubs.items()) and \
                all(subs.get(k) == [v] for k, v in expected_subs.items()) and \
                all(srvs.get(k) == [v] for k, v in expected_srvs.items())

        ok = wait_until(complete, 30.0, poll=0.2)
        pubs = by_node(n.get_publisher_names_and_types_by_node)
        subs = by_node(n.get_subscriber_names_and_types_by_node)
        srvs = by_node(n.get_service_names_and_types_by_node)
        for expected, got, what in ((expected_pubs, pubs, "publisher"), (expected_subs, subs, "subscriber"),
                                    (expected_srvs, srvs, "service")):
            for name, kind in expected.items():
                check(ok or got.get(name) == [kind], f"{what} {name}: {got.get(name)} (expected {kind})")
        infos = n.get_publishers_info_by_topic("/sim/motor_forces/m_0")
        check(any(i.node_name == "control_chassis" for i in infos),
              f"m_0 publisher's node name {[i.node_name for i in infos]}")
        print(f"    ({len(pubs)} publishers, {len(subs)} subscriptions, {len(srvs)} services)")
    finally:
        node.terminate()
        peer.close()


def ros_type_name(dds_type_name):
    """`pkg/msg/Name` of the DDS type `pkg::msg::dds_::Name_` (as rmw_fastrtps reports it)."""
    package, kind, _, name = dds_type_name.split("::")
    return f"{package}/{kind}/{name[:-1]}"


def test_every_endpoint_announces_its_type_hash(domain):
    """Every DDS endpoint rclpy attributes to the node (topics in and out, /rosout,
    /parameter_events, ros_discovery_info, /reset_holding_pose's and the parameter services'
    request and reply topics) carries, as `topic_type_hash`, the RIHS01 hash rosidl and the
    wheels' type descriptions give its type (type_hashes.py --expected), not the node's own
    table."""
    check(TYPE_HASHES, "no expected hashes (--type-hashes FILE from type_hashes.py --expected)")
    peer = Peer(domain)
    node = GuppyNode("type_hashes", domain)
    try:
        n = peer.node
        wanted = {"rt/cmd_vel", "rt/odometry/filtered", "rt/state", "rt/diagnostics", "rt/rosout",
                  "rt/parameter_events", "rt/control_chassis/wrench_desired",
                  "rt/control_chassis/wrench_achieved", "rt/control_chassis/hold_target",
                  "rt/control_chassis/thruster_pulses", "rt/control_chassis/thruster_faults",
                  "rt/imu/data", "rt/pressure", "rt/dvl/twist",
                  "rq/reset_holding_poseRequest",
                  "rr/reset_holding_poseReply"}
        wanted.update(f"rt/sim/motor_forces/m_{i}" for i in range(MOTORS))
        for service in ("get_parameters", "set_parameters", "list_parameters", "describe_parameters",
                        "get_parameter_types", "set_parameters_atomically"):
            wanted.update({f"rq{NODE}/{service}Request", f"rr{NODE}/{service}Reply"})

        def endpoints():
            found = {}
            for name, _ in n.get_topic_names_and_types(no_demangle=True):
                infos = n.get_publishers_info_by_topic(name, no_mangle=True) + \
                    n.get_subscriptions_info_by_topic(name, no_mangle=True)
                for info in infos:
                    if info.node_name == "control_chassis":
                        found.setdefault(name, []).append(info)
            return found

        complete = wait_until(lambda: wanted <= set(endpoints()) and len(endpoints()["rt/state"]) == 2,
                              30.0, poll=0.2)
        found = endpoints()
        check(complete, f"endpoints not seen: {sorted(wanted - set(found))}, "
                        f"/state readers {len(found.get('rt/state', []))}")
        count = 0
        for name, infos in sorted(found.items()):
            for info in infos:
                type_name = ros_type_name(info.topic_type)
                expected = TYPE_HASHES.get(type_name)
                check(expected, f"{name}: no rosidl/wheel hash for {type_name}")
                check(str(info.topic_type_hash) == expected,
                      f"{name} ({info.endpoint_type.name} {type_name}) announces "
                      f"{info.topic_type_hash}, rosidl/wheels give {expected}")
                count += 1
        print(f"    ({count} endpoints on {len(found)} topics, each with its type's hash)")
    finally:
        node.terminate()
        peer.close()


PULSES = "/control_chassis/thruster_pulses"


def check_pulses(peer):
    """The pulse-width topic as a team's board reads it: one `motor` dimension of 8, every
    pulse within 1100-1900 us, above 1500 us exactly where the motor's force is forward
    (Guppy's params have no pwm_* settings: 1500 + 400 x throttle)."""
    def agrees():
        msg, latest = peer.latest(PULSES), forces(peer)
        if msg is None or any(m is None for m in latest):
            return False
        return all((p > 1500) == (m.data > 0) for p, m in zip(msg.data, latest) if abs(m.data) > 2.0)

    check(wait_until(agrees, 10.0, poll=0.05), f"pulses {peer.latest(PULSES)} against forces {forces(peer)}")
    msg = peer.latest(PULSES)
    dims = [(d.label, d.size, d.stride) for d in msg.layout.dim]
    check(dims == [("motor", MOTORS, MOTORS)], f"layout {dims}")
    check(len(msg.data) == MOTORS and all(1100 <= p <= 1900 for p in msg.data), f"pulses {list(msg.data)}")
    print(f"    (pulses {list(msg.data)} us)")


def test_topics_in_and_out(domain):
    """Odometry and /cmd_vel in; every motor force, the pulse widths, both wrenches and
    /diagnostics out: a surge command shows in wrench_desired, the pulses follow the forces,
    and /diagnostics carries the node's figures."""
    peer = Peer(domain)
    subscribe_forces(peer)
    peer.subscribe(PULSES, UInt16MultiArray)
    for topic in ("/control_chassis/wrench_desired", "/control_chassis/wrench_achieved"):
        peer.subscribe(topic, WrenchStamped)
    peer.subscribe("/diagnostics", DiagnosticArray)
    cmd = peer.node.create_publisher(Twist, "/cmd_vel", 10)
    feed = OdometryFeed(peer)
    feed.start()
    node = GuppyNode("topics", domain)
    try:
        check(wait_until(lambda: thrusting(peer), 30.0), f"no thrust on every motor: {forces(peer)}")
        check(all(math.isfinite(m.data) for m in forces(peer)), f"forces {forces(peer)}")
        check_pulses(peer)
        desired = "/control_chassis/wrench_desired"
        check(wait_until(lambda: peer.latest(desired) is not None
                         and peer.latest("/control_chassis/wrench_achieved") is not None, 10.0),
              "no wrench messages")
        check(peer.latest(desired).header.frame_id == "base_link",
              f"wrench frame {peer.latest(desired).header.frame_id!r}")
        before = peer.latest(desired).wrench.force.x
        surge = Twist()
        surge.linear.x = 0.3

        def pushes():
            cmd.publish(surge)
            return peer.latest(desired).wrench.force.x > before + 10.0

        check(wait_until(pushes, 10.0, poll=0.05),
              f"a 0.3 m/s surge command: desired Fx {before:.1f} -> {peer.latest(desired).wrench.force.x:.1f} N")
        check(wait_until(lambda: peer.latest("/diagnostics") is not None, 10.0), "no /diagnostics in 10 s")
        values = diagnostics_values(peer.latest("/diagnostics"))
        for key in ("loop_rate_hz", "wakeup_lateness_p99_us", "overruns", "odom_age_s", "cmd_vel_age_s",
                    "rejected_messages", "state"):
            check(key in values, f"/diagnostics lacks {key}: {sorted(values)}")
        check(values["state"].startswith("HOLDING"), f"state {values['state']}")
    finally:
        feed.stop()
        node.terminate()
        peer.close()


def test_parameter_client(domain):
    """rclpy's AsyncParameterClient: list, describe, get, set; invalid and read-only values
    rejected with their reasons, and the accepted value stays in force."""
    peer = Peer(domain)
    node = GuppyNode("params", domain)
    try:
        client = AsyncParameterClient(peer.node, NODE)
        check(client.wait_for_services(timeout_sec=30.0), "parameter services not found in 30 s")
        names = call(client.list_parameters([], 0)).result.names
        for name in ("robot_mass", "odom_timeout", "can_interface", "motor_upper_bounds"):
            check(name in names, f"{name} not listed ({len(names)} listed)")
        described = call(client.describe_parameters(["robot_mass", "can_interface"])).descriptors
        check([d.name for d in described] == ["robot_mass", "can_interface"], f"describe {described}")
        check(described[0].type == ParameterType.PARAMETER_DOUBLE, f"robot_mass type {described[0].type}")
        check(described[1].type == ParameterType.PARAMETER_STRING, f"can_interface type {described[1].type}")
        values = call(client.get_parameters(["robot_mass", "odom_timeout"])).values
        check(values[1].double_value == ODOM_TIMEOUT, f"odom_timeout {values[1].double_value}")

        def set_one(name, value):
            result = call(client.set_parameters([Parameter(name, value=value)])).results[0]
            return result.successful, result.reason

        ok, reason = set_one("robot_mass", 36.0)
        check(ok, f"a valid robot_mass refused: {reason}")
        ok, reason = set_one("robot_mass", -1.0)
        check(not ok and "robot_mass" in reason and "negative" in reason, f"robot_mass -1: {ok} {reason!r}")
        ok, reason = set_one("can_interface", "can9")
        check(not ok and "read-only" in reason, f"can_interface: {ok} {reason!r}")
        ok, reason = set_one("odom_timeout", 0.3)
        check(ok, f"odom_timeout 0.3 refused: {reason}")
        values = call(client.get_parameters(["robot_mass", "odom_timeout"])).values
        check(values[0].double_value == 36.0 and values[1].double_value == 0.3,
              f"after the sets: robot_mass {values[0].double_value}, odom_timeout {values[1].double_value}")
    finally:
        node.terminate()
        peer.close()


def readme_parameter_table():
    """{name: row} of the README's generated parameter tables (from the declarations the node
    builds its descriptors from): type, unit, default, rule, runtime, description."""
    rows = {}
    columns = ("type", "unit", "default", "rule", "runtime", "description")
    for line in (REPO / "README.md").read_text().splitlines():
        if not line.startswith("| `"):
            continue
        # Cells split on | not escaped as \|.
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if len(cells) == 7:
            rows[cells[0].strip("`")] = dict(zip(columns, cells[1:]))
    return rows


def expected_range(row):
    """(from, to) of the closed interval a README rule states ("1 to 1000000",
    "in [0, 10000] kg"), else None."""
    found = re.fullmatch(r"(-?[0-9.e+]+) to (-?[0-9.e+]+)", row["rule"]) \
        or re.fullmatch(r"in \[(-?[0-9.e+]+), (-?[0-9.e+]+)\].*", row["rule"])
    return (float(found[1]), float(found[2])) if found else None


def test_parameter_descriptors(domain):
    """`ros2 param describe`'s service: each descriptor as the README's table (generated from
    the declaration) states it: type, read-only unless runtime-settable, the range of a closed
    interval, the description with its unit and default, the rule; a read-only parameter set to
    its own value is refused with ROS 2's reason, to another with the node's."""
    table = readme_parameter_table()
    types = {"double": ParameterType.PARAMETER_DOUBLE, "integer": ParameterType.PARAMETER_INTEGER,
             "string": ParameterType.PARAMETER_STRING}
    # A gain-like double with a range, an integer with a range, a read-only string, a
    # runtime-settable double without a closed range.
    names = ["robot_mass", "dt_us", "can_interface", "odom_timeout"]
    check(all(n in table for n in names), f"README table lacks some of {names}: {sorted(table)}")
    peer = Peer(domain)
    node = GuppyNode("describe", domain)
    try:
        client = AsyncParameterClient(peer.node, NODE)
        check(client.wait_for_services(timeout_sec=30.0), "parameter services not found in 30 s")
        described = call(client.describe_parameters(names)).descriptors
        check([d.name for d in described] == names, f"described {[d.name for d in described]}")
        for name, d in zip(names, described):
            row = table[name]
            check(d.type == types[row["type"]], f"{name}: type {d.type}, table {row['type']}")
            check(d.read_only == (row["runtime"] == "no"),
                  f"{name}: read_only {d.read_only}, runtime {row['runtime']}")
            check(row["description"] in d.description, f"{name}: description {d.description!r}")
            if row["unit"] != "-":
                check(f"unit {row['unit']}" in d.description, f"{name}: no unit in {d.description!r}")
            check(f"default {row['default']}" in d.description, f"{name}: no default in {d.description!r}")
            check(row["rule"] in d.additional_constraints,
                  f"{name}: constraints {d.additional_constraints!r}, rule {row['rule']!r}")
            bounds = expected_range(row)
            ranges = list(d.integer_range) + list(d.floating_point_range)
            if bounds is None:
                check(not ranges, f"{name}: a range {ranges} for rule {row['rule']!r}")
            else:
                check(len(ranges) == 1 and (ranges[0].from_value, ranges[0].to_value) == bounds,
                      f"{name}: ranges {ranges}, rule {row['rule']!r}")
                wanted = d.integer_range if row["type"] == "integer" else d.floating_point_range
                check(len(wanted) == 1, f"{name}: the range is not of its type: {ranges}")
        current = call(client.get_parameters(["can_interface"])).values[0].string_value
        result = call(client.set_parameters([Parameter("can_interface", value=current)])).results[0]
        check(not result.successful and result.reason == "Trying to set a read-only parameter: can_interface.",
              f"can_interface to its own value: {result.successful} {result.reason!r}")
        result = call(client.set_parameters([Parameter("can_interface", value="can9")])).results[0]
        check(not result.successful and "restart the node" in result.reason,
              f"can_interface to can9: {result.successful} {result.reason!r}")
    finally:
        node.terminate()
        peer.close()


def status_kb(pid, field):
    """A /proc/PID/status figure in kB (VmRSS, VmHWM)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise Failed(f"no {field} for pid {pid}")


TOO_MANY = 10_000  # issue 24 item 12
MAX_PER_REQUEST = 1024  # guppy_node::param_bridge::MAX_PARAMETERS_PER_REQUEST


def test_a_ten_thousand_parameter_request_is_answered(domain):
    """Requests naming 10 000 parameters (280 KB for get, 800 KB for set: dropped unanswered
    before) each get a reply: set_parameters one unsuccessful result per parameter naming the
    count and the maximum, set_parameters_atomically one, get/describe/types empty lists; the
    node logs why, and a normal request is served after them."""
    from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterValue
    from rcl_interfaces.srv import (DescribeParameters, GetParameters, GetParameterTypes,
                                    SetParameters, SetParametersAtomically)
    names = [f"no_such_parameter_{i:05}" for i in range(TOO_MANY - 1)] + ["robot_mass"]
    params = [ParameterMsg(name=n, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                        double_value=1.0)) for n in names]
    peer = Peer(domain)
    node = GuppyNode("ten_thousand", domain)
    try:
        client = AsyncParameterClient(peer.node, NODE)
        check(client.wait_for_services(timeout_sec=30.0), "parameter services not found in 30 s")
        rss_before = status_kb(node.proc.pid, "VmRSS")
        replies = {}
        for service, kind, field, value in [
                ("get_parameters", GetParameters, "names", names),
                ("get_parameter_types", GetParameterTypes, "names", names),
                ("describe_parameters", DescribeParameters, "names", names),
                ("set_parameters", SetParameters, "parameters", params),
                ("set_parameters_atomically", SetParametersAtomically, "parameters", params)]:
            service_client = peer.node.create_client(kind, f"{NODE}/{service}")
            check(service_client.wait_for_service(timeout_sec=30.0), f"{service} not found")
            request = kind.Request()
            setattr(request, field, value)
            started = time.monotonic()
            replies[service] = call(service_client.call_async(request), timeout=30.0)
            print(f"     {service}: {TOO_MANY} names answered in {time.monotonic() - started:.2f} s")
        reason = f"{TOO_MANY} parameters in one request, more than the maximum of {MAX_PER_REQUEST}: none set"
        check(len(replies["get_parameters"].values) == 0, "get_parameters answered values")
        check(len(replies["get_parameter_types"].types) == 0, "get_parameter_types answered types")
        check(len(replies["describe_parameters"].descriptors) == 0, "describe_parameters answered")
        results = replies["set_parameters"].results
        check(len(results) == TOO_MANY and all(not r.successful and r.reason == reason for r in results),
              f"set_parameters: {len(results)} results, first {results[:1]}")
        atomic = replies["set_parameters_atomically"].result
        check(not atomic.successful and atomic.reason == reason, f"atomically: {atomic}")
        peak = status_kb(node.proc.pid, "VmHWM")
        print(f"     node RSS {rss_before} kB before the requests, peak {peak} kB after")
        # A few MB of requests and replies; 64 MiB is far above that and below a leak per name.
        check(peak - rss_before < 64 * 1024, f"the node grew from {rss_before} to {peak} kB")
        values = call(client.get_parameters(["robot_mass"])).values
        check(len(values) == 1 and values[0].double_value > 0.0, f"robot_mass after: {values}")
        check(wait_until(lambda: f"{TOO_MANY} parameters in one request" in node.log_path.read_text(), 5.0),
              "no warning naming the count in the node's log")
    finally:
        node.terminate()
        peer.close()


def test_odometry_loss_zeroes_every_force(domain):
    """When the odometry stops every force is zero within odom_timeout + 0.1 s (issue 5's
    functional limit), every pulse neutral, and /diagnostics reports ERROR."""
    peer = Peer(domain)
    subscribe_forces(peer)
    peer.subscribe(PULSES, UInt16MultiArray)
    peer.subscribe("/diagnostics", DiagnosticArray)
    feed = OdometryFeed(peer)
    feed.start()
    node = GuppyNode("odom_loss", domain)
    try:
        check(wait_until(lambda: thrusting(peer), 30.0), "no thrust with fresh odometry")
        last = feed.stop()
        for i in range(MOTORS):
            peer.clear(f"/sim/motor_forces/m_{i}")
        check(wait_until(lambda: all(m is not None and m.data == 0.0 for m in forces(peer)), 5.0),
              f"forces not zero 5 s after the odometry stopped: {forces(peer)}")
        zero_at = max(next(t for t, m in peer.samples(f"/sim/motor_forces/m_{i}") if m.data == 0.0)
                      for i in range(MOTORS))
        check(wait_until(lambda: list(peer.latest(PULSES).data) == [1500] * MOTORS, 2.0),
              f"pulses with the odometry gone: {list(peer.latest(PULSES).data)}")
        check(zero_at - last <= ODOM_TIMEOUT + 0.1,
              f"forces zero {zero_at - last:.3f} s after the last odometry (limit {ODOM_TIMEOUT + 0.1:.2f} s)")
        peer.clear("/diagnostics")
        check(wait_until(lambda: peer.latest("/diagnostics") is not None, 5.0), "no /diagnostics")
        values = diagnostics_values(peer.latest("/diagnostics"))
        level = values.get(f"{NODE}: control.level")
        check(level == 2, f"control level {level} ({values.get(f'{NODE}: control.message')})")
        print(f"    (zero {(zero_at - last) * 1000:.0f} ms after the last odometry)")
    finally:
        feed.stop()
        node.terminate()
        peer.close()


class SimNode:
    """`guppy sim-node` (the plant), stopped with SIGTERM (then SIGKILL)."""

    def __init__(self, name, domain, *extra):
        env = dict(os.environ)
        env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", NO_COLOR="1",
                   RUST_LOG=os.environ.get("RUST_LOG", "info,rustdds=warn,ros2_client=warn"))
        self.log_path = LOG_DIR / f"rclpy_{DISTRO}_{name}_sim.log"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen([GUPPY, "sim-node", *extra], cwd=REPO, env=env, stdout=self.log,
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)

    terminate = GuppyNode.terminate


def config_value(name, default):
    """A number from config/guppy.yaml (`name: value`), or `default`."""
    match = re.search(rf"^\s*{name}:\s*([-0-9.eE+]+)", (REPO / "config" / "guppy.yaml").read_text(), re.M)
    return float(match.group(1)) if match else default


class SensorFeed:
    """An IMU and a pressure sensor on the simulated vehicle, in rclpy: each true state the
    sim-node publishes (50 Hz) becomes a real sensor_msgs/Imu (its orientation and body rates,
    frame imu_link) and a sensor_msgs/FluidPressure (absolute Pa at a depth of SURFACE_Z - z,
    with the node's water density and gravity)."""

    SURFACE_Z = 2.0
    SURFACE_PA = 101325.0

    def __init__(self, peer):
        self.imu = peer.node.create_publisher(Imu, "/imu/data", 10)
        self.pressure = peer.node.create_publisher(FluidPressure, "/pressure", 10)
        self.rho_g = config_value("water_density", 1000.0) * config_value("gravity", 9.80665)
        self.running = True
        self.sent = 0
        peer.node.create_subscription(Odometry, "/sim/ground_truth", self.on_truth, QoSProfile(depth=10))

    def on_truth(self, truth):
        if not self.running:
            return
        imu = Imu()
        imu.header.stamp = truth.header.stamp
        imu.header.frame_id = "imu_link"
        imu.orientation = truth.pose.pose.orientation
        imu.angular_velocity = truth.twist.twist.angular
        imu.linear_acceleration_covariance[0] = -1.0  # not given
        pressure = FluidPressure()
        pressure.header.stamp = truth.header.stamp
        pressure.header.frame_id = "pressure_link"
        depth = self.SURFACE_Z - truth.pose.pose.position.z
        pressure.fluid_pressure = self.SURFACE_PA + self.rho_g * depth
        self.imu.publish(imu)
        self.pressure.publish(pressure)
        self.sent += 1


def test_imu_and_pressure_hold_depth_without_odometry(domain):
    """Issue 21: no odometry at all (sim-node --no-odometry is the plant), only a real
    sensor_msgs/Imu and sensor_msgs/FluidPressure from rclpy: the node drives, /diagnostics
    says z is held from the pressure and the attitude from the IMU, and the buoyant Guppy keeps
    its depth (true z within 5 cm over 10 s; it is 45 N buoyant, so without thrust it rises). When the
    sensors stop, thrust stops. A REP-145 "no orientation" sample is refused and counted."""
    peer = Peer(domain)
    subscribe_forces(peer)
    peer.subscribe("/diagnostics", DiagnosticArray)
    peer.subscribe("/sim/ground_truth", Odometry)
    feed = SensorFeed(peer)
    sim = SimNode("sensors", domain, "--vehicle", "guppy", "--no-odometry", "--seed", "3")
    node = GuppyNode("sensors", domain)
    try:
        check(wait_until(lambda: thrusting(peer), 30.0), f"no thrust from the IMU and pressure ({feed.sent} sent)")

        def sources():
            latest = peer.latest("/diagnostics")
            return diagnostics_values(latest) if latest else {}

        def held():
            v = sources()
            return v.get("source_z") == "pressure" and v.get("mode_z") == "full" and \
                v.get("source_yaw") == "imu"
        check(wait_until(held, 10.0), f"/diagnostics sources: {sources()}")
        time.sleep(2.0)  # the depth loop settles from the start
        peer.clear("/sim/ground_truth")
        time.sleep(10.0)
        zs = [m.pose.pose.position.z for _, m in peer.samples("/sim/ground_truth")]
        check(len(zs) > 100, f"{len(zs)} true states in 10 s")
        spread = max(zs) - min(zs)
        check(spread < 0.05, f"true z spread {spread:.3f} m over 10 s (from {min(zs):.3f} to {max(zs):.3f})")
        v = sources()
        check(v.get("odom_fresh") == "false", f"odom_fresh {v.get('odom_fresh')}")
        check(int(v.get("imu_received", 0)) > 100 and int(v.get("pressure_received", 0)) > 100,
              f"received imu {v.get('imu_received')}, pressure {v.get('pressure_received')}")
        check(v.get("rejected_imu") == "0" and v.get("rejected_pressure") == "0",
              f"refused imu {v.get('rejected_imu')}, pressure {v.get('rejected_pressure')}")
        check(v.get(f"{NODE}: sources.level") == 1, f"sources level {v.get(f'{NODE}: sources.level')}")
        bad = Imu()
        bad.orientation.w = 1.0
        bad.orientation_covariance[0] = -1.0
        for _ in range(5):
            feed.imu.publish(bad)
            time.sleep(0.01)

        def refused():
            return int(sources().get("rejected_imu", 0)) >= 1
        check(wait_until(refused, 5.0), f"the no-orientation IMU samples not counted: {sources().get('rejected_imu')}")
        feed.running = False
        check(wait_until(lambda: all(m is not None and m.data == 0.0 for m in forces(peer)), 5.0),
              f"forces not zero 5 s after the sensors stopped: {forces(peer)}")
        print(f"    (true z held within {spread * 100:.1f} cm over 10 s from {feed.sent} IMU + pressure "
              f"samples; {sources().get('rejected_imu')} bad IMU samples refused)")
    finally:
        feed.running = False
        node.terminate()
        sim.terminate()
        peer.close()


def test_sigterm_zeroes_and_leaves_the_graph(domain):
    """SIGTERM: exit status 0, the last force on every motor topic is zero, and the node is
    gone from rclpy's graph."""
    peer = Peer(domain)
    subscribe_forces(peer)
    feed = OdometryFeed(peer)
    feed.start()
    node = GuppyNode("sigterm", domain)
    try:
        check(wait_until(lambda: thrusting(peer), 30.0), "no thrust before SIGTERM")
        code = node.terminate()
        check(code == 0, f"exit status {code}")
        check(wait_until(lambda: all(m.data == 0.0 for m in forces(peer)), 5.0),
              f"last forces after SIGTERM {forces(peer)}")
        gone = wait_until(lambda: ("control_chassis", "/") not in peer.node.get_node_names_and_namespaces(),
                          15.0, poll=0.1)
        check(gone, "control_chassis still in the graph 15 s after it exited")
    finally:
        feed.stop()
        node.terminate()
        peer.close()


def percentiles(values):
    values = sorted(values)
    pick = lambda q: values[min(len(values) - 1, int(q * len(values)))]  # noqa: E731
    return statistics.median(values) * 1000, pick(0.9) * 1000, pick(0.99) * 1000


def flip_latency(publish, observe, samples, settle=0.15):
    """Times from publishing a sign change to observing it: `publish(sign)` sets the input,
    `observe(sign, since)` says whether an output of that sign arrived after `since`."""
    times = []
    sign = 1
    for _ in range(samples):
        sign = -sign
        sent = time.monotonic()
        publish(sign)
        arrived = []

        def seen(sign=sign, sent=sent):
            t = observe(sign, sent)
            return t is not None and not arrived.append(t)

        if wait_until(seen, 2.0, poll=0.0005):
            times.append(arrived[0] - sent)
        time.sleep(settle)
    return times


def test_latency_figures(domain):
    """Odometry -> /sim/motor_forces/m_0 and /cmd_vel -> wrench_desired, median / p90 / p99
    over sign flips of the input (reported, not asserted: it includes the publish period).
    Command shaping is off in this node: a shaped reference ramps through a sign flip by design
    (about 1.5 s at 0.4 m/s^2), which is the control law, not the message's delay."""
    peer = Peer(domain)
    subscribe_forces(peer)
    desired = "/control_chassis/wrench_desired"
    peer.subscribe(desired, WrenchStamped, depth=1000)
    cmd = peer.node.create_publisher(Twist, "/cmd_vel", 10)
    feed = OdometryFeed(peer)
    feed.start()
    node = GuppyNode("latency", domain,
                     "--param", "velocity_acceleration_limit=[0, 0, 0, 0, 0, 0]",
                     "--param", "velocity_jerk_limit=[0, 0, 0, 0, 0, 0]",
                     "--param", "total_mass_inertia=[0, 0, 0, 0, 0, 0]")
    try:
        check(wait_until(lambda: thrusting(peer), 30.0), "no thrust")
        # Motor 0's force sign for a forward surge speed (the controller brakes it).
        feed.u = 0.3
        time.sleep(1.0)
        forward_sign = math.copysign(1, peer.latest("/sim/motor_forces/m_0").data)

        def after(topic, sign, since, value):
            for t, m in reversed(peer.samples(topic)):
                if t <= since:
                    return None
                if value(m) * sign > 1.0:
                    return t
            return None

        def set_odom(sign):
            with feed.lock:
                feed.u = 0.3 * sign
                feed.publisher.publish(odometry(feed.u))
                feed.last_sent = time.monotonic()

        odom_times = flip_latency(
            set_odom, lambda s, since: after("/sim/motor_forces/m_0", s * forward_sign, since,
                                              lambda m: m.data), 40)
        feed.u = 0.0
        time.sleep(0.5)
        twist = Twist()

        def set_cmd(sign):
            twist.linear.x = 0.3 * sign
            cmd.publish(twist)

        cmd_times = flip_latency(
            set_cmd, lambda s, since: after(desired, s, since, lambda m: m.wrench.force.x), 40)
        check(len(odom_times) >= 30 and len(cmd_times) >= 30,
              f"flips observed: odometry {len(odom_times)}/40, cmd_vel {len(cmd_times)}/40")
        for label, times in (("odometry -> m_0", odom_times), ("cmd_vel -> wrench_desired", cmd_times)):
            p50, p90, p99 = percentiles(times)
            print(f"    latency {label}: median {p50:.1f} ms, p90 {p90:.1f} ms, p99 {p99:.1f} ms "
                  f"({len(times)} samples)")
    finally:
        feed.stop()
        node.terminate()
        peer.close()


def test_state_and_hold_pose_with_generated_types(domain):
    """With guppy_msgs built from ros/guppy_msgs: a /state publisher with rclpy's default QoS
    (volatile) disables and re-enables the thrust, and a SetHoldPose call from an rclpy
    client (Fast DDS: Enhanced mapping) returns and moves the desired wrench."""
    peer = Peer(domain)
    subscribe_forces(peer)
    desired = "/control_chassis/wrench_desired"
    peer.subscribe(desired, WrenchStamped)
    state = peer.node.create_publisher(State, "/state", 10)
    client = peer.node.create_client(SetHoldPose, "/reset_holding_pose")
    feed = OdometryFeed(peer)
    feed.start()
    node = GuppyNode("generated_types", domain)
    try:
        check(wait_until(lambda: thrusting(peer), 30.0), "no thrust in the initial HOLDING state")
        check(wait_until(lambda: state.get_subscription_count() > 0, 10.0), "/state publisher unmatched")
        check(wait_until(lambda: not state.publish(State(state=State.DISABLED))
                         and all(m.data == 0.0 for m in forces(peer)), 10.0, poll=0.1),
              f"DISABLED from a volatile rclpy publisher: forces {forces(peer)}")
        check(wait_until(lambda: not state.publish(State(state=State.HOLDING)) and thrusting(peer),
                         10.0, poll=0.1), "HOLDING after DISABLED gave no thrust")
        check(client.wait_for_service(timeout_sec=30.0), "/reset_holding_pose not found in 30 s")
        before = peer.latest(desired).wrench.force.x
        request = SetHoldPose.Request(type=SetHoldPose.Request.GLOBAL)
        request.pose.position.x, request.pose.position.z = 1.0, -1.0
        request.pose.orientation.w = 1.0
        call(client.call_async(request), 10.0)
        check(wait_until(lambda: peer.latest(desired).wrench.force.x > before + 50.0, 5.0),
              f"hold 1 m ahead: desired Fx {before:.1f} -> {peer.latest(desired).wrench.force.x:.1f} N")
    finally:
        feed.stop()
        node.terminate()
        peer.close()


TESTS = [
    test_graph_as_ros2_node_info_sees_it,
    test_every_endpoint_announces_its_type_hash,
    test_topics_in_and_out,
    test_parameter_client,
    test_parameter_descriptors,
    test_a_ten_thousand_parameter_request_is_answered,
    test_odometry_loss_zeroes_every_force,
    test_imu_and_pressure_hold_depth_without_odometry,
    test_sigterm_zeroes_and_leaves_the_graph,
    test_latency_figures,
] + ([test_state_and_hold_pose_with_generated_types] if State is not None else [])


def main():
    global GUPPY, LOG_DIR
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--guppy", required=True, help="the guppy binary")
    parser.add_argument("-k", default="", help="run only tests whose name contains this")
    parser.add_argument("--domain", type=int, default=60, help="first ROS_DOMAIN_ID to use")
    parser.add_argument("--logs", default=str(REPO / "target" / "interop-logs"))
    parser.add_argument("--type-hashes", help="expected type hashes (type_hashes.py --expected)")
    args = parser.parse_args()
    if args.type_hashes:
        TYPE_HASHES.update(json.loads(Path(args.type_hashes).read_text()))
    GUPPY = str(Path(args.guppy).resolve())
    LOG_DIR = Path(args.logs)
    LOG_DIR.mkdir(parents=True, exist_ok=True)
    os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    passed = failed = 0
    started = time.monotonic()
    if State is None:
        print(f"     ({DISTRO}: no guppy_msgs Python package built for this distribution; "
              "the /state and SetHoldPose checks with generated types run under Kilted)")
    for index, test in enumerate(t for t in TESTS if args.k in t.__name__):
        t0 = time.monotonic()
        try:
            test(args.domain + index)
            passed += 1
            print(f"PASS {DISTRO} {test.__name__} ({time.monotonic() - t0:.1f} s)", flush=True)
        except Exception as error:  # noqa: BLE001 - report every failure the same way
            failed += 1
            print(f"FAIL {DISTRO} {test.__name__} ({time.monotonic() - t0:.1f} s): {error}", flush=True)
            if not isinstance(error, Failed):
                traceback.print_exc()
            print(f"     logs: {LOG_DIR}", flush=True)
    print(f"rclpy interop ({DISTRO}): {time.monotonic() - started:.1f} s")
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not passed else 0)


if __name__ == "__main__":
    main()
