//! Parameter names, exactly as the params file and `ros2 param` spell them.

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
/// Six speeds under which a released axis captures its hold target (m/s, rad/s).
pub const HOLD_CAPTURE_SPEED: &str = "hold_capture_speed";
/// Longest a released axis waits to come to rest before capturing its target, s.
pub const HOLD_CAPTURE_TIMEOUT_S: &str = "hold_capture_timeout_s";

/// Every parameter the chassis controller reads.
pub const KNOWN: [&str; 29] = [
    MOTOR_POSITIONS,
    MOTOR_COEFFICIENTS,
    MOTOR_LOWER_BOUNDS,
    MOTOR_UPPER_BOUNDS,
    AXIS_WEIGHT_MATRIX,
    PID_GAINS_VEL_LINEAR,
    PID_GAINS_VEL_ANGULAR,
    PID_GAINS_POSE_LINEAR,
    PID_GAINS_POSE_ANGULAR,
    POSE_LOCK_DEADBAND,
    DRAG_COEFFICIENTS,
    DRAG_AREAS,
    DRAG_EFFECT_MATRIX,
    WATER_DENSITY,
    ROBOT_VOLUME,
    ROBOT_MASS,
    CENTER_OF_BUOYANCY,
    QP_EPSILON,
    THRUST_REGULARIZATION,
    DT_US,
    GRAVITY,
    SUPPLY_VOLTAGE,
    THRUSTER_MODEL,
    DISABLED_MOTORS,
    VELOCITY_INTEGRAL_LIMIT,
    POSE_INTEGRAL_LIMIT,
    DERIVATIVE_FILTER_S,
    HOLD_CAPTURE_SPEED,
    HOLD_CAPTURE_TIMEOUT_S,
];

/// Parameters every ROS 2 node may carry; they are not the controller's but are not typos.
const ROS_NODE_PARAMETERS: [&str; 2] = ["use_sim_time", "start_type_description_service"];
/// Prefix of the ROS 2 QoS override parameters (`qos_overrides./topic.publisher.depth`).
const ROS_QOS_PREFIX: &str = "qos_overrides.";

/// Whether `name` is a controller parameter or a standard ROS 2 node parameter.
pub fn is_expected(name: &str) -> bool {
    KNOWN.contains(&name) || ROS_NODE_PARAMETERS.contains(&name) || name.starts_with(ROS_QOS_PREFIX)
}

/// Typos further than this many single-character edits get no suggestion.
const MAX_SUGGESTION_DISTANCE: usize = 3;

/// The known name closest to `name`, if within a few edits (for "did you mean").
pub fn closest_known(name: &str) -> Option<&'static str> {
    KNOWN
        .iter()
        .map(|known| (edit_distance(name, known), *known))
        .filter(|(distance, _)| *distance <= MAX_SUGGESTION_DISTANCE)
        .min_by_key(|(distance, _)| *distance)
        .map(|(_, known)| known)
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, a_char) in a.chars().enumerate() {
        let mut current = vec![i + 1];
        for (j, b_char) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(a_char != *b_char);
            current.push(substitution.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("robot_mass", "robot_mass"), 0);
        assert_eq!(edit_distance("robot_mas", "robot_mass"), 1);
        assert_eq!(edit_distance("robt_mazs", "robot_mass"), 2);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn typo_gets_suggestion_and_stranger_does_not() {
        assert_eq!(closest_known("motor_lower_bound"), Some(MOTOR_LOWER_BOUNDS));
        assert_eq!(
            closest_known("center_of_bouyancy"),
            Some(CENTER_OF_BUOYANCY)
        );
        assert_eq!(closest_known("camera_exposure"), None);
    }

    #[test]
    fn ros_node_parameters_are_expected() {
        assert!(is_expected("use_sim_time"));
        assert!(is_expected("qos_overrides./cmd_vel.subscription.depth"));
        assert!(is_expected("dt_us"));
        assert!(!is_expected("dt_ms"));
    }
}
