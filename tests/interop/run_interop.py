#!/usr/bin/env python3
"""Interop tests: the guppy node and sim-node against a Python Cyclone DDS peer that behaves on
the wire exactly like a ROS 2 node (see rospeer.py).

Run inside a network namespace with only loopback (scripts/test does
`unshare -n` and brings `lo` up):
    python tests/interop/run_interop.py --guppy target/ci/guppy [-k NAME]

Each test starts its own processes on its own ROS_DOMAIN_ID and stops them at the end. Time
limits are the functional ones of issue 5 (e.g. forces zero within odom_timeout + 0.1 s after
the odometry stops), measured from the peer's side; everything else waits generously, for a
loaded 2-core CI machine. Prints one line per test and `N passed, M failed` last.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import threading
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
sys.path.insert(0, str(HERE))

import rospeer  # noqa: E402
from cyclonedds.core import Policy, Qos  # noqa: E402
from rospeer import (  # noqa: E402
    DISABLED, GLOBAL, HOLDING, DiagnosticArray, Float32, GetParametersRequest,
    GetParametersResponse, Odometry, Parameter, ParameterValue, Pose, PoseStamped, Point, Quaternion,
    RosPeer, SetHoldPoseRequest, SetHoldPoseResponse, SetParametersRequest,
    SetParametersResponse, State, Twist, Vector3, WrenchStamped, diagnostics_values,
    latched_qos, odometry, wait_until,
)

MOTORS = 8
ODOM_TIMEOUT = 0.25  # config/guppy_sim.yaml
GUPPY = None
LOG_DIR = None
DOMAIN = [40]


class Failed(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failed(message)


class Proc:
    """A guppy process, stopped with SIGTERM (then SIGKILL) at the end of the test."""

    def __init__(self, name, args, domain):
        env = dict(os.environ)
        env.update(
            ROS_DOMAIN_ID=str(domain),
            ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
            RMW_IMPLEMENTATION="rmw_cyclonedds_cpp",
            RUST_LOG=os.environ.get("RUST_LOG", "info,rustdds=warn,ros2_client=warn"),
            NO_COLOR="1",
        )
        self.name = name
        self.log_path = LOG_DIR / f"{name}.log"
        self.log = open(self.log_path, "w")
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

    def alive(self):
        return self.proc.poll() is None


def node_args(*extra):
    return ["node", "--params", "config/guppy.yaml", "--params", "config/guppy_sim.yaml",
            "--no-can", *extra]


class Forces:
    """Subscribes /sim/motor_forces/m_0..m_7 and records (receive time, value) per motor."""

    def __init__(self, peer: RosPeer):
        self.readers = [peer.subscription(f"/sim/motor_forces/m_{i}", Float32) for i in range(MOTORS)]
        self.samples = [[] for _ in range(MOTORS)]

    def poll(self):
        now = time.monotonic()
        for i, reader in enumerate(self.readers):
            for msg in reader.take(N=100):
                self.samples[i].append((now, msg.data))

    def counts(self):
        return [len(s) for s in self.samples]

    def latest(self):
        return [s[-1][1] if s else None for s in self.samples]

    def clear(self):
        self.samples = [[] for _ in range(MOTORS)]


class OdometryFeed(threading.Thread):
    """Publishes stationary odometry at 50 Hz until stopped (the sensor fusion's part)."""

    def __init__(self, peer: RosPeer, topic="/odometry/filtered"):
        super().__init__(daemon=True)
        self.writer = peer.publisher(topic, Odometry)
        self.running = True
        self.last_sent = None
        self.lock = threading.Lock()

    def run(self):
        while self.running:
            with self.lock:
                if not self.running:
                    break
                self.writer.write(odometry())
                self.last_sent = time.monotonic()
            time.sleep(0.02)

    def stop(self):
        with self.lock:
            self.running = False
            return self.last_sent


def pump(forces: Forces, seconds: float, until=None):
    """Polls the force readers for up to `seconds`, or until `until()` holds."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        forces.poll()
        if until is not None and until():
            return True
        time.sleep(0.002)
    forces.poll()
    return until() if until is not None else True


def latest_diagnostics(reader, timeout):
    got = []
    wait_until(lambda: got.extend(reader.take(N=10)) or bool(got), timeout, poll=0.05)
    return diagnostics_values(got[-1]) if got else None


# ---------------------------------------------------------------- the tests


def test_forces_arrive_for_every_motor(domain):
    """Float32 forces arrive on every /sim/motor_forces/m_i; diagnostics arrive; NaN odometry
    is dropped and counted."""
    peer = RosPeer(domain)
    forces = Forces(peer)
    diag = peer.subscription("/diagnostics", DiagnosticArray)
    bad_writer = peer.publisher("/odometry/filtered", Odometry)  # matched by the time it is used
    feed = OdometryFeed(peer)
    feed.start()
    node = Proc("forces_node", node_args(), domain)
    try:
        ok = pump(forces, 30.0, lambda: min(forces.counts()) >= 20)
        check(ok, f"messages per motor after 30 s: {forces.counts()}")
        latest = forces.latest()
        check(all(isinstance(v, float) and math.isfinite(v) for v in latest), f"latest forces {latest}")
        check(any(abs(v) > 1.0 for v in latest),
              f"HOLDING with fresh odometry, the buoyant vehicle needs thrust: {latest}")
        # Odometry with NaN is dropped and counted in /diagnostics.
        bad = odometry()
        bad.pose.pose.position.x = float("nan")
        for _ in range(5):
            bad_writer.write(bad)
            time.sleep(0.02)
        values = None
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            values = latest_diagnostics(diag, 3.0)
            if values and int(values.get("rejected_odometry", 0)) >= 5:
                break
        check(values is not None, "no /diagnostics in 10 s")
        for key in ("loop_rate_hz", "wakeup_lateness_p50_us", "wakeup_lateness_p99_us",
                    "wakeup_lateness_max_us", "overruns", "odom_age_s", "cmd_vel_age_s",
                    "saturated_ticks", "rejected_messages", "state"):
            check(key in values, f"/diagnostics lacks {key}: {sorted(values)}")
        check(int(values["rejected_odometry"]) >= 5, f"rejected_odometry {values['rejected_odometry']}")
        check(values["state"].startswith("HOLDING"), f"state {values['state']}")
        check(float(values["loop_rate_hz"]) > 500, f"loop_rate_hz {values['loop_rate_hz']}")
    finally:
        feed.stop()
        node.terminate()


def hold_targets(reader, seconds: float) -> list:
    """The /control_chassis/hold_target messages that arrive within `seconds`."""
    got = []
    wait_until(lambda: got.extend(reader.take(N=100)) or False, seconds, poll=0.02)
    return got


def test_set_hold_pose_returns_and_moves_target(domain):
    """A SetHoldPose call (Cyclone request header) returns, and the hold target moves: the
    node's desired wrench pushes toward it, /diagnostics reports it and
    /control_chassis/hold_target (PoseStamped, odom) carries it."""
    peer = RosPeer(domain)
    forces = Forces(peer)
    desired = peer.subscription("/control_chassis/wrench_desired", WrenchStamped)
    hold = peer.subscription("/control_chassis/hold_target", PoseStamped)
    diag = peer.subscription("/diagnostics", DiagnosticArray)
    feed = OdometryFeed(peer)
    feed.start()
    node = Proc("hold_node", node_args(), domain)
    try:
        client = peer.service_client("/reset_holding_pose", SetHoldPoseRequest, SetHoldPoseResponse)
        check(client.wait_for_server(30.0), "the /reset_holding_pose server was not discovered in 30 s")
        check(pump(forces, 30.0, lambda: min(forces.counts()) >= 10), "no forces")

        def desired_fx(seconds=1.0):
            got = []
            wait_until(lambda: got.extend(desired.take(N=100)) or False, seconds, poll=0.02)
            check(got, "no wrench_desired messages")
            return got[-1].wrench.force.x

        before = desired_fx()
        held = hold_targets(hold, 1.0)
        check(held, "no /control_chassis/hold_target while HOLDING")
        check(all(t.header.frame_id == "odom" for t in held), f"frame {held[-1].header.frame_id!r}")
        target = SetHoldPoseRequest(type=GLOBAL, pose=Pose(position=Point(x=1.0, y=0.0, z=-1.0),
                                                           orientation=Quaternion(w=1.0)))
        started = time.monotonic()
        reply = client.call(target, timeout=10.0)
        check(reply is not None, "no reply to SetHoldPose in 10 s")
        check(reply.structure_needs_at_least_one_member == 0, f"reply {reply}")
        elapsed = time.monotonic() - started
        after = desired_fx()
        check(after > before + 50.0,
              f"hold target 1 m ahead: desired Fx should grow (before {before:.1f} N, after {after:.1f} N)")
        values = None
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            values = latest_diagnostics(diag, 3.0)
            if values and values.get("hold_target_xyz", "").startswith("1.000"):
                break
        check(values and values.get("hold_target_xyz", "").startswith("1.000"),
              f"diagnostics hold_target_xyz {values and values.get('hold_target_xyz')}")
        last = hold_targets(hold, 1.0)[-1:]
        check(last and abs(last[0].pose.position.x - 1.0) < 1e-9
              and abs(last[0].pose.position.z + 1.0) < 1e-9
              and abs(last[0].pose.orientation.w - 1.0) < 1e-9,
              f"hold_target after the call: {last}")
        print(f"    (reply in {elapsed * 1000:.0f} ms; desired Fx {before:.1f} -> {after:.1f} N)")
    finally:
        feed.stop()
        node.terminate()


def test_latched_disabled_zeroes_every_force(domain):
    """A DISABLED state latched (transient-local) before the node starts is received: every
    force is zero although the node's initial_state is HOLDING, and no hold target is
    published; HOLDING then drives again and publishes one."""
    peer = RosPeer(domain)
    state = peer.publisher("/state", State, qos=latched_qos())
    state.write(State(state=DISABLED))
    forces = Forces(peer)
    hold = peer.subscription("/control_chassis/hold_target", PoseStamped)
    feed = OdometryFeed(peer)
    feed.start()
    node = Proc("latched_node", node_args(), domain)
    try:
        check(pump(forces, 30.0, lambda: min(forces.counts()) >= 50),
              f"messages per motor: {forces.counts()}")
        # The first few messages may predate the state's arrival; the last 30 must be zero.
        for i, samples in enumerate(forces.samples):
            tail = [v for _, v in samples[-30:]]
            check(all(v == 0.0 for v in tail), f"motor {i} not zero while DISABLED: {tail[-5:]}")
        hold.take(N=1000)  # any from before the state arrived
        silent = hold_targets(hold, 1.0)
        check(not silent, f"{len(silent)} hold targets published while DISABLED")
        state.write(State(state=HOLDING))
        check(pump(forces, 10.0, lambda: any(v is not None and abs(v) > 1.0 for v in forces.latest())),
              "HOLDING after DISABLED gave no thrust")
        check(hold_targets(hold, 2.0), "no hold target once HOLDING")
    finally:
        feed.stop()
        node.terminate()


def test_volatile_state_publisher_is_received(domain):
    """A /state publisher with ROS's default QoS (reliable, volatile: `ros2 topic pub`, a state
    manager that does not latch) is received: DISABLED zeroes every force, HOLDING drives."""
    peer = RosPeer(domain)
    forces = Forces(peer)
    state = peer.publisher("/state", State)  # default_qos(): volatile
    feed = OdometryFeed(peer)
    feed.start()
    node = Proc("volatile_state_node", node_args(), domain)
    try:
        check(pump(forces, 30.0, lambda: any(v is not None and abs(v) > 1.0 for v in forces.latest())),
              "no thrust in the initial HOLDING state")
        check(wait_until(lambda: len(state.get_matched_subscriptions()) > 0, 10.0),
              "the volatile /state writer matched no reader of the node")
        state.write(State(state=DISABLED))
        check(pump(forces, 10.0, lambda: all(v == 0.0 for v in forces.latest())),
              f"DISABLED from a volatile publisher: forces {forces.latest()}")
        state.write(State(state=HOLDING))
        check(pump(forces, 10.0, lambda: any(v is not None and abs(v) > 1.0 for v in forces.latest())),
              "HOLDING after DISABLED gave no thrust")
    finally:
        feed.stop()
        node.terminate()


def test_unmatched_state_publisher_is_reported(domain):
    """A /state publisher whose QoS neither of the node's readers accepts (exclusive
    ownership) is reported in /diagnostics (WARN, state_publishers_unmatched) and the log."""
    peer = RosPeer(domain)
    diag = peer.subscription("/diagnostics", DiagnosticArray)
    qos = Qos(Policy.Reliability.Reliable(100_000_000), Policy.Durability.Volatile,
              Policy.History.KeepLast(10), Policy.Ownership.Exclusive, Policy.OwnershipStrength(1),
              rospeer.XCDR1)
    writer = peer.publisher("/state", State, qos=qos)
    node = Proc("unmatched_state_node", node_args(), domain)
    try:
        values = None
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            values = latest_diagnostics(diag, 3.0)
            if values and int(values.get("state_publishers_unmatched", 0)) >= 1:
                break
        check(values is not None, "no /diagnostics in 20 s")
        check(int(values.get("state_publishers_unmatched", 0)) == 1,
              f"state_publishers_unmatched {values.get('state_publishers_unmatched')}")
        level = values.get("/control_chassis: control.level")
        message = values.get("/control_chassis: control.message", "")
        check(level >= 1 and "/state publisher" in message, f"control level {level}: {message!r}")
        check(len(writer.get_matched_subscriptions()) == 0, "the exclusive writer matched a reader")
        node.terminate()
        log = node.log_path.read_text()
        check("cannot reach this node" in log and "Ownership" in log,
              "the node's log does not name the unmatched /state publisher")
    finally:
        node.terminate()


def test_stopping_odometry_zeroes_every_force(domain):
    """When the odometry stops, every force is zero within odom_timeout + 0.1 s, and
    /diagnostics reports ERROR."""
    peer = RosPeer(domain)
    forces = Forces(peer)
    diag = peer.subscription("/diagnostics", DiagnosticArray)
    feed = OdometryFeed(peer)
    feed.start()
    node = Proc("odom_node", node_args(), domain)
    try:
        check(pump(forces, 30.0, lambda: any(v is not None and abs(v) > 1.0 for v in forces.latest())
                   and min(forces.counts()) >= 20), "no thrust with fresh odometry")
        last_odometry = feed.stop()
        forces.clear()

        def all_zero():
            latest = forces.latest()
            return all(v == 0.0 for v in latest)

        check(pump(forces, 5.0, all_zero), f"forces not zero 5 s after the odometry stopped: {forces.latest()}")
        zero_at = max(next(t for t, v in s if v == 0.0) for s in forces.samples)
        delay = zero_at - last_odometry
        limit = ODOM_TIMEOUT + 0.1
        check(delay <= limit, f"forces zero {delay:.3f} s after the last odometry (limit {limit:.2f} s)")
        pump(forces, 0.5)
        for i, samples in enumerate(forces.samples):
            late = [v for t, v in samples if t > zero_at + 0.05]
            check(all(v == 0.0 for v in late), f"motor {i} not held at zero: {late[-5:]}")
        values = latest_diagnostics(diag, 5.0)
        check(values is not None, "no diagnostics")
        level = values.get("/control_chassis: control.level")
        check(level == 2, f"control diagnostics level {level} ({values.get('/control_chassis: control.message')})")
        print(f"    (zero {delay * 1000:.0f} ms after the last odometry; limit {limit * 1000:.0f} ms)")
    finally:
        feed.stop()
        node.terminate()


def test_sim_node_surge_moves_about_one_metre(domain):
    """Closed loop over DDS: guppy node + guppy sim-node; 0.2 m/s surge on /cmd_vel for 5 s
    moves the vehicle about 1 m forward in its odometry."""
    peer = RosPeer(domain)
    odom = peer.subscription("/odometry/filtered", Odometry)
    cmd = peer.publisher("/cmd_vel", Twist)
    sim = Proc("closed_loop_sim", ["sim-node", "--vehicle", "guppy"], domain)
    node = Proc("closed_loop_node", node_args(), domain)
    try:
        latest = []

        def read_odom():
            latest.extend(odom.take(N=100))
            return latest[-1] if latest else None

        check(wait_until(lambda: read_odom() is not None, 30.0), "no odometry from sim-node in 30 s")
        # Let the controller settle the vehicle (it starts at rest at the origin).
        time.sleep(3.0)
        start = read_odom().pose.pose.position
        end_time = time.monotonic() + 5.0
        while time.monotonic() < end_time:
            cmd.write(Twist(linear=Vector3(x=0.2)))
            read_odom()
            time.sleep(0.05)
        end = read_odom().pose.pose.position
        dx, dy, dz = end.x - start.x, end.y - start.y, end.z - start.z
        print(f"    (moved dx {dx:.3f} m, dy {dy:.3f} m, dz {dz:.3f} m)")
        check(0.75 <= dx <= 1.25, f"0.2 m/s for 5 s moved {dx:.3f} m forward (expected about 1 m)")
        check(abs(dy) < 0.25 and abs(dz) < 0.25, f"sideways / vertical drift dy {dy:.3f} dz {dz:.3f}")
        check(sim.alive() and node.alive(), "a process died")
    finally:
        node.terminate()
        sim.terminate()


def test_excite_plays_the_sequence_and_zeros_on_sigint(domain):
    """`guppy excite` (surge only, 1 s steps, no chirp) waits for the peer's /cmd_vel reader,
    publishes the bounded sequence at 20 Hz (surge only, within its amplitude, both step levels
    both ways), and on SIGINT publishes zero commands and exits 0."""
    peer = RosPeer(domain)
    cmd = peer.subscription("/cmd_vel", Twist)
    excite = Proc("excite", ["excite", "--params", "config/guppy.yaml", "--axes", "surge",
                             "--step-s", "1", "--rest-s", "0.5", "--chirp-s", "0"], domain)
    got = []

    def read():
        got.extend((time.monotonic(), m) for m in cmd.take(N=100))
        return False

    try:
        # Guppy's default surge amplitude (config/guppy.yaml): 0.4 sqrt(2 F / (rho Cd A)) with
        # F = 160.677 N, Cd A = 0.2 m^2 (0.507 m/s), capped at 0.4 m/s; the +a step starts
        # 3.5 s in.
        amplitude = min(0.4 * math.sqrt(2 * 160.677 / 200.0), 0.4)
        reached = wait_until(lambda: read() or any(m.linear.x > 0.9 * amplitude for _, m in got),
                             30.0, poll=0.02)
        check(reached, f"no +{amplitude:.3f} m/s surge in 30 s ({len(got)} commands)")
        excite.proc.send_signal(signal.SIGINT)
        signalled = time.monotonic()
        code = excite.proc.wait(10.0)
        wait_until(read, 1.0, poll=0.02)
        check(code == 0, f"exit status {code}")
        surge = [m.linear.x for _, m in got]
        others = [v for _, m in got for v in (m.linear.y, m.linear.z, m.angular.x, m.angular.y,
                                              m.angular.z)]
        check(all(v == 0.0 for v in others), "a command on an axis other than surge")
        check(max(abs(v) for v in surge) <= amplitude + 1e-9, f"beyond the amplitude: {max(surge)}")
        for level in (0.5, -0.5, 1.0):
            check(any(abs(v - level * amplitude) < 1e-3 for v in surge), f"no step at {level} a")
        after = [m.linear.x for t, m in got if t > signalled + 0.05]
        check(len(after) >= 5 and all(v == 0.0 for v in after),
              f"after SIGINT: {len(after)} commands, {after[-5:]}")
        check(surge[-1] == 0.0, "the last command is not zero")
        print(f"    ({len(got)} commands, {len(after)} zeros after SIGINT)")
    finally:
        excite.terminate()


def test_sigterm_zeroes_every_output_and_exits(domain):
    """SIGTERM: the last message on every motor topic is zero, the node exits 0 and leaves the
    graph (the peer's readers lose their matched writers)."""
    peer = RosPeer(domain)
    forces = Forces(peer)
    feed = OdometryFeed(peer)
    feed.start()
    node = Proc("sigterm_node", node_args(), domain)
    try:
        check(pump(forces, 30.0, lambda: any(v is not None and abs(v) > 1.0 for v in forces.latest())),
              "no thrust before SIGTERM")
        code = node.terminate()
        pump(forces, 1.0)
        check(code == 0, f"exit status {code}")
        check(all(v == 0.0 for v in forces.latest()), f"last forces after SIGTERM {forces.latest()}")
        # The node left the graph: the peer's readers lose their matched writer.
        left = wait_until(lambda: all(len(r.get_matched_publications()) == 0 for r in forces.readers), 10.0, 0.05)
        check(left, "the node's writers are still matched 10 s after it exited")
    finally:
        feed.stop()
        node.terminate()


def test_parameters_with_the_cyclone_mapping(domain):
    """`ros2 param get/set` from a Cyclone shell: with RMW_IMPLEMENTATION=rmw_cyclonedds_cpp
    the node's parameter services take the request header in the payload; a valid set is
    applied, an invalid one rejected with its reason, and get reads the values back."""
    peer = RosPeer(domain)
    node = Proc("cyclone_params_node", node_args(), domain)
    try:
        get = peer.service_client("/control_chassis/get_parameters", GetParametersRequest,
                                  GetParametersResponse)
        set_ = peer.service_client("/control_chassis/set_parameters", SetParametersRequest,
                                   SetParametersResponse)
        check(get.wait_for_server(30.0) and set_.wait_for_server(30.0),
              "the parameter services were not discovered in 30 s")

        def set_double(name, value):
            reply = set_.call(SetParametersRequest(parameters=[
                Parameter(name=name, value=ParameterValue(type=3, double_value=value))]), timeout=5.0,
                attempts=3)
            check(reply is not None and len(reply.results) == 1, f"set {name}: reply {reply}")
            return reply.results[0]

        result = set_double("odom_timeout", 0.3)
        check(result.successful, f"odom_timeout 0.3 refused: {result.reason}")
        result = set_double("robot_mass", -1.0)
        check(not result.successful and "robot_mass" in result.reason and "negative" in result.reason,
              f"robot_mass -1: {result}")
        reply = get.call(GetParametersRequest(names=["odom_timeout", "robot_mass"]), timeout=5.0,
                         attempts=3)
        check(reply is not None and len(reply.values) == 2, f"get: reply {reply}")
        check(reply.values[0].type == 3 and reply.values[0].double_value == 0.3,
              f"odom_timeout read back {reply.values[0]}")
        check(reply.values[1].type == 3 and reply.values[1].double_value > 0.0,
              f"robot_mass read back {reply.values[1]}")
        # 10 000 parameters (issue 24 item 12): an 800 KB request and a fragmented reply, each
        # parameter refused with the count and the maximum (param_bridge's 1024).
        many = [Parameter(name=f"no_such_parameter_{i:05}", value=ParameterValue(type=3, double_value=1.0))
                for i in range(10_000)]
        started = time.monotonic()
        reply = set_.call(SetParametersRequest(parameters=many), timeout=30.0)
        check(reply is not None, "no reply to a 10 000-parameter set in 30 s")
        reason = "10000 parameters in one request, more than the maximum of 1024: none set"
        check(len(reply.results) == 10_000 and all(not r.successful and r.reason == reason
                                                   for r in reply.results),
              f"10 000-parameter set: {len(reply.results)} results, first {reply.results[:1]}")
        print(f"    (a 10 000-parameter set refused in {time.monotonic() - started:.2f} s)")
    finally:
        node.terminate()


TESTS = [
    test_forces_arrive_for_every_motor,
    test_set_hold_pose_returns_and_moves_target,
    test_latched_disabled_zeroes_every_force,
    test_volatile_state_publisher_is_received,
    test_unmatched_state_publisher_is_reported,
    test_stopping_odometry_zeroes_every_force,
    test_sim_node_surge_moves_about_one_metre,
    test_excite_plays_the_sequence_and_zeros_on_sigint,
    test_sigterm_zeroes_every_output_and_exits,
    test_parameters_with_the_cyclone_mapping,
]


def main():
    global GUPPY, LOG_DIR
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--guppy", required=True, help="the guppy binary")
    parser.add_argument("-k", default="", help="run only tests whose name contains this")
    parser.add_argument("--logs", default=str(REPO / "target" / "interop-logs"))
    args = parser.parse_args()
    GUPPY = str(Path(args.guppy).resolve())
    LOG_DIR = Path(args.logs)
    LOG_DIR.mkdir(parents=True, exist_ok=True)
    passed = failed = 0
    started = time.monotonic()
    for index, test in enumerate(t for t in TESTS if args.k in t.__name__):
        t0 = time.monotonic()
        try:
            test(40 + index)
            passed += 1
            print(f"PASS {test.__name__} ({time.monotonic() - t0:.1f} s)", flush=True)
        except Exception as error:  # noqa: BLE001 - report every failure the same way
            failed += 1
            print(f"FAIL {test.__name__} ({time.monotonic() - t0:.1f} s): {error}", flush=True)
            if not isinstance(error, Failed):
                traceback.print_exc()
            print(f"     logs: {LOG_DIR}", flush=True)
    print(f"interop: {time.monotonic() - started:.1f} s")
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not passed else 0)


if __name__ == "__main__":
    main()
