//! Parameter names, exactly as the params file and `ros2 param` spell them: the field names
//! [`super::ChassisControllerParams::validate`]'s errors name. The list of known names and
//! the readers of a parameter map live in the configuration crate.

/// Motor poses, flattened 5 x N: x, y, z (m, body FLU), phi, theta (deg) per motor.
pub const MOTOR_POSITIONS: &str = "motor_positions";
/// Motor coefficient matrix, flattened 6 x N row-major (row = axis Fx..Tz, column = motor).
pub const MOTOR_COEFFICIENTS: &str = "motor_coefficients";
/// Lower thrust bound per motor, N.
pub const MOTOR_LOWER_BOUNDS: &str = "motor_lower_bounds";
/// Upper thrust bound per motor, N.
pub const MOTOR_UPPER_BOUNDS: &str = "motor_upper_bounds";
/// Allocation axis weights W, flattened 6 x 6 row-major.
pub const AXIS_WEIGHT_MATRIX: &str = "axis_weight_matrix";
/// `[P, I, D]` of the linear velocity loop.
pub const PID_GAINS_VEL_LINEAR: &str = "pid_gains_vel_linear";
/// `[P, I, D]` of the angular velocity loop.
pub const PID_GAINS_VEL_ANGULAR: &str = "pid_gains_vel_angular";
/// `[P, I, D]` of the position-hold loop.
pub const PID_GAINS_POSE_LINEAR: &str = "pid_gains_pose_linear";
/// `[P, I, D]` of the orientation-hold loop.
pub const PID_GAINS_POSE_ANGULAR: &str = "pid_gains_pose_angular";
/// Six command magnitudes under which an axis is held.
pub const POSE_LOCK_DEADBAND: &str = "pose_lock_deadband";
/// Six drag coefficients.
pub const DRAG_COEFFICIENTS: &str = "drag_coefficients";
/// Six drag areas.
pub const DRAG_AREAS: &str = "drag_areas";
/// Drag effect matrix, flattened 6 x 6 row-major.
pub const DRAG_EFFECT_MATRIX: &str = "drag_effect_matrix";
/// Water density, kg/m^3.
pub const WATER_DENSITY: &str = "water_density";
/// Displaced volume, m^3.
pub const ROBOT_VOLUME: &str = "robot_volume";
/// Mass, kg.
pub const ROBOT_MASS: &str = "robot_mass";
/// Centre of buoyancy from the centre of mass, m, body FLU.
pub const CENTER_OF_BUOYANCY: &str = "center_of_buoyancy";
/// The original QP solver's tolerance (accepted, unused).
pub const QP_EPSILON: &str = "qp_epsilon";
/// lambda of H = A^T W A + lambda I.
pub const THRUST_REGULARIZATION: &str = "thrust_regularization";
/// Control period, microseconds.
pub const DT_US: &str = "dt_us";

/// Gravitational acceleration, m/s^2.
pub const GRAVITY: &str = "gravity";
/// Thruster supply voltage, V (selects the T200 curve).
pub const SUPPLY_VOLTAGE: &str = "supply_voltage";
/// Thrust to throttle map: `t200` or `linear`.
pub const THRUSTER_MODEL: &str = "thruster_model";
/// Motor indices held at 0 N.
pub const DISABLED_MOTORS: &str = "disabled_motors";
/// Six limits on the velocity PIDs' integral terms (N, N m).
pub const VELOCITY_INTEGRAL_LIMIT: &str = "velocity_integral_limit";
/// Six limits on the pose PIDs' integral terms (N, N m).
pub const POSE_INTEGRAL_LIMIT: &str = "pose_integral_limit";
/// Time constant of the PIDs' derivative filter, s.
pub const DERIVATIVE_FILTER_S: &str = "derivative_filter_s";
/// Largest rate of change of the velocity reference per axis (m/s^2, rad/s^2; 0 = derived).
pub const VELOCITY_ACCELERATION_LIMIT: &str = "velocity_acceleration_limit";
/// Largest rate of change of that rate per axis (m/s^3, rad/s^3; 0 = derived).
pub const VELOCITY_JERK_LIMIT: &str = "velocity_jerk_limit";
/// Total mass and inertia per axis, rigid body plus added mass (kg, kg m^2; 0 = unknown).
pub const TOTAL_MASS_INERTIA: &str = "total_mass_inertia";
/// Six speeds under which a released axis captures its hold target (m/s, rad/s).
pub const HOLD_CAPTURE_SPEED: &str = "hold_capture_speed";
/// Longest a released axis waits to come to rest before capturing its target, s.
pub const HOLD_CAPTURE_TIMEOUT_S: &str = "hold_capture_timeout_s";
/// Largest pose error per axis the pose PID acts on (m, rad; 0 = no limit).
pub const POSE_ERROR_LIMIT: &str = "pose_error_limit";
/// Fraction (0 to 1) of the modelled buoyancy torque the restoring feed-forward cancels.
pub const RESTORING_TORQUE_FRACTION: &str = "restoring_torque_fraction";
