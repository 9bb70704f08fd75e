//! The names of the chassis controller's ROS 2 interface, shared by the node, the sim-node and
//! the simulator's recording (so a recording replays onto the node's own topics).

/// The node name the chassis controller's parameters are filed under (and the node runs as).
pub const DEFAULT_NODE_NAME: &str = "control_chassis";
/// Velocity command topic (geometry_msgs/Twist, body FLU, m/s and rad/s).
pub const CMD_VEL_TOPIC: &str = "/cmd_vel";
/// Default odometry topic (nav_msgs/Odometry: pose in `odom`, twist in `base_link`).
pub const DEFAULT_ODOM_TOPIC: &str = "/odometry/filtered";
/// Default IMU topic (sensor_msgs/Imu, REP-145: orientation world ENU <- body, rates body FLU).
pub const DEFAULT_IMU_TOPIC: &str = "/imu/data";
/// Default pressure topic (sensor_msgs/FluidPressure, absolute, Pa).
pub const DEFAULT_PRESSURE_TOPIC: &str = "/pressure";
/// Default DVL topic (geometry_msgs/TwistWithCovarianceStamped, the DVL's frame, m/s).
pub const DEFAULT_DVL_TOPIC: &str = "/dvl/twist";
/// The node's desired wrench topic, relative to its name (geometry_msgs/WrenchStamped, N, N m).
pub const WRENCH_DESIRED_TOPIC: &str = "wrench_desired";
/// The node's achieved wrench topic, relative to its name (geometry_msgs/WrenchStamped).
pub const WRENCH_ACHIEVED_TOPIC: &str = "wrench_achieved";
/// The simulated vehicle's true state (nav_msgs/Odometry), published by `guppy sim-node`.
pub const GROUND_TRUTH_TOPIC: &str = "/sim/ground_truth";
/// Prefix of the motor force topics (`/sim/motor_forces/m_0`, ...; std_msgs/Float32, N).
pub const MOTOR_FORCE_PREFIX: &str = "/sim/motor_forces/m_";
/// The node's pulse-width topic, relative to its name (std_msgs/UInt16MultiArray: every
/// motor's ESC pulse in us, motor order, published with the motor forces).
pub const THRUSTER_PULSES_TOPIC: &str = "thruster_pulses";
/// The node's hold target topic, relative to its name (geometry_msgs/PoseStamped, `odom`: the
/// world pose station keeping holds, published only while a hold target is in force).
pub const HOLD_TARGET_TOPIC: &str = "hold_target";
/// The vehicle state topic (guppy_msgs/State), published by the state manager, read by the node.
pub const STATE_TOPIC: &str = "/state";
