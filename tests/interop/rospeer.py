"""A DDS peer that behaves on the wire exactly like a ROS 2 node with rmw_cyclonedds_cpp.

Built on the PyPI `cyclonedds` package (Eclipse Cyclone DDS, its C library included); no ROS
install. What makes it look like ROS 2:
- topic `/x` is DDS topic `rt/x`; type `pkg/msg/Name` is DDS type `pkg::msg::dds_::Name_`;
- payloads are XCDR1 (final structs, fields in .msg order);
- default ROS QoS: reliable, volatile, keep last 10; a latched topic is transient-local;
- the participant's user data carries `enclave=/;`;
- a service `/s` is `rq/sRequest` + `rr/sReply`, types `pkg::srv::dds_::Name_Request_` /
  `_Response_`, and (rmw_cyclonedds) each request carries a 16-byte header before its fields:
  uint64 client guid and int64 sequence number, which the reply echoes.
"""


import os
import random
import time
from dataclasses import dataclass, field

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, int64, sequence, uint8, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

# Cyclone on loopback only, unicast discovery to 127.0.0.1 (multicast does not reach a peer
# inside the test's network namespace). Set before the first participant exists.
LOOPBACK_CONFIG = (
    "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface name='lo'/>"
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
    "<Peers><Peer Address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
)
os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_CONFIG)


# ---------------------------------------------------------------- message types


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Float32(IdlStruct, typename="std_msgs::msg::dds_::Float32_"):
    data: float32 = 0.0


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class Wrench(IdlStruct, typename="geometry_msgs::msg::dds_::Wrench_"):
    force: Vector3 = field(default_factory=Vector3)
    torque: Vector3 = field(default_factory=Vector3)


@dataclass
class WrenchStamped(IdlStruct, typename="geometry_msgs::msg::dds_::WrenchStamped_"):
    header: Header = field(default_factory=Header)
    wrench: Wrench = field(default_factory=Wrench)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str = ""
    value: str = ""


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: uint8 = 0
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: sequence[KeyValue] = field(default_factory=list)


@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header = field(default_factory=Header)
    status: sequence[DiagnosticStatus] = field(default_factory=list)


@dataclass
class State(IdlStruct, typename="guppy_msgs::msg::dds_::State_"):
    state: uint8 = 0


STARTUP, HOLDING, NAV, TASK, TELEOP, DISABLED, FAULT = range(7)


@dataclass
class SetHoldPoseRequest(IdlStruct, typename="guppy_msgs::srv::dds_::SetHoldPose_Request_"):
    # rmw_cyclonedds's request header, then the .srv fields.
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    type: uint8 = 0
    pose: Pose = field(default_factory=Pose)


@dataclass
class SetHoldPoseResponse(IdlStruct, typename="guppy_msgs::srv::dds_::SetHoldPose_Response_"):
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    structure_needs_at_least_one_member: uint8 = 0


RESET, GLOBAL, LOCAL, RELATIVE = range(4)


@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: uint8 = 0  # PARAMETER_NOT_SET 0, BOOL 1, INTEGER 2, DOUBLE 3, STRING 4, ...
    bool_value: bool = False
    integer_value: int64 = 0
    double_value: float64 = 0.0
    string_value: str = ""
    byte_array_value: sequence[uint8] = field(default_factory=list)
    bool_array_value: sequence[bool] = field(default_factory=list)
    integer_array_value: sequence[int64] = field(default_factory=list)
    double_array_value: sequence[float64] = field(default_factory=list)
    string_array_value: sequence[str] = field(default_factory=list)


@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str = ""
    value: ParameterValue = field(default_factory=ParameterValue)


@dataclass
class SetParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool = False
    reason: str = ""


@dataclass
class GetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    names: sequence[str] = field(default_factory=list)


@dataclass
class GetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    values: sequence[ParameterValue] = field(default_factory=list)


@dataclass
class SetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    parameters: sequence[Parameter] = field(default_factory=list)


@dataclass
class SetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    results: sequence[SetParametersResult] = field(default_factory=list)

# ---------------------------------------------------------------- the peer

XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)


def default_qos(depth: int = 10) -> Qos:
    """ROS 2's default QoS: reliable, volatile, keep last 10."""
    return Qos(
        Policy.Reliability.Reliable(100_000_000),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        XCDR1,
    )


def latched_qos() -> Qos:
    """A latched topic: reliable, transient-local, keep last 1."""
    return Qos(
        Policy.Reliability.Reliable(100_000_000),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(1),
        XCDR1,
    )


def wait_until(predicate, timeout: float, poll: float = 0.005) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll)
    return predicate()


class RosPeer:
    """One DDS participant acting as a ROS 2 node."""

    def __init__(self, domain_id: int):
        self.participant = DomainParticipant(
            domain_id, qos=Qos(Policy.Userdata(b"enclave=/;"))
        )
        self._topics = {}

    def _topic(self, name: str, kind: str, data_type):
        assert name.startswith("/")
        dds_name = f"{kind}{name}"
        key = (dds_name, data_type.__name__)
        if key not in self._topics:
            self._topics[key] = Topic(self.participant, dds_name, data_type)
        return self._topics[key]

    def publisher(self, topic: str, data_type, qos: Qos | None = None) -> DataWriter:
        return DataWriter(self.participant, self._topic(topic, "rt", data_type), qos=qos or default_qos())

    def subscription(self, topic: str, data_type, qos: Qos | None = None) -> DataReader:
        return DataReader(self.participant, self._topic(topic, "rt", data_type), qos=qos or default_qos())

    def service_client(self, service: str, request_type, response_type) -> "CycloneServiceClient":
        return CycloneServiceClient(self, service, request_type, response_type)


class CycloneServiceClient:
    """A ROS 2 service client as rmw_cyclonedds_cpp makes one: request header in the payload."""

    def __init__(self, peer: RosPeer, service: str, request_type, response_type):
        rq = Topic(peer.participant, f"rq{service}Request", request_type)
        rr = Topic(peer.participant, f"rr{service}Reply", response_type)
        self.writer = DataWriter(peer.participant, rq, qos=default_qos())
        self.reader = DataReader(peer.participant, rr, qos=default_qos())
        self.guid = random.getrandbits(63)
        self.sequence = 0

    def wait_for_server(self, timeout: float) -> bool:
        return wait_until(
            lambda: len(self.writer.get_matched_subscriptions()) > 0
            and len(self.reader.get_matched_publications()) > 0,
            timeout,
        )

    def call(self, request, timeout: float, attempts: int = 1):
        """Sends `request` (its header fields are filled in) and returns the reply, or None.
        With `attempts` > 1 an unanswered (idempotent) request is sent again, `timeout` each:
        the server's reply writer may match this client's reader a little after the client
        has seen the server, and a reply sent before that is lost (volatile)."""
        for _ in range(attempts):
            self.sequence += 1
            request.client_guid = self.guid
            request.sequence_number = self.sequence
            self.writer.write(request)
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                for reply in self.reader.take(N=10):
                    if reply.client_guid == self.guid and reply.sequence_number == self.sequence:
                        return reply
                time.sleep(0.002)
        return None


def odometry(x=0.0, y=0.0, z=-1.0, u=0.0, stamp_ns=None) -> Odometry:
    ns = time.time_ns() if stamp_ns is None else stamp_ns
    msg = Odometry(header=Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="odom"),
                   child_frame_id="base_link")
    msg.pose.pose.position = Point(x=x, y=y, z=z)
    msg.twist.twist.linear = Vector3(x=u)
    return msg


def diagnostics_values(array_msg: DiagnosticArray) -> dict:
    """Every key of every status, flattened, plus `<name>.level` and `<name>.message`."""
    values = {}
    for status in array_msg.status:
        values[f"{status.name}.level"] = status.level
        values[f"{status.name}.message"] = status.message
        for kv in status.values:
            values[kv.key] = kv.value
    return values
